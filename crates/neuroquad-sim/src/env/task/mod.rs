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
//! 1. **state** (12): the controller's view of the vehicle, [`Observation::state`](crate::runner::Observation::state) (the measured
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
//!
//! One module a concern: [`observation`] (what the agent sees), [`action`] (what its action
//! means), [`reward`] (how a step is scored), [`limits`] (the task's own termination),
//! [`randomization`] (each episode's random start and vehicle); this module holds the settings
//! ([`TaskConfig`], its presets and checks) and the [`Task`] that applies them.

pub mod action;
pub mod limits;
pub mod observation;
pub mod randomization;
pub mod reward;

pub use action::ActionMode;
pub use limits::Limits;
pub use observation::{
    ObservationMode, AHEAD_SCALE_M, BODY_NAMES, ERROR_NAMES, POSITION_SCALE_M, RATE_SCALE_RAD_S,
    VELOCITY_SCALE_M_S,
};
pub use randomization::{Randomization, RANDOM_DRAWS};
pub use reward::Reward;

use crate::error::ConfigError;
use neuroquad_core::model::Trig;
use neuroquad_core::params::Params;
use neuroquad_core::rate::{RateGains, RateLoop};
use neuroquad_core::reference::RefPoint;
use neuroquad_core::state::State;

/// Action dimension of every mode.
pub const ACTION_SIZE: usize = 4;

/// Most reference points ahead in the observation ([`TaskConfig::lookahead`]).
pub const MAX_LOOKAHEAD: usize = 100;

/// Furthest the observation looks ahead, `lookahead x lookahead_stride`, in control steps
/// (2000 s at `Ts = 0.02 s`): a reset walks the reference that far.
pub const MAX_HORIZON_STEPS: usize = 100_000;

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
}

/// The task, ready to map actions and score steps for one vehicle.
#[derive(Debug, Clone)]
pub struct Task {
    cfg: TaskConfig,
    params: Params,
    rate: Option<(RateLoop, [f64; 3], Option<f64>)>,
    /// The task's limits and the cosine above which a tilt is within them
    /// ([`Limits::tilt_shortcut`]), computed once.
    limits: Option<(Limits, f64)>,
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
        let limits = cfg.limits.map(|l| (l, l.tilt_shortcut()));
        Ok(Task {
            cfg,
            params,
            rate,
            limits,
        })
    }

    /// Why the true state `truth` (its attitude's sines and cosines `trig`) is outside the
    /// task's limits with the reference at `r` ([`Limits::exceeded_with`]), or `None`.
    #[inline]
    pub fn limits_exceeded(&self, truth: &State, trig: &Trig, r: &RefPoint) -> Option<String> {
        self.limits
            .and_then(|(l, shortcut)| l.exceeded_at(truth, Some((trig, shortcut)), r))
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use neuroquad_core::params::QBALL_X4;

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
