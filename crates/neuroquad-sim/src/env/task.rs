//! The tracking task: what an agent sees, what its action means, and how it is scored. Pure
//! functions of the episode's observation and state, so a single environment, a batch and any
//! front end compute exactly the same numbers.
//!
//! # Observation (`f32`, [`TaskConfig::observation_names`])
//!
//! 1. **state** (12): the controller's view of the vehicle, [`Observation::state`] (the measured
//!    state today, the on-board estimate once the scenario has an estimator): `phi, theta, psi,
//!    p, q, r, x, y, z, u, v, w` in the paper's units, with `psi` wrapped to `(-pi, pi]`;
//! 2. **tracking errors** (7): `x - x_ref`, `y - y_ref`, `z - z_ref` (m), the inertial velocity
//!    minus the reference velocity (m/s, three axes), and the yaw error wrapped to `(-pi, pi]`;
//! 3. **reference ahead** (3 per point): the reference position at `k + i stride` minus the
//!    vehicle's position, `i = 1..=lookahead` (the default 3 points 10 steps apart look 0.2,
//!    0.4 and 0.6 s ahead at `Ts = 0.02 s`).
//!
//! # Action (four numbers in `[-1, 1]`; outside that range they are clipped; NaN and infinity are refused)
//!
//! - [`ActionMode::RotorThrusts`] (`"thrusts"`): one per rotor, mapped piecewise linearly so
//!   that -1 is no thrust, 0 is the nominal hover thrust `m g / 4` and 1 is `Tmax`.
//! - [`ActionMode::CollectiveRates`] (`"rates"`): the first is the collective thrust, with the
//!   same map times four (0 is `m g`); the other three are body-rate setpoints `a_i max_rate_i`
//!   (rad/s), flown by the inner rate loop of `neuroquad_core::rate` on the observed rates.
//!
//! # Reward (per step, on the true state after the step, against the reference at `k + 1`)
//!
//! `r = alive - position |p - p_ref| - velocity |v - v_ref| - yaw |psi - psi_ref| - rates |w|
//!      - action_rate |a_k - a_{k-1}|^2 - failure [the step ended the episode by a failure]`
//!
//! with the weights of [`Reward`] (every one configurable; `a_{-1} = 0`, the hover action). The
//! truth, not the observation, is scored: an agent cannot earn reward by fooling its estimator.
//!
//! # Termination and truncation
//!
//! *Terminated* when the episode fails: the plant leaves its domain (non-finite state, the Euler
//! singularity) or the vehicle crosses the scenario's `[limits]` (`limits.max_tilt_deg`,
//! `limits.max_position_error_m`, settable like any key). *Truncated* when the scenario's
//! duration is flown or after `max_steps` steps, whichever comes first.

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
    },
}

impl ActionMode {
    /// The names [`ActionMode::named`] accepts.
    pub const NAMES: [&'static str; 2] = ["thrusts", "rates"];

    /// Default largest rate setpoints: 3 rad/s in roll and pitch, 1.5 rad/s in yaw.
    pub const DEFAULT_MAX_RATES: [f64; 3] = [3.0, 3.0, 1.5];

    /// The mode called `name`, with default settings.
    pub fn named(name: &str) -> Result<ActionMode, ConfigError> {
        match name {
            "thrusts" => Ok(ActionMode::RotorThrusts),
            "rates" => Ok(ActionMode::CollectiveRates {
                max_rates: Self::DEFAULT_MAX_RATES,
                gains: RateGains::DEFAULT,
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
    /// The defaults: alive 1, position 1 /m, velocity 0.1 s/m, yaw 0.1 /rad, rates 0.01 s/rad,
    /// action_rate 0.01, failure 10.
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
    fn default() -> Self {
        Reward::DEFAULT
    }
}

/// The task's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskConfig {
    /// What the action means.
    pub action: ActionMode,
    /// Reference points ahead in the observation, at most [`MAX_LOOKAHEAD`].
    pub lookahead: usize,
    /// Control steps between those points, at least 1; `lookahead x lookahead_stride` at most
    /// [`MAX_HORIZON_STEPS`].
    pub lookahead_stride: usize,
    /// The reward weights.
    pub reward: Reward,
    /// Truncate after this many steps (`None`: the scenario's duration).
    pub max_steps: Option<usize>,
}

impl Default for TaskConfig {
    /// Rotor thrusts, three points 10 steps apart, the default reward, the whole scenario.
    fn default() -> Self {
        TaskConfig {
            action: ActionMode::RotorThrusts,
            lookahead: 3,
            lookahead_stride: 10,
            reward: Reward::DEFAULT,
            max_steps: None,
        }
    }
}

impl TaskConfig {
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
        if let ActionMode::CollectiveRates { max_rates, gains } = &self.action {
            for (i, &m) in max_rates.iter().enumerate() {
                crate::error::positive(&format!("max_rates[{i}]"), m)?;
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

    /// Length of the observation vector: `12 + 7 + 3 lookahead`.
    pub fn observation_size(&self) -> usize {
        STATE_NAMES.len() + ERROR_NAMES.len() + 3 * self.lookahead
    }

    /// The name of each observation entry, in order (`ref1_dx` is the first point ahead).
    pub fn observation_names(&self) -> Vec<String> {
        let mut names: Vec<String> = STATE_NAMES
            .iter()
            .chain(ERROR_NAMES.iter())
            .map(|s| s.to_string())
            .collect();
        for i in 1..=self.lookahead {
            for axis in ["dx", "dy", "dz"] {
                names.push(format!("ref{i}_{axis}"));
            }
        }
        names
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
    rate: Option<(RateLoop, [f64; 3])>,
}

impl Task {
    /// The task `cfg` for a vehicle with nominal parameters `params`.
    pub fn new(cfg: TaskConfig, params: Params) -> Result<Task, ConfigError> {
        cfg.validate(params.ts)?;
        let rate = match cfg.action {
            ActionMode::CollectiveRates { max_rates, gains } => {
                Some((RateLoop::new(params, gains), max_rates))
            }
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
    pub fn observe(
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
            Some((rate, max_rates)) => {
                let hover = p.hover_thrust_per_rotor();
                let sp = RateSetpoint {
                    thrust: 4.0 * thrust_of(action[0], hover, p.thrust_max),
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
        };
        assert_eq!(c.validate(ts).unwrap_err().field, "rate_gains[2]");
        assert_eq!(ActionMode::named("torques").unwrap_err().field, "action");
        let c = TaskConfig {
            lookahead: 2,
            ..TaskConfig::default()
        };
        let names = c.observation_names();
        assert_eq!(names.len(), c.observation_size());
        assert_eq!((names[2].as_str(), names[24].as_str()), ("psi", "ref2_dz"));
    }
}
