//! `nq_controller_*`: any controller of the core in caller-allocated memory.
//!
//! ```c
//! static _Alignas(8) unsigned char mem[NQ_CONTROLLER_CONTEXT_MAX];  // or nq_controller_size()
//! NqParams p;            nq_params_default(&p);
//! NqControllerConfig c;  nq_controller_config_default(NQ_CONTROLLER_KIND_NEURAL_SMC, &c);
//! if (nq_controller_init(mem, sizeof mem, NQ_CONTROLLER_KIND_NEURAL_SMC, &p, &c) != NQ_STATUS_OK) ...
//! NqController *ctx = (NqController *)mem;
//! // every Ts:  nq_controller_step(ctx, &state, &window, &applied, &cmd);
//! ```
//!
//! The context is one Rust value written into the caller's memory by `nq_controller_init`
//! (magic number first, then the kind, the parameters and configuration it was built from, then
//! the controller). Stepping never allocates and never reads a clock: the caller steps it once
//! per `params.ts`. `nq_controller_reset` rebuilds it from the stored parameters and
//! configuration (the state right after init).

use crate::config::se3_tuned::validate_se3_tuned;
use crate::config::{validate_neural, validate_params, validate_se3, Invalid, NqControllerConfig};
use crate::kind::{self, Family, KindDef};
use crate::measurements::{self, NqMeasurements};
use crate::mem::{check_memory, context, invalidate, read_in, write_opt, write_out, Context};
use crate::nq_core::controller::Command;
use crate::nq_core::controller::{ControlError, Controller, Measurements};
use crate::nq_core::neural::NeuralSmc;
use crate::nq_core::params::Params;
use crate::nq_core::reference::{RefPoint, RefWindow};
use crate::nq_core::se3::{Se3Controller, Se3Gains};
use crate::nq_core::se3_tuned::Se3Tuned;
use crate::nq_core::state::{State, Thrusts};
use crate::status::{guard, run, NqStatus};
use crate::telemetry::{self, NqSignal};
use crate::types::{
    double, NqCommand, NqParams, NqRefPoint, NqRefWindow, NqState, NqThrusts, Real,
};
use core::ffi::{c_char, c_void, CStr};
use core::mem::{align_of, size_of, MaybeUninit};

/// An initialised controller context (opaque: the memory given to `nq_controller_init`).
pub struct NqController {
    _opaque: [u8; 0],
}

/// The built controller, one variant per family.
// One context type for every kind: its size is the largest variant's, what
// `nq_controller_size` reports.
#[allow(clippy::large_enum_variant)]
pub enum Inner {
    /// The neural family.
    NeuralSmc(NeuralSmc),
    /// The SE(3) baseline.
    Se3(Se3Controller),
    /// The tuned SE(3) baseline.
    Se3Tuned(Se3Tuned),
}

impl Inner {
    fn get(&self) -> &dyn Controller {
        match self {
            Inner::NeuralSmc(c) => c,
            Inner::Se3(c) => c,
            Inner::Se3Tuned(c) => c,
        }
    }

    fn get_mut(&mut self) -> &mut dyn Controller {
        match self {
            Inner::NeuralSmc(c) => c,
            Inner::Se3(c) => c,
            Inner::Se3Tuned(c) => c,
        }
    }
}

/// What `nq_controller_init` writes into the caller's memory.
#[repr(C)]
pub(crate) struct ControllerContext {
    magic: u64,
    def: &'static KindDef,
    params: Params,
    config: NqControllerConfig,
    ctrl: Inner,
}

impl Context for ControllerContext {
    // "NQCTRL" and the ABI version: every ABI change so far changed what a context holds
    // (ABI 7: `NqParams.layout` and the actuator candidates' delivered thrusts; 6:
    // `NqNeuralSmcConfig` holds the options by name; 5: the IMU options; 4: `repeat` and
    // `actuator_id`; 3: the options beyond the paper; 2: `se3_tuned`), so a context written
    // by another version is refused.
    const MAGIC: u64 = 0x4e51_4354_524c_0000 | crate::NQ_ABI_VERSION as u64;
}

/// An upper bound of `nq_controller_size()` on every target, for static allocation
/// (`static _Alignas(8) unsigned char mem[NQ_CONTROLLER_CONTEXT_MAX]`); checked at compile time
/// for the target being built.
pub const NQ_CONTROLLER_CONTEXT_MAX: usize = 8192;
/// The alignment `nq_controller_align()` reports on every supported target (checked at compile
/// time).
pub const NQ_CONTROLLER_CONTEXT_ALIGN: usize = 8;

const _: () = assert!(size_of::<ControllerContext>() <= NQ_CONTROLLER_CONTEXT_MAX);
const _: () = assert!(align_of::<ControllerContext>() <= NQ_CONTROLLER_CONTEXT_ALIGN);

/// Check `config`'s section for `def`'s family and the parameters.
fn validate(def: &KindDef, params: &Params, config: &NqControllerConfig) -> Result<(), Invalid> {
    validate_params(params)?;
    match def.family {
        Family::NeuralSmc => validate_neural(&config.neural_smc),
        Family::Se3 => validate_se3(&config.se3),
        Family::Se3Tuned => validate_se3_tuned(&config.se3_tuned),
    }
}

/// The status of a controller's refusal.
fn refusal(e: ControlError) -> NqStatus {
    match e {
        ControlError::NonFiniteState(_) => NqStatus::NonFiniteState,
        ControlError::NonFiniteReference => NqStatus::NonFiniteReference,
        ControlError::SingularAttitude { .. } => NqStatus::SingularAttitude,
        // Only foreign controllers (a Python callable) return it; no kind of this ABI does, so
        // reaching it is a bug, reported as one.
        ControlError::External(_) => NqStatus::Panic,
    }
}

fn kind_def(kind: u32) -> Result<&'static KindDef, NqStatus> {
    kind::lookup(kind).ok_or(NqStatus::UnknownKind)
}

/// Bytes of memory a controller context needs (any kind). At most
/// `NQ_CONTROLLER_CONTEXT_MAX`.
#[no_mangle]
pub extern "C" fn nq_controller_size() -> usize {
    size_of::<ControllerContext>()
}

/// Alignment, in bytes, a controller context's memory needs. At most
/// `NQ_CONTROLLER_CONTEXT_ALIGN`.
#[no_mangle]
pub extern "C" fn nq_controller_align() -> usize {
    align_of::<ControllerContext>()
}

/// Number of controller kinds (valid kinds are `0 .. count-1`).
#[no_mangle]
pub extern "C" fn nq_controller_kind_count() -> u32 {
    kind::KINDS.len() as u32
}

/// The name of `kind` (`neural-smc`, ...), a static C string; NULL for an unknown kind.
#[no_mangle]
pub extern "C" fn nq_controller_kind_name(kind: u32) -> *const c_char {
    kind::lookup(kind).map_or(core::ptr::null(), |d| d.name.as_ptr())
}

/// The kind called `name` (as the simulator spells it) into `*kind`.
///
/// Statuses: `NULL_POINTER`, `UNKNOWN_KIND`.
///
/// # Safety
/// `name` must be NULL or a NUL-terminated string; `kind` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_kind_from_name(
    name: *const c_char,
    kind: *mut u32,
) -> NqStatus {
    run(|| {
        if name.is_null() {
            return Err(NqStatus::NullPointer);
        }
        let name = CStr::from_ptr(name);
        let def = kind::KINDS
            .iter()
            .find(|d| d.name == name)
            .ok_or(NqStatus::UnknownKind)?;
        write_out(kind, def.kind as u32)
    })
}

/// Table II (the Qball-X4) into `*out`: the parameters the paper's experiments fly.
///
/// # Safety
/// `out` must be NULL (refused) or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_params_default(out: *mut NqParams) -> NqStatus {
    run(|| write_out(out, Params::default().into()))
}

/// Check vehicle parameters: `OK` or `INVALID_PARAMS`, with `*field` (if `field` is not NULL)
/// set to a static C string naming the first bad field (`params.mass`), or NULL when all are
/// valid. Each field must be finite and inside the range a scenario's `[airframe]` key has
/// (the same table: `ts` in [1e-4, 1] s, `mass` in [1e-3, 1e4] kg, each `inertia` in
/// [1e-7, 1e3] kg m^2, `thrust_max` in (0, 1e6] N, `k_s` in (0, 10] m, `arm` in (0, 100] m,
/// `rotor_height` in [0, 10] m, `gravity` in (0, 100] m/s^2), and the vehicle must hover below
/// `thrust_max`.
///
/// # Safety
/// `params` must be NULL (refused) or readable; `field` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_params_validate(
    params: *const NqParams,
    field: *mut *const c_char,
) -> NqStatus {
    run(|| {
        let raw = read_in(params)?;
        write_opt(field, core::ptr::null());
        raw.to_core()
            .and_then(|p| validate_params(&p))
            .map_err(|(s, f)| {
                write_opt(field, f.as_ptr());
                s
            })
    })
}

/// The default configuration of `kind` into `*out`: the core's defaults in every section,
/// with the kind's preset applied (`neural-smc-literal`: literal structure; `nominal-smc`:
/// rate-carry, zero weights, no learning; `neural-smc-vehicle`: the core's
/// `NeuralSmcConfig::vehicle()`, believing ideal actuators). The RHONN's initial weights
/// default to 0.5 each; `nq_sim_controller_setup` gives the seeded ones of a simulator run.
///
/// Statuses: `NULL_POINTER`, `UNKNOWN_KIND`.
///
/// # Safety
/// `out` must be NULL (refused) or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_config_default(
    kind: u32,
    out: *mut NqControllerConfig,
) -> NqStatus {
    run(|| write_out(out, kind_def(kind)?.defaults()))
}

/// The default configuration of `kind` brought to the airframe and period `params` into
/// `*out`: `nq_controller_config_default`'s, with what the core's `airframe` module derives
/// from the vehicle (as the simulator does wherever it builds a controller): for the neural
/// family the per-step gains, reaching laws, rate observer, tilt-rate feedback share (as
/// blends) and warm-up scaled to `params.ts` with the same time constants
/// (`k' = k^(ts / 0.02)`), the moment budget scaled to the largest
/// moment the rotors make (`arm thrust_max`, `sqrt 2` times that for `NQ_LAYOUT_X`) and the tilt
/// limit; for `se3` and `se3-tuned` (gains in natural frequencies already) the tilt limit.
/// Identical to the default for Table II at 20 ms. The actuator belief stays the default's:
/// set it for your motors.
///
/// Statuses: `NULL_POINTER`, `UNKNOWN_KIND`, `INVALID_PARAMS`.
///
/// # Safety
/// `params` must be NULL (refused) or readable; `out` NULL (refused) or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_config_for(
    kind: u32,
    params: *const NqParams,
    out: *mut NqControllerConfig,
) -> NqStatus {
    run(|| {
        let def = kind_def(kind)?;
        let p = read_in(params)?.to_core().map_err(|(s, _)| s)?;
        validate_params(&p).map_err(|(s, _)| s)?;
        write_out(out, def.defaults_for(&p))
    })
}

/// Check `params` and the section of `config` that `kind` reads: `OK`, `UNKNOWN_KIND`,
/// `INVALID_PARAMS` or `INVALID_CONFIG`, with `*field` (if `field` is not NULL) naming the
/// first bad field as a static C string (`config.neural_smc.k1[2]`), NULL when valid.
/// `nq_controller_init` runs the same checks.
///
/// # Safety
/// `params` and `config` must be NULL (refused) or readable; `field` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_config_validate(
    kind: u32,
    params: *const NqParams,
    config: *const NqControllerConfig,
    field: *mut *const c_char,
) -> NqStatus {
    run(|| {
        write_opt(field, core::ptr::null());
        let def = kind_def(kind)?;
        let raw = read_in(params)?;
        let c = read_in(config)?;
        raw.to_core()
            .and_then(|p| validate(def, &p, &c))
            .map_err(|(s, f)| {
                write_opt(field, f.as_ptr());
                s
            })
    })
}

/// The SE(3) gains `design` gives for `params` (pole placement, `Se3Gains::from_design`), to
/// inspect or to start explicit gains from.
///
/// Statuses: `NULL_POINTER`, `INVALID_PARAMS`, `INVALID_CONFIG`.
///
/// # Safety
/// `params`, `design` must be readable and `out` writable (NULL refused).
#[no_mangle]
pub unsafe extern "C" fn nq_se3_gains_from_design(
    params: *const NqParams,
    design: *const crate::config::NqSe3Design,
    out: *mut crate::config::NqSe3Gains,
) -> NqStatus {
    run(|| {
        let p = read_in(params)?.to_core().map_err(|(s, _)| s)?;
        let d = read_in(design)?;
        validate_params(&p).map_err(|(s, _)| s)?;
        let section = crate::config::NqSe3Config {
            design: d,
            gains: Se3Gains::from_params(&p).into(),
            explicit_gains: 0,
        };
        validate_se3(&section).map_err(|(s, _)| s)?;
        write_out(out, Se3Gains::from_design(&p, &d.into()).into())
    })
}

/// Build a controller of `kind` for a vehicle with nominal parameters `params` (its `ts` is the
/// control period) and configuration `config` (the section of `kind`'s family is read), in the
/// caller's memory `mem` of `len` bytes (at least `nq_controller_size()`, aligned to
/// `nq_controller_align()`). From then on `mem` is the context (`(NqController *)mem`); it holds
/// no pointer to `params` or `config`. No heap; the memory may be static.
///
/// Statuses: `NULL_POINTER` (for `mem`), `BUFFER_TOO_SMALL`, `MISALIGNED`: the memory is
/// untouched. `UNKNOWN_KIND`, `NULL_POINTER` (for `params` or `config`), `INVALID_PARAMS`,
/// `INVALID_CONFIG`: the memory no longer holds a context (stepping it returns
/// `NOT_INITIALISED`; `nq_controller_config_validate` names the bad field).
///
/// # Safety
/// `mem` must be NULL or `len` writable bytes not used by anything else while the context
/// lives; `params` and `config` NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_init(
    mem: *mut c_void,
    len: usize,
    kind: u32,
    params: *const NqParams,
    config: *const NqControllerConfig,
) -> NqStatus {
    run(|| {
        let slot = check_memory::<ControllerContext>(mem, len)?;
        // Invalid from here until the magic is written last: a context is never seen half
        // built. Written field by field in place rather than as one value, and the
        // configuration read straight into its field and validated there: a whole
        // `ControllerContext` (about 4 kB) or a configuration on the stack, then copied, is
        // what init's stack would otherwise add (a flight controller's task may have 8 kB).
        invalidate(slot);
        let def = kind_def(kind)?;
        let p = read_in(params)?.to_core().map_err(|(s, _)| s)?;
        if config.is_null() {
            return Err(NqStatus::NullPointer);
        }
        let c = core::ptr::addr_of_mut!((*slot).config);
        core::ptr::copy_nonoverlapping(
            config.cast::<u8>(),
            c.cast::<u8>(),
            size_of::<NqControllerConfig>(),
        );
        let c = &*c;
        validate(def, &p, c).map_err(|(s, _)| s)?;
        core::ptr::addr_of_mut!((*slot).def).write(def);
        core::ptr::addr_of_mut!((*slot).params).write(p);
        core::ptr::addr_of_mut!((*slot).ctrl).write((def.build)(p, c));
        core::ptr::addr_of_mut!((*slot).magic).write(ControllerContext::MAGIC);
        Ok(())
    })
}

/// Start the controller again as `nq_controller_init` left it (same kind, parameters and
/// configuration, so the same initial weights).
///
/// Statuses: `NULL_POINTER`, `MISALIGNED`, `NOT_INITIALISED`.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_controller_init`.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_reset(ctx: *mut NqController) -> NqStatus {
    run(|| {
        let c = context::<ControllerContext>(ctx.cast())?;
        c.ctrl = (c.def.build)(c.params, &c.config);
        Ok(())
    })
}

/// One control step: from the measured `state` at t_k, the reference `window` (k, k+1, k+2)
/// and `applied`, the command for `[t_k, t_k + ts)` into `*out`. `applied` means one thing
/// for every kind: the command sent over the previous period, i.e. the previous step's
/// `out->thrusts` (already within `[0, params.thrust_max]`; the hover thrust `m g / 4` each
/// before the first step), never a measured motor thrust. The learning kinds train on it and
/// `neural-smc-vehicle` models the rotor lag and delay from it; `se3` and `se3-tuned` do not
/// read it. The simulator passes the same (`NqObservation.applied`).
///
/// Statuses: `NULL_POINTER`, `MISALIGNED`, `NOT_INITIALISED`, `NON_FINITE_STATE`,
/// `NON_FINITE_REFERENCE`, `NON_FINITE_INPUT` (`applied`), `SINGULAR_ATTITUDE`
/// (|cos theta| < 1e-3). A refused step leaves the controller and `*out` unchanged.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_controller_init`; the other pointers NULL
/// (refused) or valid for their struct.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_step(
    ctx: *mut NqController,
    state: *const NqState,
    window: *const NqRefWindow,
    applied: *const NqThrusts,
    out: *mut NqCommand,
) -> NqStatus {
    // SAFETY: the caller's contract.
    run(|| unsafe { step_with(ctx, None, state, window, applied, out) })
}

/// The body of `nq_controller_step` (`m` None) and `nq_controller_step_measured`: the same
/// checks, then the trait's `step` or `step_measured`.
///
/// # Safety
/// As `nq_controller_step`.
unsafe fn step_with(
    ctx: *mut NqController,
    m: Option<&Measurements>,
    state: *const NqState,
    window: *const NqRefWindow,
    applied: *const NqThrusts,
    out: *mut NqCommand,
) -> Result<(), NqStatus> {
    let c = context::<ControllerContext>(ctx.cast())?;
    // The inputs are converted by functions of their own, so the C structs (twice the size
    // of the core's in single precision) are off the stack while the controller steps.
    let mut x = MaybeUninit::<State>::uninit();
    read_state(state, x.as_mut_ptr())?;
    // SAFETY: `read_state` returned Ok, so it wrote `x`.
    let x = x.assume_init_ref();
    let mut r = MaybeUninit::<RefWindow>::uninit();
    read_window(window, r.as_mut_ptr())?;
    // SAFETY: `read_window` returned Ok, so it wrote every point of `r`.
    let r = r.assume_init_ref();
    let a = read_thrusts(applied)?;
    if out.is_null() {
        return Err(NqStatus::NullPointer);
    }
    if !crate::nq_core::math::all_finite(&a.0) {
        return Err(NqStatus::NonFiniteInput);
    }
    let ctrl = c.ctrl.get_mut();
    let cmd = match m {
        Some(m) => ctrl.step_measured(m, x, r, &a),
        None => ctrl.step(x, r, &a),
    }
    .map_err(refusal)?;
    write_command(out, &c.params, &cmd)
}

/// `*state` in the core's types into `*x` (NULL refused; `*x` written when Ok).
///
/// # Safety
/// As [`read_in`]; `x` valid for writes.
#[inline(never)]
unsafe fn read_state(state: *const NqState, x: *mut State) -> Result<(), NqStatus> {
    x.write(read_in(state)?.into());
    Ok(())
}

/// `*window` in the core's types into `*r`, one point at a time (NULL refused; every point
/// of `*r` written when Ok).
///
/// # Safety
/// As [`read_in`]; `r` valid for writes.
#[inline(never)]
unsafe fn read_window(window: *const NqRefWindow, r: *mut RefWindow) -> Result<(), NqStatus> {
    if window.is_null() {
        return Err(NqStatus::NullPointer);
    }
    let from = core::ptr::addr_of!((*window).points).cast::<NqRefPoint>();
    let to = core::ptr::addr_of_mut!((*r).points).cast::<RefPoint>();
    for i in 0..WINDOW_POINTS {
        to.add(i).write(from.add(i).read_unaligned().into());
    }
    Ok(())
}

/// The points of a reference window, the same in the C struct and the core's.
const WINDOW_POINTS: usize = size_of::<NqRefWindow>() / size_of::<NqRefPoint>();
const _: () = assert!(size_of::<RefWindow>() == WINDOW_POINTS * size_of::<RefPoint>());

/// `*applied` in the core's types (NULL refused).
///
/// # Safety
/// As [`read_in`].
#[inline(never)]
unsafe fn read_thrusts(applied: *const NqThrusts) -> Result<Thrusts, NqStatus> {
    Ok(read_in(applied)?.into())
}

/// `cmd` into the caller's `*out` (not NULL: checked before the step).
///
/// # Safety
/// As [`write_out`].
#[inline(never)]
unsafe fn write_command(
    out: *mut NqCommand,
    params: &Params,
    cmd: &Command,
) -> Result<(), NqStatus> {
    write_out(out, NqCommand::new(params, cmd))
}

/// [`nq_controller_step`] with what the flight computer measured over the period (`m`, see
/// [`NqMeasurements`]): the IMU samples, the latest position fix and the on-board estimator's
/// IMU bias. `neural-smc-vehicle` (with its IMU options) feeds back the measured
/// specific force and angular acceleration; the other kinds ignore `m` and return exactly what
/// `nq_controller_step` returns. `m` may be NULL: no measurements, the same as
/// `nq_controller_step`.
///
/// The measurements are copied onto the stack for the call (the newest `NQ_MAX_IMU_SAMPLES`
/// samples, about 3.7 kB), which a flight task's stack must allow for.
///
/// Statuses: those of `nq_controller_step`, and for `m`: `NULL_POINTER` (`imu` NULL with
/// samples), `MISALIGNED`, `NON_FINITE_INPUT`, `INVALID_INPUT` (a flag other than 0 or 1,
/// samples out of time order, a negative fix age, an attitude that is not a unit quaternion).
///
/// # Safety
/// As `nq_controller_step`; `m` NULL or valid, its `imu` NULL or valid for `imu_len` samples.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_step_measured(
    ctx: *mut NqController,
    m: *const NqMeasurements,
    state: *const NqState,
    window: *const NqRefWindow,
    applied: *const NqThrusts,
    out: *mut NqCommand,
) -> NqStatus {
    run(|| {
        let meas = if m.is_null() {
            Measurements::EMPTY
        } else {
            // SAFETY: the caller's contract for `m` and its samples.
            unsafe { measurements::to_core(&read_in(m)?)? }
        };
        // SAFETY: the caller's contract.
        unsafe { step_with(ctx, Some(&meas), state, window, applied, out) }
    })
}

/// The controller's one-step prediction of the state at the next step (made by the last
/// `nq_controller_step`) into `*out`; what the simulator scores as the identification error.
///
/// Statuses: `NULL_POINTER`, `MISALIGNED`, `NOT_INITIALISED`, `NO_PREDICTION` (no identifier,
/// or no step yet).
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_controller_init`; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_predicted_next(
    ctx: *mut NqController,
    out: *mut NqState,
) -> NqStatus {
    run(|| {
        let c = context::<ControllerContext>(ctx.cast())?;
        let next = c
            .ctrl
            .get()
            .predicted_next()
            .ok_or(NqStatus::NoPrediction)?;
        write_out(out, next.into())
    })
}

/// The kind of the controller in `ctx` into `*kind`.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_controller_init`; `kind` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_kind(ctx: *mut NqController, kind: *mut u32) -> NqStatus {
    run(|| {
        let c = context::<ControllerContext>(ctx.cast())?;
        write_out(kind, c.def.kind as u32)
    })
}

/// The parameters and configuration the controller in `ctx` was built from (either output may
/// be NULL).
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_controller_init`; outputs NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_settings(
    ctx: *mut NqController,
    params: *mut NqParams,
    config: *mut NqControllerConfig,
) -> NqStatus {
    run(|| {
        let c = context::<ControllerContext>(ctx.cast())?;
        write_opt(params, c.params.into());
        write_opt(config, c.config);
        Ok(())
    })
}

/// Number of telemetry signals of the controller in `ctx` (0 for an invalid context). The
/// same for every step; set by the configuration, not the kind alone (a neural controller
/// with any option beyond the paper on reports the core's extended table, 49 signals instead
/// of 38).
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_controller_init`.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_signal_count(ctx: *mut NqController) -> u32 {
    guard(0, || match context::<ControllerContext>(ctx.cast()) {
        Ok(c) => telemetry::of(&c.ctrl).len() as u32,
        Err(_) => 0,
    })
}

/// The description of telemetry signal `index` (name, unit, group as static C strings) into
/// `*out`.
///
/// Statuses: `NULL_POINTER`, `MISALIGNED`, `NOT_INITIALISED`, `OUT_OF_RANGE`.
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_controller_init`; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_signal(
    ctx: *mut NqController,
    index: u32,
    out: *mut NqSignal,
) -> NqStatus {
    run(|| {
        let c = context::<ControllerContext>(ctx.cast())?;
        let d = telemetry::of(&c.ctrl)
            .describe(index as usize)
            .ok_or(NqStatus::OutOfRange)?;
        write_out(out, d)
    })
}

/// The current telemetry values (after the last step), in signal order, into `values[0..n)`,
/// `n = nq_controller_signal_count(ctx)`; `len` is the array's length. Non-finite internal
/// values are reported as 0 (NaN) or +-DBL_MAX (infinities), as the core's telemetry does.
///
/// Statuses: `NULL_POINTER`, `MISALIGNED`, `NOT_INITIALISED`, `BUFFER_TOO_SMALL`
/// (`len < n`: nothing written).
///
/// # Safety
/// `ctx` must be NULL or memory given to `nq_controller_init`; `values` NULL or `len` writable
/// doubles.
#[no_mangle]
pub unsafe extern "C" fn nq_controller_telemetry(
    ctx: *mut NqController,
    values: *mut f64,
    len: usize,
) -> NqStatus {
    run(|| {
        let c = context::<ControllerContext>(ctx.cast())?;
        if values.is_null() {
            return Err(NqStatus::NullPointer);
        }
        let n = telemetry::of(&c.ctrl).len();
        if len < n {
            return Err(NqStatus::BufferTooSmall);
        }
        // The core writes into a slice: fill a local buffer, then copy out (the caller's
        // array need not be aligned).
        let mut buf = [0.0 as Real; crate::MAX_SIGNALS];
        let n = n.min(buf.len());
        c.ctrl.get().telemetry(&mut buf[..n]);
        for (i, v) in buf[..n].iter().enumerate() {
            values.add(i).write_unaligned(double(*v));
        }
        Ok(())
    })
}
