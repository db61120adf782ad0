//! One run from the command line: the library's run path
//! ([`neuroquad_sim::eval::run::fly`]: `timeseries.csv` streamed, then `summary.json`), then
//! the run's figures from its bounded figure copy, then a status line.

use anyhow::Result;
use neuroquad_plot::figures;
use neuroquad_sim::eval::folder::Replace;
use neuroquad_sim::eval::run::{self, FlownRun, RunFiles};
use neuroquad_sim::runner::Cancel;
use neuroquad_sim::summary::Summary;
use neuroquad_sim::Scenario;
use std::path::Path;
use std::process::ExitCode;

/// Draw the figures of a flown run, if it kept a figure copy.
pub fn draw(run: &FlownRun) -> Result<()> {
    match &run.figure_data {
        Some(data) => Ok(figures::draw(
            &run.dir,
            &run.scenario,
            data,
            run.scenario.output.svg,
        )?),
        None => Ok(()),
    }
}

/// Fly `scenario` with `controller` (or the scenario's own) into `out/<name>/` (replacing
/// what `replace` allows there), draw its figures unless `figures` is false, and print its
/// status line.
///
/// Input errors come back before anything is written. A run that stops early still writes its
/// CSV (the rows it flew), its summary (saying why) and its figures.
pub fn fly(
    scenario: Scenario,
    controller: Option<&str>,
    out: &Path,
    figures: bool,
    replace: Replace,
) -> Result<Summary> {
    let dir = out.join(&scenario.name);
    let files = RunFiles {
        timeseries: true,
        figure_data: figures,
    };
    let flown = run::fly_with(scenario, controller, &dir, files, replace, &Cancel::NEVER)?;
    // The figures go into the staged folder; the commit then swaps the whole set into place.
    draw(&flown)?;
    let summary = flown.commit()?;
    let status = if summary.completed {
        "completed".to_string()
    } else {
        format!("FAILED: {}", summary.error.as_deref().unwrap_or("?"))
    };
    println!(
        "{:<12} {:<12} pos_rmse_m {:.4}  pos_max_err_m {:.4}  yaw_rmse_deg {:.3}  thrust [{:.2}, {:.2}] N  {} steps in {:.2} s  {}  -> {}",
        summary.scenario,
        summary.controller,
        summary.pos_rmse_m,
        summary.pos_max_err_m,
        summary.yaw_rmse_deg,
        summary.thrust_min_n,
        summary.thrust_max_n,
        summary.steps,
        summary.wall_s,
        status,
        dir.display()
    );
    Ok(summary)
}

/// 0 when every run completed, 1 otherwise.
pub fn exit_code(done: &[Summary]) -> ExitCode {
    if done.iter().all(|s| s.completed) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
