//! `neuroquad suite` end to end, on a suite folder of two real-vehicle scenarios shortened to
//! 6 s, and its bad input.

use std::path::Path;
use std::process::Command;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

#[test]
fn suite_scores_every_controller_against_se3_tuned_and_writes_the_tables() {
    let base = std::env::temp_dir().join(format!("neuroquad-suite-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let suite = base.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    for f in ["suite_indoor_figure8.toml", "suite_helix_yaw_delay2.toml"] {
        std::fs::copy(root().join("scenarios/suite").join(f), suite.join(f)).unwrap();
    }
    let out = base.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_neuroquad"))
        .args(["suite", "--controller", "indi", "--controller", "se3"])
        .args(["--set", "duration_s=6", "--set", "settle_s=2"])
        .arg("--suite")
        .arg(&suite)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("suite.md")).unwrap();
    assert_eq!(String::from_utf8_lossy(&o.stdout), md, "printed too");
    // The baseline is added; one table per controller; se3-tuned's own ratio is 1.
    assert!(md.contains("| indi | 2/2 |"), "{md}");
    assert!(md.contains("| se3 | "), "{md}");
    assert!(
        md.contains("| se3-tuned | 2/2 | 1.00 (2 scenarios) | 1.00 |"),
        "{md}"
    );
    assert_eq!(md.matches("| geometric mean |").count(), 3, "{md}");
    assert!(
        md.contains("| scenario | completed | pos_rmse_m | pos_max_err_m | thrust_step_mean_n | RMSE / se3-tuned |"),
        "{md}"
    );
    let csv = std::fs::read_to_string(out.join("suite.csv")).unwrap();
    // Header, then per controller two scenarios and the geometric mean.
    assert_eq!(csv.lines().count(), 1 + 3 * 3, "{csv}");
    assert!(csv
        .lines()
        .any(|l| l.starts_with("se3-tuned,suite_helix_yaw_delay2,true,")));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("suite.json")).unwrap()).unwrap();
    let indi = &json[0];
    assert_eq!(indi["controller"], "indi");
    assert_eq!(indi["rows"].as_array().unwrap().len(), 2);
    let rmse = indi["rows"][0]["pos_rmse_m"].as_f64().unwrap();
    assert!(rmse > 0.0 && rmse < 0.2, "{rmse}");
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_bad_controller_or_folder_is_bad_input_and_writes_nothing() {
    let out = std::env::temp_dir().join(format!("neuroquad-suite-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_neuroquad"))
        .args(["suite", "--controller", "pid"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("pid"));
    let o = Command::new(env!("CARGO_BIN_EXE_neuroquad"))
        .args(["suite", "--suite", "/nonexistent/suite"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("suite"));
    assert!(!out.exists());
}

#[test]
fn suite_refuses_a_folder_of_the_user_before_it_flies_and_force_replaces_an_unmarked_one() {
    let base = std::env::temp_dir().join(format!("neuroquad-suite-own-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let out = base.join("mine");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("precious.txt"), "keep").unwrap();
    // One scenario shortened to 1 s keeps the forced run cheap.
    let suite = base.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    std::fs::copy(
        root().join("scenarios/suite/suite_indoor_figure8.toml"),
        suite.join("a.toml"),
    )
    .unwrap();
    let fly = |force: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_neuroquad"));
        c.args(["suite", "--controller", "se3-tuned"])
            .args(["--set", "duration_s=1", "--set", "settle_s=0"])
            .arg("--suite")
            .arg(&suite)
            .arg("--out")
            .arg(&out);
        if force {
            c.arg("--force");
        }
        c.output().unwrap()
    };
    let o = fly(false);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("mine"), "names the folder: {err}");
    assert!(
        !err.contains("suite: 1 scenario"),
        "refused before flying: {err}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("precious.txt")).unwrap(),
        "keep"
    );
    let o = fly(true);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("suite.md").exists() && out.join(".neuroquad").exists());
    let _ = std::fs::remove_dir_all(&base);
}
