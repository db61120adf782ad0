//! `neuroquad sweep` and `neuroquad merge`: Monte-Carlo robustness sweeps over any numeric
//! scenario key, split across machines if need be, and joined back into exactly the files one
//! machine would have written.
//!
//! ## What a sweep does
//!
//! `neuroquad sweep SCENARIO --runs N --vary KEY=LO..HI --vary KEY=A,B,C --controller NAME ...`
//! flies runs `i = 0..N`. Run `i`
//!
//! 1. gets the seed `seed_i = derive_seed(sweep_seed, i)` (`neuroquad_sim::runner::derive_seed`,
//!    SplitMix64 of `sweep_seed ^ i * 0x9E3779B97F4A7C15`); the sweep seed is `--seed`, by default
//!    the scenario's own `seed`;
//! 2. draws each varied key `j` from `u = (derive_seed(seed_i, 2^32 + j) >> 11) / 2^53`, uniform
//!    on [0, 1): `KEY=LO..HI` takes `LO + (HI - LO) u`, `KEY=A,B,C` takes the value at
//!    `floor(u * count)` (one of the listed values, picked uniformly at random per run — not
//!    cycled, so several listed keys stay independent of each other);
//! 3. sets the `--set` keys, then the varied keys, on the scenario's TOML value
//!    (`neuroquad_sim::overrides::apply`), parses and validates it, sets `seed = seed_i`, and
//!    flies every `--controller` (default: the scenario's own) on that same scenario, with no
//!    per-run files.
//!
//! Every controller of run `i` flies the same sampled plant and the same seed (common random
//! numbers: differences between controllers are not noise between draws). A row therefore
//! replays alone, bit for bit, with
//! `neuroquad run SCENARIO --seed SEED --controller NAME --set KEY=VALUE ...` (the `--set`s of the
//! sweep first, then one per varied key, with the values as written in `sweep.csv`); the exact
//! command template is `definition.replay` in `sweep.json`.
//!
//! Runs fly in parallel (rayon, all cores) and are collected by index, so the files do not
//! depend on the number of threads. A run that diverges, errors or even panics is a row with
//! `completed = false` and its error text, never the end of the sweep; the statistics leave
//! failed runs out but count them.
//!
//! ## Files (`--out`, default `out/sweep/<scenario>/`)
//!
//! - `sweep.csv`: one row per run and controller, in run order then controller order:
//!   `index, seed, controller`, one column per varied key (named by the key), the numeric
//!   metrics of `summary.json` (nested ones flattened: `ident_rmse.position_m`,
//!   `pos_rmse_axis_m[0]`, `mass_phases[1].thrust_mean_n`; `params`, `seed` and wall-clock
//!   fields left out), then `completed, error`. Numbers are the shortest text that reads back to
//!   the same f64; a metric with nothing to score is an empty cell.
//! - `sweep.json`: `definition` (scenario, runs, seed, seed formula, controllers, `set`, `vary`,
//!   metric columns, the base scenario as TOML, the replay template) and, per controller,
//!   `runs, completed, failures, failure_rate` and per metric `n, median, p95, max` over the
//!   completed runs (percentiles interpolate linearly between order statistics, numpy's
//!   default).
//! - `figures/dist_<metric>.png` (one box plot per controller) and
//!   `figures/<metric>_vs_<key>.png` (the metric against each varied key, one colour per
//!   controller), for the headline metrics.
//! - `timing.json`: wall-clock time and thread count. It is the only file that differs between
//!   two runs of the same sweep; `sweep.csv` and `sweep.json` are byte-for-byte deterministic.
//!
//! ## Sharding
//!
//! `--shard I/N` flies the runs with `i % N == I` (strided rather than contiguous, so each
//! shard gets a similar mix of the sampled space and a similar run time). A shard writes the
//! same files for its slice plus `shard.json` (the definition, `I`, `N` and the indices flown).
//! `neuroquad merge DIR... --out DIR` checks the shards belong to one sweep (identical
//! definitions), that together they are shards `0..N` of it, each once, and that their rows cover
//! every run exactly once, then writes `sweep.csv`, `sweep.json` and the figures from the joined
//! rows through the same code as an unsharded sweep: the result is byte-identical to flying the
//! sweep on one machine.
//!
//! ## Spec files
//!
//! `neuroquad sweep --spec sweeps/rossler_robustness.toml` reads the sweep from a file with the
//! keys `scenario`, `runs`, `seed`, `controllers`, `set` and `vary` (the last three lists of the
//! same strings the flags take). Flags given as well override `scenario`, `runs` and `seed`, and
//! add to `controllers`, `set` and `vary`.

use crate::output::{write_atomic, write_json};
use crate::plot;
use crate::stats::quantile;
use crate::InputError;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use neuroquad_sim::overrides;
use neuroquad_sim::runner::{derive_seed, NullObserver};
use neuroquad_sim::scenario::{Scenario, BUILTINS};
use neuroquad_sim::summary::Summary;
use neuroquad_sim::Simulation;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Stream of [`derive_seed`] that the sampled values of a run come from (`+ j` for key `j`);
/// far from the runner's own streams (1, 2, 3), which are also derived from the run seed.
const SAMPLE_STREAM: u64 = 1 << 32;

/// Metrics drawn as figures (the others are in the files).
const FIGURE_METRICS: [&str; 7] = [
    "pos_rmse_m",
    "pos_max_err_m",
    "yaw_rmse_deg",
    "max_tilt_deg",
    "thrust_max_n",
    "thrust_min_n",
    "saturated_frac",
];

/// The command line of `neuroquad sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// Scenario file or built-in name (optional with --spec).
    pub scenario: Option<String>,
    /// A sweep spec file (TOML: scenario, runs, seed, controllers, set, vary).
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Number of runs.
    #[arg(long)]
    pub runs: Option<usize>,
    /// Vary a key: `KEY=LO..HI` (uniform) or `KEY=A,B,C` (one of the values), repeatable.
    #[arg(long, value_name = "KEY=SPEC")]
    pub vary: Vec<String>,
    /// Controller to fly, repeatable (default: the scenario's own).
    #[arg(long = "controller", value_name = "NAME")]
    pub controllers: Vec<String>,
    /// Set a scenario key for every run, repeatable (e.g. `--set duration_s=60`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Sweep seed (default: the scenario's seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder (default: out/sweep/<scenario>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Fly only shard I of N: the runs with index % N == I.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
}

/// A sweep spec file (`--spec`).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    scenario: Option<String>,
    runs: Option<usize>,
    seed: Option<u64>,
    #[serde(default)]
    controllers: Vec<String>,
    #[serde(default)]
    set: Vec<String>,
    #[serde(default)]
    vary: Vec<String>,
}

/// How one key is varied.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Vary {
    /// Uniform on `[lo, hi]`.
    Uniform {
        /// Dotted key.
        key: String,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// One of the listed values, picked uniformly.
    List {
        /// Dotted key.
        key: String,
        /// The values.
        values: Vec<f64>,
    },
}

impl Vary {
    /// The dotted key.
    pub fn key(&self) -> &str {
        match self {
            Vary::Uniform { key, .. } | Vary::List { key, .. } => key,
        }
    }

    /// Parse `KEY=LO..HI` or `KEY=A,B,C` (a single value is a one-element list).
    pub fn parse(text: &str) -> Result<Vary, InputError> {
        let (key, spec) = text.split_once('=').ok_or_else(|| {
            InputError(format!(
                "--vary {text}: expected KEY=LO..HI or KEY=A,B,C (e.g. plant.cd=0.01..0.1)"
            ))
        })?;
        let key = key.trim().to_string();
        overrides::parse_path(&key).map_err(|e| InputError(format!("--vary {e}")))?;
        let num = |s: &str| -> Result<f64, InputError> {
            let s = s.trim();
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(InputError(format!(
                    "--vary {key}: `{s}` is not a finite number"
                ))),
            }
        };
        if let Some((lo, hi)) = spec.split_once("..") {
            let (lo, hi) = (num(lo)?, num(hi)?);
            if lo > hi {
                return Err(InputError(format!(
                    "--vary {key}: inverted range {lo}..{hi} (LO must not exceed HI)"
                )));
            }
            Ok(Vary::Uniform { key, lo, hi })
        } else {
            let values = spec.split(',').map(num).collect::<Result<Vec<_>, _>>()?;
            Ok(Vary::List { key, values })
        }
    }

    /// The value for a uniform draw `u` in [0, 1).
    pub fn pick(&self, u: f64) -> f64 {
        match self {
            Vary::Uniform { lo, hi, .. } => lo + (hi - lo) * u,
            Vary::List { values, .. } => {
                let i = ((u * values.len() as f64) as usize).min(values.len() - 1);
                values[i]
            }
        }
    }

    /// The values whose validity is checked before the sweep starts.
    fn extremes(&self) -> Vec<f64> {
        match self {
            Vary::Uniform { lo, hi, .. } => vec![*lo, *hi],
            Vary::List { values, .. } => values.clone(),
        }
    }
}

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
    /// The metric columns of `sweep.csv`.
    pub metrics: Vec<String>,
    /// The base scenario (after `set`) as TOML.
    pub base_toml: String,
    /// How to replay one row with `neuroquad run`.
    pub replay: String,
}

/// One row of `sweep.csv`.
#[derive(Debug, Clone, PartialEq)]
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

/// Shard bookkeeping (`shard.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct ShardFile {
    definition: Definition,
    shard: usize,
    shards: usize,
    indices: Vec<usize>,
}

/// The seed of run `index`.
pub fn run_seed(sweep_seed: u64, index: usize) -> u64 {
    derive_seed(sweep_seed, index as u64)
}

/// Most runs one sweep (or one shard's definition) may ask for; more is a typo, not a plan.
const MAX_RUNS: usize = 10_000_000;

/// The uniform draw in [0, 1) for varied key `j` of the run with seed `seed_i`.
fn uniform(seed_i: u64, j: usize) -> f64 {
    (derive_seed(seed_i, SAMPLE_STREAM + j as u64) >> 11) as f64 / (1u64 << 53) as f64
}

/// The scenario argument as a TOML value: a file, or a built-in name.
pub fn load_scenario_value(arg: &str) -> Result<toml::Value> {
    let path = Path::new(arg);
    if path.is_dir() {
        return Err(InputError(format!(
            "scenario `{arg}` is a directory, not a scenario file"
        ))
        .into());
    }
    let (text, origin) =
        if path.is_file() {
            (
                std::fs::read_to_string(path)
                    .map_err(|e| InputError(format!("{}: {e}", path.display())))?,
                path.display().to_string(),
            )
        } else if let Some(b) = BUILTINS.iter().find(|b| b.name == arg) {
            (b.toml.to_string(), arg.to_string())
        } else {
            return Err(InputError(format!(
            "scenario `{arg}`: no such file, and no built-in scenario of that name (built-ins: {})",
            BUILTINS.iter().map(|b| b.name).collect::<Vec<_>>().join(", ")
        ))
            .into());
        };
    let table: toml::Table =
        toml::from_str(&text).map_err(|e| InputError(format!("{origin}: {e}")))?;
    Ok(toml::Value::Table(table))
}

/// Apply `KEY=VALUE` settings in order (errors name the setting; exit 2).
pub fn apply_settings(value: &mut toml::Value, settings: &[String]) -> Result<(), InputError> {
    for s in settings {
        overrides::apply_setting(value, s).map_err(|e| InputError(format!("--set {s}: {e}")))?;
    }
    Ok(())
}

/// The metric columns for a scenario whose runs carry `phases` masses.
fn metric_names(phases: usize) -> Vec<String> {
    let mut m: Vec<String> = [
        "steps",
        "sim_s",
        "pos_rmse_m",
        "pos_max_err_m",
        "yaw_rmse_deg",
        "max_tilt_deg",
        "thrust_max_n",
        "thrust_min_n",
        "saturated_frac",
        "ident_rmse.attitude_rad",
        "ident_rmse.rates_rad_s",
        "ident_rmse.position_m",
        "ident_rmse.velocity_m_s",
        "pos_rmse_axis_m[0]",
        "pos_rmse_axis_m[1]",
        "pos_rmse_axis_m[2]",
        "ref_peak_speed_m_s",
        "ref_peak_accel_m_s2",
        "ref_peak_vertical_accel_m_s2",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for k in 0..phases {
        m.push(format!("mass_phases[{k}].mass_kg"));
        m.push(format!("mass_phases[{k}].thrust_mean_n"));
    }
    m
}

/// The values of [`metric_names`] from a summary; non-finite ones (nothing scored) are `None`.
fn metric_values(s: &Summary, phases: usize) -> Vec<Option<f64>> {
    let id = s.ident_rmse;
    let mut v = vec![
        Some(s.steps as f64),
        Some(s.sim_s),
        Some(s.pos_rmse_m),
        Some(s.pos_max_err_m),
        Some(s.yaw_rmse_deg),
        Some(s.max_tilt_deg),
        Some(s.thrust_max_n),
        Some(s.thrust_min_n),
        Some(s.saturated_frac),
        id.map(|i| i.attitude_rad),
        id.map(|i| i.rates_rad_s),
        id.map(|i| i.position_m),
        id.map(|i| i.velocity_m_s),
        Some(s.pos_rmse_axis_m[0]),
        Some(s.pos_rmse_axis_m[1]),
        Some(s.pos_rmse_axis_m[2]),
        Some(s.ref_peak_speed_m_s),
        Some(s.ref_peak_accel_m_s2),
        Some(s.ref_peak_vertical_accel_m_s2),
    ];
    for k in 0..phases {
        let p = s.mass_phases.get(k);
        v.push(p.map(|p| p.mass_kg));
        v.push(p.map(|p| p.thrust_mean_n));
    }
    v.into_iter().map(|x| x.filter(|x| x.is_finite())).collect()
}

/// A prepared sweep: its definition and the base scenario value.
pub struct Plan {
    /// The definition.
    pub def: Definition,
    base: toml::Value,
    phases: usize,
}

impl Plan {
    /// Check the inputs and build the definition. Every user mistake is an [`InputError`]
    /// naming the key or the flag.
    pub fn new(
        scenario_arg: &str,
        runs: usize,
        seed: Option<u64>,
        controllers: Vec<String>,
        set: Vec<String>,
        vary_text: &[String],
    ) -> Result<Plan> {
        if runs == 0 || runs > MAX_RUNS {
            return Err(InputError(format!("--runs must be between 1 and {MAX_RUNS}")).into());
        }
        let mut base = load_scenario_value(scenario_arg)?;
        apply_settings(&mut base, &set)?;
        let sc = Scenario::from_value(base.clone())
            .map_err(|e| InputError(format!("{scenario_arg}: {e}")))?;
        let vary = vary_text
            .iter()
            .map(|t| Vary::parse(t))
            .collect::<Result<Vec<_>, _>>()?;
        let mut seen = BTreeSet::new();
        for v in &vary {
            if !seen.insert(v.key().to_string()) {
                return Err(
                    InputError(format!("--vary {}: the key is varied twice", v.key())).into(),
                );
            }
            // Every end of every range must make a valid scenario: a typo, a key of the wrong
            // type or a value out of range is refused here rather than failing every run.
            // A draw strictly inside a range is checked too: integer keys (`plant.substeps`)
            // accept whole-number ends but no value between them.
            for x in v.extremes().into_iter().chain([v.pick(0.37)]) {
                let mut trial = base.clone();
                overrides::apply(&mut trial, v.key(), toml::Value::Float(x))
                    .map_err(|e| InputError(format!("--vary {e}")))?;
                Scenario::from_value(trial).map_err(|e| {
                    InputError(format!(
                        "--vary {}={x}: the scenario is invalid: {e}",
                        v.key()
                    ))
                })?;
            }
        }
        // The number of mass phases (and so the metric columns) is the same for every run: the
        // varied keys are fixed paths. Take it from run 0's scenario.
        let mut v0 = base.clone();
        for v in &vary {
            overrides::apply(&mut v0, v.key(), toml::Value::Float(v.pick(0.0)))
                .map_err(|e| InputError(format!("--vary {e}")))?;
        }
        let phases = Scenario::from_value(v0)
            .map(|s| s.events.len() + 1)
            .unwrap_or(sc.events.len() + 1);
        let controllers = if controllers.is_empty() {
            vec![sc
                .controller
                .name
                .clone()
                .unwrap_or_else(|| neuroquad_sim::controllers::DEFAULT.to_string())]
        } else {
            controllers
        };
        for c in &controllers {
            if !neuroquad_sim::controllers::NAMES.contains(&c.as_str()) {
                return Err(InputError(format!(
                    "--controller {c}: unknown controller (known: {})",
                    neuroquad_sim::controllers::NAMES.join(", ")
                ))
                .into());
            }
        }
        let mut replay =
            format!("neuroquad run {scenario_arg} --seed {{seed}} --controller {{controller}}");
        for s in &set {
            replay.push_str(&format!(" --set '{s}'"));
        }
        for v in &vary {
            replay.push_str(&format!(" --set '{}={{{}}}'", v.key(), v.key()));
        }
        let def = Definition {
            scenario: sc.name.clone(),
            runs,
            seed: seed.unwrap_or(sc.seed),
            seed_formula: "seed_i = derive_seed(seed, i); value of key j = pick(u), u = (derive_seed(seed_i, 2^32 + j) >> 11) / 2^53; derive_seed = SplitMix64 of (seed ^ stream * 0x9E3779B97F4A7C15)".into(),
            controllers,
            set,
            vary,
            metrics: metric_names(phases),
            base_toml: toml::to_string(&base).context("serialising the base scenario")?,
            replay,
        };
        Ok(Plan { def, base, phases })
    }

    /// Fly run `index` with `controller`. Never fails: a problem is the row's error.
    pub fn run_one(&self, index: usize, controller: &str) -> Row {
        let seed = run_seed(self.def.seed, index);
        let values: Vec<f64> = (0..self.def.vary.len())
            .map(|j| self.def.vary[j].pick(uniform(seed, j)))
            .collect();
        let mut row = Row {
            index,
            seed,
            controller: controller.to_string(),
            values: values.clone(),
            metrics: vec![None; self.def.metrics.len()],
            completed: false,
            error: None,
        };
        let flown = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            self.fly(seed, &values, controller)
        }));
        match flown {
            Ok(Ok(summary)) => {
                row.metrics = metric_values(&summary, self.phases);
                row.completed = summary.completed;
                row.error = summary.error;
            }
            Ok(Err(e)) => row.error = Some(e),
            Err(panic) => {
                let msg = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown panic".into());
                row.error = Some(format!("panicked: {msg}"));
            }
        }
        row
    }

    fn fly(&self, seed: u64, values: &[f64], controller: &str) -> Result<Summary, String> {
        let mut v = self.base.clone();
        for (vary, x) in self.def.vary.iter().zip(values) {
            overrides::apply(&mut v, vary.key(), toml::Value::Float(*x))
                .map_err(|e| format!("setting {e}"))?;
        }
        let mut sc = Scenario::from_value(v).map_err(|e| format!("invalid scenario: {e}"))?;
        sc.seed = seed;
        let sim = Simulation::new(sc).map_err(|e| format!("invalid scenario: {e}"))?;
        let mut ctrl = sim
            .controller(Some(controller))
            .map_err(|e| e.to_string())?;
        let outcome = sim.run(ctrl.as_mut(), &mut NullObserver);
        Ok(Summary::new(&sim, ctrl.as_ref(), &outcome))
    }

    /// Fly `indices` × every controller in parallel, collected in index then controller order.
    pub fn run_all(&self, indices: &[usize], progress: bool) -> Vec<Row> {
        let jobs: Vec<(usize, &str)> = indices
            .iter()
            .flat_map(|&i| self.def.controllers.iter().map(move |c| (i, c.as_str())))
            .collect();
        let pb = ProgressBar::new(jobs.len() as u64);
        if progress {
            pb.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:40}] {pos}/{len} runs  eta {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
        } else {
            pb.set_draw_target(ProgressDrawTarget::hidden());
        }
        // `collect` on an indexed parallel iterator keeps the input order, whatever thread
        // finished first: the rows do not depend on the number of threads.
        let rows: Vec<Row> = jobs
            .par_iter()
            .map(|&(i, c)| {
                let r = self.run_one(i, c);
                pb.inc(1);
                r
            })
            .collect();
        pb.finish_and_clear();
        rows
    }
}

/// Format an f64 as the shortest text that reads back to it.
fn num(v: f64) -> String {
    ryu::Buffer::new().format(v).to_string()
}

/// The header of `sweep.csv`.
fn header(def: &Definition) -> Vec<String> {
    let mut h = vec!["index".to_string(), "seed".into(), "controller".into()];
    h.extend(def.vary.iter().map(|v| v.key().to_string()));
    h.extend(def.metrics.iter().cloned());
    h.push("completed".into());
    h.push("error".into());
    h
}

/// Render `sweep.csv`.
pub fn to_csv(def: &Definition, rows: &[Row]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header(def))?;
    for r in rows {
        let mut rec = vec![
            r.index.to_string(),
            r.seed.to_string(),
            r.controller.clone(),
        ];
        rec.extend(r.values.iter().map(|&v| num(v)));
        rec.extend(r.metrics.iter().map(|m| m.map(num).unwrap_or_default()));
        rec.push(r.completed.to_string());
        rec.push(r.error.clone().unwrap_or_default());
        w.write_record(rec)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// Parse `sweep.csv` back (the merge reads shards through this).
pub fn from_csv(def: &Definition, bytes: &[u8], origin: &Path) -> Result<Vec<Row>> {
    let bad = |what: String| InputError(format!("{}: {what}", origin.display()));
    let mut r = csv::Reader::from_reader(bytes);
    let want = header(def);
    let got: Vec<String> = r.headers()?.iter().map(str::to_string).collect();
    if got != want {
        return Err(bad("its columns are not those of the sweep in its shard.json".into()).into());
    }
    let nv = def.vary.len();
    let nm = def.metrics.len();
    let mut rows = Vec::new();
    for (line, rec) in r.records().enumerate() {
        let rec = rec.with_context(|| format!("{} row {}", origin.display(), line + 1))?;
        let f = |i: usize| -> Result<f64, InputError> {
            rec[i]
                .parse::<f64>()
                .map_err(|_| bad(format!("row {}: `{}` is not a number", line + 1, &rec[i])))
        };
        let index = rec[0]
            .parse()
            .map_err(|_| bad(format!("row {}: bad index", line + 1)))?;
        let seed = rec[1]
            .parse()
            .map_err(|_| bad(format!("row {}: bad seed", line + 1)))?;
        let values = (0..nv).map(|j| f(3 + j)).collect::<Result<Vec<_>, _>>()?;
        let metrics = (0..nm)
            .map(|j| {
                if rec[3 + nv + j].is_empty() {
                    Ok(None)
                } else {
                    f(3 + nv + j).map(Some)
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        let error = &rec[4 + nv + nm];
        rows.push(Row {
            index,
            seed,
            controller: rec[2].to_string(),
            values,
            metrics,
            completed: &rec[3 + nv + nm] == "true",
            error: (!error.is_empty()).then(|| error.to_string()),
        });
    }
    Ok(rows)
}

/// Median, 95th percentile and maximum of a metric over the completed runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Number of values.
    pub n: usize,
    /// Median.
    pub median: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
}

/// [`Stats`] of `values` (any order).
pub fn stats(values: &[f64]) -> Stats {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    Stats {
        n: v.len(),
        median: quantile(&v, 0.5),
        p95: quantile(&v, 0.95),
        max: v.last().copied(),
    }
}

/// Per-controller results in `sweep.json`.
#[derive(Debug, Serialize)]
struct ControllerStats {
    controller: String,
    runs: usize,
    completed: usize,
    failures: usize,
    failure_rate: f64,
    metrics: Ordered<Stats>,
}

/// A JSON object that keeps its keys in the given order (metrics in column order).
#[derive(Debug)]
struct Ordered<T>(Vec<(String, T)>);

impl<T: Serialize> Serialize for Ordered<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

#[derive(Debug, Serialize)]
struct SweepJson<'a> {
    definition: &'a Definition,
    results: Vec<ControllerStats>,
}

fn controller_stats(def: &Definition, rows: &[Row]) -> Vec<ControllerStats> {
    def.controllers
        .iter()
        .map(|c| {
            let mine: Vec<&Row> = rows.iter().filter(|r| &r.controller == c).collect();
            let ok: Vec<&Row> = mine.iter().copied().filter(|r| r.completed).collect();
            let metrics = def
                .metrics
                .iter()
                .enumerate()
                .map(|(j, name)| {
                    let vals: Vec<f64> = ok.iter().filter_map(|r| r.metrics[j]).collect();
                    (name.clone(), stats(&vals))
                })
                .collect();
            let failures = mine.len() - ok.len();
            ControllerStats {
                controller: c.clone(),
                runs: mine.len(),
                completed: ok.len(),
                failures,
                failure_rate: if mine.is_empty() {
                    0.0
                } else {
                    failures as f64 / mine.len() as f64
                },
                metrics: Ordered(metrics),
            }
        })
        .collect()
}

/// Make a key usable in a file name (`events[0].mass_scale` -> `events_0_.mass_scale`).
fn file_key(key: &str) -> String {
    key.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Write `sweep.csv`, `sweep.json` and the figures for `rows` (sorted here), the same way for a
/// whole sweep, a shard and a merge.
fn write_results(out: &Path, def: &Definition, rows: &mut [Row], figures: bool) -> Result<()> {
    let order = |c: &str| {
        def.controllers
            .iter()
            .position(|x| x == c)
            .unwrap_or(usize::MAX)
    };
    rows.sort_by_key(|r| (r.index, order(&r.controller)));
    write_atomic(&out.join("sweep.csv"), &to_csv(def, rows)?)?;
    write_json(
        &out.join("sweep.json"),
        &SweepJson {
            definition: def,
            results: controller_stats(def, rows),
        },
    )?;
    if figures {
        draw(out, def, rows)?;
    }
    Ok(())
}

/// The distribution of each headline metric per controller, and each against each varied key.
fn draw(out: &Path, def: &Definition, rows: &[Row]) -> Result<()> {
    let dir = out.join("figures");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let svg = Scenario::from_toml(&def.base_toml)
        .map(|s| s.output.svg)
        .unwrap_or(false);
    let mut jobs: Vec<(usize, Option<usize>)> = Vec::new();
    for (j, m) in def.metrics.iter().enumerate() {
        if FIGURE_METRICS.contains(&m.as_str()) {
            jobs.push((j, None));
            jobs.extend((0..def.vary.len()).map(|k| (j, Some(k))));
        }
    }
    jobs.par_iter().try_for_each(|&(j, key)| -> Result<()> {
        let metric = &def.metrics[j];
        // Per controller: (x = varied value, y = metric) of the completed runs.
        let series: Vec<(String, Vec<f64>, Vec<f64>)> = def
            .controllers
            .iter()
            .map(|c| {
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .filter(|r| &r.controller == c && r.completed)
                    .filter_map(|r| {
                        r.metrics[j].map(|y| (key.map(|k| r.values[k]).unwrap_or(0.0), y))
                    })
                    .collect();
                (
                    c.clone(),
                    pts.iter().map(|p| p.0).collect(),
                    pts.iter().map(|p| p.1).collect(),
                )
            })
            .collect();
        let title = format!("{}: {metric}, {} runs", def.scenario, def.runs);
        match key {
            None => {
                let groups: Vec<(&str, &[f64])> = series
                    .iter()
                    .map(|(c, _, y)| (c.as_str(), y.as_slice()))
                    .collect();
                plot::distributions(
                    &dir.join(format!("dist_{metric}")),
                    &title,
                    metric,
                    &groups,
                    svg,
                )
            }
            Some(k) => {
                let groups: Vec<(&str, &[f64], &[f64])> = series
                    .iter()
                    .map(|(c, x, y)| (c.as_str(), x.as_slice(), y.as_slice()))
                    .collect();
                let vkey = def.vary[k].key();
                plot::scatter(
                    &dir.join(format!("{metric}_vs_{}", file_key(vkey))),
                    &title,
                    vkey,
                    metric,
                    &groups,
                    svg,
                )
            }
        }
    })
}

/// Parse `I/N`.
fn parse_shard(text: &str) -> Result<(usize, usize), InputError> {
    let bad = || {
        InputError(format!(
            "--shard {text}: expected I/N with 0 <= I < N (e.g. 0/4)"
        ))
    };
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// `neuroquad sweep`.
pub fn sweep(args: SweepArgs) -> Result<std::process::ExitCode> {
    let mut spec = SpecFile::default();
    let mut spec_dir = PathBuf::from(".");
    if let Some(p) = &args.spec {
        let text = std::fs::read_to_string(p)
            .map_err(|e| InputError(format!("--spec {}: {e}", p.display())))?;
        spec = toml::from_str(&text).map_err(|e| InputError(format!("{}: {e}", p.display())))?;
        spec_dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
    }
    let scenario = match (args.scenario, spec.scenario) {
        (Some(s), _) => s,
        // A scenario file named in a spec is relative to the spec (a built-in name is not a file).
        (None, Some(s)) if spec_dir.join(&s).is_file() => spec_dir.join(&s).display().to_string(),
        (None, Some(s)) => s,
        (None, None) => {
            return Err(
                InputError("give a SCENARIO (or a --spec file that names one)".into()).into(),
            )
        }
    };
    let runs = args
        .runs
        .or(spec.runs)
        .ok_or_else(|| InputError("give --runs N (or `runs` in the --spec file)".into()))?;
    let mut controllers = spec.controllers;
    controllers.extend(args.controllers);
    let mut set = spec.set;
    set.extend(args.set);
    let mut vary = spec.vary;
    vary.extend(args.vary);
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let plan = Plan::new(
        &scenario,
        runs,
        args.seed.or(spec.seed),
        controllers,
        set,
        &vary,
    )?;
    let def = &plan.def;
    let out = args
        .out
        .unwrap_or_else(|| Path::new("out").join("sweep").join(&def.scenario));
    let indices: Vec<usize> = match shard {
        Some((i, n)) => (0..runs).filter(|k| k % n == i).collect(),
        None => (0..runs).collect(),
    };
    let threads = rayon::current_num_threads();
    eprintln!(
        "sweep {}: {} runs x {} controller(s){} on {threads} thread(s) -> {}",
        def.scenario,
        indices.len(),
        def.controllers.len(),
        shard
            .map(|(i, n)| format!(" (shard {i}/{n} of {runs})"))
            .unwrap_or_default(),
        out.display()
    );
    let wall = Instant::now();
    let mut rows = plan.run_all(&indices, std::io::stderr().is_terminal());
    let flight_s = wall.elapsed().as_secs_f64();
    write_results(&out, def, &mut rows, !args.no_figures)?;
    if let Some((i, n)) = shard {
        write_json(
            &out.join("shard.json"),
            &ShardFile {
                definition: def.clone(),
                shard: i,
                shards: n,
                indices: indices.clone(),
            },
        )?;
    }
    write_json(
        &out.join("timing.json"),
        &serde_json::json!({
            "wall_s": wall.elapsed().as_secs_f64(),
            "flight_wall_s": flight_s,
            "threads": threads,
            "runs": indices.len(),
            "controllers": def.controllers.len(),
        }),
    )?;
    print_table(def, &rows);
    println!(
        "replay one row: {}   ({} s in all)",
        def.replay,
        format_args!("{:.1}", wall.elapsed().as_secs_f64())
    );
    Ok(std::process::ExitCode::SUCCESS)
}

/// The per-controller overview on stdout.
fn print_table(def: &Definition, rows: &[Row]) {
    let j = def.metrics.iter().position(|m| m == "pos_rmse_m");
    println!(
        "{:<20} {:>5} {:>8} {:>8} {:>14} {:>14} {:>14}",
        "controller", "runs", "failed", "rate", "median rmse m", "p95 rmse m", "max rmse m"
    );
    for s in controller_stats(def, rows) {
        let st = j.map(|j| &s.metrics.0[j].1);
        let f = |v: Option<f64>| v.map(|v| format!("{v:.4}")).unwrap_or_else(|| "n/a".into());
        println!(
            "{:<20} {:>5} {:>8} {:>7.1}% {:>14} {:>14} {:>14}",
            s.controller,
            s.runs,
            s.failures,
            100.0 * s.failure_rate,
            f(st.and_then(|s| s.median)),
            f(st.and_then(|s| s.p95)),
            f(st.and_then(|s| s.max)),
        );
    }
}

/// The first top-level field in which two definitions differ (for merge's message).
fn first_difference(a: &Definition, b: &Definition) -> String {
    let (a, b) = (
        serde_json::to_value(a).unwrap_or_default(),
        serde_json::to_value(b).unwrap_or_default(),
    );
    if let (Some(a), Some(b)) = (a.as_object(), b.as_object()) {
        for (k, v) in a {
            if b.get(k) != Some(v) {
                return k.clone();
            }
        }
    }
    "definition".into()
}

/// `neuroquad merge`.
pub fn merge(
    dirs: &[PathBuf],
    out: Option<PathBuf>,
    no_figures: bool,
) -> Result<std::process::ExitCode> {
    if dirs.is_empty() {
        return Err(InputError("give the shard folders to merge".into()).into());
    }
    let mut shards = Vec::new();
    for d in dirs {
        let p = d.join("shard.json");
        let text = std::fs::read_to_string(&p).map_err(|e| {
            InputError(format!(
                "{}: {e} (is {} a folder written by `neuroquad sweep --shard`?)",
                p.display(),
                d.display()
            ))
        })?;
        let s: ShardFile =
            serde_json::from_str(&text).map_err(|e| InputError(format!("{}: {e}", p.display())))?;
        shards.push((d.clone(), s));
    }
    let (d0, s0) = &shards[0];
    let def = s0.definition.clone();
    for (d, s) in &shards[1..] {
        if s.definition != def {
            return Err(InputError(format!(
                "{} and {} are shards of different sweeps (their `{}` differ)",
                d0.display(),
                d.display(),
                first_difference(&def, &s.definition)
            ))
            .into());
        }
        if s.shards != s0.shards {
            return Err(InputError(format!(
                "{} is shard {}/{} but {} is shard {}/{}: a sweep split two different ways",
                d0.display(),
                s0.shard,
                s0.shards,
                d.display(),
                s.shard,
                s.shards
            ))
            .into());
        }
    }
    let n = s0.shards;
    let mut owner: Vec<Option<&PathBuf>> = vec![None; n];
    for (d, s) in &shards {
        if let Some(prev) = owner[s.shard] {
            return Err(InputError(format!(
                "{} and {} are both shard {}/{n}: overlapping shards",
                prev.display(),
                d.display(),
                s.shard
            ))
            .into());
        }
        owner[s.shard] = Some(d);
    }
    let missing: Vec<String> = (0..n)
        .filter(|i| owner[*i].is_none())
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(InputError(format!("missing shard(s) {}", missing.join(", "))).into());
    }
    let mut rows = Vec::new();
    for (d, _) in &shards {
        let p = d.join("sweep.csv");
        let bytes = std::fs::read(&p).map_err(|e| InputError(format!("{}: {e}", p.display())))?;
        rows.extend(from_csv(&def, &bytes, &p)?);
    }
    // Every (run, controller) exactly once: a truncated or hand-edited shard is refused.
    let mut seen = BTreeSet::new();
    for r in &rows {
        if r.index >= def.runs || !def.controllers.contains(&r.controller) {
            return Err(InputError(format!(
                "row for run {} / {} does not belong to this sweep",
                r.index, r.controller
            ))
            .into());
        }
        if !seen.insert((r.index, r.controller.clone())) {
            return Err(InputError(format!(
                "run {} / {} appears in more than one shard row",
                r.index, r.controller
            ))
            .into());
        }
    }
    let expected = def.runs * def.controllers.len();
    if seen.len() != expected {
        let first = (0..def.runs)
            .flat_map(|i| def.controllers.iter().map(move |c| (i, c.clone())))
            .find(|k| !seen.contains(k));
        return Err(InputError(format!(
            "the shards hold {} of the sweep's {expected} rows (first missing: run {:?})",
            seen.len(),
            first
        ))
        .into());
    }
    let out = out.unwrap_or_else(|| Path::new("out").join("sweep").join(&def.scenario));
    write_results(&out, &def, &mut rows, !no_figures)?;
    let timings: Vec<serde_json::Value> = shards
        .iter()
        .map(|(d, _)| {
            std::fs::read_to_string(d.join("timing.json"))
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok())
                .unwrap_or(serde_json::Value::Null)
        })
        .collect();
    write_json(
        &out.join("timing.json"),
        &serde_json::json!({ "shards": timings }),
    )?;
    eprintln!(
        "merged {n} shard(s), {} rows -> {}",
        rows.len(),
        out.display()
    );
    print_table(&def, &rows);
    Ok(std::process::ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_hand_computed_values() {
        // Sorted: 1 2 3 4 5 6 7 8 9 10. Median at position 4.5 -> 5.5; p95 at position
        // 9 * 0.95 = 8.55 -> 9 + 0.55 * (10 - 9) = 9.55.
        let s = stats(&[10.0, 1.0, 9.0, 2.0, 8.0, 3.0, 7.0, 4.0, 6.0, 5.0]);
        assert_eq!(s.n, 10);
        assert_eq!(s.median, Some(5.5));
        assert!((s.p95.unwrap() - 9.55).abs() < 1e-12);
        assert_eq!(s.max, Some(10.0));
        // Odd count: the middle value; p95 of [0, 1, 2, 3, 4] at position 3.8 -> 3.8.
        let s = stats(&[4.0, 0.0, 2.0, 3.0, 1.0]);
        assert_eq!(s.median, Some(2.0));
        assert!((s.p95.unwrap() - 3.8).abs() < 1e-12);
        let one = stats(&[7.0]);
        assert_eq!(
            (one.median, one.p95, one.max),
            (Some(7.0), Some(7.0), Some(7.0))
        );
        let none = stats(&[]);
        assert_eq!((none.n, none.median, none.p95), (0, None, None));
    }

    #[test]
    fn vary_specs_parse_and_pick() {
        let u = Vary::parse("plant.cd=0.01..0.1").unwrap();
        assert_eq!(
            u,
            Vary::Uniform {
                key: "plant.cd".into(),
                lo: 0.01,
                hi: 0.1
            }
        );
        assert_eq!(u.pick(0.0), 0.01);
        let l = Vary::parse("wind.mean_speed_m_s=0,2,5").unwrap();
        assert_eq!(l.pick(0.0), 0.0);
        assert_eq!(l.pick(0.5), 2.0);
        assert_eq!(l.pick(0.999), 5.0);
        let e = Vary::parse("plant.cd=0.1..0.01").unwrap_err();
        assert!(e.0.contains("plant.cd") && e.0.contains("inverted"), "{e}");
        assert!(Vary::parse("plant.cd=a..1")
            .unwrap_err()
            .0
            .contains("plant.cd"));
        assert!(Vary::parse("plant.cd").is_err());
    }

    #[test]
    fn seeds_and_draws_are_fixed_functions_of_the_sweep_seed_and_index() {
        assert_eq!(run_seed(1, 3), derive_seed(1, 3));
        assert_ne!(run_seed(1, 3), run_seed(1, 4));
        let u = uniform(run_seed(1, 3), 0);
        assert!((0.0..1.0).contains(&u));
        assert_eq!(u, uniform(run_seed(1, 3), 0));
        assert_ne!(u, uniform(run_seed(1, 3), 1));
    }

    #[test]
    fn shards_parse() {
        assert_eq!(parse_shard("1/4").unwrap(), (1, 4));
        assert!(parse_shard("4/4").is_err());
        assert!(parse_shard("0/0").is_err());
        assert!(parse_shard("x").is_err());
    }
}
