//! How a step is scored: the reward's weights and the reward of one step, on the true state
//! after the step against the reference then (the module documentation of [`super`] gives the
//! formula).

use super::{Task, ACTION_SIZE};
use crate::error::ConfigError;
use nalgebra::Matrix3;
use neuroquad_core::math::{clamp, wrap_pi};
use neuroquad_core::model::rotation_body_to_inertial;
use neuroquad_core::reference::RefPoint;
use neuroquad_core::state::State;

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

impl Task {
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
        let rot = rotation_body_to_inertial(truth.phi, truth.theta, truth.psi);
        self.reward_rotated(truth, &rot, r, action, previous, failed)
    }

    /// [`Task::reward`] with `rot`, the rotation of `truth`'s attitude, already computed (the
    /// same number).
    pub fn reward_rotated(
        &self,
        truth: &State,
        rot: &Matrix3<f64>,
        r: &RefPoint,
        action: &[f64; ACTION_SIZE],
        previous: &[f64; ACTION_SIZE],
        failed: bool,
    ) -> f64 {
        let w = &self.cfg.reward;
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
