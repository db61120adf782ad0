//! `neuroquad check SCENARIO [--controller NAME] [--set KEY=VALUE ...]`: everything `run` does
//! before the first step (load, overrides, every range, the controller, the reference's
//! streaming pass, the plant), without flying or writing: exit 0 and one line, or exit 2 with
//! the message naming the key.

use anyhow::Result;
use neuroquad_sim::source::{load, ScenarioSource};
use neuroquad_sim::Simulation;
use std::process::ExitCode;

/// The command line of `neuroquad check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// Scenario file, or the name of a built-in scenario.
    pub scenario: String,
    /// Controller to check (default: the scenario's own).
    #[arg(long)]
    pub controller: Option<String>,
    /// Set a scenario key before validation (repeatable), as `run --set`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `neuroquad check`.
pub fn run(args: CheckArgs) -> Result<ExitCode> {
    let sc = load(&ScenarioSource::from_arg(&args.scenario), &args.set)?;
    let name = sc.name.clone();
    let sim = Simulation::new(sc)?;
    let ctrl = sim.controller_name(args.controller.as_deref()).to_string();
    neuroquad_sim::eval::run::check_controller(&ctrl, "--controller")?;
    sim.controller(Some(&ctrl))?;
    println!("{name}: valid ({} steps, controller {ctrl})", sim.steps());
    Ok(ExitCode::SUCCESS)
}
