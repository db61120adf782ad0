//! The ABI's kind table agrees with the simulator's controllers: every name the simulator
//! flies has a kind (and the other way round), a kind's defaults are what the simulator
//! resolves for its name from empty `[controller]` tables (up to the seeded weights), and a
//! controller built through the ABI flies every step, telemetry included, bit for bit like the
//! one the simulator builds.

use core::ffi::c_void;
use neuroquad_ffi::config::NqControllerConfig;
use neuroquad_ffi::controller::*;
use neuroquad_ffi::kind::KINDS;
use neuroquad_ffi::sim::*;
use neuroquad_ffi::types::*;
use neuroquad_ffi::NqStatus;
use neuroquad_sim::controllers::{self, ControllerConfig, ControllerSpec, NAMES};
use neuroquad_sim::scenario::builtin;
use neuroquad_sim::Simulation;

#[test]
fn the_kind_table_is_in_order_and_covers_the_simulators_names() {
    for (i, d) in KINDS.iter().enumerate() {
        assert_eq!(d.kind as usize, i, "{}", d.name_str());
    }
    let abi: Vec<&str> = KINDS.iter().map(|d| d.name_str()).collect();
    assert_eq!(
        abi, NAMES,
        "add the simulator's new controllers to neuroquad-ffi's kind table"
    );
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
        }
    }
}

#[repr(C, align(16))]
struct Mem([u8; NQ_CONTROLLER_CONTEXT_MAX]);

/// Fly `steps` steps of `scenario` with controller `kind` twice: the Rust way (the
/// simulator's own controller) and through the ABI (simulator handle, context from
/// `nq_sim_controller_setup`); every command and telemetry vector must agree bit for bit.
fn same_flight(scenario: &str, kind: u32, steps: usize) {
    let name = KINDS[kind as usize].name_str();
    let mut sc = builtin(scenario).unwrap().unwrap();
    sc.duration_s = steps as f64 * sc.vehicle.ts_s;
    let sim = Simulation::new(sc).unwrap();
    let seed = sim.scenario().seed;
    let mut rust = sim.controller_seeded(Some(name), seed).unwrap();
    let mut ep = sim.episode_seeded(seed);

    let settings = [format!("duration_s={}", steps as f64 * sim.params().ts)];
    let c_settings: Vec<std::ffi::CString> = settings
        .iter()
        .map(|s| std::ffi::CString::new(s.as_str()).unwrap())
        .collect();
    let ptrs: Vec<*const core::ffi::c_char> = c_settings.iter().map(|s| s.as_ptr()).collect();
    let scen = std::ffi::CString::new(scenario).unwrap();
    let mut h: *mut NqSim = core::ptr::null_mut();
    let s = unsafe {
        nq_sim_new(
            1,
            scen.as_ptr(),
            ptrs.as_ptr(),
            ptrs.len(),
            &mut h,
            core::ptr::null_mut(),
            0,
        )
    };
    assert_eq!(s, NqStatus::Ok);
    let mut p = NqParams::from(*sim.params());
    let mut c = NqControllerConfig::core_defaults();
    assert_eq!(
        unsafe { nq_sim_controller_setup(h, kind, seed, &mut p, &mut c) },
        NqStatus::Ok
    );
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
        let cmd = rust.step(&o.state, &o.reference, &o.applied).unwrap();
        let tr = ep.step_command(&cmd, rust.predicted_next()).unwrap();
        rust.telemetry(&mut tel_rust);

        let mut oc = NqObservation::default();
        assert_eq!(unsafe { nq_sim_observe(h, &mut oc) }, NqStatus::Ok);
        let mut out = NqCommand::default();
        let s = unsafe { nq_controller_step(ctx, &oc.state, &oc.reference, &oc.applied, &mut out) };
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

        let bits = |a: &[f64]| a.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let k = tr.k;
        assert_eq!(
            bits(&out.thrusts.thrust),
            bits(&cmd.thrusts.0),
            "{name} k={k}"
        );
        assert_eq!(out.saturated != 0, cmd.saturated, "{name} k={k}");
        assert_eq!(NqState::from(tr.state.body), tc.state, "{name} k={k}");
        assert_eq!(
            bits(&tc.delivered.thrust),
            bits(&tr.delivered.0),
            "{name} k={k}"
        );
        assert_eq!(bits(&tel_c), bits(&tel_rust), "{name} telemetry k={k}");
        flown += 1;
    }
    assert_eq!(flown, steps);
    let mut status = 9;
    assert_eq!(unsafe { nq_sim_status(h, &mut status) }, NqStatus::Ok);
    assert_eq!(status, NqSimStatus::Completed as u32);
    unsafe { nq_sim_free(h) };
}

#[test]
fn every_kind_flies_the_windy_circle_like_the_simulators_controller() {
    // Turbulence, flapping and drag: every input of the controllers moves.
    for kind in 0..nq_controller_kind_count() {
        same_flight("circle_wind", kind, 1500);
    }
}
