//! `neuroquad reproduce [--out DIR] [--controller NAME]`: both of the paper's experiments
//! (`rossler`, Figs. 6-8; `circle_wind`, Figs. 9-11) with their figures.

use crate::flight;
use anyhow::Result;
use neuroquad_sim::eval::folder::Replace;
use neuroquad_sim::scenario::paper_builtins;
use neuroquad_sim::source::{load, ScenarioSource};
use std::path::PathBuf;
use std::process::ExitCode;

/// The command line of `neuroquad reproduce`.
#[derive(clap::Args)]
pub struct ReproduceArgs {
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Controller to fly (default: each scenario's own).
    #[arg(long)]
    pub controller: Option<String>,
    /// Also replace an output folder that holds no `.neuroquad` marker (one an earlier
    /// version of neuroquad wrote). Never a file, a link, an input, the current folder or
    /// one above it.
    #[arg(long)]
    pub force: bool,
}

/// `neuroquad reproduce`.
pub fn run(args: ReproduceArgs) -> Result<ExitCode> {
    // Every input is checked before anything flies or is written.
    let scenarios = paper_builtins()
        .map(|b| load(&ScenarioSource::Builtin(b.name.into()), &[]))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(c) = &args.controller {
        neuroquad_sim::eval::run::check_controller(c, "--controller")?;
    }
    let mut done = Vec::new();
    for sc in scenarios {
        done.push(flight::fly(
            sc,
            args.controller.as_deref(),
            &args.out,
            true,
            Replace::forced(args.force),
        )?);
    }
    Ok(flight::exit_code(&done))
}
