//! One table of metrics, checked from the outside: every number of a run's `summary.json`
//! that is a metric appears in `sweep.csv`, in `sweep.json`'s statistics and in both comparison
//! tables. The list of metrics is taken from the summary file itself (walked as JSON), not
//! from the table the files are derived from.

mod common;
use common::Scratch;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// A short windy circle with a payload step at 8 s and a 5 s lap: an identifier, two mass
/// phases, two laps flown to their end.
const SCENARIO: [&str; 11] = [
    "circle_wind",
    "--set",
    "duration_s=16",
    "--set",
    "settle_s=2",
    "--set",
    "events[0].t_s=8",
    "--set",
    "events[0].mass_scale=1.2",
    "--set",
    "trajectory.path.period_s=5",
];

fn scratch() -> Scratch {
    Scratch::new("neuroquad-metrics", "run")
}

fn neuroquad(args: &[&str], out: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_neuroquad"))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Numbers of `summary.json` that are not metrics: the run's identity and settings, and
/// wall-clock measurements (which differ between two flights of one run).
fn not_a_metric(path: &str) -> bool {
    ["seed", "duration_s", "settle_s", "wall_s", "steps_per_s"].contains(&path)
        || path.starts_with("params.")
        || path.starts_with("cost_s.")
}

/// Every numeric leaf of a JSON document as a flattened path (`a.b`, `a[0].b`).
fn numeric_leaves(v: &Value, path: String, out: &mut Vec<String>) {
    let join = |k: &str| {
        if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        }
    };
    match v {
        Value::Number(_) => out.push(path),
        Value::Object(m) => m.iter().for_each(|(k, v)| numeric_leaves(v, join(k), out)),
        Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                numeric_leaves(v, format!("{path}[{i}]"), out);
            }
        }
        _ => {}
    }
}

fn csv_header(p: &Path) -> Vec<String> {
    let mut r = csv::Reader::from_path(p).unwrap();
    r.headers().unwrap().iter().map(str::to_string).collect()
}

#[test]
fn every_metric_of_summary_json_is_in_the_sweep_and_comparison_files() {
    let d = scratch();
    neuroquad(
        &[&["run"], &SCENARIO[..], &["--no-figures"]].concat(),
        &d.join("run"),
    );
    let sweep = d.join("sweep");
    neuroquad(
        &[&["sweep"], &SCENARIO[..], &["--runs", "1", "--no-figures"]].concat(),
        &sweep,
    );
    let compare = d.join("compare");
    neuroquad(
        &[
            &["compare"],
            &SCENARIO[..],
            &["--controller", "neural-smc", "--summaries-only"],
        ]
        .concat(),
        &compare,
    );

    let summary: Value =
        serde_json::from_slice(&std::fs::read(d.join("run/circle_wind/summary.json")).unwrap())
            .unwrap();
    let mut leaves = Vec::new();
    numeric_leaves(&summary, String::new(), &mut leaves);
    let metrics: Vec<&String> = leaves.iter().filter(|p| !not_a_metric(p)).collect();
    // The walk sees what it should: the metric that once drifted, both mass phases.
    for m in [
        "thrust_step_mean_n",
        "mass_phases[1].thrust_mean_n",
        "ident_rmse.position_m",
        "lap_rmse_m[1]",
    ] {
        assert!(metrics.iter().any(|p| *p == m), "{m} not in summary.json");
    }

    let sweep_csv = csv_header(&sweep.join("sweep.csv"));
    let sweep_json: Value =
        serde_json::from_slice(&std::fs::read(sweep.join("sweep.json")).unwrap()).unwrap();
    let stats = &sweep_json["results"][0]["metrics"];
    let compare_csv = csv_header(&compare.join("comparison.csv"));
    let compare_md = std::fs::read_to_string(compare.join("comparison.md")).unwrap();
    for m in &metrics {
        assert!(sweep_csv.contains(m), "{m} missing from sweep.csv");
        assert!(
            stats[m.as_str()]["median"].is_number(),
            "{m} missing from sweep.json: {}",
            stats[m.as_str()]
        );
        assert!(compare_csv.contains(m), "{m} missing from comparison.csv");
        assert!(
            compare_md
                .lines()
                .any(|l| l.starts_with(&format!("| {m} |"))),
            "{m} missing from comparison.md"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}
