//! `nq_estimator_*`: the core's on-board estimator (error-state EKF on IMU samples and delayed
//! position / attitude fixes, `neuroquad_core::estimator`) in caller-allocated memory.
//!
//! The filter keeps a ring buffer of the last `history` IMU instants (about 2.1 kB each) to
//! re-fuse delayed measurements; a measurement may be up to `(history - 1)` IMU intervals old.
//! Two lengths are offered:
//!
//! | `history` | context | latency covered at 1 kHz / 500 Hz / 250 Hz IMU |
//! | --- | --- | --- |
//! | `NQ_ESTIMATOR_HISTORY_SMALL` = 16 | bound `NQ_ESTIMATOR_SMALL_CONTEXT_MAX` = 36 kB | 15 / 30 / 60 ms |
//! | `NQ_ESTIMATOR_HISTORY_DEFAULT` = 64 (the core's default) | bound 136 kB | 63 / 126 / 252 ms |
//!
//! (`nq_estimator_size(history)` gives the exact size on the target.)

use crate::mem::{check_memory, invalidate, is_aligned, read_in, write_opt, write_out, Context};
use crate::nq_core::estimator::{
    AttitudeMeasurement, ConfigError, Estimator, EstimatorConfig, EstimatorError, GroupStd,
    ImuSample, Init, InitialStd, PositionMeasurement, UpdateReport, DEFAULT_HISTORY,
};
use crate::nq_core::real::Real;
use crate::status::{guard, run, NqStatus};
use crate::types::{double, real, NqState};
use core::ffi::c_void;
use core::mem::{align_of, size_of, MaybeUninit};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// The short history: 16 IMU instants (15 intervals of latency), about 36 kB.
pub const NQ_ESTIMATOR_HISTORY_SMALL: u32 = 16;
/// The core's default history: 64 IMU instants (63 intervals of latency), about 138 kB.
pub const NQ_ESTIMATOR_HISTORY_DEFAULT: u32 = 64;
const _: () = assert!(NQ_ESTIMATOR_HISTORY_DEFAULT as usize == DEFAULT_HISTORY);

/// An upper bound of `nq_estimator_size(NQ_ESTIMATOR_HISTORY_SMALL)` on every target (36 kB),
/// for static allocation; checked at compile time for the target being built.
pub const NQ_ESTIMATOR_SMALL_CONTEXT_MAX: usize = 36 * 1024;
/// An upper bound of `nq_estimator_size(NQ_ESTIMATOR_HISTORY_DEFAULT)` on every target
/// (136 kB); checked at compile time.
pub const NQ_ESTIMATOR_DEFAULT_CONTEXT_MAX: usize = 136 * 1024;
/// The alignment `nq_estimator_align` reports for both lengths on every supported target.
pub const NQ_ESTIMATOR_CONTEXT_ALIGN: usize = 8;

const SMALL: usize = NQ_ESTIMATOR_HISTORY_SMALL as usize;
const LARGE: usize = NQ_ESTIMATOR_HISTORY_DEFAULT as usize;

/// An initialised estimator context (opaque: the memory given to `nq_estimator_init`).
pub struct NqEstimator {
    _opaque: [u8; 0],
}

/// 1-sigma initial uncertainty per axis of each error-state group (`InitialStd`), all > 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqInitialStd {
    /// Position, m.
    pub position: f64,
    /// Velocity, m/s.
    pub velocity: f64,
    /// Attitude (local rotation vector), rad.
    pub attitude: f64,
    /// Gyro bias, rad/s.
    pub gyro_bias: f64,
    /// Accelerometer bias, m/s^2.
    pub accel_bias: f64,
}

/// The filter's tuning (`EstimatorConfig`; defaults: a Bosch BMI088): data-sheet densities,
/// not per-sample deviations.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqEstimatorConfig {
    /// Gravitational acceleration, m/s^2 (inertial -z), > 0.
    pub gravity: f64,
    /// Gyro white-noise density, rad/s/sqrt(Hz), > 0.
    pub gyro_noise_density: f64,
    /// Accelerometer white-noise density, m/s^2/sqrt(Hz), > 0.
    pub accel_noise_density: f64,
    /// Gyro bias random-walk density, rad/s^2/sqrt(Hz), >= 0.
    pub gyro_bias_random_walk: f64,
    /// Accelerometer bias random-walk density, m/s^3/sqrt(Hz), >= 0.
    pub accel_bias_random_walk: f64,
    /// Longest IMU interval accepted, s, > 0.
    pub max_imu_dt: f64,
    /// Chi-square gate on each update's NIS, > 0 (+infinity: no gate).
    pub innovation_gate: f64,
    /// Floor on each diagonal entry of P after an update, > 0.
    pub variance_floor: f64,
    /// Initial uncertainty.
    pub initial_std: NqInitialStd,
}

/// Where the filter starts: attitude, position and body velocity of `state` (its body rates
/// are ignored: they come from the gyro), bias estimates and their uncertainty.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqEstimatorInit {
    /// Initial state (x1..x12 convention).
    pub state: NqState,
    /// Initial gyro-bias estimate, rad/s.
    pub gyro_bias: [f64; 3],
    /// Initial accelerometer-bias estimate, m/s^2.
    pub accel_bias: [f64; 3],
    /// 1-sigma uncertainty of each group.
    pub std: NqInitialStd,
}

/// One IMU sample: body-axis rates and specific force at its instant, and the time since the
/// previous sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqImuSample {
    /// Gyro, rad/s, body axes.
    pub gyro: [f64; 3],
    /// Accelerometer (specific force), m/s^2, body axes (a level vehicle at rest reads
    /// `[0, 0, +g]`).
    pub accel: [f64; 3],
    /// Interval since the previous sample, s, in `(0, max_imu_dt]`.
    pub dt: f64,
}

/// A position fix of the state `latency_s` before the latest IMU sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqPositionMeasurement {
    /// Inertial position, m (z up).
    pub position: [f64; 3],
    /// 1-sigma noise per axis, m, > 0.
    pub std: [f64; 3],
    /// Age at delivery, s, >= 0.
    pub latency_s: f64,
}

/// An attitude fix (body to inertial unit quaternion, renormalised) of the state `latency_s`
/// before the latest IMU sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqAttitudeMeasurement {
    /// `[w, x, y, z]`, norm at least 0.5 (renormalised).
    pub quaternion: [f64; 4],
    /// 1-sigma noise per body axis, rad, > 0.
    pub std: f64,
    /// Age at delivery, s, >= 0.
    pub latency_s: f64,
}

/// What an update did (also filled for `GATED`: the NIS that was refused).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqUpdateReport {
    /// Normalised innovation squared.
    pub nis: f64,
    /// IMU intervals re-propagated after the measurement's instant.
    pub replayed: u32,
}

/// 1-sigma per axis of each error-state group (square roots of P's diagonal).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqEstimatorStd {
    /// Position, inertial axes, m.
    pub position: [f64; 3],
    /// Velocity, inertial axes, m/s.
    pub velocity: [f64; 3],
    /// Attitude, body-axis rotation vector, rad.
    pub attitude: [f64; 3],
    /// Gyro bias, rad/s.
    pub gyro_bias: [f64; 3],
    /// Accelerometer bias, m/s^2.
    pub accel_bias: [f64; 3],
}

impl From<InitialStd> for NqInitialStd {
    fn from(s: InitialStd) -> Self {
        let InitialStd {
            position,
            velocity,
            attitude,
            gyro_bias,
            accel_bias,
        } = s;
        NqInitialStd {
            position: double(position),
            velocity: double(velocity),
            attitude: double(attitude),
            gyro_bias: double(gyro_bias),
            accel_bias: double(accel_bias),
        }
    }
}

impl From<NqInitialStd> for InitialStd {
    fn from(s: NqInitialStd) -> Self {
        InitialStd {
            position: real(s.position),
            velocity: real(s.velocity),
            attitude: real(s.attitude),
            gyro_bias: real(s.gyro_bias),
            accel_bias: real(s.accel_bias),
        }
    }
}

impl From<EstimatorConfig> for NqEstimatorConfig {
    fn from(c: EstimatorConfig) -> Self {
        let EstimatorConfig {
            gravity,
            gyro_noise_density,
            accel_noise_density,
            gyro_bias_random_walk,
            accel_bias_random_walk,
            max_imu_dt,
            innovation_gate,
            variance_floor,
            initial_std,
        } = c;
        NqEstimatorConfig {
            gravity: double(gravity),
            gyro_noise_density: double(gyro_noise_density),
            accel_noise_density: double(accel_noise_density),
            gyro_bias_random_walk: double(gyro_bias_random_walk),
            accel_bias_random_walk: double(accel_bias_random_walk),
            max_imu_dt: double(max_imu_dt),
            innovation_gate: double(innovation_gate),
            variance_floor: double(variance_floor),
            initial_std: initial_std.into(),
        }
    }
}

impl From<NqEstimatorConfig> for EstimatorConfig {
    fn from(c: NqEstimatorConfig) -> Self {
        EstimatorConfig {
            gravity: real(c.gravity),
            gyro_noise_density: real(c.gyro_noise_density),
            accel_noise_density: real(c.accel_noise_density),
            gyro_bias_random_walk: real(c.gyro_bias_random_walk),
            accel_bias_random_walk: real(c.accel_bias_random_walk),
            max_imu_dt: real(c.max_imu_dt),
            innovation_gate: real(c.innovation_gate),
            variance_floor: real(c.variance_floor),
            initial_std: c.initial_std.into(),
        }
    }
}

impl From<NqEstimatorInit> for Init {
    fn from(i: NqEstimatorInit) -> Self {
        Init {
            state: i.state.into(),
            gyro_bias: Vector3::from(real(i.gyro_bias)),
            accel_bias: Vector3::from(real(i.accel_bias)),
            std: i.std.into(),
        }
    }
}

/// The status of an estimator refusal (both filters).
pub(crate) fn refusal(e: EstimatorError) -> NqStatus {
    match e {
        EstimatorError::Config(ConfigError::NotFinite(_))
        | EstimatorError::Config(ConfigError::NotPositive(_))
        | EstimatorError::Config(ConfigError::Negative(_)) => NqStatus::InvalidConfig,
        EstimatorError::NonFinite(_) => NqStatus::NonFiniteInput,
        EstimatorError::NotPositive(_) | EstimatorError::NegativeLatency(_) => {
            NqStatus::InvalidInput
        }
        EstimatorError::BadInterval { .. } => NqStatus::BadInterval,
        EstimatorError::TooOld { .. } => NqStatus::TooOld,
        EstimatorError::SlotTaken(_) => NqStatus::SlotTaken,
        EstimatorError::QueueFull => NqStatus::QueueFull,
        EstimatorError::Gated { .. } => NqStatus::Gated,
        EstimatorError::Numerical(_) => NqStatus::Numerical,
    }
}

/// An IMU sample in the core's precision.
pub(crate) fn imu_sample(s: &NqImuSample) -> ImuSample {
    ImuSample {
        gyro: Vector3::from(real(s.gyro)),
        accel: Vector3::from(real(s.accel)),
        dt: real(s.dt),
    }
}

/// A position fix in the core's precision.
pub(crate) fn position_fix(m: &NqPositionMeasurement) -> PositionMeasurement {
    PositionMeasurement {
        position: Vector3::from(real(m.position)),
        std: Vector3::from(real(m.std)),
        latency_s: real(m.latency_s),
    }
}

/// A quaternion `[w, x, y, z]` from C, not normalised here: the core checks the norm and
/// renormalises.
pub(crate) fn quaternion(q: [f64; 4]) -> UnitQuaternion<Real> {
    let [w, x, y, z] = q;
    UnitQuaternion::new_unchecked(Quaternion::new(real(w), real(x), real(y), real(z)))
}

/// The groups' 1-sigma from the core's.
pub(crate) fn group_std(s: GroupStd) -> NqEstimatorStd {
    NqEstimatorStd {
        position: double(s.position.into()),
        velocity: double(s.velocity.into()),
        attitude: double(s.attitude.into()),
        gyro_bias: double(s.gyro_bias.into()),
        accel_bias: double(s.accel_bias.into()),
    }
}

/// The checks `reset` needs before it touches a filter (it validates as it goes).
pub(crate) fn check_init(init: &Init) -> Result<(), NqStatus> {
    init.std.validate().map_err(|e| refusal(e.into()))?;
    if !init.state.is_finite()
        || !crate::nq_core::math::all_finite(init.gyro_bias.as_slice())
        || !crate::nq_core::math::all_finite(init.accel_bias.as_slice())
    {
        return Err(NqStatus::NonFiniteInput);
    }
    Ok(())
}

/// What `nq_estimator_init` writes: the magic number, the history length (so every entry
/// point can tell the two layouts apart), then the filter.
#[repr(C)]
pub(crate) struct EstimatorContext<const N: usize> {
    magic: u64,
    history: u32,
    est: Estimator<N>,
}

const _: () = assert!(size_of::<EstimatorContext<SMALL>>() <= NQ_ESTIMATOR_SMALL_CONTEXT_MAX);
const _: () = assert!(size_of::<EstimatorContext<LARGE>>() <= NQ_ESTIMATOR_DEFAULT_CONTEXT_MAX);
const _: () = assert!(align_of::<EstimatorContext<SMALL>>() <= NQ_ESTIMATOR_CONTEXT_ALIGN);
const _: () =
    assert!(align_of::<EstimatorContext<LARGE>>() == align_of::<EstimatorContext<SMALL>>());

impl<const N: usize> Context for EstimatorContext<N> {
    const MAGIC: u64 = 0x4e51_4553_5449_0001; // "NQESTI", version 1
}

/// The two layouts behind one context pointer.
enum Est<'a> {
    Small(&'a mut Estimator<SMALL>),
    Large(&'a mut Estimator<LARGE>),
}

/// Call `$f` on the estimator behind `$e`, whichever its history.
macro_rules! with {
    ($e:expr, |$x:ident| $body:expr) => {
        match $e {
            Est::Small($x) => $body,
            Est::Large($x) => $body,
        }
    };
}

/// The prefix both layouts share (`#[repr(C)]`: `magic`, then `history`).
#[repr(C)]
struct Header {
    magic: u64,
    history: u32,
}

/// The estimator in `ctx`: the shared header is read first (magic, then the history length),
/// and only then is the memory viewed as the layout that length names.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_estimator_init`.
unsafe fn estimator<'a>(ctx: *mut NqEstimator) -> Result<Est<'a>, NqStatus> {
    if ctx.is_null() {
        return Err(NqStatus::NullPointer);
    }
    if !is_aligned(ctx.cast(), align_of::<EstimatorContext<SMALL>>()) {
        return Err(NqStatus::Misaligned);
    }
    let h = ctx.cast::<Header>().read();
    if h.magic != EstimatorContext::<SMALL>::MAGIC {
        return Err(NqStatus::NotInitialised);
    }
    match h.history {
        NQ_ESTIMATOR_HISTORY_SMALL => Ok(Est::Small(
            &mut (*ctx.cast::<EstimatorContext<SMALL>>()).est,
        )),
        NQ_ESTIMATOR_HISTORY_DEFAULT => Ok(Est::Large(
            &mut (*ctx.cast::<EstimatorContext<LARGE>>()).est,
        )),
        _ => Err(NqStatus::NotInitialised),
    }
}

/// Bytes of memory an estimator with `history` instants needs (0 for an unsupported length).
#[no_mangle]
pub extern "C" fn nq_estimator_size(history: u32) -> usize {
    match history {
        NQ_ESTIMATOR_HISTORY_SMALL => size_of::<EstimatorContext<SMALL>>(),
        NQ_ESTIMATOR_HISTORY_DEFAULT => size_of::<EstimatorContext<LARGE>>(),
        _ => 0,
    }
}

/// Alignment, in bytes, of an estimator context (0 for an unsupported length).
#[no_mangle]
pub extern "C" fn nq_estimator_align(history: u32) -> usize {
    match history {
        NQ_ESTIMATOR_HISTORY_SMALL => align_of::<EstimatorContext<SMALL>>(),
        NQ_ESTIMATOR_HISTORY_DEFAULT => align_of::<EstimatorContext<LARGE>>(),
        _ => 0,
    }
}

/// The default tuning (BMI088 noise, 10 m/s^2 gravity, no gate) into `*out`.
///
/// # Safety
/// `out` must be NULL (refused) or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_estimator_config_default(out: *mut NqEstimatorConfig) -> NqStatus {
    run(|| write_out(out, EstimatorConfig::default().into()))
}

/// Build the filter in `slot`: the header first, then the core builds the filter in place
/// (`Estimator::new_in`), so the stack never holds a whole filter.
///
/// # Safety
/// `slot` passed `check_memory` for this type.
unsafe fn build<const N: usize>(
    slot: *mut EstimatorContext<N>,
    cfg: EstimatorConfig,
    init: &Init,
) -> Result<(), NqStatus> {
    let est = &mut *core::ptr::addr_of_mut!((*slot).est).cast::<MaybeUninit<Estimator<N>>>();
    Estimator::<N>::new_in(est, cfg, init).map_err(refusal)?;
    core::ptr::addr_of_mut!((*slot).history).write(N as u32);
    // Last: the magic makes the context valid.
    core::ptr::addr_of_mut!((*slot).magic).write(EstimatorContext::<N>::MAGIC);
    Ok(())
}

/// Build an estimator with `history` instants (`NQ_ESTIMATOR_HISTORY_SMALL` or
/// `NQ_ESTIMATOR_HISTORY_DEFAULT`) in the caller's memory `mem` of `len` bytes (at least
/// `nq_estimator_size(history)`, aligned to `nq_estimator_align(history)`), tuned by `config`
/// and started from `init` at time 0. `mem` is then the context (`(NqEstimator *)mem`).
///
/// Statuses: `NULL_POINTER`, `UNSUPPORTED_HISTORY`, `BUFFER_TOO_SMALL`, `MISALIGNED` (memory
/// untouched); `INVALID_CONFIG`, `NON_FINITE_INPUT` (`init`), `NUMERICAL` (the memory no
/// longer holds a context).
///
/// # Safety
/// `mem` must be NULL or `len` writable bytes; `config`, `init` NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn nq_estimator_init(
    mem: *mut c_void,
    len: usize,
    history: u32,
    config: *const NqEstimatorConfig,
    init: *const NqEstimatorInit,
) -> NqStatus {
    run(|| {
        let (cfg, init) = match (read_in(config), read_in(init)) {
            (Ok(c), Ok(i)) => (EstimatorConfig::from(c), Init::from(i)),
            _ => return Err(NqStatus::NullPointer),
        };
        match history {
            NQ_ESTIMATOR_HISTORY_SMALL => {
                let slot = check_memory::<EstimatorContext<SMALL>>(mem, len)?;
                build(slot, cfg, &init).inspect_err(|_| invalidate(slot))
            }
            NQ_ESTIMATOR_HISTORY_DEFAULT => {
                let slot = check_memory::<EstimatorContext<LARGE>>(mem, len)?;
                build(slot, cfg, &init).inspect_err(|_| invalidate(slot))
            }
            _ => Err(NqStatus::UnsupportedHistory),
        }
    })
}

/// Forget the past and start again from `init` at time 0 (same configuration).
///
/// Statuses: `NULL_POINTER`, `MISALIGNED`, `NOT_INITIALISED`, `NON_FINITE_INPUT`,
/// `INVALID_CONFIG` (`init.std`), `NUMERICAL`; a refusal leaves the filter as it was.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_estimator_init`; `init` NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn nq_estimator_reset(
    ctx: *mut NqEstimator,
    init: *const NqEstimatorInit,
) -> NqStatus {
    run(|| {
        let e = estimator(ctx)?;
        let init = Init::from(read_in(init)?);
        check_init(&init)?;
        with!(e, |x| x.reset(&init)).map_err(refusal)
    })
}

/// Propagate over one IMU sample.
///
/// Statuses: `NULL_POINTER`, `MISALIGNED`, `NOT_INITIALISED`, `NON_FINITE_INPUT`,
/// `BAD_INTERVAL`, `NUMERICAL` (state unchanged on any refusal).
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_estimator_init`; `sample` NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn nq_estimator_propagate(
    ctx: *mut NqEstimator,
    sample: *const NqImuSample,
) -> NqStatus {
    run(|| {
        let e = estimator(ctx)?;
        let s = imu_sample(&read_in(sample)?);
        with!(e, |x| x.propagate(&s)).map_err(refusal)
    })
}

fn report(r: UpdateReport) -> NqUpdateReport {
    NqUpdateReport {
        nis: double(r.nis),
        replayed: r.replayed as u32,
    }
}

/// Write an update's outcome: the report on success, the refused NIS when gated.
unsafe fn finish(
    r: Result<UpdateReport, EstimatorError>,
    out: *mut NqUpdateReport,
) -> Result<(), NqStatus> {
    match r {
        Ok(r) => {
            write_opt(out, report(r));
            Ok(())
        }
        Err(e) => {
            if let EstimatorError::Gated { nis, .. } = e {
                write_opt(
                    out,
                    NqUpdateReport {
                        nis: double(nis),
                        replayed: 0,
                    },
                );
            }
            Err(refusal(e))
        }
    }
}

/// Fuse a position fix; `report` (may be NULL) receives the NIS and the replay length.
///
/// Statuses: `NULL_POINTER`, `MISALIGNED`, `NOT_INITIALISED`, `NON_FINITE_INPUT`,
/// `INVALID_INPUT` (std <= 0, negative latency), `TOO_OLD`, `SLOT_TAKEN`, `GATED`,
/// `NUMERICAL` (state unchanged on any refusal).
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_estimator_init`; `m` NULL or readable; `report`
/// NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_estimator_update_position(
    ctx: *mut NqEstimator,
    m: *const NqPositionMeasurement,
    report: *mut NqUpdateReport,
) -> NqStatus {
    run(|| {
        let e = estimator(ctx)?;
        let m = position_fix(&read_in(m)?);
        finish(with!(e, |x| x.update_position(&m)), report)
    })
}

/// Fuse an attitude fix; `report` as for `nq_estimator_update_position`.
///
/// Statuses: as `nq_estimator_update_position` (`NON_FINITE_INPUT` also for a quaternion of
/// norm below 0.5).
///
/// # Safety
/// As `nq_estimator_update_position`.
#[no_mangle]
pub unsafe extern "C" fn nq_estimator_update_attitude(
    ctx: *mut NqEstimator,
    m: *const NqAttitudeMeasurement,
    report: *mut NqUpdateReport,
) -> NqStatus {
    run(|| {
        let e = estimator(ctx)?;
        let m = read_in(m)?;
        let m = AttitudeMeasurement {
            attitude: quaternion(m.quaternion),
            std: real(m.std),
            latency_s: real(m.latency_s),
        };
        finish(with!(e, |x| x.update_attitude(&m)), report)
    })
}

/// The estimate in the x1..x12 convention (Euler 3-2-1, yaw unwrapped; body rates of the
/// latest sample minus the gyro bias; inertial position; body-frame velocity) into `*out`.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_estimator_init`; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_estimator_state(ctx: *mut NqEstimator, out: *mut NqState) -> NqStatus {
    run(|| {
        let e = estimator(ctx)?;
        write_out(out, with!(e, |x| x.state()).into())
    })
}

/// 1-sigma per axis of each error-state group into `*out`.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_estimator_init`; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_estimator_std(
    ctx: *mut NqEstimator,
    out: *mut NqEstimatorStd,
) -> NqStatus {
    run(|| {
        let e = estimator(ctx)?;
        write_out(out, group_std(with!(e, |x| x.std())))
    })
}

/// The oldest latency a measurement may have now, s (the history's span), into `*out`.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_estimator_init`; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_estimator_max_latency(
    ctx: *mut NqEstimator,
    out: *mut f64,
) -> NqStatus {
    run(|| {
        let e = estimator(ctx)?;
        write_out(out, with!(e, |x| double(x.max_latency())))
    })
}

/// The time of the latest IMU sample since init or reset, s, into `*out`.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_estimator_init`; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_estimator_time(ctx: *mut NqEstimator, out: *mut f64) -> NqStatus {
    run(|| {
        let e = estimator(ctx)?;
        write_out(out, with!(e, |x| x.time()))
    })
}

/// The history length (16 or 64) of the estimator in `ctx` (0 for an invalid context).
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_estimator_init`.
#[no_mangle]
pub unsafe extern "C" fn nq_estimator_history(ctx: *mut NqEstimator) -> u32 {
    guard(0, || match estimator(ctx) {
        Ok(Est::Small(_)) => NQ_ESTIMATOR_HISTORY_SMALL,
        Ok(Est::Large(_)) => NQ_ESTIMATOR_HISTORY_DEFAULT,
        Err(_) => 0,
    })
}
