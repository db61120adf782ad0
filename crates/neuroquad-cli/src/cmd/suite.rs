//! `neuroquad suite [--controller NAME ...] [--suite DIR] [--out DIR] [--set KEY=VALUE ...] [--force]`:
//! every controller (default: all) on every scenario of the benchmark suite (default
//! `scenarios/suite/`), one score table per controller ([`neuroquad_sim::eval::suite`]):
//! completed, `pos_rmse_m`, `pos_max_err_m`, `thrust_step_mean_n` and the geometric-mean RMSE
//! ratio to `se3-tuned` (which always flies), with an overview of the worst ratio and the thrust
//! step's geometric mean and maximum. The tables are printed and written to
//! `OUT/suite.md`, `OUT/suite.csv` and `OUT/suite.json`; `OUT` is written as a unit
//! ([`neuroquad_sim::eval::folder`]). A run that stops early is a result (its row says so).

use crate::error;
use anyhow::Result;
use neuroquad_sim::eval::folder::{check_output, Kind, Replace, Staging};
use neuroquad_sim::eval::suite;
use std::path::PathBuf;
use std::process::ExitCode;

/// The command line of `neuroquad suite`.
#[derive(clap::Args)]
pub struct SuiteArgs {
    /// Controller, repeatable (default: all; `se3-tuned` is added as the baseline).
    #[arg(long = "controller", value_name = "NAME")]
    pub controllers: Vec<String>,
    /// The suite folder: every `*.toml` in it, in file-name order.
    #[arg(long, default_value = suite::SUITE_DIR)]
    pub suite: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/suite")]
    pub out: PathBuf,
    /// Set a scenario key on every scenario, repeatable (e.g. `--set duration_s=20`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Also replace an output folder that holds no `.neuroquad` marker (one an earlier
    /// version of neuroquad wrote). Never a file, a link, an input, the current folder or
    /// one above it.
    #[arg(long)]
    pub force: bool,
}

/// `neuroquad suite`.
pub fn run(args: SuiteArgs) -> Result<ExitCode> {
    // Every input is checked before anything flies or is written.
    let controllers = suite::controllers(&args.controllers)?;
    let scenarios = suite::load_suite(&args.suite, &args.set)?;
    // The output folder is claimed before anything flies: a refused `--out` costs nothing.
    let replace = Replace::forced(args.force);
    error::flag(
        "--out",
        check_output(
            &args.out,
            Kind::Suite,
            replace,
            std::slice::from_ref(&args.suite),
        ),
    )?;
    let staging = Staging::create_as(&args.out, Some(Kind::Suite), replace)?;
    eprintln!(
        "suite: {} scenario(s) x {} controller(s) on {} thread(s) -> {}",
        scenarios.len(),
        controllers.len(),
        rayon::current_num_threads(),
        args.out.display()
    );
    let results = suite::fly(&scenarios, &controllers)?;
    let scores = suite::scores(&results);
    let md = suite::write(staging.dir(), &scores)?;
    staging.commit()?;
    print!("{md}");
    Ok(ExitCode::SUCCESS)
}
