//! The attitude's sines and cosines of the three Euler angles at once, each the same number as
//! [`real::sincos`](crate::real::sincos) gives it.
//!
//! An evaluation of eq. (4) needs `sin` and `cos` of `phi`, `theta` and `psi` (the rotation,
//! the Euler-rate matrix and gravity in body axes share them, [`Trig`]). In the
//! double-precision build, for an angle below `pi/4` in magnitude `libm::sincos` evaluates its
//! kernels `k_sin(x, 0, 0)` and `k_cos(x, 0)` (FreeBSD msun's polynomials) without argument
//! reduction; [`sincos_lanes`] runs those kernels, operation for operation, on the angles side
//! by side, where the compiler evaluates them in SIMD lanes (every lane rounds as the scalar
//! code does, and Rust never fuses a multiply and an add), and sends any angle outside that
//! range (or not finite) to `libm::sincos` itself. The numbers are therefore `libm`'s bit for
//! bit (a test compares them across the range and at its edges); only the cost differs. In the
//! single-precision build each angle goes to [`real::sincos`](crate::real::sincos) (a scalar
//! FPU has no lanes to share).

use crate::model::Trig;
use crate::state::State;
#[cfg(feature = "f32")]
use crate::{math::sin_cos, real::Real};

/// `sin` and `cos` of each of `x`: [`real::sincos`](crate::real::sincos)'s numbers, bit for bit.
#[cfg(feature = "f32")]
#[inline(always)]
pub fn sincos_lanes<const N: usize>(x: [Real; N]) -> ([Real; N], [Real; N]) {
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    for i in 0..N {
        (s[i], c[i]) = sin_cos(x[i]);
    }
    (s, c)
}

/// The sines and cosines of the attitude of `x`: [`Trig::of`]'s numbers, bit for bit.
#[inline]
pub fn trig_of(x: &State) -> Trig {
    // The fourth lane pads the SIMD pairs with an angle in range (its result unused).
    let (s, c) = sincos_lanes([x.phi, x.theta, x.psi, 0.5]);
    Trig {
        sf: s[0],
        cf: c[0],
        st: s[1],
        ct: c[1],
        sp: s[2],
        cp: c[2],
    }
}

#[cfg(not(feature = "f32"))]
pub use kernel::sincos_lanes;

#[cfg(not(feature = "f32"))]
mod kernel {
    use crate::math::sin_cos;
    use crate::real::Real;

    /// `|x|`'s high word at and below which `libm::sincos` uses its kernels without reduction
    /// (`|x| ~< pi/4`).
    const KERNEL_MAX_HIGH: u32 = 0x3fe9_21fb;
    /// `|x|`'s high word below which `libm::sincos` returns `(x, 1)` (`|x| < 2^-27 sqrt 2`).
    const TINY_HIGH: u32 = 0x3e46_a09e;

    // The kernels' coefficients, as msun gives them (bit patterns).
    const S1: Real = Real::from_bits(0xbfc5_5555_5555_5549);
    const S2: Real = Real::from_bits(0x3f81_1111_1110_f8a6);
    const S3: Real = Real::from_bits(0xbf2a_01a0_19c1_61d5);
    const S4: Real = Real::from_bits(0x3ec7_1de3_57b1_fe7d);
    const S5: Real = Real::from_bits(0xbe5a_e5e6_8a2b_9ceb);
    const S6: Real = Real::from_bits(0x3de5_d93a_5acf_d57c);

    const C1: Real = Real::from_bits(0x3fa5_5555_5555_554c);
    const C2: Real = Real::from_bits(0xbf56_c16c_16c1_5177);
    const C3: Real = Real::from_bits(0x3efa_01a0_19cb_1590);
    const C4: Real = Real::from_bits(0xbe92_7e4f_809c_52ad);
    const C5: Real = Real::from_bits(0x3e21_ee9e_bdb4_b1c4);
    const C6: Real = Real::from_bits(0xbda8_fae9_be88_38d4);

    /// `|x|`'s high word, as `libm` reads it.
    #[inline(always)]
    fn high(x: Real) -> u32 {
        ((x.to_bits() >> 32) as u32) & 0x7fff_ffff
    }

    /// `libm::sincos` of each of `x`, any number of lanes (the simulator's batch of vehicles
    /// takes one angle of `N` vehicles at once).
    #[inline(always)]
    pub fn sincos_lanes<const N: usize>(x: [Real; N]) -> ([Real; N], [Real; N]) {
        let mut s = [0.0; N];
        let mut c = [0.0; N];
        // k_sin(x, 0, 0) and k_cos(x, 0), written as libm writes them (the `x * y` of k_cos with
        // y = 0 included: it decides the sign of a zero).
        let y = 0.0;
        for i in 0..N {
            let x = x[i];
            let z = x * x;
            let w = z * z;
            let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
            let v = z * x;
            s[i] = x + v * (S1 + z * r);
            let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
            let hz = 0.5 * z;
            let w = 1.0 - hz;
            c[i] = w + (((1.0 - w) - hz) + (z * r - x * y));
        }
        for i in 0..N {
            let h = high(x[i]);
            if h < TINY_HIGH {
                (s[i], c[i]) = (x[i], 1.0);
            } else if h > KERNEL_MAX_HIGH {
                (s[i], c[i]) = sin_cos(x[i]);
            }
        }
        (s, c)
    }
}

#[cfg(all(test, not(feature = "f32")))]
mod tests {
    extern crate std;
    use super::*;
    use crate::real::{self, Real};
    use std::vec;
    use std::vec::Vec;

    fn same(a: Real, b: Real) -> bool {
        a.to_bits() == b.to_bits()
    }

    /// Every angle class `libm::sincos` branches on: zeros, tiny, subnormal, the kernel's range
    /// and its edge, reduced angles, large ones, infinities and NaN.
    #[test]
    fn equals_libm_bit_for_bit() {
        let mut xs = vec![
            0.0,
            -0.0,
            Real::MIN_POSITIVE,
            5e-324,
            1e-9,
            Real::from_bits(0x3e46_a09e_0000_0000),
            Real::from_bits(0x3e46_a09d_ffff_ffff),
            Real::from_bits(0x3fe9_21fb_0000_0000),
            Real::from_bits(0x3fe9_21fb_ffff_ffff),
            Real::from_bits(0x3fe9_21fc_0000_0000),
            real::consts::FRAC_PI_4,
            real::consts::FRAC_PI_2,
            real::consts::PI,
            10.0,
            1e300,
            Real::INFINITY,
            Real::NAN,
        ];
        // A deterministic sweep of [-4, 4] (LCG), dense near zero as attitudes are.
        let mut u: u64 = 0x2545_f491_4f6c_dd1d;
        for _ in 0..200_000 {
            u = u
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let f = (u >> 11) as Real / (1u64 << 53) as Real;
            xs.push(8.0 * f - 4.0);
            xs.push((f - 0.5) * 1e-3);
        }
        let negated: Vec<Real> = xs.iter().map(|x| -x).collect();
        xs.extend(negated);
        for w in xs.chunks(3) {
            let [a, b, c] = [w[0], w[1 % w.len()], w[2 % w.len()]];
            let x = State {
                phi: a,
                theta: b,
                psi: c,
                ..State::default()
            };
            let got = trig_of(&x);
            let want = Trig::of(&x);
            for (g, e) in [
                (got.sf, want.sf),
                (got.cf, want.cf),
                (got.st, want.st),
                (got.ct, want.ct),
                (got.sp, want.sp),
                (got.cp, want.cp),
            ] {
                assert!(same(g, e), "angles ({a:e}, {b:e}, {c:e}): {g:e} != {e:e}");
            }
        }
    }
}
