//! `nq_horizon_*`: the core's delayed-horizon filter (`neuroquad_core::estimator::horizon`,
//! PX4 EKF2's arrangement) in caller-allocated memory.
//!
//! The same error-state EKF as `nq_estimator_*` (the same `NqEstimatorConfig`, initial state,
//! IMU samples and fixes), run on a horizon `delay_s` behind the latest IMU sample at the
//! fusion rate (`fusion_period_s`, 10 ms by default) on the IMU deltas of each fusion interval,
//! with an output predictor that carries the filter's state to the present at every IMU
//! sample. An IMU sample is an accumulation; the covariance is propagated once per fusion
//! interval; a fix is queued when it arrives and fused, once, when the horizon reaches its
//! instant (no replay). A fix may be up to `delay_s` old.
//!
//! Against the replaying filter: an IMU sample costs a fraction, memory is a ring of
//! `NQ_HORIZON_CAPACITY` closed intervals and as many queued fixes instead of a history of
//! IMU instants each with its covariance; but a fix's NIS and gate verdict are known only when
//! the horizon reaches it (`nq_horizon_fixes` counts the fused and the rejected), and a fix
//! of one kind alone for attitude is not offered (a mocap frame is one `nq_horizon_update_pose`).

use crate::estimator::{
    check_init, group_std, imu_sample, position_fix, quaternion, refusal, NqEstimatorConfig,
    NqEstimatorInit, NqEstimatorStd, NqImuSample, NqPositionMeasurement,
};
use crate::mem::{check_memory, context, invalidate, read_in, write_out, Context};
use crate::nq_core::estimator::{
    horizon::DEFAULT_CAPACITY, EstimatorConfig, GroupStd, HorizonConfig, HorizonEstimator, Init,
    PoseMeasurement, IBA, IBG, IP, ITH, IV,
};
use crate::nq_core::math::clamp;
use crate::nq_core::real::{self, Real};
use crate::status::{run, NqStatus};
use crate::types::{double, real, NqState};
use core::ffi::c_void;
use core::mem::{align_of, size_of, MaybeUninit};
use nalgebra::Vector3;

/// The horizon filter's ring capacity: closed fusion intervals waiting for the horizon (it may
/// lag `NQ_HORIZON_CAPACITY - 1` fusion periods, 310 ms at 100 Hz) and fixes queued.
pub const NQ_HORIZON_CAPACITY: u32 = 32;
const CAP: usize = NQ_HORIZON_CAPACITY as usize;
const _: () = assert!(CAP == DEFAULT_CAPACITY);

/// An upper bound of `nq_horizon_size()` on every target (16 kB), for static allocation;
/// checked at compile time for the target being built.
pub const NQ_HORIZON_CONTEXT_MAX: usize = 16 * 1024;
/// The alignment `nq_horizon_align` reports on every supported target.
pub const NQ_HORIZON_CONTEXT_ALIGN: usize = 8;

/// An initialised horizon-filter context (opaque: the memory given to `nq_horizon_init`).
pub struct NqHorizon {
    _opaque: [u8; 0],
}

/// The horizon filter's tuning: the EKF's (`NqEstimatorConfig`) and its two clocks.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqHorizonConfig {
    /// The error-state EKF's noise, gate and initial uncertainty (as `nq_estimator_*`).
    pub filter: NqEstimatorConfig,
    /// Length of a fusion interval, s, > 0 (default 0.01: 100 Hz). An interval closes on the
    /// first IMU sample at or past it.
    pub fusion_period_s: f64,
    /// How far the horizon stays behind the latest IMU sample, s, >= 0 (default 0.02): the
    /// oldest latency a fix may have. Set it to the largest latency of the fixes the vehicle
    /// receives.
    pub delay_s: f64,
}

/// A motion-capture frame: position and attitude of one instant, fused together.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqPoseMeasurement {
    /// Inertial position, m (z up).
    pub position: [f64; 3],
    /// 1-sigma position noise per axis, m, > 0.
    pub position_std: [f64; 3],
    /// Body to inertial unit quaternion `[w, x, y, z]`, norm at least 0.5 (renormalised).
    pub quaternion: [f64; 4],
    /// 1-sigma attitude noise per body axis, rad, > 0.
    pub attitude_std: f64,
    /// Age at delivery, s, >= 0.
    pub latency_s: f64,
}

/// What became of the fixes so far (since init or reset).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqHorizonFixes {
    /// Fixes fused at the horizon.
    pub fused: u32,
    /// Fixes refused at the horizon (the innovation gate, a numerical failure) and skipped.
    pub rejected: u32,
}

impl From<HorizonConfig> for NqHorizonConfig {
    fn from(c: HorizonConfig) -> Self {
        NqHorizonConfig {
            filter: c.filter.into(),
            fusion_period_s: double(c.fusion_period_s),
            delay_s: double(c.delay_s),
        }
    }
}

impl From<NqHorizonConfig> for HorizonConfig {
    fn from(c: NqHorizonConfig) -> Self {
        HorizonConfig {
            filter: EstimatorConfig::from(c.filter),
            fusion_period_s: real(c.fusion_period_s),
            delay_s: real(c.delay_s),
        }
    }
}

/// What `nq_horizon_init` writes: the magic number, then the filter.
#[repr(C)]
pub(crate) struct HorizonContext {
    magic: u64,
    est: HorizonEstimator<CAP>,
}

const _: () = assert!(size_of::<HorizonContext>() <= NQ_HORIZON_CONTEXT_MAX);
const _: () = assert!(align_of::<HorizonContext>() <= NQ_HORIZON_CONTEXT_ALIGN);

impl Context for HorizonContext {
    const MAGIC: u64 = 0x4e51_484f_525a_0001; // "NQHORZ", version 1
}

/// The filter in `ctx`.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_horizon_init`.
unsafe fn filter<'a>(ctx: *mut NqHorizon) -> Result<&'a mut HorizonEstimator<CAP>, NqStatus> {
    Ok(&mut context::<HorizonContext>(ctx.cast())?.est)
}

/// Refuse a filter whose present estimate is no longer finite. The core refuses a sample
/// whose accumulated interval is not finite (a gyro of 1e300 rad/s), but finite intervals
/// can still overflow where the output predictor composes them with a state near the float's
/// range, and a failed propagation at the horizon does not undo the output's intervals. The
/// check costs one composition of the open interval, a small part of a fusion step, so
/// `nq_horizon_propagate` makes it only at the samples where the horizon moves (the fusion
/// rate) and `nq_horizon_state` at every read.
fn present_finite(e: &HorizonEstimator<CAP>) -> Result<(), NqStatus> {
    let x = e.output();
    let finite = crate::nq_core::math::all_finite(x.p.as_slice())
        && crate::nq_core::math::all_finite(x.v.as_slice())
        && crate::nq_core::math::all_finite(x.q.coords.as_slice());
    if finite {
        Ok(())
    } else {
        Err(NqStatus::Numerical)
    }
}

/// Bytes of memory a horizon filter needs.
#[no_mangle]
pub extern "C" fn nq_horizon_size() -> usize {
    size_of::<HorizonContext>()
}

/// Alignment, in bytes, of a horizon-filter context.
#[no_mangle]
pub extern "C" fn nq_horizon_align() -> usize {
    align_of::<HorizonContext>()
}

/// The default tuning into `*out`: `nq_estimator_config_default`'s filter, fusion at 100 Hz,
/// a horizon 20 ms behind.
///
/// # Safety
/// `out` must be NULL (refused) or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_horizon_config_default(out: *mut NqHorizonConfig) -> NqStatus {
    run(|| write_out(out, HorizonConfig::default().into()))
}

/// Build a horizon filter in the caller's memory `mem` of `len` bytes (at least
/// `nq_horizon_size()`, aligned to `nq_horizon_align()`), tuned by `config` and started from
/// `init` at time 0. `mem` is then the context (`(NqHorizon *)mem`).
///
/// Statuses: `NULL_POINTER`, `BUFFER_TOO_SMALL`, `MISALIGNED` (memory untouched);
/// `INVALID_CONFIG`, `NON_FINITE_INPUT` (`init`), `NUMERICAL` (the memory no longer holds a
/// context).
///
/// # Safety
/// `mem` must be NULL or `len` writable bytes; `config`, `init` NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn nq_horizon_init(
    mem: *mut c_void,
    len: usize,
    config: *const NqHorizonConfig,
    init: *const NqEstimatorInit,
) -> NqStatus {
    run(|| {
        let (cfg, init) = match (read_in(config), read_in(init)) {
            (Ok(c), Ok(i)) => (HorizonConfig::from(c), Init::from(i)),
            _ => return Err(NqStatus::NullPointer),
        };
        let slot = check_memory::<HorizonContext>(mem, len)?;
        // Built in place (`HorizonEstimator::new_in`): the stack never holds a whole filter.
        let est =
            &mut *core::ptr::addr_of_mut!((*slot).est).cast::<MaybeUninit<HorizonEstimator<CAP>>>();
        match HorizonEstimator::<CAP>::new_in(est, cfg, &init) {
            Ok(_) => {
                // Last: the magic makes the context valid.
                core::ptr::addr_of_mut!((*slot).magic).write(HorizonContext::MAGIC);
                Ok(())
            }
            Err(e) => {
                invalidate(slot);
                Err(refusal(e))
            }
        }
    })
}

/// Forget the past and start again from `init` at time 0 (same configuration).
///
/// Statuses: `NULL_POINTER`, `MISALIGNED`, `NOT_INITIALISED`, `NON_FINITE_INPUT`,
/// `INVALID_CONFIG` (`init.std`), `NUMERICAL`; a refusal leaves the filter as it was.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_horizon_init`; `init` NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn nq_horizon_reset(
    ctx: *mut NqHorizon,
    init: *const NqEstimatorInit,
) -> NqStatus {
    run(|| {
        let e = filter(ctx)?;
        let init = Init::from(read_in(init)?);
        check_init(&init)?;
        e.reset(&init).map_err(refusal)
    })
}

/// Take one IMU sample: accumulated into the open fusion interval; when the interval is full
/// it closes, and the filter consumes every closed interval at least `delay_s` old (propagates
/// once over it and fuses the fixes queued in it).
///
/// Statuses: `NULL_POINTER`, `MISALIGNED`, `NOT_INITIALISED`, `NON_FINITE_INPUT`,
/// `BAD_INTERVAL` (state unchanged), `NUMERICAL` (the filter's propagation failed, or the
/// present estimate is no longer finite: the filter does not recover, reset it; until then
/// every later sample at which the horizon moves and every `nq_horizon_state` say so).
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_horizon_init`; `sample` NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn nq_horizon_propagate(
    ctx: *mut NqHorizon,
    sample: *const NqImuSample,
) -> NqStatus {
    run(|| {
        let e = filter(ctx)?;
        let s = imu_sample(&read_in(sample)?);
        let horizon = e.horizon();
        e.propagate(&s).map_err(refusal)?;
        if e.horizon() != horizon {
            present_finite(e)?;
        }
        Ok(())
    })
}

/// Queue a position fix of the state `m.latency_s` before the latest IMU sample; it is fused
/// when the horizon reaches its instant (at once if that is the horizon's instant).
///
/// Statuses: `NULL_POINTER`, `MISALIGNED`, `NOT_INITIALISED`, `NON_FINITE_INPUT`,
/// `INVALID_INPUT` (std <= 0, negative latency), `TOO_OLD` (older than the horizon, or older
/// than a fix already queued), `QUEUE_FULL` (nothing changed on any refusal).
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_horizon_init`; `m` NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn nq_horizon_update_position(
    ctx: *mut NqHorizon,
    m: *const NqPositionMeasurement,
) -> NqStatus {
    run(|| {
        let e = filter(ctx)?;
        let m = position_fix(&read_in(m)?);
        e.update_position(&m).map_err(refusal)
    })
}

/// Queue a motion-capture frame (position and attitude of one instant, one update at the
/// horizon); as `nq_horizon_update_position`.
///
/// Statuses: as `nq_horizon_update_position` (`NON_FINITE_INPUT` also for a quaternion of
/// norm below 0.5).
///
/// # Safety
/// As `nq_horizon_update_position`.
#[no_mangle]
pub unsafe extern "C" fn nq_horizon_update_pose(
    ctx: *mut NqHorizon,
    m: *const NqPoseMeasurement,
) -> NqStatus {
    run(|| {
        let e = filter(ctx)?;
        let m = read_in(m)?;
        let m = PoseMeasurement {
            position: Vector3::from(real(m.position)),
            position_std: Vector3::from(real(m.position_std)),
            attitude: quaternion(m.quaternion),
            attitude_std: real(m.attitude_std),
            latency_s: real(m.latency_s),
        };
        e.update_pose(&m).map_err(refusal)
    })
}

/// The present estimate (the output predictor's, at the latest IMU sample) in the x1..x12
/// convention, as `nq_estimator_state`, into `*out`; `NUMERICAL` (nothing written) if it is
/// not finite.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_horizon_init`; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_horizon_state(ctx: *mut NqHorizon, out: *mut NqState) -> NqStatus {
    run(|| {
        let e = filter(ctx)?;
        present_finite(e)?;
        write_out(out, e.state().into())
    })
}

/// 1-sigma per axis of each error-state group at the horizon (`nq_horizon_horizon_time`; the
/// filter's own covariance, as EKF2 reports it) into `*out`.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_horizon_init`; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_horizon_std(ctx: *mut NqHorizon, out: *mut NqEstimatorStd) -> NqStatus {
    run(|| {
        let e = filter(ctx)?;
        let p = e.covariance();
        let sd = |off: usize| {
            Vector3::from_fn(|i, _| real::sqrt(clamp(p[(off + i, off + i)], 0.0, Real::MAX)))
        };
        write_out(
            out,
            group_std(GroupStd {
                position: sd(IP),
                velocity: sd(IV),
                attitude: sd(ITH),
                gyro_bias: sd(IBG),
                accel_bias: sd(IBA),
            }),
        )
    })
}

/// The time of the latest IMU sample since init or reset, s, into `*out`.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_horizon_init`; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_horizon_time(ctx: *mut NqHorizon, out: *mut f64) -> NqStatus {
    run(|| {
        let e = filter(ctx)?;
        write_out(out, e.time())
    })
}

/// The horizon (the instant of the filter's own state: the end of the last fusion interval it
/// consumed), s since init or reset, into `*out`.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_horizon_init`; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_horizon_horizon_time(ctx: *mut NqHorizon, out: *mut f64) -> NqStatus {
    run(|| {
        let e = filter(ctx)?;
        write_out(out, e.horizon())
    })
}

/// How many fixes were fused and how many refused at the horizon so far, into `*out`.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_horizon_init`; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_horizon_fixes(
    ctx: *mut NqHorizon,
    out: *mut NqHorizonFixes,
) -> NqStatus {
    run(|| {
        let e = filter(ctx)?;
        write_out(
            out,
            NqHorizonFixes {
                fused: e.fused(),
                rejected: e.rejected(),
            },
        )
    })
}
