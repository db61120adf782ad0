//! `nq_sim_*` (feature `sim`, std): the simulator from C, a thin layer over
//! `neuroquad_sim::source::load` (built-in name, file or TOML text, plus `KEY=VALUE`
//! overrides), `neuroquad_sim::Simulation` and its steppable `Episode`. Nothing here simulates:
//! it converts and calls, so it follows the simulator's changes.
//!
//! ```c
//! NqSim *sim; char err[256];
//! nq_sim_new(NQ_SCENARIO_SOURCE_AUTO, "rossler", NULL, 0, &sim, err, sizeof err);
//! uint64_t seed; nq_sim_seed(sim, &seed);
//! NqParams p; NqControllerConfig c;
//! nq_sim_controller_setup(sim, NQ_CONTROLLER_KIND_NEURAL_SMC, seed, &p, &c);
//! nq_controller_init(mem, len, NQ_CONTROLLER_KIND_NEURAL_SMC, &p, &c);
//! NqObservation o; NqCommand cmd; NqTransition tr;
//! while (nq_sim_observe(sim, &o) == NQ_STATUS_OK && o.status == NQ_SIM_STATUS_RUNNING) {
//!     nq_controller_step(ctx, &o.state, &o.reference, &o.applied, &cmd);
//!     nq_sim_step(sim, &cmd.thrusts, &tr);
//! }
//! nq_sim_free(sim);
//! ```
//!
//! A handle is not thread-safe (one thread at a time); distinct handles are independent.

use crate::config::{NqControllerConfig, NQ_MAX_DELAY_STEPS, NQ_NEURAL_SMC_MAX_DELAY_STEPS};
use crate::kind::{self, KindDef};
use crate::measurements::{self, NqImuMeasurement, NqMeasurements};
use crate::mem::{copy_text, read_in, write_opt, write_out};
use crate::status::{guard, run, NqStatus};
use crate::types::{all_finite, NqCommand, NqParams, NqRefPoint, NqRefWindow, NqState, NqThrusts};
use core::ffi::{c_char, CStr};
use neuroquad_sim::controllers::ControllerSpec;
use neuroquad_sim::runner::{Episode, Status, Transition};
use neuroquad_sim::sensors::Readings;
use neuroquad_sim::source::{load, ScenarioSource};
use neuroquad_sim::Simulation;
use std::sync::Arc;

/// How `nq_sim_new` reads its `scenario` argument.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NqScenarioSource {
    /// As the command line does: an existing path is a file, anything else a built-in name.
    Auto = 0,
    /// A built-in scenario's name (`rossler`, `circle_wind`).
    Builtin = 1,
    /// A TOML file's path.
    File = 2,
    /// TOML text.
    Toml = 3,
}

/// Where an episode is.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NqSimStatus {
    /// More steps to fly.
    Running = 0,
    /// Every step of the scenario was flown.
    Completed = 1,
    /// The run was stopped (plant out of its domain, vehicle lost, or aborted);
    /// `nq_sim_error` says why.
    Failed = 2,
}

impl From<Status> for NqSimStatus {
    fn from(s: Status) -> Self {
        match s {
            Status::Running => NqSimStatus::Running,
            Status::Completed => NqSimStatus::Completed,
            Status::Failed => NqSimStatus::Failed,
        }
    }
}

/// A simulator handle: a loaded scenario and its current episode (opaque; `nq_sim_free` it).
pub struct NqSim {
    ep: Episode<Arc<Simulation>>,
}

/// What a controller sees at the start of control period k.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqObservation {
    /// Step index k.
    pub k: u64,
    /// Time k Ts, s.
    pub t: f64,
    /// The state the controller receives: the scenario's estimator output (`[estimator]
    /// kind`: the truth, the truth plus white noise, or the on-board EKF's estimate from the
    /// simulated IMU and mocap/GNSS; `nq_sim_readings` gives their raw measurements).
    pub state: NqState,
    /// The reference window k, k+1, k+2.
    pub reference: NqRefWindow,
    /// The command the flight software sent last period (the previous step's `sent`; the
    /// hover thrust of the trimmed start at k = 0). Not the delivered thrust, which a vehicle
    /// cannot measure: the two differ with rotor lag, delay or faults.
    pub applied: NqThrusts,
    /// An `NqSimStatus` value: stepping is only possible while it is `RUNNING`.
    pub status: u32,
}

/// What happened during one control step (step k, from t to t + Ts).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqTransition {
    /// The step just flown.
    pub k: u64,
    /// Its start time k Ts, s.
    pub t: f64,
    /// The true rigid-body state at t (before the step, no sensor noise): the row k of
    /// `timeseries.csv`.
    pub state: NqState,
    /// The reference at k.
    pub reference: NqRefPoint,
    /// The thrusts asked for (`ctrl_T1..4` of `timeseries.csv`), N.
    pub requested: NqThrusts,
    /// What the flight software sent: the request clamped to the thrust limit the controllers
    /// believe (`[controller.model]`); the next observation's `applied`, N.
    pub sent: NqThrusts,
    /// The command the motors received over the period: `sent` after the transport delay and
    /// the true thrust limits (`cmd_T1..4`), N.
    pub command: NqThrusts,
    /// The thrusts the rotors delivered at t, the actuator state (`T1..T4`; equal to `command`
    /// without rotor lag or faults), N.
    pub delivered: NqThrusts,
    /// True mass during the step, kg.
    pub mass: f64,
    /// Inertial wind at t, m/s.
    pub wind_inertial: [f64; 3],
    /// 1 when the request was cut (by the caller's allocation or the limits).
    pub saturated: u8,
    /// An `NqSimStatus` value: where the episode is after the step.
    pub status: u32,
}

impl From<&Transition> for NqTransition {
    fn from(t: &Transition) -> Self {
        NqTransition {
            k: t.k as u64,
            t: t.t,
            state: t.state.body.into(),
            reference: t.reference.into(),
            requested: t.requested.into(),
            sent: t.sent.into(),
            command: t.command.into(),
            delivered: t.delivered.into(),
            mass: t.mass,
            wind_inertial: t.wind_inertial.into(),
            saturated: t.saturated as u8,
            status: NqSimStatus::from(t.status) as u32,
        }
    }
}

/// An IMU sample as the flight software receives it (the simulator's `ImuReading`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqImuReading {
    /// Its instant, s.
    pub t: f64,
    /// Angular rate, body axes, rad/s.
    pub gyro: [f64; 3],
    /// Specific force, body axes, m/s^2 (level at rest: `[0, 0, +g]`).
    pub accel: [f64; 3],
}

/// A position frame (mocap or GNSS) as delivered to the flight software (the simulator's
/// `Fix`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqFix {
    /// The instant it describes, s.
    pub t_valid: f64,
    /// When the flight software got it, s (`t_valid` plus the latency, rounded up to the next
    /// IMU instant).
    pub t_arrived: f64,
    /// Measured inertial position, m (z up).
    pub position: [f64; 3],
    /// Measured attitude (mocap), body to inertial unit quaternion `[w, x, y, z]` (the order
    /// of `NqAttitudeMeasurement`); zero when `has_attitude` is 0.
    pub attitude: [f64; 4],
    /// 1 when the frame carries an attitude (`[sensors.attitude] source = "mocap"`).
    pub has_attitude: u8,
}

/// The raw measurements the flight software holds at a control instant t_k (the simulator's
/// `Readings`): what the on-board estimator was fed, for a harness that wants the sensors
/// rather than the estimate. A part the scenario does not simulate is zero with its flag 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqReadings {
    /// The latest IMU sample (the one at t_k when the IMU runs), valid when `has_imu` is 1.
    pub imu: NqImuReading,
    /// The latest position frame delivered by t_k, valid when `has_fix` is 1.
    pub fix: NqFix,
    /// Frames delivered during the period that ended at t_k (with a position sensor).
    pub arrivals: u32,
    /// 1 when `imu` holds a sample.
    pub has_imu: u8,
    /// 1 when `fix` holds a frame (one has arrived since the start).
    pub has_fix: u8,
    /// 1 when the scenario simulates a position sensor (`[sensors.position]`).
    pub has_position_sensor: u8,
}

impl From<&Readings> for NqReadings {
    fn from(r: &Readings) -> Self {
        let imu = r.imu.map(|i| NqImuReading {
            t: i.t,
            gyro: i.gyro.into(),
            accel: i.accel.into(),
        });
        let fix = r.fix.map(|f| NqFix {
            t_valid: f.t_valid,
            t_arrived: f.t_arrived,
            position: f.position.into(),
            attitude: f.attitude.map_or([0.0; 4], |q| [q.w, q.i, q.j, q.k]),
            has_attitude: f.attitude.is_some() as u8,
        });
        NqReadings {
            imu: imu.unwrap_or_default(),
            fix: fix.unwrap_or_default(),
            arrivals: r.arrivals.unwrap_or(0),
            has_imu: imu.is_some() as u8,
            has_fix: fix.is_some() as u8,
            has_position_sensor: r.arrivals.is_some() as u8,
        }
    }
}

/// A C string argument as `&str`.
unsafe fn text<'a>(p: *const c_char) -> Result<&'a str, NqStatus> {
    if p.is_null() {
        return Err(NqStatus::NullPointer);
    }
    CStr::from_ptr(p)
        .to_str()
        .map_err(|_| NqStatus::InvalidString)
}

unsafe fn handle<'a>(sim: *mut NqSim) -> Result<&'a mut NqSim, NqStatus> {
    if sim.is_null() {
        return Err(NqStatus::NullPointer);
    }
    Ok(&mut *sim)
}

/// Load a scenario (read as `source` says), apply `n_settings` `KEY=VALUE` overrides (dotted
/// paths, as `neuroquad run --set`), validate it and start an episode with the scenario's
/// seed; the handle goes to `*out`. On failure `*out` is NULL and, if `err` is not NULL, the
/// message (naming the bad key) is written there, NUL-terminated and truncated to `err_len`.
///
/// Statuses: `NULL_POINTER`, `INVALID_STRING`, `INVALID_INPUT` (unknown `source`), `SCENARIO`.
///
/// # Safety
/// `scenario` must be a NUL-terminated string; `settings` NULL (with `n_settings` 0) or
/// `n_settings` NUL-terminated strings; `out` writable; `err` NULL or `err_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_new(
    source: u32,
    scenario: *const c_char,
    settings: *const *const c_char,
    n_settings: usize,
    out: *mut *mut NqSim,
    err: *mut c_char,
    err_len: usize,
) -> NqStatus {
    run(|| {
        if out.is_null() {
            return Err(NqStatus::NullPointer);
        }
        out.write(core::ptr::null_mut());
        let fail = |status: NqStatus, msg: &str| {
            if !err.is_null() {
                let _ = copy_text(msg.as_bytes(), err, err_len);
            }
            status
        };
        let arg = text(scenario)?;
        let src = match source {
            s if s == NqScenarioSource::Auto as u32 => ScenarioSource::from_arg(arg),
            s if s == NqScenarioSource::Builtin as u32 => ScenarioSource::Builtin(arg.into()),
            s if s == NqScenarioSource::File as u32 => ScenarioSource::File(arg.into()),
            s if s == NqScenarioSource::Toml as u32 => ScenarioSource::Text(arg.into()),
            _ => return Err(fail(NqStatus::InvalidInput, "unknown scenario source")),
        };
        let mut set = Vec::with_capacity(n_settings);
        if n_settings > 0 {
            if settings.is_null() {
                return Err(NqStatus::NullPointer);
            }
            for i in 0..n_settings {
                set.push(text(*settings.add(i))?.to_string());
            }
        }
        let sc = load(&src, &set).map_err(|e| fail(NqStatus::Scenario, &e.to_string()))?;
        let sim = Simulation::new(sc).map_err(|e| fail(NqStatus::Scenario, &e.to_string()))?;
        let seed = sim.scenario().seed;
        let ep = Episode::new(Arc::new(sim), seed);
        out.write(Box::into_raw(Box::new(NqSim { ep })));
        Ok(())
    })
}

/// Release a handle (NULL is ignored).
///
/// # Safety
/// `sim` must be NULL or a handle from `nq_sim_new`, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_free(sim: *mut NqSim) {
    guard((), || {
        if !sim.is_null() {
            drop(Box::from_raw(sim));
        }
    })
}

/// Start the episode again from t = 0 with `seed` (wind and sensor noise). A controller keeps
/// its own state: reset or re-initialise it too (`nq_sim_controller_setup` with the same seed
/// gives its initial weights).
///
/// # Safety
/// `sim` must be NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_reset(sim: *mut NqSim, seed: u64) -> NqStatus {
    run(|| {
        handle(sim)?.ep.reset(seed);
        Ok(())
    })
}

/// The scenario's seed (what `neuroquad run` flies) into `*out`.
///
/// # Safety
/// `sim` must be NULL or a live handle; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_seed(sim: *mut NqSim, out: *mut u64) -> NqStatus {
    run(|| write_out(out, handle(sim)?.ep.simulation().scenario().seed))
}

/// The number of control steps of the scenario into `*out`.
///
/// # Safety
/// `sim` must be NULL or a live handle; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_steps(sim: *mut NqSim, out: *mut u64) -> NqStatus {
    run(|| write_out(out, handle(sim)?.ep.simulation().steps() as u64))
}

/// The kind of the controller the scenario names (`[controller] name`, default
/// `neural-smc-vehicle`) into `*kind`.
///
/// Statuses: `NULL_POINTER`, `UNKNOWN_KIND` (a simulator controller without an ABI kind).
///
/// # Safety
/// `sim` must be NULL or a live handle; `kind` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_controller_kind(sim: *mut NqSim, kind: *mut u32) -> NqStatus {
    run(|| {
        let name = handle(sim)?
            .ep
            .simulation()
            .controller_name(None)
            .to_string();
        write_out(kind, kind_named(&name)?.kind as u32)
    })
}

fn kind_named(name: &str) -> Result<&'static KindDef, NqStatus> {
    kind::KINDS
        .iter()
        .find(|d| d.name_str() == name)
        .ok_or(NqStatus::UnknownKind)
}

/// The ABI configuration of a controller the simulator resolved (`spec`, from a scenario's
/// `[controller]` tables and a seed), with the preset of its kind: what
/// `nq_sim_controller_setup` returns and what `nq_controller_init` turns back into the same
/// controller. `None` when the simulator's controller has no kind here.
pub fn config_of(spec: &ControllerSpec) -> Option<(&'static KindDef, NqControllerConfig)> {
    let def = kind_named(spec.name()).ok()?;
    let mut c = def.defaults();
    // Exhaustive: a new simulator controller family fails to compile here.
    match *spec {
        ControllerSpec::NeuralSmc { config, .. } => {
            c.neural_smc = config.into();
            // The simulator's `[controller.model]` limit is the core's; were it longer, the
            // core would fly NQ_NEURAL_SMC_MAX_DELAY_STEPS periods, which the ABI accepts.
            c.neural_smc.actuator.delay_steps = c
                .neural_smc
                .actuator
                .delay_steps
                .min(NQ_NEURAL_SMC_MAX_DELAY_STEPS);
        }
        ControllerSpec::Se3 { design } => {
            c.se3.design = design.into();
            c.se3.explicit_gains = 0;
        }
        ControllerSpec::Se3Tuned { design, belief } => {
            c.se3_tuned.design = design.into();
            c.se3_tuned.belief = belief.into();
            // `[controller.model]` allows longer delays than the predictor covers; the core
            // treats a longer believed delay as NQ_MAX_DELAY_STEPS periods (what the run
            // flies), which is what the ABI accepts.
            c.se3_tuned.belief.delay_steps = belief.delay_steps.min(NQ_MAX_DELAY_STEPS);
        }
        // `indi` has no kind in the ABI yet (`kind_named` above returns `None` for it).
        ControllerSpec::Indi { .. } => return None,
    }
    Some((def, c))
}

/// The parameters and configuration the simulator gives controller `kind` in this scenario:
/// the parameters its `[controller.model]` believes (not the true vehicle's), its
/// `[controller]` tables, what it believes about the actuators (the model's rotor time
/// constant and delay: `se3_tuned.belief`, `neural_smc.actuator`), and the initial RHONN
/// weights drawn from `seed` with
/// ChaCha8 as a Rust run does. `nq_controller_init` with them and the same seed's episode
/// reproduces the Rust run bit for bit. Either output may be NULL.
///
/// Statuses: `NULL_POINTER`, `UNKNOWN_KIND`, `SCENARIO`.
///
/// # Safety
/// `sim` must be NULL or a live handle; outputs NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_controller_setup(
    sim: *mut NqSim,
    kind: u32,
    seed: u64,
    params: *mut NqParams,
    config: *mut NqControllerConfig,
) -> NqStatus {
    run(|| {
        let s = handle(sim)?.ep.simulation();
        let def = kind::lookup(kind).ok_or(NqStatus::UnknownKind)?;
        let spec = s
            .controller_spec_seeded(Some(def.name_str()), seed)
            .map_err(|_| NqStatus::Scenario)?;
        let (_, c) = config_of(&spec).ok_or(NqStatus::UnknownKind)?;
        write_opt(params, NqParams::from(s.controller_model().params));
        write_opt(config, c);
        Ok(())
    })
}

/// What a controller sees at the start of the next period into `*out` (after the episode
/// ended: the final state with the reference held, and `status` not `RUNNING`).
///
/// # Safety
/// `sim` must be NULL or a live handle; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_observe(sim: *mut NqSim, out: *mut NqObservation) -> NqStatus {
    run(|| {
        let ep = &handle(sim)?.ep;
        let o = ep.observation();
        write_out(
            out,
            NqObservation {
                k: o.k as u64,
                t: o.t,
                state: o.state.into(),
                reference: o.reference.into(),
                applied: o.applied.into(),
                status: NqSimStatus::from(ep.status()) as u32,
            },
        )
    })
}

/// The raw measurements the flight software holds at the next step (the instant of
/// `nq_sim_observe`) into `*out`: the latest IMU sample, the latest position frame delivered
/// by then and how many frames arrived during the last period. Only the latest IMU sample is
/// kept: with an IMU faster than the control rate the samples between control instants fed
/// the simulator's estimator but are not exposed.
///
/// # Safety
/// `sim` must be NULL or a live handle; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_readings(sim: *mut NqSim, out: *mut NqReadings) -> NqStatus {
    run(|| write_out(out, NqReadings::from(handle(sim)?.ep.readings())))
}

/// The measurements the simulator's own controller receives at the next step (the instant of
/// `nq_sim_observe`): the period's IMU samples into `samples` (room for `capacity`; the newest
/// when there are more), and into `*out` the latest position fix, the on-board estimator's bias
/// estimate and `imu`/`imu_len` pointing at `samples`. Passed to
/// `nq_controller_step_measured`, they make `neural-smc-vehicle` fly exactly as the
/// simulator flies them. Without sensors (`[estimator] kind` `truth` or `noisy`) there are none:
/// `imu_len` 0, no fix, no bias.
///
/// Statuses: `NULL_POINTER` (`out`, or `samples` with a `capacity` above 0).
///
/// # Safety
/// `sim` must be NULL or a live handle; `out` NULL or writable; `samples` NULL or writable
/// for `capacity` samples.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_measurements(
    sim: *mut NqSim,
    samples: *mut NqImuMeasurement,
    capacity: usize,
    out: *mut NqMeasurements,
) -> NqStatus {
    run(|| {
        let h = handle(sim)?;
        if out.is_null() || (samples.is_null() && capacity > 0) {
            return Err(NqStatus::NullPointer);
        }
        let buf: &mut [NqImuMeasurement] = if capacity == 0 {
            &mut []
        } else {
            // SAFETY: non-NULL and writable for `capacity` samples by the caller's contract.
            unsafe { core::slice::from_raw_parts_mut(samples, capacity) }
        };
        let mut m = measurements::from_core(h.ep.measurements(), buf);
        if capacity == 0 {
            m.imu = core::ptr::null();
        }
        write_out(out, m)
    })
}

/// The true rigid-body state now (no sensor noise) into `*out`.
///
/// # Safety
/// `sim` must be NULL or a live handle; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_true_state(sim: *mut NqSim, out: *mut NqState) -> NqStatus {
    run(|| write_out(out, handle(sim)?.ep.state().body.into()))
}

/// Fly one control period with rotor thrusts `thrusts` (limited to `[0, thrust_max]` by the
/// actuators); `out` (may be NULL) receives the step's transition.
///
/// Statuses: `NULL_POINTER`, `NON_FINITE_INPUT`, `ENDED`.
///
/// # Safety
/// `sim` must be NULL or a live handle; `thrusts` NULL or readable; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_step(
    sim: *mut NqSim,
    thrusts: *const NqThrusts,
    out: *mut NqTransition,
) -> NqStatus {
    run(|| {
        let h = handle(sim)?;
        let t = read_in(thrusts)?;
        if !all_finite(&t.thrust) {
            return Err(NqStatus::NonFiniteInput);
        }
        let tr = h.ep.step(&t.into()).map_err(|_| NqStatus::Ended)?;
        write_opt(out, NqTransition::from(&tr));
        Ok(())
    })
}

/// Fly one control period with a controller's `command` (its own saturation flag is scored);
/// `predicted` (may be NULL) is its prediction of the state at the end of the period
/// (`nq_controller_predicted_next`), scored at the next step as the identification error.
///
/// Statuses: `NULL_POINTER`, `NON_FINITE_INPUT`, `ENDED`.
///
/// # Safety
/// `sim` must be NULL or a live handle; `command` NULL or readable; `predicted` NULL or
/// readable; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_step_command(
    sim: *mut NqSim,
    command: *const NqCommand,
    predicted: *const NqState,
    out: *mut NqTransition,
) -> NqStatus {
    run(|| {
        let h = handle(sim)?;
        let c = read_in(command)?;
        if !all_finite(&c.thrusts.thrust) {
            return Err(NqStatus::NonFiniteInput);
        }
        let predicted = if predicted.is_null() {
            None
        } else {
            Some(read_in(predicted)?.into())
        };
        let cmd = crate::nq_core::Command {
            thrusts: c.thrusts.into(),
            requested: crate::nq_core::Wrench {
                roll: c.requested.roll,
                pitch: c.requested.pitch,
                yaw: c.requested.yaw,
                thrust: c.requested.thrust,
            },
            saturated: c.saturated != 0,
        };
        let tr =
            h.ep.step_command(&cmd, predicted)
                .map_err(|_| NqStatus::Ended)?;
        write_opt(out, NqTransition::from(&tr));
        Ok(())
    })
}

/// End the episode as failed without flying the current step (a controller refused); `reason`
/// (may be NULL) is reported by `nq_sim_error`.
///
/// # Safety
/// `sim` must be NULL or a live handle; `reason` NULL or a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_abort(sim: *mut NqSim, reason: *const c_char) -> NqStatus {
    run(|| {
        let h = handle(sim)?;
        let r = if reason.is_null() {
            "aborted by the caller".to_string()
        } else {
            CStr::from_ptr(reason).to_string_lossy().into_owned()
        };
        h.ep.abort(r);
        Ok(())
    })
}

/// Where the episode is (`NqSimStatus`) into `*out`.
///
/// # Safety
/// `sim` must be NULL or a live handle; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_status(sim: *mut NqSim, out: *mut u32) -> NqStatus {
    run(|| write_out(out, NqSimStatus::from(handle(sim)?.ep.status()) as u32))
}

/// Why the episode failed (an empty string if it did not), NUL-terminated into `buf`.
///
/// Statuses: `NULL_POINTER`, `BUFFER_TOO_SMALL` (truncated; `buf` holds the prefix).
///
/// # Safety
/// `sim` must be NULL or a live handle; `buf` NULL or `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn nq_sim_error(sim: *mut NqSim, buf: *mut c_char, len: usize) -> NqStatus {
    run(|| {
        let h = handle(sim)?;
        copy_text(h.ep.error().unwrap_or("").as_bytes(), buf, len)
    })
}
