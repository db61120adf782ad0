//! `neuroquad compare [SCENARIO ...] [--controller NAME ...] [--out DIR] [--set KEY=VALUE ...]
//! [--summaries-only]`: every controller on every scenario (defaults: all controllers on the
//! built-ins), each a full run through the one run path, and the tables of their results
//! ([`neuroquad_sim::eval::compare`]). The book's comparison tables (`docs/src/results/`) are the
//! first table of this command's `comparison.md`.
//!
//! Each pair is written to `OUT/<scenario>/<controller>/` (`timeseries.csv`, `summary.json` and
//! the run's figures, as `neuroquad run` writes them, so any cell of the table can be inspected;
//! `--summaries-only` keeps just `summary.json`, which is much smaller for the 80 000-step
//! `rossler`). `OUT/comparison.md` (also printed) and `OUT/comparison.csv` hold the tables;
//! `OUT/figures/<scenario>/<metric>.png` is a bar chart of each headline metric, one bar per
//! controller (one chart per scenario keeps the labels legible).
//!
//! `OUT` is written as a unit ([`neuroquad_sim::eval::folder`]). A run that stops early is a result (its row says so), not a failure of the command: compare
//! exits 0 once everything is written.

use crate::error;
use crate::flight;
use crate::summary_figures;
use anyhow::Result;
use neuroquad_sim::eval::compare;
use neuroquad_sim::eval::folder::{check_output, file_inputs, Kind, Replace, Staging};
use neuroquad_sim::eval::run::{FlownRun, RunFiles};
use std::path::PathBuf;
use std::process::ExitCode;

/// The command line of `neuroquad compare`.
#[derive(clap::Args)]
pub struct CompareArgs {
    /// Scenario files or built-in names (default: the built-ins).
    pub scenarios: Vec<String>,
    /// Controller, repeatable (default: all).
    #[arg(long = "controller", value_name = "NAME")]
    pub controllers: Vec<String>,
    /// Output folder.
    #[arg(long, default_value = "out/compare")]
    pub out: PathBuf,
    /// Set a scenario key on every scenario, repeatable (e.g. `--set duration_s=60`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Write only summary.json per run (no timeseries.csv, no per-run figures).
    #[arg(long)]
    pub summaries_only: bool,
    /// Also replace an output folder that holds no `.neuroquad` marker (one an earlier
    /// version of neuroquad wrote). Never a file, a link, an input, the current folder or
    /// one above it.
    #[arg(long)]
    pub force: bool,
}

/// `neuroquad compare`.
pub fn run(args: CompareArgs) -> Result<ExitCode> {
    // Every input is checked before anything flies or is written.
    let controllers = compare::controllers(&args.controllers)?;
    let scenarios = compare::load_scenarios(&args.scenarios, &args.set)?;
    let pairs = compare::pairs(&scenarios, &controllers);
    let replace = Replace::forced(args.force);
    // Only a comparison's own folder is replaced: never a sweep's, a run's, a user's.
    error::flag(
        "--out",
        check_output(
            &args.out,
            Kind::Compare,
            replace,
            &file_inputs(args.scenarios.iter().map(String::as_str)),
        ),
    )?;
    eprintln!(
        "compare: {} scenario(s) x {} controller(s) on {} thread(s) -> {}",
        scenarios.len(),
        controllers.len(),
        rayon::current_num_threads(),
        args.out.display()
    );
    let files = if args.summaries_only {
        RunFiles::SUMMARY_ONLY
    } else {
        RunFiles::default()
    };
    let each = |run: &FlownRun| -> Result<()> {
        flight::draw(run)?;
        let s = &run.summary;
        eprintln!(
            "  {:<12} {:<20} pos_rmse_m {:.4}  {}",
            s.scenario,
            s.controller,
            s.pos_rmse_m,
            if s.completed { "completed" } else { "FAILED" }
        );
        Ok(())
    };
    // OUT is written as a unit: the pairs, the tables and the charts of this comparison, or
    // the previous comparison untouched (no stale pair folder of an earlier, larger one).
    let staging = Staging::create_as(&args.out, Some(Kind::Compare), replace)?;
    let results = compare::fly_pairs(&pairs, staging.dir(), files, &each)?;
    let md = compare::write_tables(staging.dir(), &results)?;
    summary_figures::compare(staging.dir(), &scenarios, &results)?;
    staging.commit()?;
    print!("{md}");
    Ok(ExitCode::SUCCESS)
}
