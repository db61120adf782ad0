//! The block-control transformation of Section III-B, eqs. (7)-(20), and the angular-reference
//! law (the red boxes of Fig. 4).
//!
//! Rotation (blocks A, B): `z1 = x̂_{1..3} − x1r`, pseudo-control
//! `x2r,k = B1^{-1}(−f1 + K1 z1)` (eq. 10), `z2 = x2 − x2r` (eq. 11), so that
//! `z1,k+1 = K1 z1,k + B1 z2,k` (eq. 12). `B1 = Ts W(φ, θ)` (rows 1-3 of Table I) has
//! `det B1 = Ts³ / cos θ`: it is singular only at θ = ±90°, where [`b1_inverse`] refuses.
//!
//! Translation (blocks C, D): `z3 = x̂_{7..9} − x7r..9r`, `x4r = B3^{-1}(−f3 + K2 z3)` (eq. 17)
//! with `B3 = Ts R` (always invertible), `z4 = x4 − x4r` (eq. 18).
//!
//! Yaw: the state and the reference are both unwrapped, and the yaw components of `z1` and `f1`
//! are *wrapped* to `(−π, π]` ([`attitude_error`]). A reference that winds past ±360° therefore
//! never asks for a turn of more than half a revolution, and a vehicle whose yaw was reported
//! wrapped still follows the shortest way.
//!
//! Angular references: see [`tilt_for_specific_force`] (the law we fly, deviation from the paper
//! documented there) and [`held_tilt`] (DESIGN.md section 5 step 4, kept for comparison).

use crate::controller::{ControlError, MIN_COS_THETA};
use crate::math::{clamp, sat, sin_cos, wrap_pi};
use nalgebra::{Matrix3, Vector3};

/// The Schur gains of the block transformation and the tilt law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockGains {
    /// `K1 = diag(k1)`, attitude error contraction per step (entries in (0, 1)).
    pub k1: [f64; 3],
    /// `K2 = diag(k2)`, position error contraction per step (entries in (0, 1)).
    pub k2: [f64; 3],
    /// `k3`, horizontal velocity error contraction per step used by the tilt law (in (0, 1)).
    pub k3: f64,
}

impl Default for BlockGains {
    fn default() -> Self {
        // Tuned on `rossler` and `circle_wind` (time constants -Ts/ln k: attitude 0.09 s,
        // horizontal velocity 0.19 s, position 0.39 s). DESIGN's starting point (0.85, 0.985,
        // 0.95) also meets the targets with the look-ahead law, by a smaller margin in wind;
        // K1 = 0.95 with these K2, k3 diverges (inner loop too slow for the outer one).
        BlockGains {
            k1: [0.8, 0.8, 0.8],
            k2: [0.95, 0.95, 0.95],
            k3: 0.9,
        }
    }
}

impl BlockGains {
    /// True when every gain is a Schur scalar (in `(0, 1)`; 0 would be dead-beat, excluded).
    pub fn is_schur(&self) -> bool {
        self.k1
            .iter()
            .chain(self.k2.iter())
            .chain(core::iter::once(&self.k3))
            .all(|k| *k > 0.0 && *k < 1.0)
    }
}

/// `x − x_ref` for Euler angles, with the yaw component wrapped to `(−π, π]`.
pub fn attitude_error(att: &Vector3<f64>, att_ref: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        att.x - att_ref.x,
        att.y - att_ref.y,
        wrap_pi(att.z - att_ref.z),
    )
}

/// `B1^{-1}` in closed form: `W^{-1} / Ts` with `W` the Euler-rate matrix, refusing the
/// singularity `|cos θ| < MIN_COS_THETA`.
pub fn b1_inverse(ts: f64, phi: f64, theta: f64) -> Result<Matrix3<f64>, ControlError> {
    let (sf, cf) = sin_cos(phi);
    let (st, ct) = sin_cos(theta);
    // Written so that a NaN angle or period is refused too.
    let usable = ct.abs() >= MIN_COS_THETA && ts > 0.0;
    if !usable {
        return Err(ControlError::SingularAttitude { theta });
    }
    Ok(Matrix3::new(1.0, 0.0, -st, 0.0, cf, sf * ct, 0.0, -sf, cf * ct) / ts)
}

/// `θ` if `|cos θ| >= MIN_COS_THETA`, else the nearest angle (same sign of sine and cosine)
/// where `|cos θ| = 2 MIN_COS_THETA` (twice the threshold, so rounding cannot land it below). For the one-step-ahead `B1` built on a *predicted* pitch:
/// only a measured singular attitude is refused.
pub fn pitch_off_singularity(theta: f64) -> f64 {
    let (st, ct) = sin_cos(theta);
    if ct.abs() >= MIN_COS_THETA || ct.is_nan() {
        return theta;
    }
    let m = 2.0 * MIN_COS_THETA;
    let c = if ct < 0.0 { -m } else { m };
    let s = libm::sqrt(1.0 - m * m);
    libm::atan2(if st < 0.0 { -s } else { s }, c)
}

/// Eq. (10): the rate pseudo-control `x2r = B1^{-1} (−f1 + K1 z1)`.
pub fn rotational_pseudo_control(
    b1_inv: &Matrix3<f64>,
    f1: &Vector3<f64>,
    z1: &Vector3<f64>,
    k1: &[f64; 3],
) -> Vector3<f64> {
    b1_inv * (-f1 + Vector3::from(*k1).component_mul(z1))
}

/// Eq. (17): the body-velocity pseudo-control `x4r = B3^{-1} (−f3 + K2 z3)` with `B3 = Ts R`,
/// so `B3^{-1} = Rᵀ / Ts`.
pub fn translational_pseudo_control(
    ts: f64,
    rotation: &Matrix3<f64>,
    f3: &Vector3<f64>,
    z3: &Vector3<f64>,
    k2: &[f64; 3],
) -> Vector3<f64> {
    rotation.transpose() * (-f3 + Vector3::from(*k2).component_mul(z3)) / ts
}

/// Smallest vertical share of the requested specific force the tilt law accepts, as a fraction
/// of g: a request to fall faster than this is flown level rather than inverted.
pub const MIN_LIFT_FRACTION: f64 = 0.2;

/// The angular reference we fly ("red boxes", deviation from eq. (6)'s small-angle rows):
/// the roll and pitch that point the thrust axis `b3` along the desired specific force.
///
/// `specific_force` is `a_d + g e3 − d` in inertial axes (m/s²): the desired acceleration plus
/// gravity minus the known disturbance acceleration. With the 3-2-1 rotation,
/// `Rz(−ψ) b3 = [cφ sθ, −sφ, cφ cθ]`, so `φ = asin(−b3'_y)` and `θ = atan2(b3'_x, b3'_z)`;
/// this uses the full rotation, not only the rows of block D linearised in the tilt. Each angle
/// is clamped to `±tilt_max`; the vertical component is kept above `MIN_LIFT_FRACTION g`.
/// Returns `(φ_r, θ_r)`; a non-finite request gives level flight.
pub fn tilt_for_specific_force(
    specific_force: &Vector3<f64>,
    psi: f64,
    gravity: f64,
    tilt_max: f64,
) -> (f64, f64) {
    let (sp, cp) = sin_cos(psi);
    let f = specific_force;
    let fz = f.z.max(MIN_LIFT_FRACTION * gravity);
    // Rotate the horizontal part into the yaw frame.
    let fx = cp * f.x + sp * f.y;
    let fy = -sp * f.x + cp * f.y;
    // Only the direction matters: a hypot-style norm does not overflow for huge requests.
    let n = libm::hypot(libm::hypot(fx, fy), fz);
    if !n.is_finite() || n <= 0.0 {
        return (0.0, 0.0);
    }
    let phi = libm::asin(clamp(-fy / n, -1.0, 1.0));
    let theta = libm::atan2(fx, fz);
    (sat(phi, tilt_max), sat(theta, tilt_max))
}

/// DESIGN.md section 5 step 4, the prototype's law (kept for comparison, not the default):
/// solve rows 10 and 11 of the model for the tilt that makes the body velocity error contract
/// by `k3` in one step.
///
/// `x4r_next` is `x4r,k+1`, `x4r_now` is `x4r,k`, `v` the measured body velocity, `rates` the
/// measured body rates, `learned` the learned terms `[w10_5 z7, w11_5 z8]` (m/s per step).
#[allow(clippy::too_many_arguments)]
pub fn held_tilt(
    ts: f64,
    gravity: f64,
    k3: f64,
    theta_now: f64,
    x4r_next: &Vector3<f64>,
    x4r_now: &Vector3<f64>,
    v: &Vector3<f64>,
    rates: &Vector3<f64>,
    learned: [f64; 2],
    tilt_max: f64,
) -> (f64, f64) {
    let (p, q, r) = (rates.x, rates.y, rates.z);
    let s_theta =
        (x4r_next.x + k3 * (v.x - x4r_now.x) - v.x - ts * (r * v.y - q * v.z) - learned[0])
            / (ts * gravity);
    let theta = libm::asin(clamp(s_theta, -1.0, 1.0));
    let ct = libm::cos(theta_now).max(MIN_COS_THETA);
    let s_phi = (x4r_next.y + k3 * (v.y - x4r_now.y) - v.y - ts * (p * v.z - r * v.x) - learned[1])
        / (-ts * gravity * ct);
    let phi = libm::asin(clamp(s_phi, -1.0, 1.0));
    (sat(phi, tilt_max), sat(theta, tilt_max))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{euler_rate_matrix, rotation_body_to_inertial};
    use core::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn b1_inverse_is_the_inverse_and_singular_only_at_90_deg() {
        let ts = 0.02;
        for &(phi, theta) in &[(0.0, 0.0), (0.3, -0.7), (-1.2, 1.4), (2.0, -1.5)] {
            let b1 = euler_rate_matrix(phi, theta) * ts;
            let inv = b1_inverse(ts, phi, theta).unwrap();
            assert!((b1 * inv - Matrix3::identity()).abs().max() < 1e-9);
            let det = ts * ts * ts / libm::cos(theta);
            assert!((b1.determinant() - det).abs() < 1e-9 * det.abs());
        }
        assert!(matches!(
            b1_inverse(ts, 0.1, FRAC_PI_2),
            Err(ControlError::SingularAttitude { .. })
        ));
        assert!(b1_inverse(ts, 0.1, -FRAC_PI_2).is_err());
        assert!(b1_inverse(ts, 0.1, f64::NAN).is_err());
        // The predicted-pitch guard: unchanged away from ±90°, usable at it.
        assert_eq!(pitch_off_singularity(0.3), 0.3);
        for th in [FRAC_PI_2, -FRAC_PI_2, 1.5 + 0.02 * 3.5, 3.0 * FRAC_PI_2] {
            let c = pitch_off_singularity(th);
            assert!(b1_inverse(ts, 0.1, c).is_ok(), "{th} -> {c}");
            assert!((libm::sin(c) - libm::sin(th)).abs() < 1e-5);
        }
    }

    #[test]
    fn yaw_error_is_wrapped() {
        let e = attitude_error(
            &Vector3::new(0.0, 0.0, 0.1),
            &Vector3::new(0.0, 0.0, 4.0 * PI - 0.1),
        );
        assert!((e.z - 0.2).abs() < 1e-12);
    }

    #[test]
    fn tilt_points_b3_along_the_specific_force() {
        let g = 10.0;
        for &(fx, fy, psi) in &[(1.0, 0.0, 0.0), (0.5, -2.0, 0.7), (-1.5, 1.0, 3.0)] {
            let f = Vector3::new(fx, fy, g);
            let (phi, theta) = tilt_for_specific_force(&f, psi, g, 0.8);
            let b3 = rotation_body_to_inertial(phi, theta, psi) * Vector3::z();
            assert!(
                (b3 - f.normalize()).norm() < 1e-12,
                "{b3} vs {}",
                f.normalize()
            );
        }
        // Positive pitch for +x force, negative roll for +y force (psi = 0).
        let (phi, theta) = tilt_for_specific_force(&Vector3::new(1.0, 1.0, g), 0.0, g, 0.8);
        assert!(theta > 0.0 && phi < 0.0);
        // The clamp holds.
        let (phi, theta) = tilt_for_specific_force(&Vector3::new(100.0, -100.0, g), 0.0, g, 0.5);
        assert!(phi.abs() <= 0.5 && theta.abs() <= 0.5);
        assert_eq!(
            tilt_for_specific_force(&Vector3::new(f64::NAN, 0.0, g), 0.0, g, 0.5),
            (0.0, 0.0)
        );
    }

    #[test]
    fn huge_finite_requests_keep_their_direction() {
        let f = Vector3::new(1e200, 0.0, 1e200);
        let (phi, theta) = tilt_for_specific_force(&f, 0.0, 9.81, 1.0);
        assert_eq!(phi, 0.0);
        assert!((theta - core::f64::consts::FRAC_PI_4).abs() < 1e-12);
    }

    #[test]
    fn translational_pseudo_control_contracts_the_position_error() {
        let ts = 0.02;
        let r = rotation_body_to_inertial(0.1, -0.2, 0.5);
        let p = Vector3::new(1.0, 2.0, 3.0);
        let p_r = Vector3::new(1.01, 1.98, 3.0);
        let p_r_next = Vector3::new(1.02, 1.99, 3.01);
        let k2 = [0.9, 0.95, 0.98];
        let z3 = p - p_r;
        let f3 = p - p_r_next;
        let x4r = translational_pseudo_control(ts, &r, &f3, &z3, &k2);
        // With x4 = x4r, eq. (17) gives z3,k+1 = K2 z3,k.
        let z3_next = p + r * x4r * ts - p_r_next;
        assert!((z3_next - Vector3::from(k2).component_mul(&z3)).norm() < 1e-14);
    }
}
