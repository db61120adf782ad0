//! The closed loop. A [`Simulation`] is a validated scenario made ready to fly (plant,
//! reference (generated as a run goes), initial state, wind): immutable, shareable between threads. An
//! [`Episode`] is one run of it, stepped one control period at a time ([`episode`]); it owns
//! the clock (Drake's rule: nothing else keeps time). [`Simulation::run`] is the loop over that
//! step with a [`Controller`], reporting each step to an [`Observer`].
//!
//! Each control step: due mass and rotor-fault events, the estimate the controller receives
//! ([`estimation`]: truth, noisy truth, or the EKF on the simulated sensors), the controller's
//! thrusts for the reference window `k, k+1, k+2`, the flight software's limits, the transport
//! delay and the plant's limits, RK4 in sub-steps with the command held (turbulence held over
//! the period, mean wind and gusts per sub-step, the thrusts on the actuators' exact solution),
//! the sensors sampled at their sub-step instants and fed to the estimator, the turbulence
//! advanced, the new state checked. The loop itself does not allocate.

pub mod cancel;
pub mod episode;
pub mod estimation;
pub mod observer;
pub(crate) mod period;
pub mod single;

pub use cancel::{Cancel, Cancelled};
pub use episode::{Episode, EpisodeError, Observation, Status, Transition};
pub use estimation::{EstimatorKind, OnBoardFilter};
pub use observer::{NullObserver, Observer, StepRecord};

use crate::controllers::{self, BoxedController, ControllerModel, ControllerSpec};
use crate::error::ConfigError;
use crate::metrics::MetricsReport;
use crate::plant::{Effect, Plant, PlantInput};
use crate::scenario::Scenario;
use crate::sensors::Sensors;
use crate::trajectory::Reference;
use crate::wind::Wind;
use nalgebra::Vector3;
use neuroquad_core::model::Trig;
use neuroquad_core::params::Params;
use neuroquad_core::reference::RefPoint;
use neuroquad_core::state::State;
use neuroquad_core::Controller;
use std::sync::Arc;
use std::time::Instant;

/// Telemetry signals a controller may expose; the loop keeps them in a fixed buffer so it does
/// not allocate. Further signals are not recorded.
pub const MAX_TELEMETRY: usize = 256;

/// Where the time of a run went, s (wall clock).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct CostSplit {
    /// [`Episode::step`]: integrating the truth plant (RK4 sub-steps, wind, checks) and the
    /// step's bookkeeping (limits, metrics, mass events, the next measurement).
    pub plant_s: f64,
    /// Inside `Controller::step` (identifier + control law + mixer).
    pub controller_s: f64,
    /// Everything else: the observation, telemetry, the record, the observer.
    pub other_s: f64,
}

/// How a run ended.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The metrics over the steps that were flown.
    pub metrics: MetricsReport,
    /// True when every step was flown.
    pub completed: bool,
    /// Why the run stopped early, if it did.
    pub error: Option<String>,
    /// Control steps flown.
    pub steps: usize,
    /// Simulated time flown, s.
    pub sim_s: f64,
    /// Wall-clock time of the loop, s.
    pub wall_s: f64,
    /// Where the wall time went.
    pub cost: CostSplit,
}

/// Split a run's seed into independent streams (wind, sensors, controller initial values), so
/// turning one source on or off does not change the others' numbers. SplitMix64.
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed a run seeded `seed` draws its controller's random initial values from (the
/// [`stream::CONTROLLER`] stream): what [`Simulation::controller_seeded`] passes to
/// [`controllers::resolve`], so a controller built outside a run matches the run's.
pub fn controller_seed(seed: u64) -> u64 {
    derive_seed(seed, stream::CONTROLLER)
}

/// Seed streams.
pub mod stream {
    /// Turbulence.
    pub const WIND: u64 = 1;
    /// Sensor noise.
    pub const SENSORS: u64 = 2;
    /// Controller initial values (RHONN weights).
    pub const CONTROLLER: u64 = 3;
    /// The IMU (turn-on biases, white noise, bias random walks).
    pub const IMU: u64 = 4;
    /// Position-frame noise.
    pub const POSITION: u64 = 5;
    /// Mocap attitude-fix noise.
    pub const ATTITUDE_FIX: u64 = 6;
    /// Which position frames are lost.
    pub const DROPOUT: u64 = 7;
    /// The learning task's randomised start and vehicle (`env::task::Randomization`).
    pub const TASK: u64 = 8;
    /// The IMU's white noise during the pre-flight alignment (`[estimator] alignment_s`).
    pub const ALIGNMENT: u64 = 9;
}

/// A validated scenario made ready to fly: plant, reference, initial state, wind.
/// Immutable once built (share it with `&` or `Arc`); each run is an [`Episode`].
///
/// ```
/// use neuroquad_sim::runner::NullObserver;
/// use neuroquad_sim::scenario::builtin;
/// use neuroquad_sim::Simulation;
///
/// let mut sc = builtin("rossler").unwrap().unwrap();
/// sc.duration_s = 30.0;
/// sc.events.clear(); // its payload steps (400 s, 1200 s) are after the end: refused
/// let sim = Simulation::new(sc).unwrap();
/// let mut ctrl = sim.controller(None).unwrap(); // the scenario's own: neural-smc
/// let out = sim.run(ctrl.as_mut(), &mut NullObserver);
/// assert!(out.completed && out.steps == 1500);
/// assert!(out.metrics.pos_rmse_m < 0.01, "{}", out.metrics.pos_rmse_m);
/// ```
#[derive(Debug, Clone)]
pub struct Simulation {
    pub(crate) scenario: Scenario,
    pub(crate) params: Params,
    pub(crate) plant: Plant,
    pub(crate) reference: Reference,
    pub(crate) initial: State,
    /// The wind at t = 0, seeded from the scenario's seed; each episode reseeds a copy.
    pub(crate) wind: Wind,
    pub(crate) steps: usize,
    /// What the controllers believe.
    pub(crate) model: ControllerModel,
    /// The simulated sensors.
    pub(crate) sensors: Sensors,
    /// What the controller receives.
    pub(crate) estimator: EstimatorKind,
    /// The filter every episode starts from (`ekf` and `ekf-horizon` only).
    pub(crate) ekf: Option<estimation::OnBoardFilter>,
}

impl Simulation {
    /// Validate the scenario and prepare the reference (one streaming pass: peaks, checks).
    pub fn new(scenario: Scenario) -> Result<Self, ConfigError> {
        scenario.validate()?;
        let params = scenario.params();
        let steps = scenario.steps();
        let ts = params.ts;
        let start = scenario.trajectory.start_point(ts);
        let off = Vector3::from(scenario.initial.offset_m);
        let start = RefPoint::hold(
            start.pos + off,
            start.yaw + scenario.initial.yaw_offset_deg.to_radians(),
        );
        let reference = Reference::new(&scenario.trajectory, ts, steps, &start)
            .map_err(|e| e.within("trajectory"))?;
        let wind = Wind::new(&scenario.wind, derive_seed(scenario.seed, stream::WIND))
            .map_err(|e| e.within("wind"))?;
        let plant = Plant::new(params, scenario.plant.clone())
            .map_err(|e| e.within("plant"))?
            .with_actuators(&scenario.actuators)
            .map_err(|e| e.within("actuators"))?;
        let sensors = scenario
            .sensors
            .build(ts, scenario.plant.substeps)
            .map_err(|e| e.within("sensors"))?;
        let estimator = scenario.estimator_kind();
        let initial = State::at_rest(start.pos, start.yaw);
        let ekf = estimation::ekf_template(
            &scenario.estimator,
            estimator,
            &sensors,
            params.gravity,
            &initial,
        )?;
        Ok(Simulation {
            model: scenario.controller_model(),
            sensors,
            estimator,
            ekf,
            initial,
            wind,
            params,
            plant,
            reference,
            steps,
            scenario,
        })
    }

    /// The same simulation with a user effect added to the truth plant (after the built-in
    /// effects and those added before). See [`crate::plant::effect`].
    pub fn with_effect(mut self, effect: impl Effect + 'static) -> Result<Self, ConfigError> {
        self.plant = self.plant.with_effect(Arc::new(effect))?;
        Ok(self)
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The true vehicle's parameters (`[airframe]`: what the plant flies).
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// What the controllers believe (`[controller.model]` over the truth); they are built with
    /// its parameters.
    pub fn controller_model(&self) -> &ControllerModel {
        &self.model
    }

    /// The simulated sensors.
    pub fn sensors(&self) -> &Sensors {
        &self.sensors
    }

    /// What the controller receives (`[estimator] kind`, resolved).
    pub fn estimator_kind(&self) -> EstimatorKind {
        self.estimator
    }

    /// The truth plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The reference (samples generated on demand; see [`Reference`]).
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// The rigid-body state every episode starts from (at rest on the reference's start).
    pub fn initial_state(&self) -> &State {
        &self.initial
    }

    /// Number of control steps.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The period of the reference path, s, for per-lap metrics (`None`: it does not repeat).
    pub fn lap_period(&self) -> Option<f64> {
        self.scenario.trajectory.path.period_s()
    }

    /// A fresh episode seeded from the scenario's seed (what [`Simulation::run`] flies).
    pub fn episode(&self) -> Episode<&Simulation> {
        Episode::new(self, self.scenario.seed)
    }

    /// A fresh episode seeded from `seed`.
    pub fn episode_seeded(&self, seed: u64) -> Episode<&Simulation> {
        Episode::new(self, seed)
    }

    /// The name of the controller that flies: `override_name`, else the scenario's
    /// `[controller] name`, else [`controllers::DEFAULT`].
    pub fn controller_name<'a>(&'a self, override_name: Option<&'a str>) -> &'a str {
        override_name
            .or(self.scenario.controller.name.as_deref())
            .unwrap_or(controllers::DEFAULT)
    }

    /// The resolved configuration of the controller `override_name` (or the scenario's own),
    /// from the scenario's `[controller]` tables, seeded from the scenario's seed.
    pub fn controller_spec(
        &self,
        override_name: Option<&str>,
    ) -> Result<ControllerSpec, ConfigError> {
        self.controller_spec_seeded(override_name, self.scenario.seed)
    }

    /// [`Simulation::controller_spec`] with the controller's random initial values drawn from
    /// `seed` (the run's seed: the same as [`Episode::seed`]).
    pub fn controller_spec_seeded(
        &self,
        override_name: Option<&str>,
        seed: u64,
    ) -> Result<ControllerSpec, ConfigError> {
        controllers::resolve(
            self.controller_name(override_name),
            &self.scenario.controller,
            &self.model,
            controller_seed(seed),
        )
    }

    /// The controller this scenario names (or `override_name`), configured by its
    /// `[controller]` tables and seeded from the scenario's seed.
    pub fn controller(&self, override_name: Option<&str>) -> Result<BoxedController, ConfigError> {
        self.controller_seeded(override_name, self.scenario.seed)
    }

    /// [`Simulation::controller`] seeded from `seed` (pair it with
    /// [`Simulation::episode_seeded`] or [`Episode::reset`] with the same seed).
    pub fn controller_seeded(
        &self,
        override_name: Option<&str>,
        seed: u64,
    ) -> Result<BoxedController, ConfigError> {
        Ok(self
            .controller_spec_seeded(override_name, seed)?
            .build_in(self.model.params, self.scenario.controller.precision))
    }

    /// Fly the whole scenario with `controller`, reporting each step to `observer`: a loop of
    /// [`Episode::observation`] → `Controller::step_measured` (with
    /// [`Episode::measurements`]) → [`Episode::step_command`].
    pub fn run(&self, controller: &mut dyn Controller, observer: &mut dyn Observer) -> RunOutcome {
        match self.run_cancellable(controller, observer, &Cancel::NEVER) {
            Ok(outcome) => outcome,
            Err(Cancelled) => unreachable!("Cancel::NEVER is never raised"),
        }
    }

    /// [`Simulation::run`], polling `cancel` every [`cancel::POLL_STEPS`] steps (from the first):
    /// `Err(Cancelled)` once it is raised. Not cancelled, the run is the same as `run`'s.
    pub fn run_cancellable(
        &self,
        controller: &mut dyn Controller,
        observer: &mut dyn Observer,
        cancel: &Cancel,
    ) -> Result<RunOutcome, Cancelled> {
        let wall = Instant::now();
        let mut ep = self.episode();

        let signals = controller.signals();
        let mut telemetry = [0.0f64; MAX_TELEMETRY];
        let n_tel = signals.len().min(MAX_TELEMETRY);
        // The observer sees exactly the signals that are recorded, so names and values line up.
        observer.on_start(&signals[..n_tel]);
        let recording = observer.wants_steps();
        let mut cost = CostSplit::default();

        let mut t0 = Instant::now();
        let mut readings = Default::default();
        // One transition written in place every period (see `Episode::step_command_into`).
        let mut tr = episode::Transition::empty();
        while ep.is_running() {
            if ep.k().is_multiple_of(cancel::POLL_STEPS) {
                cancel.check()?;
            }
            // The controller's view is borrowed; only the estimate is kept for the record.
            let estimate = *ep.observed().0;
            if recording {
                readings = *ep.readings();
            }
            let t1 = Instant::now();
            let (state, reference, applied) = ep.observed();
            let cmd = controller.step_measured(ep.measurements(), state, reference, applied);
            let t2 = Instant::now();
            cost.controller_s += (t2 - t1).as_secs_f64();
            let cmd = match cmd {
                Ok(c) => c,
                Err(e) => {
                    let t = ep.t();
                    ep.abort(format!("controller refused at t = {t:.3} s: {e}"));
                    break;
                }
            };
            if ep
                .step_command_into(&cmd, controller.predicted_next(), &mut tr)
                .is_err()
            {
                break;
            }
            let t3 = Instant::now();
            cost.plant_s += (t3 - t2).as_secs_f64();
            if recording {
                let loads = self.plant.loads(
                    tr.t,
                    &tr.state,
                    &PlantInput {
                        command: tr.command,
                        wind: tr.wind_inertial,
                    },
                );
                controller.telemetry(&mut telemetry[..n_tel]);
                observer.on_step(&StepRecord {
                    k: tr.k,
                    t: tr.t,
                    state: &tr.state.body,
                    plant: &tr.state,
                    reference: &tr.reference,
                    estimate: &estimate,
                    readings: &readings,
                    thrusts: &tr.delivered,
                    requested: &tr.requested,
                    command: &tr.command,
                    saturated: tr.saturated,
                    mass: tr.mass,
                    wind_inertial: tr.wind_inertial,
                    wind_body: loads.wind_body,
                    flap: loads.flap,
                    telemetry: &telemetry[..n_tel],
                    predicted: tr.predicted.as_ref(),
                });
            }
            let t4 = Instant::now();
            cost.other_s += (t1 - t0).as_secs_f64() + (t4 - t3).as_secs_f64();
            t0 = t4;
        }
        Ok(RunOutcome {
            wall_s: wall.elapsed().as_secs_f64(),
            cost,
            ..ep.into_outcome()
        })
    }

    /// The cosine `cos(phi) cos(theta)` at or above which [`Simulation::lost_with`] takes a
    /// tilt as within `[limits] max_tilt_deg` without the exact test: the limit's cosine plus
    /// a margin of 1e-9, as the learning task's own tilt test does
    /// (`env::Limits::tilt_shortcut`, whose test shows the answers agree).
    pub(crate) fn tilt_shortcut(&self) -> f64 {
        tilt_shortcut(self.scenario.limits.max_tilt_deg)
    }

    /// Whether the vehicle is lost (flipped or flown away) per the scenario's `[limits]`. With
    /// `trig`, the sines and cosines of `x`'s attitude (the integrator's) and the shortcut of
    /// [`Simulation::tilt_shortcut`], a tilt whose cosine is clearly above the limit's is
    /// within it and the exact test runs only near the limit: the same answer either way.
    #[inline]
    pub(crate) fn lost_with(
        &self,
        x: &State,
        trig: Option<(&Trig, f64)>,
        r: &RefPoint,
        t: f64,
    ) -> Option<String> {
        let lim = &self.scenario.limits;
        let clearly_upright = trig.is_some_and(|(g, shortcut)| g.cf * g.ct >= shortcut);
        if !clearly_upright {
            let tilt = (x.phi.cos() * x.theta.cos())
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            if tilt > lim.max_tilt_deg {
                return Some(format!(
                    "vehicle lost at t = {t:.3} s: tilt {tilt:.1} deg exceeds limits.max_tilt_deg = {}",
                    lim.max_tilt_deg
                ));
            }
        }
        let e = (x.position() - r.pos).norm();
        if e > lim.max_position_error_m {
            return Some(format!(
                "vehicle lost at t = {t:.3} s: {e:.2} m from the reference exceeds limits.max_position_error_m = {}",
                lim.max_position_error_m
            ));
        }
        None
    }
}

/// The cosine `cos(phi) cos(theta)` at or above which a tilt is within `max_tilt_deg` without
/// the exact test: the limit's cosine plus a margin of 1e-9 (a tilt of at least 1e-9 rad),
/// where the integrator's and `libm`'s trig differ by a few 1e-16. One definition for the
/// runner's lost test and the learning task's.
pub(crate) fn tilt_shortcut(max_tilt_deg: f64) -> f64 {
    max_tilt_deg.to_radians().cos() + 1e-9
}

/// Roll angles at and around the tilt limit `edge` (rad) that the shortcut's tests try: zero
/// of both signs, inside, at and beyond the edge, and 64 ulp either side of it.
#[cfg(test)]
pub(crate) fn tilt_edge_angles(edge: f64) -> Vec<f64> {
    let mut angles = vec![0.0, -0.0, 0.3 * edge, edge, -edge, 1.5 * edge];
    let (mut a, mut b) = (edge, edge);
    for _ in 0..64 {
        a = f64::from_bits(a.to_bits() + 1);
        b = f64::from_bits(b.to_bits() - 1);
        angles.extend([a, b, -a, -b, edge * (1.0 - 1e-10), edge * (1.0 + 1e-10)]);
    }
    angles
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::sincos;
    use crate::scenario::builtin;

    /// The lost test's shortcut through the sines and cosines (the integrator's and the
    /// core's) gives the exact test's answer, right at the limit too (angles a few ulp either
    /// side of it).
    #[test]
    fn the_lost_tests_tilt_shortcut_answers_as_the_exact_test() {
        for max in [1e-6, 0.5, 30.0, 60.0, 89.0, 90.0, 180.0] {
            let mut sc = builtin("circle_wind").unwrap().unwrap();
            sc.limits.max_tilt_deg = max;
            let Ok(sim) = Simulation::new(sc) else {
                continue;
            };
            let shortcut = sim.tilt_shortcut();
            let r = RefPoint::default();
            let edge = max.to_radians();
            for &phi in &super::tilt_edge_angles(edge) {
                for &theta in &[0.0, 1e-12, -1e-9, 0.25 * edge] {
                    let x = State {
                        phi,
                        theta,
                        ..State::default()
                    };
                    let exact = sim.lost_with(&x, None, &r, 1.0);
                    for trig in [Trig::of(&x), sincos::trig_of(&x)] {
                        let quick = sim.lost_with(&x, Some((&trig, shortcut)), &r, 1.0);
                        assert_eq!(quick, exact, "max {max} deg, phi {phi:e}, theta {theta:e}");
                    }
                }
            }
        }
    }
}
