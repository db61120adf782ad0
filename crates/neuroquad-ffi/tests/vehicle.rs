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
    // Believed lag 0.05 s and two periods of delay; delay compensation, lag compensation,
    // training on the delivered thrust, speed terms, the moving-target shaper, reaching laws
    // and the rate observer all on.
    let core = NeuralSmcConfig {
        actuator: ACTUATOR,
        ..NeuralSmcConfig::vehicle()
    };
    assert!(core.delay_compensation && core.lag_compensation && core.train_on_delivered);
    assert!(core.speed_terms && core.shape_moving_target);
    let mut c = defaults(VEHICLE);
    c.neural_smc.actuator = NqActuatorBelief {
        time_constant_s: 0.05,
        delay_steps: 2,
    };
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
    for (key, v) in [
        ("k1", 0.7),
        ("reaching.rot", 0.6),
        ("reaching.climb", 0.6),
        ("rate_observer.gain", 0.3),
        ("lag_compensation.share", 0.5),
    ] {
        assert!(base.neural_smc.set(key, v), "{key}");
    }
    let reference = fly(&base, None, 60);
    // Every option the vehicle preset reads, set by name to another value it accepts.
    let edits: [(&[(&str, f64)], &str); 17] = [
        (&[("delay_compensation.enabled", 0.0)], "delay_compensation"),
        (&[("lag_compensation.enabled", 0.0)], "lag_compensation"),
        (&[("lag_compensation.share", 1.0)], "lag_compensation.share"),
        // imu_disturbance and incremental_moments need train_on_delivered (and act only on
        // IMU samples, which this step does not pass): off with it.
        (
            &[
                ("train_on_delivered.enabled", 0.0),
                ("imu_disturbance.enabled", 0.0),
                ("incremental_moments.enabled", 0.0),
            ],
            "train_on_delivered",
        ),
        (&[("speed_terms.enabled", 0.0)], "speed_terms"),
        (&[("speed_terms.p0", 100.0)], "speed_terms.p0"),
        (&[("tilt_shaping.moving_target", 0.0)], "moving_target"),
        (&[("tilt_shaping.enabled", 0.0)], "tilt_shaping"),
        (&[("reaching.rot[1]", 0.0)], "reaching.rot[1]"),
        (&[("reaching.climb", 0.0)], "reaching.climb"),
        (&[("reaching.enabled", 0.0)], "reaching"),
        (&[("rate_observer.gain", 1.0)], "rate_observer.gain"),
        (&[("rate_observer.enabled", 0.0)], "rate_observer"),
        (&[("actuator_id.enabled", 0.0)], "actuator_id"),
        (&[("actuator_id.tau_ratio", 1.2)], "actuator_id.tau_ratio"),
        (&[("actuator_id.window_s", 0.5)], "actuator_id.window_s"),
        (
            &[("lap_learner.enabled", 1.0), ("lap_learner.period_s", 0.4)],
            "lap_learner",
        ),
    ];
    for (edit, name) in edits {
        let mut c = base;
        for (key, v) in edit {
            assert!(c.neural_smc.set(key, *v), "{key}");
        }
        assert_ne!(fly(&c, None, 60), reference, "{name} changed nothing");
    }
    type Edit = fn(&mut NqNeuralSmcConfig);
    let edits: [(Edit, &str); 2] = [
        (
            |c| c.actuator.time_constant_s = 0.02,
            "actuator.time_constant_s",
        ),
        (|c| c.actuator.delay_steps = 1, "actuator.delay_steps"),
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
fn the_options_are_validated_under_their_c_names() {
    let p = params();
    let mut f = null();
    // Values written straight into the slots (as a C program could), each refused by the
    // option's declared range under its key.
    let raw: [(&str, f64); 22] = [
        ("speed_terms.p0", 0.0),
        ("speed_terms.q", -1e-9),
        ("speed_terms.q", f64::INFINITY),
        ("lag_compensation.share", 1.01),
        ("lag_compensation.share", f64::NAN),
        ("reaching.rot[2]", 1.0),
        ("reaching.rot[0]", -0.1),
        ("reaching.climb", f64::NAN),
        ("rate_observer.gain", 0.0),
        ("rate_observer.gain", 1.5),
        ("speed_terms.enabled", 2.0),
        ("tilt_shaping.moving_target", 2.0),
        ("delay_compensation.enabled", 255.0),
        ("lag_compensation.enabled", 0.5),
        ("actuator_id.enabled", 2.0),
        ("actuator_id.tau_ratio", 1.0),
        ("actuator_id.tau_ratio", f64::NAN),
        ("actuator_id.window_s", 0.0),
        ("beta", 1e3),
        ("k1[2]", 1.0),
        ("structure", 2.0),
        ("train_on_delivered.enabled", 3.0),
    ];
    let check = |kind: u32, c: &NqControllerConfig, want: &str| {
        let mut f = null();
        let s = unsafe { nq_controller_config_validate(kind, &p, c, &mut f) };
        assert_eq!((s, field(f)), (NqStatus::InvalidConfig, want));
        let mut mem = Mem::new();
        let s = unsafe { nq_controller_init(mem.ptr(), nq_controller_size(), kind, &p, c) };
        assert_eq!(s, NqStatus::InvalidConfig, "{want}");
    };
    for (key, v) in raw {
        let mut c = defaults(VEHICLE);
        let slot = NqNeuralSmcConfig::slot(key).unwrap();
        c.neural_smc.values[slot] = v;
        check(VEHICLE, &c, &format!("config.neural_smc.{key}"));
        // The setter refuses the same values and changes nothing.
        let mut d = defaults(VEHICLE);
        assert!(!d.neural_smc.set(key, v), "{key} = {v}");
        assert_eq!(d, defaults(VEHICLE));
    }
    type Spoil = fn(&mut NqNeuralSmcConfig);
    let fields: [(Spoil, &str); 3] = [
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
    ];
    for (spoil, name) in fields {
        let mut c = defaults(VEHICLE);
        spoil(&mut c.neural_smc);
        check(VEHICLE, &c, &format!("config.neural_smc.{name}"));
    }
    // A feature off is not read: the paper's kind ignores a lag share it does not use ...
    let mut c = defaults(NqControllerKind::NeuralSmc as u32);
    c.neural_smc.values[NqNeuralSmcConfig::slot("lag_compensation.share").unwrap()] = 5.0;
    assert_eq!(
        unsafe {
            nq_controller_config_validate(NqControllerKind::NeuralSmc as u32, &p, &c, &mut f)
        },
        NqStatus::Ok
    );
    // ... and a feature on without what it needs is refused under its flag.
    let mut c = defaults(VEHICLE);
    assert!(c.neural_smc.set("train_on_delivered.enabled", 0.0));
    check(VEHICLE, &c, "config.neural_smc.imu_disturbance.enabled");
    // The edges the simulator accepts: the full or no lag inverse, the one-step reach, the
    // measured rates, the longest delay, ideal rotors.
    let mut c = defaults(VEHICLE);
    let n = &mut c.neural_smc;
    for (key, v) in [
        ("lag_compensation.share", 0.0),
        ("reaching.rot", 0.0),
        ("reaching.climb", 0.0),
        ("rate_observer.gain", 1.0),
        ("speed_terms.q", 0.0),
    ] {
        assert!(n.set(key, v), "{key}");
    }
    n.actuator = NqActuatorBelief {
        time_constant_s: 0.0,
        delay_steps: NQ_NEURAL_SMC_MAX_DELAY_STEPS,
    };
    assert_eq!(
        unsafe { nq_controller_config_validate(VEHICLE, &p, &c, &mut f) },
        NqStatus::Ok
    );
    assert!(f.is_null());
    assert!(c.neural_smc.set("lag_compensation.share", 1.0));
    assert_eq!(
        unsafe { nq_controller_config_validate(VEHICLE, &p, &c, &mut f) },
        NqStatus::Ok
    );
    // Unknown keys are refused by the setter and the getter.
    assert!(!c.neural_smc.set("lag_inversion_share", 0.5));
    assert!(!c.neural_smc.set("k1[3]", 0.5));
    assert_eq!(c.neural_smc.get("nope"), None);
}

#[test]
fn a_controller_beyond_the_paper_reports_the_extended_telemetry() {
    let p = params();
    let mut mem = Mem::new();
    // The vehicle preset, and the paper's kind with one option on: both report the core's
    // extended table; the paper's kind as it is reports the 38 paper signals.
    let mut one = defaults(NqControllerKind::NeuralSmc as u32);
    assert!(one.neural_smc.set("speed_terms.enabled", 1.0));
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
