//! One run, one path: fly a scenario and write its folder, `DIR/timeseries.csv` (streamed while
//! the run flies) and `DIR/summary.json`, through the one atomic writer, into a staging folder
//! that [`FlownRun::commit`] swaps into place as a unit ([`folder`](crate::eval::folder)). `neuroquad run`,
//! `reproduce` and every pair of `compare` go through [`fly`]; sweeps use [`summarise`], which
//! writes nothing.
//!
//! Order of events, and why:
//!
//! 1. Input errors (an invalid scenario, an unknown controller) come back before anything is
//!    created.
//! 2. The run streams its rows into a hidden temporary; once the loop ends (completed or not)
//!    the file is synced and renamed into place: a run that stops early keeps the rows it flew.
//! 3. `summary.json` is written next, before the caller draws any figure, so whatever happens
//!    to the figures the run's record is on disk.
//! 4. The caller gets the summary and, if asked, the bounded figure copy of the run; it draws
//!    any figures into [`FlownRun::dir`] (the staging folder) and calls [`FlownRun::commit`]:
//!    `DIR` then holds exactly this run's files (nothing of an earlier run: no old CSV beside a
//!    `--no-figures` summary), or, if the process dies first, the previous set untouched.
//!
//! ```no_run
//! use neuroquad_sim::eval::run::{fly, RunFiles};
//! use neuroquad_sim::source::{load, ScenarioSource};
//!
//! let sc = load(&ScenarioSource::Builtin("rossler".into()), &[])?;
//! let done = fly(sc, Some("se3"), "out/rossler".as_ref(), RunFiles::default())?;
//! let summary = done.commit()?;
//! println!("{} m", summary.pos_rmse_m);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::controllers::NAMES;
use crate::error::ConfigError;
use crate::eval::files::{write_json, AtomicFile, FileError};
use crate::eval::folder::{Kind, Replace, Staging};
use crate::eval::record::Recorder;
use crate::eval::store::{ColumnStore, DEFAULT_CAPACITY};
use crate::eval::summary::Summary;
use crate::eval::EvalError;
use crate::runner::{Cancel, NullObserver};
use crate::scenario::Scenario;
use crate::Simulation;
use std::path::{Path, PathBuf};

/// What a run writes besides `summary.json`, and what it hands back. The scenario's
/// `[output]` can turn each off as well (`csv = false`, `figures = false`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunFiles {
    /// Write `timeseries.csv`.
    pub timeseries: bool,
    /// Keep a bounded copy of the run for figures (see [`store`](crate::eval::store)).
    pub figure_data: bool,
}

impl Default for RunFiles {
    /// Everything: the CSV and the figure copy.
    fn default() -> Self {
        RunFiles {
            timeseries: true,
            figure_data: true,
        }
    }
}

impl RunFiles {
    /// Only `summary.json`.
    pub const SUMMARY_ONLY: RunFiles = RunFiles {
        timeseries: false,
        figure_data: false,
    };
}

/// A flown run, its files staged: [`FlownRun::commit`] puts them in place.
#[derive(Debug)]
pub struct FlownRun {
    /// Its summary (also in `summary.json`).
    pub summary: Summary,
    /// The staging folder the files are written to until the commit (draw figures here).
    pub dir: PathBuf,
    /// The figure copy, when asked for and allowed by `[output] figures`.
    pub figure_data: Option<ColumnStore>,
    /// The scenario flown.
    pub scenario: Scenario,
    staging: Staging,
}

impl FlownRun {
    /// The run's folder once committed.
    pub fn target(&self) -> &Path {
        self.staging.target()
    }

    /// Swap the staged folder into place (the previous one, if any, is replaced whole).
    pub fn commit(self) -> Result<Summary, FileError> {
        self.staging.commit()?;
        Ok(self.summary)
    }
}

/// Check a controller name before anything flies (`field` names the input in the error).
pub fn check_controller(name: &str, field: &str) -> Result<(), ConfigError> {
    if NAMES.contains(&name) {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("unknown controller `{name}` (known: {})", NAMES.join(", ")),
        ))
    }
}

/// Fly `scenario` with `controller` (or the scenario's own) and stage `dir/timeseries.csv`
/// and `dir/summary.json` (see the module documentation for the order); nothing is visible at
/// `dir` until [`FlownRun::commit`]. `dir` must be new, empty or a folder neuroquad wrote
/// ([`folder`](crate::eval::folder)).
pub fn fly(
    scenario: Scenario,
    controller: Option<&str>,
    dir: &Path,
    files: RunFiles,
) -> Result<FlownRun, EvalError> {
    fly_with(
        scenario,
        controller,
        dir,
        files,
        Replace::Owned,
        &Cancel::NEVER,
    )
}

/// [`fly`], replacing what `replace` allows at `dir`, stopped by `cancel`
/// ([`EvalError::Cancelled`]; nothing is left at `dir`).
pub fn fly_with(
    scenario: Scenario,
    controller: Option<&str>,
    dir: &Path,
    files: RunFiles,
    replace: Replace,
    cancel: &Cancel,
) -> Result<FlownRun, EvalError> {
    let origin = scenario.name.clone();
    let invalid = |e: ConfigError| EvalError::Config {
        origin: origin.clone(),
        error: e,
    };
    let sim = Simulation::new(scenario).map_err(invalid)?;
    let mut ctrl = sim.controller(controller).map_err(invalid)?;
    let out = &sim.scenario().output;
    let csv = files.timeseries && out.csv;
    let figures = files.figure_data && out.figures;
    let staging = Staging::create_as(dir, Some(Kind::Run), replace)?;
    let target = dir;
    let dir = staging.dir().to_path_buf();
    let (outcome, figure_data) = if csv || figures {
        let file = if csv {
            Some(AtomicFile::create(&dir.join("timeseries.csv"))?)
        } else {
            None
        };
        let mut rec = Recorder::new(file, figures.then_some(DEFAULT_CAPACITY));
        let outcome = sim.run_cancellable(ctrl.as_mut(), &mut rec, cancel)?;
        let path = target.join("timeseries.csv");
        let done = rec.finish().map_err(|e| FileError {
            action: "writing",
            path: path.clone(),
            error: e,
        })?;
        if let Some(f) = done.csv {
            f.commit()?;
        }
        (outcome, done.figure_data)
    } else {
        (
            sim.run_cancellable(ctrl.as_mut(), &mut NullObserver, cancel)?,
            None,
        )
    };
    let summary = Summary::new(&sim, ctrl.as_ref(), &outcome);
    write_json(&dir.join("summary.json"), &summary)?;
    Ok(FlownRun {
        summary,
        dir,
        figure_data,
        scenario: sim.scenario().clone(),
        staging,
    })
}

/// Fly `sim` with `controller`, recording nothing, and summarise the run (sweeps).
pub fn summarise(sim: &Simulation, controller: &str) -> Result<Summary, ConfigError> {
    summarise_cancellable(sim, controller, &Cancel::NEVER).map(|s| s.expect("never cancelled"))
}

/// [`summarise`], stopped by `cancel`: `Ok(None)` when it was raised.
pub fn summarise_cancellable(
    sim: &Simulation,
    controller: &str,
    cancel: &Cancel,
) -> Result<Option<Summary>, ConfigError> {
    let mut ctrl = sim.controller(Some(controller))?;
    let Ok(outcome) = sim.run_cancellable(ctrl.as_mut(), &mut NullObserver, cancel) else {
        return Ok(None);
    };
    Ok(Some(Summary::new(sim, ctrl.as_ref(), &outcome)))
}
