//! The tracking task: what an agent sees, what its action means, and how it is scored. Pure
//! functions of the episode's observation and state, so a single environment, a batch and any
//! front end compute exactly the same numbers.
//!
//! Two presets ([`TaskConfig::preset`]): **`learn`** (the default, [`TaskConfig::default`]), a
//! task reinforcement learning learns: bounded, scaled observations in the body frame relative
//! to the reference, collective thrust + body-rate actions, a reward that pays for every step
//! survived, termination at 1 m of position error or 60 deg of tilt, 500-step (10 s at
//! `Ts = 0.02 s`) episodes and randomised starts; and **`raw`** ([`TaskConfig::raw`]), the
//! plain state and errors in the paper's units, rotor-thrust actions, the scenario's own
//! limits and the whole scenario as one episode.
//!
//! # Observation (`f32`, [`TaskConfig::observation_names`])
//!
//! [`ObservationMode::Body`] (`"body"`, the `learn` preset), every entry divided by its scale
//! and clipped to `[-1, 1]`; `R` is the body-to-inertial rotation of the observed attitude
//! (3-2-1 Euler angles), so `R^T d` is the inertial vector `d` in body axes:
//!
//! 1. `ex_b, ey_b, ez_b`: `R^T (p - p_ref)` / [`POSITION_SCALE_M`];
//! 2. `evx_b, evy_b, evz_b`: `R^T (v - v_ref)` / [`VELOCITY_SCALE_M_S`] (`v` inertial);
//! 3. `r11 .. r33`: `R` row by row (its third row is the body's view of the vertical: the
//!    attitude without the Euler singularity);
//! 4. `p_s, q_s, r_s`: the body rates / [`RATE_SCALE_RAD_S`];
//! 5. `epsi`: the yaw error wrapped to `(-pi, pi]`, divided by `pi`;
//! 6. `a_prev0 .. a_prev3`: the previous action (0 before the first step);
//! 7. `ref{i}_dx_b, ref{i}_dy_b, ref{i}_dz_b`: `R^T (p_ref(k + i stride) - p)` /
//!    [`AHEAD_SCALE_M`], `i = 1..=lookahead`.
//!
//! [`ObservationMode::Raw`] (`"raw"`, the `raw` preset), unscaled and unbounded:
//!
//! 1. **state** (12): the controller's view of the vehicle, [`Observation::state`] (the measured
//!    state, or the on-board estimate when the scenario has an estimator): `phi, theta, psi,
//!    p, q, r, x, y, z, u, v, w` in the paper's units, with `psi` wrapped to `(-pi, pi]`;
//! 2. **tracking errors** (7): `x - x_ref`, `y - y_ref`, `z - z_ref` (m), the inertial velocity
//!    minus the reference velocity (m/s, three axes), and the yaw error wrapped to `(-pi, pi]`;
//! 3. **reference ahead** (3 per point): the reference position at `k + i stride` minus the
//!    vehicle's position, `i = 1..=lookahead` (the default 3 points 10 steps apart look 0.2,
//!    0.4 and 0.6 s ahead at `Ts = 0.02 s`).
//!
//! Both see what the vehicle measures (the observation's state), never the truth.
//!
//! # Action (four numbers in `[-1, 1]`; outside that range they are clipped; NaN and infinity are refused)
//!
//! - [`ActionMode::RotorThrusts`] (`"thrusts"`): one per rotor, mapped piecewise linearly so
//!   that -1 is no thrust, 0 is the nominal hover thrust `m g / 4` and 1 is `Tmax`.
//! - [`ActionMode::CollectiveRates`] (`"rates"`): the first is the collective thrust, with the
//!   same map times four (0 is `m g`), or with a `collective_span` `s` the thrust
//!   `m g (1 + s a_0)` (the `learn` preset: `s = 0.5`, from half to one and a half times the
//!   weight, so exploring the action does not throw the vehicle about), within `[0, 4 Tmax]`;
//!   the other three are body-rate setpoints `a_i max_rate_i` (rad/s), flown by the inner rate
//!   loop of `neuroquad_core::rate` on the observed rates.
//!
//! # Reward (per step, on the true state after the step, against the reference at `k + 1`)
//!
//! `r = alive - position |p - p_ref| - velocity |v - v_ref| - yaw |psi - psi_ref| - rates |w|
//!      - action_rate |a_k - a_{k-1}|^2 - failure [the step ended the episode by a failure]`
//!
//! with the weights of [`Reward`] (every one configurable; `a_{-1} = 0`, the hover action). The
//! truth, not the observation, is scored: an agent cannot earn reward by fooling its estimator.
//! The `learn` weights ([`Reward::LEARN`]) pay `alive = 2` per step against at most 1 for the
//! position error inside the task's 1 m limit, so a step survived is worth more than ending
//! the episode, which also costs `failure`.
//!
//! # Termination and truncation
//!
//! *Terminated* when the episode fails: the plant leaves its domain (non-finite state, the Euler
//! singularity), the vehicle crosses the scenario's `[limits]` (`limits.max_tilt_deg`,
//! `limits.max_position_error_m`, settable like any key) or the task's own [`Limits`] (the
//! `learn` preset: 1 m of position error, 60 deg of tilt, on the true state). *Truncated* when
//! the scenario's duration is flown or after `max_steps` steps, whichever comes first.
//!
//! # Randomisation
//!
//! [`Randomization`]: each episode starts off the scenario's start by a uniform draw within
//! `+-` each range (position per axis, body velocity per axis, roll and pitch, yaw, body rates)
//! and flies a vehicle whose true mass and inertia are scaled by `1 + u mass` and
//! `1 + u inertia`, `u` uniform in `[-1, 1]`. The draws come from the episode's seed (stream
//! `runner::stream::TASK`), so the same seed flies the same start and vehicle; with every range
//! 0 (the `raw` preset) the episode is the scenario's own start, byte for byte.

use crate::error::ConfigError;
use crate::runner::Observation;
use neuroquad_core::controller::Command;
use neuroquad_core::math::{clamp, wrap_pi};
use neuroquad_core::mixer::mix;
use neuroquad_core::model::rotation_body_to_inertial;
use neuroquad_core::params::Params;
use neuroquad_core::rate::{RateGains, RateLoop, RateSetpoint};
use neuroquad_core::reference::RefPoint;
use neuroquad_core::state::{State, Thrusts, STATE_NAMES};

/// Action dimension of every mode.
pub const ACTION_SIZE: usize = 4;

/// Most reference points ahead in the observation ([`TaskConfig::lookahead`]).
pub const MAX_LOOKAHEAD: usize = 100;

/// Furthest the observation looks ahead, `lookahead x lookahead_stride`, in control steps
/// (2000 s at `Ts = 0.02 s`): a reset walks the reference that far.
pub const MAX_HORIZON_STEPS: usize = 100_000;

/// Names of the tracking-error block of the observation.
pub const ERROR_NAMES: [&str; 7] = [
    "err_x", "err_y", "err_z", "err_vx", "err_vy", "err_vz", "err_psi",
];

/// The scale of the body observation's position error, m (the `learn` preset's position limit).
pub const POSITION_SCALE_M: f64 = 1.0;
/// The scale of the body observation's velocity error, m/s.
pub const VELOCITY_SCALE_M_S: f64 = 2.0;
/// The scale of the body observation's body rates, rad/s.
pub const RATE_SCALE_RAD_S: f64 = 5.0;
/// The scale of the body observation's reference points ahead, m.
pub const AHEAD_SCALE_M: f64 = 2.0;

/// Names of the body observation's entries before the points ahead.
pub const BODY_NAMES: [&str; 23] = [
    "ex_b", "ey_b", "ez_b", "evx_b", "evy_b", "evz_b", "r11", "r12", "r13", "r21", "r22", "r23",
    "r31", "r32", "r33", "p_s", "q_s", "r_s", "epsi", "a_prev0", "a_prev1", "a_prev2", "a_prev3",
];

/// What the observation holds (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObservationMode {
    /// Scaled, bounded, in the body frame relative to the reference (`"body"`).
    Body,
    /// The state and errors in the paper's units (`"raw"`).
    Raw,
}

impl ObservationMode {
    /// The names [`ObservationMode::named`] accepts.
    pub const NAMES: [&'static str; 2] = ["body", "raw"];

    /// The mode called `name`.
    pub fn named(name: &str) -> Result<ObservationMode, ConfigError> {
        match name {
            "body" => Ok(ObservationMode::Body),
            "raw" => Ok(ObservationMode::Raw),
            other => Err(ConfigError::new(
                "observation",
                format!(
                    "unknown observation mode `{other}` (known: {})",
                    Self::NAMES.join(", ")
                ),
            )),
        }
    }

    /// The mode's name.
    pub fn name(&self) -> &'static str {
        match self {
            ObservationMode::Body => "body",
            ObservationMode::Raw => "raw",
        }
    }
}

/// The task's own termination limits, checked on the true state after each step (on top of the
/// scenario's `[limits]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Largest distance from the reference, m.
    pub max_position_error_m: f64,
    /// Largest tilt (the angle between the body's and the world's vertical), degrees.
    pub max_tilt_deg: f64,
}

impl Limits {
    /// The `learn` preset's: 1 m, 60 deg.
    pub const LEARN: Limits = Limits {
        max_position_error_m: 1.0,
        max_tilt_deg: 60.0,
    };

    /// The keys, as [`Limits::set`] takes them.
    pub const KEYS: [&'static str; 2] = ["max_position_error_m", "max_tilt_deg"];

    /// Set the limit `key` (field `limits.KEY` in errors): a distance above 0, a tilt in
    /// (0, 90) degrees.
    pub fn set(&mut self, key: &str, value: f64) -> Result<(), ConfigError> {
        let field = format!("limits.{key}");
        match key {
            "max_position_error_m" => {
                self.max_position_error_m = crate::error::positive(&field, value)?
            }
            "max_tilt_deg" => self.max_tilt_deg = crate::error::above(&field, value, 0.0, 90.0)?,
            _ => {
                return Err(ConfigError::new(
                    &field,
                    format!("unknown limit (known: {})", Self::KEYS.join(", ")),
                ))
            }
        }
        Ok(())
    }

    /// The limits by name, in [`Limits::KEYS`] order.
    pub fn values(&self) -> [(&'static str, f64); 2] {
        [
            ("max_position_error_m", self.max_position_error_m),
            ("max_tilt_deg", self.max_tilt_deg),
        ]
    }

    /// Why `truth` is outside the limits with the reference at `r`, or `None`.
    pub fn exceeded(&self, truth: &State, r: &RefPoint) -> Option<String> {
        let ep = (truth.position() - r.pos).norm();
        if ep.is_nan() || ep > self.max_position_error_m {
            return Some(format!(
                "position error {ep:.3} m beyond the task's limits.max_position_error_m = {} m",
                self.max_position_error_m
            ));
        }
        let tilt = clamp(truth.phi.cos() * truth.theta.cos(), -1.0, 1.0)
            .acos()
            .to_degrees();
        if tilt.is_nan() || tilt > self.max_tilt_deg {
            return Some(format!(
                "tilt {tilt:.1} deg beyond the task's limits.max_tilt_deg = {} deg",
                self.max_tilt_deg
            ));
        }
        None
    }
}

/// The ranges of each episode's random start and vehicle (see the module documentation). All
/// finite and not negative; `attitude_deg` and `yaw_deg` below 90, `mass` and `inertia` below 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Randomization {
    /// Start position off the scenario's start, per axis, m.
    pub position_m: f64,
    /// Start body velocity, per axis, m/s.
    pub velocity_m_s: f64,
    /// Start roll and pitch, degrees.
    pub attitude_deg: f64,
    /// Start yaw off the scenario's, degrees.
    pub yaw_deg: f64,
    /// Start body rates, per axis, rad/s.
    pub rates_rad_s: f64,
    /// Relative spread of the true mass.
    pub mass: f64,
    /// Relative spread of the true principal inertia (one factor for the three axes).
    pub inertia: f64,
}

impl Randomization {
    /// No randomisation: every episode starts at the scenario's start with its vehicle.
    pub const NONE: Randomization = Randomization {
        position_m: 0.0,
        velocity_m_s: 0.0,
        attitude_deg: 0.0,
        yaw_deg: 0.0,
        rates_rad_s: 0.0,
        mass: 0.0,
        inertia: 0.0,
    };

    /// The `learn` preset's: 0.2 m, 0.2 m/s, 10 deg of roll and pitch, 10 deg of yaw,
    /// 0.2 rad/s, the nominal vehicle.
    pub const LEARN: Randomization = Randomization {
        position_m: 0.2,
        velocity_m_s: 0.2,
        attitude_deg: 10.0,
        yaw_deg: 10.0,
        rates_rad_s: 0.2,
        mass: 0.0,
        inertia: 0.0,
    };

    /// The keys, as [`Randomization::set`] takes them.
    pub const KEYS: [&'static str; 7] = [
        "position_m",
        "velocity_m_s",
        "attitude_deg",
        "yaw_deg",
        "rates_rad_s",
        "mass",
        "inertia",
    ];

    fn slot(&mut self, key: &str) -> Option<(&mut f64, f64)> {
        Some(match key {
            "position_m" => (&mut self.position_m, f64::INFINITY),
            "velocity_m_s" => (&mut self.velocity_m_s, f64::INFINITY),
            "attitude_deg" => (&mut self.attitude_deg, 90.0),
            "yaw_deg" => (&mut self.yaw_deg, 90.0),
            "rates_rad_s" => (&mut self.rates_rad_s, f64::INFINITY),
            "mass" => (&mut self.mass, 1.0),
            "inertia" => (&mut self.inertia, 1.0),
            _ => return None,
        })
    }

    /// Set the range `key` (field `randomize.KEY` in errors).
    pub fn set(&mut self, key: &str, value: f64) -> Result<(), ConfigError> {
        let field = format!("randomize.{key}");
        let (slot, max) = self.slot(key).ok_or_else(|| {
            ConfigError::new(
                &field,
                format!("unknown range (known: {})", Self::KEYS.join(", ")),
            )
        })?;
        crate::error::non_negative(&field, value)?;
        if value >= max {
            return Err(ConfigError::new(
                &field,
                format!("must be below {max} (got {value})"),
            ));
        }
        *slot = value;
        Ok(())
    }

    /// The ranges by name, in [`Randomization::KEYS`] order.
    pub fn values(&self) -> [(&'static str, f64); 7] {
        let mut r = *self;
        Self::KEYS.map(|k| (k, *r.slot(k).expect("every key has a slot").0))
    }

    /// Check every range (the errors of [`Randomization::set`]).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut r = Randomization::NONE;
        for (k, v) in self.values() {
            r.set(k, v)?;
        }
        Ok(())
    }

    /// True when every range is 0.
    pub fn is_none(&self) -> bool {
        self.values().iter().all(|(_, v)| *v == 0.0)
    }

    /// The start and vehicle scales of one episode: `start` moved by seven draws `u` in
    /// `[-1, 1]` per range (always all drawn, in [`Randomization::KEYS`] order with three per
    /// vector, so one range does not change another's numbers). Returns the start state, the
    /// mass scale and the inertia scale.
    pub fn draw(&self, start: &State, u: &[f64; RANDOM_DRAWS]) -> (State, f64, f64) {
        let mut x = *start;
        x.x += self.position_m * u[0];
        x.y += self.position_m * u[1];
        x.z += self.position_m * u[2];
        x.u += self.velocity_m_s * u[3];
        x.v += self.velocity_m_s * u[4];
        x.w += self.velocity_m_s * u[5];
        x.phi += self.attitude_deg.to_radians() * u[6];
        x.theta += self.attitude_deg.to_radians() * u[7];
        x.psi += self.yaw_deg.to_radians() * u[8];
        x.p += self.rates_rad_s * u[9];
        x.q += self.rates_rad_s * u[10];
        x.r += self.rates_rad_s * u[11];
        (x, 1.0 + self.mass * u[12], 1.0 + self.inertia * u[13])
    }
}

/// Uniform draws one random start takes ([`Randomization::draw`]).
pub const RANDOM_DRAWS: usize = 14;

/// What the four action numbers mean (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ActionMode {
    /// Normalised rotor thrusts (`"thrusts"`).
    RotorThrusts,
    /// Collective thrust and body rates through the inner rate loop (`"rates"`).
    CollectiveRates {
        /// Rate setpoint at action 1, rad/s, per body axis.
        max_rates: [f64; 3],
        /// The rate loop's gains.
        gains: RateGains,
        /// The collective thrust `m g (1 + span a_0)` (`None`: the piecewise rotor map times
        /// four).
        collective_span: Option<f64>,
    },
}

impl ActionMode {
    /// The names [`ActionMode::named`] accepts.
    pub const NAMES: [&'static str; 2] = ["thrusts", "rates"];

    /// The `learn` preset's collective span ([`ActionMode::CollectiveRates`]).
    pub const LEARN_COLLECTIVE_SPAN: f64 = 0.5;

    /// Default largest rate setpoints: 3 rad/s in roll and pitch, 1.5 rad/s in yaw.
    pub const DEFAULT_MAX_RATES: [f64; 3] = [3.0, 3.0, 1.5];

    /// The mode called `name`, with default settings.
    pub fn named(name: &str) -> Result<ActionMode, ConfigError> {
        match name {
            "thrusts" => Ok(ActionMode::RotorThrusts),
            "rates" => Ok(ActionMode::CollectiveRates {
                max_rates: Self::DEFAULT_MAX_RATES,
                gains: RateGains::DEFAULT,
                collective_span: None,
            }),
            other => Err(ConfigError::new(
                "action",
                format!(
                    "unknown action mode `{other}` (known: {})",
                    Self::NAMES.join(", ")
                ),
            )),
        }
    }

    /// The mode's name.
    pub fn name(&self) -> &'static str {
        match self {
            ActionMode::RotorThrusts => "thrusts",
            ActionMode::CollectiveRates { .. } => "rates",
        }
    }
}

/// The weights of the reward (see the module documentation). All must be finite and not
/// negative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reward {
    /// Paid every step, dimensionless.
    pub alive: f64,
    /// Per metre of position error.
    pub position: f64,
    /// Per m/s of velocity error.
    pub velocity: f64,
    /// Per radian of yaw error.
    pub yaw: f64,
    /// Per rad/s of body rate.
    pub rates: f64,
    /// Per unit of squared action change.
    pub action_rate: f64,
    /// Charged once, on the step that ends the episode by a failure.
    pub failure: f64,
}

impl Reward {
    /// The `learn` preset's: alive 2, position 1 /m, velocity 0.1 s/m, yaw 0.1 /rad, rates
    /// 0.01 s/rad, action_rate 0.01, failure 10.
    pub const LEARN: Reward = Reward {
        alive: 2.0,
        ..Reward::DEFAULT
    };

    /// The `raw` preset's: alive 1, position 1 /m, velocity 0.1 s/m, yaw 0.1 /rad, rates
    /// 0.01 s/rad, action_rate 0.01, failure 10.
    pub const DEFAULT: Reward = Reward {
        alive: 1.0,
        position: 1.0,
        velocity: 0.1,
        yaw: 0.1,
        rates: 0.01,
        action_rate: 0.01,
        failure: 10.0,
    };

    /// The weight names, as [`Reward::set`] takes them.
    pub const KEYS: [&'static str; 7] = [
        "alive",
        "position",
        "velocity",
        "yaw",
        "rates",
        "action_rate",
        "failure",
    ];

    fn slot(&mut self, key: &str) -> Option<&mut f64> {
        Some(match key {
            "alive" => &mut self.alive,
            "position" => &mut self.position,
            "velocity" => &mut self.velocity,
            "yaw" => &mut self.yaw,
            "rates" => &mut self.rates,
            "action_rate" => &mut self.action_rate,
            "failure" => &mut self.failure,
            _ => return None,
        })
    }

    /// Set the weight `key` (field `reward.KEY` in errors).
    pub fn set(&mut self, key: &str, value: f64) -> Result<(), ConfigError> {
        let field = format!("reward.{key}");
        let slot = self.slot(key).ok_or_else(|| {
            ConfigError::new(
                &field,
                format!("unknown reward weight (known: {})", Self::KEYS.join(", ")),
            )
        })?;
        crate::error::non_negative(&field, value)?;
        *slot = value;
        Ok(())
    }

    /// The weights by name, in [`Reward::KEYS`] order.
    pub fn values(&self) -> [(&'static str, f64); 7] {
        let mut r = *self;
        Self::KEYS.map(|k| (k, *r.slot(k).expect("every key has a slot")))
    }
}

impl Default for Reward {
    /// [`Reward::LEARN`].
    fn default() -> Self {
        Reward::LEARN
    }
}

/// The task's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskConfig {
    /// What the observation holds.
    pub observation: ObservationMode,
    /// What the action means.
    pub action: ActionMode,
    /// Reference points ahead in the observation, at most [`MAX_LOOKAHEAD`].
    pub lookahead: usize,
    /// Control steps between those points, at least 1; `lookahead x lookahead_stride` at most
    /// [`MAX_HORIZON_STEPS`].
    pub lookahead_stride: usize,
    /// The reward weights.
    pub reward: Reward,
    /// The task's own termination limits (`None`: the scenario's `[limits]` only).
    pub limits: Option<Limits>,
    /// Each episode's random start and vehicle.
    pub randomize: Randomization,
    /// Truncate after this many steps (`None`: the scenario's duration).
    pub max_steps: Option<usize>,
}

/// The `learn` preset's episode length, steps (10 s at `Ts = 0.02 s`).
pub const LEARN_MAX_STEPS: usize = 500;

impl Default for TaskConfig {
    /// The `learn` preset: body observations, collective thrust + body rates, three points
    /// 10 steps apart, [`Reward::LEARN`], [`Limits::LEARN`], [`Randomization::LEARN`],
    /// [`LEARN_MAX_STEPS`]-step episodes.
    fn default() -> Self {
        TaskConfig {
            observation: ObservationMode::Body,
            action: ActionMode::CollectiveRates {
                max_rates: ActionMode::DEFAULT_MAX_RATES,
                gains: RateGains::DEFAULT,
                collective_span: Some(ActionMode::LEARN_COLLECTIVE_SPAN),
            },
            lookahead: 3,
            lookahead_stride: 10,
            reward: Reward::LEARN,
            limits: Some(Limits::LEARN),
            randomize: Randomization::LEARN,
            max_steps: Some(LEARN_MAX_STEPS),
        }
    }
}

impl TaskConfig {
    /// The names [`TaskConfig::preset`] accepts.
    pub const PRESETS: [&'static str; 2] = ["learn", "raw"];

    /// The `raw` preset: raw observations, rotor thrusts, three points 10 steps apart,
    /// [`Reward::DEFAULT`], the scenario's limits only, no randomisation, the whole scenario.
    pub fn raw() -> TaskConfig {
        TaskConfig {
            observation: ObservationMode::Raw,
            action: ActionMode::RotorThrusts,
            lookahead: 3,
            lookahead_stride: 10,
            reward: Reward::DEFAULT,
            limits: None,
            randomize: Randomization::NONE,
            max_steps: None,
        }
    }

    /// The preset called `name` (`learn` or `raw`).
    pub fn preset(name: &str) -> Result<TaskConfig, ConfigError> {
        match name {
            "learn" => Ok(TaskConfig::default()),
            "raw" => Ok(TaskConfig::raw()),
            other => Err(ConfigError::new(
                "preset",
                format!(
                    "unknown task preset `{other}` (known: {})",
                    Self::PRESETS.join(", ")
                ),
            )),
        }
    }

    /// Check every setting for a vehicle with period `ts`; errors name the setting.
    pub fn validate(&self, ts: f64) -> Result<(), ConfigError> {
        crate::error::count("lookahead", self.lookahead, 0, MAX_LOOKAHEAD)?;
        if self.lookahead_stride == 0 {
            return Err(ConfigError::new(
                "lookahead_stride",
                "must be at least 1 step",
            ));
        }
        let horizon = self.lookahead.checked_mul(self.lookahead_stride);
        if horizon.is_none_or(|h| h > MAX_HORIZON_STEPS) {
            return Err(ConfigError::new(
                "lookahead_stride",
                format!(
                    "lookahead x lookahead_stride = {} x {} must be at most {MAX_HORIZON_STEPS} steps",
                    self.lookahead, self.lookahead_stride
                ),
            ));
        }
        if self.max_steps == Some(0) {
            return Err(ConfigError::new("max_steps", "must be at least 1 step"));
        }
        for (k, v) in self.reward.values() {
            crate::error::non_negative(&format!("reward.{k}"), v)?;
        }
        if let Some(l) = &self.limits {
            let mut check = Limits::LEARN;
            for (k, v) in l.values() {
                check.set(k, v)?;
            }
        }
        self.randomize.validate()?;
        if let ActionMode::CollectiveRates {
            max_rates,
            gains,
            collective_span,
        } = &self.action
        {
            for (i, &m) in max_rates.iter().enumerate() {
                crate::error::positive(&format!("max_rates[{i}]"), m)?;
            }
            if let Some(s) = collective_span {
                crate::error::above("collective_span", *s, 0.0, 10.0)?;
            }
            gains.validate(ts).map_err(|e| {
                ConfigError::new(
                    format!("rate_gains[{}]", e.axis),
                    format!(
                        "{} 1/s gives k Ts = {}: the sampled rate loop needs 0 < k Ts < 2",
                        e.k,
                        e.k * e.ts
                    ),
                )
            })?;
        }
        Ok(())
    }

    /// Length of the observation vector: `23 + 3 lookahead` (body), `12 + 7 + 3 lookahead`
    /// (raw).
    pub fn observation_size(&self) -> usize {
        self.head_names().count() + 3 * self.lookahead
    }

    fn head_names(&self) -> impl Iterator<Item = &'static str> {
        let (a, b): (&[&'static str], &[&'static str]) = match self.observation {
            ObservationMode::Body => (&BODY_NAMES, &[]),
            ObservationMode::Raw => (&STATE_NAMES, &ERROR_NAMES),
        };
        a.iter().chain(b.iter()).copied()
    }

    /// The name of each observation entry, in order (`ref1_dx` or `ref1_dx_b` is the first
    /// point ahead).
    pub fn observation_names(&self) -> Vec<String> {
        let mut names: Vec<String> = self.head_names().map(str::to_string).collect();
        let suffix = match self.observation {
            ObservationMode::Body => "_b",
            ObservationMode::Raw => "",
        };
        for i in 1..=self.lookahead {
            for axis in ["dx", "dy", "dz"] {
                names.push(format!("ref{i}_{axis}{suffix}"));
            }
        }
        names
    }

    /// The bound of every observation entry: 1 for the body observation (every entry is
    /// clipped to `[-1, 1]`), `None` (unbounded) for the raw one.
    pub fn observation_bound(&self) -> Option<f32> {
        match self.observation {
            ObservationMode::Body => Some(1.0),
            ObservationMode::Raw => None,
        }
    }
}

/// `a` in `[-1, 1]` to a thrust: -1 is 0, 0 is `hover`, 1 is `tmax` (NaN reads -1).
fn thrust_of(a: f64, hover: f64, tmax: f64) -> f64 {
    let a = clamp(a, -1.0, 1.0);
    if a < 0.0 {
        hover * (1.0 + a)
    } else {
        hover + a * (tmax - hover)
    }
}

/// The task, ready to map actions and score steps for one vehicle.
#[derive(Debug, Clone)]
pub struct Task {
    cfg: TaskConfig,
    params: Params,
    rate: Option<(RateLoop, [f64; 3], Option<f64>)>,
}

impl Task {
    /// The task `cfg` for a vehicle with nominal parameters `params`.
    pub fn new(cfg: TaskConfig, params: Params) -> Result<Task, ConfigError> {
        cfg.validate(params.ts)?;
        let rate = match cfg.action {
            ActionMode::CollectiveRates {
                max_rates,
                gains,
                collective_span,
            } => Some((RateLoop::new(params, gains), max_rates, collective_span)),
            ActionMode::RotorThrusts => None,
        };
        Ok(Task { cfg, params, rate })
    }

    /// The settings.
    pub fn config(&self) -> &TaskConfig {
        &self.cfg
    }

    /// The steps ahead of `k` whose reference positions the observation holds:
    /// `stride, 2 stride, ..., lookahead stride`.
    pub fn ahead_offsets(&self) -> impl Iterator<Item = usize> + '_ {
        (1..=self.cfg.lookahead).map(|i| i * self.cfg.lookahead_stride)
    }

    /// Write the observation of `obs` into `out` (length [`TaskConfig::observation_size`]);
    /// `ahead` yields the reference samples at [`Task::ahead_offsets`] past `obs.k`.
    /// `previous` is the last action (zeros before the first step).
    pub fn observe(
        &self,
        obs: &Observation,
        ahead: impl Iterator<Item = RefPoint>,
        previous: &[f64; ACTION_SIZE],
        out: &mut [f32],
    ) {
        match self.cfg.observation {
            ObservationMode::Raw => self.observe_raw(obs, ahead, out),
            ObservationMode::Body => self.observe_body(obs, ahead, previous, out),
        }
    }

    fn observe_body(
        &self,
        obs: &Observation,
        ahead: impl Iterator<Item = RefPoint>,
        previous: &[f64; ACTION_SIZE],
        out: &mut [f32],
    ) {
        let x = &obs.state;
        let r = obs.reference.now();
        let rot = rotation_body_to_inertial(x.phi, x.theta, x.psi);
        let rt = rot.transpose();
        let pos = x.position();
        let ep = rt * (pos - r.pos) / POSITION_SCALE_M;
        // R^T v = the body velocity itself.
        let ev = (x.velocity_body() - rt * r.vel) / VELOCITY_SCALE_M_S;
        let rates = x.rates() / RATE_SCALE_RAD_S;
        let head = [
            ep.x,
            ep.y,
            ep.z,
            ev.x,
            ev.y,
            ev.z,
            rot[(0, 0)],
            rot[(0, 1)],
            rot[(0, 2)],
            rot[(1, 0)],
            rot[(1, 1)],
            rot[(1, 2)],
            rot[(2, 0)],
            rot[(2, 1)],
            rot[(2, 2)],
            rates.x,
            rates.y,
            rates.z,
            wrap_pi(x.psi - r.yaw) / core::f64::consts::PI,
            previous[0],
            previous[1],
            previous[2],
            previous[3],
        ];
        let ahead = ahead.take(self.cfg.lookahead).flat_map(|p| {
            let d = rt * (p.pos - pos) / AHEAD_SCALE_M;
            [d.x, d.y, d.z]
        });
        for (o, v) in out.iter_mut().zip(head.into_iter().chain(ahead)) {
            // A NaN (an estimate gone bad) reads -1: the observation stays in its box.
            *o = clamp(v, -1.0, 1.0) as f32;
        }
    }

    fn observe_raw(
        &self,
        obs: &Observation,
        ahead: impl Iterator<Item = RefPoint>,
        out: &mut [f32],
    ) {
        let x = &obs.state;
        let r = obs.reference.now();
        let rot = rotation_body_to_inertial(x.phi, x.theta, x.psi);
        let v = rot * x.velocity_body();
        let mut a = x.to_array();
        a[2] = wrap_pi(x.psi);
        let pos = x.position();
        let ep = pos - r.pos;
        let ev = v - r.vel;
        let errors = [ep.x, ep.y, ep.z, ev.x, ev.y, ev.z, wrap_pi(x.psi - r.yaw)];
        let ahead = ahead.take(self.cfg.lookahead).flat_map(|p| {
            let d = p.pos - pos;
            [d.x, d.y, d.z]
        });
        let values = a.iter().chain(errors.iter()).copied().chain(ahead);
        for (o, v) in out.iter_mut().zip(values) {
            *o = v as f32;
        }
    }

    /// The rotor thrusts requested by rotor-thrust `action`.
    pub fn thrusts(&self, action: &[f64; ACTION_SIZE]) -> Thrusts {
        let p = &self.params;
        let hover = p.hover_thrust_per_rotor();
        Thrusts(action.map(|a| thrust_of(a, hover, p.thrust_max)))
    }

    /// The command `action` asks for, given what the vehicle observes (`None` when the rate
    /// loop refuses a non-finite observed rate).
    pub fn command(&self, action: &[f64; ACTION_SIZE], obs: &Observation) -> Option<Command> {
        let p = &self.params;
        match &self.rate {
            None => {
                let thrusts = self.thrusts(action);
                Some(Command {
                    thrusts,
                    requested: mix(p, &thrusts),
                    saturated: false,
                })
            }
            Some((rate, max_rates, span)) => {
                let hover = p.hover_thrust_per_rotor();
                let thrust = match span {
                    None => 4.0 * thrust_of(action[0], hover, p.thrust_max),
                    Some(s) => clamp(
                        4.0 * hover * (1.0 + s * clamp(action[0], -1.0, 1.0)),
                        0.0,
                        4.0 * p.thrust_max,
                    ),
                };
                let sp = RateSetpoint {
                    thrust,
                    rates: core::array::from_fn(|i| clamp(action[i + 1], -1.0, 1.0) * max_rates[i]),
                };
                rate.command(&sp, &obs.state).ok()
            }
        }
    }

    /// The reward of a step that ended at the true state `truth` with the reference `r` due
    /// then, for `action` after `previous`; `failed` when the step ended the episode by a
    /// failure.
    pub fn reward(
        &self,
        truth: &State,
        r: &RefPoint,
        action: &[f64; ACTION_SIZE],
        previous: &[f64; ACTION_SIZE],
        failed: bool,
    ) -> f64 {
        let w = &self.cfg.reward;
        let rot = rotation_body_to_inertial(truth.phi, truth.theta, truth.psi);
        let ep = (truth.position() - r.pos).norm();
        let ev = (rot * truth.velocity_body() - r.vel).norm();
        let eyaw = wrap_pi(truth.psi - r.yaw).abs();
        let da: f64 = action
            .iter()
            .zip(previous)
            .map(|(a, b)| (clamp(*a, -1.0, 1.0) - clamp(*b, -1.0, 1.0)).powi(2))
            .sum();
        let mut reward = w.alive
            - w.position * ep
            - w.velocity * ev
            - w.yaw * eyaw
            - w.rates * truth.rates().norm()
            - w.action_rate * da;
        if failed {
            reward -= w.failure;
        }
        reward
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use neuroquad_core::params::QBALL_X4;

    #[test]
    fn the_thrust_map_is_zero_hover_and_max_at_its_ends() {
        let (h, m) = (3.5, 15.0);
        assert_eq!(thrust_of(-1.0, h, m), 0.0);
        assert_eq!(thrust_of(0.0, h, m), h);
        assert_eq!(thrust_of(1.0, h, m), m);
        assert_eq!(thrust_of(-0.5, h, m), 1.75);
        assert_eq!(thrust_of(7.0, h, m), m);
        assert_eq!(thrust_of(f64::NAN, h, m), 0.0);
    }

    #[test]
    fn sizes_past_their_maxima_are_refused_by_name() {
        let ts = QBALL_X4.ts;
        let field = |lookahead, lookahead_stride| {
            TaskConfig {
                lookahead,
                lookahead_stride,
                ..TaskConfig::default()
            }
            .validate(ts)
            .map_err(|e| e.field)
        };
        assert_eq!(field(MAX_LOOKAHEAD, 1), Ok(()));
        assert_eq!(field(1_000_000_000, 10).unwrap_err(), "lookahead");
        assert_eq!(field(3, 1_000_000_000_000).unwrap_err(), "lookahead_stride");
        assert_eq!(
            field(MAX_LOOKAHEAD, usize::MAX).unwrap_err(),
            "lookahead_stride"
        );
        assert_eq!(field(1, MAX_HORIZON_STEPS), Ok(()));
        assert_eq!(
            field(2, MAX_HORIZON_STEPS / 2 + 1).unwrap_err(),
            "lookahead_stride"
        );
    }

    #[test]
    fn settings_are_checked_by_name() {
        let ts = QBALL_X4.ts;
        assert!(TaskConfig::default().validate(ts).is_ok());
        let mut c = TaskConfig::default();
        assert_eq!(
            c.reward.set("positon", 1.0).unwrap_err().field,
            "reward.positon"
        );
        assert_eq!(c.reward.set("yaw", -1.0).unwrap_err().field, "reward.yaw");
        c.action = ActionMode::CollectiveRates {
            max_rates: [3.0, 3.0, 1.5],
            gains: RateGains {
                k: [20.0, 20.0, 150.0],
            },
            collective_span: None,
        };
        assert_eq!(c.validate(ts).unwrap_err().field, "rate_gains[2]");
        assert_eq!(ActionMode::named("torques").unwrap_err().field, "action");
        let c = TaskConfig {
            lookahead: 2,
            ..TaskConfig::raw()
        };
        let names = c.observation_names();
        assert_eq!(names.len(), c.observation_size());
        assert_eq!((names[2].as_str(), names[24].as_str()), ("psi", "ref2_dz"));
        // The learn preset's observation is in the body frame: every name says so.
        let c = TaskConfig {
            lookahead: 2,
            ..TaskConfig::default()
        };
        let names = c.observation_names();
        assert_eq!(names.len(), c.observation_size());
        assert_eq!(names.last().map(String::as_str), Some("ref2_dz_b"));
    }
}
