//! The actuator slot: what the rotors deliver, given what the flight software sent
//! (`[actuators]`; equations and discretisation in `docs/src/design/actuators-sensors.md`).
//!
//! Three stages, all here so that actuator dynamics stay in one room:
//!
//! 1. **Transport delay** ([`InFlight`], once per control period): the command the flight
//!    software sends at step `k` reaches the motors at step `k + d` (`delay_steps = d`, whole
//!    control periods: the time a real stack spends between its output and the ESC — bus,
//!    ESC update, motor controller). Before the first `d` steps the motors hold the command in
//!    flight at `t = 0`, the hover thrust of the trimmed start.
//! 2. **Limits** ([`Actuators::limit`]): each command clamped to `[0, Tmax]` of the true vehicle
//!    (rotors do not reverse; NaN becomes 0).
//! 3. **Motor-rotor dynamics** ([`ThrustPath`], per RK4 sub-step): each rotor's thrust `T`
//!    follows its held command `c` through a first-order lag
//!    `T' = (c − T)/τ` (`τ = time_constant_s` rising, `time_constant_down_s` falling), bounded
//!    in slope by `|T'| <= r` (`rate_limit_n_s`). For a held command this has a closed form, so
//!    the thrust is never integrated by RK4: [`ThrustPath`] evaluates the exact solution
//!    `T(t) = c + (T0 − c) e^{−(t − t0)/τ}` (with its linear, slew-limited start when `r` binds)
//!    at the stage instants `0, h/2, h` of each sub-step, the rigid body's RK4 sees those exact
//!    values as a known input, and the thrust at the end of the sub-step is exact to rounding.
//!    RK4 stays fourth order for a smooth input evaluated at its stage times; a slew limit that
//!    stops binding inside a sub-step puts a kink in `T''` there (one sub-step of third-order
//!    local error). Rotor faults scale the delivered thrust: rotor `i` delivers
//!    `η_i T_i` (`η = 0`: rotor lost, its thrust and reaction torque vanish at once).
//!
//! With none of these set the slot is the identity with the limits, as it was: delivered =
//! command, held over the period, bit for bit.
//!
//! What this does not model: the rotor-speed dynamics behind the thrust lag (a first-order lag
//! on rotor speed `ω` is the same lag on thrust `T ∝ ω²` to first order), ESC non-linearity,
//! thrust loss with battery voltage, motor saturation other than `[0, Tmax]`, jitter in the
//! transport delay.

use crate::error::ConfigError;
use crate::scenario::keys;
use neuroquad_core::params::Params;
use neuroquad_core::state::Thrusts;
use serde::Deserialize;

/// Most whole control periods of transport delay (`actuators.delay_steps`).
pub const MAX_DELAY_STEPS: usize = 32;

/// Most rotor faults one scenario may list.
pub const MAX_FAULTS: usize = 64;

/// The `[actuators]` section: motor-rotor dynamics, transport delay and rotor faults. Every key
/// is optional; an empty section is the instantaneous, delay-free actuator of the paper.
///
/// ```toml
/// [actuators]
/// time_constant_s = 0.05        # first-order thrust lag (0: thrust follows the command)
/// time_constant_down_s = 0.08   # falling thrust (default: time_constant_s)
/// rate_limit_n_s = 200.0        # largest |dT/dt| per rotor (default: none)
/// delay_steps = 1               # whole control periods between the output and the motors
/// [[actuators.faults]]
/// rotor = 2                     # 1..4
/// t_s = 30.0
/// efficiency = 0.0              # fraction of its thrust the rotor still gives (0: lost)
/// ```
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorConfig {
    /// Time constant of the first-order thrust lag, s (0: no lag).
    pub time_constant_s: f64,
    /// Time constant while the thrust falls, s (default: `time_constant_s`).
    pub time_constant_down_s: Option<f64>,
    /// Largest rate of change of each rotor's thrust, N/s (default: unlimited).
    pub rate_limit_n_s: Option<f64>,
    /// Transport delay, whole control periods (0..=[`MAX_DELAY_STEPS`]).
    pub delay_steps: usize,
    /// Rotor faults, in time order.
    pub faults: Vec<RotorFault>,
}

/// A rotor fault: from the first control instant at or after `t_s`, rotor `rotor` delivers
/// `efficiency` times the thrust its motor produces (a damaged or lost propeller).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorFault {
    /// Which rotor, 1..=4 (1 on `+b1`, 2 on `−b1`, 3 on `+b2`, 4 on `−b2`).
    pub rotor: usize,
    /// When, s.
    pub t_s: f64,
    /// Fraction of its thrust the rotor still gives, in `[0, 1]` (0: lost).
    pub efficiency: f64,
}

impl ActuatorConfig {
    /// The falling time constant in use, s.
    pub fn time_constant_down(&self) -> f64 {
        self.time_constant_down_s.unwrap_or(self.time_constant_s)
    }

    /// True when the thrust does not follow the command instantly (a lag or a slew limit).
    pub fn has_dynamics(&self) -> bool {
        self.time_constant_s > 0.0
            || self.time_constant_down() > 0.0
            || self.rate_limit_n_s.is_some()
    }

    /// Check every key against its range (`scenario::KEYS`) and the faults' order and number
    /// (`faults[i].t_s` before the end of the run is the scenario's check, which knows the
    /// duration); errors name the key relative to `[actuators]` (`faults[1].rotor`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let check = |key: &str, v: f64| keys::check("actuators", key, v);
        check("time_constant_s", self.time_constant_s)?;
        if let Some(v) = self.time_constant_down_s {
            check("time_constant_down_s", v)?;
        }
        if let Some(v) = self.rate_limit_n_s {
            check("rate_limit_n_s", v)?;
        }
        if self.faults.len() > MAX_FAULTS {
            return Err(ConfigError::new(
                "faults",
                format!("at most {MAX_FAULTS} faults (got {})", self.faults.len()),
            ));
        }
        keys::check_whole("actuators", "delay_steps", self.delay_steps)?;
        let mut last = f64::NEG_INFINITY;
        for (i, f) in self.faults.iter().enumerate() {
            let key = |k: &str| format!("faults[{i}].{k}");
            keys::check_whole("actuators", &key("rotor"), f.rotor)?;
            check(&key("t_s"), f.t_s)?;
            check(&key("efficiency"), f.efficiency)?;
            if f.t_s < last {
                return Err(ConfigError::new(key("t_s"), "faults must be in time order"));
            }
            last = f.t_s;
        }
        Ok(())
    }
}

/// The actuators' part of the plant state: each motor's thrust (the lag's state) and each
/// rotor's efficiency. Neither is integrated by RK4: the thrust follows its exact solution over
/// each sub-step ([`ThrustPath`]), the efficiency changes only at fault events.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorState {
    /// The thrust each motor-rotor produces when healthy, N (without dynamics: the command of
    /// the period).
    pub thrust: [f64; 4],
    /// The fraction of it each rotor delivers (1 healthy, 0 lost).
    pub efficiency: [f64; 4],
}

impl Default for ActuatorState {
    fn default() -> Self {
        ActuatorState {
            thrust: [0.0; 4],
            efficiency: [1.0; 4],
        }
    }
}

impl ActuatorState {
    /// An RK4 stage leaves the actuator state as it is (the sub-step's exact solution replaces it
    /// at the end).
    #[inline]
    pub fn add_scaled(&self, _h: f64, _d: &ActuatorState) -> ActuatorState {
        *self
    }

    /// As [`ActuatorState::add_scaled`]: not integrated by RK4.
    #[inline]
    pub fn rk4_combine(&self, _h6: f64, _k: [&ActuatorState; 4]) -> ActuatorState {
        *self
    }

    /// The first non-finite component, by name.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        const NAMES: [&str; 4] = ["T1", "T2", "T3", "T4"];
        if neuroquad_core::math::all_finite(&self.thrust) {
            return None;
        }
        self.thrust
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| NAMES[i])
    }
}

/// The commands in flight between the flight software and the motors: a fixed ring of
/// `delay_steps` commands (no heap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InFlight {
    buf: [Thrusts; MAX_DELAY_STEPS],
    len: usize,
    head: usize,
}

impl InFlight {
    /// `len` commands in flight, all `fill` (what was sent before `t = 0`).
    pub fn new(len: usize, fill: Thrusts) -> Self {
        InFlight {
            buf: [fill; MAX_DELAY_STEPS],
            len: len.min(MAX_DELAY_STEPS),
            head: 0,
        }
    }

    /// Send `sent`; returns the command that reaches the motors now (`sent` itself without
    /// delay, else the one sent `len` periods ago).
    #[inline]
    pub fn pass(&mut self, sent: &Thrusts) -> Thrusts {
        if self.len == 0 {
            return *sent;
        }
        let out = self.buf[self.head];
        self.buf[self.head] = *sent;
        self.head = (self.head + 1) % self.len;
        out
    }

    /// The commands in flight, oldest (next to arrive) first.
    pub fn pending(&self) -> impl Iterator<Item = &Thrusts> + '_ {
        (0..self.len).map(move |i| &self.buf[(self.head + i) % self.len])
    }
}

/// The first-order lag with its optional slew limit (present when the actuators have dynamics).
#[derive(Debug, Clone, PartialEq)]
struct Lag {
    tau_up: f64,
    tau_down: f64,
    /// Largest |dT/dt|, N/s (infinite: none).
    rate: f64,
    /// The sub-step the cached factors are for, s.
    h: f64,
    /// `[e^{−h/(2τ)}, e^{−h/τ}]` rising and falling (0 for τ = 0).
    up: [f64; 2],
    down: [f64; 2],
    /// `[e^{−j h/(n τ)}]` rising and falling for `j = 0..n`, the sensors' sub-step instants
    /// inside an RK4 step of `n` sub-steps (empty: one sub-step per RK4 step).
    grid: Vec<[f64; 2]>,
}

fn decay(h: f64, tau: f64) -> [f64; 2] {
    if tau > 0.0 {
        [(-0.5 * h / tau).exp(), (-h / tau).exp()]
    } else {
        [0.0, 0.0]
    }
}

impl Lag {
    /// The motor thrust `dt` after `t0` under the held command `c`, exactly (see the module doc;
    /// `dt = h/2` and `h` use the cached exponentials).
    #[inline]
    fn at(&self, t0: f64, c: f64, dt: f64, h: f64, stage: usize) -> f64 {
        let e0 = c - t0;
        let rising = e0 >= 0.0;
        let tau = if rising { self.tau_up } else { self.tau_down };
        let s = if rising { 1.0 } else { -1.0 };
        if self.rate.is_finite() {
            // Slew-limited while |c − T| / τ > r, i.e. until |c − T| = r τ.
            let knee = self.rate * tau;
            let excess = e0.abs() - knee;
            if excess > 0.0 {
                let t1 = excess / self.rate;
                if dt <= t1 {
                    return t0 + s * self.rate * dt;
                }
                return if tau > 0.0 {
                    c - s * knee * (-(dt - t1) / tau).exp()
                } else {
                    c
                };
            }
        }
        if tau <= 0.0 {
            return c;
        }
        let f = if h == self.h {
            let cached = if rising { &self.up } else { &self.down };
            match stage {
                0 => 1.0,
                1 => cached[0],
                _ => cached[1],
            }
        } else {
            (-dt / tau).exp()
        };
        c + (t0 - c) * f
    }

    /// The cached `[rising, falling]` factors of the instant `j` of `n` sub-steps into an RK4
    /// step, when the lag is neither slew-limited nor instantaneous (else [`Lag::at_grid`]).
    #[inline]
    fn grid_factors(&self, j: usize) -> Option<&[f64; 2]> {
        let cached = !self.rate.is_finite() && self.tau_up > 0.0 && self.tau_down > 0.0;
        self.grid.get(j).filter(|_| cached)
    }

    /// [`Lag::at`] at the instant `j` of `n` sub-steps into an RK4 step (the dense output's
    /// sample instants) from the factors `cached` of [`Lag::grid_factors`], or computed.
    #[inline]
    fn at_grid(&self, t0: f64, c: f64, j: usize, cached: Option<&[f64; 2]>) -> f64 {
        match cached {
            Some(f) => c + (t0 - c) * f[usize::from(c - t0 < 0.0)],
            None => {
                let dt = j as f64 * self.h / self.grid.len() as f64;
                // A NaN sub-step equals no cached one, so the exponential is computed.
                self.at(t0, c, dt, f64::NAN, usize::MAX)
            }
        }
    }

    /// The right-hand side `T' = sat_r((c − T)/τ)` (τ = 0 without a slew limit has none: the
    /// thrust jumps).
    fn rate_of(&self, t: f64, c: f64) -> f64 {
        let e = c - t;
        let tau = if e >= 0.0 { self.tau_up } else { self.tau_down };
        let v = if tau > 0.0 {
            e / tau
        } else if e == 0.0 {
            0.0
        } else {
            e.signum() * f64::INFINITY
        };
        v.clamp(-self.rate, self.rate)
    }
}

/// The thrusts the rotors deliver over one RK4 sub-step of length `h` under a held command:
/// the exact solution at the stage instants `0, h/2, h` and the motor state at the end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustPath {
    /// Delivered thrusts at `t0`, `t0 + h/2`, `t0 + h`, N.
    pub stages: [Thrusts; 3],
    /// The actuator state at `t0 + h`.
    pub end: ActuatorState,
}

impl ThrustPath {
    /// The delivered thrusts at RK4 stage `stage` (0: start, 1 and 2: the middle, 3: the end).
    #[inline]
    pub fn at_stage(&self, stage: usize) -> &Thrusts {
        &self.stages[[0, 1, 1, 2][stage.min(3)]]
    }
}

/// The four motor-rotor actuators.
#[derive(Debug, Clone, PartialEq)]
pub struct Actuators {
    thrust_max: f64,
    lag: Option<Lag>,
    faulty: bool,
    config: ActuatorConfig,
}

impl Actuators {
    /// The actuators of the vehicle `params` (thrust limit `Tmax`) with the settings of `c`
    /// (validated here; errors name the key relative to `[actuators]`), their cached
    /// exponentials for the sub-step `h`.
    pub fn new(params: &Params, c: &ActuatorConfig, h: f64) -> Result<Self, ConfigError> {
        c.validate()?;
        let lag = c.has_dynamics().then(|| Lag {
            tau_up: c.time_constant_s,
            tau_down: c.time_constant_down(),
            rate: c.rate_limit_n_s.unwrap_or(f64::INFINITY),
            h,
            up: decay(h, c.time_constant_s),
            down: decay(h, c.time_constant_down()),
            grid: Vec::new(),
        });
        Ok(Actuators {
            thrust_max: params.thrust_max,
            lag,
            faulty: !c.faults.is_empty(),
            config: c.clone(),
        })
    }

    /// The same actuators with the exponentials of [`Actuators::state_at`] cached for RK4 steps
    /// of `n` sub-steps each (at most [`super::MAX_SUBSTEPS`]).
    pub fn with_grid(mut self, n: usize) -> Self {
        if let Some(lag) = &mut self.lag {
            let fine = lag.h / n.max(1) as f64;
            lag.grid = if n > 1 {
                (0..n)
                    .map(|j| {
                        let dt = j as f64 * fine;
                        let e = |tau: f64| if tau > 0.0 { (-dt / tau).exp() } else { 0.0 };
                        [e(lag.tau_up), e(lag.tau_down)]
                    })
                    .collect()
            } else {
                Vec::new()
            };
        }
        self
    }

    /// The settings.
    pub fn config(&self) -> &ActuatorConfig {
        &self.config
    }

    /// True when the rotors deliver the command exactly (no lag, no slew limit, no fault).
    #[inline]
    pub fn is_identity(&self) -> bool {
        self.lag.is_none() && !self.faulty
    }

    /// True when the thrust lags or slews (it is then a state of its own).
    pub fn has_dynamics(&self) -> bool {
        self.lag.is_some()
    }

    /// The state at the start of a run, the vehicle resting on the rotors' `hover` thrusts.
    pub fn initial_state(&self, hover: &Thrusts) -> ActuatorState {
        ActuatorState {
            thrust: hover.0,
            efficiency: [1.0; 4],
        }
    }

    /// The delay line at the start of a run: `delay_steps` copies of `hover` in flight.
    pub fn in_flight(&self, hover: &Thrusts) -> InFlight {
        InFlight::new(self.config.delay_steps, *hover)
    }

    /// Each thrust clamped to what a rotor can give, `[0, Tmax]` (NaN gives 0).
    pub fn limit(&self, t: &Thrusts) -> Thrusts {
        limit(t, self.thrust_max)
    }

    /// Once per control period: the flight software's `sent` command goes into the delay line;
    /// the one that reaches the motors comes out and is limited. Returns that command and
    /// whether the limits cut it.
    #[inline]
    pub fn command(&self, line: &mut InFlight, sent: &Thrusts) -> (Thrusts, bool) {
        let arriving = line.pass(sent);
        let command = self.limit(&arriving);
        (command, command != arriving)
    }

    /// Apply the faults due at the control instant `t` (`next` is the index of the first fault
    /// not applied yet).
    pub fn apply_faults(&self, state: &mut ActuatorState, next: &mut usize, t: f64) {
        while let Some(f) = self.config.faults.get(*next) {
            if f.t_s > t + 1e-9 {
                break;
            }
            state.efficiency[f.rotor - 1] = f.efficiency;
            *next += 1;
        }
    }

    /// The thrusts the rotors deliver in actuator state `state` under the held `command`.
    #[inline]
    pub fn delivered(&self, state: &ActuatorState, command: &Thrusts) -> Thrusts {
        let motor = if self.lag.is_some() {
            Thrusts(state.thrust)
        } else {
            *command
        };
        self.scaled(state, motor)
    }

    #[inline]
    fn scaled(&self, state: &ActuatorState, motor: Thrusts) -> Thrusts {
        if self.faulty {
            Thrusts(core::array::from_fn(|i| state.efficiency[i] * motor.0[i]))
        } else {
            motor
        }
    }

    /// The exact delivered thrusts over a sub-step of length `h` from `state` under the held
    /// `command` (see the module doc). Always inlined: once per RK4 step, in the loop that
    /// integrates a period.
    #[inline(always)]
    pub fn path(&self, state: &ActuatorState, command: &Thrusts, h: f64) -> ThrustPath {
        match &self.lag {
            None => {
                let d = self.scaled(state, *command);
                ThrustPath {
                    stages: [d; 3],
                    end: ActuatorState {
                        thrust: command.0,
                        efficiency: state.efficiency,
                    },
                }
            }
            Some(lag) => {
                let motor = |stage: usize, dt: f64| {
                    Thrusts(core::array::from_fn(|i| {
                        lag.at(state.thrust[i], command.0[i], dt, h, stage)
                    }))
                };
                let (m0, m1, m2) = (Thrusts(state.thrust), motor(1, 0.5 * h), motor(2, h));
                ThrustPath {
                    stages: [
                        self.scaled(state, m0),
                        self.scaled(state, m1),
                        self.scaled(state, m2),
                    ],
                    end: ActuatorState {
                        thrust: m2.0,
                        efficiency: state.efficiency,
                    },
                }
            }
        }
    }

    /// The actuator state at the sub-step instant `j` of an RK4 step from `state` under the held
    /// `command` (of the `n` of [`Actuators::with_grid`]: `j h / n` into the step), by the same
    /// exact solution as [`Actuators::path`]: the sensors' instants inside an RK4 step that
    /// spans several sub-steps.
    #[inline]
    pub fn state_at(&self, state: &ActuatorState, command: &Thrusts, j: usize) -> ActuatorState {
        let thrust = match &self.lag {
            None => command.0,
            Some(lag) => {
                let cached = lag.grid_factors(j);
                core::array::from_fn(|i| lag.at_grid(state.thrust[i], command.0[i], j, cached))
            }
        };
        ActuatorState {
            thrust,
            efficiency: state.efficiency,
        }
    }

    /// The time derivative of the motor thrusts, `sat_r((c − T)/τ)` (zero without dynamics; for
    /// [`super::Plant::derivative`]: the integrator uses the exact [`ThrustPath`]).
    #[inline]
    pub fn derivative(&self, state: &ActuatorState, command: &Thrusts) -> ActuatorState {
        ActuatorState {
            thrust: match &self.lag {
                None => [0.0; 4],
                Some(lag) => core::array::from_fn(|i| lag.rate_of(state.thrust[i], command.0[i])),
            },
            efficiency: [0.0; 4],
        }
    }

    /// Report the `[actuators]` settings as `actuators.<key>` (`Tmax` is the vehicle's).
    pub fn visit_params(&self, visit: &mut dyn FnMut(&str, f64)) {
        let c = &self.config;
        visit("actuators.time_constant_s", c.time_constant_s);
        visit("actuators.time_constant_down_s", c.time_constant_down());
        if let Some(r) = c.rate_limit_n_s {
            visit("actuators.rate_limit_n_s", r);
        }
        visit("actuators.delay_steps", c.delay_steps as f64);
        for (i, f) in c.faults.iter().enumerate() {
            visit(&format!("actuators.faults[{i}].rotor"), f.rotor as f64);
            visit(&format!("actuators.faults[{i}].t_s"), f.t_s);
            visit(&format!("actuators.faults[{i}].efficiency"), f.efficiency);
        }
    }
}

/// Each thrust clamped to `[0, thrust_max]` (NaN gives 0).
pub fn limit(t: &Thrusts, thrust_max: f64) -> Thrusts {
    Thrusts(t.0.map(|v| {
        if v.is_nan() {
            0.0
        } else {
            v.clamp(0.0, thrust_max)
        }
    }))
}
