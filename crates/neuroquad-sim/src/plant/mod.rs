//! The truth plant: what the vehicle really does, as opposed to what the controller's model
//! (eq. 4, in `neuroquad-core`) believes. It is a composition of effects, one module each, each
//! with its own parameters (from `[plant]`), validation and, where it has one, state:
//!
//! | effect | module | what it models | its state |
//! | --- | --- | --- | --- |
//! | actuators | [`actuator`] | between the flight software's command and the thrust each rotor delivers (`[actuators]`): transport delay, `[0, Tmax]` limits, first-order thrust lag with an optional slew limit (exact solution per sub-step), rotor faults | [`ActuatorState`] (motor thrusts, rotor efficiencies) and the delay line [`InFlight`] (held by the episode) |
//! | wind coupling | [`air`] | the inertial wind sampled per sub-step and rotated into body axes; the airspeed fed back to the Dryden filters | (the wind field's own, in [`crate::wind`]) |
//! | rotors | [`rotors`] | per-rotor thrust with blade flapping (Section II-A) and the reaction torque of eq. (5) | - |
//! | drag | [`drag`] | quadratic drag with wind (eq. 2) at the centre of mass | - |
//! | user effects | [`effect`] | anything registered with [`Plant::with_effect`] | [`EffectStates`] |
//! | rigid body | [`rigid_body`] | eq. (4) generalised: full Euler equations, gravity, 3-2-1 kinematics, mass events | the 12 states of eq. (4) |
//!
//! Each derivative evaluation runs the list in that order: the wind in body axes, the delivered
//! thrusts, the rotor loads, plus drag, plus each user effect's force and moment, then the rigid
//! body's `x'` from the total. The delivered thrusts of an RK4 stage come from the actuators'
//! exact solution over the sub-step ([`ThrustPath`]) at that stage's instant, so a lagging
//! thrust is a known, time-varying input to the rigid body's RK4 rather than one more
//! integrated state. The built-in effects are fields of [`Plant`] called directly
//! (static dispatch: the hot path is one derivative per RK4 stage); user effects are a list of
//! trait objects. Adding a built-in effect touches three files: its module, the list in this file
//! ([`Plant`]'s field, its construction in [`Plant::new`], its call in `builtin_loads`) and its
//! keys in [`PlantConfig`] (`plant/config.rs`).
//!
//! Integration is fixed-step RK4 over the rigid body and the effect states, with the motor
//! command and the wind held over each sub-step (zero-order hold, as a real ESC holds its
//! command over the control period) and the actuator state advanced by its exact solution. The plant is stateless: the
//! simulation owns the state, the clock and the mass properties; [`Plant::derivative`] is a pure
//! function, which is what makes the RK4 convergence test and the eq. (4) cross-check possible.
//!
//! With `plant.rk4_substeps` below `plant.substeps`, RK4 steps over several sub-steps at once
//! and the sensors' sub-step instants inside a step read its dense output ([`dense`]: the
//! cubic Hermite interpolant from the slopes at the step's ends, the thrusts from the
//! actuators' exact solution), so the IMU keeps its rate at a fraction of the derivative
//! evaluations.

pub mod actuator;
pub mod air;
mod config;
pub mod dense;
pub mod drag;
pub mod effect;
pub mod lanes;
pub mod rigid_body;
pub mod rotors;
pub mod sincos;
mod state;

pub use actuator::{ActuatorConfig, ActuatorState, Actuators, InFlight, RotorFault, ThrustPath};
pub use config::{PlantConfig, MAX_SUBSTEPS};
pub use effect::{Effect, EffectInput, EffectStates, MAX_EFFECT_STATES};
pub use rigid_body::MassProps;
pub use state::PlantState;

use crate::error::ConfigError;
use air::Air;
use drag::Drag;
use nalgebra::{Matrix3, Vector3};
use neuroquad_core::model::Trig;
use neuroquad_core::params::Params;
use neuroquad_core::state::{State, Thrusts};
use rigid_body::RigidBody;
use rotors::Rotors;
use std::sync::Arc;
use thiserror::Error;

/// Forces and moments on the body at one instant, with the intermediate quantities worth
/// logging (flapping deltas, body-frame wind). Effects add into `force` and `moment`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Loads {
    /// Total force in body axes (without gravity), N.
    pub force: Vector3<f64>,
    /// Total moment about the centre of mass in body axes, N m.
    pub moment: Vector3<f64>,
    /// Drag force in body axes, N.
    pub drag: Vector3<f64>,
    /// `[δu, δv]` per rotor (zero when flapping is off).
    pub flap: [[f64; 2]; 4],
    /// Wind velocity in body axes, m/s.
    pub wind_body: Vector3<f64>,
}

/// The force and moment the accelerometer saw at a sub-step's end, kept for the next RK4 step
/// ([`Plant::rk4_after`]), whose first stage is that state: when it also holds the same wind
/// and delivered thrusts (every sub-step of a control period but the first, without gusts) its
/// loads are these, bit for bit, and are not computed again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstStage {
    wind: Vector3<f64>,
    thrusts: Thrusts,
    force: Vector3<f64>,
    moment: Vector3<f64>,
}

/// What is held over one RK4 sub-step: the motor command and the inertial wind.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantInput {
    /// The thrust command the motors receive (after [`Actuators::command`]), N.
    pub command: Thrusts,
    /// Inertial wind, m/s.
    pub wind: Vector3<f64>,
}

/// Why the plant stopped a run.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum PlantError {
    /// Pitch reached ±90 deg, where the Euler-angle kinematics are singular.
    #[error("pitch reached {theta_deg:.2} deg at t = {t:.3} s: the Euler kinematics are singular at +-90 deg")]
    PitchSingular {
        /// Time, s.
        t: f64,
        /// Pitch, degrees.
        theta_deg: f64,
    },
    /// A state component became NaN or infinite.
    #[error("state component `{field}` became non-finite at t = {t:.3} s")]
    NonFinite {
        /// Time, s.
        t: f64,
        /// Name of the component.
        field: &'static str,
    },
}

/// A registered user effect and where its states sit in [`EffectStates`].
#[derive(Debug, Clone)]
struct Registered {
    effect: Arc<dyn Effect>,
    offset: usize,
    len: usize,
}

/// The truth plant: the vehicle geometry of [`Params`] and the effects of [`PlantConfig`], plus
/// any registered user effects.
#[derive(Debug, Clone)]
pub struct Plant {
    params: Params,
    config: PlantConfig,
    actuators: Actuators,
    air: Air,
    rotors: Rotors,
    drag: Drag,
    body: RigidBody,
    user: Vec<Registered>,
    n_effect_states: usize,
}

impl Plant {
    /// A plant with the vehicle geometry of `params` and the effects of `config` (validated
    /// here: errors name the key relative to `[plant]`).
    pub fn new(params: Params, config: PlantConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let h = params.ts / config.rk4_steps() as f64;
        let per = config.substeps / config.rk4_steps();
        Ok(Plant {
            actuators: Actuators::new(&params, &ActuatorConfig::default(), h)?.with_grid(per),
            air: Air,
            rotors: Rotors::new(&params, &config)?,
            drag: Drag::new(&config)?,
            body: RigidBody::new(&params, &config)?,
            user: Vec::new(),
            n_effect_states: 0,
            params,
            config,
        })
    }

    /// The same plant with the actuators of `[actuators]` (validated; errors name the key
    /// relative to `[actuators]`).
    pub fn with_actuators(mut self, c: &ActuatorConfig) -> Result<Self, ConfigError> {
        let h = self.params.ts / self.config.rk4_steps() as f64;
        let per = self.config.substeps / self.config.rk4_steps();
        self.actuators = Actuators::new(&self.params, c, h)?.with_grid(per);
        Ok(self)
    }

    /// The same plant with `effect` added after the built-in effects and those registered
    /// before it. Errors (field `effects`) if the effects' states would exceed
    /// [`MAX_EFFECT_STATES`].
    pub fn with_effect(mut self, effect: Arc<dyn Effect>) -> Result<Self, ConfigError> {
        let len = effect.state_names().len();
        if self.n_effect_states + len > MAX_EFFECT_STATES {
            return Err(ConfigError::new(
                "effects",
                format!(
                    "effect `{}` needs {len} state(s); registered effects may carry at most {MAX_EFFECT_STATES} in all",
                    effect.name()
                ),
            ));
        }
        self.user.push(Registered {
            effect,
            offset: self.n_effect_states,
            len,
        });
        self.n_effect_states += len;
        Ok(self)
    }

    /// The vehicle parameters the plant was built with.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The `[plant]` configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }

    /// The actuator slot.
    pub fn actuators(&self) -> &Actuators {
        &self.actuators
    }

    /// The wind coupling.
    pub fn air(&self) -> &Air {
        &self.air
    }

    /// The registered user effects, in order.
    pub fn effects(&self) -> impl Iterator<Item = &dyn Effect> + '_ {
        self.user.iter().map(|r| r.effect.as_ref())
    }

    /// The nominal mass properties, with the configured true inertia scale.
    pub fn nominal_mass_props(&self) -> MassProps {
        self.body.nominal_mass_props()
    }

    /// The plant state at the start of a run: the rigid body at `body`, the actuators resting
    /// on the hover thrust, the effects at their initial values.
    pub fn initial_state(&self, body: State) -> PlantState {
        let hover = Thrusts::uniform(self.params.hover_thrust_per_rotor());
        let mut effects = EffectStates::zeros(self.n_effect_states);
        for r in &self.user {
            r.effect
                .initial_state(&mut effects.as_mut_slice()[r.offset..r.offset + r.len]);
        }
        PlantState {
            body,
            actuators: self.actuators.initial_state(&hover),
            effects,
        }
    }

    /// Rotor thrusts clamped to what the rotors can give, `[0, Tmax]`.
    pub fn limit_thrusts(&self, t: &Thrusts) -> Thrusts {
        self.actuators.limit(t)
    }

    /// The thrusts the rotors deliver in state `s` under `command`.
    pub fn delivered(&self, s: &PlantState, command: &Thrusts) -> Thrusts {
        self.actuators.delivered(&s.actuators, command)
    }

    /// Forces and moments on the body at time `t` in state `s` under input `u` (for logging and
    /// tests; the integrator computes them inside [`Plant::derivative`]). User effects see the
    /// nominal mass properties here.
    pub fn loads(&self, t: f64, s: &PlantState, u: &PlantInput) -> Loads {
        let trig = Trig::of(&s.body);
        let rot = trig.rotation();
        let mp = self.nominal_mass_props();
        let delivered = self.delivered(s, &u.command);
        self.loads_at(&mp, t, s, &trig, &rot, u, &delivered)
    }

    /// The loads with the thrusts `delivered` (one derivative evaluation's worth of effects).
    #[allow(clippy::too_many_arguments)]
    fn loads_at(
        &self,
        mp: &MassProps,
        t: f64,
        s: &PlantState,
        trig: &Trig,
        rot: &Matrix3<f64>,
        u: &PlantInput,
        delivered: &Thrusts,
    ) -> Loads {
        let mut loads = self.builtin_loads(&s.body, delivered, rot, u);
        let mut scratch = EffectStates::zeros(self.n_effect_states);
        self.apply_user(mp, t, s, trig, rot, delivered, &mut loads, &mut scratch);
        loads
    }

    /// What an accelerometer at the centre of mass reads in state `s` (the thrusts it delivers
    /// under the held input `u`; `trig` its attitude's sines and cosines): the specific force
    /// `F / m` in body axes, every load but gravity divided by the true mass (`R^T (a − g)`).
    pub fn specific_force(
        &self,
        mp: &MassProps,
        t: f64,
        s: &PlantState,
        trig: &Trig,
        u: &PlantInput,
    ) -> Vector3<f64> {
        self.specific_force_keeping(mp, t, s, trig, u).0
    }

    /// [`Plant::specific_force`] and, when no user effect is registered, its loads kept for
    /// the next RK4 step's first stage ([`Plant::rk4_after`]).
    pub fn specific_force_keeping(
        &self,
        mp: &MassProps,
        t: f64,
        s: &PlantState,
        trig: &Trig,
        u: &PlantInput,
    ) -> (Vector3<f64>, Option<FirstStage>) {
        let delivered = self.delivered(s, &u.command);
        let rot = trig.rotation();
        // Without user effects the built-in loads are all (inlined: what is not read is not
        // computed, nor copied).
        let loads = if self.user.is_empty() {
            self.builtin_loads(&s.body, &delivered, &rot, u)
        } else {
            self.loads_at(mp, t, s, trig, &rot, u, &delivered)
        };
        let first = self.user.is_empty().then_some(FirstStage {
            wind: u.wind,
            thrusts: delivered,
            force: loads.force,
            moment: loads.moment,
        });
        (loads.force / mp.mass, first)
    }

    /// [`Plant::specific_force`] where nothing reuses the loads (inside an RK4 step, on its
    /// dense output): the same numbers; without user effects the moment is not computed.
    #[inline]
    pub fn specific_force_at(
        &self,
        mp: &MassProps,
        t: f64,
        s: &PlantState,
        trig: &Trig,
        u: &PlantInput,
    ) -> Vector3<f64> {
        let delivered = self.delivered(s, &u.command);
        let rot = trig.rotation();
        let force = if self.user.is_empty() {
            self.builtin_loads(&s.body, &delivered, &rot, u).force
        } else {
            self.loads_at(mp, t, s, trig, &rot, u, &delivered).force
        };
        force / mp.mass
    }

    /// The built-in effects at one instant, in the order of the list: the wind in body axes,
    /// the rotors under the delivered `thrusts`, the drag (always inlined: an RK4 stage reads
    /// only the force and moment, and the compiler drops the rest only where it sees that).
    #[inline(always)]
    fn builtin_loads(
        &self,
        x: &State,
        thrusts: &Thrusts,
        rot: &Matrix3<f64>,
        u: &PlantInput,
    ) -> Loads {
        let wind_body = self.air.body_wind(rot, &u.wind);
        let rotors = self.rotors.loads(x, &wind_body, thrusts);
        let drag = self.drag.force(x, &wind_body);
        Loads {
            force: rotors.force + drag,
            moment: rotors.moment,
            drag,
            flap: rotors.flap,
            wind_body,
        }
    }

    /// The user effects, in registration order: their loads added to `loads`, their state
    /// derivatives written into `d_effects`.
    #[allow(clippy::too_many_arguments)]
    fn apply_user(
        &self,
        mp: &MassProps,
        t: f64,
        s: &PlantState,
        trig: &Trig,
        rot: &Matrix3<f64>,
        thrusts: &Thrusts,
        loads: &mut Loads,
        d_effects: &mut EffectStates,
    ) {
        if self.user.is_empty() {
            return;
        }
        let wind_body = loads.wind_body;
        let at = EffectInput {
            t,
            body: &s.body,
            trig,
            rotation: rot,
            mass: mp,
            thrusts,
            wind_body: &wind_body,
        };
        let states = s.effects.as_slice();
        let d = d_effects.as_mut_slice();
        for r in &self.user {
            let span = r.offset..r.offset + r.len;
            r.effect
                .apply(&at, &states[span.clone()], loads, &mut d[span]);
        }
    }

    /// Time derivative of the plant state at time `t` (a pure function: no clock, no memory).
    pub fn derivative(&self, mp: &MassProps, t: f64, s: &PlantState, u: &PlantInput) -> PlantState {
        self.derivative_with(mp, t, s, &Trig::of(&s.body), u)
    }

    /// [`Plant::derivative`] with the sines and cosines of the attitude already computed (one
    /// set per evaluation, shared by the rotation, the Euler-rate matrix and gravity).
    #[inline]
    pub fn derivative_with(
        &self,
        mp: &MassProps,
        t: f64,
        s: &PlantState,
        trig: &Trig,
        u: &PlantInput,
    ) -> PlantState {
        let delivered = self.delivered(s, &u.command);
        self.derivative_at(mp, t, s, trig, u, &delivered)
    }

    /// The derivative with the delivered thrusts given (an RK4 stage takes them from the
    /// sub-step's [`ThrustPath`]).
    #[inline]
    fn derivative_at(
        &self,
        mp: &MassProps,
        t: f64,
        s: &PlantState,
        trig: &Trig,
        u: &PlantInput,
        delivered: &Thrusts,
    ) -> PlantState {
        let rot = trig.rotation();
        let mut loads = self.builtin_loads(&s.body, delivered, &rot, u);
        let mut effects = EffectStates::zeros(self.n_effect_states);
        self.apply_user(mp, t, s, trig, &rot, delivered, &mut loads, &mut effects);
        PlantState {
            body: self.body.derivative(mp, &s.body, trig, &rot, &loads),
            actuators: self.actuators.derivative(&s.actuators, &u.command),
            effects,
        }
    }

    /// The derivative of the rigid body alone (no user effect carries a state, and none adds
    /// loads): the same arithmetic as [`Plant::derivative_with`] on less data.
    #[inline]
    fn core_derivative(
        &self,
        mp: &MassProps,
        x: &State,
        trig: &Trig,
        u: &PlantInput,
        delivered: &Thrusts,
    ) -> State {
        let rot = trig.rotation();
        let loads = self.builtin_loads(x, delivered, &rot, u);
        self.body.derivative(mp, x, trig, &rot, &loads)
    }

    /// One classical RK4 step of length `h` from time `t` with the input held constant.
    pub fn rk4(
        &self,
        mp: &MassProps,
        t: f64,
        s: &PlantState,
        u: &PlantInput,
        h: f64,
    ) -> PlantState {
        self.rk4_from(mp, t, s, &Trig::of(&s.body), u, h)
    }

    /// [`Plant::rk4`] with the sines and cosines of `s`'s attitude already computed (the
    /// simulation has them from the previous sub-step).
    #[inline]
    pub fn rk4_from(
        &self,
        mp: &MassProps,
        t: f64,
        s: &PlantState,
        trig: &Trig,
        u: &PlantInput,
        h: f64,
    ) -> PlantState {
        self.rk4_after(mp, t, s, trig, u, h, None)
    }

    /// [`Plant::rk4_from`] reusing the loads `first` that [`Plant::specific_force_keeping`]
    /// computed at `s` (the caller's promise: the previous sub-step's end) for the first stage
    /// when they are of the same wind and delivered thrusts (the same numbers as computing
    /// them).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn rk4_after(
        &self,
        mp: &MassProps,
        t: f64,
        s: &PlantState,
        trig: &Trig,
        u: &PlantInput,
        h: f64,
        first: Option<&FirstStage>,
    ) -> PlantState {
        let mut out = *s;
        self.rk4_in_place(mp, t, &mut out, trig, u, h, first);
        out
    }

    /// [`Plant::rk4_after`] in place: `s` becomes the step's end. The loop's form: a
    /// [`PlantState`] is too large to travel in registers, so every state returned or moved is
    /// a copy through memory, and the period's loop makes none.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn rk4_in_place(
        &self,
        mp: &MassProps,
        t: f64,
        s: &mut PlantState,
        trig: &Trig,
        u: &PlantInput,
        h: f64,
        first: Option<&FirstStage>,
    ) {
        let mut unused = PlantState::default();
        self.rk4_keeping::<false>(mp, t, s, trig, u, h, first, &mut unused);
    }

    /// [`Plant::rk4_in_place`] that also writes the slope at the step's start into `slope`
    /// (its first stage: the start of the step's dense output, [`dense`]; the rigid body's, and
    /// the effect states' when effects carry states; its other parts are left as they are).
    /// The state is the same, bit for bit.
    #[allow(clippy::too_many_arguments)]
    pub fn rk4_in_place_with_slope(
        &self,
        mp: &MassProps,
        t: f64,
        s: &mut PlantState,
        trig: &Trig,
        u: &PlantInput,
        h: f64,
        first: Option<&FirstStage>,
        slope: &mut PlantState,
    ) {
        self.rk4_keeping::<true>(mp, t, s, trig, u, h, first, slope);
    }

    /// The slope of the plant state at `s` (time `t`, sines and cosines `trig`) under the held
    /// input `u`, from the loads `kept` there when [`Plant::specific_force_keeping`] kept them
    /// (no user effect): the end of an RK4 step's dense output. The actuator part is zero (the
    /// dense output takes the thrusts from their exact solution).
    pub fn slope(
        &self,
        mp: &MassProps,
        t: f64,
        s: &PlantState,
        trig: &Trig,
        u: &PlantInput,
        kept: Option<&FirstStage>,
    ) -> PlantState {
        match kept {
            Some(f) => {
                let loads = Loads {
                    force: f.force,
                    moment: f.moment,
                    ..Loads::default()
                };
                PlantState {
                    body: self
                        .body
                        .derivative(mp, &s.body, trig, &trig.rotation(), &loads),
                    ..PlantState::default()
                }
            }
            None => {
                let delivered = self.delivered(s, &u.command);
                PlantState {
                    actuators: ActuatorState::default(),
                    ..self.derivative_at(mp, t, s, trig, u, &delivered)
                }
            }
        }
    }

    /// The RK4 step of [`Plant::rk4_in_place`]; with `KEEP`, its first stage's slope written
    /// into `slope`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn rk4_keeping<const KEEP: bool>(
        &self,
        mp: &MassProps,
        t: f64,
        s: &mut PlantState,
        trig: &Trig,
        u: &PlantInput,
        h: f64,
        first: Option<&FirstStage>,
        slope: &mut PlantState,
    ) {
        if self.actuators.is_identity() {
            // Thrust = command over the whole sub-step, as before the slot had dynamics.
            let c = &u.command;
            self.rk4_on::<KEEP>(mp, t, s, trig, u, h, [c; 4], first, slope);
            s.actuators.thrust = c.0;
        } else {
            // The delivered thrusts at the stage instants: the actuators' exact solution.
            let path = self.actuators.path(&s.actuators, &u.command, h);
            let p = &path.stages;
            let thrusts = [&p[0], &p[1], &p[1], &p[2]];
            self.rk4_on::<KEEP>(mp, t, s, trig, u, h, thrusts, first, slope);
            s.actuators = path.end;
        }
    }

    /// One RK4 step of the rigid body and the effect states of `s`, in place, with the
    /// delivered thrusts of each stage given (the actuator state is left as it is).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn rk4_on<const KEEP: bool>(
        &self,
        mp: &MassProps,
        t: f64,
        s: &mut PlantState,
        trig: &Trig,
        u: &PlantInput,
        h: f64,
        thrusts: [&Thrusts; 4],
        first: Option<&FirstStage>,
        slope: &mut PlantState,
    ) {
        // The stages' sines and cosines three at a time (`Trig::of`'s numbers).
        let stage_trig = |stage: usize, x: &State| {
            if stage == 0 {
                *trig
            } else {
                sincos::trig_of(x)
            }
        };
        if self.user.is_empty() {
            // The first stage's loads, when the previous sub-step's end computed them for the
            // same wind and thrusts.
            let kept = first.filter(|f| f.wind == u.wind && f.thrusts == *thrusts[0]);
            // The hot path: only the rigid body moves (copying the unused effect-state storage
            // through every stage cost a third of the loop).
            s.body = state::rk4(&s.body, h, |_, x, stage| {
                let d = match (stage, kept) {
                    (0, Some(f)) => {
                        let loads = Loads {
                            force: f.force,
                            moment: f.moment,
                            ..Loads::default()
                        };
                        self.body.derivative(mp, x, trig, &trig.rotation(), &loads)
                    }
                    _ => self.core_derivative(mp, x, &stage_trig(stage, x), u, thrusts[stage]),
                };
                if KEEP && stage == 0 {
                    slope.body = d;
                }
                d
            });
        } else {
            let end = state::rk4(&*s, h, |dt, x, stage| {
                let d = self.derivative_at(
                    mp,
                    t + dt,
                    x,
                    &stage_trig(stage, &x.body),
                    u,
                    thrusts[stage],
                );
                if KEEP && stage == 0 {
                    *slope = PlantState {
                        actuators: ActuatorState::default(),
                        ..d
                    };
                }
                d
            });
            s.body = end.body;
            s.effects = end.effects;
        }
    }

    /// Check a freshly integrated state: finite, and pitch away from ±90 deg.
    pub fn check(&self, s: &PlantState, t: f64) -> Result<(), PlantError> {
        RigidBody::check(&s.body, t)?;
        if let Some(field) = s.actuators.first_non_finite() {
            return Err(PlantError::NonFinite { t, field });
        }
        if !self.user.is_empty() {
            let v = s.effects.as_slice();
            for r in &self.user {
                let names = r.effect.state_names();
                for (i, name) in names.iter().enumerate() {
                    if !v[r.offset + i].is_finite() {
                        return Err(PlantError::NonFinite { t, field: name });
                    }
                }
            }
        }
        Ok(())
    }

    /// Integrate over `duration` from `t = 0` in `n` equal RK4 sub-steps with the input held
    /// (used by tests and by callers that do not need the wind advanced between sub-steps).
    pub fn integrate(
        &self,
        mp: &MassProps,
        s: &PlantState,
        u: &PlantInput,
        duration: f64,
        n: usize,
    ) -> PlantState {
        let h = duration / n as f64;
        let mut out = *s;
        for i in 0..n {
            out = self.rk4(mp, i as f64 * h, &out, u, h);
        }
        out
    }

    /// Report every plant parameter as `(key, value)`: the integrator's, each effect's, and
    /// `effect.<name>.<key>` for the user effects.
    pub fn visit_params(&self, visit: &mut dyn FnMut(&str, f64)) {
        visit("substeps", self.config.substeps as f64);
        if let Some(n) = self.config.rk4_substeps {
            visit("rk4_substeps", n as f64);
        }
        self.actuators.visit_params(visit);
        self.rotors.visit_params(visit);
        self.drag.visit_params(visit);
        self.body.visit_params(visit);
        for r in &self.user {
            let name = r.effect.name().to_string();
            r.effect
                .visit_params(&mut |k, v| visit(&format!("effect.{name}.{k}"), v));
        }
    }
}
