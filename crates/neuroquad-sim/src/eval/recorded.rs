//! A run kept in memory: every row of `timeseries.csv` as columns, and the summary, for front
//! ends that hand the run to their user before (or instead of) writing it (the Python module's
//! `neuroquad.run`). [`RecordedRun::write`] writes the same run folder as
//! [`run::fly`](crate::eval::run::fly): the CSV through the same [`TimeseriesWriter`] from the
//! same numbers (so the same bytes), then `summary.json`, each through the one atomic writer.
//!
//! The columns come from the [`Recorder`]'s figure copy with room for every step, so they are
//! the recorder's columns ([`record::column_names`](crate::eval::record::column_names)) with the
//! exact values the CSV holds.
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
//! assert_eq!(run.columns.rows(), 600);
//! assert_eq!(run.columns.col("t").unwrap()[1], 0.02);
//! assert!(run.summary.completed);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::eval::files::{write_json, AtomicFile, FileError};
use crate::eval::record::{Recorder, TimeseriesWriter};
use crate::eval::run::RunFiles;
use crate::eval::store::ColumnStore;
use crate::eval::summary::Summary;
use crate::eval::EvalError;
use crate::runner::{RunOutcome, Simulation};
use crate::scenario::Scenario;
use neuroquad_core::Controller;
use std::path::Path;

/// A flown run, in memory.
#[derive(Debug, Clone)]
pub struct RecordedRun {
    /// Its summary.
    pub summary: Summary,
    /// Every row, by column, in `timeseries.csv` order.
    pub columns: ColumnStore,
    /// How the loop ended.
    pub outcome: RunOutcome,
    /// The scenario flown.
    pub scenario: Scenario,
}

/// Fly `sim` with `controller`, keeping every row.
pub fn record(sim: &Simulation, controller: &mut dyn Controller) -> RecordedRun {
    // Room for every step: the figure copy then never decimates (its stride stays 1).
    let mut rec: Recorder<Vec<u8>> = Recorder::new(None, Some(sim.steps() + 1));
    let outcome = sim.run(controller, &mut rec);
    let columns = rec
        .finish()
        .expect("a recorder without a writer cannot fail")
        .figure_data
        .unwrap_or_default();
    debug_assert!(columns.stride() <= 1, "every step is kept");
    RecordedRun {
        summary: Summary::new(sim, controller, &outcome),
        columns,
        outcome,
        scenario: sim.scenario().clone(),
    }
}

impl RecordedRun {
    /// Write `dir/timeseries.csv` (if `files.timeseries` and the scenario's `[output] csv`
    /// allow it) and `dir/summary.json`, as [`run::fly`](crate::eval::run::fly) does.
    pub fn write(&self, dir: &Path, files: RunFiles) -> Result<(), EvalError> {
        if files.timeseries && self.scenario.output.csv {
            let path = dir.join("timeseries.csv");
            let wrap = |e: std::io::Error| FileError {
                action: "writing",
                path: path.clone(),
                error: e,
            };
            let file = AtomicFile::create(&path)?;
            let c = &self.columns;
            let mut w = TimeseriesWriter::new(file, c.names()).map_err(wrap)?;
            let cols: Vec<&[f64]> = c.names().iter().filter_map(|n| c.col(n)).collect();
            let mut row = vec![0.0; cols.len()];
            for i in 0..c.rows() {
                for (v, col) in row.iter_mut().zip(&cols) {
                    *v = col[i];
                }
                w.write_row(&row).map_err(wrap)?;
            }
            w.into_inner().map_err(wrap)?.commit()?;
        }
        write_json(&dir.join("summary.json"), &self.summary)?;
        Ok(())
    }
}
