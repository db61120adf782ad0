//! `neuroquad reproduce` flies the paper's two experiments exactly as the code before the
//! issue-7 redesign did, for every controller: the 22 documented `timeseries.csv` columns
//! (`t..mass`, text byte for byte) and the `summary.json` metrics (every key the pre-redesign
//! file had, except the wall-clock ones and `params`) hash to the values of that baseline.
//!
//! Only the documented columns and the baseline's keys are hashed, so columns appended after
//! `mass` and keys added to `summary.json` do not break the test; a changed number does. The
//! expected hashes are FNV-1a 64 of the outputs of the code before the redesign (commit
//! 99017a9); the CSV hash equals FNV-1a of `cut -d, -f1-22 timeseries.csv`.
//!
//! Deliberate change: `max_tilt_deg`, `thrust_max_n`, `thrust_min_n` and
//! `saturated_frac` now score the documented window `t >= settle_s` (they counted from t = 0;
//! the whole-run extremes moved to `*_whole_run_*` keys, which are not hashed). Two summaries
//! changed, because their extremes fell in the join: `neural-smc` / `circle_wind` and
//! `neural-smc-literal` / `rossler`; their summary hashes were updated. No CSV hash changed.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The summary keys the baseline holds, minus `wall_s`, `steps_per_s`, `cost_s` and `params`.
const SUMMARY_KEYS: [&str; 23] = [
    "scenario",
    "controller",
    "seed",
    "duration_s",
    "steps",
    "pos_rmse_m",
    "pos_max_err_m",
    "settle_s",
    "yaw_rmse_deg",
    "max_tilt_deg",
    "thrust_max_n",
    "thrust_min_n",
    "saturated_frac",
    "ident_rmse",
    "completed",
    "error",
    "pos_rmse_axis_m",
    "mass_phases",
    "ref_peak_speed_m_s",
    "ref_peak_accel_m_s2",
    "ref_peak_vertical_accel_m_s2",
    "sim_s",
    "thrust_step_mean_n",
];

/// `(controller, scenario, csv hash, summary hash)` of the baseline.
const GOLDEN: [(&str, &str, u64, u64); 8] = [
    (
        "neural-smc",
        "rossler",
        0x0a59edd08a24c381,
        0x203fa1d6671c2005,
    ),
    (
        "neural-smc",
        "circle_wind",
        0xdaa26d94a58f814a,
        0x0aaa24bedd156240,
    ),
    (
        "neural-smc-literal",
        "rossler",
        0xd70da4154b22fcb5,
        0x9fedbe0acf5aa4a6,
    ),
    (
        "neural-smc-literal",
        "circle_wind",
        0x43f5eb83fe21a30f,
        0x3a093d201b22ff0c,
    ),
    (
        "nominal-smc",
        "rossler",
        0x57e4bc36bba0fe1c,
        0x74e06e408741bef4,
    ),
    (
        "nominal-smc",
        "circle_wind",
        0xbb609abd95da1f38,
        0xd59bf2b22494abe4,
    ),
    ("se3", "rossler", 0x081b3ecdc98e3aca, 0x40b72854b2465436),
    ("se3", "circle_wind", 0xce9984f83dc91cdc, 0x74f40ce4378a1af4),
];

fn fnv1a(h: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *h ^= u64::from(*b);
        *h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a of the first 22 comma-separated fields of every line, each line ended by `\n`
/// (what `cut -d, -f1-22` prints).
fn csv_hash(text: &str) -> u64 {
    let mut h = FNV_OFFSET;
    for line in text.lines() {
        let end = line
            .match_indices(',')
            .nth(21)
            .map_or(line.len(), |(i, _)| i);
        fnv1a(&mut h, &line.as_bytes()[..end]);
        fnv1a(&mut h, b"\n");
    }
    h
}

/// A canonical text of `v`: object keys sorted, numbers as serde_json prints them.
fn canonical(v: &Value, out: &mut String) {
    match v {
        Value::Object(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&serde_json::to_string(k).unwrap());
                out.push(':');
                canonical(&m[*k], out);
            }
            out.push('}');
        }
        Value::Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                canonical(x, out);
            }
            out.push(']');
        }
        other => out.push_str(&serde_json::to_string(other).unwrap()),
    }
}

/// FNV-1a of the baseline's summary keys, in [`SUMMARY_KEYS`] order, as `key=value\n`.
fn summary_hash(text: &str) -> u64 {
    let v: Value = serde_json::from_str(text).unwrap();
    let mut h = FNV_OFFSET;
    for k in SUMMARY_KEYS {
        let mut s = format!("{k}=");
        match v.get(k) {
            Some(x) => canonical(x, &mut s),
            None => s.push_str("<missing>"),
        }
        s.push('\n');
        fnv1a(&mut h, s.as_bytes());
    }
    h
}

fn hashes(dir: &Path) -> (u64, u64) {
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    (csv_hash(&csv), summary_hash(&summary))
}

#[test]
fn reproduce_gives_the_baseline_numbers_for_every_controller() {
    let out = std::env::temp_dir().join(format!("neuroquad-golden-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut failures = Vec::new();
    for controller in ["neural-smc", "neural-smc-literal", "nominal-smc", "se3"] {
        let dir: PathBuf = out.join(controller);
        let o = Command::new(env!("CARGO_BIN_EXE_neuroquad"))
            .args(["reproduce", "--controller", controller, "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{controller}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        for (c, s, csv, summary) in GOLDEN.iter().filter(|g| g.0 == controller) {
            let d = dir.join(s);
            let header = std::fs::read_to_string(d.join("timeseries.csv"))
                .unwrap()
                .lines()
                .next()
                .unwrap()
                .split(',')
                .take(22)
                .collect::<Vec<_>>()
                .join(",");
            assert_eq!(
                header,
                "t,phi,theta,psi,p,q,r,x,y,z,u,v,w,x_ref,y_ref,z_ref,psi_ref,T1,T2,T3,T4,mass"
            );
            let got = hashes(&d);
            if got != (*csv, *summary) {
                failures.push(format!(
                    "{c} {s}: csv {:#018x} summary {:#018x}, expected {csv:#018x} {summary:#018x}",
                    got.0, got.1
                ));
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    let _ = std::fs::remove_dir_all(&out);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_hashes_see_a_change_in_any_hashed_field() {
    let csv = "t,a\n0.0,1.0\n";
    assert_ne!(csv_hash(csv), csv_hash("t,a\n0.0,1.5\n"));
    // Columns after the 22nd are not hashed.
    let wide = |last: &str| {
        let mut cols: Vec<String> = (0..22).map(|i| i.to_string()).collect();
        cols.push(last.into());
        cols.join(",")
    };
    assert_eq!(csv_hash(&wide("x")), csv_hash(&wide("y")));
    assert_eq!(
        csv_hash(&wide("x")),
        csv_hash(&wide("x")[..wide("x").len() - 2])
    );
    let s = r#"{"pos_rmse_m": 0.25, "wall_s": 1.0, "extra": 3}"#;
    assert_eq!(
        summary_hash(s),
        summary_hash(r#"{"wall_s": 9.0, "pos_rmse_m": 0.25}"#)
    );
    assert_ne!(summary_hash(s), summary_hash(r#"{"pos_rmse_m": 0.26}"#));
}
