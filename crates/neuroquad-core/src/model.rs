//! The nominal model of eq. (4), with the corrections of `docs/src/design/paper.md` ("Typos"), and
//! its explicit-Euler discretisation (the structure of Table I).
//!
//! Corrections applied: in `x7-dot` the `x12` term is `c(phi) s(theta) c(psi) + s(phi) s(psi)`
//! (a plus, as in the rotation matrix); in Table I `Omega_{9,3} = Ts s(phi) c(theta)`.
//! The force terms `D/m_G` are passed in by the caller: the controller's nominal model uses
//! zero drag, the truth plant (in `neuroquad-sim`) computes its own.

use crate::real::Real;

use crate::math::sin_cos;
use crate::params::Params;
use crate::state::{State, Wrench};
use nalgebra::{Matrix3, Vector3};

/// Sines and cosines of the three Euler angles, computed once and shared by the rotation, the
/// Euler-rate matrix and gravity in body axes (the hot paths evaluate all three at one state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trig {
    /// `sin(phi)`.
    pub sf: Real,
    /// `cos(phi)`.
    pub cf: Real,
    /// `sin(theta)`.
    pub st: Real,
    /// `cos(theta)`.
    pub ct: Real,
    /// `sin(psi)`.
    pub sp: Real,
    /// `cos(psi)`.
    pub cp: Real,
}

impl Trig {
    /// The sines and cosines of `phi`, `theta`, `psi`.
    #[inline]
    pub fn new(phi: Real, theta: Real, psi: Real) -> Self {
        let (sf, cf) = sin_cos(phi);
        let (st, ct) = sin_cos(theta);
        let (sp, cp) = sin_cos(psi);
        Trig {
            sf,
            cf,
            st,
            ct,
            sp,
            cp,
        }
    }

    /// The sines and cosines of the attitude of `x`.
    #[inline]
    pub fn of(x: &State) -> Self {
        Trig::new(x.phi, x.theta, x.psi)
    }

    /// [`rotation_body_to_inertial`] from these values.
    #[inline]
    pub fn rotation(&self) -> Matrix3<Real> {
        let Trig {
            sf,
            cf,
            st,
            ct,
            sp,
            cp,
        } = *self;
        Matrix3::new(
            ct * cp,
            sf * st * cp - cf * sp,
            cf * st * cp + sf * sp,
            ct * sp,
            sf * st * sp + cf * cp,
            cf * st * sp - sf * cp,
            -st,
            sf * ct,
            cf * ct,
        )
    }

    /// [`euler_rate_matrix`] from these values (psi is not used).
    #[inline]
    pub fn euler_rate_matrix(&self) -> Matrix3<Real> {
        let Trig { sf, cf, st, ct, .. } = *self;
        let tt = st / ct;
        Matrix3::new(1.0, sf * tt, cf * tt, 0.0, cf, -sf, 0.0, sf / ct, cf / ct)
    }

    /// [`gravity_body`] from these values.
    #[inline]
    pub fn gravity_body(&self, g: Real) -> Vector3<Real> {
        let Trig { sf, cf, st, ct, .. } = *self;
        Vector3::new(g * st, -g * sf * ct, -g * cf * ct)
    }
}

/// The rotation `I R B` of the 3-2-1 Euler sequence: body vectors to inertial vectors.
pub fn rotation_body_to_inertial(phi: Real, theta: Real, psi: Real) -> Matrix3<Real> {
    Trig::new(phi, theta, psi).rotation()
}

/// The matrix `W` of `[phi, theta, psi]' = W [p, q, r]` (rows 1-3 of eq. 4).
///
/// Contains `1/cos(theta)`: the caller must keep theta away from +-pi/2.
pub fn euler_rate_matrix(phi: Real, theta: Real) -> Matrix3<Real> {
    Trig::new(phi, theta, 0.0).euler_rate_matrix()
}

/// Gravity in body axes per unit mass: `[g s(theta), -g s(phi) c(theta), -g c(phi) c(theta)]`.
pub fn gravity_body(g: Real, phi: Real, theta: Real) -> Vector3<Real> {
    Trig::new(phi, theta, 0.0).gravity_body(g)
}

/// Right-hand side of eq. (4) for the nominal vehicle: `x' = f(x, u) + [0; D/m]`.
///
/// `drag_accel_body` is `D / m_G` in body axes (m/s^2); pass zero for the model the controller
/// designs with. Rigid-body rotation uses the full Euler equations with diagonal inertia.
pub fn derivative(params: &Params, x: &State, u: &Wrench, drag_accel_body: Vector3<Real>) -> State {
    derivative_with(params, x, &Trig::of(x), u, drag_accel_body)
}

/// [`derivative`] with the sines and cosines of `x`'s attitude already computed
/// (`trig = Trig::of(x)`), for a caller that needs them too.
#[inline]
pub fn derivative_with(
    params: &Params,
    x: &State,
    trig: &Trig,
    u: &Wrench,
    drag_accel_body: Vector3<Real>,
) -> State {
    let [i1, i2, i3] = params.inertia;
    let att_dot = trig.euler_rate_matrix() * x.rates();
    let rates_dot = Vector3::new(
        -(i3 - i2) / i1 * x.q * x.r + u.roll / i1,
        -(i1 - i3) / i2 * x.p * x.r + u.pitch / i2,
        -(i2 - i1) / i3 * x.p * x.q + u.yaw / i3,
    );
    let vb = x.velocity_body();
    let pos_dot = trig.rotation() * vb;
    let vel_dot = -x.rates().cross(&vb)
        + drag_accel_body
        + trig.gravity_body(params.gravity)
        + Vector3::new(0.0, 0.0, u.thrust / params.mass);
    let mut d = State::default();
    d.set_attitude(att_dot);
    d.set_rates(rates_dot);
    d.set_position(pos_dot);
    d.set_velocity_body(vel_dot);
    d
}

/// One explicit-Euler step of eq. (4) with period `Ts`: exactly the fixed-weight part of the
/// RHONN (Table I) with the nominal rate neurons. Used as the reference model in tests and by the
/// nominal (no-learning) controller.
pub fn euler_step(params: &Params, x: &State, u: &Wrench) -> State {
    x.add_scaled(params.ts, &derivative(params, x, u, Vector3::zeros()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::QBALL_X4;

    #[test]
    fn rotation_is_orthonormal_and_matches_axis_signs() {
        let r = rotation_body_to_inertial(0.3, -0.4, 2.0);
        let e = r * r.transpose() - Matrix3::identity();
        assert!(e.norm() < crate::real::tol(1e-12));
        assert!((r.determinant() - 1.0).abs() < crate::real::tol(1e-12));
        // Positive pitch tilts thrust (body z) toward +x; positive roll toward -y.
        let bz = rotation_body_to_inertial(0.0, 0.1, 0.0) * Vector3::z();
        assert!(bz.x > 0.0);
        let bz = rotation_body_to_inertial(0.1, 0.0, 0.0) * Vector3::z();
        assert!(bz.y < 0.0);
    }

    #[test]
    fn trig_matrices_equal_the_angle_functions_bit_for_bit() {
        let (phi, theta, psi) = (0.31, -0.47, 2.2);
        let t = Trig::new(phi, theta, psi);
        assert_eq!(t.rotation(), rotation_body_to_inertial(phi, theta, psi));
        assert_eq!(t.euler_rate_matrix(), euler_rate_matrix(phi, theta));
        assert_eq!(t.gravity_body(9.81), gravity_body(9.81, phi, theta));
    }

    #[test]
    fn hover_is_an_equilibrium_of_the_nominal_model() {
        let x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.7);
        let u = Wrench {
            thrust: QBALL_X4.mass * QBALL_X4.gravity,
            ..Wrench::default()
        };
        let d = derivative(&QBALL_X4, &x, &u, Vector3::zeros());
        assert!(d
            .to_array()
            .iter()
            .all(|v| v.abs() < crate::real::tol(1e-12)));
    }

    #[test]
    fn x7_dot_uses_the_corrected_plus_sign() {
        // Pure body-w velocity, rolled and yawed: x7' must equal the rotation's (1,3) entry.
        let (phi, theta, psi) = (0.2, 0.3, 0.9);
        let x = State {
            phi,
            theta,
            psi,
            w: 1.0,
            ..State::default()
        };
        let d = derivative(&QBALL_X4, &x, &Wrench::default(), Vector3::zeros());
        let expect = phi.cos() * theta.sin() * psi.cos() + phi.sin() * psi.sin();
        assert!((d.x - expect).abs() < crate::real::tol(1e-14));
    }
}
