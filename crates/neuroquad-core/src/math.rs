//! Small scalar helpers shared by the models, controllers and estimator (no_std: `libm` for
//! the transcendental functions), and the Euler 3-2-1 angles of a quaternion.

use crate::real::{self, Real};
use nalgebra::{Matrix3, UnitQuaternion};

/// `sin` and `cos` of an angle, computed once.
///
/// `libm::sincos` shares the argument reduction between the two and returns exactly the bits of
/// `libm::sin` and `libm::cos` (checked on 2e6 angles in [-1.7, 1.7] and by the test below) in
/// half the time.
#[inline]
pub fn sin_cos(a: Real) -> (Real, Real) {
    real::sincos(a)
}

/// Clamp `v` into `[lo, hi]`; a NaN comes back as `lo` so downstream arithmetic stays finite.
#[inline]
pub fn clamp(v: Real, lo: Real, hi: Real) -> Real {
    if v >= hi {
        hi
    } else if v >= lo {
        v
    } else {
        lo
    }
}

/// Symmetric saturation to `[-limit, limit]`.
#[inline]
pub fn sat(v: Real, limit: Real) -> Real {
    clamp(v, -limit, limit)
}

/// Wrap an angle to `(-pi, pi]`.
#[inline]
pub fn wrap_pi(a: Real) -> Real {
    let two_pi = 2.0 * real::consts::PI;
    let mut w = real::fmod(a + real::consts::PI, two_pi);
    if w <= 0.0 {
        w += two_pi;
    }
    w - real::consts::PI
}

/// True when every value is finite, tested without a branch per value: `v × 0` is 0 for a
/// finite `v` and NaN for an infinite or NaN one, so the sum is 0 exactly when all are finite
/// (the hot loops check whole states every sub-step; a short-circuiting search costs a compare
/// and a branch per component).
#[inline]
pub fn all_finite(v: &[Real]) -> bool {
    v.iter().fold(0.0, |s, x| s + x * 0.0) == 0.0
}

/// A sum of `v` that is finite exactly when every value is and the partial sums stay within the
/// float's range (the refusal test of the estimator's in-place updates: a finite sum has no
/// infinite or NaN term). The values go into four running sums in turn (`v[k]` into lane
/// `k mod 4`), added pairwise at the end: four independent chains of additions, not one chain a
/// value long (each addition waits for the previous one's result, some four cycles on a host).
/// Every lane is named in the code, so a flight controller's `-Os` build, which does not unroll
/// the loop, keeps them in registers. Not the plain sum's bits: only its finiteness is for use.
#[inline]
pub fn finite_sum(v: &[Real]) -> Real {
    let mut s = [-0.0 as Real; 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        s[0] += c[0];
        s[1] += c[1];
        s[2] += c[2];
        s[3] += c[3];
    }
    match *chunks.remainder() {
        [a] => s[0] += a,
        [a, b] => (s[0], s[1]) = (s[0] + a, s[1] + b),
        [a, b, c] => (s[0], s[1], s[2]) = (s[0] + a, s[1] + b, s[2] + c),
        _ => {}
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// Logistic sigmoid `S(s) = 1 / (1 + exp(-beta s))`, the high-order term of the RHONN.
#[inline]
pub fn logistic(s: Real, beta: Real) -> Real {
    1.0 / (1.0 + real::exp(-beta * s))
}

/// Euler 3-2-1 angles `(phi, theta, psi)` of a body-to-inertial rotation, psi in (-pi, pi].
pub fn euler_321(q: &UnitQuaternion<Real>) -> (Real, Real, Real) {
    let r = q.to_rotation_matrix().into_inner();
    let phi = real::atan2(r[(2, 1)], r[(2, 2)]);
    let theta = real::asin(clamp(-r[(2, 0)], -1.0, 1.0));
    (phi, theta, yaw_of(&r))
}

/// The yaw `psi` of [`euler_321`] alone (the same number, without the roll and pitch).
pub fn yaw_321(q: &UnitQuaternion<Real>) -> Real {
    yaw_of(&q.to_rotation_matrix().into_inner())
}

/// `psi` from the rotation matrix `r`.
#[inline]
fn yaw_of(r: &Matrix3<Real>) -> Real {
    real::atan2(r[(1, 0)], r[(0, 0)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_yaw_alone_is_the_euler_yaw_bit_for_bit() {
        for k in 0..2000 {
            let a = k as Real * 0.0137;
            let q = UnitQuaternion::from_euler_angles(
                0.9 * real::sin(a),
                1.4 * real::cos(1.7 * a),
                7.0 * real::sin(0.3 * a),
            );
            assert_eq!(yaw_321(&q).to_bits(), euler_321(&q).2.to_bits(), "{q}");
        }
    }

    use crate::real::consts::PI;

    #[test]
    fn wrap_pi_maps_into_half_open_interval() {
        for k in -5..=5 {
            let a = 0.3 + 2.0 * PI * k as Real;
            assert!((wrap_pi(a) - 0.3).abs() < crate::real::tol(1e-9), "k = {k}");
        }
        assert!((wrap_pi(PI) - PI).abs() < crate::real::tol(1e-12));
        assert!((wrap_pi(-PI) - PI).abs() < crate::real::tol(1e-12));
    }

    #[test]
    fn all_finite_finds_a_non_finite_value_anywhere() {
        // The largest magnitudes too: their products with 0 are 0 where a plain sum would overflow.
        let mut v = [
            1.0,
            -0.0,
            Real::MAX,
            -Real::MAX,
            Real::MIN_POSITIVE,
            5e-324,
            3.0,
        ];
        assert!(all_finite(&v));
        assert!(all_finite(&[]));
        for bad in [Real::INFINITY, Real::NEG_INFINITY, Real::NAN] {
            for i in 0..v.len() {
                let keep = v[i];
                v[i] = bad;
                assert!(!all_finite(&v), "{bad} at {i}");
                v[i] = keep;
            }
        }
    }

    #[test]
    fn finite_sum_is_finite_exactly_when_every_value_is_and_no_lane_overflows() {
        let mut v: [Real; 11] = core::array::from_fn(|k| k as Real * 0.37 - 1.5);
        let plain: Real = v.iter().sum();
        assert!((finite_sum(&v) - plain).abs() < crate::real::tol(1e-5));
        assert!(finite_sum(&v).is_finite());
        assert_eq!(finite_sum(&[]), 0.0);
        for bad in [Real::INFINITY, Real::NEG_INFINITY, Real::NAN] {
            for i in 0..v.len() {
                let keep = v[i];
                v[i] = bad;
                assert!(!finite_sum(&v).is_finite(), "{bad} at {i}");
                v[i] = keep;
            }
        }
        // Two values near the float's range in the same lane overflow it, as a plain sum does.
        let mut big = [0.0 as Real; 8];
        big[1] = Real::MAX;
        big[5] = Real::MAX;
        assert!(!finite_sum(&big).is_finite());
    }

    #[test]
    fn sin_cos_is_bit_identical_to_sin_and_cos() {
        for i in -20_000..=20_000 {
            let a = i as Real * 3.3e-4 + 1e-7;
            let (s, c) = sin_cos(a);
            assert_eq!(s.to_bits(), real::sin(a).to_bits(), "sin({a})");
            assert_eq!(c.to_bits(), real::cos(a).to_bits(), "cos({a})");
        }
    }

    #[test]
    fn clamp_sends_nan_to_the_lower_bound() {
        assert_eq!(clamp(Real::NAN, -1.0, 2.0), -1.0);
        assert_eq!(sat(5.0, 2.0), 2.0);
        assert_eq!(sat(-5.0, 2.0), -2.0);
        assert_eq!(sat(0.5, 2.0), 0.5);
    }

    #[test]
    fn logistic_is_half_at_zero_and_monotone() {
        assert_eq!(logistic(0.0, 1.0), 0.5);
        assert!(logistic(1.0, 1.0) > logistic(0.5, 1.0));
        assert!((logistic(2.0, 1.0) + logistic(-2.0, 1.0) - 1.0).abs() < crate::real::tol(1e-15));
    }
}
