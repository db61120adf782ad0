//! Fly one scenario and write its folder: `timeseries.csv`, `summary.json`, figures.

use crate::figures;
use crate::output::{write_atomic, write_json, Recorder};
use crate::InputError;
use anyhow::Result;
use neuroquad_sim::summary::Summary;
use neuroquad_sim::{Scenario, Simulation};
use std::path::Path;
use std::process::ExitCode;

/// What to write besides `summary.json`.
pub struct Options {
    /// Draw the figures (the scenario's `[output] figures` can also turn them off).
    pub figures: bool,
}

/// Fly `scenario` with `controller` (or the scenario's own) and write `out/<name>/`.
///
/// Input errors come back before anything is written. A run that stops early still writes its
/// CSV (the rows it flew), its figures and a summary that says why.
pub fn fly(
    scenario: Scenario,
    controller: Option<&str>,
    out: &Path,
    opts: &Options,
) -> Result<Summary> {
    let sim = Simulation::new(scenario).map_err(InputError::from)?;
    let mut ctrl = sim.controller(controller).map_err(InputError::from)?;
    let mut rec = Recorder::new();
    let outcome = sim.run(ctrl.as_mut(), &mut rec);
    let summary = Summary::new(&sim, ctrl.as_ref(), &outcome);
    let dir = out.join(&sim.scenario().name);
    let oc = &sim.scenario().output;
    if oc.csv {
        write_atomic(&dir.join("timeseries.csv"), &rec.to_csv())?;
    }
    // The summary goes first: whatever happens to the figures, the run's record is on disk.
    write_json(&dir.join("summary.json"), &summary)?;
    if opts.figures && oc.figures {
        figures::draw(&dir, sim.scenario(), &rec, oc.svg)?;
    }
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
