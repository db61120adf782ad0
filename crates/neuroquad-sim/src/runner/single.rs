//! The on-board estimator in single precision (`[estimator] precision = "f32"`): the core's
//! filters from `neuroquad-core-f32`, fed the simulated IMU and fixes rounded to `f32`, their
//! estimate and covariance widened exactly ([`crate::convert`], the crossing the
//! single-precision controllers share). What a flight controller with a single-precision FPU
//! runs (the C ABI's flight build), flown in closed loop.

use crate::convert::{Narrow, Widen};
use neuroquad_core::estimator as wide;
use neuroquad_core_f32::estimator as narrow;

/// The pre-flight alignment (`estimator::align`) in the flight build's arithmetic: the filter's
/// present start and covariance, the means at rest rounded to f32.
pub fn align(
    x: &narrow::Nominal,
    p: &narrow::Cov,
    cfg: &narrow::EstimatorConfig,
    state: neuroquad_core_f32::State,
    rest: &wide::AtRest,
) -> Result<(narrow::Init, narrow::Cov), wide::EstimatorError> {
    let init = narrow::Init {
        state,
        gyro_bias: x.bg,
        accel_bias: x.ba,
        std: cfg.initial_std,
    };
    narrow::align(&init, p, cfg, &rest.narrow()).map_err(|e| e.widen())
}
