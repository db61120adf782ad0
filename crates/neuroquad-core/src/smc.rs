//! The non-switching discrete-time sliding mode of Section III-C, eqs. (21)-(23).
//!
//! With `S_{k+1} = f̃_k + v_k`, the equivalent control `v_eq = −f̃_k` puts the state on the
//! manifold in one step. The law keeps it when it fits the actuator and otherwise applies the
//! bound in the same direction:
//!
//! ```text
//! v = v_eq                    if ‖v_eq‖ ≤ v0
//! v = v0 v_eq / ‖v_eq‖        otherwise
//! ```
//!
//! If `v0` exceeds the bound of the disturbance the manifold is reached in finitely many steps
//! and then held, with no switching and no chattering.
//!
//! Bounds from the actuator limits (`docs/src/design/paper.md`, "The sliding mode"):
//! `v1,0 = Ts τ_max / I_max` for the rotational law (a bound on the rate change per step;
//! deviation: the paper leaves `I` unspecified, the largest moment of inertia makes every axis'
//! moment `≤ τ_max`), and
//! `v2,0 = Ts 4 T_max / m` for the translational law.

use crate::real::Real;

use crate::params::Params;
use nalgebra::Vector3;

/// Eqs. (22)/(23): `v_eq` if it fits inside the ball of radius `v0`, else `v0` along `v_eq`.
///
/// A non-finite `v_eq` gives zero (no request) rather than a NaN; `v0 ≤ 0` gives zero.
pub fn saturate(v_eq: &Vector3<Real>, v0: Real) -> Vector3<Real> {
    let n = v_eq.norm();
    let usable = n.is_finite() && v0 > 0.0;
    if !usable {
        return Vector3::zeros();
    }
    if n <= v0 {
        *v_eq
    } else {
        v_eq * (v0 / n)
    }
}

/// The scalar case of [`saturate`] (the one actuated row of block D).
pub fn saturate_scalar(v_eq: Real, v0: Real) -> Real {
    saturate(&Vector3::new(v_eq, 0.0, 0.0), v0).x
}

/// A rate bound on the control (beyond the paper): `v` moved from `prev` by at most `delta` in
/// norm, along the same direction (`v` itself when it is within `delta`; `delta = ∞` is no
/// bound; a non-finite `prev` or `v`, or `delta ≤ 0`, gives `prev` when it is finite, else
/// zero).
pub fn rate_bound(prev: &Vector3<Real>, v: &Vector3<Real>, delta: Real) -> Vector3<Real> {
    if delta == Real::INFINITY && v.iter().all(|c| c.is_finite()) {
        return *v;
    }
    let safe_prev = if prev.iter().all(|c| c.is_finite()) {
        *prev
    } else {
        Vector3::zeros()
    };
    safe_prev + saturate(&(v - safe_prev), delta)
}

/// The scalar case of [`rate_bound`].
pub fn rate_bound_scalar(prev: Real, v: Real, delta: Real) -> Real {
    rate_bound(
        &Vector3::new(prev, 0.0, 0.0),
        &Vector3::new(v, 0.0, 0.0),
        delta,
    )
    .x
}

/// The two saturation radii of eqs. (22) and (23).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcBounds {
    /// `v1,0`: largest rate change per step the rotational law may ask for, rad/s.
    pub v1_0: Real,
    /// `v2,0`: largest body-velocity change per step the translational law may ask for, m/s.
    pub v2_0: Real,
}

impl SmcBounds {
    /// Bounds from the actuator limits: `v1,0 = Ts τ_max / max(I)`, `v2,0 = Ts 4 T_max / m`.
    pub fn from_params(params: &Params, tau_max: Real) -> Self {
        let i_max = params.inertia.iter().copied().fold(0.0, Real::max);
        SmcBounds {
            v1_0: params.ts * tau_max / i_max,
            v2_0: params.ts * 4.0 * params.thrust_max / params.mass,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::QBALL_X4;

    #[test]
    fn inside_the_bound_the_equivalent_control_is_returned_unchanged() {
        let v = Vector3::new(0.1, -0.2, 0.05);
        assert_eq!(saturate(&v, 0.5), v);
        // On the boundary itself.
        let v = Vector3::new(0.3, 0.4, 0.0);
        assert_eq!(saturate(&v, 0.5), v);
    }

    #[test]
    fn outside_the_bound_it_is_v0_along_v_eq() {
        let v = Vector3::new(3.0, -4.0, 12.0); // norm 13
        let s = saturate(&v, 0.5);
        assert!((s.norm() - 0.5).abs() < 1e-15);
        // Same direction: parallel and positively scaled.
        assert!(s.cross(&v).norm() < 1e-12);
        assert!(s.dot(&v) > 0.0);
        assert!((s - v * (0.5 / 13.0)).abs().max() < 1e-16);
        assert_eq!(saturate_scalar(-2.0, 0.5), -0.5);
        assert_eq!(saturate_scalar(0.25, 0.5), 0.25);
    }

    #[test]
    fn non_finite_requests_give_zero() {
        assert_eq!(
            saturate(&Vector3::new(Real::NAN, 0.0, 0.0), 1.0),
            Vector3::zeros()
        );
        assert_eq!(
            saturate(&Vector3::new(Real::INFINITY, 0.0, 0.0), 1.0),
            Vector3::zeros()
        );
    }

    #[test]
    fn bounds_follow_the_actuator_limits() {
        let b = SmcBounds::from_params(&QBALL_X4, 1.0);
        assert!((b.v1_0 - 0.02 / 0.04).abs() < 1e-15);
        assert!((b.v2_0 - 0.02 * 60.0 / 1.4).abs() < 1e-15);
    }
}
