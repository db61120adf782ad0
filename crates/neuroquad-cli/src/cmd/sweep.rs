//! `neuroquad sweep SCENARIO --runs N [--vary KEY=LO..HI | KEY=A,B,C ...] [--controller NAME ...]
//! [--set KEY=VALUE ...] [--seed S] [--shard I/N|auto] [--resume] [--spec FILE] [--out DIR]
//! [--no-figures]`:
//! a Monte-Carlo sweep (the method, the files and their guarantees are documented in
//! [`neuroquad_sim::eval::sweep`]). This command parses the flags, drives a progress bar on a
//! terminal, draws the figures (`figures/dist_<metric>.png`, `figures/<metric>_vs_<key>.png`)
//! and prints the per-controller overview. Rows are journalled as they finish and the folder is
//! swapped in as a unit ([`neuroquad_sim::eval::sweep::durable`]).

use crate::console;
use crate::error;
use crate::summary_figures;
use anyhow::Result;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use neuroquad_sim::eval::folder::{check_output, file_inputs, Kind, Replace};
use neuroquad_sim::eval::sweep::scheduler::shard_for_env;
use neuroquad_sim::eval::sweep::{self, Plan, Shard, SweepSpec};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The command line of `neuroquad sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// Scenario file or built-in name (optional with --spec).
    pub scenario: Option<String>,
    /// A sweep spec file (TOML: scenario, runs, seed, controllers, set, vary).
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Number of runs.
    #[arg(long)]
    pub runs: Option<usize>,
    /// Vary a key: `KEY=LO..HI` (uniform) or `KEY=A,B,C` (one of the values), repeatable.
    #[arg(long, value_name = "KEY=SPEC")]
    pub vary: Vec<String>,
    /// Controller to fly, repeatable (default: the scenario's own).
    #[arg(long = "controller", value_name = "NAME")]
    pub controllers: Vec<String>,
    /// Set a scenario key for every run, repeatable (e.g. `--set duration_s=60`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Sweep seed (default: the scenario's seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder (default: `out/sweep/<scenario>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Fly only shard I of N: the runs with index % N == I. `auto` reads I and N from the
    /// scheduler's array-job variables (Slurm, Kubernetes Indexed Job, AWS Batch), or, for a
    /// task resubmitted on its own, from the shard its output folder records (see
    /// `neuroquad_sim::eval::sweep::scheduler`).
    #[arg(long, value_name = "I/N|auto")]
    pub shard: Option<String>,
    /// Continue an interrupted sweep from its journal (`.NAME.journal` beside the output
    /// folder): only the runs it lacks are flown; the files equal an uninterrupted sweep's.
    #[arg(long)]
    pub resume: bool,
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Also replace an output folder that holds no `.neuroquad` marker (one an earlier
    /// version of neuroquad wrote). Never a file, a link, an input, the current folder or
    /// one above it.
    #[arg(long)]
    pub force: bool,
}

/// `neuroquad sweep`.
pub fn run(args: SweepArgs) -> Result<ExitCode> {
    let file = match &args.spec {
        Some(p) => SweepSpec::from_file(p)?,
        None => SweepSpec::default(),
    };
    let spec = file.overlay(SweepSpec {
        scenario: args.scenario,
        runs: args.runs,
        seed: args.seed,
        controllers: args.controllers,
        set: args.set,
        vary: args.vary,
    });
    let plan = Plan::new(&spec)?;
    let def = plan.definition();
    let out = args
        .out
        .unwrap_or_else(|| Path::new("out").join("sweep").join(&def.scenario));
    let shard = match args.shard.as_deref() {
        None => None,
        Some("auto") => {
            let (shard, note) = shard_for_env(&out, def)?;
            if let Some(note) = note {
                eprintln!("--shard auto: {note}");
            }
            Some(shard)
        }
        Some(s) => Some(Shard::parse(s)?),
    };
    // The spec and scenario files are inputs: a sweep's folder never holds them.
    let mut inputs = file_inputs(spec.scenario.as_deref());
    inputs.extend(args.spec.clone());
    let replace = Replace::forced(args.force);
    error::flag("--out", check_output(&out, Kind::Sweep, replace, &inputs))?;
    let runs = shard.map_or(def.runs, |s| s.indices(def.runs).len());
    let threads = rayon::current_num_threads();
    eprintln!(
        "sweep {}: {} runs x {} controller(s){} on {threads} thread(s) -> {}",
        def.scenario,
        runs,
        def.controllers.len(),
        shard
            .map(|s| format!(" (shard {}/{} of {})", s.index, s.count, def.runs))
            .unwrap_or_default(),
        out.display()
    );
    let wall = Instant::now();
    let pb = progress_bar(
        (runs * def.controllers.len()) as u64,
        std::io::stderr().is_terminal(),
    );
    let flown = sweep::fly_with(&plan, &out, shard, args.resume, replace, &|| pb.inc(1))?;
    pb.finish_and_clear();
    if flown.resumed > 0 {
        eprintln!(
            "resumed: {} row(s) from the journal, {} flown now",
            flown.resumed,
            flown.rows.len() - flown.resumed
        );
    }
    if !args.no_figures {
        summary_figures::sweep(flown.dir(), def, &flown.rows)?;
    }
    let rows = flown.rows.clone();
    flown.commit(wall.elapsed().as_secs_f64())?;
    console::sweep_overview(def, &rows);
    println!(
        "replay one row: {}   ({:.1} s in all)",
        def.replay,
        wall.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// A bar on a terminal, nothing otherwise (logs stay clean).
fn progress_bar(len: u64, visible: bool) -> ProgressBar {
    let pb = ProgressBar::new(len);
    if visible {
        pb.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} runs  eta {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
    } else {
        pb.set_draw_target(ProgressDrawTarget::hidden());
    }
    pb
}
