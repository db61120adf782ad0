//! `neuroquad`: run scenarios, reproduce the paper's experiments, sweep, merge and compare.
//!
//! Exit codes: 0 success, 1 a run failed or an I/O error, 2 bad input (a scenario file, a flag).

mod bench;
mod compare;
mod figures;
mod fly;
mod output;
mod plot;
mod stats;
mod sweep;

use anyhow::Result;
use clap::{Parser, Subcommand};
use neuroquad_sim::scenario::{builtin, Scenario, BUILTINS};
use neuroquad_sim::ConfigError;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "neuroquad",
    version,
    about = "Quadrotor simulation and neural sliding-mode control (reproducing 'Quadrotor novel model for trajectory tracking using neural sliding modes in discrete-time')"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fly one scenario (a TOML file or a built-in name) and write its outputs.
    Run {
        /// Scenario file, or the name of a built-in scenario (see `neuroquad scenarios`).
        scenario: String,
        /// Output folder; the run writes into OUT/<scenario>/.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Controller to fly (overrides the scenario's `[controller] name`): neural-smc,
        /// neural-smc-literal, nominal-smc or se3.
        #[arg(long)]
        controller: Option<String>,
        /// Seed (overrides the scenario's `seed`).
        #[arg(long)]
        seed: Option<u64>,
        /// Skip the figures.
        #[arg(long)]
        no_figures: bool,
        /// Set a scenario key before validation, e.g. `--set plant.cd=0.08` or
        /// `--set events[0].mass_scale=1.4` (repeatable; how a sweep row is replayed).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Fly both of the paper's experiments (rossler, circle_wind) and draw their figures.
    Reproduce {
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Controller to fly (default: each scenario's own).
        #[arg(long)]
        controller: Option<String>,
    },
    /// List the built-in scenarios, one a line.
    Scenarios,
    /// Closed-loop speed with output off: steps/s, real-time factor and cost split for each
    /// scenario x controller (one thread).
    Bench {
        /// Scenarios (files or built-in names; default: the paper scenarios). Repeatable.
        #[arg(long = "scenario")]
        scenarios: Vec<String>,
        /// Controllers (default: all). Repeatable.
        #[arg(long = "controller")]
        controllers: Vec<String>,
        /// Repetitions per pair; the fastest is reported.
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
        repeat: u32,
        /// Also write the results as JSON to this file.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Monte-Carlo sweep: fly N runs with sampled scenario keys, for one or more controllers.
    Sweep(sweep::SweepArgs),
    /// Join sweep shards into the files one machine would have written.
    Merge {
        /// The shard folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder (default: out/sweep/<scenario>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Skip the figures.
        #[arg(long)]
        no_figures: bool,
    },
    /// Every controller on every scenario: a Markdown table, a CSV and bar charts.
    Compare {
        /// Scenario files or built-in names (default: the built-ins).
        scenarios: Vec<String>,
        /// Controller, repeatable (default: all).
        #[arg(long = "controller", value_name = "NAME")]
        controllers: Vec<String>,
        /// Output folder.
        #[arg(long, default_value = "out/compare")]
        out: PathBuf,
        /// Set a scenario key on every scenario, repeatable (e.g. `--set duration_s=60`).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Write only summary.json per run (no timeseries.csv, no per-run figures).
        #[arg(long)]
        summaries_only: bool,
    },
}

/// Bad input: reported with exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

impl From<ConfigError> for InputError {
    fn from(e: ConfigError) -> Self {
        InputError(e.to_string())
    }
}

/// Load a scenario from a file path or a built-in name.
pub fn load_scenario(arg: &str) -> Result<Scenario> {
    let path = Path::new(arg);
    if path.is_dir() {
        return Err(InputError(format!(
            "scenario `{arg}` is a directory, not a scenario file"
        ))
        .into());
    }
    if path.is_file() {
        let text = std::fs::read_to_string(path)
            .map_err(|e| InputError(format!("{}: {e}", path.display())))?;
        return Scenario::from_toml(&text)
            .map_err(|e| InputError(format!("{}: {e}", path.display())).into());
    }
    match builtin(arg) {
        Some(s) => Ok(s.map_err(InputError::from)?),
        None => {
            Err(InputError(format!(
            "scenario `{arg}`: no such file, and no built-in scenario of that name (built-ins: {})",
            BUILTINS.iter().map(|b| b.name).collect::<Vec<_>>().join(", ")
        ))
            .into())
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<InputError>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

fn dispatch(cmd: Command) -> Result<ExitCode> {
    match cmd {
        Command::Run {
            scenario,
            out,
            controller,
            seed,
            no_figures,
            set,
        } => {
            let mut sc = if set.is_empty() {
                load_scenario(&scenario)?
            } else {
                let mut v = sweep::load_scenario_value(&scenario)?;
                sweep::apply_settings(&mut v, &set)?;
                Scenario::from_value(v).map_err(|e| InputError(format!("{scenario}: {e}")))?
            };
            if let Some(s) = seed {
                sc.seed = s;
            }
            let opts = fly::Options {
                figures: !no_figures,
            };
            let summary = fly::fly(sc, controller.as_deref(), &out, &opts)?;
            Ok(fly::exit_code(&[summary]))
        }
        Command::Reproduce { out, controller } => {
            let mut done = Vec::new();
            for b in BUILTINS.iter() {
                let sc = Scenario::from_toml(b.toml).map_err(InputError::from)?;
                done.push(fly::fly(
                    sc,
                    controller.as_deref(),
                    &out,
                    &fly::Options { figures: true },
                )?);
            }
            Ok(fly::exit_code(&done))
        }
        Command::Bench {
            scenarios,
            controllers,
            repeat,
            out,
        } => bench::run(&bench::Args {
            scenarios,
            controllers,
            repeat: repeat as usize,
            out,
        }),
        Command::Scenarios => {
            for b in BUILTINS.iter() {
                let desc = Scenario::from_toml(b.toml)
                    .map(|s| s.description)
                    .unwrap_or_else(|e| format!("(invalid: {e})"));
                println!("{}\t{}", b.name, desc);
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Sweep(args) => sweep::sweep(args),
        Command::Merge {
            dirs,
            out,
            no_figures,
        } => sweep::merge(&dirs, out, no_figures),
        Command::Compare {
            scenarios,
            controllers,
            out,
            set,
            summaries_only,
        } => compare::compare(&scenarios, &controllers, &out, &set, summaries_only),
    }
}
