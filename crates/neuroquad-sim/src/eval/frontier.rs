//! The robustness frontier: where each controller breaks, one axis of the world at a
//! time. Each axis is a list of values of one or more scenario keys set together (the model's
//! mass and inertia error is one axis of two keys); every point of every axis is an ordinary
//! [`sweep`] of `seeds` runs of every controller, flown into its own folder,
//! and the frontier is those sweeps' failure rate and position-RMSE statistics against each
//! axis.
//!
//! ```toml
//! scenario = "circle_wind_real"
//! seeds = 3                      # runs per point (the same run seeds at every point)
//! seed = 9                       # the sweeps' seed (default: the scenario's)
//! controllers = []               # default: every controller (`controllers::NAMES`)
//! set = []                       # KEY=VALUE for every run, before the axis keys
//!
//! [[axes]]
//! name = "mass_inertia"          # folder and figure name (see `crate::name`)
//! label = "model mass and inertia scale"
//! keys = ["controller.model.mass_scale", "controller.model.inertia_scale"]
//! values = [0.7, 1.0, 1.3]
//! ```
//!
//! Files in `OUT/` (written by [`fly`]):
//!
//! - `<axis>/<i>/`: point `i` of the axis, a complete sweep folder (`sweep.csv`, `sweep.json`,
//!   `timing.json`; no figures). Its `definition.set` is the spec's `set` then the axis keys at
//!   the point's value, so any row replays with `neuroquad run` as any sweep row does;
//! - `frontier.csv`: one row per axis, point and controller: `axis, value, controller, runs,
//!   failures, failure_rate`, then `n, median, p95, max` of `pos_rmse_m` over the completed
//!   runs (empty when none completed);
//! - `frontier.json`: the spec and the same rows.
//!
//! Determinism and resumption: every point is a sweep with the spec's seed, so it has the
//! sweeps' guarantees (the same bytes for any thread count; rows journalled as they finish). A
//! point whose folder already holds the results of the same definition is read, not flown; an
//! interrupted point continues from its journal. Running the same spec again therefore flies
//! only what is missing and writes the same `frontier.csv` and `frontier.json`.

use crate::controllers::NAMES;
use crate::eval::files::{write_atomic, write_json, FileError};
use crate::eval::folder::{claim_as, Kind, Replace};
use crate::eval::number::text as fmt_f64;
use crate::eval::sweep::{self, controller_stats, from_csv, Definition, Plan, Row, SweepSpec};
use crate::eval::EvalError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The metric the frontier reports besides the failure rate.
pub const METRIC: &str = "pos_rmse_m";

/// A frontier request (a spec file; see the module documentation).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FrontierSpec {
    /// Scenario file (relative to the spec) or built-in name.
    pub scenario: String,
    /// Runs per point.
    pub seeds: usize,
    /// The sweeps' seed (default: the scenario's).
    #[serde(default)]
    pub seed: Option<u64>,
    /// Controllers, in row order (empty: every controller).
    #[serde(default)]
    pub controllers: Vec<String>,
    /// `KEY=VALUE` for every run, before the axis keys.
    #[serde(default)]
    pub set: Vec<String>,
    /// The axes, each swept alone.
    pub axes: Vec<Axis>,
}

/// One axis: keys set together to each value in turn.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// Folder and figure name.
    pub name: String,
    /// The x-axis label of its figure (default: the keys).
    #[serde(default)]
    pub label: Option<String>,
    /// Dotted scenario keys, each set to the value.
    pub keys: Vec<String>,
    /// The points.
    pub values: Vec<f64>,
}

impl Axis {
    /// The figure's x-axis label.
    pub fn label(&self) -> String {
        self.label.clone().unwrap_or_else(|| self.keys.join(", "))
    }

    /// The `KEY=VALUE` settings of the point `value`.
    pub fn settings(&self, value: f64) -> Vec<String> {
        self.keys
            .iter()
            .map(|k| format!("{k}={}", fmt_f64(value)))
            .collect()
    }
}

/// One row of `frontier.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointStats {
    /// Axis name.
    pub axis: String,
    /// The axis value.
    pub value: f64,
    /// Controller.
    pub controller: String,
    /// Runs flown.
    pub runs: usize,
    /// Runs that did not fly the whole duration.
    pub failures: usize,
    /// `failures / runs`.
    pub failure_rate: f64,
    /// Completed runs scored.
    pub n: usize,
    /// Median [`METRIC`] over the completed runs.
    pub median: Option<f64>,
    /// 95th percentile of [`METRIC`].
    pub p95: Option<f64>,
    /// Largest [`METRIC`].
    pub max: Option<f64>,
}

/// A flown frontier.
#[derive(Debug, Clone, Serialize)]
pub struct Frontier {
    /// What was asked.
    pub spec: FrontierSpec,
    /// Every axis, point and controller, in spec order.
    pub points: Vec<PointStats>,
}

impl FrontierSpec {
    /// Parse spec text (unknown keys are errors naming the key).
    pub fn from_toml(text: &str) -> Result<FrontierSpec, EvalError> {
        toml::from_str(text)
            .map_err(|e| EvalError::input("frontier spec", crate::error::toml_message(text, &e)))
    }

    /// Read a spec file; a scenario file it names is taken relative to the spec's folder.
    pub fn from_file(path: &Path) -> Result<FrontierSpec, EvalError> {
        let key = || format!("spec {}", path.display());
        let text = crate::eval::files::read_input(path)
            .map_err(|e| EvalError::input(key(), e.to_string()))?;
        let mut spec: FrontierSpec = toml::from_str(&text)
            .map_err(|e| EvalError::input(key(), crate::error::toml_message(&text, &e)))?;
        if let Some(dir) = path.parent() {
            let beside = dir.join(&spec.scenario);
            if beside.is_file() {
                spec.scenario = beside.display().to_string();
            }
        }
        Ok(spec)
    }

    /// The controllers flown.
    pub fn controllers(&self) -> Vec<String> {
        if self.controllers.is_empty() {
            NAMES.iter().map(|s| s.to_string()).collect()
        } else {
            self.controllers.clone()
        }
    }

    /// The sweep of point `value` of `axis`.
    pub fn point(&self, axis: &Axis, value: f64) -> SweepSpec {
        let mut set = self.set.clone();
        set.extend(axis.settings(value));
        SweepSpec {
            scenario: Some(self.scenario.clone()),
            runs: Some(self.seeds),
            seed: self.seed,
            controllers: self.controllers(),
            set,
            vary: Vec::new(),
        }
    }

    /// Every point's plan, in spec order, checked before anything flies (a bad key or value is
    /// an input error naming the axis and the key).
    pub fn plans(&self) -> Result<Vec<(usize, f64, Plan)>, EvalError> {
        if self.axes.is_empty() {
            return Err(EvalError::input("axes", "no axis given ([[axes]])"));
        }
        if self.seeds == 0 {
            return Err(EvalError::input(
                "seeds",
                "must be at least 1 (the seeds each point flies)",
            ));
        }
        let mut out = Vec::new();
        let mut names = std::collections::BTreeSet::new();
        for (a, axis) in self.axes.iter().enumerate() {
            let key = format!("axes[{a}]");
            crate::name::check_name(&format!("{key}.name"), &axis.name).map_err(|e| {
                EvalError::Config {
                    origin: "frontier spec".into(),
                    error: e,
                }
            })?;
            if !names.insert(axis.name.clone()) {
                return Err(EvalError::input(
                    format!("{key}.name"),
                    format!("`{}` names two axes", axis.name),
                ));
            }
            if axis.keys.is_empty() || axis.values.is_empty() {
                return Err(EvalError::input(
                    key,
                    "an axis needs at least one key and one value",
                ));
            }
            for (i, &v) in axis.values.iter().enumerate() {
                // A value listed twice would fly the same point twice and show it twice: most
                // likely a typo for another value, so it is refused rather than dropped.
                if let Some(j) = axis.values[..i].iter().position(|&u| u == v) {
                    return Err(EvalError::input(
                        format!("axes[{a}].values ({})", axis.name),
                        format!(
                            "lists {} twice (values[{j}] and values[{i}]): each point is \
                             flown once; remove one or give the value you meant",
                            fmt_f64(v)
                        ),
                    ));
                }
                let plan = Plan::new(&self.point(axis, v)).map_err(|e| {
                    EvalError::input(
                        format!("axes[{a}] ({}) = {}", axis.name, fmt_f64(v)),
                        e.to_string(),
                    )
                })?;
                out.push((a, v, plan));
            }
        }
        Ok(out)
    }
}

/// Where point `i` of `axis` lives under `out`.
pub fn point_dir(out: &Path, axis: &Axis, i: usize) -> PathBuf {
    out.join(&axis.name).join(format!("{i:02}"))
}

/// The rows of a finished point folder, if it holds the results of `def`.
fn finished(dir: &Path, def: &Definition) -> Option<Vec<Row>> {
    #[derive(Deserialize)]
    struct Head {
        definition: Definition,
    }
    let json = std::fs::read_to_string(dir.join("sweep.json")).ok()?;
    let head: Head = serde_json::from_str(&json).ok()?;
    if &head.definition != def {
        return None;
    }
    let csv = std::fs::read(dir.join("sweep.csv")).ok()?;
    from_csv(def, &csv, &dir.join("sweep.csv")).ok()
}

/// Fly (or read) every point of `spec` into `out` and write `frontier.csv` and
/// `frontier.json`. `progress(flown, total)` is called after each point. `out` must be new,
/// empty or a folder neuroquad wrote ([`folder`](crate::eval::folder)).
pub fn fly(
    spec: &FrontierSpec,
    out: &Path,
    progress: &dyn Fn(usize, usize),
) -> Result<Frontier, EvalError> {
    fly_with(spec, out, Replace::Owned, progress)
}

/// [`fly`], replacing what `replace` allows (at `out` and at each point's folder).
pub fn fly_with(
    spec: &FrontierSpec,
    out: &Path,
    replace: Replace,
    progress: &dyn Fn(usize, usize),
) -> Result<Frontier, EvalError> {
    let plans = spec.plans()?;
    claim_as(out, Some(Kind::Frontier), replace)?;
    let mut points = Vec::new();
    let total = plans.len();
    let mut index_in_axis = vec![0usize; spec.axes.len()];
    for (done, (a, value, plan)) in plans.iter().enumerate() {
        let axis = &spec.axes[*a];
        let dir = point_dir(out, axis, index_in_axis[*a]);
        index_in_axis[*a] += 1;
        let def = plan.definition();
        let rows = match finished(&dir, def) {
            Some(rows) => rows,
            None => {
                let wall = std::time::Instant::now();
                let flown = sweep::fly_with(plan, &dir, None, true, replace, &|| {})?;
                let rows = flown.rows.clone();
                flown.commit(wall.elapsed().as_secs_f64())?;
                rows
            }
        };
        for s in controller_stats(def, &rows) {
            let m = s.metric(METRIC);
            points.push(PointStats {
                axis: axis.name.clone(),
                value: *value,
                controller: s.controller.clone(),
                runs: s.runs,
                failures: s.failures,
                failure_rate: s.failure_rate,
                n: m.map_or(0, |m| m.n),
                median: m.and_then(|m| m.median),
                p95: m.and_then(|m| m.p95),
                max: m.and_then(|m| m.max),
            });
        }
        progress(done + 1, total);
    }
    let frontier = Frontier {
        spec: spec.clone(),
        points,
    };
    write(out, &frontier)?;
    Ok(frontier)
}

/// The header of `frontier.csv`.
pub const HEADER: [&str; 10] = [
    "axis",
    "value",
    "controller",
    "runs",
    "failures",
    "failure_rate",
    "pos_rmse_m.n",
    "pos_rmse_m.median",
    "pos_rmse_m.p95",
    "pos_rmse_m.max",
];

/// `frontier.csv`'s bytes.
pub fn to_csv(points: &[PointStats]) -> Vec<u8> {
    let opt = |v: Option<f64>| v.map(fmt_f64).unwrap_or_default();
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut put = |rec: Vec<String>| {
        w.write_record(rec)
            .expect("a CSV record in memory cannot fail")
    };
    put(HEADER.iter().map(|s| s.to_string()).collect());
    for p in points {
        put(vec![
            p.axis.clone(),
            fmt_f64(p.value),
            p.controller.clone(),
            p.runs.to_string(),
            p.failures.to_string(),
            fmt_f64(p.failure_rate),
            p.n.to_string(),
            opt(p.median),
            opt(p.p95),
            opt(p.max),
        ]);
    }
    w.into_inner().expect("an in-memory writer cannot fail")
}

/// Write `frontier.csv` and `frontier.json` into `out`, each atomically.
pub fn write(out: &Path, f: &Frontier) -> Result<(), FileError> {
    write_atomic(&out.join("frontier.csv"), &to_csv(&f.points))?;
    write_json(&out.join("frontier.json"), f)
}
