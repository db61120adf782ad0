//! `neuroquad run SCENARIO [--out DIR] [--controller NAME] [--seed N] [--no-figures]
//! [--set KEY=VALUE ...]`: fly one scenario into `DIR/<scenario>/`.

use crate::error;
use crate::flight;
use anyhow::Result;
use neuroquad_sim::eval::folder::{check_output, file_inputs, Kind, Replace};
use neuroquad_sim::source::{load, ScenarioSource};
use std::path::PathBuf;
use std::process::ExitCode;

/// The command line of `neuroquad run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Scenario file, or the name of a built-in scenario (see `neuroquad scenarios`).
    pub scenario: String,
    /// Output folder; the run writes into `OUT/<scenario>/`.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Controller to fly (overrides the scenario's `[controller] name`): neural-smc-vehicle
    /// (the default), neural-smc, neural-smc-literal, nominal-smc, se3, se3-tuned or indi.
    #[arg(long)]
    pub controller: Option<String>,
    /// Seed (overrides the scenario's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Also replace an output folder that holds no `.neuroquad` marker (one an earlier
    /// version of neuroquad wrote). Never a file, a link, an input, the current folder or
    /// one above it.
    #[arg(long)]
    pub force: bool,
    /// Set a scenario key before validation, e.g. `--set plant.cd=0.08` or
    /// `--set events[0].mass_scale=1.4` (repeatable; how a sweep row is replayed).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `neuroquad run`.
pub fn run(args: RunArgs) -> Result<ExitCode> {
    let mut sc = load(&ScenarioSource::from_arg(&args.scenario), &args.set)?;
    if let Some(s) = args.seed {
        sc.seed = s;
    }
    let replace = Replace::forced(args.force);
    error::flag(
        "--out",
        check_output(
            &args.out.join(&sc.name),
            Kind::Run,
            replace,
            &file_inputs([args.scenario.as_str()]),
        ),
    )?;
    let summary = flight::fly(
        sc,
        args.controller.as_deref(),
        &args.out,
        !args.no_figures,
        replace,
    )?;
    Ok(flight::exit_code(&[summary]))
}
