//! One controller step called from Rust directly and through the C ABI
//! (`nq_controller_step`: pointer checks, conversions, `catch_unwind` in this std build),
//! on the same inputs: the first 2000 observations of `rossler`, replayed in order (the
//! controller's state follows the closed loop it was recorded from; it is rebuilt when the
//! replay wraps, in both).
//!
//! ```text
//! cargo bench -p neuroquad-ffi --bench abi
//! ```

use core::ffi::c_void;
use divan::Bencher;
use neuroquad_ffi::config::NqControllerConfig;
use neuroquad_ffi::controller::*;
use neuroquad_ffi::kind::KINDS;
use neuroquad_ffi::types::*;
use neuroquad_sim::runner::Observation;
use neuroquad_sim::scenario::builtin;
use neuroquad_sim::Simulation;

fn main() {
    divan::main();
}

const STEPS: usize = 2000;

/// The scenario, its observations, and the name of the controller that flew them.
fn record(name: &str) -> (Simulation, Vec<Observation>) {
    let mut sc = builtin("rossler").unwrap().unwrap();
    sc.duration_s = STEPS as f64 * sc.vehicle.ts_s;
    let sim = Simulation::new(sc).unwrap();
    let mut c = sim.controller(Some(name)).unwrap();
    let mut ep = sim.episode();
    let mut obs = Vec::with_capacity(STEPS);
    while ep.is_running() {
        let o = ep.observation();
        let cmd = c.step(&o.state, &o.reference, &o.applied).unwrap();
        ep.step_command(&cmd, c.predicted_next()).unwrap();
        obs.push(o);
    }
    (sim, obs)
}

#[divan::bench(args = ["neural-smc", "se3"], sample_count = 200, sample_size = 100)]
fn rust(bencher: Bencher, name: &str) {
    let (sim, obs) = record(name);
    let mut c = sim.controller(Some(name)).unwrap();
    let mut k = 0;
    bencher.bench_local(|| {
        if k == obs.len() {
            k = 0;
            c = sim.controller(Some(name)).unwrap();
        }
        let o = &obs[k];
        k += 1;
        divan::black_box(c.step(&o.state, &o.reference, &o.applied).unwrap())
    });
}

#[repr(C, align(16))]
struct Mem([u8; NQ_CONTROLLER_CONTEXT_MAX]);

#[divan::bench(args = ["neural-smc", "se3"], sample_count = 200, sample_size = 100)]
fn abi(bencher: Bencher, name: &str) {
    let (sim, obs) = record(name);
    let kind = KINDS.iter().find(|d| d.name_str() == name).unwrap().kind as u32;
    // The simulator's configuration for this controller (seeded weights), as a C caller
    // gets it from nq_sim_controller_setup.
    let spec = sim.controller_spec(Some(name)).unwrap();
    let mut cfg = NqControllerConfig::core_defaults();
    unsafe { nq_controller_config_default(kind, &mut cfg) };
    if let neuroquad_sim::ControllerSpec::NeuralSmc { config, .. } = spec {
        cfg.neural_smc = config.into();
    }
    let params = NqParams::from(*sim.params());
    let mut mem = Box::new(Mem([0; NQ_CONTROLLER_CONTEXT_MAX]));
    let m: *mut c_void = mem.0.as_mut_ptr().cast();
    let ctx: *mut NqController = m.cast();
    let init = || unsafe { nq_controller_init(m, NQ_CONTROLLER_CONTEXT_MAX, kind, &params, &cfg) };
    assert_eq!(init(), neuroquad_ffi::NqStatus::Ok);
    let obs: Vec<(NqState, NqRefWindow, NqThrusts)> = obs
        .iter()
        .map(|o| (o.state.into(), o.reference.into(), o.applied.into()))
        .collect();
    let mut out = NqCommand::default();
    let mut k = 0;
    bencher.bench_local(|| {
        if k == obs.len() {
            k = 0;
            init();
        }
        let (x, r, a) = &obs[k];
        k += 1;
        let s = unsafe { nq_controller_step(ctx, x, r, a, &mut out) };
        divan::black_box((s, &out));
    });
}
