//! Measurement updates: position (mocap, GNSS) and attitude (mocap orientation), each a 3-D
//! EKF update in Joseph form followed by the error-state reset (module doc of
//! [`crate::estimator`], "Updates"), and the pose of a mocap frame (both, at one instant:
//! [`PoseMeasurement`]).
//!
//! This module holds the measurements, their checks and the 3-D updates' measurement models
//! (residual and Jacobian); `kalman` the update arithmetic both filters share (innovation, gain,
//! the Joseph and standard covariance forms, the reset); `pose` the horizon filter's joint 6-D
//! update of a mocap frame; `alignment` the pre-flight alignment (the means of the IMU at rest
//! as two updates of the start).

mod alignment;
use crate::real::Real;

mod kalman;
mod pose;
#[cfg(test)]
mod tests;

pub use alignment::{align, AtRest};
pub(crate) use pose::fuse_pose_standard;

use super::config::EstimatorConfig;
use super::propagate::{Cov, ImuSample, Nominal, IP, ITH, IV, N_ERR};
use super::EstimatorError;
use kalman::kalman_in;
use nalgebra::{Matrix3, SMatrix, UnitQuaternion, Vector3};

/// A position fix of the state at `t_now - latency_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionMeasurement {
    /// Measured inertial position, m (z up).
    pub position: Vector3<Real>,
    /// 1-sigma noise per inertial axis, m.
    pub std: Vector3<Real>,
    /// Age of the measurement at delivery: the time between the instant it describes and the
    /// latest IMU sample given to the estimator, s (>= 0).
    pub latency_s: Real,
}

/// An orientation fix of the state at `t_now - latency_s`: `q_meas = q_true ⊗ Exp(n)` with `n`
/// a body-axis rotation vector of 1-sigma `std` per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeMeasurement {
    /// Measured attitude, body to inertial.
    pub attitude: UnitQuaternion<Real>,
    /// 1-sigma noise per body axis, rad.
    pub std: Real,
    /// Age of the measurement at delivery, s (>= 0), as for [`PositionMeasurement::latency_s`].
    pub latency_s: Real,
}

impl AttitudeMeasurement {
    /// From 3-2-1 Euler angles (the [`crate::State`] convention).
    pub fn from_euler(phi: Real, theta: Real, psi: Real, std: Real, latency_s: Real) -> Self {
        AttitudeMeasurement {
            attitude: UnitQuaternion::from_euler_angles(phi, theta, psi),
            std,
            latency_s,
        }
    }
}

/// A mocap frame: a position and an attitude fix of the same instant `t_now - latency_s`,
/// fused together with one replay ([`crate::estimator::Estimator::update_pose`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseMeasurement {
    /// Measured inertial position, m (z up).
    pub position: Vector3<Real>,
    /// 1-sigma position noise per inertial axis, m.
    pub position_std: Vector3<Real>,
    /// Measured attitude, body to inertial (`q_true ⊗ Exp(n)`, `n` body axes).
    pub attitude: UnitQuaternion<Real>,
    /// 1-sigma attitude noise per body axis, rad.
    pub attitude_std: Real,
    /// Age of the frame at delivery, s (>= 0), as for [`PositionMeasurement::latency_s`].
    pub latency_s: Real,
}

impl PoseMeasurement {
    /// The position half.
    pub fn position_part(&self) -> PositionMeasurement {
        PositionMeasurement {
            position: self.position,
            std: self.position_std,
            latency_s: self.latency_s,
        }
    }

    /// The attitude half.
    pub fn attitude_part(&self) -> AttitudeMeasurement {
        AttitudeMeasurement {
            attitude: self.attitude,
            std: self.attitude_std,
            latency_s: self.latency_s,
        }
    }
}

/// What an accepted pose update did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseReport {
    /// NIS of the position fix (3 degrees of freedom).
    pub position_nis: Real,
    /// NIS of the attitude fix, taken after the position fix (3 degrees of freedom).
    pub attitude_nis: Real,
    /// IMU intervals re-propagated after the frame's instant.
    pub replayed: usize,
}

/// What an accepted update did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateReport {
    /// Normalised innovation squared `rᵀ S⁻¹ r` (chi-square with 3 degrees of freedom when the
    /// filter is consistent).
    pub nis: Real,
    /// IMU intervals re-propagated after the measurement's instant.
    pub replayed: usize,
}

/// A position measurement as stored in the history: its value, variance and the offset `tau` of
/// its instant after the entry it is attached to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PendingPosition {
    /// Measured position, m.
    pub z: Vector3<Real>,
    /// Variance per axis, m^2.
    pub var: Vector3<Real>,
    /// Measurement instant minus the entry's instant, s, in `[0, dt)`.
    pub tau: Real,
}

/// An attitude measurement as stored in the history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PendingAttitude {
    /// Measured attitude.
    pub q: UnitQuaternion<Real>,
    /// Variance per axis, rad^2.
    pub var: Real,
    /// Measurement instant minus the entry's instant, s.
    pub tau: Real,
}

pub(crate) fn check_position(m: &PositionMeasurement) -> Result<(), EstimatorError> {
    if m.position.iter().any(|v| !v.is_finite()) {
        return Err(EstimatorError::NonFinite("position"));
    }
    if m.std.iter().any(|v| !v.is_finite()) {
        return Err(EstimatorError::NonFinite("position_std"));
    }
    if m.std.iter().any(|&v| v <= 0.0) {
        return Err(EstimatorError::NotPositive("position_std"));
    }
    check_latency(m.latency_s)
}

pub(crate) fn check_attitude(m: &AttitudeMeasurement) -> Result<(), EstimatorError> {
    let c = m.attitude.coords;
    if c.iter().any(|v| !v.is_finite()) || c.norm() < 0.5 {
        return Err(EstimatorError::NonFinite("attitude"));
    }
    if !m.std.is_finite() {
        return Err(EstimatorError::NonFinite("attitude_std"));
    }
    if m.std <= 0.0 {
        return Err(EstimatorError::NotPositive("attitude_std"));
    }
    check_latency(m.latency_s)
}

pub(crate) fn check_pose(m: &PoseMeasurement) -> Result<(), EstimatorError> {
    check_position(&m.position_part())?;
    check_attitude(&m.attitude_part())
}

fn check_latency(l: Real) -> Result<(), EstimatorError> {
    if !l.is_finite() {
        return Err(EstimatorError::NonFinite("latency_s"));
    }
    if l < 0.0 {
        return Err(EstimatorError::NegativeLatency(l));
    }
    Ok(())
}

/// The rotation over `tau` after an entry, with the sample that follows it (zero rate if none).
pub(super) fn rotation_over(
    x: &Nominal,
    next: Option<&ImuSample>,
    tau: Real,
) -> UnitQuaternion<Real> {
    match next {
        Some(s) if tau > 0.0 => UnitQuaternion::from_scaled_axis((s.gyro - x.bg) * tau),
        _ => UnitQuaternion::identity(),
    }
}

/// Fuse a position measurement into `(x, p)`; on error nothing changes.
pub(crate) fn fuse_position(
    x: &mut Nominal,
    p: &mut Cov,
    m: &PendingPosition,
    next: Option<&ImuSample>,
    cfg: &EstimatorConfig,
) -> Result<Real, EstimatorError> {
    fuse_position_in(x, p, m, next, cfg, Form::Joseph)
}

/// Fuse an attitude measurement into `(x, p)`; on error nothing changes.
pub(crate) fn fuse_attitude(
    x: &mut Nominal,
    p: &mut Cov,
    m: &PendingAttitude,
    next: Option<&ImuSample>,
    cfg: &EstimatorConfig,
) -> Result<Real, EstimatorError> {
    fuse_attitude_in(x, p, m, next, cfg, Form::Joseph)
}

/// How an update writes the posterior covariance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Form {
    /// `(I − KH) P (I − KH)ᵀ + K R Kᵀ` (the replaying filter's).
    Joseph,
    /// `P − Wᵀ W`, `W = L⁻¹ H P` with `S = L Lᵀ`: the same posterior for the optimal gain
    /// (equal to rounding: tested), symmetric by construction, a rank-3 downdate of about 360
    /// multiplications (the horizon filter's, as EKF2's).
    Standard,
}

/// [`fuse_position`] with the covariance written in `form`.
pub(crate) fn fuse_position_in(
    x: &mut Nominal,
    p: &mut Cov,
    m: &PendingPosition,
    next: Option<&ImuSample>,
    cfg: &EstimatorConfig,
    form: Form,
) -> Result<Real, EstimatorError> {
    // Predicted position at the measurement instant: p + v tau + a tau^2 / 2, with the
    // acceleration of the following sample (exact to O(tau^3)).
    let a = match next {
        Some(s) => x.q * (s.accel - x.ba) + Vector3::new(0.0, 0.0, -cfg.gravity),
        None => Vector3::zeros(),
    };
    let pred = x.p + x.v * m.tau + a * (0.5 * m.tau * m.tau);
    let mut h = SMatrix::<Real, 3, N_ERR>::zeros();
    h.fixed_view_mut::<3, 3>(0, IP)
        .copy_from(&Matrix3::identity());
    h.fixed_view_mut::<3, 3>(0, IV)
        .copy_from(&(Matrix3::identity() * m.tau));
    kalman_in(x, p, &(m.z - pred), &h, &m.var, cfg, form)
}

/// [`fuse_attitude`] with the covariance written in `form`.
pub(crate) fn fuse_attitude_in(
    x: &mut Nominal,
    p: &mut Cov,
    m: &PendingAttitude,
    next: Option<&ImuSample>,
    cfg: &EstimatorConfig,
    form: Form,
) -> Result<Real, EstimatorError> {
    let dq = rotation_over(x, next, m.tau);
    let pred = x.q * dq;
    let r = (pred.inverse() * m.q).scaled_axis();
    let mut h = SMatrix::<Real, 3, N_ERR>::zeros();
    h.fixed_view_mut::<3, 3>(0, ITH)
        .copy_from(&dq.to_rotation_matrix().into_inner().transpose());
    kalman_in(x, p, &r, &h, &Vector3::repeat(m.var), cfg, form)
}
