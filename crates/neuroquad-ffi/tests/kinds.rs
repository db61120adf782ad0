//! The ABI's kind table agrees with the simulator's controllers: every name the simulator
//! flies has a kind (and the other way round), a kind's defaults are what the simulator
//! resolves for its name from empty `[controller]` tables (up to the seeded weights), and a
//! controller built through `nq_sim_controller_setup` flies every step, commands, telemetry
//! and the episode's transitions included, bit for bit like the one the simulator builds: on
//! `circle_wind` (turbulence, flapping, drag) and on `circle_wind_real` (rotor lag, a period
//! of delay, IMU + mocap through the EKF, a controller model 10 % light), where `se3-tuned`'s
//! belief about its actuators changes what it commands.

use core::ffi::c_void;
use neuroquad_ffi::config::{NqActuatorBelief, NqControllerConfig, NQ_MAX_DELAY_STEPS};
use neuroquad_ffi::controller::*;
use neuroquad_ffi::kind::{NqControllerKind, KINDS};
use neuroquad_ffi::measurements::*;
use neuroquad_ffi::sim::*;
use neuroquad_ffi::types::*;
use neuroquad_ffi::NqStatus;
use neuroquad_sim::controllers::{self, ControllerConfig, ControllerSpec, NAMES};
use neuroquad_sim::runner::Status;
use neuroquad_sim::source::{load, ScenarioSource};
use neuroquad_sim::Simulation;

#[test]
fn the_kind_table_is_in_order_and_covers_the_simulators_names() {
    for (i, d) in KINDS.iter().enumerate() {
        assert_eq!(d.kind as usize, i, "{}", d.name_str());
    }
    // The simulator's names in its order (it appends new ones), and the kinds keep the
    // numbers they were published with.
    let abi: Vec<&str> = KINDS.iter().map(|d| d.name_str()).collect();
    // `indi` (a new family) has no kind yet: it is the last name, so no kind's number moves
    // when it gets one.
    let named: Vec<&str> = NAMES.iter().copied().filter(|n| *n != "indi").collect();
    assert_eq!(NAMES.last(), Some(&"indi"));
    assert_eq!(
        abi, named,
        "add the simulator's new controllers to neuroquad-ffi's kind table"
    );
    let numbers = [
        ("neural-smc", NqControllerKind::NeuralSmc),
        ("neural-smc-literal", NqControllerKind::NeuralSmcLiteral),
        ("nominal-smc", NqControllerKind::NominalSmc),
        ("se3", NqControllerKind::Se3),
        ("se3-tuned", NqControllerKind::Se3Tuned),
        ("neural-smc-vehicle", NqControllerKind::NeuralSmcVehicle),
    ];
    for (i, (name, kind)) in numbers.into_iter().enumerate() {
        assert_eq!(
            (kind as usize, KINDS[i].name_str()),
            (i, name),
            "never renumber"
        );
    }
}

#[test]
fn defaults_are_the_simulators_resolution_of_empty_tables() {
    for d in KINDS.iter() {
        let model = ControllerConfig::default()
            .model
            .resolve(&neuroquad_core::params::QBALL_X4, &Default::default());
        let spec =
            controllers::resolve(d.name_str(), &ControllerConfig::default(), &model, 17).unwrap();
        let mut want = d.defaults();
        match spec {
            ControllerSpec::NeuralSmc { name, config } => {
                assert_eq!(name, d.name_str());
                // The only difference: the simulator draws the initial weights from the seed
                // (except nominal-smc, whose weights are zero in both).
                want.neural_smc.initial_weights = config.initial_weights;
                assert_eq!(want.neural_smc, config.into(), "{name}");
            }
            ControllerSpec::Se3 { design } => assert_eq!(want.se3.design, design.into()),
            ControllerSpec::Se3Tuned { design, belief } => {
                assert_eq!(want.se3_tuned.design, design.into());
                assert_eq!(want.se3_tuned.belief, belief.into());
            }
            ControllerSpec::Indi { .. } => unreachable!("indi has no kind"),
        }
    }
}

#[repr(C, align(16))]
struct Mem([u8; NQ_CONTROLLER_CONTEXT_MAX]);

/// A simulator handle on `scenario` with `settings`, as a C caller opens it.
fn open(scenario: &str, settings: &[String]) -> *mut NqSim {
    let c_settings: Vec<std::ffi::CString> = settings
        .iter()
        .map(|s| std::ffi::CString::new(s.as_str()).unwrap())
        .collect();
    let ptrs: Vec<*const core::ffi::c_char> = c_settings.iter().map(|s| s.as_ptr()).collect();
    let scen = std::ffi::CString::new(scenario).unwrap();
    let mut h: *mut NqSim = core::ptr::null_mut();
    let mut err = [0 as core::ffi::c_char; 256];
    let s = unsafe {
        nq_sim_new(
            NqScenarioSource::Builtin as u32,
            scen.as_ptr(),
            ptrs.as_ptr(),
            ptrs.len(),
            &mut h,
            err.as_mut_ptr(),
            err.len(),
        )
    };
    let msg = unsafe { core::ffi::CStr::from_ptr(err.as_ptr()) };
    assert_eq!(s, NqStatus::Ok, "{msg:?}");
    h
}

/// What `nq_sim_controller_setup` gives `kind` on handle `h` for `seed`.
fn setup(h: *mut NqSim, kind: u32, seed: u64) -> (NqParams, NqControllerConfig) {
    let mut p = NqParams::from(neuroquad_core::Params::default());
    let mut c = NqControllerConfig::core_defaults();
    assert_eq!(
        unsafe { nq_sim_controller_setup(h, kind, seed, &mut p, &mut c) },
        NqStatus::Ok
    );
    (p, c)
}

fn bits(a: &[f64]) -> Vec<u64> {
    a.iter().map(|v| v.to_bits()).collect()
}

/// How a flight through the ABI compared with the Rust one.
#[derive(Debug, PartialEq)]
enum Flight {
    /// Every step agreed bit for bit; the episode ended with this status after this many
    /// steps.
    Same(Status, usize),
    /// The first step whose command differed.
    DiffersAt(usize),
}

/// Fly `steps` steps of `scenario` (with `settings`) with controller `kind` twice: the Rust
/// way (the simulator's own controller) and through the ABI (simulator handle, context from
/// `nq_sim_controller_setup`, then `edit` applied to its configuration). With `strict`, every
/// command, telemetry vector, transition and reading must agree bit for bit (a difference
/// fails the test); without, the first differing command is returned. With `measured`, both
/// sides step with the period's measurements (`step_measured`, as the simulator's runner
/// does, and `nq_sim_measurements` into `nq_controller_step_measured`); without, both step
/// on the state alone.
fn fly(
    scenario: &str,
    kind: u32,
    steps: usize,
    settings: &[&str],
    edit: fn(&mut NqControllerConfig),
    strict: bool,
) -> Flight {
    fly_with(scenario, kind, steps, settings, edit, strict, false)
}

fn fly_with(
    scenario: &str,
    kind: u32,
    steps: usize,
    settings: &[&str],
    edit: fn(&mut NqControllerConfig),
    strict: bool,
    measured: bool,
) -> Flight {
    let name = KINDS[kind as usize].name_str();
    let base = builtin_ts(scenario);
    let mut settings: Vec<String> = settings.iter().map(|s| s.to_string()).collect();
    settings.push(format!("duration_s={}", steps as f64 * base));
    let sc = load(&ScenarioSource::Builtin(scenario.into()), &settings).unwrap();
    let sim = Simulation::new(sc).unwrap();
    let seed = sim.scenario().seed;
    let mut rust = sim.controller_seeded(Some(name), seed).unwrap();
    let mut ep = sim.episode_seeded(seed);

    let h = open(scenario, &settings);
    let (p, mut c) = setup(h, kind, seed);
    // The parameters are the controller model's (`[controller.model]`), not the truth's.
    assert_eq!(p, NqParams::from(sim.controller_model().params), "{name}");
    edit(&mut c);
    let mut mem = Box::new(Mem([0; NQ_CONTROLLER_CONTEXT_MAX]));
    let m: *mut c_void = mem.0.as_mut_ptr().cast();
    assert_eq!(
        unsafe { nq_controller_init(m, mem.0.len(), kind, &p, &c) },
        NqStatus::Ok
    );
    let ctx: *mut NqController = m.cast();

    let n = rust.signals().len();
    let mut tel_rust = vec![0.0; n];
    let mut tel_c = vec![0.0; n];
    let mut flown = 0;
    while ep.is_running() {
        let o = ep.observation();
        let readings = NqReadings::from(ep.readings());
        let cmd = if measured {
            rust.step_measured(ep.measurements(), &o.state, &o.reference, &o.applied)
        } else {
            rust.step(&o.state, &o.reference, &o.applied)
        }
        .unwrap();
        let tr = ep.step_command(&cmd, rust.predicted_next()).unwrap();
        rust.telemetry(&mut tel_rust);

        let mut oc = NqObservation::default();
        assert_eq!(unsafe { nq_sim_observe(h, &mut oc) }, NqStatus::Ok);
        let mut rc = NqReadings::default();
        assert_eq!(unsafe { nq_sim_readings(h, &mut rc) }, NqStatus::Ok);
        let mut out = NqCommand::default();
        let s = if measured {
            let mut samples = [NqImuMeasurement::default(); NQ_MAX_IMU_SAMPLES];
            let mut mc = NqMeasurements {
                imu: core::ptr::null(),
                imu_len: 0,
                has_fix: 0,
                fix: NqPositionFix::default(),
                has_bias: 0,
                bias_gyro: [0.0; 3],
                bias_accel: [0.0; 3],
            };
            assert_eq!(
                unsafe { nq_sim_measurements(h, samples.as_mut_ptr(), samples.len(), &mut mc) },
                NqStatus::Ok
            );
            unsafe {
                nq_controller_step_measured(
                    ctx,
                    &mc,
                    &oc.state,
                    &oc.reference,
                    &oc.applied,
                    &mut out,
                )
            }
        } else {
            unsafe { nq_controller_step(ctx, &oc.state, &oc.reference, &oc.applied, &mut out) }
        };
        assert_eq!(s, NqStatus::Ok);
        let mut pred = NqState::default();
        let has = unsafe { nq_controller_predicted_next(ctx, &mut pred) } == NqStatus::Ok;
        let mut tc = NqTransition::default();
        let pp = if has {
            &pred as *const NqState
        } else {
            core::ptr::null()
        };
        assert_eq!(
            unsafe { nq_sim_step_command(h, &out, pp, &mut tc) },
            NqStatus::Ok
        );
        assert_eq!(
            unsafe { nq_controller_telemetry(ctx, tel_c.as_mut_ptr(), n) },
            NqStatus::Ok
        );

        let k = tr.k;
        if bits(&out.thrusts.thrust) != bits(&cmd.thrusts.0) {
            assert!(!strict, "{name} on {scenario}: commands differ at k={k}");
            unsafe { nq_sim_free(h) };
            return Flight::DiffersAt(k);
        }
        assert_eq!(out.saturated != 0, cmd.saturated, "{name} k={k}");
        assert_eq!(bits(&tel_c), bits(&tel_rust), "{name} telemetry k={k}");
        // The episode through the ABI is the Rust one: what the controller saw, the raw
        // readings, and every thrust of the actuator chain (requested, sent, after the delay and
        // the true limits, delivered by the rotors).
        assert_eq!(oc.state, NqState::from(o.state), "{name} k={k}");
        assert_eq!(oc.applied, NqThrusts::from(o.applied), "{name} k={k}");
        assert_eq!(rc, readings, "{name} readings k={k}");
        assert_eq!(NqState::from(tr.state.body), tc.state, "{name} k={k}");
        for (c_side, rust_side) in [
            (&tc.requested, &tr.requested),
            (&tc.sent, &tr.sent),
            (&tc.command, &tr.command),
            (&tc.delivered, &tr.delivered),
        ] {
            assert_eq!(bits(&c_side.thrust), bits(&rust_side.0), "{name} k={k}");
        }
        assert_eq!(tc.saturated != 0, tr.saturated, "{name} k={k}");
        flown += 1;
    }
    let mut status = 9;
    assert_eq!(unsafe { nq_sim_status(h, &mut status) }, NqStatus::Ok);
    let want = match ep.status() {
        Status::Running => NqSimStatus::Running,
        Status::Completed => NqSimStatus::Completed,
        Status::Failed => NqSimStatus::Failed,
    };
    assert_eq!(status, want as u32, "{name}");
    unsafe { nq_sim_free(h) };
    Flight::Same(ep.status(), flown)
}

/// The control period of a built-in scenario.
fn builtin_ts(scenario: &str) -> f64 {
    neuroquad_sim::scenario::builtin(scenario)
        .unwrap()
        .unwrap()
        .airframe
        .ts_s
}

fn keep(_: &mut NqControllerConfig) {}

#[test]
fn every_kind_flies_the_windy_circle_like_the_simulators_controller() {
    // Turbulence, flapping and drag: every input of the controllers moves.
    for kind in 0..nq_controller_kind_count() {
        let f = fly("circle_wind", kind, 1500, &[], keep, true);
        assert_eq!(f, Flight::Same(Status::Completed, 1500));
    }
}

#[test]
fn every_kind_flies_the_fast_circle_with_its_lap_learner_like_the_simulators_controller() {
    // circle_fast turns the neural family's lap learner on
    // (`[controller.neural_smc.lap_learner]`) and se3-tuned's through a setting: the learner
    // must reach the core through the ABI, and a
    // learner that moved the reference differently would part the flights within a lap.
    for kind in 0..nq_controller_kind_count() {
        let f = fly("circle_fast", kind, 600, &[], keep, true);
        assert_eq!(f, Flight::Same(Status::Completed, 600));
    }
    let kind = NqControllerKind::Se3Tuned as u32;
    let on = [
        "controller.se3_tuned.lap_learner.enabled=true",
        "controller.se3_tuned.lap_learner.period_s=3.6",
    ];
    let f = fly("circle_fast", kind, 600, &on, keep, true);
    assert_eq!(f, Flight::Same(Status::Completed, 600));
}

#[test]
fn every_kind_flies_the_real_vehicle_like_the_simulators_controller() {
    // Rotor lag, a period of delay, the EKF on IMU + mocap, a model 10 % light: what
    // `[controller.model]` says reaches the ABI's parameters and se3-tuned's belief. Most
    // kinds lose this vehicle within seconds (`docs/src/results/real-vehicle.md`): both flights must
    // then be lost at the same step, for the same reason.
    for kind in 0..nq_controller_kind_count() {
        let f = fly("circle_wind_real", kind, 750, &[], keep, true);
        assert!(matches!(f, Flight::Same(_, n) if n > 0), "{f:?}");
    }
    // se3-tuned with a slower attitude loop keeps it: 15 s of its predictor and lag
    // inversion running on the believed 0.05 s lag and one period of delay.
    let slower = ["controller.se3_tuned.att_wn_rad_s=10"];
    let kind = NqControllerKind::Se3Tuned as u32;
    let f = fly("circle_wind_real", kind, 750, &slower, keep, true);
    assert_eq!(f, Flight::Same(Status::Completed, 750));
}

#[test]
fn with_the_measurements_every_kind_flies_the_real_vehicle_as_the_simulator_does() {
    // The simulator's runner steps every controller with the period's IMU samples, fix and
    // bias (`step_measured`); through `nq_sim_measurements` and
    // `nq_controller_step_measured` the ABI flies the same, bit for bit, for the kinds that
    // use them (neural-smc-vehicle's IMU disturbance and incremental moments) and the ones
    // that ignore them.
    for kind in 0..nq_controller_kind_count() {
        let f = fly_with("circle_wind_real", kind, 750, &[], keep, true, true);
        assert!(matches!(f, Flight::Same(_, n) if n > 0), "{f:?}");
    }
}

/// The measurements of `scenario` at its `k`-th control instant, through the ABI.
fn measurements_at(scenario: &str, k: usize) -> (NqMeasurements, Vec<NqImuMeasurement>) {
    let h = open(scenario, &[]);
    let hover = [1.0; 4];
    for _ in 0..k {
        let mut o = NqObservation::default();
        assert_eq!(unsafe { nq_sim_observe(h, &mut o) }, NqStatus::Ok);
        let t = NqThrusts {
            thrust: hover.map(|_| o.applied.thrust[0]),
        };
        assert_eq!(
            unsafe { nq_sim_step(h, &t, core::ptr::null_mut()) },
            NqStatus::Ok
        );
    }
    let mut samples = vec![NqImuMeasurement::default(); NQ_MAX_IMU_SAMPLES];
    let mut m = NqMeasurements {
        imu: core::ptr::null(),
        imu_len: 0,
        has_fix: 0,
        fix: NqPositionFix::default(),
        has_bias: 0,
        bias_gyro: [0.0; 3],
        bias_accel: [0.0; 3],
    };
    assert_eq!(
        unsafe { nq_sim_measurements(h, samples.as_mut_ptr(), samples.len(), &mut m) },
        NqStatus::Ok
    );
    unsafe { nq_sim_free(h) };
    samples.truncate(m.imu_len as usize);
    (m, samples)
}

#[test]
fn the_simulators_measurements_are_the_periods_imu_samples_the_fix_and_the_bias() {
    // circle_wind_real: a 500 Hz IMU at a 50 Hz control rate is ten samples a period, in time
    // order within the last period; the mocap fix and the EKF's bias estimate are there.
    let (m, s) = measurements_at("circle_wind_real", 5);
    assert_eq!(s.len(), 10, "{m:?}");
    let ts = builtin_ts("circle_wind_real");
    assert!(
        s.windows(2).all(|w| (w[1].t - w[0].t - 0.002).abs() < 1e-9),
        "{s:?}"
    );
    assert!(
        s[9].t <= 5.0 * ts + 1e-9 && s[0].t > 4.0 * ts - 1e-9,
        "{s:?}"
    );
    // Near hover: the accelerometer reads about +g along b3 (the thrust flown is the initial
    // `applied`, the model's hover thrust; the noise is the BMI088's).
    assert!((s[9].specific_force[2] - 9.81).abs() < 1.0, "{:?}", s[9]);
    assert!(s[9].specific_force[0].abs() < 1.0 && s[9].specific_force[1].abs() < 1.0);
    assert_eq!((m.has_fix, m.has_bias), (1, 1));
    assert!(m.fix.age_s >= 0.0 && m.fix.has_attitude == 1, "{:?}", m.fix);
    // The ideal world has no sensors: nothing measured.
    let (m, s) = measurements_at("circle_wind", 5);
    assert!(s.is_empty() && m.has_fix == 0 && m.has_bias == 0, "{m:?}");
}

#[test]
fn bad_measurements_are_refused_with_their_status() {
    let kind = NqControllerKind::NeuralSmcVehicle as u32;
    let h = open("circle_wind_real", &[]);
    let (p, c) = setup(h, kind, 1);
    let mut mem = Box::new(Mem([0; NQ_CONTROLLER_CONTEXT_MAX]));
    let ctx: *mut NqController = mem.0.as_mut_ptr().cast();
    assert_eq!(
        unsafe { nq_controller_init(ctx.cast(), mem.0.len(), kind, &p, &c) },
        NqStatus::Ok
    );
    let mut o = NqObservation::default();
    assert_eq!(unsafe { nq_sim_observe(h, &mut o) }, NqStatus::Ok);
    let (good, samples) = measurements_at("circle_wind_real", 5);
    let step = |m: &NqMeasurements| {
        let mut out = NqCommand::default();
        unsafe { nq_controller_step_measured(ctx, m, &o.state, &o.reference, &o.applied, &mut out) }
    };
    let mut m = good;
    m.imu = samples.as_ptr();
    let mut swapped = samples.clone();
    swapped.swap(0, 1);
    let mut nan = samples.clone();
    nan[3].gyro[1] = f64::NAN;
    let cases: Vec<(NqMeasurements, NqStatus)> = vec![
        (
            NqMeasurements {
                imu: core::ptr::null(),
                ..m
            },
            NqStatus::NullPointer,
        ),
        (
            NqMeasurements {
                imu: swapped.as_ptr(),
                ..m
            },
            NqStatus::InvalidInput,
        ),
        (
            NqMeasurements {
                imu: nan.as_ptr(),
                ..m
            },
            NqStatus::NonFiniteInput,
        ),
        (NqMeasurements { has_fix: 2, ..m }, NqStatus::InvalidInput),
        (
            NqMeasurements {
                fix: NqPositionFix {
                    age_s: -0.1,
                    ..m.fix
                },
                ..m
            },
            NqStatus::InvalidInput,
        ),
        (
            NqMeasurements {
                fix: NqPositionFix {
                    attitude: [0.5, 0.0, 0.0, 0.0],
                    ..m.fix
                },
                ..m
            },
            NqStatus::InvalidInput,
        ),
        (
            NqMeasurements {
                bias_accel: [0.0, f64::INFINITY, 0.0],
                ..m
            },
            NqStatus::NonFiniteInput,
        ),
    ];
    for (bad, want) in cases {
        assert_eq!(step(&bad), want, "{bad:?}");
    }
    assert_eq!(step(&m), NqStatus::Ok);
    // NULL measurements are none: the plain step's command.
    let mut a = NqCommand::default();
    let mut b = NqCommand::default();
    let (p2, c2) = (p, c);
    let mut mem2 = Box::new(Mem([0; NQ_CONTROLLER_CONTEXT_MAX]));
    let ctx2: *mut NqController = mem2.0.as_mut_ptr().cast();
    let mut mem3 = Box::new(Mem([0; NQ_CONTROLLER_CONTEXT_MAX]));
    let ctx3: *mut NqController = mem3.0.as_mut_ptr().cast();
    for x in [ctx2, ctx3] {
        assert_eq!(
            unsafe { nq_controller_init(x.cast(), NQ_CONTROLLER_CONTEXT_MAX, kind, &p2, &c2) },
            NqStatus::Ok
        );
    }
    unsafe {
        assert_eq!(
            nq_controller_step(ctx2, &o.state, &o.reference, &o.applied, &mut a),
            NqStatus::Ok
        );
        assert_eq!(
            nq_controller_step_measured(
                ctx3,
                core::ptr::null(),
                &o.state,
                &o.reference,
                &o.applied,
                &mut b
            ),
            NqStatus::Ok
        );
    }
    assert_eq!(bits(&a.thrusts.thrust), bits(&b.thrusts.thrust));
    unsafe { nq_sim_free(h) };
}

#[test]
fn se3_tuneds_belief_is_the_models_and_it_changes_the_flight() {
    let kind = NqControllerKind::Se3Tuned as u32;
    let h = open("circle_wind_real", &[]);
    let (_, c) = setup(h, kind, 2);
    unsafe { nq_sim_free(h) };
    assert_eq!(
        c.se3_tuned.belief,
        NqActuatorBelief {
            time_constant_s: 0.05,
            delay_steps: 1
        },
        "circle_wind_real's [actuators], which its [controller.model] assumes"
    );
    // Flown believing ideal rotors, the ABI's se3-tuned is another controller: the bit-for-bit
    // agreement above depends on the belief.
    let ideal = |c: &mut NqControllerConfig| c.se3_tuned.belief = NqActuatorBelief::default();
    match fly("circle_wind_real", kind, 50, &["settle_s=0"], ideal, false) {
        Flight::DiffersAt(k) => assert!(k < 3, "k = {k}"),
        f => panic!("a lag-blind se3-tuned flew like the lag-aware one: {f:?}"),
    }
    // A believed delay beyond the predictor's ring is flown as NQ_MAX_DELAY_STEPS periods:
    // setup reports that, the ABI accepts it, and the flight is the Rust run's.
    let long = ["controller.model.delay_steps=12", "settle_s=0"];
    let h = open("circle_wind", &[long[0].into()]);
    let (_, c) = setup(h, kind, 1);
    unsafe { nq_sim_free(h) };
    assert_eq!(c.se3_tuned.belief.delay_steps, NQ_MAX_DELAY_STEPS);
    assert!(matches!(
        fly("circle_wind", kind, 100, &long, keep, true),
        Flight::Same(_, _)
    ));
}

#[test]
fn the_neural_familys_actuators_are_the_models_and_they_change_the_flight() {
    // Every kind of the family is told `[controller.model]`'s actuators (only the vehicle
    // options read them): setup returns them, and the vehicle controller flown believing
    // ideal rotors is another controller.
    let vehicle = NqControllerKind::NeuralSmcVehicle as u32;
    let h = open("circle_wind_real", &[]);
    for kind in [NqControllerKind::NeuralSmc as u32, vehicle] {
        let (_, c) = setup(h, kind, 2);
        assert_eq!(
            c.neural_smc.actuator,
            NqActuatorBelief {
                time_constant_s: 0.05,
                delay_steps: 1
            },
            "circle_wind_real's [actuators], which its [controller.model] assumes"
        );
    }
    unsafe { nq_sim_free(h) };
    let ideal = |c: &mut NqControllerConfig| c.neural_smc.actuator = NqActuatorBelief::default();
    match fly(
        "circle_wind_real",
        vehicle,
        50,
        &["settle_s=0"],
        ideal,
        false,
    ) {
        Flight::DiffersAt(k) => assert!(k < 3, "k = {k}"),
        f => panic!("a lag-blind neural-smc-vehicle flew like the lag-aware one: {f:?}"),
    }
    // A scenario's option keys reach the ABI's section: the ablation without lag
    // compensation flies bit for bit too.
    let off = [
        "controller.neural_smc.lag_compensation.enabled=false",
        "settle_s=0",
    ];
    let h = open("circle_wind_real", &[off[0].into()]);
    let (_, c) = setup(h, vehicle, 2);
    unsafe { nq_sim_free(h) };
    assert_eq!(c.neural_smc.get("lag_compensation.enabled"), Some(0.0));
    assert_eq!(c.neural_smc.get("delay_compensation.enabled"), Some(1.0));
    assert!(matches!(
        fly("circle_wind_real", vehicle, 300, &off, keep, true),
        Flight::Same(_, n) if n > 0
    ));
}
