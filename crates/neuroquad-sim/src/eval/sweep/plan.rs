//! A sweep's plan: the checked inputs ([`Plan::new`]), the seed and sampled values of each run,
//! and flying the runs in parallel ([`Plan::run`]).

use crate::eval::run::{check_controller, summarise_cancellable};
use crate::eval::sweep::{Definition, Row, SweepSpec};
use crate::eval::table::{self, Column};
use crate::eval::EvalError;
use crate::overrides;
use crate::runner::{derive_seed, Cancel};
use crate::scenario::Scenario;
use crate::source::{load_value, ScenarioSource};
use crate::Simulation;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// Stream of [`derive_seed`] that the sampled values of a run come from (`+ j` for key `j`);
/// far from the runner's own streams (1, 2, 3), which are also derived from the run seed.
const SAMPLE_STREAM: u64 = 1 << 32;

/// Most runs one sweep (or one shard's definition) may ask for; more is a typo, not a plan.
pub const MAX_RUNS: usize = 10_000_000;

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
    pub fn parse(text: &str) -> Result<Vary, EvalError> {
        let (key, spec) = text.split_once('=').ok_or_else(|| {
            EvalError::input(
                format!("vary {text}"),
                "expected KEY=LO..HI or KEY=A,B,C (e.g. plant.cd=0.01..0.1)",
            )
        })?;
        let key = key.trim().to_string();
        overrides::parse_path(&key).map_err(|e| EvalError::Config {
            origin: "vary".into(),
            error: e,
        })?;
        let bad = |reason: String| EvalError::input(format!("vary {key}"), reason);
        let num = |s: &str| -> Result<f64, EvalError> {
            let s = s.trim();
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(bad(format!("`{s}` is not a finite number"))),
            }
        };
        if let Some((lo, hi)) = spec.split_once("..") {
            let (lo, hi) = (num(lo)?, num(hi)?);
            if lo > hi {
                return Err(bad(format!(
                    "inverted range {lo}..{hi} (LO must not exceed HI)"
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

/// The seed of run `index`.
pub fn run_seed(sweep_seed: u64, index: usize) -> u64 {
    derive_seed(sweep_seed, index as u64)
}

/// The uniform draw in [0, 1) for varied key `j` of the run with seed `seed_i`.
pub fn uniform(seed_i: u64, j: usize) -> f64 {
    (derive_seed(seed_i, SAMPLE_STREAM + j as u64) >> 11) as f64 / (1u64 << 53) as f64
}

/// A prepared sweep: its definition, the base scenario value and the metric columns.
#[derive(Debug, Clone)]
pub struct Plan {
    def: Definition,
    base: toml::Value,
    columns: Vec<Column>,
    /// Polled before each run and inside it ([`Plan::cancel_on`]).
    cancel: Cancel,
}

/// What the controllers of one run share ([`Plan::prepare`]).
struct Prepared {
    index: usize,
    seed: u64,
    values: Vec<f64>,
    /// The run's simulation, or why there is none (the error of each of its rows).
    sim: Result<Simulation, String>,
}

/// A panic's message as a row's error.
fn panicked(panic: Box<dyn std::any::Any + Send>) -> String {
    let msg = panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "unknown panic".into());
    format!("panicked: {msg}")
}

/// The scenario made invalid by `key = x`, as an input error naming the varied key.
fn vary_invalid(key: &str, x: f64, e: impl std::fmt::Display) -> EvalError {
    EvalError::input(
        format!("vary {key}={}", crate::error::Num(x)),
        format!("the scenario is invalid: {e}"),
    )
}

impl Plan {
    /// Check the inputs and build the definition. Every mistake is an input error naming the
    /// key (`runs`, `vary plant.cdd`, `controller`, the scenario's own dotted keys).
    pub fn new(spec: &SweepSpec) -> Result<Plan, EvalError> {
        let scenario_arg = spec.scenario.as_deref().ok_or_else(|| {
            EvalError::input(
                "scenario",
                "no scenario given (an argument, or `scenario` in the spec)",
            )
        })?;
        let runs = spec.runs.ok_or_else(|| {
            EvalError::input(
                "runs",
                "no number of runs given (a flag, or `runs` in the spec)",
            )
        })?;
        if runs == 0 || runs > MAX_RUNS {
            return Err(EvalError::input(
                "runs",
                format!("must be between 1 and {MAX_RUNS} (got {runs})"),
            ));
        }
        let source = ScenarioSource::from_arg(scenario_arg);
        let base = load_value(&source, &spec.set)?;
        let sc = Scenario::from_value(base.clone()).map_err(|e| EvalError::Config {
            origin: scenario_arg.to_string(),
            error: e,
        })?;
        let vary = spec
            .vary
            .iter()
            .map(|t| Vary::parse(t))
            .collect::<Result<Vec<_>, _>>()?;
        let mut seen = BTreeSet::new();
        for v in &vary {
            if !seen.insert(v.key().to_string()) {
                return Err(EvalError::input(
                    format!("vary {}", v.key()),
                    "the key is varied twice",
                ));
            }
            // Every end of every range must make a valid scenario: a typo, a key of the wrong
            // type or a value out of range is refused here rather than failing every run.
            // A draw strictly inside a range is checked too: integer keys (`plant.substeps`)
            // accept whole-number ends but no value between them.
            for x in v.extremes().into_iter().chain([v.pick(0.37)]) {
                let mut trial = base.clone();
                overrides::apply(&mut trial, v.key(), toml::Value::Float(x)).map_err(|e| {
                    EvalError::Config {
                        origin: "vary".into(),
                        error: e,
                    }
                })?;
                Scenario::from_value(trial).map_err(|e| vary_invalid(v.key(), x, e))?;
            }
        }
        // The number of mass phases (and so the metric columns) is the same for every run: the
        // varied keys are fixed paths. Take it from run 0's scenario.
        let mut v0 = base.clone();
        for v in &vary {
            overrides::apply(&mut v0, v.key(), toml::Value::Float(v.pick(0.0)))
                .map_err(|e| vary_invalid(v.key(), v.pick(0.0), e))?;
        }
        let run0 = Scenario::from_value(v0).unwrap_or_else(|_| sc.clone());
        let phases = run0.events.len() + 1;
        // Likewise the laps of a periodic path (a varied period or duration would change them:
        // each run fills the lap columns it flew).
        let laps = run0.trajectory.path.period_s().map_or(0, |p| {
            crate::eval::metrics::complete_laps(run0.settle_s, run0.duration_s, p)
        });
        let controllers = if spec.controllers.is_empty() {
            vec![sc
                .controller
                .name
                .clone()
                .unwrap_or_else(|| crate::controllers::DEFAULT.to_string())]
        } else {
            spec.controllers.clone()
        };
        for c in &controllers {
            check_controller(c, "controller").map_err(|e| EvalError::Config {
                origin: "sweep".into(),
                error: e,
            })?;
        }
        crate::eval::compare::distinct("controller", controllers.iter().map(String::as_str))?;
        let mut replay =
            format!("neuroquad run {scenario_arg} --seed {{seed}} --controller {{controller}}");
        for s in &spec.set {
            replay.push_str(&format!(" --set '{s}'"));
        }
        for v in &vary {
            replay.push_str(&format!(" --set '{}={{{}}}'", v.key(), v.key()));
        }
        let columns = table::columns_with_laps(phases, laps);
        let def = Definition {
            scenario: sc.name.clone(),
            runs,
            seed: spec.seed.unwrap_or(sc.seed),
            seed_formula: "seed_i = derive_seed(seed, i); value of key j = pick(u), u = (derive_seed(seed_i, 2^32 + j) >> 11) / 2^53; derive_seed = SplitMix64 of (seed ^ stream * 0x9E3779B97F4A7C15)".into(),
            controllers,
            set: spec.set.clone(),
            vary,
            metrics: columns.iter().map(|c| c.name.clone()).collect(),
            base_toml: toml::to_string(&base).map_err(|e| {
                EvalError::input("scenario", format!("cannot be written back as TOML: {e}"))
            })?,
            replay,
        };
        Ok(Plan {
            def,
            base,
            columns,
            cancel: Cancel::NEVER,
        })
    }

    /// Stop flying once `cancel` is raised: the runs not finished are not handed to
    /// `finished`/`progress` (so never journalled), [`fly`](super::fly) returns
    /// [`EvalError::Cancelled`], and [`Plan::run`]'s rows are to be dropped (check the flag).
    pub fn cancel_on(&mut self, cancel: Cancel) {
        self.cancel = cancel;
    }

    /// Whether the flag of [`Plan::cancel_on`] was raised.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.is_cancelled()
    }

    /// The definition.
    pub fn definition(&self) -> &Definition {
        &self.def
    }

    /// The values of the varied keys for the run with seed `seed`.
    pub fn values(&self, seed: u64) -> Vec<f64> {
        (0..self.def.vary.len())
            .map(|j| self.def.vary[j].pick(uniform(seed, j)))
            .collect()
    }

    /// Fly run `index` with `controller`. Never fails: a problem is the row's error.
    pub fn run_one(&self, index: usize, controller: &str) -> Row {
        let run = self.prepare(index);
        self.fly_prepared(&run, controller)
    }

    /// Run `index`'s seed, values and simulation: what every controller of the run shares.
    fn prepare(&self, index: usize) -> Prepared {
        let seed = run_seed(self.def.seed, index);
        let values = self.values(seed);
        let sim = if self.cancel.is_cancelled() {
            Err("cancelled".to_string())
        } else {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                self.simulation(seed, &values)
            }))
            .unwrap_or_else(|panic| Err(panicked(panic)))
        };
        Prepared {
            index,
            seed,
            values,
            sim,
        }
    }

    /// Fly the prepared run with `controller`. Never fails: a problem is the row's error.
    fn fly_prepared(&self, run: &Prepared, controller: &str) -> Row {
        let mut row = Row {
            index: run.index,
            seed: run.seed,
            controller: controller.to_string(),
            values: run.values.clone(),
            metrics: vec![None; self.columns.len()],
            completed: false,
            error: None,
        };
        if self.cancel.is_cancelled() {
            row.error = Some("cancelled".into());
            return row;
        }
        let sim = match &run.sim {
            Ok(sim) => sim,
            Err(e) => {
                row.error = Some(e.clone());
                return row;
            }
        };
        let flown = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            summarise_cancellable(sim, controller, &self.cancel)
                .map_err(|e| e.to_string())?
                .ok_or_else(|| "cancelled".to_string())
        }));
        match flown {
            Ok(Ok(summary)) => {
                row.metrics = table::values(&self.columns, &summary);
                row.completed = summary.completed;
                row.error = summary.error;
            }
            Ok(Err(e)) => row.error = Some(e),
            Err(panic) => row.error = Some(panicked(panic)),
        }
        row
    }

    /// Run `seed`'s scenario (the base with the sampled `values`) as a simulation.
    fn simulation(&self, seed: u64, values: &[f64]) -> Result<Simulation, String> {
        let mut v = self.base.clone();
        for (vary, x) in self.def.vary.iter().zip(values) {
            overrides::apply(&mut v, vary.key(), toml::Value::Float(*x))
                .map_err(|e| format!("setting {e}"))?;
        }
        let mut sc = Scenario::from_value(v).map_err(|e| format!("invalid scenario: {e}"))?;
        sc.seed = seed;
        Simulation::new(sc).map_err(|e| format!("invalid scenario: {e}"))
    }

    /// Fly `indices` × every controller in parallel, collected in index then controller order
    /// whatever thread finished first (the rows do not depend on the number of threads).
    /// `progress` is called once per finished row, from the worker threads.
    pub fn run(&self, indices: &[usize], progress: &(dyn Fn() + Sync)) -> Vec<Row> {
        self.run_jobs(&self.jobs(indices), &|_| progress())
    }

    /// Every `(run, controller)` of `indices`, in row order.
    pub fn jobs(&self, indices: &[usize]) -> Vec<(usize, String)> {
        indices
            .iter()
            .flat_map(|&i| self.def.controllers.iter().map(move |c| (i, c.clone())))
            .collect()
    }

    /// Fly `jobs` in parallel; `finished` is called with each row as soon as it is flown (from
    /// the worker threads: the journal appends it there). Rows come back in `jobs` order.
    ///
    /// The consecutive jobs of one run share its simulation (the scenario parsed, validated
    /// and built once, its reference generated once), and its controllers fly in parallel.
    pub fn run_jobs(&self, jobs: &[(usize, String)], finished: &(dyn Fn(&Row) + Sync)) -> Vec<Row> {
        let runs: Vec<&[(usize, String)]> = jobs.chunk_by(|a, b| a.0 == b.0).collect();
        let rows: Vec<Vec<Row>> = runs
            .par_iter()
            .map(|run| {
                let prepared = self.prepare(run[0].0);
                run.par_iter()
                    .map(|(_, c)| {
                        let r = self.fly_prepared(&prepared, c);
                        if !self.cancel.is_cancelled() {
                            finished(&r);
                        }
                        r
                    })
                    .collect()
            })
            .collect();
        rows.into_iter().flatten().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let e = Vary::parse("plant.cd=0.1..0.01").unwrap_err().to_string();
        assert!(e.contains("plant.cd") && e.contains("inverted"), "{e}");
        let e = Vary::parse("plant.cd=a..1").unwrap_err().to_string();
        assert!(e.contains("plant.cd"), "{e}");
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
    fn a_plan_refuses_bad_input_by_name() {
        let spec = |vary: &[&str], runs: usize| SweepSpec {
            scenario: Some("circle_wind".into()),
            runs: Some(runs),
            vary: vary.iter().map(|s| s.to_string()).collect(),
            ..SweepSpec::default()
        };
        let err = |s: SweepSpec| Plan::new(&s).unwrap_err().to_string();
        assert!(err(spec(&[], 0)).contains("runs"));
        assert!(err(spec(&["plant.cdd=0..1"], 2)).contains("plant.cdd"));
        assert!(err(spec(&["plant.cd=-1..0.1"], 2)).contains("plant.cd"));
        assert!(err(spec(&["plant.cd=0..1", "plant.cd=1,2"], 2)).contains("twice"));
        assert!(err(spec(&["plant.substeps=1..4"], 2)).contains("plant.substeps"));
        let plan = Plan::new(&spec(&["plant.cd=0.01..0.1"], 3)).unwrap();
        assert_eq!(plan.definition().controllers, ["neural-smc"]);
        assert!(plan
            .definition()
            .metrics
            .contains(&"thrust_step_mean_n".to_string()));
    }
}
