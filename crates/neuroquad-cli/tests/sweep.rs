//! `neuroquad sweep` and `neuroquad merge` end to end: replay, sharding, thread independence,
//! failed runs and bad input. Every sweep here flies a 12 s `circle_wind` (turbulence,
//! flapping, drag) so the suite stays fast.

mod common;
use common::Scratch;
use std::path::Path;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_neuroquad"))
}

/// A fresh, empty folder for one test.
fn scratch(name: &str) -> Scratch {
    Scratch::new("neuroquad-sweep", name)
}

/// The short scenario: the built-in circle, cut to 12 s, on a 3 s lap of 0.5 m: two laps
/// scored after the settle time (`lap_rmse_m[0]`, `lap_rmse_m[1]`).
const SHORT: [&str; 9] = [
    "circle_wind",
    "--set",
    "duration_s=12",
    "--set",
    "settle_s=5",
    "--set",
    "trajectory.path.period_s=3",
    "--set",
    "trajectory.path.radius_m=0.5",
];

/// `neuroquad sweep` on the short circle with `extra` flags, into `out`.
fn sweep(out: &Path, extra: &[&str], threads: Option<usize>) -> Output {
    let mut c = bin();
    c.arg("sweep").args(SHORT).args(extra);
    c.arg("--out").arg(out);
    if let Some(n) = threads {
        c.env("RAYON_NUM_THREADS", n.to_string());
    }
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "sweep failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// A sweep with two varied keys (one uniform, one listed) and two controllers.
const VARIED: [&str; 10] = [
    "--runs",
    "5",
    "--vary",
    "plant.cd=0.01..0.1",
    "--vary",
    "wind.turbulence.w20_kt=15,22.5,30",
    "--controller",
    "neural-smc",
    "--controller",
    "se3",
];

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The rows of a CSV file as maps from column to text.
fn rows(p: &Path) -> Vec<Vec<(String, String)>> {
    let mut r = csv::Reader::from_path(p).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            h.iter()
                .cloned()
                .zip(rec.iter().map(str::to_string))
                .collect()
        })
        .collect()
}

fn get<'a>(row: &'a [(String, String)], col: &str) -> &'a str {
    &row.iter().find(|(k, _)| k == col).unwrap().1
}

/// The value at a flattened column name (`ident_rmse.position_m`, `pos_rmse_axis_m[1]`) of a
/// JSON document.
fn at<'a>(v: &'a serde_json::Value, path: &str) -> &'a serde_json::Value {
    let mut cur = v;
    for part in path.split('.') {
        let mut it = part.split('[');
        cur = &cur[it.next().unwrap()];
        for idx in it {
            cur = &cur[idx.trim_end_matches(']').parse::<usize>().unwrap()];
        }
    }
    cur
}

#[test]
fn a_sweep_row_replayed_alone_reproduces_its_metrics_exactly() {
    let d = scratch("replay");
    let out = d.join("sweep");
    sweep(&out, &VARIED, None);
    let all = rows(&out.join("sweep.csv"));
    assert_eq!(all.len(), 10);
    let json: serde_json::Value = serde_json::from_slice(&read(&out.join("sweep.json"))).unwrap();
    let metrics: Vec<String> = json["definition"]["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_str().unwrap().to_string())
        .collect();
    // Replay two rows, one per controller, from different runs.
    for row in [&all[3], &all[6]] {
        let replay = d.join(format!("replay-{}", get(row, "index")));
        let o = bin()
            .arg("run")
            .args(SHORT)
            .args(["--seed", get(row, "seed")])
            .args(["--controller", get(row, "controller")])
            .args(["--set", &format!("plant.cd={}", get(row, "plant.cd"))])
            .args([
                "--set",
                &format!(
                    "wind.turbulence.w20_kt={}",
                    get(row, "wind.turbulence.w20_kt")
                ),
            ])
            .args(["--no-figures", "--out"])
            .arg(&replay)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s: serde_json::Value =
            serde_json::from_slice(&read(&replay.join("circle_wind/summary.json"))).unwrap();
        assert_eq!(
            s["completed"].as_bool().unwrap(),
            get(row, "completed") == "true"
        );
        assert_eq!(s["seed"].as_u64().unwrap().to_string(), get(row, "seed"));
        for m in &metrics {
            let cell = get(row, m);
            let j = at(&s, m);
            if cell.is_empty() {
                assert!(j.is_null(), "{m}: empty cell, summary has {j}");
            } else {
                let a: f64 = cell.parse().unwrap();
                let b = j.as_f64().unwrap_or_else(|| panic!("{m}: {j}"));
                assert_eq!(a.to_bits(), b.to_bits(), "{m}: sweep {a} vs replay {b}");
            }
        }
    }
}

#[test]
fn merged_shards_equal_the_whole_sweep() {
    let d = scratch("shards");
    let whole = d.join("whole");
    sweep(&whole, &VARIED, None);
    let mut shard_dirs = Vec::new();
    for i in 0..3 {
        let s = d.join(format!("shard{i}"));
        sweep(
            &s,
            &[&VARIED[..], &["--shard", &format!("{i}/3")]].concat(),
            None,
        );
        assert!(s.join("shard.json").is_file());
        shard_dirs.push(s);
    }
    // Shard 1 of 3 over 5 runs flies runs 1 and 4.
    let idx: Vec<String> = rows(&shard_dirs[1].join("sweep.csv"))
        .iter()
        .map(|r| get(r, "index").to_string())
        .collect();
    assert_eq!(idx, ["1", "1", "4", "4"]);
    // A sweep that scores laps: its lap columns are part of the table the merge checks.
    let head = String::from_utf8(read(&whole.join("sweep.csv"))).unwrap();
    let head = head.lines().next().unwrap();
    assert!(
        head.contains("lap_rmse_m[0]")
            && head.contains("lap_rmse_m[1]")
            && !head.contains("lap_rmse_m[2]"),
        "{head}"
    );
    let merged = d.join("merged");
    // Given out of order on purpose: the merge sorts by run index.
    let o = bin()
        .arg("merge")
        .args([&shard_dirs[2], &shard_dirs[0], &shard_dirs[1]])
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "sweep.csv",
        "sweep.json",
        "figures/dist_pos_rmse_m.png",
        "figures/pos_rmse_m_vs_plant.cd.png",
    ] {
        assert!(
            read(&whole.join(f)) == read(&merged.join(f)),
            "{f} differs between the merged shards and the whole sweep"
        );
    }
}

fn merge_err(dirs: &[&Path], out: &Path) -> String {
    let o = bin()
        .arg("merge")
        .args(dirs)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists(), "a refused merge must write nothing");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn merge_refuses_missing_overlapping_and_foreign_shards() {
    let d = scratch("badmerge");
    let base = ["--runs", "2", "--no-figures"];
    let s0 = d.join("s0");
    let s1 = d.join("s1");
    let other = d.join("other");
    sweep(&s0, &[&base[..], &["--shard", "0/2"]].concat(), None);
    sweep(&s1, &[&base[..], &["--shard", "1/2"]].concat(), None);
    sweep(
        &other,
        &[&base[..], &["--shard", "1/2", "--seed", "99"]].concat(),
        None,
    );
    let out = d.join("out");
    let e = merge_err(&[&s0], &out);
    assert!(e.contains("missing shard(s) 1/2"), "{e}");
    let e = merge_err(&[&s0, &s0, &s1], &out);
    assert!(e.contains("overlapping"), "{e}");
    let e = merge_err(&[&s0, &other], &out);
    assert!(e.contains("different sweeps") && e.contains("seed"), "{e}");
    let e = merge_err(&[&d], &out);
    assert!(e.contains("shard.json"), "{e}");
}

#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let d = scratch("threads");
    let one = d.join("one");
    let two = d.join("two");
    let args = [&VARIED[..], &["--no-figures"]].concat();
    sweep(&one, &args, Some(1));
    sweep(&two, &args, Some(2));
    let t1: serde_json::Value = serde_json::from_slice(&read(&one.join("timing.json"))).unwrap();
    let t2: serde_json::Value = serde_json::from_slice(&read(&two.join("timing.json"))).unwrap();
    assert_eq!(
        (t1["threads"].as_u64(), t2["threads"].as_u64()),
        (Some(1), Some(2))
    );
    for f in ["sweep.csv", "sweep.json"] {
        assert!(
            read(&one.join(f)) == read(&two.join(f)),
            "{f} depends on the thread count"
        );
    }
}

#[test]
fn a_diverging_run_is_a_row_with_its_error_not_a_crash() {
    // The true inertia is 0.2-0.3 % of the nominal one: the attitude loop is hundreds of
    // times too stiff, the vehicle tumbles: the plant's check (pitch at the Euler singularity)
    // or the scenario's [limits] stop the run.
    let d = scratch("diverge");
    let out = d.join("out");
    let o = sweep(
        &out,
        &[
            "--runs",
            "3",
            "--vary",
            "plant.inertia_scale=0.002..0.003",
            "--controller",
            "se3",
            "--no-figures",
        ],
        None,
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("se3"));
    let all = rows(&out.join("sweep.csv"));
    assert_eq!(all.len(), 3);
    for r in &all {
        assert_eq!(get(r, "completed"), "false");
        let err = get(r, "error");
        assert!(
            err.contains("lost") || err.contains("pitch") || err.contains("refused"),
            "{err}"
        );
        let steps: f64 = get(r, "steps").parse().unwrap();
        assert!(steps < 600.0);
    }
    let json: serde_json::Value = serde_json::from_slice(&read(&out.join("sweep.json"))).unwrap();
    let res = &json["results"][0];
    assert_eq!(res["failures"], 3);
    assert_eq!(res["failure_rate"], 1.0);
    // Failed runs are kept out of the statistics.
    assert_eq!(res["metrics"]["pos_rmse_m"]["n"], 0);
    assert!(res["metrics"]["pos_rmse_m"]["median"].is_null());
}

fn bad_vary(name: &str, vary: &str, needles: &[&str]) {
    let d = scratch(name);
    let out = d.join("out");
    let o = bin()
        .arg("sweep")
        .args(SHORT)
        .args(["--runs", "2", "--vary", vary, "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr should contain `{n}`: {err}");
    }
    assert!(!out.exists(), "bad input must write nothing");
}

#[test]
fn vary_on_an_unknown_key_exits_2_naming_it() {
    bad_vary("unknown", "plant.cdd=0.01..0.1", &["plant.cdd"]);
    bad_vary("unknown-table", "plnt.cd=0.01..0.1", &["plnt"]);
    bad_vary(
        "no-event",
        "events[3].mass_scale=1.0..1.2",
        &["events[3].mass_scale"],
    );
    bad_vary("not-a-table", "plant.cd.x=1..2", &["plant.cd.x"]);
}

#[test]
fn vary_with_an_inverted_or_invalid_range_exits_2_naming_the_key() {
    bad_vary("inverted", "plant.cd=0.1..0.01", &["plant.cd", "inverted"]);
    bad_vary("negative", "plant.cd=-1..0.1", &["plant.cd"]);
    bad_vary("nan", "plant.cd=0..x", &["plant.cd", "not a finite number"]);
}

/// `neuroquad sweep --shard auto` as Slurm runs it: `vars` are the array-job variables.
fn slurm_task(out: &Path, vars: &[(&str, &str)]) -> Output {
    let mut c = bin();
    c.arg("sweep")
        .args(SHORT)
        .args(["--runs", "4", "--controller", "se3", "--no-figures"])
        .args(["--shard", "auto", "--resume", "--out"])
        .arg(out);
    for (k, v) in vars {
        c.env(k, v);
    }
    c.output().unwrap()
}

#[test]
fn a_task_resubmitted_on_its_own_stays_the_shard_it_was() {
    let d = scratch("resubmit");
    let out = d.join("shard-1");
    // Task 1 of `sbatch --array=0-3`.
    let first = [
        ("SLURM_ARRAY_TASK_ID", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
        ("SLURM_ARRAY_TASK_MIN", "0"),
        ("SLURM_ARRAY_TASK_MAX", "3"),
    ];
    let o = slurm_task(&out, &first);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = read(&out.join("sweep.csv"));
    // `sbatch --array=1`: the only task of a new array, which the variables call shard 0/1.
    let alone = [
        ("SLURM_ARRAY_TASK_ID", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "1"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_MAX", "1"),
    ];
    let o = slurm_task(&out, &alone);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("shard 1/4 recorded"), "{err}");
    let shard: serde_json::Value = serde_json::from_slice(&read(&out.join("shard.json"))).unwrap();
    assert_eq!(
        (shard["shard"].as_u64(), shard["shards"].as_u64()),
        (Some(1), Some(4))
    );
    assert_eq!(
        read(&out.join("sweep.csv")),
        csv,
        "the finished shard is the same shard"
    );
    // Nothing recorded: refused with what to give, never advice to delete anything.
    let fresh = d.join("shard-2");
    let o = slurm_task(&fresh, &alone);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--shard I/N") && err.contains("NEUROQUAD_SHARD_COUNT"),
        "{err}"
    );
    assert!(!err.contains("delete"), "{err}");
    assert!(!fresh.exists());
    // The original array's size given: the task id is the shard index.
    let counted = [alone.as_slice(), &[("NEUROQUAD_SHARD_COUNT", "4")]].concat();
    let o = slurm_task(&fresh, &counted);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let shard: serde_json::Value =
        serde_json::from_slice(&read(&fresh.join("shard.json"))).unwrap();
    assert_eq!(
        (shard["shard"].as_u64(), shard["shards"].as_u64()),
        (Some(1), Some(4))
    );
}
