//! The task's own termination: limits on the position error and the tilt, checked on the true
//! state after each step on top of the scenario's `[limits]`.

use crate::error::ConfigError;
use neuroquad_core::math::clamp;
use neuroquad_core::model::Trig;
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
        self.exceeded_at(truth, None, r)
    }

    /// The cosine `cos(phi) cos(theta)` at or above which [`Limits::exceeded_with`] takes a
    /// tilt as within the limit without the exact test: the limit's cosine plus a margin of
    /// 1e-9, a tilt of at least 1e-9 rad, where the two computations differ by a few 1e-16.
    pub fn tilt_shortcut(&self) -> f64 {
        crate::runner::tilt_shortcut(self.max_tilt_deg)
    }

    /// [`Limits::exceeded`] given `trig`, the sines and cosines of `truth`'s attitude (the
    /// integrator's): a tilt whose cosine `cos(phi) cos(theta)` is clearly above the limit's
    /// (by far more than the rounding of either computation) is within it, and the exact test
    /// runs only near the limit. The answer is [`Limits::exceeded`]'s.
    pub fn exceeded_with(&self, truth: &State, trig: &Trig, r: &RefPoint) -> Option<String> {
        self.exceeded_at(truth, Some((trig, self.tilt_shortcut())), r)
    }

    /// The test, with the shortcut through `trig` above the cosine `shortcut` when given.
    #[inline]
    pub(super) fn exceeded_at(
        &self,
        truth: &State,
        trig: Option<(&Trig, f64)>,
        r: &RefPoint,
    ) -> Option<String> {
        let ep = (truth.position() - r.pos).norm();
        if ep.is_nan() || ep > self.max_position_error_m {
            return Some(format!(
                "position error {ep:.3} m beyond the task's limits.max_position_error_m = {} m",
                self.max_position_error_m
            ));
        }
        if let Some((t, shortcut)) = trig {
            if t.cf * t.ct >= shortcut {
                return None;
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// The shortcut through the integrator's sines and cosines gives the exact test's answer,
    /// right at the limit too (angles a few ulp either side of it).
    #[test]
    fn the_tilt_shortcut_answers_as_the_exact_test() {
        let r = RefPoint {
            pos: Vector3::zeros(),
            ..RefPoint::default()
        };
        for max in [1e-6, 0.5, 30.0, 60.0, 89.0, 90.0] {
            let limits = Limits {
                max_position_error_m: 1.0,
                max_tilt_deg: max,
            };
            let edge = max.to_radians();
            for &phi in &crate::runner::tilt_edge_angles(edge) {
                for &theta in &[0.0, 1e-12, -1e-9, 0.25 * edge] {
                    let x = State {
                        phi,
                        theta,
                        ..State::default()
                    };
                    let exact = limits.exceeded(&x, &r);
                    let quick = limits.exceeded_with(&x, &Trig::of(&x), &r);
                    assert_eq!(quick, exact, "max {max} deg, phi {phi:e}, theta {theta:e}");
                }
            }
        }
    }
}
