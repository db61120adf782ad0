//! Monte-Carlo robustness sweeps over any numeric scenario key, split across machines if need
//! be, and joined back into exactly the files one machine would have written.
//!
//! ## What a sweep does
//!
//! A [`SweepSpec`] (the CLI's `neuroquad sweep SCENARIO --runs N --vary KEY=LO..HI --vary
//! KEY=A,B,C --controller NAME ...`, or a spec file) becomes a [`Plan`], which flies runs
//! `i = 0..N`. Run `i`
//!
//! 1. gets the seed `seed_i = derive_seed(sweep_seed, i)` ([`derive_seed`](crate::runner::derive_seed),
//!    SplitMix64 of `sweep_seed ^ i * 0x9E3779B97F4A7C15`); the sweep seed is the spec's `seed`,
//!    by default the scenario's own;
//! 2. draws each varied key `j` from `u = (derive_seed(seed_i, 2^32 + j) >> 11) / 2^53`, uniform
//!    on [0, 1): `KEY=LO..HI` takes `LO + (HI - LO) u`, `KEY=A,B,C` takes the value at
//!    `floor(u * count)` (one of the listed values, picked uniformly at random per run — not
//!    cycled, so several listed keys stay independent of each other);
//! 3. sets the `set` keys, then the varied keys, on the scenario's TOML value
//!    ([`overrides::apply`](crate::overrides::apply)), parses and validates it, sets
//!    `seed = seed_i`, and flies every controller (default: the scenario's own) on that same
//!    scenario, with no per-run files.
//!
//! Every controller of run `i` flies the same sampled plant and the same seed (common random
//! numbers: differences between controllers are not noise between draws). A row therefore
//! replays alone, bit for bit, with
//! `neuroquad run SCENARIO --seed SEED --controller NAME --set KEY=VALUE ...` (the `set`s of the
//! sweep first, then one per varied key, with the values as written in `sweep.csv`); the exact
//! command template is `definition.replay` in `sweep.json`.
//!
//! Runs fly in parallel (rayon, all cores) and are collected by index, so the files do not
//! depend on the number of threads. A run's simulation (its scenario parsed and validated, its
//! reference generated) is built once and flown by each of its controllers in parallel. A run
//! that diverges, errors or even panics is a row with `completed = false` and its error text,
//! never the end of the sweep; the statistics leave failed runs out but count them.
//!
//! ## Files (written by [`write_results`])
//!
//! - `sweep.csv`: one row per run and controller, in run order then controller order:
//!   `index, seed, controller`, one column per varied key (named by the key), the metric
//!   columns of the [metric table](crate::eval::table) (`summary.json`'s numbers, flattened:
//!   `ident_rmse.position_m`, `pos_rmse_axis_m[0]`, `mass_phases[1].thrust_mean_n`), then
//!   `completed, error`. Numbers are the shortest text that reads back to the same f64; a metric
//!   with nothing to score is an empty cell.
//! - `sweep.json`: `definition` (scenario, runs, seed, seed formula, controllers, `set`, `vary`,
//!   metric columns, the base scenario as TOML, the replay template) and, per controller,
//!   `runs, completed, failures, failure_rate` and per metric `n, median, p95, max` over the
//!   completed runs (percentiles interpolate linearly between order statistics, numpy's
//!   default).
//! - `timing.json`: wall-clock time and thread count. It is the only file that differs between
//!   two runs of the same sweep; `sweep.csv` and `sweep.json` are byte-for-byte deterministic.
//!
//! Figures (the CLI's `figures/`) are drawn from the same rows by the front end.
//!
//! ## Sharding
//!
//! [`Shard`] `I/N` flies the runs with `i % N == I` (strided rather than contiguous, so each
//! shard gets a similar mix of the sampled space and a similar run time). A shard writes the
//! same files for its slice plus `shard.json` (the definition, `I`, `N` and the indices flown).
//! [`merge::read_shards`] checks the shards belong to one sweep (identical definitions), that
//! together they are shards `0..N` of it, each once, and that their rows cover every run
//! exactly once; the joined rows then go through the same [`write_results`] as an unsharded
//! sweep: the result is byte-identical to flying the sweep on one machine.
//!
//! ## Spec files
//!
//! A [`SweepSpec`] file has the keys `scenario`, `runs`, `seed`, `controllers`, `set` and
//! `vary` (the last three lists of the same strings the flags take). A scenario file named in a
//! spec is relative to the spec. [`SweepSpec::overlay`] puts command-line flags on top: they
//! override `scenario`, `runs` and `seed`, and add to `controllers`, `set` and `vary`.

pub mod durable;
pub mod files;
pub mod journal;
pub mod merge;
pub mod plan;
pub mod scheduler;
pub mod spec;

pub use durable::{fly, fly_with, FlownSweep};
pub use files::{
    controller_stats, from_csv, header, row_checksum, to_csv, write_results, write_shard,
    write_timing, ControllerStats, ShardFile, Timing,
};
pub use plan::{run_seed, Plan, Vary};
pub use spec::SweepSpec;

use crate::eval::EvalError;
use serde::{Deserialize, Serialize};

/// Everything that defines a sweep's results; shards of one sweep have identical definitions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Definition {
    /// Scenario name.
    pub scenario: String,
    /// Number of runs (indices `0..runs`).
    pub runs: usize,
    /// The sweep seed.
    pub seed: u64,
    /// How run `i`'s seed and values come from the sweep seed.
    pub seed_formula: String,
    /// Controllers, in row order.
    pub controllers: Vec<String>,
    /// Constant overrides, applied before the varied keys.
    pub set: Vec<String>,
    /// The varied keys.
    pub vary: Vec<Vary>,
    /// The metric columns of `sweep.csv` (see [`table::columns`](crate::eval::table::columns)).
    pub metrics: Vec<String>,
    /// The base scenario (after `set`) as TOML.
    pub base_toml: String,
    /// How to replay one row with `neuroquad run`.
    pub replay: String,
}

/// One row of `sweep.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Run index.
    pub index: usize,
    /// The run's seed.
    pub seed: u64,
    /// Controller.
    pub controller: String,
    /// Sampled values, one per varied key.
    pub values: Vec<f64>,
    /// Metrics, in `Definition::metrics` order (`None`: nothing scored).
    pub metrics: Vec<Option<f64>>,
    /// Whether the whole duration was flown.
    pub completed: bool,
    /// Why not.
    pub error: Option<String>,
}

/// One slice of a sweep: the runs with `index % count == index_of_shard`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: usize,
    /// How many shards the sweep is split into.
    pub count: usize,
}

impl Shard {
    /// Parse `I/N` (`0 <= I < N`).
    pub fn parse(text: &str) -> Result<Shard, EvalError> {
        let bad = || {
            EvalError::input(
                format!("shard {text}"),
                "expected I/N with 0 <= I < N (e.g. 0/4)",
            )
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The run indices of this shard among `runs`.
    pub fn indices(&self, runs: usize) -> Vec<usize> {
        (0..runs).filter(|k| k % self.count == self.index).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_stride() {
        assert_eq!(Shard::parse("1/4").unwrap(), Shard { index: 1, count: 4 });
        assert!(Shard::parse("4/4").is_err());
        assert!(Shard::parse("0/0").is_err());
        assert!(Shard::parse("x").is_err());
        assert_eq!(Shard { index: 1, count: 3 }.indices(5), [1, 4]);
    }
}
