//! The horizon filter's output predictor state ([`super::horizon`], PX4 EKF2's output
//! predictor): position, velocity and attitude at one instant, carried over an interval's
//! IMU deltas and moved rigidly when the delayed filter's estimate moves.

use super::interval::Delta;
use super::propagate::{renormalise, Nominal};
use crate::real::{span, Real, Time};
use nalgebra::{UnitQuaternion, Vector3};

/// Position, velocity and attitude of the output predictor at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Output {
    pub(super) t: Time,
    pub(super) p: Vector3<Real>,
    pub(super) v: Vector3<Real>,
    pub(super) q: UnitQuaternion<Real>,
}

impl Output {
    /// The rotation `δR = R̂ R_oᵀ` that takes `from`'s attitude to `to`'s.
    pub(super) fn turn(from: &Output, to: &Output) -> UnitQuaternion<Real> {
        to.q * from.q.inverse()
    }

    pub(super) fn of(t: Time, x: &Nominal) -> Self {
        Output {
            t,
            p: x.p,
            v: x.v,
            q: x.q,
        }
    }

    /// Carried over the interval `d` (module doc of [`super::interval`]).
    pub(super) fn then(&self, d: &Delta, gravity: Real) -> Output {
        let g = Vector3::new(0.0, 0.0, -gravity);
        let t = d.dt;
        Output {
            t: self.t + Time::from(t),
            p: self.p + self.v * t + self.q * d.dp + g * (0.5 * t * t),
            v: self.v + self.q * d.dv + g * t,
            q: self.q * d.dq,
        }
    }

    /// Move rigidly with the path whose point at `from.t` goes from `from` to `to` (the horizon filter's
    /// module doc, "Output predictor"); `dr` is `to.q from.qᵀ` ([`Output::turn`], the same for every output
    /// moved).
    pub(super) fn correct(
        &mut self,
        from: &Output,
        to: &Output,
        dr: &UnitQuaternion<Real>,
        gravity: Real,
    ) {
        let g = Vector3::new(0.0, 0.0, -gravity);
        let s = span(from.t, self.t);
        self.v = to.v + dr * (self.v - from.v - g * s) + g * s;
        self.p = to.p
            + to.v * s
            + dr * (self.p - from.p - from.v * s - g * (0.5 * s * s))
            + g * (0.5 * s * s);
        self.q = renormalise(dr * self.q);
    }
}
