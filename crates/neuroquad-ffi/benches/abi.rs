//! One controller step called from Rust directly and through the C ABI
//! (`nq_controller_step`: pointer checks, conversions, `catch_unwind` in this std build),
//! on the same inputs: the first 2000 observations of `rossler`, replayed in order (the
//! controller's state follows the closed loop it was recorded from; it is rebuilt when the
//! replay wraps, in both). `se3-tuned@circle_wind_real` replays `circle_wind_real` (0.05 s lag
//! and one period of delay believed, so the predictor and the lag inversion run; the
//! attitude loop at 10 rad/s, with which it keeps that vehicle); `neural-smc-vehicle` there
//! believes the same lag and delay (delay and lag compensation, training on the delivered
//! thrust, speed terms, reaching laws and rate observer all run).
//!
//! ```text
//! cargo bench -p neuroquad-ffi --bench abi
//! ```

use core::ffi::c_void;
use divan::Bencher;
use neuroquad_ffi::controller::*;
use neuroquad_ffi::sim::config_of;
use neuroquad_ffi::types::*;
use neuroquad_sim::runner::Observation;
use neuroquad_sim::source::{load, ScenarioSource};
use neuroquad_sim::Simulation;

fn main() {
    divan::main();
}

const STEPS: usize = 2000;

/// The cases: a controller name, optionally `@scenario` (default `rossler`).
const CASES: [&str; 6] = [
    "neural-smc",
    "se3",
    "se3-tuned",
    "se3-tuned@circle_wind_real",
    "neural-smc-vehicle",
    "neural-smc-vehicle@circle_wind_real",
];

/// The simulation of a case and its controller's name.
fn simulation(case: &str) -> (Simulation, &str) {
    let (name, scenario) = case.split_once('@').unwrap_or((case, "rossler"));
    // The whole scenario (shortening it would put rossler's payload steps after its end,
    // which is refused); only the first STEPS steps are flown.
    let mut settings = Vec::new();
    if scenario == "circle_wind_real" {
        settings.push("controller.se3_tuned.att_wn_rad_s=10".to_string());
    }
    let sc = load(&ScenarioSource::Builtin(scenario.into()), &settings).unwrap();
    (Simulation::new(sc).unwrap(), name)
}

/// The scenario's observations, flown by the controller `name`.
fn record(sim: &Simulation, name: &str) -> Vec<Observation> {
    let mut c = sim.controller(Some(name)).unwrap();
    let mut ep = sim.episode();
    let mut obs = Vec::with_capacity(STEPS);
    while ep.is_running() && obs.len() < STEPS {
        let o = ep.observation();
        let cmd = c.step(&o.state, &o.reference, &o.applied).unwrap();
        ep.step_command(&cmd, c.predicted_next()).unwrap();
        obs.push(o);
    }
    assert_eq!(obs.len(), STEPS, "{name} flies {STEPS} steps");
    obs
}

#[divan::bench(args = CASES, sample_count = 200, sample_size = 100)]
fn rust(bencher: Bencher, case: &str) {
    let (sim, name) = simulation(case);
    let obs = record(&sim, name);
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

#[divan::bench(args = CASES, sample_count = 200, sample_size = 100)]
fn abi(bencher: Bencher, case: &str) {
    let (sim, name) = simulation(case);
    let obs = record(&sim, name);
    // The simulator's parameters and configuration for this controller (the controller
    // model's parameters, seeded weights, belief), as a C caller gets them from
    // nq_sim_controller_setup.
    let (def, cfg) = config_of(&sim.controller_spec(Some(name)).unwrap()).unwrap();
    let kind = def.kind as u32;
    let params = NqParams::from(sim.controller_model().params);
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
