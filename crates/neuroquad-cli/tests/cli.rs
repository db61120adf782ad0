//! The `neuroquad` binary end to end: exit codes, what it writes and what it refuses to write.

mod common;
use common::Scratch;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_neuroquad"))
}

/// A fresh, empty folder for one test.
fn scratch(name: &str) -> Scratch {
    Scratch::new("neuroquad-cli", name)
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

/// A short windy circle: exercises turbulence, flapping and drag in a few seconds of flight.
fn short_circle(dir: &Path, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/circle_wind.toml"
    ))
    .unwrap()
    .replace("duration_s = 120.0", "duration_s = 15.0")
    .replace("settle_s = 10.0", "settle_s = 5.0");
    let path = dir.join("short.toml");
    std::fs::write(&path, format!("{text}\n{extra}")).unwrap();
    path
}

fn bad_input_case(name: &str, edit: impl Fn(String) -> String, field: &str) {
    let d = scratch(name);
    let text = edit(std::fs::read_to_string(short_circle(&d, "")).unwrap());
    let path = d.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let out_dir = d.join("out");
    let o = run(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(err.contains(field), "stderr should name {field}: {err}");
    assert!(!out_dir.exists(), "bad input must write nothing");
}

#[test]
fn a_typo_in_a_key_exits_2_naming_it_and_writes_nothing() {
    bad_input_case(
        "typo",
        |t| t.replace("flap_angle_deg = 5.0", "flap_angel_deg = 5.0"),
        "plant.flap_angel_deg",
    );
}

#[test]
fn a_negative_mass_exits_2_naming_it() {
    bad_input_case(
        "mass",
        |t| t.replace("[plant]", "[airframe]\nmass_kg = -1.4\n\n[plant]"),
        "airframe.mass_kg",
    );
}

#[test]
fn hover_above_the_thrust_limit_exits_2_naming_it() {
    bad_input_case(
        "hover",
        |t| t.replace("[plant]", "[airframe]\nthrust_max_n = 3.0\n\n[plant]"),
        "airframe.thrust_max_n",
    );
}

#[test]
fn an_unknown_scenario_or_controller_exits_2() {
    let o = run(&["run", "no_such_scenario"]);
    assert_eq!(o.status.code(), Some(2));
    let d = scratch("ctrl");
    let p = short_circle(&d, "");
    let o = run(&[
        "run",
        p.to_str().unwrap(),
        "--controller",
        "nope",
        "--out",
        d.join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope"));
}

#[test]
fn scenarios_lists_the_builtins() {
    let o = run(&["scenarios"]);
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    let names: Vec<&str> = s.lines().map(|l| l.split('\t').next().unwrap()).collect();
    assert_eq!(
        names,
        [
            "rossler",
            "circle_wind",
            "rossler_real",
            "circle_wind_real",
            "circle_fast",
            "crazyflie"
        ]
    );
}

#[test]
fn a_run_writes_csv_summary_and_figures_and_the_same_seed_gives_the_same_bytes() {
    let d = scratch("seed");
    let p = short_circle(&d, "");
    let fly = |out: &str, seed: &str| {
        let o = run(&[
            "run",
            p.to_str().unwrap(),
            "--out",
            d.join(out).to_str().unwrap(),
            "--seed",
            seed,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(d.join(out).join("circle_wind/timeseries.csv")).unwrap()
    };
    let a = fly("a", "11");
    let b = fly("b", "11");
    let c = fly("c", "12");
    assert_eq!(a, b, "same seed, different bytes");
    assert_ne!(a, c, "the seed must reach the turbulence");
    let text = String::from_utf8(a).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with(
        "t,phi,theta,psi,p,q,r,x,y,z,u,v,w,x_ref,y_ref,z_ref,psi_ref,T1,T2,T3,T4,mass"
    ));
    // One row per control step, full precision: the numbers read back.
    assert_eq!(text.lines().count(), 1 + 750);
    let row: Vec<f64> = text
        .lines()
        .nth(100)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((row[0] - 99.0 * 0.02).abs() < 1e-12);
    let run_dir = d.join("a/circle_wind");
    for f in [
        "summary.json",
        "path_3d.png",
        "position_yaw.png",
        "thrusts.png",
        "flapping.png",
        "wind_body.png",
    ] {
        let meta = std::fs::metadata(run_dir.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(meta.len() > 0);
    }
    let no_partials = std::fs::read_dir(&run_dir)
        .unwrap()
        .all(|e| !e.unwrap().file_name().to_string_lossy().contains("partial"));
    assert!(no_partials);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run_dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["completed"], true);
    assert_eq!(summary["steps"], 750);
    assert!(summary["pos_rmse_m"].as_f64().unwrap() < 0.1);
}

#[test]
fn a_run_that_diverges_keeps_what_it_wrote_and_says_why() {
    // The true inertia is 0.3 % of what the controller believes: its attitude loop is
    // hundreds of times too stiff and the vehicle tumbles.
    let d = scratch("diverge");
    let p = short_circle(&d, "");
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace("[plant]", "[plant]\ninertia_scale = 0.003");
    std::fs::write(&p, text).unwrap();
    let out = d.join("out");
    let o = run(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let run_dir = out.join("circle_wind");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run_dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["completed"], false);
    let err = summary["error"].as_str().unwrap();
    assert!(
        err.contains("pitch") || err.contains("lost") || err.contains("refused"),
        "{err}"
    );
    let steps = summary["steps"].as_u64().unwrap() as usize;
    assert!(steps < 750);
    let csv = std::fs::read_to_string(run_dir.join("timeseries.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + steps);
}

#[test]
fn a_rerun_replaces_the_whole_folder_and_cleans_dead_temporaries() {
    // A later run with `--no-figures` and `csv = false` must not leave the earlier run's CSV
    // and PNGs beside its new summary, and no `.partial` file may stay behind.
    let d = scratch("unit");
    let p = short_circle(&d, "");
    let out = d.join("out");
    let fly = |extra: &[&str]| {
        let o = bin()
            .args(["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    fly(&[]);
    let run_dir = out.join("circle_wind");
    assert!(run_dir.join("timeseries.csv").is_file() && run_dir.join("thrusts.png").is_file());
    // What a writer killed mid-run leaves: a staging folder of a dead process.
    let dead = out.join(format!(".circle_wind.{}-0.staging", u32::MAX - 3));
    std::fs::create_dir_all(&dead).unwrap();
    std::fs::write(dead.join("summary.json"), "{").unwrap();
    // A staging folder holds neuroquad's marker from its creation: that is what makes it
    // neuroquad's to remove.
    std::fs::write(dead.join(".neuroquad"), "").unwrap();
    fly(&["--no-figures", "--set", "output.csv=false", "--seed", "5"]);
    let mut names: Vec<String> = std::fs::read_dir(&run_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [".neuroquad", "summary.json"],
        "stale files beside the new summary"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run_dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["seed"], 5);
    let left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        left,
        ["circle_wind"],
        "temporaries left beside the run folder"
    );
}

/// `neuroquad run ARGS` into a fresh folder: exit code, stderr, and whether anything was
/// written.
fn run_in(name: &str, args: &[&str]) -> (Option<i32>, String, bool) {
    let d = scratch(name);
    let out = d.join("out");
    let o = bin()
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out.exists(),
    )
}

#[test]
fn the_issue_10_inputs_exit_2_naming_the_key_the_user_wrote_before_any_work() {
    // Each used to hang, fly and fail late, be accepted, or name another key.
    let cases: [(&[&str], &str); 8] = [
        // A 33-hour burn-in.
        (
            &[
                "rossler",
                "--set",
                "trajectory.path.burn_in_steps=10000000000000",
            ],
            "trajectory.path.burn_in_steps",
        ),
        // Used to report `controller.mass_scale`, `trajectory.path.rate_deg_s`, `wind.duration_s`.
        (
            &["circle_wind", "--set", "events[0].t_s=5"],
            "events[0].t_s",
        ),
        (
            &["rossler", "--set", "trajectory.yaw.rate_deg_s=abc"],
            "trajectory.yaw.rate_deg_s",
        ),
        (
            &["circle_wind", "--set", "wind.gusts[0].start_s=1"],
            "wind.gusts[0].start_s",
        ),
        // Events and gusts after the end of the run.
        (&["rossler", "--set", "duration_s=300"], "events[0].t_s"),
        (
            &[
                "circle_wind",
                "--set",
                "wind.gusts[0].start_s=500",
                "--set",
                "wind.gusts[0].duration_s=1",
                "--set",
                "wind.gusts[0].amplitude_m_s=[1.0, 0.0, 0.0]",
            ],
            "wind.gusts[0].start_s",
        ),
        // A 300-byte name flew, then failed to create its folder.
        (&["circle_wind", "--set", "name=../x"], "name"),
        (
            &["circle_wind", "--set", "initial.offset_m[0]=1e300"],
            "initial.offset_m[0]",
        ),
    ];
    for (i, (args, key)) in cases.iter().enumerate() {
        let (code, err, wrote) = run_in(&format!("bad-input-{i}"), args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(key), "{args:?} should name {key}: {err}");
        assert!(!wrote, "{args:?}: bad input must write nothing");
    }
    let long = format!("name={}", "a".repeat(300));
    let (code, err, wrote) = run_in("longname", &["circle_wind", "--set", &long]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("name") && err.contains("at most"), "{err}");
    assert!(!wrote);
}

#[test]
fn a_closed_stdout_ends_bench_quietly() {
    use std::io::Read;
    let mut child = bin()
        .args([
            "bench",
            "--repeat",
            "1",
            "--scenario",
            "circle_wind",
            "--controller",
            "se3",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Read one line, then close the pipe (what `| head -1` does).
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 16];
    stdout.read_exact(&mut first).unwrap();
    drop(stdout);
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_ne!(o.status.code(), Some(101), "{err}");
}

#[test]
fn frontier_writes_its_table_and_a_figure_per_axis_and_refuses_a_bad_axis() {
    let d = scratch("frontier");
    let spec = d.join("f.toml");
    std::fs::write(
        &spec,
        "scenario = \"circle_wind_real\"\nseeds = 1\ncontrollers = [\"se3\"]\n\
         set = [\"duration_s=1\", \"settle_s=0.2\"]\n\
         [[axes]]\nname = \"lag\"\nkeys = [\"actuators.time_constant_s\"]\nvalues = [0.0, 0.05]\n\
         [[axes]]\nname = \"noise\"\nkeys = [\"sensors.noise_scale\"]\nvalues = [0.0, 2.0]\n",
    )
    .unwrap();
    let out = d.join("out");
    let o = run(&[
        "frontier",
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("frontier.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4, "{csv}");
    for axis in ["lag", "noise"] {
        assert!(out.join(format!("figures/frontier_{axis}.png")).is_file());
        assert!(out.join(axis).join("01").join("sweep.csv").is_file());
    }
    // A misspelt key in an axis: exit 2, naming the axis and the key, nothing written.
    let bad = d.join("bad.toml");
    std::fs::write(
        &bad,
        std::fs::read_to_string(&spec)
            .unwrap()
            .replace("sensors.noise_scale", "sensors.noise_scal"),
    )
    .unwrap();
    let out2 = d.join("out2");
    let o = run(&[
        "frontier",
        "--spec",
        bad.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("axes[1] (noise)") && err.contains("noise_scal"),
        "{err}"
    );
    assert!(!out2.exists());
}
