//! The pre-flight alignment: the filter's start corrected by what the IMU read while the
//! vehicle stood still before flight, as flight stacks do before arming (Crazyflie's gyro
//! calibration averages the gyro at rest; PX4's EKF2 levels from the averaged accelerometer and
//! learns the biases while the vehicle waits on the ground).
//!
//! At rest the true rates are zero and the true specific force is gravity seen in body axes, so
//! the means of the samples over `T` seconds measure
//!
//! ```text
//! ω̄_m = b_g + n̄_g                      n̄_g ~ N(0, σ_g² / T)
//! f̄_m = Rᵀ [0, 0, g] + b_a + n̄_a        n̄_a ~ N(0, σ_a² / T)
//! ```
//!
//! (`σ_g`, `σ_a` the white-noise densities; the Earth's rate, 7e-5 rad/s, is below what a MEMS
//! gyro resolves and is not modelled). With `R = R̂ Exp(δθ)`, `Rᵀ ≈ (I − [δθ]×) R̂ᵀ`, the
//! accelerometer's model is `f̄ ≈ f̂ + [g_b]× δθ + δb_a`, `g_b = R̂ᵀ [0, 0, g]`. Each mean is one
//! 3-D update of the initial state in Joseph form ([`super::kalman`]), so the filter's own
//! uncertainty decides how the accelerometer's mean is split between tilt and bias: the gyro
//! bias becomes known to `σ_g / √T`, the vertical accelerometer bias to `σ_a / √T`, and the
//! horizontal accelerometer bias and the tilt are left correlated (at rest they are one
//! number: only rotation in flight separates them).

use crate::real::Real;

use super::kalman::kalman;
use crate::estimator::config::EstimatorConfig;
use crate::estimator::propagate::{Cov, Nominal, IBA, IBG, ITH, N_ERR};
use crate::estimator::{EstimatorError, Init};
use crate::math::euler_321;
use crate::math::wrap_pi;
use nalgebra::{Matrix3, SMatrix, UnitQuaternion, Vector3};

/// What the IMU read at rest before flight: the means of its samples over `duration_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtRest {
    /// Mean gyro reading, rad/s (body axes).
    pub gyro_mean: Vector3<Real>,
    /// Mean accelerometer reading, m/s² (body axes; level at rest: about `[0, 0, +g]`).
    pub accel_mean: Vector3<Real>,
    /// The time averaged, s (> 0): the means' noise is the densities over its square root.
    pub duration_s: Real,
}

impl AtRest {
    fn check(&self) -> Result<(), EstimatorError> {
        if !self.duration_s.is_finite() {
            return Err(EstimatorError::NonFinite("duration_s"));
        }
        if self.duration_s <= 0.0 {
            return Err(EstimatorError::NotPositive("duration_s"));
        }
        if self.gyro_mean.iter().any(|v| !v.is_finite()) {
            return Err(EstimatorError::NonFinite("gyro_mean"));
        }
        if self.accel_mean.iter().any(|v| !v.is_finite()) {
            return Err(EstimatorError::NonFinite("accel_mean"));
        }
        Ok(())
    }
}

/// The start `init` with covariance `p0` (error-state order `[dp, dv, dtheta, dbg, dba]`)
/// aligned on `rest` under the filter configuration `cfg`: the corrected start (attitude and
/// bias estimates; position and inertial velocity kept, yaw kept unwrapped) and its full
/// covariance, for [`crate::estimator::Estimator::with_covariance`] or
/// [`crate::estimator::HorizonEstimator::reset_with_covariance`]. Refused, with the input
/// named, on a non-finite input or a non-positive duration.
pub fn align(
    init: &Init,
    p0: &Cov,
    cfg: &EstimatorConfig,
    rest: &AtRest,
) -> Result<(Init, Cov), EstimatorError> {
    rest.check()?;
    let s = &init.state;
    let q = UnitQuaternion::from_euler_angles(s.phi, s.theta, s.psi);
    let v_inertial = q * s.velocity_body();
    let mut x = Nominal {
        p: s.position(),
        v: v_inertial,
        q,
        bg: init.gyro_bias,
        ba: init.accel_bias,
    };
    let mut p = *p0;
    let t = rest.duration_s;
    // The gyro's mean: the bias alone.
    let mut h = SMatrix::<Real, 3, N_ERR>::zeros();
    h.fixed_view_mut::<3, 3>(0, IBG)
        .copy_from(&Matrix3::identity());
    let var_g = Vector3::repeat(cfg.gyro_noise_density * cfg.gyro_noise_density / t);
    let r = rest.gyro_mean - x.bg;
    kalman(&mut x, &mut p, &r, &h, &var_g, cfg)?;
    // The accelerometer's mean: gravity in body axes plus the bias.
    let g_b = x.q.inverse() * Vector3::new(0.0, 0.0, cfg.gravity);
    let mut h = SMatrix::<Real, 3, N_ERR>::zeros();
    h.fixed_view_mut::<3, 3>(0, ITH)
        .copy_from(&g_b.cross_matrix());
    h.fixed_view_mut::<3, 3>(0, IBA)
        .copy_from(&Matrix3::identity());
    let var_a = Vector3::repeat(cfg.accel_noise_density * cfg.accel_noise_density / t);
    let r = rest.accel_mean - (g_b + x.ba);
    kalman(&mut x, &mut p, &r, &h, &var_a, cfg)?;
    let (phi, theta, psi) = euler_321(&x.q);
    let mut state = init.state;
    state.phi = phi;
    state.theta = theta;
    state.psi = s.psi + wrap_pi(psi - s.psi);
    state.set_position(x.p);
    state.set_velocity_body(x.q.inverse() * x.v);
    Ok((
        Init {
            state,
            gyro_bias: x.bg,
            accel_bias: x.ba,
            std: init.std,
        },
        p,
    ))
}
