//! The neural family's options beyond the paper through the ABI (`neural-smc-vehicle` and
//! every `NqNeuralSmcConfig` field it adds): the default is the core's vehicle preset, a step
//! with a believed lag and delay and every vehicle option on is the Rust controller's bit for
//! bit (commands, extended telemetry, prediction), each option reaches the core (turning it
//! off changes the commands), and every new field is validated under its C name.

use core::ffi::{c_void, CStr};
use core::ptr::null;
use neuroquad_core::controller::Controller;
use neuroquad_core::neural::{ActuatorModel, NeuralSmc, NeuralSmcConfig, SIGNALS_EXTENDED};
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};
use neuroquad_ffi::config::{
    NqActuatorBelief, NqControllerConfig, NqNeuralSmcConfig, NQ_NEURAL_SMC_MAX_DELAY_STEPS,
};
use neuroquad_ffi::controller::*;
use neuroquad_ffi::kind::NqControllerKind;
use neuroquad_ffi::telemetry::NqSignal;
use neuroquad_ffi::types::*;
use neuroquad_ffi::NqStatus;

const VEHICLE: u32 = NqControllerKind::NeuralSmcVehicle as u32;

#[repr(C, align(16))]
struct Mem([u8; NQ_CONTROLLER_CONTEXT_MAX]);

impl Mem {
    fn new() -> Box<Mem> {
        Box::new(Mem([0; NQ_CONTROLLER_CONTEXT_MAX]))
    }
    fn ptr(&mut self) -> *mut c_void {
        self.0.as_mut_ptr().cast()
    }
}

fn params() -> NqParams {
    NqParams::from(neuroquad_core::Params::default())
}

fn defaults(kind: u32) -> NqControllerConfig {
    let mut c = NqControllerConfig::core_defaults();
    assert_eq!(
        unsafe { nq_controller_config_default(kind, &mut c) },
        NqStatus::Ok
    );
    c
}

/// The believed actuators of the tests: a 0.05 s lag and two periods of delay.
const ACTUATOR: ActuatorModel = ActuatorModel {
    time_constant_s: 0.05,
    delay_steps: 2,
};

fn bits(a: &[f64]) -> Vec<u64> {
    a.iter().map(|v| v.to_bits()).collect()
}

/// A circle at 1 rad/s, radius 1 m, 1 m up, turning yaw.
fn circle(t: f64) -> RefPoint {
    let (s, c) = t.sin_cos();
    RefPoint {
        pos: nalgebra::Vector3::new(c, s, 1.0),
        vel: nalgebra::Vector3::new(-s, c, 0.0),
        acc: nalgebra::Vector3::new(-c, -s, 0.0),
        yaw: 0.1 * t,
        yaw_rate: 0.1,
    }
}

/// Step the ABI controller built from `c` and, when given, the Rust one `rust` side by side for
/// `steps` steps on the circle from a state off it and moving, feeding each its previous
/// command as `applied` (what the flight software sent: the commands in flight and the
/// delivered-thrust estimate move). Returns the ABI's thrusts per step; with `rust`, asserts
/// that every command, telemetry vector and prediction agrees bit for bit.
fn fly(c: &NqControllerConfig, mut rust: Option<NeuralSmc>, steps: usize) -> Vec<[u64; 4]> {
    let p = params();
    let mut mem = Mem::new();
    let s = unsafe { nq_controller_init(mem.ptr(), nq_controller_size(), VEHICLE, &p, c) };
    assert_eq!(s, NqStatus::Ok);
    let ctx: *mut NqController = mem.ptr().cast();
    let core_params = neuroquad_core::Params::default();
    let ts = core_params.ts;
    let n = unsafe { nq_controller_signal_count(ctx) } as usize;
    let (mut tel_c, mut tel_rust) = (vec![0.0; n], vec![0.0; n]);
    let mut applied = Thrusts::uniform(core_params.hover_thrust_per_rotor());
    let mut out_thrusts = Vec::new();
    for k in 0..steps {
        let t = k as f64 * ts;
        let rw = RefWindow {
            points: [circle(t), circle(t + ts), circle(t + 2.0 * ts)],
        };
        let mut x = State::at_rest(
            nalgebra::Vector3::new(0.8 + 0.002 * k as f64, 0.1, 1.0),
            0.0,
        );
        x.u = 0.3 + 0.01 * (0.7 * t).sin();
        x.v = 0.5;
        x.phi = 0.05;
        x.q = -0.2 + 0.1 * (2.0 * t).cos();
        let xc: NqState = x.into();
        let rc: NqRefWindow = rw.into();
        let ac: NqThrusts = applied.into();
        let mut out = NqCommand::default();
        let s = unsafe { nq_controller_step(ctx, &xc, &rc, &ac, &mut out) };
        assert_eq!(s, NqStatus::Ok, "k = {k}");
        out_thrusts.push(out.thrusts.thrust.map(f64::to_bits));
        if let Some(rust) = rust.as_mut() {
            let want = rust.step(&x, &rw, &applied).unwrap();
            assert_eq!(out, NqCommand::new(&core_params, &want), "k = {k}");
            assert_eq!(n, rust.signals().len());
            rust.telemetry(&mut tel_rust);
            let s = unsafe { nq_controller_telemetry(ctx, tel_c.as_mut_ptr(), n) };
            assert_eq!(s, NqStatus::Ok);
            assert_eq!(bits(&tel_c), bits(&tel_rust), "k = {k}");
            let mut pred = NqState::default();
            assert_eq!(
                unsafe { nq_controller_predicted_next(ctx, &mut pred) },
                NqStatus::Ok
            );
            assert_eq!(
                pred,
                NqState::from(rust.predicted_next().unwrap()),
                "k = {k}"
            );
        }
        applied = out.thrusts.into();
    }
    out_thrusts
}

#[test]
fn the_vehicle_kinds_default_is_the_cores_vehicle_preset() {
    let c = defaults(VEHICLE);
    assert_eq!(
        c.neural_smc,
        NqNeuralSmcConfig::from(NeuralSmcConfig::vehicle())
    );
    assert_eq!(c.neural_smc.to_core(), Some(NeuralSmcConfig::vehicle()));
    // The paper's kinds keep every option off: the core's default, which is the paper's law.
    let paper = defaults(NqControllerKind::NeuralSmc as u32).neural_smc;
    assert!(paper.to_core().unwrap().is_paper());
    assert!(!c.neural_smc.to_core().unwrap().is_paper());
}

#[test]
fn a_vehicle_step_with_lag_and_delay_matches_the_core_controller_bit_for_bit() {
    // Believed lag 0.05 s and two periods of delay; delay compensation, lag compensation
    // (half the inverse), training on the delivered thrust, speed terms, the moving-target
    // shaper, reaching laws and the rate observer all on, plus a rate bound on v1 and v2 (off
    // in the preset) so that every field of the section acts.
    let core = NeuralSmcConfig {
        actuator: ACTUATOR,
        v_rate_max: [2.0, 0.5],
        ..NeuralSmcConfig::vehicle()
    };
    assert!(core.delay_compensation && core.lag_compensation && core.train_on_delivered);
    assert!(core.speed_terms && core.shape_moving_target);
    let mut c = defaults(VEHICLE);
    c.neural_smc.actuator = NqActuatorBelief {
        time_constant_s: 0.05,
        delay_steps: 2,
    };
    c.neural_smc.v_rate_max = [2.0, 0.5];
    assert_eq!(c.neural_smc.to_core(), Some(core));
    let rust = NeuralSmc::new(neuroquad_core::Params::default(), core).named("neural-smc-vehicle");
    fly(&c, Some(rust), 80);

    // The context holds what it was built from.
    let p = params();
    let mut mem = Mem::new();
    let s = unsafe { nq_controller_init(mem.ptr(), nq_controller_size(), VEHICLE, &p, &c) };
    assert_eq!(s, NqStatus::Ok);
    let mut back = NqControllerConfig::core_defaults();
    let s = unsafe { nq_controller_settings(mem.ptr().cast(), core::ptr::null_mut(), &mut back) };
    assert_eq!(s, NqStatus::Ok);
    assert_eq!(back.neural_smc, c.neural_smc);
}

#[test]
fn every_option_reaches_the_core() {
    let mut base = defaults(VEHICLE);
    base.neural_smc.actuator = NqActuatorBelief {
        time_constant_s: 0.05,
        delay_steps: 2,
    };
    // Gentler gains than the preset's, so that the open-loop input below (a state that never
    // answers the commands) keeps the rotors off their limits for the whole 60 steps and every
    // option can show in the thrusts (with the preset's they saturate from about step 5 on, before
    // actuator_id may switch).
    base.neural_smc.gains.k1 = [0.7; 3];
    base.neural_smc.reaching_rot = [0.6; 3];
    base.neural_smc.reaching_climb = 0.6;
    base.neural_smc.rate_observer_gain = 0.3;
    base.neural_smc.lag_inversion_share = 0.5;
    let reference = fly(&base, None, 60);
    type Edit = fn(&mut NqNeuralSmcConfig);
    let edits: [(Edit, &str); 18] = [
        (|c| c.delay_compensation = 0, "delay_compensation"),
        (|c| c.lag_compensation = 0, "lag_compensation"),
        (|c| c.lag_inversion_share = 1.0, "lag_inversion_share"),
        // imu_disturbance and incremental_moments need train_on_delivered (and act only on
        // IMU samples, which this step does not pass): off with it.
        (
            |c| {
                c.train_on_delivered = 0;
                c.imu_disturbance = 0;
                c.incremental_moments = 0;
            },
            "train_on_delivered",
        ),
        (|c| c.speed_terms = 0, "speed_terms"),
        (|c| c.ekf_speed.p0 = 100.0, "ekf_speed.p0"),
        (|c| c.shape_moving_target = 0, "shape_moving_target"),
        (|c| c.reaching_rot[1] = 0.0, "reaching_rot[1]"),
        (|c| c.reaching_climb = 0.0, "reaching_climb"),
        (|c| c.rate_observer_gain = 1.0, "rate_observer_gain"),
        (|c| c.v_rate_max[0] = 0.05, "v_rate_max[0]"),
        (|c| c.v_rate_max[1] = 0.01, "v_rate_max[1]"),
        (
            |c| c.actuator.time_constant_s = 0.02,
            "actuator.time_constant_s",
        ),
        (|c| c.actuator.delay_steps = 1, "actuator.delay_steps"),
        (|c| c.actuator_id = 0, "actuator_id"),
        (|c| c.actuator_id_tau_ratio = 1.2, "actuator_id_tau_ratio"),
        (|c| c.actuator_id_window_s = 0.5, "actuator_id_window_s"),
        (|c| c.repeat.period_s = 0.4, "repeat.period_s"),
    ];
    for (edit, name) in edits {
        let mut c = base;
        edit(&mut c.neural_smc);
        assert_ne!(fly(&c, None, 60), reference, "{name} changed nothing");
    }
}

fn field(f: *const core::ffi::c_char) -> &'static str {
    assert!(!f.is_null());
    unsafe { CStr::from_ptr(f) }.to_str().unwrap()
}

#[test]
fn the_new_fields_are_validated_under_their_c_names() {
    let p = params();
    let mut f = null();
    type Spoil = fn(&mut NqNeuralSmcConfig);
    let cases: [(Spoil, &str); 23] = [
        (|c| c.ekf_speed.p0 = 0.0, "ekf_speed.p0"),
        (|c| c.ekf_speed.q = -1e-9, "ekf_speed.q"),
        (|c| c.ekf_speed.q = f64::INFINITY, "ekf_speed.q"),
        (
            |c| c.actuator.time_constant_s = -0.01,
            "actuator.time_constant_s",
        ),
        (
            |c| c.actuator.time_constant_s = f64::NAN,
            "actuator.time_constant_s",
        ),
        (
            |c| c.actuator.delay_steps = NQ_NEURAL_SMC_MAX_DELAY_STEPS + 1,
            "actuator.delay_steps",
        ),
        (|c| c.lag_inversion_share = 1.01, "lag_inversion_share"),
        (|c| c.lag_inversion_share = f64::NAN, "lag_inversion_share"),
        (|c| c.reaching_rot[2] = 1.0, "reaching_rot[2]"),
        (|c| c.reaching_rot[0] = -0.1, "reaching_rot[0]"),
        (|c| c.reaching_climb = f64::NAN, "reaching_climb"),
        (|c| c.rate_observer_gain = 0.0, "rate_observer_gain"),
        (|c| c.rate_observer_gain = 1.5, "rate_observer_gain"),
        (|c| c.v_rate_max[1] = 0.0, "v_rate_max[1]"),
        (|c| c.v_rate_max[0] = f64::NAN, "v_rate_max[0]"),
        (|c| c.speed_terms = 2, "speed_terms"),
        (|c| c.shape_moving_target = 2, "shape_moving_target"),
        (|c| c.delay_compensation = 255, "delay_compensation"),
        (|c| c.lag_compensation = 2, "lag_compensation"),
        (|c| c.actuator_id = 2, "actuator_id"),
        (|c| c.actuator_id_tau_ratio = 1.0, "actuator_id_tau_ratio"),
        (
            |c| c.actuator_id_tau_ratio = f64::NAN,
            "actuator_id_tau_ratio",
        ),
        (|c| c.actuator_id_window_s = 0.0, "actuator_id_window_s"),
    ];
    for kind in [NqControllerKind::NeuralSmc as u32, VEHICLE] {
        for (spoil, name) in cases.iter().copied().chain([(
            (|c: &mut NqNeuralSmcConfig| c.train_on_delivered = 3) as Spoil,
            "train_on_delivered",
        )]) {
            let mut c = defaults(kind);
            spoil(&mut c.neural_smc);
            let s = unsafe { nq_controller_config_validate(kind, &p, &c, &mut f) };
            let want = format!("config.neural_smc.{name}");
            assert_eq!((s, field(f)), (NqStatus::InvalidConfig, want.as_str()));
            let mut mem = Mem::new();
            let s = unsafe { nq_controller_init(mem.ptr(), nq_controller_size(), kind, &p, &c) };
            assert_eq!(s, NqStatus::InvalidConfig, "{name}");
        }
    }
    // The edges the simulator accepts: no rate bound (+infinity), the full or no lag
    // inverse, the one-step reach, the measured rates, the longest delay, ideal rotors.
    let mut c = defaults(VEHICLE);
    let n = &mut c.neural_smc;
    n.v_rate_max = [f64::INFINITY; 2];
    n.lag_inversion_share = 0.0;
    n.reaching_rot = [0.0; 3];
    n.reaching_climb = 0.0;
    n.rate_observer_gain = 1.0;
    n.ekf_speed.q = 0.0;
    n.actuator = NqActuatorBelief {
        time_constant_s: 0.0,
        delay_steps: NQ_NEURAL_SMC_MAX_DELAY_STEPS,
    };
    assert_eq!(
        unsafe { nq_controller_config_validate(VEHICLE, &p, &c, &mut f) },
        NqStatus::Ok
    );
    assert!(f.is_null());
    c.neural_smc.lag_inversion_share = 1.0;
    assert_eq!(
        unsafe { nq_controller_config_validate(VEHICLE, &p, &c, &mut f) },
        NqStatus::Ok
    );
}

#[test]
fn a_controller_beyond_the_paper_reports_the_extended_telemetry() {
    let p = params();
    let mut mem = Mem::new();
    // The vehicle preset, and the paper's kind with one option on: both report the core's
    // extended table; the paper's kind as it is reports the 38 paper signals.
    let mut one = defaults(NqControllerKind::NeuralSmc as u32);
    one.neural_smc.speed_terms = 1;
    for (kind, c, want) in [
        (VEHICLE, defaults(VEHICLE), &SIGNALS_EXTENDED[..]),
        (
            NqControllerKind::NeuralSmc as u32,
            one,
            &SIGNALS_EXTENDED[..],
        ),
        (
            NqControllerKind::NeuralSmc as u32,
            defaults(NqControllerKind::NeuralSmc as u32),
            &neuroquad_core::neural::SIGNALS[..],
        ),
    ] {
        let s = unsafe { nq_controller_init(mem.ptr(), nq_controller_size(), kind, &p, &c) };
        assert_eq!(s, NqStatus::Ok);
        let ctx: *mut NqController = mem.ptr().cast();
        let n = unsafe { nq_controller_signal_count(ctx) } as usize;
        assert_eq!(n, want.len());
        for (i, w) in want.iter().enumerate() {
            let mut d = NqSignal {
                name: null(),
                unit: null(),
                group: null(),
                group_id: 0,
                estimates: 0,
            };
            assert_eq!(
                unsafe { nq_controller_signal(ctx, i as u32, &mut d) },
                NqStatus::Ok
            );
            assert_eq!((field(d.name), field(d.unit)), (w.name, w.unit));
            assert_eq!(field(d.group), w.group.name());
        }
        let mut short = vec![0.0; n - 1];
        assert_eq!(
            unsafe { nq_controller_telemetry(ctx, short.as_mut_ptr(), n - 1) },
            NqStatus::BufferTooSmall
        );
    }
}
