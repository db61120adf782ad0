//! The core's floating-point type, [`Real`], its constants and the `libm` functions the core
//! calls, in one place so that one source builds twice.
//!
//! The package `neuroquad-core` builds it as `f64` (the simulator's, the host's and the paper
//! scenarios' arithmetic). The package `neuroquad-core-f32` compiles the same source with the
//! feature `f32`, where `Real` is `f32`: the arithmetic of a flight controller whose FPU is
//! single precision (the Crazyflie's Cortex-M4F). There `sin`, `cos`, `sincos`, `tan`, `asin`
//! and `hypot` are `real::single`'s (`libm`'s `*f` versions compute in double, which such an FPU
//! does in software), the square root on an ARM FPU is `vsqrt.f32`, and the rest are `libm`'s
//! `*f` functions. In the `f64` build each function is exactly the `libm` call it names, so
//! that build is bit for bit what a direct `libm` call gives.
//!
//! The design note `docs/src/design/precision.md` says why a type alias and not generics.

/// The core's floating-point type: `f64`, or `f32` with the feature `f32`.
#[cfg(not(feature = "f32"))]
pub type Real = f64;
/// The core's floating-point type: `f64`, or `f32` with the feature `f32`.
#[cfg(feature = "f32")]
pub type Real = f32;

/// The mathematical constants of [`Real`] (`core::f64::consts` or `core::f32::consts`).
pub mod consts {
    #[cfg(feature = "f32")]
    pub use core::f32::consts::*;
    #[cfg(not(feature = "f32"))]
    pub use core::f64::consts::*;
}

/// An instant, s since the filter started: `f64` in both builds. An instant grows without
/// bound while the intervals taken from it stay small, and `f32`'s 24 bits would resolve a
/// 1 ms IMU interval to about 3 % after ten minutes (its spacing at 512 s is 61 us), so
/// instants keep the width flight stacks give their clocks (PX4: 64-bit microseconds) while
/// what is computed from them, their differences, is [`Real`] ([`span`]). In the `f64` build
/// `Time` is `Real` and every conversion the identity. Its cost in `f32` is a few
/// double-precision additions and comparisons per IMU sample (software on a single-precision
/// FPU), none per covariance entry.
pub type Time = f64;

/// The interval from `from` to `to`, s, in the core's float (the difference is taken in
/// [`Time`], exactly for instants of equal magnitude, then rounded once).
#[inline]
pub fn span(from: Time, to: Time) -> Real {
    let d = to - from;
    #[cfg(not(feature = "f32"))]
    {
        d
    }
    #[cfg(feature = "f32")]
    {
        d as f32
    }
}

/// One-argument `libm` functions, each `libm::name` in `f64` and `libm::namef` in `f32`.
macro_rules! unary {
    ($($(#[$doc:meta])* $name:ident => $single:ident;)*) => {$(
        $(#[$doc])*
        #[inline]
        pub fn $name(x: Real) -> Real {
            #[cfg(not(feature = "f32"))]
            {
                libm::$name(x)
            }
            #[cfg(feature = "f32")]
            {
                libm::$single(x)
            }
        }
    )*};
}

/// Two-argument `libm` functions, each `libm::name` in `f64` and `libm::namef` in `f32`.
macro_rules! binary {
    ($($(#[$doc:meta])* $name:ident => $single:ident;)*) => {$(
        $(#[$doc])*
        #[inline]
        pub fn $name(x: Real, y: Real) -> Real {
            #[cfg(not(feature = "f32"))]
            {
                libm::$name(x, y)
            }
            #[cfg(feature = "f32")]
            {
                libm::$single(x, y)
            }
        }
    )*};
}

unary! {
    /// Arccosine, in `[0, pi]`.
    acos => acosf;
    /// `e^x`.
    exp => expf;
    /// Natural logarithm.
    log => logf;
    /// Absolute value.
    fabs => fabsf;
    /// Rounded toward zero.
    trunc => truncf;
    /// Rounded to the nearest integer, halves away from zero.
    round => roundf;
    /// Rounded up.
    ceil => ceilf;
}

binary! {
    /// The angle of `(x, y)` in `(-pi, pi]`, called as `atan2(y, x)`.
    atan2 => atan2f;
    /// `x^y`.
    pow => powf;
    /// The remainder of `x / y` with the sign of `x`.
    fmod => fmodf;
    /// The magnitude of `x` with the sign of `y`.
    copysign => copysignf;
}

/// `sin` and `cos` of one angle, sharing the argument reduction: `libm::sincos` in the f64
/// build; in f32, `single::sincos` (the f32 build's FPU has no double precision, which
/// `libm::sincosf` computes in).
#[inline]
pub fn sincos(x: Real) -> (Real, Real) {
    #[cfg(not(feature = "f32"))]
    {
        libm::sincos(x)
    }
    #[cfg(feature = "f32")]
    {
        single::sincos(x)
    }
}

/// Sine (radians): `libm::sin`, or `single::sincos`'s in f32.
#[inline]
pub fn sin(x: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    {
        libm::sin(x)
    }
    #[cfg(feature = "f32")]
    {
        single::sincos(x).0
    }
}

/// Cosine (radians): `libm::cos`, or `single::sincos`'s in f32.
#[inline]
pub fn cos(x: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    {
        libm::cos(x)
    }
    #[cfg(feature = "f32")]
    {
        single::sincos(x).1
    }
}

/// A test's tolerance stated for `f64`, kept within [`Real`]'s reach: exactly `t` in the `f64`
/// build; in `f32` at least a thousand ulps of one (`1e3 * Real::EPSILON`, about 1.2e-4), so a
/// check written at double precision's rounding holds at single precision's while a looser,
/// physical tolerance stays the number it states ([`ulps`] at a thousand).
#[cfg(test)]
pub(crate) fn tol(t: f64) -> Real {
    ulps(t, 1e3)
}

/// The float of a test's reference computation, `f64` in both builds: a long sum in `f32`
/// would carry more rounding than the result it checks.
#[cfg(test)]
pub(crate) type Wide = f64;

/// A test's bound on round-off, stated for each precision: exactly `t` in the `f64` build (the
/// bound as written for double precision); in `f32` the larger of `t` and `n` ulps of one
/// (`n * Real::EPSILON`), `n` derived from the computation (its condition number times the
/// roundings it takes) and stated beside the call with the error measured in `f32`.
#[cfg(test)]
// The casts are the identity in the f64 build, a rounding to f32 in the other.
#[allow(clippy::unnecessary_cast)]
pub(crate) fn ulps(t: f64, n: f64) -> Real {
    if Real::EPSILON as f64 == f64::EPSILON {
        t as Real
    } else {
        (t as Real).max((n * Real::EPSILON as f64) as Real)
    }
}

/// Square root, correctly rounded: `libm::sqrt`, `libm::sqrtf` in f32, and on an ARM FPU in
/// f32 its `vsqrt.f32` instruction (the same correctly rounded result; `libm::sqrtf` is a
/// software routine there).
#[inline]
pub fn sqrt(x: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    {
        libm::sqrt(x)
    }
    #[cfg(all(feature = "f32", target_arch = "arm", target_feature = "fpregs"))]
    {
        single::vsqrt(x)
    }
    #[cfg(all(
        feature = "f32",
        not(all(target_arch = "arm", target_feature = "fpregs"))
    ))]
    {
        libm::sqrtf(x)
    }
}

/// Tangent (radians): `libm::tan`, or `single::tan` in f32.
#[inline]
pub fn tan(x: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    {
        libm::tan(x)
    }
    #[cfg(feature = "f32")]
    {
        single::tan(x)
    }
}

/// Arcsine, in `[-pi/2, pi/2]`: `libm::asin`, or `single::asin` in f32.
#[inline]
pub fn asin(x: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    {
        libm::asin(x)
    }
    #[cfg(feature = "f32")]
    {
        single::asin(x)
    }
}

/// `sqrt(x^2 + y^2)` without undue overflow: `libm::hypot`, or `single::hypot` in f32.
#[inline]
pub fn hypot(x: Real, y: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    {
        libm::hypot(x, y)
    }
    #[cfg(feature = "f32")]
    {
        single::hypot(x, y)
    }
}

/// The f32 build's own sine, cosine, tangent, arcsine and hypotenuse, in single precision
/// throughout. `libm`'s `sinf`, `cosf`, `sincosf`, `tanf`, `asinf` and `hypotf` compute in
/// double precision (musl's algorithms), which
/// a single-precision FPU (the Cortex-M4F's) does in software, several times the cost of the
/// rest of a controller's step. These are Cephes' single-precision algorithms: the same bits on
/// every IEEE 754 target (no fused operations, no tables), within 2 ulp of the exact values
/// (the tangent, a quotient of the two, and the arcsine within 3)
/// (`crates/neuroquad-core-f32/tests/real.rs`).
#[cfg(feature = "f32")]
pub mod single {
    /// Beyond this magnitude the three-part reduction by `pi/4` loses accuracy:
    /// `libm::sincosf` (its exact reduction) takes over.
    const REDUCED_MAX: f32 = 8192.0;
    const FOUR_OVER_PI: f32 = 1.273_239_5;
    // pi/4 in three parts whose products with an integer below 2^13 are exact in f32.
    const DP1: f32 = 0.785_156_25;
    const DP2: f32 = 2.418_756_484_985_351_6e-4;
    const DP3: f32 = 3.774_894_977_445_941e-8;

    /// `sin(x)` on `[-pi/4, pi/4]` given `z = x^2`.
    #[inline]
    fn sin_kernel(x: f32, z: f32) -> f32 {
        ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * x + x
    }

    /// `cos(x)` on `[-pi/4, pi/4]` given `z = x^2`.
    #[inline]
    fn cos_kernel(z: f32) -> f32 {
        ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0
    }

    /// `sin(x)` and `cos(x)`.
    pub fn sincos(x: f32) -> (f32, f32) {
        let a = x.abs();
        if a.is_nan() || a > REDUCED_MAX {
            // Large or not finite (NaN in, NaN out).
            return libm::sincosf(x);
        }
        // The octant, rounded up to even so the remainder lies in [-pi/4, pi/4].
        let mut j = (FOUR_OVER_PI * a) as u32;
        if j & 1 == 1 {
            j += 1;
        }
        let y = j as f32;
        let r = ((a - y * DP1) - y * DP2) - y * DP3;
        let z = r * r;
        let (s, c) = (sin_kernel(r, z), cos_kernel(z));
        // sin(a) and cos(a) from the quadrant q = j / 2.
        let (sa, ca) = match (j >> 1) & 3 {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        };
        (if x < 0.0 { -sa } else { sa }, ca)
    }

    /// The FPU's square root (`vsqrt.f32`), IEEE 754's correctly rounded one: the same bits as
    /// `libm::sqrtf`.
    #[cfg(all(target_arch = "arm", target_feature = "fpregs"))]
    #[inline]
    #[allow(unsafe_code)]
    pub fn vsqrt(x: f32) -> f32 {
        let r: u32;
        // SAFETY: FPU instructions on a register the compiler is not told of, saved and
        // restored on the stack around them; no memory of the program is touched. (The `sreg`
        // operand class needs the unstable `vfp2` target feature: the value goes through a core
        // register instead.)
        unsafe {
            core::arch::asm!(
                "vpush {{s15}}",
                "vmov s15, {x}",
                "vsqrt.f32 s15, s15",
                "vmov {r}, s15",
                "vpop {{s15}}",
                x = in(reg) x.to_bits(),
                r = lateout(reg) r,
                options(pure, nomem, preserves_flags)
            );
        }
        f32::from_bits(r)
    }

    /// `tan(x)` as `sin(x) / cos(x)`.
    pub fn tan(x: f32) -> f32 {
        let (s, c) = sincos(x);
        s / c
    }

    /// `asin(x)` in `[-pi/2, pi/2]`, NaN outside `[-1, 1]`.
    pub fn asin(x: f32) -> f32 {
        let a = x.abs();
        if a.is_nan() || a > 1.0 {
            return f32::NAN;
        }
        if a < 1e-4 {
            return x;
        }
        // Beyond 1/2, asin(a) = pi/2 - 2 asin(sqrt((1 - a) / 2)).
        let (r, z, far) = if a > 0.5 {
            let z = 0.5 * (1.0 - a);
            (super::sqrt(z), z, true)
        } else {
            (a, a * a, false)
        };
        let p = ((((4.216_32e-2 * z + 2.418_131_1e-2) * z + 4.547_002_6e-2) * z + 7.495_300_3e-2)
            * z
            + 1.666_675_2e-1)
            * z
            * r
            + r;
        let y = if far {
            core::f32::consts::FRAC_PI_2 - (p + p)
        } else {
            p
        };
        if x < 0.0 {
            -y
        } else {
            y
        }
    }

    /// `sqrt(x^2 + y^2)`: the larger magnitude times `sqrt(1 + r^2)`, `r` the ratio, so no
    /// intermediate overflows or underflows; infinite if either is, NaN if either is NaN and
    /// neither infinite.
    pub fn hypot(x: f32, y: f32) -> f32 {
        #[cfg(not(all(target_arch = "arm", target_feature = "fpregs")))]
        use libm::sqrtf;
        #[cfg(all(target_arch = "arm", target_feature = "fpregs"))]
        use vsqrt as sqrtf;
        let (a, b) = (x.abs(), y.abs());
        if a == f32::INFINITY || b == f32::INFINITY {
            return f32::INFINITY;
        }
        let (big, small) = if a >= b { (a, b) } else { (b, a) };
        if big.is_nan() || big == 0.0 {
            // Both zero, or a NaN.
            return big + small;
        }
        let r = small / big;
        big * sqrtf(1.0 + r * r)
    }
}
