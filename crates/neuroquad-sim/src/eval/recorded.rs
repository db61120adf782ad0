//! A run kept in memory: every row of `timeseries.csv` and the summary, for front ends that hand
//! the run to their user before (or instead of) writing it (the Python module's
//! `neuroquad.run`). [`RecordedRun::write`] writes the same run folder as
//! [`run::fly`](crate::eval::run::fly): the CSV through the same [`TimeseriesWriter`] from the
//! same numbers (so the same bytes), then `summary.json`, each through the one atomic writer,
//! into a staging folder swapped into place as a unit.
//!
//! The rows are filled by the recorder's own [`fill_row`] under its [`column_names`], so they
//! are exactly the CSV's columns and values. Memory grows with the run (8 bytes per column and
//! step, about 350 bytes a step): this is for runs a user wants in memory; `fly` streams.
//!
//! ```
//! use neuroquad_sim::eval::recorded::record;
//! use neuroquad_sim::source::{load, ScenarioSource};
//! use neuroquad_sim::Simulation;
//!
//! let sc = load(&ScenarioSource::Builtin("circle_wind".into()), &["duration_s=12".into()])?;
//! let sim = Simulation::new(sc)?;
//! let mut ctrl = sim.controller(Some("se3"))?;
//! let run = record(&sim, ctrl.as_mut());
//! assert_eq!(run.table.rows(), 600);
//! assert_eq!(run.table.column("t").unwrap()[1], 0.02);
//! assert!(run.summary.completed);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::eval::files::{write_json, AtomicFile, FileError};
use crate::eval::folder::{Kind, Replace, Staging};
use crate::eval::record::{column_names, fill_row, TimeseriesWriter};
use crate::eval::run::RunFiles;
use crate::eval::summary::Summary;
use crate::eval::EvalError;
use crate::runner::{Cancel, Cancelled, Observer, RunOutcome, Simulation, StepRecord};
use crate::scenario::Scenario;
use neuroquad_core::telemetry::Signal;
use neuroquad_core::Controller;
use std::path::Path;

/// Every row of a run, row-major, under the `timeseries.csv` column names.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    names: Vec<String>,
    signals: Vec<Signal>,
    values: Vec<f64>,
    row: Vec<f64>,
}

impl Table {
    /// Column names, in file order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Descriptors of the controller's telemetry columns.
    pub fn signals(&self) -> &[Signal] {
        &self.signals
    }

    /// Number of rows (steps).
    pub fn rows(&self) -> usize {
        self.values.len() / self.names.len().max(1)
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.names.len();
        &self.values[i * n..(i + 1) * n]
    }

    /// The column called `name`, one value per step.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.names.iter().position(|n| n == name)?;
        let n = self.names.len();
        Some(self.values.iter().skip(j).step_by(n).copied().collect())
    }
}

impl Observer for Table {
    fn on_start(&mut self, signals: &[Signal]) {
        self.names = column_names(signals);
        self.signals = signals.to_vec();
    }

    fn on_step(&mut self, r: &StepRecord<'_>) {
        fill_row(&mut self.row, r);
        self.values.extend_from_slice(&self.row);
    }
}

/// A flown run, in memory.
#[derive(Debug, Clone)]
pub struct RecordedRun {
    /// Its summary.
    pub summary: Summary,
    /// Every row.
    pub table: Table,
    /// How the loop ended.
    pub outcome: RunOutcome,
    /// The scenario flown.
    pub scenario: Scenario,
}

/// Fly `sim` with `controller`, keeping every row.
pub fn record(sim: &Simulation, controller: &mut dyn Controller) -> RecordedRun {
    match record_cancellable(sim, controller, &Cancel::NEVER) {
        Ok(run) => run,
        Err(Cancelled) => unreachable!("Cancel::NEVER is never raised"),
    }
}

/// [`record`], stopped by `cancel` ([`Simulation::run_cancellable`]).
pub fn record_cancellable(
    sim: &Simulation,
    controller: &mut dyn Controller,
    cancel: &Cancel,
) -> Result<RecordedRun, Cancelled> {
    let mut table = Table {
        values: Vec::with_capacity(sim.steps() * 64),
        ..Table::default()
    };
    let outcome = sim.run_cancellable(controller, &mut table, cancel)?;
    Ok(RecordedRun {
        summary: Summary::new(sim, controller, &outcome),
        table,
        outcome,
        scenario: sim.scenario().clone(),
    })
}

impl RecordedRun {
    /// The bounded figure copy of the run (what `fly` keeps for the CLI's figures): every row
    /// through the same [`Decimator`](crate::eval::store::Decimator) at its default capacity.
    pub fn figure_data(&self) -> crate::eval::store::ColumnStore {
        let t = &self.table;
        let mut d = crate::eval::store::Decimator::new(
            t.names().to_vec(),
            crate::eval::store::DEFAULT_CAPACITY,
        );
        for i in 0..t.rows() {
            d.push(t.row(i));
        }
        d.finish().with_signals(t.signals().to_vec())
    }

    /// Write `dir/timeseries.csv` (if `files.timeseries` and the scenario's `[output] csv`
    /// allow it) and `dir/summary.json`, as [`run::fly`](crate::eval::run::fly) does: staged
    /// beside `dir` and swapped into place as a unit ([`folder`](crate::eval::folder)).
    pub fn write(&self, dir: &Path, files: RunFiles) -> Result<(), EvalError> {
        let staging = Staging::create_as(dir, Some(Kind::Run), Replace::Owned)?;
        let stage = staging.dir().to_path_buf();
        if files.timeseries && self.scenario.output.csv {
            let wrap = |e: std::io::Error| FileError {
                action: "writing",
                path: dir.join("timeseries.csv"),
                error: e,
            };
            let file = AtomicFile::create(&stage.join("timeseries.csv"))?;
            let t = &self.table;
            // A run that never started has no column names yet: the header fly writes then.
            let names = if t.names.is_empty() {
                column_names(&[])
            } else {
                t.names.clone()
            };
            let mut w = TimeseriesWriter::new(file, &names).map_err(wrap)?;
            for i in 0..t.rows() {
                w.write_row(t.row(i)).map_err(wrap)?;
            }
            w.into_inner().map_err(wrap)?.commit()?;
        }
        write_json(&stage.join("summary.json"), &self.summary)?;
        staging.commit()?;
        Ok(())
    }
}
