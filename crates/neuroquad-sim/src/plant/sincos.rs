//! The attitude's sines and cosines for the integrator: the three Euler angles of a state at
//! once, each the same number as `libm::sincos` gives it (the core's
//! [`neuroquad_core::sincos`], which the controller's predictor shares; the module documents
//! how and tests it bit for bit).

pub(crate) use neuroquad_core::sincos::sincos_lanes;
pub use neuroquad_core::sincos::trig_of;

/// `libm::sincos` of each of `x`, the kernels evaluated lane by lane.
#[inline(always)]
pub(crate) fn sincos4(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    sincos_lanes(x)
}
