//! What a first-time user runs into: a folder in the current folder named like a built-in, an
//! `--out` that is a file, a controller or scenario named twice. Each is bad input: exit 2 with
//! a message naming what the user wrote, and nothing written.

mod common;
use common::Scratch;
use std::path::Path;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_neuroquad"))
}

/// A short circle: one second is enough to show what is written where.
const SHORT: [&str; 4] = ["--set", "duration_s=1", "--set", "settle_s=0"];

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 2, and the message names `what`.
fn refused(c: &mut Command, what: &str) -> String {
    let o = c.output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(what), "the message names `{what}`: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn a_folder_named_like_a_builtin_does_not_hide_the_builtin() {
    // `neuroquad run circle_wind --out .` leaves `./circle_wind/`: the next `run circle_wind`
    // from the same folder still means the built-in.
    let d = Scratch::new("neuroquad-new", "builtin-dir");
    let o = bin()
        .current_dir(&*d)
        .args(["run", "circle_wind", "--out", ".", "--no-figures"])
        .args(SHORT)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("circle_wind/summary.json").is_file());
    for cmd in [
        &["check", "circle_wind"][..],
        &["run", "circle_wind", "--out", "o2"],
    ] {
        let o = bin()
            .current_dir(&*d)
            .args(cmd)
            .args(["--no-figures"].iter().filter(|_| cmd[0] == "run"))
            .args(SHORT)
            .output()
            .unwrap();
        assert!(o.status.success(), "{cmd:?}: {}", stderr(&o));
    }
    // A folder that is no built-in's name is still refused as a folder.
    std::fs::create_dir(d.join("mine")).unwrap();
    let err = refused(bin().current_dir(&*d).args(["check", "mine"]), "mine");
    assert!(err.contains("directory"), "{err}");
}

#[test]
fn an_out_that_is_a_file_is_bad_input_for_run_and_reproduce() {
    let d = Scratch::new("neuroquad-new", "out-file");
    let file = d.join("results");
    std::fs::write(&file, "my notes").unwrap();
    let err = refused(
        bin()
            .args(["run", "circle_wind", "--no-figures", "--out"])
            .arg(&file)
            .args(SHORT),
        "results",
    );
    assert!(err.contains("is a file"), "{err}");
    refused(bin().args(["reproduce", "--out"]).arg(&file), "results");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "my notes");
}

fn nothing_written(out: &Path) {
    assert!(!out.exists(), "{} was written", out.display());
}

#[test]
fn a_controller_named_twice_is_refused_by_sweep_and_compare() {
    let d = Scratch::new("neuroquad-new", "twice");
    let out = d.join("o");
    let err = refused(
        bin()
            .args(["sweep", "circle_wind", "--runs", "2", "--no-figures"])
            .args(["--controller", "se3", "--controller", "se3", "--out"])
            .arg(&out)
            .args(SHORT),
        "se3",
    );
    assert!(err.contains("twice"), "{err}");
    nothing_written(&out);
    let spec = d.join("spec.toml");
    std::fs::write(
        &spec,
        "scenario = \"circle_wind\"\nruns = 2\ncontrollers = [\"indi\", \"se3\", \"indi\"]\n",
    )
    .unwrap();
    refused(
        bin()
            .args(["sweep", "--no-figures", "--spec"])
            .arg(&spec)
            .arg("--out")
            .arg(&out)
            .args(SHORT),
        "indi",
    );
    nothing_written(&out);
    let err = refused(
        bin()
            .args([
                "compare",
                "circle_wind",
                "--controller",
                "se3",
                "--controller",
                "se3",
            ])
            .arg("--out")
            .arg(&out)
            .args(SHORT),
        "se3",
    );
    assert!(err.contains("twice"), "{err}");
    nothing_written(&out);
}

#[test]
fn a_scenario_named_twice_is_refused_by_compare() {
    // Two scenarios of one name would fly into one folder, `OUT/<name>/<controller>/`.
    let d = Scratch::new("neuroquad-new", "scenario-twice");
    let out = d.join("o");
    let copy = d.join("my_circle.toml");
    let text = neuroquad_sim::scenario::BUILTINS
        .iter()
        .find(|b| b.name == "circle_wind")
        .unwrap()
        .toml;
    std::fs::write(&copy, text).unwrap();
    for second in ["circle_wind", copy.to_str().unwrap()] {
        let err = refused(
            bin()
                .args([
                    "compare",
                    "circle_wind",
                    second,
                    "--controller",
                    "se3",
                    "--out",
                ])
                .arg(&out)
                .args(SHORT),
            "circle_wind",
        );
        assert!(err.contains("twice"), "{err}");
        nothing_written(&out);
    }
}

#[test]
fn tune_refuses_a_json_file_of_another_kind_before_it_tunes() {
    let d = Scratch::new("neuroquad-new", "tune-out");
    let train = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/train/train_step.toml"
    );
    let spec = d.join("tiny.toml");
    std::fs::write(
        &spec,
        format!(
            "controller = \"se3-tuned\"\nseed = 1\nbudget = 1\ndraws = 1\ntrain = [\"{train}\"]\n\
             set = [\"duration_s=31\", \"settle_s=4\"]\n\
             [[parameters]]\nkey = \"controller.se3_tuned.att_zeta\"\nstart = 0.9\nlo = 0.4\nhi = 1.5\n"
        ),
    )
    .unwrap();
    let mine = d.join("package.json");
    std::fs::write(&mine, "{\"name\": \"my-project\"}").unwrap();
    let err = refused(
        bin()
            .args(["tune", "--spec"])
            .arg(&spec)
            .arg("--out")
            .arg(&mine),
        "package.json",
    );
    assert!(!err.contains("evaluation"), "refused after tuning: {err}");
    assert_eq!(
        std::fs::read_to_string(&mine).unwrap(),
        "{\"name\": \"my-project\"}"
    );
    // A record tune wrote is replaced again without --force.
    let rec = d.join("record.json");
    for _ in 0..2 {
        let o = bin()
            .args(["tune", "--spec"])
            .arg(&spec)
            .arg("--out")
            .arg(&rec)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
}
