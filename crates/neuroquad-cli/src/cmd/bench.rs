//! `neuroquad bench`: closed-loop speed of each paper scenario under each controller, output off.
//!
//! For every scenario x controller the loop is flown `repeat` times with
//! [`NullObserver`] (nothing recorded, no files) on the calling thread, and the fastest
//! repetition is reported (the least disturbed by whatever else the machine runs):
//!
//! - **steps/s** and the **real-time factor** (simulated s / wall s) of the runner's loop
//!   (`RunOutcome::wall_s`: setup excluded), and the same rate on the thread's CPU clock
//!   (`CLOCK_THREAD_CPUTIME_ID`), which a loaded machine does not inflate;
//! - the **cost split** per control step: `plant` (RK4 sub-steps + wind) and `controller`
//!   (`Controller::step`) are the runner's own `CostSplit`; `other` is reference, metrics,
//!   telemetry and observer.
//! - The **identifier** share of the controller: `neuroquad-core` has no clock (`no_std`), so it
//!   is measured apart, by replaying the flown trajectory through a fresh copy of the
//!   controller's own [`Identifier`] (built from the controller's resolved configuration:
//!   structure, EKF settings of both neuron groups, learning, the run's initial weights; what
//!   step 1 of `NeuralSmc` does each step: `mix` of the applied thrusts, `Identifier::observe`,
//!   `Rhonn::drift` at the measured state), timed as one block over all steps. `law` is
//!   `controller − identifier`: block control, sliding modes, mixer and the prediction.

use crate::error::InputError;
use anyhow::Result;
use neuroquad_core::mixer::mix;
use neuroquad_core::neural::NeuralSmc;
use neuroquad_core::rhonn::Identifier;
use neuroquad_core::state::{State, Thrusts};
use neuroquad_sim::controllers::NAMES;
use neuroquad_sim::eval::files::{check_file_target, write_json_record};
use neuroquad_sim::eval::folder::Replace;
use neuroquad_sim::runner::{NullObserver, Observer, StepRecord};
use neuroquad_sim::scenario::paper_builtins;
use neuroquad_sim::source::{load, ScenarioSource};
use neuroquad_sim::{ControllerSpec, Simulation};
use serde::Serialize;
use std::hint::black_box;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// The command line of `neuroquad bench`: what to measure.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Scenarios (files or built-in names; default: the paper scenarios). Repeatable.
    #[arg(long = "scenario")]
    pub scenarios: Vec<String>,
    /// Controllers (default: all). Repeatable.
    #[arg(long = "controller")]
    pub controllers: Vec<String>,
    /// Repetitions per pair; the fastest is reported.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
    /// Also write the results as JSON to this file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also replace an existing file that is not a record of this kind. Never a link or a
    /// folder.
    #[arg(long)]
    pub force: bool,
}

/// One scenario x controller measurement.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRow {
    /// Scenario name.
    pub scenario: String,
    /// Controller name.
    pub controller: String,
    /// Control steps flown per repetition.
    pub steps: usize,
    /// Plant RK4 sub-steps per control step.
    pub substeps: usize,
    /// Whether every repetition flew the whole scenario.
    pub completed: bool,
    /// Wall time of the fastest repetition's loop, s.
    pub wall_s: f64,
    /// Thread CPU time of the fastest repetition, s.
    pub cpu_s: f64,
    /// Control steps per wall second.
    pub steps_per_s: f64,
    /// Control steps per CPU second.
    pub steps_per_cpu_s: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Plant (RK4 + wind) per control step, µs.
    pub plant_us: f64,
    /// `Controller::step` per control step, µs.
    pub controller_us: f64,
    /// Identifier share of the controller per step (replayed, see the module docs), µs.
    pub identifier_us: Option<f64>,
    /// Control law = controller − identifier, µs.
    pub law_us: Option<f64>,
    /// Everything else per step (reference, metrics, telemetry, observer), µs.
    pub other_us: f64,
    /// Cost of one `Instant::now()`, ns (the runner reads the clock four times a step).
    pub instant_ns: f64,
}

/// CPU time consumed by the calling thread, s.
fn thread_cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_THREAD_CPUTIME_ID is always supported
    // on Linux. On failure the struct stays zero and the CPU columns read zero.
    unsafe {
        libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts);
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// The cost of one `Instant::now()`, ns.
fn instant_cost_ns() -> f64 {
    let n = 200_000;
    let t0 = Instant::now();
    for _ in 0..n {
        black_box(Instant::now());
    }
    t0.elapsed().as_secs_f64() * 1e9 / n as f64
}

/// Records what the identifier needs to be replayed: the state the controller received and the
/// thrusts it asked for.
#[derive(Default)]
struct Trace {
    states: Vec<State>,
    thrusts: Vec<Thrusts>,
}

impl Observer for Trace {
    fn on_step(&mut self, r: &StepRecord<'_>) {
        self.states.push(*r.estimate);
        self.thrusts.push(*r.requested);
    }
}

/// A fresh copy of the identifier the named controller flies with (its own configuration, as
/// the scenario's `[controller]` tables resolve it), or `None` if it has none.
fn identifier_for(name: &str, sim: &Simulation) -> Result<Option<Identifier>> {
    Ok(match sim.controller_spec(Some(name))? {
        ControllerSpec::NeuralSmc { config, .. } => {
            Some(*NeuralSmc::new(sim.controller_model().params, config).identifier())
        }
        ControllerSpec::Se3 { .. }
        | ControllerSpec::Se3Tuned { .. }
        | ControllerSpec::Indi { .. } => None,
    })
}

/// Seconds per step of the identifier's part of `NeuralSmc::step`, replayed on `trace`.
fn replay_identifier(mut id: Identifier, sim: &Simulation, trace: &Trace, repeat: usize) -> f64 {
    let p = sim.controller_model().params;
    let n = trace.states.len();
    if n == 0 {
        return 0.0;
    }
    let hover = Thrusts::uniform(p.hover_thrust_per_rotor());
    let start = id;
    let mut best = f64::INFINITY;
    for _ in 0..repeat {
        id = start;
        let t0 = Instant::now();
        for k in 0..n {
            // At step k the controller is told the thrusts applied over [k-1, k).
            let applied = if k == 0 {
                &hover
            } else {
                &trace.thrusts[k - 1]
            };
            let x = &trace.states[k];
            let xhat = id.observe(x, &mix(&p, applied));
            let drift = id.net.drift(x, &id.weights);
            black_box((xhat, drift));
        }
        best = best.min(t0.elapsed().as_secs_f64());
    }
    best / n as f64
}

/// Measure one scenario x controller.
fn bench_one(sim: &Simulation, controller: &str, repeat: usize) -> Result<BenchRow> {
    let mut best: Option<(f64, f64, neuroquad_sim::RunOutcome)> = None;
    let mut completed = true;
    for _ in 0..repeat {
        let mut ctrl = sim.controller(Some(controller))?;
        let c0 = thread_cpu_s();
        let outcome = sim.run(ctrl.as_mut(), &mut NullObserver);
        let cpu = thread_cpu_s() - c0;
        completed &= outcome.completed;
        let faster = match &best {
            None => true,
            Some(b) => outcome.wall_s < b.0,
        };
        if faster {
            best = Some((outcome.wall_s, cpu, outcome));
        }
    }
    let (wall, cpu, outcome) = best.expect("at least one repetition");
    let steps = outcome.steps.max(1);
    let per = |s: f64| s * 1e6 / steps as f64;
    let identifier_us = match identifier_for(controller, sim)? {
        Some(id) => {
            let mut trace = Trace::default();
            let mut ctrl = sim.controller(Some(controller))?;
            sim.run(ctrl.as_mut(), &mut trace);
            Some(replay_identifier(id, sim, &trace, repeat) * 1e6)
        }
        None => None,
    };
    let controller_us = per(outcome.cost.controller_s);
    Ok(BenchRow {
        scenario: sim.scenario().name.clone(),
        controller: controller.to_string(),
        steps: outcome.steps,
        substeps: sim.scenario().plant.substeps,
        completed,
        wall_s: wall,
        cpu_s: cpu,
        steps_per_s: outcome.steps as f64 / wall,
        steps_per_cpu_s: outcome.steps as f64 / cpu,
        real_time_factor: outcome.sim_s / wall,
        plant_us: per(outcome.cost.plant_s),
        controller_us,
        identifier_us,
        law_us: identifier_us.map(|i| controller_us - i),
        other_us: per(outcome.cost.other_s),
        instant_ns: 0.0,
    })
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |v| format!("{v:.2}"))
}

/// Run the benchmark and print the table.
pub fn run(args: &BenchArgs) -> Result<ExitCode> {
    let repeat = args.repeat as usize;
    let replace = if args.force {
        Replace::Force
    } else {
        Replace::Owned
    };
    if let Some(path) = &args.out {
        // Refused before anything is measured, not after.
        check_file_target(path, None, replace)?;
    }
    let scenarios: Vec<String> = if args.scenarios.is_empty() {
        paper_builtins().map(|b| b.name.to_string()).collect()
    } else {
        args.scenarios.clone()
    };
    let controllers: Vec<String> = if args.controllers.is_empty() {
        NAMES.iter().map(|s| s.to_string()).collect()
    } else {
        args.controllers.clone()
    };
    for c in &controllers {
        if !NAMES.contains(&c.as_str()) {
            return Err(InputError(format!(
                "unknown controller `{c}` (known: {})",
                NAMES.join(", ")
            ))
            .into());
        }
    }
    let sims = scenarios
        .iter()
        .map(|s| Ok(Simulation::new(load(&ScenarioSource::from_arg(s), &[])?)?))
        .collect::<Result<Vec<_>>>()?;
    let instant_ns = instant_cost_ns();
    println!(
        "{:<12} {:<19} {:>6} {:>9} {:>10} {:>10} {:>8} {:>7} {:>7} {:>7} {:>7} {:>7}",
        "scenario",
        "controller",
        "steps",
        "wall_s",
        "steps/s",
        "steps/cpu",
        "RTF",
        "plant",
        "ctrl",
        "ident",
        "law",
        "other"
    );
    let mut rows = Vec::new();
    for sim in &sims {
        for c in &controllers {
            let mut row = bench_one(sim, c, repeat)?;
            row.instant_ns = instant_ns;
            println!(
                "{:<12} {:<19} {:>6} {:>9.4} {:>10.0} {:>10.0} {:>8.0} {:>7.2} {:>7.2} {:>7} {:>7} {:>7.2}{}",
                row.scenario,
                row.controller,
                row.steps,
                row.wall_s,
                row.steps_per_s,
                row.steps_per_cpu_s,
                row.real_time_factor,
                row.plant_us,
                row.controller_us,
                opt(row.identifier_us),
                opt(row.law_us),
                row.other_us,
                if row.completed { "" } else { "  (stopped early)" }
            );
            rows.push(row);
        }
    }
    println!(
        "per-step costs in µs (plant = RK4 x {} + wind; ctrl = Controller::step = ident + law); Instant::now() {:.1} ns; fastest of {} repetition(s), one thread",
        sims.first().map_or(0, |s| s.scenario().plant.substeps),
        instant_ns,
        repeat
    );
    if let Some(path) = &args.out {
        write_json_record(path, &rows, replace)?;
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
