//! The realistic benchmark suite (`scenarios/suite/`): every controller on every suite
//! scenario, one score table per controller.
//!
//! The suite spans what users fly, all on the real-vehicle stack (motor lag, transport delay,
//! IMU and position frames through the on-board EKF, a controller model that is off): indoor
//! mocap and outdoor GNSS/RTK with attitude from the IMU alone, gusts and turbulence up to
//! moderate, a payload change, a partial rotor fault, slow and slew-limited motors, two periods
//! of delay, heavy sensor noise, speeds up to 3 m/s and yaw motion. Its scenarios are never
//! trained on: the tuner refuses every name of [`SUITE_SCENARIOS`] as it refuses the built-ins.
//!
//! Each controller's table has one row per scenario: completed, `pos_rmse_m`, `pos_max_err_m`,
//! `thrust_step_mean_n` (the metric table's names and readers), and the ratio of its RMSE to
//! [`BASELINE`]'s on that scenario; its last row is the geometric mean of the ratios over the
//! scenarios both completed. The baseline flies whenever the suite does (it is added to the
//! controllers asked for when missing), so every table has its ratio column.
//!
//! Scores are computed in memory ([`crate::eval::run::summarise`]: no per-run files) and in pair order, so
//! they do not depend on the number of threads. [`write()`] puts `suite.md`, `suite.csv` and
//! `suite.json` in a folder through [`files`](crate::eval::files).

use crate::eval::compare::{md_num, BASELINE};
use crate::eval::files::{json_text, write_atomic, FileError};
use crate::eval::number;
use crate::eval::run::summarise;
use crate::eval::summary::Summary;
use crate::eval::table;
use crate::eval::EvalError;
use crate::scenario::Scenario;
use crate::source::{load, ScenarioSource};
use crate::Simulation;
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;

/// Where the public suite lives, relative to the repository root.
pub const SUITE_DIR: &str = "scenarios/suite";

/// The names of the public suite's scenarios (the `name` of each file in [`SUITE_DIR`]): never
/// trained on.
pub const SUITE_SCENARIOS: &[&str] = &[
    "suite_circle_3ms_gusts",
    "suite_heavy_slow_motors",
    "suite_helix_yaw_delay2",
    "suite_indoor_figure8",
    "suite_outdoor_hover_turbulence",
    "suite_outdoor_rtk_figure8",
    "suite_payload_drop_gust",
    "suite_rossler_noisy",
    "suite_rotor_fault_circle",
];

/// The metrics of a suite row, by their metric-table names.
pub const SUITE_METRICS: [&str; 3] = ["pos_rmse_m", "pos_max_err_m", "thrust_step_mean_n"];

/// Every `*.toml` of `dir`, in file-name order, each with `settings` applied. Errors name the
/// folder (`suite`) or the file and key.
pub fn load_suite(dir: &Path, settings: &[String]) -> Result<Vec<Scenario>, EvalError> {
    let entries = std::fs::read_dir(dir).map_err(|e| {
        EvalError::input(
            "suite",
            format!("cannot read the suite folder {}: {e}", dir.display()),
        )
    })?;
    let mut files: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(EvalError::input(
            "suite",
            format!("{} holds no scenario (*.toml)", dir.display()),
        ));
    }
    files
        .iter()
        .map(|f| Ok(load(&ScenarioSource::File(f.clone()), settings)?))
        .collect()
}

/// The controllers to fly: `asked` (every one checked; all of [`crate::controllers::NAMES`]
/// when empty), with [`BASELINE`] appended when missing.
pub fn controllers(asked: &[String]) -> Result<Vec<String>, EvalError> {
    let mut c = crate::eval::compare::controllers(asked)?;
    if !c.iter().any(|n| n == BASELINE) {
        c.push(BASELINE.to_string());
    }
    Ok(c)
}

/// Fly every controller on every scenario (in parallel; results in scenario-major pair order).
pub fn fly(scenarios: &[Scenario], controllers: &[String]) -> Result<Vec<Summary>, EvalError> {
    let sims = scenarios
        .iter()
        .map(|s| {
            Simulation::new(s.clone()).map_err(|e| EvalError::Config {
                origin: s.name.clone(),
                error: e,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let pairs: Vec<(&Simulation, &str)> = sims
        .iter()
        .flat_map(|s| controllers.iter().map(move |c| (s, c.as_str())))
        .collect();
    pairs
        .par_iter()
        .map(|&(sim, c)| {
            summarise(sim, c).map_err(|e| EvalError::Config {
                origin: sim.scenario().name.clone(),
                error: e,
            })
        })
        .collect()
}

/// One scenario of a controller's table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// The scenario.
    pub scenario: String,
    /// Whether the run flew to the end.
    pub completed: bool,
    /// Position RMSE after `settle_s`, m.
    pub pos_rmse_m: Option<f64>,
    /// Largest position error after `settle_s`, m.
    pub pos_max_err_m: Option<f64>,
    /// Mean per-step thrust change, N.
    pub thrust_step_mean_n: Option<f64>,
    /// `pos_rmse_m` over [`BASELINE`]'s on this scenario (both completed).
    pub rmse_ratio: Option<f64>,
    /// Why the run stopped, when it did.
    pub error: Option<String>,
}

/// One controller's table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    /// The controller.
    pub controller: String,
    /// Scenarios completed.
    pub completed: usize,
    /// Scenarios flown.
    pub scenarios: usize,
    /// Geometric mean of [`Row::rmse_ratio`] over the scenarios that have one.
    pub geomean_rmse_ratio: Option<f64>,
    /// Scenarios the geometric mean is taken over.
    pub ratio_count: usize,
    /// The largest [`Row::rmse_ratio`]: the scenario where the controller does worst against
    /// [`BASELINE`].
    pub worst_rmse_ratio: Option<f64>,
    /// Geometric mean of [`Row::thrust_step_mean_n`] over the completed scenarios, N.
    pub geomean_thrust_step_n: Option<f64>,
    /// The largest [`Row::thrust_step_mean_n`] of a completed scenario, N.
    pub max_thrust_step_n: Option<f64>,
    /// One row per scenario, in suite order.
    pub rows: Vec<Row>,
}

fn metric(s: &Summary, name: &str) -> Option<f64> {
    table::METRICS
        .iter()
        .find(|m| m.name == name)
        .and_then(|m| (m.read)(s, 0))
}

/// The tables: one [`Score`] per controller (in the order they first appear in `results`),
/// rows in scenario order.
pub fn scores(results: &[Summary]) -> Vec<Score> {
    let mut order: Vec<&str> = Vec::new();
    for r in results {
        if !order.contains(&r.controller.as_str()) {
            order.push(&r.controller);
        }
    }
    let baseline = |sc: &str| {
        results
            .iter()
            .find(|r| r.scenario == sc && r.controller == BASELINE && r.completed)
    };
    order
        .iter()
        .map(|c| {
            let rows: Vec<Row> = results
                .iter()
                .filter(|r| r.controller == *c)
                .map(|r| {
                    let rmse = metric(r, SUITE_METRICS[0]);
                    let ratio = match (r.completed, rmse, baseline(&r.scenario)) {
                        (true, Some(x), Some(b)) => metric(b, SUITE_METRICS[0])
                            .filter(|y| *y > 0.0 && y.is_finite())
                            .map(|y| x / y),
                        _ => None,
                    };
                    Row {
                        scenario: r.scenario.clone(),
                        completed: r.completed,
                        pos_rmse_m: rmse,
                        pos_max_err_m: metric(r, SUITE_METRICS[1]),
                        thrust_step_mean_n: metric(r, SUITE_METRICS[2]),
                        rmse_ratio: ratio.filter(|v| v.is_finite() && *v > 0.0),
                        error: r.error.clone(),
                    }
                })
                .collect();
            let ratios: Vec<f64> = rows.iter().filter_map(|r| r.rmse_ratio).collect();
            let steps: Vec<f64> = rows
                .iter()
                .filter(|r| r.completed)
                .filter_map(|r| r.thrust_step_mean_n)
                .filter(|v| v.is_finite() && *v > 0.0)
                .collect();
            Score {
                controller: c.to_string(),
                completed: rows.iter().filter(|r| r.completed).count(),
                scenarios: rows.len(),
                geomean_rmse_ratio: geometric_mean(&ratios),
                ratio_count: ratios.len(),
                worst_rmse_ratio: ratios.iter().copied().reduce(f64::max),
                geomean_thrust_step_n: geometric_mean(&steps),
                max_thrust_step_n: steps.iter().copied().reduce(f64::max),
                rows,
            }
        })
        .collect()
}

/// The geometric mean of positive finite values; `None` for none.
fn geometric_mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty())
        .then(|| (values.iter().map(|v| v.ln()).sum::<f64>() / values.len() as f64).exp())
}

/// `suite.md`: a summary line per controller, then one table per controller.
pub fn markdown(scores: &[Score]) -> String {
    let ratio = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    let mut s = format!(
        "| controller | completed | geomean RMSE / {BASELINE} | worst RMSE / {BASELINE} | geomean {m} | max {m} |\n| --- | --- | --- | --- | --- | --- |\n",
        m = SUITE_METRICS[2]
    );
    for c in scores {
        s.push_str(&format!(
            "| {} | {}/{} | {} ({} scenarios) | {} | {} | {} |\n",
            c.controller,
            c.completed,
            c.scenarios,
            ratio(c.geomean_rmse_ratio),
            c.ratio_count,
            ratio(c.worst_rmse_ratio),
            md_num(c.geomean_thrust_step_n),
            md_num(c.max_thrust_step_n),
        ));
    }
    for c in scores {
        s.push_str(&format!(
            "\n`{}`: completed {}/{}, geometric-mean RMSE ratio to `{BASELINE}` {}\n\n| scenario | completed | {} | {} | {} | RMSE / {BASELINE} |\n| --- | --- | --- | --- | --- | --- |\n",
            c.controller,
            c.completed,
            c.scenarios,
            ratio(c.geomean_rmse_ratio),
            SUITE_METRICS[0],
            SUITE_METRICS[1],
            SUITE_METRICS[2],
        ));
        for r in &c.rows {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} |\n",
                r.scenario,
                if r.completed { "yes" } else { "**no**" },
                md_num(r.pos_rmse_m),
                md_num(r.pos_max_err_m),
                md_num(r.thrust_step_mean_n),
                ratio(r.rmse_ratio)
            ));
        }
        s.push_str(&format!(
            "| geometric mean | {}/{} | | | {} | {} |\n",
            c.completed,
            c.scenarios,
            md_num(c.geomean_thrust_step_n),
            ratio(c.geomean_rmse_ratio)
        ));
    }
    s
}

/// `suite.csv`: one row per controller and scenario, full precision.
pub fn csv(scores: &[Score]) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head = vec!["controller", "scenario", "completed"];
    head.extend(SUITE_METRICS);
    head.extend(["rmse_ratio", "error"]);
    w.write_record(&head)
        .expect("a CSV record in memory cannot fail");
    let n = |v: Option<f64>| v.map(number::text).unwrap_or_default();
    for c in scores {
        for r in &c.rows {
            w.write_record([
                c.controller.clone(),
                r.scenario.clone(),
                r.completed.to_string(),
                n(r.pos_rmse_m),
                n(r.pos_max_err_m),
                n(r.thrust_step_mean_n),
                n(r.rmse_ratio),
                r.error.clone().unwrap_or_default(),
            ])
            .expect("a CSV record in memory cannot fail");
        }
        w.write_record([
            c.controller.clone(),
            "geometric_mean".into(),
            format!("{}/{}", c.completed, c.scenarios),
            String::new(),
            String::new(),
            n(c.geomean_thrust_step_n),
            n(c.geomean_rmse_ratio),
            String::new(),
        ])
        .expect("a CSV record in memory cannot fail");
    }
    w.into_inner().expect("an in-memory writer cannot fail")
}

/// Write `out/suite.md`, `out/suite.csv` and `out/suite.json`; returns the Markdown.
pub fn write(out: &Path, scores: &[Score]) -> Result<String, FileError> {
    let md = markdown(scores);
    write_atomic(&out.join("suite.md"), md.as_bytes())?;
    write_atomic(&out.join("suite.csv"), &csv(scores))?;
    write_atomic(&out.join("suite.json"), json_text(scores).as_bytes())?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ratio_is_to_the_baseline_and_the_mean_is_geometric() {
        let sim = crate::Simulation::new(
            Scenario::from_toml(
                "name = \"t\"\nduration_s = 0.1\nsettle_s = 0.0\n[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]",
            )
            .unwrap(),
        )
        .unwrap();
        let base = summarise(&sim, "se3").unwrap();
        let mk = |sc: &str, c: &str, rmse: f64, step: f64, completed: bool| {
            let mut s = base.clone();
            s.scenario = sc.into();
            s.controller = c.into();
            s.pos_rmse_m = rmse;
            s.thrust_step_mean_n = step;
            s.completed = completed;
            s
        };
        let results = [
            mk("a", "indi", 0.002, 0.01, true),
            mk("a", BASELINE, 0.004, 0.05, true),
            mk("b", "indi", 0.008, 0.16, true),
            mk("b", BASELINE, 0.004, 0.05, true),
            mk("c", "indi", 0.001, 0.04, true),
            mk("c", BASELINE, 0.004, 9.0, false),
        ];
        let s = scores(&results);
        assert_eq!(s[0].controller, "indi");
        assert_eq!(s[0].rows[0].rmse_ratio, Some(0.5));
        assert_eq!(s[0].rows[2].rmse_ratio, None, "no ratio to a lost baseline");
        assert_eq!(s[0].ratio_count, 2);
        assert!((s[0].geomean_rmse_ratio.unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(s[0].worst_rmse_ratio, Some(2.0));
        // The thrust step's mean is over every completed scenario, lost baseline or not:
        // (0.01 * 0.16 * 0.04)^(1/3) = 0.04.
        assert!((s[0].geomean_thrust_step_n.unwrap() - 0.04).abs() < 1e-12);
        assert_eq!(s[0].max_thrust_step_n, Some(0.16));
        assert_eq!(s[1].completed, 2);
        assert_eq!(
            s[1].max_thrust_step_n,
            Some(0.05),
            "a lost run's step is not scored"
        );
        let md = markdown(&s);
        assert!(md.contains("| a | yes | 0.0020 |"), "{md}");
    }
}
