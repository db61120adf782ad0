//! Automatic, seeded tuning of a controller's keys on a stated training set: the procedure
//! behind `se3-tuned`'s defaults (`neuroquad tune --spec tunes/se3_tuned.toml`).
//!
//! * **What is tuned**: the spec's [`spec::Parameter`]s, dotted scenario keys
//!   (`controller.se3_tuned.pos_wn_rad_s`), each mapped onto an unbounded coordinate by a
//!   logistic (on a linear or log scale) so the search never leaves `[lo, hi]`.
//! * **On what**: the training set ([`training`]): scenario files, each realised `draws` times
//!   with seeds and random keys (`vary`) drawn from the spec's seed; never a scenario results are
//!   reported on (refused by name, and the loader reads only files); a spec's `[[groups]]` add
//!   files flown under their own settings (the ideal loop beside the real-vehicle stack).
//! * **Objective**: the mean (arithmetic, or geometric with `geometric = true`) over the
//!   training runs of [`spec::Objective`] (position RMSE plus
//!   weighted peak error, thrust steps and saturation, a thrust step above a stated ceiling at
//!   its own weight; failures heavily penalised; a group's runs at least its `cost_floor_m`, a
//!   guard that prices only getting worse than it).
//! * **Search**: Nelder-Mead (argmin's `NelderMead`, default coefficients 1, 2, 0.5, 0.5) from
//!   the spec's start and a simplex of `simplex_step` along each coordinate, for `budget`
//!   iterations. Deterministic: every run's seed comes from the spec's seed, the runs of one
//!   evaluation fly in parallel but are summed in order, and Nelder-Mead draws nothing.
//! * **Record** ([`TuneRecord`]): the spec, the training set (files, names, seeds, draws), every
//!   evaluation in order (the objective history), the start and the best with their per-run
//!   scores.

pub mod spec;
pub mod training;

pub use spec::{guarded_cost, Objective, Parameter, Scale, TrainGroup, TuneSpec};
pub use training::{
    is_report_scenario, spec_training_set, training_set, FileLoader, Loader, TrainingRun,
    REPORT_SCENARIOS,
};

use crate::eval::run::check_controller;
use crate::eval::sweep::files::Ordered;
use crate::eval::EvalError;
use crate::overrides;
use crate::runner::NullObserver;
use crate::scenario::Scenario;
use crate::Simulation;
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::Mutex;

/// How one training run flew under a candidate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunScore {
    /// Training scenario name.
    pub name: String,
    /// Realisation.
    pub draw: usize,
    /// Position RMSE after `settle_s`, m.
    pub pos_rmse_m: f64,
    /// Largest position error after `settle_s`, m.
    pub pos_max_err_m: f64,
    /// Mean thrust step per rotor and period, N.
    pub thrust_step_mean_n: f64,
    /// Fraction of saturated steps.
    pub saturated_frac: f64,
    /// Every step flown.
    pub completed: bool,
    /// Why not, if not.
    pub error: Option<String>,
    /// This run's share of the objective, m.
    pub cost: f64,
}

/// One objective evaluation.
#[derive(Debug, Serialize)]
pub struct Evaluation {
    /// Evaluation number, from 0.
    pub index: usize,
    /// The candidate's values, by key.
    pub values: Ordered<f64>,
    /// The objective, m.
    pub objective: f64,
}

/// An evaluation with its per-run scores.
#[derive(Debug, Serialize)]
pub struct Scored {
    /// The candidate's values, by key.
    pub values: Ordered<f64>,
    /// The objective, m.
    pub objective: f64,
    /// Each training run.
    pub runs: Vec<RunScore>,
}

/// Everything a tuning did: enough to check it and to run it again.
#[derive(Debug, Serialize)]
pub struct TuneRecord {
    /// The spec, as run.
    pub spec: TuneSpec,
    /// The training set.
    pub training: Vec<TrainingRun>,
    /// The start, scored.
    pub start: Scored,
    /// The best candidate found, scored.
    pub best: Scored,
    /// Nelder-Mead iterations run.
    pub iterations: u64,
    /// Objective evaluations made.
    pub evaluations: usize,
    /// Why the search stopped.
    pub termination: String,
    /// Every evaluation, in order.
    pub history: Vec<Evaluation>,
}

impl TuneRecord {
    /// The record's top-level keys, in field order (what `tune --out` checks an existing file
    /// against before the search runs; a test holds it to the serialised record).
    pub const KEYS: [&'static str; 8] = [
        "spec",
        "training",
        "start",
        "best",
        "iterations",
        "evaluations",
        "termination",
        "history",
    ];

    /// The best values as a TOML snippet of `KEY = VALUE` lines (dotted keys).
    pub fn best_toml(&self) -> String {
        self.best
            .values
            .0
            .iter()
            .map(|(k, v)| format!("{k} = {v}\n"))
            .collect()
    }
}

/// Fly every training run with the candidate `values` (one per parameter) and score it.
pub fn score(spec: &TuneSpec, runs: &[TrainingRun], values: &[f64]) -> (f64, Vec<RunScore>) {
    let scores: Vec<RunScore> = runs.par_iter().map(|run| fly(spec, run, values)).collect();
    let n = runs.len() as f64;
    let objective = if spec.objective.geometric {
        // Every cost is positive (an RMSE, or a failure's penalty); the floor only keeps a
        // perfect run's logarithm finite.
        let logs: f64 = scores.iter().map(|s| s.cost.max(1e-12).ln()).sum();
        (logs / n).exp()
    } else {
        scores.iter().map(|s| s.cost).sum::<f64>() / n
    };
    (objective, scores)
}

/// One training run under a candidate. Never fails: an invalid candidate (an unstable
/// attitude loop, say) scores as a run that crashed at once.
fn fly(spec: &TuneSpec, run: &TrainingRun, values: &[f64]) -> RunScore {
    let o = &spec.objective;
    let mut score = RunScore {
        name: run.name.clone(),
        draw: run.draw,
        pos_rmse_m: f64::NAN,
        pos_max_err_m: f64::NAN,
        thrust_step_mean_n: f64::NAN,
        saturated_frac: f64::NAN,
        completed: false,
        error: None,
        cost: spec::guarded_cost(2.0 * o.failure_penalty_m, run.cost_floor_m),
    };
    let sim = match simulation(spec, run, values) {
        Ok(sim) => sim,
        Err(e) => {
            score.error = Some(e);
            return score;
        }
    };
    let mut ctrl = match sim.controller_seeded(Some(&spec.controller), run.seed) {
        Ok(c) => c,
        Err(e) => {
            score.error = Some(e.to_string());
            return score;
        }
    };
    let out = sim.run(ctrl.as_mut(), &mut NullObserver);
    let m = &out.metrics;
    score.pos_rmse_m = m.pos_rmse_m;
    score.pos_max_err_m = m.pos_max_err_m;
    score.thrust_step_mean_n = m.thrust_step_mean_n;
    score.saturated_frac = m.saturated_frac;
    score.completed = out.completed;
    score.error = out.error.clone();
    let flying = o.flying_cost(
        m.pos_rmse_m,
        m.pos_max_err_m,
        m.thrust_step_mean_n,
        m.saturated_frac,
    );
    let cost = if out.completed && flying.is_finite() {
        flying
    } else {
        let flown = out.steps as f64 / sim.steps().max(1) as f64;
        o.failure_penalty_m * (2.0 - flown)
    };
    score.cost = spec::guarded_cost(cost, run.cost_floor_m);
    score
}

/// The training run's simulation with the candidate's keys set (and its seed).
fn simulation(spec: &TuneSpec, run: &TrainingRun, values: &[f64]) -> Result<Simulation, String> {
    let mut v = run.base.clone();
    for (p, x) in spec.parameters.iter().zip(values) {
        overrides::apply(&mut v, &p.key, toml::Value::Float(*x)).map_err(|e| e.to_string())?;
    }
    let mut sc = Scenario::from_value(v).map_err(|e| e.to_string())?;
    sc.seed = run.seed;
    Simulation::new(sc).map_err(|e| e.to_string())
}

/// The cost function argmin minimises: the objective at the coordinates' values, every
/// evaluation appended to the history.
struct Problem<'a> {
    spec: &'a TuneSpec,
    runs: &'a [TrainingRun],
    history: Mutex<Vec<Evaluation>>,
    progress: &'a (dyn Fn(&Evaluation) + Sync),
}

impl Problem<'_> {
    fn values(&self, z: &[f64]) -> Vec<f64> {
        self.spec
            .parameters
            .iter()
            .zip(z)
            .map(|(p, z)| p.value(*z))
            .collect()
    }

    fn named(&self, values: &[f64]) -> Ordered<f64> {
        Ordered(
            self.spec
                .parameters
                .iter()
                .zip(values)
                .map(|(p, v)| (p.key.clone(), *v))
                .collect(),
        )
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, z: &Self::Param) -> Result<f64, argmin::core::Error> {
        let values = self.values(z);
        let (objective, _) = score(self.spec, self.runs, &values);
        let mut h = self
            .history
            .lock()
            .expect("no evaluation panics while holding it");
        let e = Evaluation {
            index: h.len(),
            values: self.named(&values),
            objective,
        };
        (self.progress)(&e);
        h.push(e);
        Ok(objective)
    }
}

/// Run the tuning `spec` on scenarios read through `loader`; `progress` sees each evaluation.
pub fn tune(
    spec: &TuneSpec,
    loader: &dyn Loader,
    progress: &(dyn Fn(&Evaluation) + Sync),
) -> Result<TuneRecord, EvalError> {
    spec.check()?;
    check_controller(&spec.controller, "controller").map_err(|e| EvalError::Config {
        origin: "spec".into(),
        error: e,
    })?;
    let runs = spec_training_set(spec, loader)?;
    // The start must be a valid scenario: a misspelt key is bad input, not a bad candidate.
    let start_values: Vec<f64> = spec.parameters.iter().map(|p| p.start).collect();
    for run in &runs {
        simulation(spec, run, &start_values)
            .map_err(|e| EvalError::input(format!("train {} (parameters)", run.file), e))?;
    }
    let problem = Problem {
        spec,
        runs: &runs,
        history: Mutex::new(Vec::new()),
        progress,
    };
    let z0: Vec<f64> = spec
        .parameters
        .iter()
        .map(Parameter::start_coordinate)
        .collect();
    let mut simplex = vec![z0.clone()];
    for i in 0..z0.len() {
        let mut z = z0.clone();
        z[i] += spec.simplex_step;
        simplex.push(z);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(0.0)
        .map_err(|e| EvalError::input("simplex_step", e.to_string()))?;
    let result = Executor::new(problem, solver)
        .configure(|s| s.max_iters(spec.budget))
        .run()
        .map_err(|e| EvalError::input("tune", e.to_string()))?;
    let state = result.state();
    let iterations = state.get_iter();
    let termination = state.get_termination_status().to_string();
    let best_z = state
        .get_best_param()
        .cloned()
        .unwrap_or_else(|| z0.clone());
    let problem = result
        .problem
        .problem
        .expect("the executor hands the problem back");
    let history = problem.history.into_inner().expect("not poisoned");
    let scored = |values: Vec<f64>| {
        let (objective, runs_scores) = score(spec, &runs, &values);
        Scored {
            values: Ordered(
                spec.parameters
                    .iter()
                    .zip(&values)
                    .map(|(p, v)| (p.key.clone(), *v))
                    .collect(),
            ),
            objective,
            runs: runs_scores,
        }
    };
    let best_values: Vec<f64> = spec
        .parameters
        .iter()
        .zip(&best_z)
        .map(|(p, z)| p.value(*z))
        .collect();
    // The start as the optimiser saw it (through the coordinate map: equal to `start` to
    // rounding, and bit-equal to the history's first evaluation).
    let start_seen: Vec<f64> = spec
        .parameters
        .iter()
        .zip(&z0)
        .map(|(p, z)| p.value(*z))
        .collect();
    Ok(TuneRecord {
        spec: spec.clone(),
        start: scored(start_seen),
        best: scored(best_values),
        iterations,
        evaluations: history.len(),
        termination,
        history,
        training: runs,
    })
}
