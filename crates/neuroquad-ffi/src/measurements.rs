//! What a flight computer measures, for the controllers that use it: the IMU samples of the last
//! control period, the latest position fix with its age, and the on-board estimator's IMU bias
//! (the core's `neuroquad_core::measurements::Measurements`). `nq_controller_step_measured`
//! passes them to the controller (`neural-smc-vehicle` feeds back the measured specific force
//! and angular acceleration from them; the other kinds ignore them, bit for bit), and with
//! feature `sim` `nq_sim_measurements` gives the ones the simulator's controller would receive.
//!
//! The samples are the caller's array (`imu`, `imu_len`), oldest first with increasing times;
//! the controller keeps the newest [`NQ_MAX_IMU_SAMPLES`] when more are given. Frames: the
//! gyro is the body rate in the body frame (rad/s), the specific force is the accelerometer's
//! reading in the body frame (m/s^2: the non-gravitational acceleration, about `+g` along `b3`
//! at hover), times are seconds on the clock of `NqObservation::t`.

use crate::nq_core::measurements::{
    ImuBias, ImuMeasurement, Measurements, PositionFix, MAX_IMU_SAMPLES,
};
use crate::status::NqStatus;
use crate::types::real;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// How many IMU samples a controller keeps from one call (the newest, when given more).
pub const NQ_MAX_IMU_SAMPLES: usize = 64;
const _: () = assert!(NQ_MAX_IMU_SAMPLES == MAX_IMU_SAMPLES);

/// One IMU sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NqImuMeasurement {
    /// Sample time, s.
    pub t: f64,
    /// Body rate measured by the gyro, body frame, rad/s.
    pub gyro: [f64; 3],
    /// Specific force measured by the accelerometer, body frame, m/s^2.
    pub specific_force: [f64; 3],
}

/// The latest position fix (mocap, GNSS) the flight computer holds.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NqPositionFix {
    /// Position, world frame (z up), m.
    pub position: [f64; 3],
    /// 1 when the fix carries an attitude (mocap), else 0.
    pub has_attitude: u8,
    /// Attitude as a unit quaternion `[w, x, y, z]` (body to world), when `has_attitude`.
    pub attitude: [f64; 4],
    /// Age of the fix at the control instant (its latency plus the time since it arrived), s.
    pub age_s: f64,
    /// 1 when the fix arrived during the last period, else 0.
    pub is_new: u8,
}

/// The measurements of one control period.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct NqMeasurements {
    /// The period's IMU samples, oldest first (may be NULL when `imu_len` is 0).
    pub imu: *const NqImuMeasurement,
    /// How many samples `imu` holds.
    pub imu_len: u32,
    /// 1 when `fix` holds a position fix, else 0.
    pub has_fix: u8,
    /// The latest position fix, when `has_fix`.
    pub fix: NqPositionFix,
    /// 1 when `bias_gyro` and `bias_accel` hold the on-board estimator's bias estimate, else 0.
    pub has_bias: u8,
    /// Gyro bias estimate, body frame, rad/s (subtracted from `gyro` by the controller).
    pub bias_gyro: [f64; 3],
    /// Accelerometer bias estimate, body frame, m/s^2 (subtracted from `specific_force`).
    pub bias_accel: [f64; 3],
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn flag(v: u8) -> Result<bool, NqStatus> {
    match v {
        0 => Ok(false),
        1 => Ok(true),
        _ => Err(NqStatus::InvalidInput),
    }
}

/// The core's measurements from the C struct: `NON_FINITE_INPUT` for a non-finite number,
/// `INVALID_INPUT` for a flag other than 0 or 1, samples out of time order, a NULL `imu` with
/// samples, a negative fix age or an attitude that is not a unit quaternion (within 1e-6).
///
/// # Safety
/// `m.imu` must be NULL or valid for `m.imu_len` samples.
pub(crate) unsafe fn to_core(m: &NqMeasurements) -> Result<Measurements, NqStatus> {
    let mut out = Measurements::EMPTY;
    let n = m.imu_len as usize;
    if n > 0 {
        if m.imu.is_null() {
            return Err(NqStatus::NullPointer);
        }
        if !m.imu.is_aligned() {
            return Err(NqStatus::Misaligned);
        }
        // SAFETY: non-NULL, aligned, and valid for `imu_len` samples by the caller's contract.
        let samples = unsafe { core::slice::from_raw_parts(m.imu, n) };
        let mut last = f64::NEG_INFINITY;
        for s in samples {
            if !(s.t.is_finite() && finite(&s.gyro) && finite(&s.specific_force)) {
                return Err(NqStatus::NonFiniteInput);
            }
            if s.t < last {
                return Err(NqStatus::InvalidInput);
            }
            last = s.t;
            out.push_imu(ImuMeasurement {
                t: real(s.t),
                gyro: Vector3::from(real(s.gyro)),
                specific_force: Vector3::from(real(s.specific_force)),
            });
        }
    }
    if flag(m.has_fix)? {
        let f = &m.fix;
        if !(finite(&f.position) && f.age_s.is_finite() && finite(&f.attitude)) {
            return Err(NqStatus::NonFiniteInput);
        }
        if f.age_s < 0.0 {
            return Err(NqStatus::InvalidInput);
        }
        let attitude = if flag(f.has_attitude)? {
            let [w, x, y, z] = f.attitude;
            let q = Quaternion::new(w, x, y, z);
            if (q.norm() - 1.0).abs() > 1e-6 {
                return Err(NqStatus::InvalidInput);
            }
            Some(UnitQuaternion::new_unchecked(Quaternion::new(
                real(w),
                real(x),
                real(y),
                real(z),
            )))
        } else {
            None
        };
        out.fix = Some(PositionFix {
            position: Vector3::from(real(f.position)),
            attitude,
            age_s: real(f.age_s),
            new: flag(f.is_new)?,
        });
    }
    if flag(m.has_bias)? {
        if !(finite(&m.bias_gyro) && finite(&m.bias_accel)) {
            return Err(NqStatus::NonFiniteInput);
        }
        out.bias = Some(ImuBias {
            gyro: Vector3::from(real(m.bias_gyro)),
            accel: Vector3::from(real(m.bias_accel)),
        });
    }
    Ok(out)
}

#[cfg(feature = "sim")]
/// The C form of the core's measurements: the samples into `buf` (the newest `buf.len()` when
/// there are more), the rest into the returned struct pointing at `buf`.
pub(crate) fn from_core(m: &Measurements, buf: &mut [NqImuMeasurement]) -> NqMeasurements {
    let samples = m.imu();
    let skip = samples.len().saturating_sub(buf.len());
    let mut n = 0;
    for (dst, s) in buf.iter_mut().zip(&samples[skip..]) {
        *dst = NqImuMeasurement {
            t: s.t,
            gyro: s.gyro.into(),
            specific_force: s.specific_force.into(),
        };
        n += 1;
    }
    let (has_fix, fix) = match &m.fix {
        Some(f) => (
            1,
            NqPositionFix {
                position: f.position.into(),
                has_attitude: u8::from(f.attitude.is_some()),
                attitude: f
                    .attitude
                    .map(|q| [q.w, q.i, q.j, q.k])
                    .unwrap_or([1.0, 0.0, 0.0, 0.0]),
                age_s: f.age_s,
                is_new: u8::from(f.new),
            },
        ),
        None => (0, NqPositionFix::default()),
    };
    let (has_bias, bias) = match &m.bias {
        Some(b) => (1, *b),
        None => (0, ImuBias::default()),
    };
    NqMeasurements {
        imu: buf.as_ptr(),
        imu_len: n as u32,
        has_fix,
        fix,
        has_bias,
        bias_gyro: bias.gyro.into(),
        bias_accel: bias.accel.into(),
    }
}
