//! The status codes every entry point returns, their messages, and the guard that keeps a panic
//! from unwinding into C.
//!
//! Every input is checked before it reaches the core (null pointers, buffer lengths and
//! alignment, non-finite numbers, unknown kinds, configuration ranges), and the core itself
//! reports the singular attitude through [`neuroquad_core::ControlError`]; the core does not
//! panic on finite input. A panic is therefore a bug. In `std` builds (feature `sim`) every entry
//! point still runs inside `catch_unwind` and reports [`NqStatus::Panic`]; in `no_std` builds a
//! panic reaches the staticlib's panic handler (see the crate documentation), never C.

use core::ffi::c_char;

/// What an entry point did. `NQ_STATUS_OK` (0) is success; every other value is a refusal,
/// and a refused call changes nothing (except `nq_*_init`, which invalidates the memory it
/// was given once the memory itself passed its checks).
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NqStatus {
    /// Success.
    Ok = 0,
    /// A required pointer argument is NULL.
    NullPointer = 1,
    /// A caller-provided buffer (context memory, telemetry array, text buffer) is shorter than
    /// required.
    BufferTooSmall = 2,
    /// Context memory is not aligned to `nq_controller_align()` / `nq_estimator_align()`.
    Misaligned = 3,
    /// The `kind` argument is not a known controller kind.
    UnknownKind = 4,
    /// The context pointer does not point to a context initialised by the matching `*_init`
    /// (or its last `*_init` failed).
    NotInitialised = 5,
    /// A vehicle parameter is invalid (the `field` out-argument of `nq_params_validate` names it).
    InvalidParams = 6,
    /// A configuration value is invalid (the `field` out-argument of the `*_validate`
    /// functions names it).
    InvalidConfig = 7,
    /// A component of the measured state is NaN or infinite.
    NonFiniteState = 8,
    /// A number of the reference window is NaN or infinite.
    NonFiniteReference = 9,
    /// Another numeric input (applied thrusts, an IMU sample, a measurement) is NaN or infinite.
    NonFiniteInput = 10,
    /// Pitch is at the Euler singularity (|cos theta| < 1e-3): the controller refuses.
    SingularAttitude = 11,
    /// A numeric input is out of its range (a standard deviation <= 0, a negative latency, a
    /// quaternion of norm < 0.5).
    InvalidInput = 12,
    /// An index is out of range (signal index).
    OutOfRange = 13,
    /// The controller has no one-step prediction (no identifier, or no step yet).
    NoPrediction = 14,
    /// An IMU interval `dt` is not in `(0, max_imu_dt]`.
    BadInterval = 15,
    /// A measurement is older than the estimator's history covers (`nq_estimator_max_latency`).
    TooOld = 16,
    /// A measurement of the same kind is already fused at that IMU instant.
    SlotTaken = 17,
    /// The innovation failed the chi-square gate (`innovation_gate`); the report still holds
    /// the NIS.
    Gated = 18,
    /// A computation did not give a finite, positive-definite result; the state is unchanged.
    Numerical = 19,
    /// The estimator history length is not one of the supported lengths.
    UnsupportedHistory = 20,
    /// The scenario could not be loaded or is invalid (the error text names the key).
    Scenario = 21,
    /// The episode has ended (completed or failed): reset it to fly again.
    Ended = 22,
    /// A text argument is not valid UTF-8.
    InvalidString = 23,
    /// The horizon filter's queue of fixes waiting for the horizon is full.
    QueueFull = 24,
    /// A panic was caught at the boundary (a bug: please report it). `std` builds only.
    Panic = 100,
}

impl NqStatus {
    /// The message of [`nq_status_str`], as a C string.
    pub const fn message(self) -> &'static core::ffi::CStr {
        match self {
            NqStatus::Ok => c"ok",
            NqStatus::NullPointer => c"a required pointer argument is NULL",
            NqStatus::BufferTooSmall => c"a caller-provided buffer is too small",
            NqStatus::Misaligned => c"context memory is misaligned",
            NqStatus::UnknownKind => c"unknown controller kind",
            NqStatus::NotInitialised => c"the context is not initialised",
            NqStatus::InvalidParams => c"invalid vehicle parameter",
            NqStatus::InvalidConfig => c"invalid configuration value",
            NqStatus::NonFiniteState => c"the measured state has a non-finite component",
            NqStatus::NonFiniteReference => c"the reference window has a non-finite number",
            NqStatus::NonFiniteInput => c"a numeric input is not finite",
            NqStatus::SingularAttitude => c"pitch is at the Euler singularity (+-90 deg)",
            NqStatus::InvalidInput => c"a numeric input is out of range",
            NqStatus::OutOfRange => c"index out of range",
            NqStatus::NoPrediction => c"the controller has no one-step prediction",
            NqStatus::BadInterval => c"the IMU interval is not in (0, max_imu_dt]",
            NqStatus::TooOld => c"the measurement is older than the estimator history covers",
            NqStatus::SlotTaken => c"a measurement of that kind is already fused at that instant",
            NqStatus::Gated => c"the innovation failed the chi-square gate",
            NqStatus::Numerical => c"numerical failure; state unchanged",
            NqStatus::UnsupportedHistory => c"unsupported estimator history length",
            NqStatus::Scenario => c"the scenario could not be loaded or is invalid",
            NqStatus::Ended => c"the episode has ended; reset it to fly again",
            NqStatus::InvalidString => c"a text argument is not valid UTF-8",
            NqStatus::QueueFull => c"the queue of fixes waiting for the filter's horizon is full",
            NqStatus::Panic => c"internal error: a panic was caught at the C boundary",
        }
    }
}

/// Every status (for `nq_status_str` and the tests).
///
/// cbindgen:ignore
pub const ALL_STATUSES: [NqStatus; 26] = [
    NqStatus::Ok,
    NqStatus::NullPointer,
    NqStatus::BufferTooSmall,
    NqStatus::Misaligned,
    NqStatus::UnknownKind,
    NqStatus::NotInitialised,
    NqStatus::InvalidParams,
    NqStatus::InvalidConfig,
    NqStatus::NonFiniteState,
    NqStatus::NonFiniteReference,
    NqStatus::NonFiniteInput,
    NqStatus::SingularAttitude,
    NqStatus::InvalidInput,
    NqStatus::OutOfRange,
    NqStatus::NoPrediction,
    NqStatus::BadInterval,
    NqStatus::TooOld,
    NqStatus::SlotTaken,
    NqStatus::Gated,
    NqStatus::Numerical,
    NqStatus::UnsupportedHistory,
    NqStatus::Scenario,
    NqStatus::Ended,
    NqStatus::InvalidString,
    NqStatus::QueueFull,
    NqStatus::Panic,
];

/// Run an entry point's body. In `std` builds (feature `sim`) a panic is caught and becomes
/// `on_panic`; in `no_std` builds the body runs as is (a panic goes to the panic handler).
#[inline(always)]
pub(crate) fn guard<T>(on_panic: T, body: impl FnOnce() -> T) -> T {
    #[cfg(feature = "sim")]
    {
        std::panic::catch_unwind(core::panic::AssertUnwindSafe(body)).unwrap_or(on_panic)
    }
    #[cfg(not(feature = "sim"))]
    {
        let _ = on_panic;
        body()
    }
}

/// [`guard`] for the common shape: a body that returns `Ok(())` or the refusal.
#[inline(always)]
pub(crate) fn run(body: impl FnOnce() -> Result<(), NqStatus>) -> NqStatus {
    guard(NqStatus::Panic, || match body() {
        Ok(()) => NqStatus::Ok,
        Err(s) => s,
    })
}

/// A static, NUL-terminated English message for `status` (never NULL; unknown values give
/// "unknown status").
#[no_mangle]
pub extern "C" fn nq_status_str(status: i32) -> *const c_char {
    ALL_STATUSES
        .iter()
        .find(|s| **s as i32 == status)
        .map_or(c"unknown status", |s| s.message())
        .as_ptr()
}
