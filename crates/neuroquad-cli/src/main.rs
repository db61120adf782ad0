//! `neuroquad`: run scenarios, reproduce the paper's experiments, sweep, merge, compare, score
//! the benchmark suite and benchmark. This file is the command line; each command is a module of [`cmd`] that turns
//! its arguments into calls of the evaluation library (`neuroquad_sim::eval`).
//!
//! Exit codes: 0 success, 1 a run failed or an I/O error, 2 bad input (a scenario file, a flag;
//! the message names the key and nothing is written). [`error`] tells them apart.
//!
//! Modules, each using only those listed after it: `cmd` (the commands), `flight` (one run:
//! the library's run path, figures, status line), `console` (printed overviews), `figures`
//! (a run's figures), `summary_figures` (sweep and comparison figures), `plot` (drawing),
//! `error`.

mod cmd;
mod console;
mod error;
mod flight;
mod summary_figures;

use clap::{Parser, Subcommand};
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
    Run(cmd::run::RunArgs),
    /// Fly both of the paper's experiments (rossler, circle_wind) and draw their figures.
    Reproduce(cmd::reproduce::ReproduceArgs),
    /// List the built-in scenarios, one a line.
    Scenarios,
    /// Validate a scenario (and overrides) as `run` would, without flying or writing.
    Check(cmd::check::CheckArgs),
    /// Closed-loop speed with output off: steps/s, real-time factor and cost split for each
    /// scenario x controller (one thread).
    Bench(cmd::bench::BenchArgs),
    /// Monte-Carlo sweep: fly N runs with sampled scenario keys, for one or more controllers.
    Sweep(cmd::sweep::SweepArgs),
    /// Join sweep shards into the files one machine would have written.
    Merge(cmd::merge::MergeArgs),
    /// Every controller on every scenario: a Markdown table, a CSV and bar charts.
    Compare(cmd::compare::CompareArgs),
    /// The realistic benchmark suite: every controller on every suite scenario, one score
    /// table per controller with its geometric-mean RMSE ratio to se3-tuned.
    Suite(cmd::suite::SuiteArgs),
    /// Tune a controller's keys on a training set (seeded Nelder-Mead) and write the record.
    Tune(cmd::tune::TuneArgs),
    /// Robustness frontier: each controller swept along one axis of the world at a time
    /// (failure rate and p95 position RMSE against each axis).
    Frontier(cmd::frontier::FrontierArgs),
    /// The book's result pages from the experiment files (experiments/*.toml); --check
    /// compares instead of writing.
    Report(cmd::report::ReportArgs),
}

fn main() -> ExitCode {
    // A closed stdout (`neuroquad bench | head`) ends the process quietly, as for any Unix
    // filter, instead of panicking in `println!`.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let done = match cli.command {
        Command::Run(a) => cmd::run::run(a),
        Command::Reproduce(a) => cmd::reproduce::run(a),
        Command::Scenarios => cmd::scenarios::run(),
        Command::Check(a) => cmd::check::run(a),
        Command::Bench(a) => cmd::bench::run(&a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::Merge(a) => cmd::merge::run(a),
        Command::Compare(a) => cmd::compare::run(a),
        Command::Suite(a) => cmd::suite::run(a),
        Command::Tune(a) => cmd::tune::run(a),
        Command::Frontier(a) => cmd::frontier::run(a),
        Command::Report(a) => cmd::report::run(a),
    };
    done.unwrap_or_else(|e| {
        eprintln!("error: {e:#}");
        error::exit_code(&e)
    })
}
