//! The tables of an experiment: a grid of one metric, a row per scenario and controller, a row
//! per entry of `rows`, and a Monte-Carlo sweep's statistics per controller (see the parent
//! module for the layouts).

use super::{all_stats, input, Experiment, Shown};
use crate::eval::compare;
use crate::eval::summary::Summary;
use crate::eval::sweep::{controller_stats, Plan, SweepSpec};
use crate::eval::table;
use crate::eval::EvalError;
use crate::overrides::get_dotted;
use crate::scenario::Scenario;
use crate::source::{load_value, ScenarioSource};

/// A row per controller of the sweep: failures, then the chosen statistics of each metric.
pub(super) fn sweep_table(
    name: &str,
    exp: &Experiment,
    spec: &SweepSpec,
) -> Result<String, EvalError> {
    let plan = Plan::new(spec)?;
    let def = plan.definition();
    for (i, m) in exp.metrics.iter().enumerate() {
        if !def.metrics.contains(&m.column) {
            return Err(input(
                name,
                &format!("metrics[{i}]"),
                format!("`{}` is not a column of this sweep", m.column),
            ));
        }
    }
    let indices: Vec<usize> = (0..def.runs).collect();
    let rows = plan.run(&indices, &|| {});
    let stats = controller_stats(def, &rows);
    let mut t = String::from("| controller | failed |");
    let mut cols = 0;
    for m in &exp.metrics {
        for st in &m.stats {
            t.push_str(&format!(
                " {} {} |",
                st.label(),
                m.label.as_deref().unwrap_or(&m.column)
            ));
            cols += 1;
        }
    }
    t.push_str("\n| --- | --- |");
    t.push_str(&" --- |".repeat(cols));
    t.push('\n');
    for c in &stats {
        t.push_str(&format!(
            "| `{}` | {} / {} |",
            c.controller, c.failures, c.runs
        ));
        for m in &exp.metrics {
            let st = c.metric(&m.column).expect("a column of the sweep");
            for which in &m.stats {
                let shown = match which.of(st) {
                    Some(v) => match m.decimals {
                        Some(d) => format!("{:.*}", d, v * m.scale),
                        None => compare::md_num(Some(v * m.scale)),
                    },
                    None => "-".into(),
                };
                t.push_str(&format!(" {shown} |"));
            }
        }
        t.push('\n');
    }
    Ok(t)
}

/// A row per scenario, a column per key: the value the scenario's file writes (after the
/// experiment's `set`), "default" where it leaves the key to the schema. A key no scenario
/// writes is refused: it is a typo or shows nothing.
pub(super) fn settings_table(name: &str, exp: &Experiment) -> Result<String, EvalError> {
    let values: Vec<toml::Value> = exp
        .scenarios
        .iter()
        .map(|s| Ok(load_value(&ScenarioSource::from_arg(s), &exp.set)?))
        .collect::<Result<_, EvalError>>()?;
    let mut cells = vec![Vec::new(); values.len()];
    for (i, key) in exp.keys.iter().enumerate() {
        let mut written = false;
        for (v, row) in values.iter().zip(&mut cells) {
            let got = get_dotted(v, key)
                .map_err(|e| input(name, &format!("keys[{i}]"), e.to_string()))?;
            written |= got.is_some();
            row.push(match got {
                Some(toml::Value::String(s)) => s.clone(),
                Some(other) => format!("`{other}`"),
                None => "default".into(),
            });
        }
        if !written {
            return Err(input(
                name,
                &format!("keys[{i}]"),
                format!("`{key}` is written by none of the scenarios"),
            ));
        }
    }
    let mut t = String::from("| scenario |");
    for k in &exp.keys {
        t.push_str(&format!(" `{k}` |"));
    }
    t.push_str("\n| --- |");
    t.push_str(&" --- |".repeat(exp.keys.len()));
    t.push('\n');
    for (s, row) in exp.scenarios.iter().zip(&cells) {
        t.push_str(&format!("| `{s}` |"));
        for c in row {
            t.push_str(&format!(" {} |", c.replace('|', "\\|").replace('\n', " ")));
        }
        t.push('\n');
    }
    Ok(t)
}

/// Every column a page may show: the metrics, with the first mass phases and laps spelled out
/// (`mass_phases[1].thrust_mean_n`, `lap_rmse_m[9]`).
pub(super) fn known_columns() -> Vec<table::Column> {
    table::columns_with_laps(MAX_PHASES, MAX_LAPS)
}

const MAX_PHASES: usize = 16;
const MAX_LAPS: usize = 100;

pub(super) fn column(name: &str) -> table::Column {
    known_columns()
        .into_iter()
        .find(|c| c.name == name)
        .expect("checked by parse")
}

pub(super) fn cell(s: &Summary, m: &Shown) -> String {
    match column(&m.column).value(s) {
        Some(v) => match m.decimals {
            Some(d) => format!("{:.*}", d, v * m.scale),
            None => compare::md_num(Some(v * m.scale)),
        },
        None => "-".into(),
    }
}

pub(super) fn lost(s: &Summary) -> String {
    format!("lost at {:.2} s", s.sim_s)
}

/// One metric: a row per controller, a column per scenario.
pub(super) fn grid(
    exp: &Experiment,
    scenarios: &[Scenario],
    controllers: &[String],
    summaries: &[Summary],
) -> String {
    let m = Shown {
        column: exp.metric.clone().expect("checked by parse"),
        label: None,
        scale: exp.scale,
        decimals: Some(exp.decimals),
        stats: all_stats(),
    };
    let mut t = String::from("| controller |");
    for sc in scenarios {
        t.push_str(&format!(" `{}` |", sc.name));
    }
    t.push_str("\n| --- |");
    t.push_str(&" --- |".repeat(scenarios.len()));
    t.push('\n');
    for (ci, c) in controllers.iter().enumerate() {
        t.push_str(&format!("| `{c}` |"));
        for si in 0..scenarios.len() {
            let s = &summaries[si * controllers.len() + ci];
            let shown = if s.completed { cell(s, &m) } else { lost(s) };
            t.push_str(&format!(" {shown} |"));
        }
        t.push('\n');
    }
    t
}

/// A row per scenario × controller, a column per shown metric.
pub(super) fn pairs_table(exp: &Experiment, summaries: &[Summary]) -> String {
    let mut t = String::from("| scenario | controller | completed |");
    for m in &exp.metrics {
        t.push_str(&format!(" {} |", m.label.as_deref().unwrap_or(&m.column)));
    }
    t.push_str("\n| --- | --- | --- |");
    t.push_str(&" --- |".repeat(exp.metrics.len()));
    t.push('\n');
    for s in summaries {
        t.push_str(&format!("| `{}` | `{}` |", s.scenario, s.controller));
        if s.completed {
            t.push_str(" yes |");
            for m in &exp.metrics {
                t.push_str(&format!(" {} |", cell(s, m)));
            }
        } else {
            t.push_str(&format!(" {} |", lost(s)));
            t.push_str(&" - |".repeat(exp.metrics.len()));
        }
        t.push('\n');
    }
    t
}

/// A row per entry of `rows`, a column per scenario × controller × metric.
pub(super) fn rows_table(
    exp: &Experiment,
    scenarios: &[Scenario],
    controllers: &[String],
    summaries: &[Summary],
) -> String {
    // Rows that name their own controller fly one pair per scenario.
    let controllers: &[String] = if controllers.is_empty() {
        &[String::new()][..]
    } else {
        controllers
    };
    let several = controllers.len() > 1;
    let mut t = format!("| {} |", exp.row_header.as_deref().unwrap_or("variant"));
    for sc in scenarios {
        for c in controllers {
            for m in &exp.metrics {
                let label = m.label.as_deref().unwrap_or(&m.column);
                if several {
                    t.push_str(&format!(" `{}`, `{c}`: {label} |", sc.name));
                } else if scenarios.len() == 1 {
                    t.push_str(&format!(" {label} |"));
                } else {
                    t.push_str(&format!(" `{}`: {label} |", sc.name));
                }
            }
        }
    }
    let cols = scenarios.len() * controllers.len() * exp.metrics.len();
    t.push_str("\n| --- |");
    t.push_str(&" --- |".repeat(cols));
    t.push('\n');
    let per_row = scenarios.len() * controllers.len();
    for (ri, row) in exp.rows.iter().enumerate() {
        t.push_str(&format!("| {} |", row.label.replace('|', "\\|")));
        for s in &summaries[ri * per_row..(ri + 1) * per_row] {
            for (mi, m) in exp.metrics.iter().enumerate() {
                let shown = match (s.completed, mi) {
                    (true, _) => cell(s, m),
                    (false, 0) => lost(s),
                    (false, _) => "-".into(),
                };
                t.push_str(&format!(" {shown} |"));
            }
        }
        t.push('\n');
    }
    t
}
