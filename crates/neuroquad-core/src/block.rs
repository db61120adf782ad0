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
//! documented there) and [`held_tilt`] (rows 10-11 of block D held one step, kept for comparison;
//! `docs/src/design/neural-smc.md`).

use crate::real::{self, Real};

use crate::controller::{ControlError, MIN_COS_THETA};
use crate::math::{clamp, sat, sin_cos, wrap_pi};
use nalgebra::{Matrix3, Vector3};

/// The Schur gains of the block transformation and the tilt law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockGains {
    /// `K1 = diag(k1)`, attitude error contraction per step (entries in (0, 1)).
    pub k1: [Real; 3],
    /// `K2 = diag(k2)`, position error contraction per step (entries in (0, 1)).
    pub k2: [Real; 3],
    /// `k3`, horizontal velocity error contraction per step used by the tilt law (in (0, 1)).
    pub k3: Real,
}

impl Default for BlockGains {
    fn default() -> Self {
        // Tuned on `rossler` and `circle_wind` (time constants -Ts/ln k: attitude 0.09 s,
        // horizontal velocity 0.19 s, position 0.39 s). The textbook starting point (0.85, 0.985,
        // 0.95) also meets the targets with the look-ahead law, by a smaller margin in wind;
        // K1 = 0.95 with these K2, k3 is several times worse (inner loop too slow for the outer
        // one; docs/src/results/neural-smc-variants.md has the numbers).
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
pub fn attitude_error(att: &Vector3<Real>, att_ref: &Vector3<Real>) -> Vector3<Real> {
    Vector3::new(
        att.x - att_ref.x,
        att.y - att_ref.y,
        wrap_pi(att.z - att_ref.z),
    )
}

/// `B1^{-1}` in closed form: `W^{-1} / Ts` with `W` the Euler-rate matrix, refusing the
/// singularity `|cos θ| < MIN_COS_THETA`.
pub fn b1_inverse(ts: Real, phi: Real, theta: Real) -> Result<Matrix3<Real>, ControlError> {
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
pub fn pitch_off_singularity(theta: Real) -> Real {
    let (st, ct) = sin_cos(theta);
    if ct.abs() >= MIN_COS_THETA || ct.is_nan() {
        return theta;
    }
    let m = 2.0 * MIN_COS_THETA;
    let c = if ct < 0.0 { -m } else { m };
    let s = real::sqrt(1.0 - m * m);
    real::atan2(if st < 0.0 { -s } else { s }, c)
}

/// Eq. (10): the rate pseudo-control `x2r = B1^{-1} (−f1 + K1 z1)`.
pub fn rotational_pseudo_control(
    b1_inv: &Matrix3<Real>,
    f1: &Vector3<Real>,
    z1: &Vector3<Real>,
    k1: &[Real; 3],
) -> Vector3<Real> {
    b1_inv * (-f1 + Vector3::from(*k1).component_mul(z1))
}

/// Eq. (17): the body-velocity pseudo-control `x4r = B3^{-1} (−f3 + K2 z3)` with `B3 = Ts R`,
/// so `B3^{-1} = Rᵀ / Ts`.
pub fn translational_pseudo_control(
    ts: Real,
    rotation: &Matrix3<Real>,
    f3: &Vector3<Real>,
    z3: &Vector3<Real>,
    k2: &[Real; 3],
) -> Vector3<Real> {
    rotation.transpose() * (-f3 + Vector3::from(*k2).component_mul(z3)) / ts
}

/// Smallest vertical share of the requested specific force the tilt law accepts, as a fraction
/// of g: a request to fall faster than this is flown level rather than inverted.
pub const MIN_LIFT_FRACTION: Real = 0.2;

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
    specific_force: &Vector3<Real>,
    psi: Real,
    gravity: Real,
    tilt_max: Real,
) -> (Real, Real) {
    let (sp, cp) = sin_cos(psi);
    let f = specific_force;
    let fz = f.z.max(MIN_LIFT_FRACTION * gravity);
    // Rotate the horizontal part into the yaw frame.
    let fx = cp * f.x + sp * f.y;
    let fy = -sp * f.x + cp * f.y;
    // Only the direction matters: a hypot-style norm does not overflow for huge requests.
    let n = real::hypot(real::hypot(fx, fy), fz);
    if !n.is_finite() || n <= 0.0 {
        return (0.0, 0.0);
    }
    let phi = real::asin(clamp(-fy / n, -1.0, 1.0));
    let theta = real::atan2(fx, fz);
    (sat(phi, tilt_max), sat(theta, tilt_max))
}

/// [`tilt_for_specific_force`] with a *cone* limit: the angle between the thrust axis and the
/// vertical is kept at or below `tilt_max` by shortening the horizontal part of the request
/// (its direction is kept), instead of clamping roll and pitch separately.
///
/// With per-axis clamps a request beyond the limit on both axes is flown at `cos φ cos θ =
/// cos² tilt_max` (60° of total tilt for 45° clamps) and in a *different horizontal direction*
/// than asked; the cone keeps the direction and the total tilt `acos(cos φ cos θ) ≤ tilt_max`.
/// Inside the cone both laws agree exactly.
pub fn tilt_in_cone(
    specific_force: &Vector3<Real>,
    psi: Real,
    gravity: Real,
    tilt_max: Real,
) -> (Real, Real) {
    let f = specific_force;
    let fz = f.z.max(MIN_LIFT_FRACTION * gravity);
    let h = real::hypot(f.x, f.y);
    // 1.5 rad (86°) keeps the tangent finite; any usable limit is far below it.
    let h_max = fz * real::tan(clamp(tilt_max, 0.0, 1.5));
    let f = if h > h_max && h.is_finite() {
        Vector3::new(f.x * (h_max / h), f.y * (h_max / h), fz)
    } else {
        Vector3::new(f.x, f.y, fz)
    };
    // Inside the cone |φ| ≤ tilt and |θ| ≤ tilt, so the per-axis clamp below is inactive
    // (it still guards rounding and non-finite input).
    tilt_for_specific_force(&f, psi, gravity, tilt_max)
}

/// One step of the angle-reference shaper: the next reference `r_{k+1}` towards `target`
/// from `r_k = prev` moving at `rate = (r_k − r_{k−1}) / Ts`, with the reference's rate change
/// per step bounded by `accel Ts` (`accel` in rad/s²).
///
/// The rate asked for is the largest one from which the reference can still stop on the
/// target decelerating at `accel`: moving at `n accel Ts` and braking by `accel Ts` a step it
/// covers `accel Ts² n (n + 1) / 2`, so `n = (√(1 + 8 |e| / (accel Ts²)) − 1) / 2` with
/// `e = target − r_k`; never more than `|e| / Ts` (land on the target). When the target's
/// rate changes by at most `accel Ts` per step and stays inside that braking envelope (one
/// step ahead, `|ė| ≲ accel Ts (√(1 + 8 |ė| / (accel Ts)) − 1) / 2`, e.g. `|ė| ≤ 0.5 rad/s`
/// for 17.7 rad/s² at 50 Hz) the shaper returns the target itself. Limitation: the braking
/// law assumes the target stops, so a target moving faster than that is followed with lag.
///
/// `accel = ∞` returns the target. Non-finite `prev` or `rate` (no history) return the target.
pub fn shape_reference(prev: Real, rate: Real, target: Real, accel: Real, ts: Real) -> Real {
    let usable = prev.is_finite() && rate.is_finite() && target.is_finite() && ts > 0.0;
    if !usable || accel == Real::INFINITY {
        return target;
    }
    let a = accel.max(0.0);
    let e = target - prev;
    let dv = a * ts;
    let n = if dv > 0.0 {
        0.5 * (real::sqrt(1.0 + 8.0 * e.abs() / (dv * ts)) - 1.0)
    } else {
        0.0
    };
    let wanted = real::copysign((n * dv).min(e.abs() / ts), e);
    let new_rate = rate + clamp(wanted - rate, -dv, dv);
    let next = prev + new_rate * ts;
    // Exactly the target when the limit did not act (no rounding drift in unsaturated flight).
    if (wanted - rate).abs() <= dv && (n * dv) >= e.abs() / ts {
        target
    } else {
        next
    }
}

/// [`shape_reference`] for a target that moves: the braking envelope is applied to the error
/// *relative to the target's motion*, so a target moving at `target_rate` (rad/s) is followed
/// without lag as long as its own rate changes by at most `accel Ts` per step, and a target that
/// jumps is still approached with the reference's rate change bounded by `accel Ts` per step.
///
/// The rate asked for is `target_rate + copysign(min(n accel Ts, |e| / Ts), e)` with `n` from
/// the same stopping law on the error relative to the moving target,
/// `e = target − (prev + target_rate Ts)` (see [`shape_reference`]); the new rate is within
/// `accel Ts` of `rate`. With `target_rate = 0` it asks for what [`shape_reference`] asks for.
/// Why: the stopping law assumes the target stops, so a tilt reference that keeps turning (the
/// fast circle of `circle_fast`) lags it by about two steps, which the vehicle flies as a
/// misdirected thrust: several times the position error on `circle_fast`.
///
/// `accel = ∞` returns the target; non-finite inputs return the target.
pub fn shape_moving_reference(
    prev: Real,
    rate: Real,
    target: Real,
    target_rate: Real,
    accel: Real,
    ts: Real,
) -> Real {
    let usable = prev.is_finite()
        && rate.is_finite()
        && target.is_finite()
        && target_rate.is_finite()
        && ts > 0.0;
    if !usable || accel == Real::INFINITY {
        return target;
    }
    let a = accel.max(0.0);
    // The error left if the reference moved with the target for one step.
    let e = target - (prev + target_rate * ts);
    let dv = a * ts;
    let n = if dv > 0.0 {
        0.5 * (real::sqrt(1.0 + 8.0 * e.abs() / (dv * ts)) - 1.0)
    } else {
        0.0
    };
    let wanted = target_rate + real::copysign((n * dv).min(e.abs() / ts), e);
    let new_rate = rate + clamp(wanted - rate, -dv, dv);
    if (wanted - rate).abs() <= dv && (n * dv) >= e.abs() / ts {
        target
    } else {
        prev + new_rate * ts
    }
}

/// Rows 10-11 of block D solved at step k and held one step, the simple law (kept for
/// comparison, not the default):
/// solve rows 10 and 11 of the model for the tilt that makes the body velocity error contract
/// by `k3` in one step.
///
/// `x4r_next` is `x4r,k+1`, `x4r_now` is `x4r,k`, `v` the measured body velocity, `rates` the
/// measured body rates, `learned` the learned terms `[w10_5 z7, w11_5 z8]` (m/s per step).
#[allow(clippy::too_many_arguments)]
pub fn held_tilt(
    ts: Real,
    gravity: Real,
    k3: Real,
    theta_now: Real,
    x4r_next: &Vector3<Real>,
    x4r_now: &Vector3<Real>,
    v: &Vector3<Real>,
    rates: &Vector3<Real>,
    learned: [Real; 2],
    tilt_max: Real,
) -> (Real, Real) {
    let (p, q, r) = (rates.x, rates.y, rates.z);
    let s_theta =
        (x4r_next.x + k3 * (v.x - x4r_now.x) - v.x - ts * (r * v.y - q * v.z) - learned[0])
            / (ts * gravity);
    let theta = real::asin(clamp(s_theta, -1.0, 1.0));
    let ct = real::cos(theta_now).max(MIN_COS_THETA);
    let s_phi = (x4r_next.y + k3 * (v.y - x4r_now.y) - v.y - ts * (p * v.z - r * v.x) - learned[1])
        / (-ts * gravity * ct);
    let phi = real::asin(clamp(s_phi, -1.0, 1.0));
    (sat(phi, tilt_max), sat(theta, tilt_max))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{euler_rate_matrix, rotation_body_to_inertial};
    use crate::real::consts::{FRAC_PI_2, PI};

    #[test]
    fn b1_inverse_is_the_inverse_and_singular_only_at_90_deg() {
        let ts = 0.02;
        for &(phi, theta) in &[(0.0, 0.0), (0.3, -0.7), (-1.2, 1.4), (2.0, -1.5)] {
            let b1 = euler_rate_matrix(phi, theta) * ts;
            let inv = b1_inverse(ts, phi, theta).unwrap();
            assert!((b1 * inv - Matrix3::identity()).abs().max() < crate::real::tol(1e-9));
            let det = ts * ts * ts / real::cos(theta);
            assert!((b1.determinant() - det).abs() < crate::real::tol(1e-9) * det.abs());
        }
        assert!(matches!(
            b1_inverse(ts, 0.1, FRAC_PI_2),
            Err(ControlError::SingularAttitude { .. })
        ));
        assert!(b1_inverse(ts, 0.1, -FRAC_PI_2).is_err());
        assert!(b1_inverse(ts, 0.1, Real::NAN).is_err());
        // The predicted-pitch guard: unchanged away from ±90°, usable at it.
        assert_eq!(pitch_off_singularity(0.3), 0.3);
        for th in [FRAC_PI_2, -FRAC_PI_2, 1.5 + 0.02 * 3.5, 3.0 * FRAC_PI_2] {
            let c = pitch_off_singularity(th);
            assert!(b1_inverse(ts, 0.1, c).is_ok(), "{th} -> {c}");
            assert!((real::sin(c) - real::sin(th)).abs() < crate::real::tol(1e-5));
        }
    }

    #[test]
    fn yaw_error_is_wrapped() {
        let e = attitude_error(
            &Vector3::new(0.0, 0.0, 0.1),
            &Vector3::new(0.0, 0.0, 4.0 * PI - 0.1),
        );
        assert!((e.z - 0.2).abs() < crate::real::tol(1e-12));
    }

    #[test]
    fn tilt_points_b3_along_the_specific_force() {
        let g = 10.0;
        for &(fx, fy, psi) in &[(1.0, 0.0, 0.0), (0.5, -2.0, 0.7), (-1.5, 1.0, 3.0)] {
            let f = Vector3::new(fx, fy, g);
            let (phi, theta) = tilt_for_specific_force(&f, psi, g, 0.8);
            let b3 = rotation_body_to_inertial(phi, theta, psi) * Vector3::z();
            assert!(
                (b3 - f.normalize()).norm() < crate::real::tol(1e-12),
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
            tilt_for_specific_force(&Vector3::new(Real::NAN, 0.0, g), 0.0, g, 0.5),
            (0.0, 0.0)
        );
    }

    #[test]
    fn the_cone_limits_the_total_tilt_and_keeps_the_direction() {
        let g = 9.81;
        let lim = real::consts::FRAC_PI_4;
        // Inside the cone it is the per-axis law exactly.
        let f = Vector3::new(2.0, -1.0, g);
        assert_eq!(
            tilt_in_cone(&f, 0.4, g, lim),
            tilt_for_specific_force(&f, 0.4, g, lim)
        );
        for &(fx, fy, psi) in &[(20.0, 20.0, 0.0), (-30.0, 5.0, 1.0), (0.0, -50.0, -2.0)] {
            let f = Vector3::new(fx, fy, g);
            let (phi, theta) = tilt_in_cone(&f, psi, g, lim);
            let b3 = rotation_body_to_inertial(phi, theta, psi) * Vector3::z();
            // Total tilt at the limit, horizontal direction as requested.
            assert!(
                (real::acos(b3.z) - lim).abs() < crate::real::tol(1e-12),
                "{b3}"
            );
            let h = Vector3::new(fx, fy, 0.0).normalize();
            assert!(
                (Vector3::new(b3.x, b3.y, 0.0).normalize() - h).norm() < crate::real::tol(1e-12)
            );
            // The per-axis clamp lets the same request tilt further (60° for 45° clamps).
            let (p2, t2) = tilt_for_specific_force(&f, psi, g, lim);
            assert!(real::cos(p2) * real::cos(t2) < b3.z - 1e-3 || fx * fy == 0.0);
        }
        assert_eq!(
            tilt_in_cone(&Vector3::new(Real::NAN, 0.0, g), 0.0, g, lim),
            (0.0, 0.0)
        );
    }

    #[test]
    fn the_shaper_passes_feasible_references_and_bounds_the_others() {
        let (ts, a) = (0.02, 17.7);
        // A slow target (acceleration below `a`, rate inside the braking envelope) is
        // returned exactly.
        let target = |k: usize| 0.3 * real::sin(k as Real * ts * 0.5);
        let (mut r, mut w) = (target(0), 0.15);
        for k in 1..500 {
            let n = shape_reference(r, w, target(k), a, ts);
            assert_eq!(n, target(k), "k = {k}");
            w = (n - r) / ts;
            r = n;
        }
        // A 45° step: the rate changes by at most a Ts per step, arrives.
        let goal = real::consts::FRAC_PI_4;
        let (mut r, mut w) = (0.0, 0.0);
        let mut steps = 0;
        while r != goal && steps < 1000 {
            let n = shape_reference(r, w, goal, a, ts);
            let w_new = (n - r) / ts;
            // Each rate is a difference of two angles below 1 over Ts: within 2 ulps of 1 / Ts.
            let rounding = 4.0 * Real::EPSILON / ts;
            assert!((w_new - w).abs() <= a * ts + rounding, "step {steps}");
            // Fractional braking steps may overshoot by less than one step's `a Ts²`.
            assert!(n <= goal + a * ts * ts, "overshoot at {steps}: {n}");
            w = w_new;
            r = n;
            steps += 1;
        }
        // Rest to rest at acceleration a: 2 sqrt(goal / a) = 0.38 s, plus discretisation.
        assert!(
            r == goal && (steps as Real) * ts < 0.5,
            "{steps} steps, r = {r}"
        );
        // No limit, no history, non-finite input.
        assert_eq!(shape_reference(0.0, 0.0, 1.0, Real::INFINITY, ts), 1.0);
        assert_eq!(shape_reference(Real::NAN, 0.0, 1.0, a, ts), 1.0);
        assert!(shape_reference(0.0, 0.0, 1.0, Real::NAN, ts).is_finite());
    }

    #[test]
    fn huge_finite_requests_keep_their_direction() {
        // Each component a tenth of the largest float: the squares overflow.
        let f = Vector3::new(Real::MAX / 10.0, 0.0, Real::MAX / 10.0);
        let (phi, theta) = tilt_for_specific_force(&f, 0.0, 9.81, 1.0);
        assert_eq!(phi, 0.0);
        assert!((theta - real::consts::FRAC_PI_4).abs() < crate::real::tol(1e-12));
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
        assert!((z3_next - Vector3::from(k2).component_mul(&z3)).norm() < crate::real::tol(1e-14));
    }
}
