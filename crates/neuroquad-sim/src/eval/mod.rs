//! Evaluation as a library: everything between "a scenario flies" and "files a reader can
//! trust", with no terminal and no pixels, so the CLI, a Python module or any Rust program
//! write the same bytes.
//!
//! | module | what it is |
//! | --- | --- |
//! | [`metrics`] | the per-step accumulator of the run's scores (tracking after `settle_s`, actuators, identification) |
//! | [`summary`] | the `summary.json` record of one run |
//! | [`table`] | the one table of metrics (name, unit, meaning, reader): every metric list is derived from it |
//! | [`record`] | the recorder: `timeseries.csv` streamed row by row, plus a bounded figure copy |
//! | [`store`] | the bounded figure copy: a decimating column store |
//! | [`run`] | the single run path: fly a scenario into its folder |
//! | [`recorded`] | a run kept in memory (every row, the summary) and written later as the same folder |
//! | [`sweep`] | Monte-Carlo sweeps: plan, sampling, parallel execution, shards, merge, statistics, files |
//! | [`compare`] | every controller on every scenario: the pairs, the tables |
//! | [`suite`] | the realistic benchmark suite (`scenarios/suite/`): every controller on every suite scenario, one score table per controller with its RMSE ratio to `se3-tuned` |
//! | [`frontier`] | the robustness frontier: one sweep per point of each axis, failure rate and RMSE against it |
//! | [`stats`] | order statistics (median, p95) shared by tables and figures |
//! | [`files`] | the one atomic writer |
//! | [`folder`] | a folder written as a unit (staged beside the target, then swapped in) |
//! | [`number`] | numbers as text in every file |
//!
//! Errors are [`EvalError`]; [`EvalError::is_input`] tells bad input (the message names the key)
//! from a failed write.

pub mod compare;
pub mod files;
pub mod folder;
pub mod frontier;
pub mod metrics;
pub mod number;
pub mod record;
pub mod recorded;
pub mod report;
pub mod run;
pub mod stats;
pub mod store;
pub mod suite;
pub mod summary;
pub mod sweep;
pub mod table;

use crate::error::ConfigError;
use crate::source::LoadError;
use files::FileError;
use thiserror::Error;

/// Why an evaluation could not be done.
#[derive(Debug, Error)]
pub enum EvalError {
    /// The scenario could not be loaded (names the key or the file).
    #[error(transparent)]
    Load(#[from] LoadError),
    /// A scenario or controller setting is invalid.
    #[error("{origin}: {error}")]
    Config {
        /// The scenario (or the input) concerned.
        origin: String,
        /// What is wrong, with the dotted key.
        error: ConfigError,
    },
    /// Any other bad input: a sweep setting, a shard folder.
    #[error("{key}: {reason}")]
    Input {
        /// The input concerned (`runs`, `vary plant.cd`, `shard`, a folder).
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A file could not be written.
    #[error(transparent)]
    File(#[from] FileError),
    /// The call's [`Cancel`](crate::runner::Cancel) flag was raised: nothing unfinished was kept.
    #[error("cancelled")]
    Cancelled,
}

impl From<crate::runner::Cancelled> for EvalError {
    fn from(_: crate::runner::Cancelled) -> Self {
        EvalError::Cancelled
    }
}

impl EvalError {
    /// Bad input (as opposed to a failed write or a cancelled call).
    pub fn is_input(&self) -> bool {
        !matches!(self, EvalError::File(_) | EvalError::Cancelled)
    }

    /// An [`EvalError::Input`].
    pub fn input(key: impl Into<String>, reason: impl Into<String>) -> Self {
        EvalError::Input {
            key: key.into(),
            reason: reason.into(),
        }
    }
}
