//! What a tuning is asked to do: a spec file (`tunes/*.toml`).
//!
//! ```toml
//! controller = "se3-tuned"              # the controller whose keys are tuned
//! seed = 1                              # draws of the training set's random keys
//! budget = 300                          # Nelder-Mead iterations
//! train = ["../scenarios/train/train_figure8.toml"]  # files, relative to the spec
//! draws = 2                             # realisations of each training scenario
//! set = ["duration_s=30"]               # KEY=VALUE on every training run
//! vary = ["plant.cd=0.02..0.08"]        # drawn per realisation (sweep syntax)
//!
//! [[groups]]                            # more training files under their own settings:
//! train = ["../scenarios/train/train_ideal_circle_fast.toml"]  # the spec's set and vary
//! draws = 2                             # do not apply to a group, its own do
//! vary = ["controller.model.mass_scale=0.8..1.2"]
//! cost_floor_m = 0.001                  # a guard, not an aim: a run of the group costs at
//!                                       # least this (m); 0 (the default): off
//!
//! [objective]                           # every weight optional (defaults below)
//! thrust_step_weight_m_per_n = 0.02
//! thrust_step_limit_n = 0.10            # a run's mean thrust step above this costs
//! thrust_step_excess_weight_m_per_n = 1.0  # this much more (m per N); 0 (the default): off
//! geometric = false                     # true: the geometric mean of the runs' costs
//!
//! [[parameters]]
//! key = "controller.se3_tuned.pos_wn_rad_s"
//! start = 8.0
//! lo = 2.0
//! hi = 20.0
//! scale = "log"                         # or "linear"
//! ```

use crate::eval::EvalError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A tuning request.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TuneSpec {
    /// The controller flown (one of `controllers::NAMES`); its keys are the parameters.
    pub controller: String,
    /// Seed of the training set's random draws (`vary`) and of each realisation's run seed.
    pub seed: u64,
    /// Nelder-Mead iterations (each one to `n + 2` objective evaluations).
    pub budget: u64,
    /// Training scenario files (never a built-in: those are what results are reported on).
    pub train: Vec<String>,
    /// Realisations of each training scenario, each with its own seed and draws.
    #[serde(default = "one")]
    pub draws: usize,
    /// `KEY=VALUE` overrides applied to every training scenario.
    #[serde(default)]
    pub set: Vec<String>,
    /// `KEY=LO..HI` or `KEY=A,B,C`, drawn per realisation from the seed.
    #[serde(default)]
    pub vary: Vec<String>,
    /// Further training files flown under their own `set` and `vary` (the lines above apply
    /// to `train` only): a corner of the regime the common settings would override, such as
    /// the ideal loop (no lag, no delay, the true state).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub groups: Vec<TrainGroup>,
    /// Initial simplex: each vertex moves one coordinate this far (logistic units: 0.5 at the
    /// middle of a range is about 12 % of it).
    #[serde(default = "half")]
    pub simplex_step: f64,
    /// The weights of the objective.
    #[serde(default)]
    pub objective: Objective,
    /// The tuned keys, in the optimiser's order.
    pub parameters: Vec<Parameter>,
}

/// Training files flown under their own settings (a spec's `[[groups]]`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TrainGroup {
    /// Training scenario files, relative to the spec.
    pub train: Vec<String>,
    /// Realisations of each file.
    #[serde(default = "one")]
    pub draws: usize,
    /// `KEY=VALUE` overrides applied to this group's files.
    #[serde(default)]
    pub set: Vec<String>,
    /// `KEY=LO..HI` or `KEY=A,B,C`, drawn per realisation of this group.
    #[serde(default)]
    pub vary: Vec<String>,
    /// A guard, not an aim (m): each run of this group costs `max(cost, cost_floor_m)`
    /// ([`guarded_cost`]), so a candidate buys nothing by flying these runs better than the
    /// floor and pays, as for any run, for flying them worse. It keeps a corner the tuning must
    /// not lose (the ideal loop the core tests fly the preset in, a sub-centimetre run whose
    /// relative change would be cheap in a geometric mean) from being traded for the regime it
    /// is tuned for. 0 (the default): no floor.
    #[serde(default, skip_serializing_if = "zero")]
    pub cost_floor_m: f64,
}

/// A run's cost under a group's floor: `max(cost, floor)` (a floor of 0 leaves every cost, which
/// is positive, as it is).
pub fn guarded_cost(cost: f64, floor_m: f64) -> f64 {
    cost.max(floor_m)
}

fn one() -> usize {
    1
}

pub(super) fn zero(x: &f64) -> bool {
    *x == 0.0
}

fn half() -> f64 {
    0.5
}

/// The objective, per training run, averaged over the runs (metres): `pos_rmse_m` plus
/// `max_error_weight pos_max_err_m`, `thrust_step_weight thrust_step_mean_n` and
/// `saturation_weight saturated_frac`; for a run that did not complete (lost, refused,
/// invalid) `failure_penalty_m (2 - flown fraction)` instead, so a candidate that survives
/// longer is still better than one that crashes at once. A run's mean thrust step above
/// `thrust_step_limit_n` costs `thrust_step_excess_weight_m_per_n` more per newton (a hinge:
/// a ceiling on every run's rotor work, as a vehicle target states it, beside the linear
/// price; off at the default weight 0). With `geometric = true` the runs'
/// costs are averaged geometrically: every run then weighs by its relative change, as the
/// benchmark suite scores ratios, instead of the runs with the largest errors (an outdoor hold
/// under GNSS, tens of millimetres) outweighing the lab flights (a few).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Objective {
    /// Weight of the largest position error (m per m).
    pub max_error_weight: f64,
    /// Weight of the mean thrust step per rotor and period (m per N).
    pub thrust_step_weight_m_per_n: f64,
    /// The mean thrust step above which a run pays the excess weight (N).
    #[serde(skip_serializing_if = "zero")]
    pub thrust_step_limit_n: f64,
    /// Weight of the mean thrust step above `thrust_step_limit_n` (m per N; 0: no ceiling).
    #[serde(skip_serializing_if = "zero")]
    pub thrust_step_excess_weight_m_per_n: f64,
    /// Weight of the saturated fraction of steps (m).
    pub saturation_weight_m: f64,
    /// Cost of a failed run (m), scaled by `2 - flown fraction`.
    pub failure_penalty_m: f64,
    /// Average the runs' costs geometrically instead of arithmetically.
    pub geometric: bool,
}

impl Default for Objective {
    /// RMSE first; a peak of 10 mm costs 1 mm; 0.1 N of mean thrust step (the real vehicle's target)
    /// costs 2 mm; saturating every step costs 50 mm; a crash costs 1-2 m (more than any
    /// flying candidate).
    fn default() -> Self {
        Objective {
            max_error_weight: 0.1,
            thrust_step_weight_m_per_n: 0.02,
            thrust_step_limit_n: 0.0,
            thrust_step_excess_weight_m_per_n: 0.0,
            saturation_weight_m: 0.05,
            failure_penalty_m: 1.0,
            geometric: false,
        }
    }
}

impl Objective {
    /// A completed run's cost (m) from its metrics: RMSE, the weighted peak, thrust step and
    /// saturation, and the thrust step's excess over the limit.
    pub fn flying_cost(
        &self,
        pos_rmse_m: f64,
        pos_max_err_m: f64,
        thrust_step_mean_n: f64,
        saturated_frac: f64,
    ) -> f64 {
        pos_rmse_m
            + self.max_error_weight * pos_max_err_m
            + self.thrust_step_weight_m_per_n * thrust_step_mean_n
            + self.thrust_step_excess_weight_m_per_n
                * (thrust_step_mean_n - self.thrust_step_limit_n).max(0.0)
            + self.saturation_weight_m * saturated_frac
    }
}

/// How a parameter is mapped onto the optimiser's unbounded coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// Uniform between `lo` and `hi`.
    Linear,
    /// Uniform in `ln` between `lo` and `hi` (both > 0).
    Log,
}

/// One tuned key.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// Dotted scenario key (`controller.se3_tuned.pos_wn_rad_s`).
    pub key: String,
    /// Where the search starts.
    pub start: f64,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Mapping onto the optimiser's coordinate.
    #[serde(default = "linear")]
    pub scale: Scale,
}

fn linear() -> Scale {
    Scale::Linear
}

impl Parameter {
    /// The parameter's value at optimiser coordinate `z` (a logistic map onto `(lo, hi)`, so
    /// the simplex can never leave the bounds).
    pub fn value(&self, z: f64) -> f64 {
        let s = 1.0 / (1.0 + (-z).exp());
        match self.scale {
            Scale::Linear => self.lo + (self.hi - self.lo) * s,
            Scale::Log => (self.lo.ln() + (self.hi.ln() - self.lo.ln()) * s).exp(),
        }
    }

    /// The coordinate of `start` (the inverse of [`Parameter::value`]).
    pub fn start_coordinate(&self) -> f64 {
        let s = match self.scale {
            Scale::Linear => (self.start - self.lo) / (self.hi - self.lo),
            Scale::Log => (self.start.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln()),
        };
        (s / (1.0 - s)).ln()
    }

    fn check(&self) -> Result<(), EvalError> {
        let bad = |r: String| EvalError::input(format!("parameters {}", self.key), r);
        if !(self.lo.is_finite() && self.hi.is_finite() && self.start.is_finite()) {
            return Err(bad("lo, hi and start must be finite".into()));
        }
        if !(self.lo < self.start && self.start < self.hi) {
            return Err(bad(format!(
                "start = {} must lie strictly between lo = {} and hi = {}",
                self.start, self.lo, self.hi
            )));
        }
        if self.scale == Scale::Log && self.lo <= 0.0 {
            return Err(bad(format!("a log scale needs lo > 0 (got {})", self.lo)));
        }
        Ok(())
    }
}

impl TuneSpec {
    /// Parse spec text (unknown keys are errors naming the key).
    pub fn from_toml(text: &str) -> Result<TuneSpec, EvalError> {
        let spec: TuneSpec =
            toml::from_str(text).map_err(|e| EvalError::input("spec", e.to_string().trim_end()))?;
        spec.check()?;
        Ok(spec)
    }

    /// Read a spec file; the training files it names are taken relative to its folder.
    pub fn from_file(path: &Path) -> Result<TuneSpec, EvalError> {
        let key = || format!("spec {}", path.display());
        let text = crate::eval::files::read_input(path)
            .map_err(|e| EvalError::input(key(), e.to_string()))?;
        let mut spec = TuneSpec::from_toml(&text).map_err(|e| match e {
            EvalError::Input { reason, .. } => EvalError::input(key(), reason),
            other => other,
        })?;
        if let Some(dir) = path.parent() {
            let groups = spec.groups.iter_mut().map(|g| &mut g.train);
            for t in std::iter::once(&mut spec.train).chain(groups).flatten() {
                let beside = dir.join(&*t);
                if beside.is_file() {
                    *t = beside.display().to_string();
                }
            }
        }
        Ok(spec)
    }

    /// Check the numbers a parser cannot.
    pub fn check(&self) -> Result<(), EvalError> {
        if self.train.is_empty() {
            return Err(EvalError::input(
                "train",
                "needs at least one scenario file",
            ));
        }
        if self.parameters.is_empty() {
            return Err(EvalError::input("parameters", "needs at least one key"));
        }
        if self.draws == 0 {
            return Err(EvalError::input("draws", "must be at least 1"));
        }
        for (i, g) in self.groups.iter().enumerate() {
            if g.train.is_empty() {
                return Err(EvalError::input(
                    format!("groups[{i}].train"),
                    "needs at least one scenario file",
                ));
            }
            if g.draws == 0 {
                return Err(EvalError::input(
                    format!("groups[{i}].draws"),
                    "must be at least 1",
                ));
            }
            if !(g.cost_floor_m.is_finite() && g.cost_floor_m >= 0.0) {
                return Err(EvalError::input(
                    format!("groups[{i}].cost_floor_m"),
                    format!("must be >= 0 (got {})", g.cost_floor_m),
                ));
            }
        }
        if self.budget == 0 {
            return Err(EvalError::input("budget", "must be at least 1"));
        }
        for p in &self.parameters {
            p.check()?;
        }
        if !(self.simplex_step.is_finite() && self.simplex_step > 0.0) {
            return Err(EvalError::input(
                "simplex_step",
                format!("must be > 0 (got {})", self.simplex_step),
            ));
        }
        let o = &self.objective;
        for (k, v) in [
            ("objective.max_error_weight", o.max_error_weight),
            (
                "objective.thrust_step_weight_m_per_n",
                o.thrust_step_weight_m_per_n,
            ),
            ("objective.thrust_step_limit_n", o.thrust_step_limit_n),
            (
                "objective.thrust_step_excess_weight_m_per_n",
                o.thrust_step_excess_weight_m_per_n,
            ),
            ("objective.saturation_weight_m", o.saturation_weight_m),
            ("objective.failure_penalty_m", o.failure_penalty_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(EvalError::input(k, format!("must be >= 0 (got {v})")));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thrust_step_ceiling_costs_only_its_excess() {
        let linear = Objective {
            max_error_weight: 0.0,
            thrust_step_weight_m_per_n: 0.1,
            saturation_weight_m: 0.0,
            ..Objective::default()
        };
        let hinged = Objective {
            thrust_step_limit_n: 0.10,
            thrust_step_excess_weight_m_per_n: 2.0,
            ..linear
        };
        let cost = |o: &Objective, step: f64| o.flying_cost(0.01, 0.05, step, 0.0);
        // Below and at the limit the hinge costs nothing.
        for step in [0.0, 0.05, 0.10] {
            assert_eq!(cost(&hinged, step), cost(&linear, step), "{step} N");
        }
        // Above it, the excess at its weight: 0.14 N costs 0.04 N x 2 m/N = 80 mm more.
        let extra = cost(&hinged, 0.14) - cost(&linear, 0.14);
        assert!((extra - 0.08).abs() < 1e-12, "{extra} m");
        assert!((cost(&linear, 0.14) - (0.01 + 0.014)).abs() < 1e-12);
        // The default is off, and the spec's text says so.
        let o = Objective::default();
        assert_eq!(o.thrust_step_excess_weight_m_per_n, 0.0);
        assert_eq!(cost(&o, 0.5), o.flying_cost(0.01, 0.05, 0.5, 0.0));
        let json = serde_json::to_string(&o).unwrap();
        assert!(!json.contains("thrust_step_limit"), "{json}");
    }

    #[test]
    fn a_groups_floor_prices_only_getting_worse_than_it() {
        let floor = 0.004;
        // Below the floor every cost is the floor: flying better buys nothing.
        for cost in [1e-4, 0.001, 0.0039] {
            assert_eq!(guarded_cost(cost, floor), floor, "{cost} m");
        }
        // At it, the floor; above it, the run's own cost, as for a run without a floor.
        assert_eq!(guarded_cost(floor, floor), floor);
        for cost in [0.0041, 0.01, 1.5] {
            assert_eq!(guarded_cost(cost, floor), cost, "{cost} m");
        }
        // Off (0, the default) every positive cost is left as it is, and the spec's text says
        // nothing of it.
        assert_eq!(guarded_cost(1e-9, 0.0), 1e-9);
        let g: TrainGroup = toml::from_str("train = [\"a.toml\"]").unwrap();
        assert_eq!(g.cost_floor_m, 0.0);
        let json = serde_json::to_string(&g).unwrap();
        assert!(!json.contains("cost_floor"), "{json}");
        let g: TrainGroup = toml::from_str("train = [\"a.toml\"]\ncost_floor_m = 0.004").unwrap();
        assert_eq!(g.cost_floor_m, floor);
    }

    #[test]
    fn coordinates_map_inside_the_bounds_and_back() {
        for scale in [Scale::Linear, Scale::Log] {
            let p = Parameter {
                key: "k".into(),
                start: 8.0,
                lo: 2.0,
                hi: 20.0,
                scale,
            };
            assert!((p.value(p.start_coordinate()) - 8.0).abs() < 1e-12);
            assert!(p.value(-800.0) >= 2.0 && p.value(800.0) <= 20.0);
        }
    }
}
