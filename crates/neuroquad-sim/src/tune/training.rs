//! The training set: the spec's scenario files, each realised `draws` times with its own seed
//! and its own draw of the `vary` keys, every one read through one [`Loader`] and refused if it
//! is a scenario results are reported on.
//!
//! The rule that keeps the tuned gains honest is written here once: a training scenario is a
//! *file* (the loader never resolves a built-in name), and its `name` may be neither a built-in,
//! nor one of [`REPORT_SCENARIOS`], nor a benchmark-suite scenario ([`SUITE_SCENARIOS`]). Every scenario the book reports on is a built-in or a suite file, so a
//! test that records the loader's names and checks them against both lists proves the tuner
//! never read one.

use crate::eval::suite::SUITE_SCENARIOS;
use crate::eval::sweep::plan::{run_seed, uniform, Vary};
use crate::eval::EvalError;
use crate::overrides;
use crate::scenario::{Scenario, BUILTINS};
use crate::source::{load_value, ScenarioSource};
use crate::tune::spec::TuneSpec;
use serde::Serialize;
use std::path::Path;

/// The scenarios results are reported on: never trained on. The built-ins are
/// refused as well, whatever their name (`BUILTINS`).
pub const REPORT_SCENARIOS: &[&str] =
    &["rossler", "circle_wind", "rossler_real", "circle_wind_real"];

/// Reads a training scenario's TOML value (with the spec's `set` applied). The tuner reads
/// every scenario through one of these, so a test can watch what it read.
pub trait Loader: Sync {
    /// The scenario file `path`, with `settings` applied.
    fn load(&self, path: &str, settings: &[String]) -> Result<toml::Value, EvalError>;
}

/// The loader of `neuroquad tune`: files only.
#[derive(Debug, Clone, Copy, Default)]
pub struct FileLoader;

impl Loader for FileLoader {
    fn load(&self, path: &str, settings: &[String]) -> Result<toml::Value, EvalError> {
        if !Path::new(path).is_file() {
            return Err(EvalError::input(
                format!("train {path}"),
                "not a file (training scenarios are files, never built-in names)",
            ));
        }
        Ok(load_value(&ScenarioSource::File(path.into()), settings)?)
    }
}

/// Whether results are reported on a scenario of this name (a report scenario, a built-in,
/// or a scenario of the benchmark suite).
pub fn is_report_scenario(name: &str) -> bool {
    REPORT_SCENARIOS.contains(&name)
        || BUILTINS.iter().any(|b| b.name == name)
        || SUITE_SCENARIOS.contains(&name)
}

/// One realisation of a training scenario.
#[derive(Debug, Clone, Serialize)]
pub struct TrainingRun {
    /// The file it came from.
    pub file: String,
    /// The scenario's `name`.
    pub name: String,
    /// Realisation index (0..draws).
    pub draw: usize,
    /// The run's seed (turbulence, sensor noise; derived from the spec's seed).
    pub seed: u64,
    /// The drawn values of the `vary` keys, in the spec's order.
    pub values: Vec<(String, f64)>,
    /// The least this run costs (its group's `cost_floor_m`; 0: none).
    #[serde(skip_serializing_if = "super::spec::zero")]
    pub cost_floor_m: f64,
    /// The scenario value with `set` and the draws applied (the candidate's keys go on top).
    #[serde(skip)]
    pub base: toml::Value,
}

/// A number as a TOML value: integral values as integers, so a drawn count
/// (`actuators.delay_steps`) is accepted by an integer key (an `f64` key takes either).
pub fn number(v: f64) -> toml::Value {
    if v.fract() == 0.0 && v.abs() < 9.0e15 {
        toml::Value::Integer(v as i64)
    } else {
        toml::Value::Float(v)
    }
}

/// Build the training set: every file `draws` times, realisation `i` of file `f` seeded by
/// `run_seed(seed, f * draws + i)` with its `vary` keys drawn as a sweep draws them.
pub fn training_set(
    files: &[String],
    draws: usize,
    seed: u64,
    set: &[String],
    vary: &[String],
    loader: &dyn Loader,
) -> Result<Vec<TrainingRun>, EvalError> {
    let mut runs = Vec::with_capacity(files.len() * draws);
    realise(&mut runs, files, draws, seed, set, vary, 0.0, loader)?;
    Ok(runs)
}

/// A spec's whole training set: its `train` files (as [`training_set`]), then each group's
/// under the group's own `set` and `vary`, their realisations seeded on from the last run's
/// index (so a group leaves the runs before it as they were), each with its group's floor.
pub fn spec_training_set(
    spec: &TuneSpec,
    loader: &dyn Loader,
) -> Result<Vec<TrainingRun>, EvalError> {
    let mut runs = training_set(
        &spec.train,
        spec.draws,
        spec.seed,
        &spec.set,
        &spec.vary,
        loader,
    )?;
    for g in &spec.groups {
        realise(
            &mut runs,
            &g.train,
            g.draws,
            spec.seed,
            &g.set,
            &g.vary,
            g.cost_floor_m,
            loader,
        )?;
    }
    Ok(runs)
}

/// Append every file's `draws` realisations to `runs`, each seeded by its index in `runs`.
#[allow(clippy::too_many_arguments)]
fn realise(
    runs: &mut Vec<TrainingRun>,
    files: &[String],
    draws: usize,
    seed: u64,
    set: &[String],
    vary: &[String],
    cost_floor_m: f64,
    loader: &dyn Loader,
) -> Result<(), EvalError> {
    let first = runs.len();
    let vary = vary
        .iter()
        .map(|v| Vary::parse(v))
        .collect::<Result<Vec<_>, _>>()?;
    for (f, file) in files.iter().enumerate() {
        let value = loader.load(file, set)?;
        let name = value
            .get("name")
            .and_then(|n| n.as_str())
            .unwrap_or_default()
            .to_string();
        if is_report_scenario(&name) {
            return Err(EvalError::input(
                format!("train {file}"),
                format!("`{name}` is a scenario results are reported on: never train on it"),
            ));
        }
        for draw in 0..draws {
            let run = run_seed(seed, first + f * draws + draw);
            let mut base = value.clone();
            let mut values = Vec::with_capacity(vary.len());
            for (j, v) in vary.iter().enumerate() {
                let x = v.pick(uniform(run, j));
                overrides::apply(&mut base, v.key(), number(x)).map_err(|e| EvalError::Config {
                    origin: format!("train {file}: vary {}", v.key()),
                    error: e,
                })?;
                values.push((v.key().to_string(), x));
            }
            // Refuse an invalid realisation now rather than score it as a crash.
            Scenario::from_value(base.clone()).map_err(|e| EvalError::Config {
                origin: format!("train {file} (draw {draw})"),
                error: e,
            })?;
            runs.push(TrainingRun {
                file: file.clone(),
                name: name.clone(),
                draw,
                seed: run,
                values,
                cost_floor_m,
                base,
            });
        }
    }
    Ok(())
}
