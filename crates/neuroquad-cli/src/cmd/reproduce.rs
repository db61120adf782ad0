//! `neuroquad reproduce [--out DIR] [--controller NAME]`: both of the paper's experiments
//! (`rossler`, Figs. 6-8; `circle_wind`, Figs. 9-11) with their figures.

use crate::flight;
use anyhow::Result;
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
        )?);
    }
    Ok(flight::exit_code(&done))
}
