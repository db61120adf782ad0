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

#[test]
fn a_number_beyond_a_float_is_refused_by_key_and_a_huge_one_is_shown_as_written() {
    let d = Scratch::new("neuroquad-new", "huge");
    // `1e300` is a float, refused by the key's range: the message shows it as written, not
    // as 301 digits.
    for args in [
        &["check", "circle_wind", "--set", "plant.cd=1e300"][..],
        &["check", "circle_wind", "--set", "duration_s=1e300"][..],
        &["check", "circle_wind", "--set", "seed=1e300"][..],
    ] {
        let key = args[3].split('=').next().unwrap();
        let err = refused(bin().args(args), key);
        assert!(
            err.contains("1e300") && !err.contains("0000000000"),
            "{err}"
        );
    }
    let out = d.join("sweep");
    let err = refused(
        bin()
            .args(["sweep", "circle_wind", "--runs", "2"])
            .args(["--vary", "plant.cd=1e300,0.1", "--out"])
            .arg(&out),
        "plant.cd",
    );
    assert!(
        err.contains("1e300") && !err.contains("0000000000"),
        "{err}"
    );
    nothing_written(&out);
    // `1e400` is no float: refused as an out-of-range number naming the key, in a `--set` and
    // in a file (with its line), never read as the string "1e400".
    for value in ["1e400", "-1e400", "1_0e400"] {
        let err = refused(
            bin().args([
                "check",
                "circle_wind",
                "--set",
                &format!("plant.cd={value}"),
            ]),
            "plant.cd",
        );
        assert!(err.contains("finite"), "{err}");
        assert!(!err.contains("string"), "{err}");
    }
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/circle_wind.toml"),
    )
    .unwrap();
    let huge = text.replacen("\ncd = ", "\ncd = 1e400 # was ", 1);
    assert_ne!(huge, text, "circle_wind.toml sets plant.cd");
    let file = d.join("huge.toml");
    std::fs::write(&file, huge).unwrap();
    let err = refused(bin().arg("check").arg(&file), "plant.cd");
    assert!(
        err.contains("`1e400`") && err.contains("out of range") && err.contains("line "),
        "{err}"
    );
}

#[test]
fn a_frontier_value_listed_twice_is_refused_naming_the_axis_and_the_value() {
    let d = Scratch::new("neuroquad-new", "frontier-twice");
    let spec = d.join("frontier.toml");
    std::fs::write(
        &spec,
        "scenario = \"circle_wind\"\nseeds = 1\ncontrollers = [\"se3\"]\n\
         set = [\"duration_s=1\", \"settle_s=0\"]\n\
         [[axes]]\nname = \"wind\"\nkeys = [\"wind.mean_speed_m_s\"]\n\
         values = [0.0, 1.0, 1.0]\n",
    )
    .unwrap();
    let out = d.join("out");
    let err = refused(
        bin()
            .arg("frontier")
            .arg("--spec")
            .arg(&spec)
            .arg("--out")
            .arg(&out),
        "axes[0].values (wind)",
    );
    assert!(err.contains("1.0 twice"), "{err}");
    nothing_written(&out);
}

/// A named pipe at `at`, and a writer that feeds it a scenario's first line if a reader opens
/// it: a command that reads it waits for no one, so a hang shows as a wrong message instead.
#[cfg(unix)]
fn fed_fifo(at: &Path) {
    let made = Command::new("mkfifo").arg(at).status().unwrap();
    assert!(made.success());
    let path = at.to_path_buf();
    std::thread::spawn(move || {
        use std::io::Write;
        if let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(&path) {
            let _ = f.write_all(b"name = \"piped\"\n");
        }
    });
}

#[cfg(unix)]
#[test]
fn a_pipe_given_as_an_input_file_is_refused_not_waited_on() {
    let d = Scratch::new("neuroquad-new", "fifo");
    let out = d.join("out");
    for (i, args) in [
        &["check"][..],
        &["run", "--no-figures", "--out"][..],
        &["sweep", "--runs", "1", "--out"][..],
        &["sweep", "circle_wind", "--runs", "1", "--out"][..],
        &["frontier", "--out"][..],
    ]
    .iter()
    .enumerate()
    {
        let pipe = d.join(format!("pipe{i}.toml"));
        fed_fifo(&pipe);
        let mut c = bin();
        c.args(*args);
        if args.len() > 1 {
            c.arg(&out);
        }
        match args[0] {
            "sweep" | "frontier" => c.arg("--spec").arg(&pipe),
            _ => c.arg(&pipe),
        };
        let err = refused(&mut c, &format!("pipe{i}.toml"));
        assert!(err.contains("not a regular file"), "{args:?}: {err}");
        nothing_written(&out);
    }
}

#[test]
fn the_guides_run_and_check_lines_on_built_ins_validate() {
    // A reader copies these lines first: each `neuroquad run|check <built-in> ...` line of the
    // getting-started page and the scenarios guide must be valid input (checked, not flown).
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/src");
    let builtins = String::from_utf8(bin().arg("scenarios").output().unwrap().stdout).unwrap();
    let builtins: Vec<&str> = builtins
        .lines()
        .filter_map(|l| l.split('\t').next())
        .collect();
    let mut checked = 0;
    for page in ["getting-started.md", "guides/scenarios.md"] {
        let text = std::fs::read_to_string(root.join(page)).unwrap();
        for line in text.lines() {
            let line = line.split(" #").next().unwrap().trim();
            let Some(rest) = line
                .strip_prefix("neuroquad run ")
                .or_else(|| line.strip_prefix("neuroquad check "))
            else {
                continue;
            };
            let args: Vec<String> = rest
                .split_whitespace()
                .map(|a| a.trim_matches('\'').to_string())
                .collect();
            if !builtins.contains(&args[0].as_str()) {
                continue;
            }
            let o = bin().arg("check").args(&args).output().unwrap();
            assert!(
                o.status.success(),
                "{page}: `{line}`: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            checked += 1;
        }
    }
    assert!(checked >= 4, "{checked} lines checked");
}
