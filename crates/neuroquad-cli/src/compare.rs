//! `neuroquad compare [SCENARIO ...] [--controller NAME ...] [--out DIR]`: every controller on
//! every scenario (defaults: all of `neuroquad_sim::controllers::NAMES` on the built-ins), each
//! a full run, and one table of the results. The README's comparison table is this command's
//! `comparison.md`.
//!
//! Each pair is a complete run written to `OUT/<scenario>/<controller>/` (`summary.json`,
//! `timeseries.csv` and the run's figures, as `neuroquad run` writes them, so any cell of the
//! table can be inspected; `--summaries-only` keeps just `summary.json`, which is much smaller
//! for the 80 000-step `rossler`). Pairs fly in parallel and are collected in input order, so the
//! table does not depend on the number of threads.
//!
//! `OUT/comparison.md` (also printed on stdout) and `OUT/comparison.csv` hold, per pair,
//! `scenario, controller, completed`, the tracking and actuator metrics, the identification
//! RMSE per state group (empty for controllers without an identifier) and the error of a run
//! that stopped early. `OUT/figures/<scenario>/<metric>.png` is a bar chart of each metric, one
//! bar per controller (one chart per scenario keeps the labels legible).
//!
//! A run that stops early is a result (its row says so), not a failure of the command: compare
//! exits 0 once everything is written.

use crate::figures;
use crate::output::{write_atomic, write_json, Recorder};
use crate::plot;
use crate::sweep::{apply_settings, load_scenario_value};
use crate::InputError;
use anyhow::Result;
use neuroquad_sim::controllers::NAMES;
use neuroquad_sim::runner::NullObserver;
use neuroquad_sim::scenario::BUILTINS;
use neuroquad_sim::summary::Summary;
use neuroquad_sim::{Scenario, Simulation};
use rayon::prelude::*;
use std::path::Path;
use std::process::ExitCode;

/// The table's metric columns and how to read each from a summary.
type Column = (&'static str, fn(&Summary) -> Option<f64>);

const COLUMNS: [Column; 11] = [
    ("pos_rmse_m", |s| Some(s.pos_rmse_m)),
    ("pos_max_err_m", |s| Some(s.pos_max_err_m)),
    ("yaw_rmse_deg", |s| Some(s.yaw_rmse_deg)),
    ("max_tilt_deg", |s| Some(s.max_tilt_deg)),
    ("thrust_min_n", |s| Some(s.thrust_min_n)),
    ("thrust_max_n", |s| Some(s.thrust_max_n)),
    ("saturated_frac", |s| Some(s.saturated_frac)),
    ("ident_rmse.attitude_rad", |s| {
        s.ident_rmse.map(|i| i.attitude_rad)
    }),
    ("ident_rmse.rates_rad_s", |s| {
        s.ident_rmse.map(|i| i.rates_rad_s)
    }),
    ("ident_rmse.position_m", |s| {
        s.ident_rmse.map(|i| i.position_m)
    }),
    ("ident_rmse.velocity_m_s", |s| {
        s.ident_rmse.map(|i| i.velocity_m_s)
    }),
];

/// Fly one pair and write its folder.
fn fly_pair(sc: &Scenario, controller: &str, dir: &Path, files: bool) -> Result<Summary> {
    let sim = Simulation::new(sc.clone()).map_err(InputError::from)?;
    let mut ctrl = sim.controller(Some(controller)).map_err(InputError::from)?;
    let summary = if files {
        let mut rec = Recorder::new();
        let outcome = sim.run(ctrl.as_mut(), &mut rec);
        let oc = &sc.output;
        if oc.csv {
            write_atomic(&dir.join("timeseries.csv"), &rec.to_csv())?;
        }
        if oc.figures {
            figures::draw(dir, sc, &rec, oc.svg)?;
        }
        Summary::new(&sim, ctrl.as_ref(), &outcome)
    } else {
        let outcome = sim.run(ctrl.as_mut(), &mut NullObserver);
        Summary::new(&sim, ctrl.as_ref(), &outcome)
    };
    write_json(&dir.join("summary.json"), &summary)?;
    Ok(summary)
}

/// Markdown number: four decimals, or scientific notation for small values.
fn md_num(v: Option<f64>) -> String {
    match v {
        Some(v) if !v.is_finite() => "n/a".into(),
        Some(v) if v != 0.0 && v.abs() < 1e-3 => format!("{v:.2e}"),
        Some(v) => format!("{v:.4}"),
        None => "-".into(),
    }
}

/// The Markdown table.
pub fn markdown(results: &[Summary]) -> String {
    let mut s = String::from("| scenario | controller | completed |");
    for (c, _) in COLUMNS.iter() {
        s.push_str(&format!(" {c} |"));
    }
    s.push_str(" error |\n|");
    s.push_str(&" --- |".repeat(COLUMNS.len() + 4));
    s.push('\n');
    for r in results {
        s.push_str(&format!(
            "| {} | {} | {} |",
            r.scenario,
            r.controller,
            if r.completed { "yes" } else { "**no**" }
        ));
        for (_, f) in COLUMNS.iter() {
            s.push_str(&format!(" {} |", md_num(f(r))));
        }
        let err = r.error.as_deref().unwrap_or("").replace('|', "\\|");
        s.push_str(&format!(" {err} |\n"));
    }
    s
}

/// The CSV table (full precision).
fn csv_table(results: &[Summary]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut h = vec!["scenario", "controller", "completed"];
    h.extend(COLUMNS.iter().map(|c| c.0));
    h.push("error");
    w.write_record(&h)?;
    for r in results {
        let mut rec = vec![
            r.scenario.clone(),
            r.controller.clone(),
            r.completed.to_string(),
        ];
        for (_, f) in COLUMNS.iter() {
            rec.push(
                f(r).filter(|v| v.is_finite())
                    .map(|v| ryu::Buffer::new().format(v).to_string())
                    .unwrap_or_default(),
            );
        }
        rec.push(r.error.clone().unwrap_or_default());
        w.write_record(rec)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// `neuroquad compare`.
pub fn compare(
    scenarios: &[String],
    controllers: &[String],
    out: &Path,
    set: &[String],
    summaries_only: bool,
) -> Result<ExitCode> {
    let names: Vec<String> = if scenarios.is_empty() {
        BUILTINS.iter().map(|b| b.name.to_string()).collect()
    } else {
        scenarios.to_vec()
    };
    let controllers: Vec<String> = if controllers.is_empty() {
        NAMES.iter().map(|s| s.to_string()).collect()
    } else {
        controllers.to_vec()
    };
    for c in &controllers {
        if !NAMES.contains(&c.as_str()) {
            return Err(InputError(format!(
                "--controller {c}: unknown controller (known: {})",
                NAMES.join(", ")
            ))
            .into());
        }
    }
    // Every input is checked before anything flies or is written.
    let mut parsed = Vec::new();
    for n in &names {
        let mut v = load_scenario_value(n)?;
        apply_settings(&mut v, set)?;
        let sc = Scenario::from_value(v).map_err(|e| InputError(format!("{n}: {e}")))?;
        parsed.push(sc);
    }
    let pairs: Vec<(&Scenario, &str)> = parsed
        .iter()
        .flat_map(|s| controllers.iter().map(move |c| (s, c.as_str())))
        .collect();
    eprintln!(
        "compare: {} scenario(s) x {} controller(s) on {} thread(s) -> {}",
        parsed.len(),
        controllers.len(),
        rayon::current_num_threads(),
        out.display()
    );
    let results: Vec<Summary> = pairs
        .par_iter()
        .map(|(sc, c)| {
            let dir = out.join(&sc.name).join(c);
            let s = fly_pair(sc, c, &dir, !summaries_only)?;
            eprintln!(
                "  {:<12} {:<20} pos_rmse_m {:.4}  {}",
                s.scenario,
                s.controller,
                s.pos_rmse_m,
                if s.completed { "completed" } else { "FAILED" }
            );
            Ok(s)
        })
        .collect::<Result<Vec<_>>>()?;
    let md = markdown(&results);
    write_atomic(&out.join("comparison.md"), md.as_bytes())?;
    write_atomic(&out.join("comparison.csv"), &csv_table(&results)?)?;
    // One chart per scenario and metric, bars labelled by controller: all pairs on one axis
    // would crowd the `scenario/controller` labels into each other.
    let jobs: Vec<(&Scenario, &Column)> = parsed
        .iter()
        .flat_map(|sc| COLUMNS.iter().map(move |c| (sc, c)))
        .collect();
    jobs.par_iter().try_for_each(|(sc, (name, f))| {
        let dir = out.join("figures").join(&sc.name);
        std::fs::create_dir_all(&dir)
            .map_err(|e| anyhow::anyhow!("creating {}: {e}", dir.display()))?;
        let bars: Vec<(&str, f64)> = results
            .iter()
            .filter(|r| r.scenario == sc.name)
            .map(|r| (r.controller.as_str(), f(r).unwrap_or(f64::NAN)))
            .collect();
        plot::bars(
            &dir.join(name),
            &format!("{}: {name}", sc.name),
            name,
            &bars,
            false,
        )
    })?;
    print!("{md}");
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_numbers_are_readable() {
        assert_eq!(md_num(Some(0.12345)), "0.1235");
        assert_eq!(md_num(Some(0.0)), "0.0000");
        assert_eq!(md_num(Some(1.5e-5)), "1.50e-5");
        assert_eq!(md_num(None), "-");
        assert_eq!(md_num(Some(f64::NAN)), "n/a");
    }
}
