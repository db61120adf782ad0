//! Nothing of the user's is replaced or deleted: every command that writes refuses (exit 2,
//! naming the path and what to give instead) a folder neuroquad did not write, an existing
//! file, a symbolic link, an input of the same command, the current folder or one above it,
//! and the home folder; a folder neuroquad wrote is written again without `--force`.

mod common;
use common::Scratch;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_neuroquad"))
}

fn scratch(name: &str) -> Scratch {
    Scratch::new("neuroquad-own", name)
}

/// A short circle: one second is enough to show what is written where.
const SHORT: [&str; 4] = ["--set", "duration_s=1", "--set", "settle_s=0"];

/// A folder of the user's: a file and a source tree.
fn users_folder(at: &Path) -> PathBuf {
    std::fs::create_dir_all(at.join("src")).unwrap();
    std::fs::write(at.join("precious.txt"), "my thesis").unwrap();
    std::fs::write(at.join("src/main.rs"), "fn main() {}").unwrap();
    at.to_path_buf()
}

fn intact(at: &Path) {
    assert_eq!(
        std::fs::read_to_string(at.join("precious.txt")).unwrap(),
        "my thesis"
    );
    assert_eq!(
        std::fs::read_to_string(at.join("src/main.rs")).unwrap(),
        "fn main() {}"
    );
}

/// The output of `c`, which must exit 2 with a message naming `path`.
fn refused(c: &mut Command, path: &Path) -> String {
    let o = c.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    let name = path
        .file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    assert!(
        err.contains(&name),
        "the message names {}: {err}",
        path.display()
    );
    err
}

fn ok(c: &mut Command) -> Output {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

fn sweep_into(out: &Path) -> Command {
    let mut c = bin();
    c.args(["sweep", "circle_wind", "--runs", "2", "--no-figures"])
        .args(SHORT)
        .args(["--controller", "se3", "--out"])
        .arg(out);
    c
}

/// Two shards of a 2-run sweep.
fn shards(d: &Path) -> [PathBuf; 2] {
    [0, 1].map(|i| {
        let s = d.join(format!("s{i}"));
        ok(sweep_into(&s).args(["--shard", &format!("{i}/2")]));
        s
    })
}

fn frontier_spec(d: &Path) -> PathBuf {
    let p = d.join("frontier.toml");
    std::fs::write(
        &p,
        "scenario = \"circle_wind\"\nseeds = 1\ncontrollers = [\"se3\"]\n\
         set = [\"duration_s=1\", \"settle_s=0\"]\n\
         [[axes]]\nname = \"wind\"\nkeys = [\"wind.mean_speed_m_s\"]\nvalues = [0.0]\n",
    )
    .unwrap();
    p
}

#[test]
fn a_folder_of_the_users_survives_every_command() {
    let d = scratch("every");
    let victim = users_folder(&d.join("victim"));
    let why = refused(&mut sweep_into(&victim), &victim);
    assert!(why.contains("precious.txt") || why.contains("src"), "{why}");
    assert!(
        why.contains("new or empty folder") && why.contains("--force"),
        "{why}"
    );
    intact(&victim);
    // `run` and `reproduce` write OUT/<scenario>/: the user's folder of that name.
    let named = users_folder(&d.join("circle_wind"));
    refused(
        bin()
            .args(["run", "circle_wind", "--no-figures"])
            .args(SHORT)
            .arg("--out")
            .arg(&*d),
        &named,
    );
    intact(&named);
    let rossler = users_folder(&d.join("rossler"));
    refused(bin().arg("reproduce").arg("--out").arg(&*d), &rossler);
    intact(&rossler);
    refused(
        bin()
            .args([
                "compare",
                "circle_wind",
                "--controller",
                "se3",
                "--summaries-only",
            ])
            .args(SHORT)
            .arg("--out")
            .arg(&victim),
        &victim,
    );
    intact(&victim);
    let [s0, s1] = shards(&d);
    refused(
        bin()
            .arg("merge")
            .args([&s0, &s1])
            .arg("--out")
            .arg(&victim),
        &victim,
    );
    intact(&victim);
    refused(
        bin()
            .arg("frontier")
            .arg("--spec")
            .arg(frontier_spec(&d))
            .arg("--out")
            .arg(&victim),
        &victim,
    );
    intact(&victim);
    // A single file is replaced only when it is a record of the same kind.
    let precious = victim.join("precious.txt");
    refused(
        bin()
            .args([
                "bench",
                "--scenario",
                "circle_wind",
                "--controller",
                "se3",
                "--repeat",
                "1",
            ])
            .arg("--out")
            .arg(&precious),
        &precious,
    );
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tunes/se3_tuned.toml");
    refused(
        bin()
            .arg("tune")
            .arg("--spec")
            .arg(&spec)
            .arg("--out")
            .arg(&precious),
        &precious,
    );
    intact(&victim);
    // Nothing was left beside it either (no staging folder, no journal).
    let mut left: Vec<String> = std::fs::read_dir(&*d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    left.sort();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_file_a_link_an_input_and_the_folders_above_are_refused_even_with_force() {
    let d = scratch("refused");
    // An existing regular file as --out: neither moved nor replaced.
    let file = d.join("notes");
    std::fs::write(&file, "keep").unwrap();
    let why = refused(sweep_into(&file).arg("--force"), &file);
    assert!(why.contains("is a file"), "{why}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
    // A symbolic link, even to a folder neuroquad wrote: the link stays a link.
    let real = d.join("real");
    ok(&mut sweep_into(&real));
    let link = d.join("link");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let why = refused(sweep_into(&link).arg("--force"), &link);
    assert!(why.contains("symbolic link"), "{why}");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    // An input of the same command.
    let [s0, s1] = shards(&d);
    let before = std::fs::read(s1.join("sweep.csv")).unwrap();
    let why = refused(
        bin()
            .arg("merge")
            .args([&s0, &s1])
            .arg("--out")
            .arg(&s1)
            .arg("--force"),
        &s1,
    );
    assert!(why.contains("input"), "{why}");
    assert_eq!(std::fs::read(s1.join("sweep.csv")).unwrap(), before);
    // A scenario or spec file inside the folder a command would replace.
    let owned = d.join("owned");
    ok(&mut sweep_into(&owned));
    let scenario = owned.join("mine.toml");
    std::fs::write(
        &scenario,
        std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/circle_wind.toml"),
        )
        .unwrap(),
    )
    .unwrap();
    let mut c = bin();
    c.arg("sweep")
        .arg(&scenario)
        .args(["--runs", "1", "--no-figures"])
        .args(SHORT);
    let why = refused(c.arg("--out").arg(&owned), &owned);
    assert!(why.contains("input"), "{why}");
    // The same for a comparison's own folder.
    let cmp = d.join("cmp");
    ok(&mut compare_into(&cmp));
    let scenario = cmp.join("mine.toml");
    std::fs::copy(owned.join("mine.toml"), &scenario).unwrap();
    let why = refused(
        bin()
            .arg("compare")
            .arg(&scenario)
            .args(["--controller", "se3", "--summaries-only"])
            .args(SHORT)
            .arg("--out")
            .arg(&cmp),
        &cmp,
    );
    assert!(why.contains("input"), "{why}");
    assert!(scenario.is_file());
    // The current folder and the folders above it, `/`, home: never, whatever the flags.
    let here = users_folder(&d.join("work/project"));
    for out in [".", "..", "../..", "/"] {
        for cmd in [
            sweep_into(Path::new(out)).arg("--force"),
            bin()
                .args([
                    "compare",
                    "circle_wind",
                    "--controller",
                    "se3",
                    "--summaries-only",
                ])
                .args(SHORT)
                .args(["--out", out]),
            bin().arg("merge").args([&s0, &s1]).args(["--out", out]),
        ] {
            let o = cmd.current_dir(&here).output().unwrap();
            assert_eq!(
                o.status.code(),
                Some(2),
                "--out {out}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
    let above = d.join("work");
    refused(sweep_into(&above).arg("--force").current_dir(&here), &above);
    intact(&here);
    let home = d.join("home");
    std::fs::create_dir_all(&home).unwrap();
    let why = refused(sweep_into(&home).arg("--force").env("HOME", &home), &home);
    assert!(why.contains("home"), "{why}");
}

fn compare_into(out: &Path) -> Command {
    let mut c = bin();
    c.args([
        "compare",
        "circle_wind",
        "--controller",
        "se3",
        "--summaries-only",
    ])
    .args(SHORT)
    .arg("--out")
    .arg(out);
    c
}

#[test]
fn a_folder_of_another_command_is_refused_even_with_force() {
    let d = scratch("kind");
    let sweep = d.join("sweep");
    ok(&mut sweep_into(&sweep));
    let rows = std::fs::read(sweep.join("sweep.csv")).unwrap();
    // `compare --out` a sweep's folder would delete the sweep: refused, naming the flag and
    // what the folder is, with or without --force.
    for force in [false, true] {
        let mut c = compare_into(&sweep);
        if force {
            c.arg("--force");
        }
        let why = refused(&mut c, &sweep);
        assert!(
            why.contains("--out") && why.contains("a sweep's folder"),
            "{why}"
        );
        assert_eq!(std::fs::read(sweep.join("sweep.csv")).unwrap(), rows);
        assert!(!sweep.join("comparison.md").exists());
    }
    // A comparison's folder is written again by compare, and refused by the other writers.
    let cmp = d.join("cmp");
    ok(&mut compare_into(&cmp));
    ok(&mut compare_into(&cmp));
    let why = refused(&mut sweep_into(&cmp), &cmp);
    assert!(why.contains("a comparison's folder"), "{why}");
    // `run --out D` writes D/<scenario>/: a sweep's folder of that name is not a run's.
    let runs = d.join("runs");
    ok(&mut sweep_into(&runs.join("circle_wind")));
    let why = refused(
        bin()
            .args(["run", "circle_wind", "--no-figures"])
            .args(SHORT)
            .arg("--out")
            .arg(&runs),
        &runs.join("circle_wind"),
    );
    assert!(
        why.contains("--out") && why.contains("a sweep's folder"),
        "{why}"
    );
    assert!(runs.join("circle_wind/sweep.csv").is_file());
    // A marker that names no kind (an earlier version wrote it): only
    // with --force, after which the marker names the kind.
    std::fs::write(
        sweep.join(".neuroquad"),
        "This folder was written by neuroquad.\n",
    )
    .unwrap();
    let why = refused(&mut compare_into(&sweep), &sweep);
    assert!(why.contains("--force"), "{why}");
    assert!(sweep.join("sweep.csv").is_file());
    ok(compare_into(&sweep).arg("--force"));
    let marker = std::fs::read_to_string(sweep.join(".neuroquad")).unwrap();
    assert!(marker.contains("kind = compare"), "{marker}");
}

#[test]
fn a_folder_neuroquad_wrote_is_written_again_and_one_without_its_marker_needs_force() {
    let d = scratch("again");
    let out = d.join("sweep");
    // The documented commands run twice: no flag needed.
    ok(&mut sweep_into(&out));
    assert!(out.join(".neuroquad").is_file());
    let first = std::fs::read(out.join("sweep.csv")).unwrap();
    ok(&mut sweep_into(&out));
    assert_eq!(std::fs::read(out.join("sweep.csv")).unwrap(), first);
    let spec = frontier_spec(&d);
    let f = d.join("frontier");
    for _ in 0..2 {
        ok(bin()
            .arg("frontier")
            .arg("--spec")
            .arg(&spec)
            .arg("--out")
            .arg(&f)
            .arg("--no-figures"));
    }
    // An empty folder is new enough.
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    ok(&mut sweep_into(&empty));
    // A folder without the marker (an earlier version wrote it): refused, then --force.
    std::fs::remove_file(out.join(".neuroquad")).unwrap();
    let why = refused(&mut sweep_into(&out), &out);
    assert!(why.contains("--force"), "{why}");
    assert_eq!(std::fs::read(out.join("sweep.csv")).unwrap(), first);
    ok(sweep_into(&out).arg("--force"));
    assert!(out.join(".neuroquad").is_file());
    // A record neuroquad wrote is replaced; --force replaces another file.
    let rec = d.join("bench.json");
    let bench = |force: bool| {
        let mut c = bin();
        c.args([
            "bench",
            "--scenario",
            "circle_wind",
            "--controller",
            "se3",
            "--repeat",
            "1",
        ])
        .args(["--out"])
        .arg(&rec);
        if force {
            c.arg("--force");
        }
        c
    };
    std::fs::write(&rec, "not json").unwrap();
    refused(&mut bench(false), &rec);
    ok(&mut bench(true));
    ok(&mut bench(false));
}

#[test]
fn the_bench_page_replaces_only_its_own_page_and_carries_the_parts_and_the_ratio() {
    let d = scratch("bench-page");
    let page = d.join("speed.md");
    let bench = |force: bool| {
        let mut c = bin();
        c.args([
            "bench",
            "--scenario",
            "circle_wind",
            "--scenario",
            "circle_wind_real",
            "--controller",
            "se3",
            "--repeat",
            "1",
            "--page",
        ])
        .arg(&page);
        if force {
            c.arg("--force");
        }
        c
    };
    // A page a person wrote: refused and kept, then taken with --force.
    std::fs::write(&page, "# my notes\n").unwrap();
    let why = refused(&mut bench(false), &page);
    assert!(why.contains("--force"), "{why}");
    assert_eq!(std::fs::read_to_string(&page).unwrap(), "# my notes\n");
    ok(&mut bench(true));
    // Its own page is replaced without --force.
    ok(&mut bench(false));
    let text = std::fs::read_to_string(&page).unwrap();
    assert!(
        text.starts_with("<!-- Generated by `neuroquad bench --page`"),
        "{text}"
    );
    assert!(
        text.contains("UTC") && text.contains("logical CPUs"),
        "{text}"
    );
    assert!(
        text.contains("| `circle_wind_real` / `circle_wind` | `se3` |"),
        "{text}"
    );
    for kind in ["truth", "ekf", "ekf-horizon"] {
        assert!(
            text.contains(&format!("| `circle_wind_real` | `se3` | `{kind}` |")),
            "{kind}: {text}"
        );
    }
    // The page says the command that measured its rows, not the defaults' command.
    let regenerate = format!(
        "Regenerate on your machine with `target/release/neuroquad bench --scenario circle_wind \
         --scenario circle_wind_real --controller se3 --repeat 1 --page {}`",
        page.display()
    );
    assert!(text.contains(&regenerate), "{regenerate}\n{text}");
}

#[test]
fn names_that_would_be_paths_or_flags_are_refused_by_name() {
    let d = scratch("names");
    for name in ["-dash", "../up", "a/b", ".", "..", ""] {
        let p = d.join("s.toml");
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/circle_wind.toml"),
        )
        .unwrap()
        .replace("name = \"circle_wind\"", &format!("name = {name:?}"));
        std::fs::write(&p, text).unwrap();
        let o = bin().arg("check").arg(&p).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name:?}: {err}");
        assert!(err.contains("name"), "{name:?}: {err}");
    }
    // A frontier axis is checked by the same function.
    let spec = d.join("f.toml");
    std::fs::write(
        &spec,
        "scenario = \"circle_wind\"\nseeds = 1\n[[axes]]\nname = \"-x\"\nkeys = [\"plant.cd\"]\nvalues = [0.1]\n",
    )
    .unwrap();
    let o = bin()
        .arg("frontier")
        .arg("--spec")
        .arg(&spec)
        .arg("--out")
        .arg(d.join("f"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("axes[0].name") && err.contains("'-'"), "{err}");
}

#[test]
fn a_join_too_short_to_be_finite_is_blamed_on_join_s() {
    let o = bin()
        .args(["check", "circle_wind", "--set", "trajectory.join_s=1e-300"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("trajectory.join_s"), "{err}");
    assert!(!err.contains("trajectory.path"), "{err}");
}
