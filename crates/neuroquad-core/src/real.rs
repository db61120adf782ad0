//! The core's floating-point type, [`Real`], its constants and the `libm` functions the core
//! calls, in one place so that one source builds twice.
//!
//! The package `neuroquad-core` builds it as `f64` (the simulator's, the host's and the paper
//! scenarios' arithmetic). The package `neuroquad-core-f32` compiles the same source with the
//! feature `f32`, where `Real` is `f32` and every function below is `libm`'s single-precision
//! one (`sinf`, `sqrtf`, ...): the arithmetic of a flight controller whose FPU is single
//! precision (the Crazyflie's Cortex-M4F). Each function here is exactly the `libm` call it
//! names, so the `f64` build is bit for bit what a direct `libm` call gives.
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
    /// Sine (radians).
    sin => sinf;
    /// Cosine (radians).
    cos => cosf;
    /// Tangent (radians).
    tan => tanf;
    /// Arcsine, in `[-pi/2, pi/2]`.
    asin => asinf;
    /// Arccosine, in `[0, pi]`.
    acos => acosf;
    /// `e^x`.
    exp => expf;
    /// Natural logarithm.
    log => logf;
    /// Square root.
    sqrt => sqrtf;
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
    /// `sqrt(x^2 + y^2)` without undue overflow.
    hypot => hypotf;
    /// `x^y`.
    pow => powf;
    /// The remainder of `x / y` with the sign of `x`.
    fmod => fmodf;
    /// The magnitude of `x` with the sign of `y`.
    copysign => copysignf;
}

/// `sin` and `cos` of one angle, sharing the argument reduction (`libm::sincos`, `sincosf`).
#[inline]
pub fn sincos(x: Real) -> (Real, Real) {
    #[cfg(not(feature = "f32"))]
    {
        libm::sincos(x)
    }
    #[cfg(feature = "f32")]
    {
        libm::sincosf(x)
    }
}
