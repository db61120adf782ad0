//! The task's own termination: limits on the position error and the tilt, checked on the true
//! state after each step on top of the scenario's `[limits]`.

use crate::error::ConfigError;
use neuroquad_core::math::clamp;
use neuroquad_core::reference::RefPoint;
use neuroquad_core::state::State;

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
