//! Every controller on every scenario: the pairs, flown in parallel through the one run path
//! ([`run::fly`](crate::eval::run::fly)) into `OUT/<scenario>/<controller>/`, and the tables of
//! their results. Pairs are collected in input order, so the tables do not depend on the number
//! of threads. A run that stops early is a result (its row says so), not an error.
//!
//! The tables are derived from the [metric table](crate::eval::table):
//!
//! - [`markdown`] (`comparison.md`): the headline metrics, one row per pair (the book's
//!   comparison tables), then every metric, one row per metric with its unit and meaning and one
//!   column per pair;
//! - between the two, when both flew: the default controller against `se3-tuned` per scenario,
//!   the ratio of each of [`RATIO_METRICS`] (below 1 the default is better);
//! - [`csv()`] (`comparison.csv`): one row per pair, every metric at full precision (an empty cell
//!   where a run has none: no identifier, no such mass phase).

use crate::controllers::{DEFAULT, NAMES};
use crate::eval::files::{write_atomic, FileError};
use crate::eval::folder::Replace;
use crate::eval::number;
use crate::eval::run::{check_controller, fly_with, FlownRun, RunFiles};
use crate::eval::summary::Summary;
use crate::eval::table::{self, Column};
use crate::eval::EvalError;
use crate::name::check_name;
use crate::runner::Cancel;
use crate::scenario::{Scenario, BUILTINS};
use crate::source::{load, ScenarioSource};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// The scenarios to compare: `args` (files or built-in names; all built-ins when empty), each
/// with `settings` applied. Every one is checked before anything flies.
pub fn load_scenarios(args: &[String], settings: &[String]) -> Result<Vec<Scenario>, EvalError> {
    let names: Vec<String> = if args.is_empty() {
        BUILTINS.iter().map(|b| b.name.to_string()).collect()
    } else {
        args.to_vec()
    };
    let scenarios = names
        .iter()
        .map(|n| Ok(load(&ScenarioSource::from_arg(n), settings)?))
        .collect::<Result<Vec<Scenario>, EvalError>>()?;
    distinct("scenario", scenarios.iter().map(|s| s.name.as_str()))?;
    Ok(scenarios)
}

/// The controllers to compare: `names` (all of [`NAMES`] when empty), checked.
pub fn controllers(names: &[String]) -> Result<Vec<String>, EvalError> {
    if names.is_empty() {
        return Ok(NAMES.iter().map(|s| s.to_string()).collect());
    }
    for c in names {
        check_controller(c, "controller").map_err(|e| EvalError::Config {
            origin: "compare".into(),
            error: e,
        })?;
    }
    distinct("controller", names.iter().map(String::as_str))?;
    Ok(names.to_vec())
}

/// Refuse a name given twice: the two would fly into one folder (`OUT/<scenario>/<controller>/`)
/// at once, and a sweep would hold every row twice. `what` is the argument's name.
pub fn distinct<'a>(what: &str, names: impl IntoIterator<Item = &'a str>) -> Result<(), EvalError> {
    let mut seen = std::collections::BTreeSet::new();
    for n in names {
        if !seen.insert(n) {
            return Err(EvalError::input(
                format!("{what} `{n}`"),
                "is named twice: give each once",
            ));
        }
    }
    Ok(())
}

/// Every scenario × controller, scenario-major.
pub fn pairs<'a>(
    scenarios: &'a [Scenario],
    controllers: &'a [String],
) -> Vec<(&'a Scenario, &'a str)> {
    scenarios
        .iter()
        .flat_map(|s| controllers.iter().map(move |c| (s, c.as_str())))
        .collect()
}

/// The folder of one pair; the controller's name is checked as a name that becomes a path
/// ([`crate::name`]: a Python controller names itself).
pub fn pair_dir(out: &Path, scenario: &Scenario, controller: &str) -> Result<PathBuf, EvalError> {
    check_name("controller", controller).map_err(|e| EvalError::Config {
        origin: scenario.name.clone(),
        error: e,
    })?;
    Ok(out.join(&scenario.name).join(controller))
}

/// Fly every pair in parallel into [`pair_dir`], hand each flown run to `then` (on the worker
/// thread, before its folder is committed: the CLI draws the run's figures into
/// [`FlownRun::dir`]), commit it; the summaries in pair order.
pub fn fly_pairs<E>(
    pairs: &[(&Scenario, &str)],
    out: &Path,
    files: RunFiles,
    then: &(dyn Fn(&FlownRun) -> Result<(), E> + Sync),
) -> Result<Vec<Summary>, E>
where
    E: From<EvalError> + Send,
{
    fly_pairs_cancellable(pairs, out, files, then, &Cancel::NEVER)
}

/// [`fly_pairs`], stopped by `cancel` before each pair and inside its run
/// ([`EvalError::Cancelled`]).
pub fn fly_pairs_cancellable<E>(
    pairs: &[(&Scenario, &str)],
    out: &Path,
    files: RunFiles,
    then: &(dyn Fn(&FlownRun) -> Result<(), E> + Sync),
    cancel: &Cancel,
) -> Result<Vec<Summary>, E>
where
    E: From<EvalError> + Send,
{
    pairs
        .par_iter()
        .map(|&(sc, c)| {
            cancel.check().map_err(EvalError::from)?;
            let run = fly_with(
                sc.clone(),
                Some(c),
                &pair_dir(out, sc, c)?,
                files,
                Replace::Owned,
                cancel,
            )?;
            then(&run)?;
            Ok(run.commit().map_err(EvalError::from)?)
        })
        .collect()
}

/// Markdown number: four decimals, scientific notation for small values, whole numbers
/// without decimals; `-` when the run has no such value, `n/a` when it is not finite.
pub fn md_num(v: Option<f64>) -> String {
    match v {
        Some(v) if !v.is_finite() => "n/a".into(),
        Some(v) if v != 0.0 && v.abs() < 1e-3 => format!("{v:.2e}"),
        Some(v) if v.abs() >= 1.0 && v.fract() == 0.0 && v.abs() < 1e15 => format!("{v:.0}"),
        Some(v) => format!("{v:.4}"),
        None => "-".into(),
    }
}

/// The mass phases of the run with the most.
fn max_phases(results: &[Summary]) -> usize {
    results
        .iter()
        .map(|r| r.mass_phases.len())
        .max()
        .unwrap_or(1)
}

/// The laps of the run with the most.
fn max_laps(results: &[Summary]) -> usize {
    results
        .iter()
        .map(|r| r.lap_rmse_m.len())
        .max()
        .unwrap_or(0)
}

/// A column's Markdown cell for one run: `-` for no value, `n/a` for a non-finite one.
fn md_cell(c: &Column, s: &Summary) -> String {
    md_num((c.def.read)(s, c.phase))
}

/// `comparison.md`: the headline table, then every metric (see the module documentation).
pub fn markdown(results: &[Summary]) -> String {
    let head = table::headline();
    let mut s = String::from("| scenario | controller | completed |");
    for c in &head {
        s.push_str(&format!(" {} |", c.name));
    }
    s.push_str(" error |\n|");
    s.push_str(&" --- |".repeat(head.len() + 4));
    s.push('\n');
    for r in results {
        s.push_str(&format!(
            "| {} | {} | {} |",
            r.scenario,
            r.controller,
            if r.completed { "yes" } else { "**no**" }
        ));
        for c in &head {
            s.push_str(&format!(" {} |", md_cell(c, r)));
        }
        let err = r.error.as_deref().unwrap_or("").replace('|', "\\|");
        s.push_str(&format!(" {err} |\n"));
    }
    s.push_str(&ratio_table(results));
    s.push_str(
        "\nEvery metric (one row per metric, one column per run):\n\n| metric | unit | meaning |",
    );
    for r in results {
        s.push_str(&format!(" {} / {} |", r.scenario, r.controller));
    }
    s.push_str("\n|");
    s.push_str(&" --- |".repeat(results.len() + 3));
    s.push('\n');
    for c in table::columns_with_laps(max_phases(results), max_laps(results)) {
        s.push_str(&format!(
            "| {} | {} | {} |",
            c.name,
            c.def.unit,
            c.def.description.replace('|', "\\|")
        ));
        for r in results {
            s.push_str(&format!(" {} |", md_cell(&c, r)));
        }
        s.push('\n');
    }
    s
}

/// The metrics of the default-against-baseline ratio table.
pub const RATIO_METRICS: [&str; 3] = ["pos_rmse_m", "pos_max_err_m", "thrust_step_mean_n"];

/// The baseline the default controller is measured against.
pub const BASELINE: &str = "se3-tuned";

/// The default controller against [`BASELINE`] on each scenario both flew: one row per
/// scenario, the ratio `default / baseline` of each of [`RATIO_METRICS`] (which of the two
/// was lost when one did not complete). Empty when no scenario has both.
fn ratio_table(results: &[Summary]) -> String {
    let find = |sc: &str, c: &str| {
        results
            .iter()
            .find(|r| r.scenario == sc && r.controller == c)
    };
    let mut rows = String::new();
    let mut seen: Vec<&str> = Vec::new();
    for r in results {
        if seen.contains(&r.scenario.as_str()) {
            continue;
        }
        seen.push(&r.scenario);
        let (Some(d), Some(b)) = (find(&r.scenario, DEFAULT), find(&r.scenario, BASELINE)) else {
            continue;
        };
        rows.push_str(&format!("| {} |", r.scenario));
        for name in RATIO_METRICS {
            let def = table::METRICS.iter().find(|m| m.name == name);
            let read = |s: &Summary| def.and_then(|m| (m.read)(s, 0));
            let cell = match (d.completed, b.completed, read(d), read(b)) {
                (false, _, _, _) => "default lost".to_string(),
                (true, false, _, _) => format!("{BASELINE} lost"),
                (true, true, Some(x), Some(y)) if y != 0.0 => format!("{:.2}", x / y),
                _ => "-".to_string(),
            };
            rows.push_str(&format!(" {cell} |"));
        }
        rows.push('\n');
    }
    if rows.is_empty() {
        return rows;
    }
    let mut s = format!(
        "\nThe default controller `{DEFAULT}` against `{BASELINE}`: default / {BASELINE} (below 1 the default is better):\n\n| scenario |"
    );
    for name in RATIO_METRICS {
        s.push_str(&format!(" {name} |"));
    }
    s.push_str("\n|");
    s.push_str(&" --- |".repeat(RATIO_METRICS.len() + 1));
    s.push('\n');
    s.push_str(&rows);
    s
}

/// `comparison.csv`: every metric of every pair at full precision.
pub fn csv(results: &[Summary]) -> Vec<u8> {
    let cols = table::columns_with_laps(max_phases(results), max_laps(results));
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut put = |rec: Vec<String>| {
        w.write_record(rec)
            .expect("a CSV record in memory cannot fail")
    };
    let mut h = vec![
        "scenario".to_string(),
        "controller".into(),
        "completed".into(),
    ];
    h.extend(cols.iter().map(|c| c.name.clone()));
    h.push("error".into());
    put(h);
    for r in results {
        let mut rec = vec![
            r.scenario.clone(),
            r.controller.clone(),
            r.completed.to_string(),
        ];
        rec.extend(
            cols.iter()
                .map(|c| c.value(r).map(number::text).unwrap_or_default()),
        );
        rec.push(r.error.clone().unwrap_or_default());
        put(rec);
    }
    w.into_inner().expect("an in-memory writer cannot fail")
}

/// Write `OUT/comparison.md` and `OUT/comparison.csv`; returns the Markdown.
pub fn write_tables(out: &Path, results: &[Summary]) -> Result<String, FileError> {
    let md = markdown(results);
    write_atomic(&out.join("comparison.md"), md.as_bytes())?;
    write_atomic(&out.join("comparison.csv"), &csv(results))?;
    Ok(md)
}

/// One bar per controller of `scenario`: `column`'s value (NaN when missing).
pub fn bars<'a>(results: &'a [Summary], scenario: &str, column: &Column) -> Vec<(&'a str, f64)> {
    results
        .iter()
        .filter(|r| r.scenario == scenario)
        .map(|r| (r.controller.as_str(), column.value(r).unwrap_or(f64::NAN)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ratio_table_divides_the_default_by_the_baseline() {
        let sim = crate::Simulation::new(
            crate::scenario::Scenario::from_toml(
                "name = \"t\"\nduration_s = 0.1\nsettle_s = 0.0\n[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]",
            )
            .unwrap(),
        )
        .unwrap();
        let base = crate::eval::run::summarise(&sim, "se3").unwrap();
        let mk = |c: &str, rmse: f64, completed: bool| {
            let mut s = base.clone();
            s.controller = c.into();
            s.pos_rmse_m = rmse;
            s.completed = completed;
            s
        };
        let both = [mk(DEFAULT, 0.002, true), mk(BASELINE, 0.004, true)];
        let t = ratio_table(&both);
        assert!(t.contains("| t | 0.50 |"), "{t}");
        let lost = [mk(DEFAULT, 0.002, true), mk(BASELINE, 0.004, false)];
        assert!(ratio_table(&lost).contains("| t | se3-tuned lost |"));
        // No baseline: no table.
        assert!(ratio_table(&both[..1]).is_empty());
    }

    #[test]
    fn markdown_numbers_are_readable() {
        assert_eq!(md_num(Some(0.12345)), "0.1235");
        assert_eq!(md_num(Some(0.0)), "0.0000");
        assert_eq!(md_num(Some(1.5e-5)), "1.50e-5");
        assert_eq!(md_num(Some(80000.0)), "80000");
        assert_eq!(md_num(None), "-");
        assert_eq!(md_num(Some(f64::NAN)), "n/a");
    }
}
