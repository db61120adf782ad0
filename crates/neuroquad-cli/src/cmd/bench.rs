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
use neuroquad_sim::eval::files::{check_file_target, write_atomic, write_json_record};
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

/// Repetitions per pair when `--repeat` is not given.
const DEFAULT_REPEAT: u32 = 3;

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
    #[arg(long, default_value_t = DEFAULT_REPEAT, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
    /// Also write the results as JSON to this file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the measurements as a Markdown page (with the filter parts and the
    /// realistic/ideal ratios), stamped with machine, date and commit.
    #[arg(long)]
    pub page: Option<PathBuf>,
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
    let replace = Replace::forced(args.force);
    if let Some(path) = &args.out {
        // Refused before anything is measured, not after.
        check_file_target(path, None, replace)?;
    }
    if let Some(path) = &args.page {
        check_page_target(path, args.force)?;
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
    let mut sims = scenarios
        .iter()
        .map(|s| Ok(Simulation::new(load(&ScenarioSource::from_arg(s), &[])?)?))
        .collect::<Result<Vec<_>>>()?;
    // The parts of each scenario that flies a filter: sensors alone, and each filter kind.
    let mut parts = Vec::new();
    if args.page.is_some() {
        for s in &scenarios {
            let sim = Simulation::new(load(&ScenarioSource::from_arg(s), &[])?)?;
            if !sim.estimator_kind().is_filter() {
                continue;
            }
            for kind in PART_KINDS {
                let set = format!("estimator.kind={kind}");
                let mut sc = load(&ScenarioSource::from_arg(s), &[set])?;
                sc.name = format!("{}.{kind}", sc.name);
                parts.push(Simulation::new(sc)?);
            }
            let (substeps, own) = (
                sim.scenario().plant.substeps,
                sim.scenario().plant.rk4_steps(),
            );
            for n in RK4_STEPS {
                #[allow(clippy::manual_is_multiple_of)]
                if n > substeps || substeps % n != 0 || n == own {
                    continue;
                }
                let set = format!("plant.rk4_substeps={n}");
                let mut sc = load(&ScenarioSource::from_arg(s), &[set])?;
                sc.name = format!("{}.rk4-{n}", sc.name);
                parts.push(Simulation::new(sc)?);
            }
        }
    }
    let n_main = sims.len();
    sims.extend(parts);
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
    let started = Stamp::now();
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
    if let Some(path) = &args.page {
        let main: Vec<&BenchRow> = rows
            .iter()
            .filter(|r| {
                sims[..n_main]
                    .iter()
                    .any(|s| s.scenario().name == r.scenario)
            })
            .collect();
        let page = render_page(
            &started,
            &regenerate(args, path),
            repeat,
            instant_ns,
            &main,
            &rows,
        );
        write_atomic(path, page.as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The estimator kinds of the parts table, in order.
const PART_KINDS: [&str; 3] = ["truth", "ekf", "ekf-horizon"];

/// The `plant.rk4_substeps` of the RK4 table, in order (those that divide a scenario's
/// `plant.substeps`, but the scenario's own).
const RK4_STEPS: [usize; 4] = [10, 5, 2, 1];

/// The realistic built-ins and the ideal ones they extend.
const PAIRS: [(&str, &str); 2] = [
    ("circle_wind_real", "circle_wind"),
    ("rossler_real", "rossler"),
];

/// The first line of a page `--page` writes (what makes it replaceable without `--force`).
const PAGE_STAMP: &str =
    "<!-- Generated by `neuroquad bench --page`: timings of one machine, do not edit. -->";

/// Refuse a page target that is a link, not a regular file, or a file `--page` did not write
/// (unless `force`), before anything is measured.
fn check_page_target(path: &std::path::Path, force: bool) -> Result<()> {
    let refuse = |why: &str| InputError(format!("--page {}: {why}", path.display()));
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e.into()),
    };
    if meta.file_type().is_symlink() {
        return Err(refuse("is a symbolic link: give a new file name").into());
    }
    if !meta.is_file() {
        return Err(refuse("is not a regular file: give a new file name").into());
    }
    let ours = std::fs::read_to_string(path).is_ok_and(|t| t.starts_with(PAGE_STAMP));
    if ours || force {
        Ok(())
    } else {
        Err(refuse(
            "exists and is not a page `neuroquad bench --page` wrote: give a new file name, or add --force",
        )
        .into())
    }
}

/// Where and when the measurement ran.
struct Stamp {
    date: String,
    cpu: String,
    cpus: usize,
    load: String,
    commit: String,
}

impl Stamp {
    fn now() -> Stamp {
        let secs = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
        let info = read("/proc/cpuinfo");
        let cpu = info
            .lines()
            .find(|l| l.starts_with("model name"))
            .and_then(|l| l.split(':').nth(1))
            .map_or("unknown CPU".into(), |s| s.trim().to_string());
        // The machine's, not the thread's affinity (`taskset` pins the measurement to one).
        let cpus = info.lines().filter(|l| l.starts_with("processor")).count();
        let load = read("/proc/loadavg")
            .split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ");
        let commit = std::process::Command::new("git")
            .args(["rev-parse", "--short=12", "HEAD"])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .and_then(|o| String::from_utf8(o.stdout).ok())
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| "unknown".into());
        Stamp {
            date: utc_date(secs),
            cpu,
            cpus: if cpus > 0 {
                cpus
            } else {
                std::thread::available_parallelism().map_or(1, |n| n.get())
            },
            load: if load.is_empty() {
                "unknown".into()
            } else {
                load
            },
            commit,
        }
    }
}

/// `YYYY-MM-DD HH:MM UTC` of a Unix time (the civil calendar from days since 1970).
fn utc_date(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02} UTC",
        rem / 3600,
        (rem % 3600) / 60
    )
}

fn md_opt(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |v| format!("{v:.2}"))
}

/// The command that measures the rows of `args`'s page again, written to `page`: the
/// scenarios, controllers and repetitions the user gave (the defaults when none), so the
/// page's "Regenerate" line is the command that wrote it. `--out` and `--force` change no row
/// and are left out.
fn regenerate(args: &BenchArgs, page: &std::path::Path) -> String {
    let mut words = vec!["target/release/neuroquad".to_string(), "bench".to_string()];
    for s in &args.scenarios {
        words.extend(["--scenario".to_string(), shell_word(s)]);
    }
    for c in &args.controllers {
        words.extend(["--controller".to_string(), shell_word(c)]);
    }
    if args.repeat != DEFAULT_REPEAT {
        words.extend(["--repeat".to_string(), args.repeat.to_string()]);
    }
    words.extend(["--page".to_string(), shell_word(&page.to_string_lossy())]);
    words.join(" ")
}

/// `s` as one word of a POSIX shell command: as it is when it holds only characters no shell
/// treats specially, else in single quotes.
fn shell_word(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The Markdown page of one `bench --page` run.
fn render_page(
    stamp: &Stamp,
    command: &str,
    repeat: usize,
    instant_ns: f64,
    main: &[&BenchRow],
    all: &[BenchRow],
) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{PAGE_STAMP}
"
    );
    let _ = writeln!(
        o,
        "# Speed, measured
"
    );
    let _ = writeln!(
        o,
        "Measured {} on {} ({} logical CPUs, load average {} at the start), commit `{}`, release \
         build, fastest of {repeat} repetition(s) on one thread (`Instant::now()` {instant_ns:.1} ns). \
         Regenerate on your machine with `{command}` (pinned to one core, e.g. under \
         `taskset -c 1`, for steady numbers). `steps/cpu` counts steps per CPU-second of the thread, which waiting for the core does not \
         lower; per-step costs in µs (`plant` = RK4 sub-steps, wind, sensors and on-board filter; \
         `ctrl` = `Controller::step` = `ident` + `law`). How to read them: [speed](speed.md).\n",
        stamp.date, stamp.cpu, stamp.cpus, stamp.load, stamp.commit
    );
    let _ = writeln!(
        o,
        "| scenario | controller | steps | steps/s | steps/cpu | RTF | plant | ctrl | ident | law | other |"
    );
    let _ = writeln!(
        o,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for r in main {
        let _ = writeln!(
            o,
            "| `{}` | `{}` | {}{} | {:.0} | {:.0} | {:.0} | {:.2} | {:.2} | {} | {} | {:.2} |",
            r.scenario,
            r.controller,
            r.steps,
            if r.completed { "" } else { " (stopped early)" },
            r.steps_per_s,
            r.steps_per_cpu_s,
            r.real_time_factor,
            r.plant_us,
            r.controller_us,
            md_opt(r.identifier_us),
            md_opt(r.law_us),
            r.other_us
        );
    }
    let find = |sc: &str, c: &str| all.iter().find(|r| r.scenario == sc && r.controller == c);
    let ratios: Vec<String> = PAIRS
        .iter()
        .flat_map(|(real, ideal)| {
            main.iter()
                .filter(move |r| r.scenario == *real)
                .filter_map(move |r| {
                    let i = find(ideal, &r.controller)?;
                    Some(format!(
                        "| `{real}` / `{ideal}` | `{}` | {:.1} % | {:.1} % |",
                        r.controller,
                        100.0 * r.steps_per_s / i.steps_per_s,
                        100.0 * r.steps_per_cpu_s / i.steps_per_cpu_s
                    ))
                })
        })
        .collect();
    if !ratios.is_empty() {
        let _ = writeln!(
            o,
            "\n## The realistic world against the ideal one\n\nSteps per second of each \
             realistic built-in over its ideal one, same controller, same run:\n"
        );
        let _ = writeln!(o, "| scenarios | controller | steps/s | steps/cpu |");
        let _ = writeln!(o, "| --- | --- | --- | --- |");
        for l in ratios {
            let _ = writeln!(o, "{l}");
        }
    }
    let with_parts: Vec<&&BenchRow> = main
        .iter()
        .filter(|r| find(&format!("{}.truth", r.scenario), &r.controller).is_some())
        .collect();
    if !with_parts.is_empty() {
        let _ = writeln!(
            o,
            "\n## The on-board filter's share\n\nEach scenario that flies a filter, again with \
             `estimator.kind = \"truth\"` (the IMU and mocap sampled, nothing fused) and with each \
             filter kind; `filter` = its CPU time per control step minus the `truth` row's, µs, \
             and per IMU sample:\n"
        );
        let _ = writeln!(
            o,
            "| scenario | controller | kind | steps/cpu | CPU µs per step | filter per step | filter per IMU sample |"
        );
        let _ = writeln!(o, "| --- | --- | --- | --- | --- | --- | --- |");
        for r in with_parts {
            let Some(truth) = find(&format!("{}.truth", r.scenario), &r.controller) else {
                continue;
            };
            for kind in PART_KINDS {
                let Some(p) = find(&format!("{}.{kind}", r.scenario), &r.controller) else {
                    continue;
                };
                // From the CPU clock: the wall-clock split of a loaded machine moves with its load.
                let filter = 1e6 / p.steps_per_cpu_s - 1e6 / truth.steps_per_cpu_s;
                let per_sample = match imu_samples_per_step(&r.scenario) {
                    Some(n) if kind != "truth" => format!("{:.2}", filter / n),
                    _ => "-".into(),
                };
                let _ = writeln!(
                    o,
                    "| `{}` | `{}` | `{kind}` | {:.0} | {:.2} | {} | {} |",
                    r.scenario,
                    r.controller,
                    p.steps_per_cpu_s,
                    1e6 / p.steps_per_cpu_s,
                    if kind == "truth" {
                        "-".into()
                    } else {
                        format!("{filter:.2}")
                    },
                    per_sample
                );
            }
        }
    }
    let coarse: Vec<String> = main
        .iter()
        .flat_map(|r| {
            RK4_STEPS.iter().filter_map(move |n| {
                let p = find(&format!("{}.rk4-{n}", r.scenario), &r.controller)?;
                Some(format!(
                    "| `{}` | `{}` | {n} | {:.0} | {:.2} | {:.2}x |",
                    r.scenario,
                    r.controller,
                    p.steps_per_cpu_s,
                    1e6 / p.steps_per_cpu_s,
                    p.steps_per_cpu_s / r.steps_per_cpu_s
                ))
            })
        })
        .collect();
    if !coarse.is_empty() {
        let _ = writeln!(
            o,
            "\n## rk4: the plant at other RK4 steps\n\nEach scenario that flies a filter, again \
             with `plant.rk4_substeps` RK4 steps a period (one a sub-step, or the sensors on the \
             steps' dense output; accuracy: [integration](integration.md)); `speed-up` = its \
             steps/cpu over the scenario's own:\n"
        );
        let _ = writeln!(
            o,
            "| scenario | controller | `plant.rk4_substeps` | steps/cpu | CPU µs per step | speed-up |"
        );
        let _ = writeln!(o, "| --- | --- | --- | --- | --- | --- |");
        for l in coarse {
            let _ = writeln!(o, "{l}");
        }
    }
    o
}

/// IMU samples per control step of a scenario (by name, as the bench loaded it).
fn imu_samples_per_step(scenario: &str) -> Option<f64> {
    let sim = Simulation::new(load(&ScenarioSource::from_arg(scenario), &[]).ok()?).ok()?;
    let imu = sim.sensors().imu.as_ref()?;
    Some(sim.params().ts / imu.dt)
}
