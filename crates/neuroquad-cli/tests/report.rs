//! `neuroquad report`: experiments declared as files become Markdown pages (and README blocks)
//! that a fresh run reproduces byte for byte, and `--check` fails when a committed page says
//! something the code does not fly: one number changed in a page is exit 1 naming the page.

mod common;

use common::Scratch;
use std::path::Path;
use std::process::Command;

const SPEC: &str = r#"title = "Small"
description = "se3 and se3-tuned on a shortened circle_wind."
quick = true
scenarios = ["circle_wind"]
controllers = ["se3", "se3-tuned"]
set = ["duration_s=14"]
metric = "pos_rmse_m"
scale = 1000.0
decimals = 4
"#;

fn report(dir: &Path, extra: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_neuroquad"))
        .arg("report")
        .arg("--experiments")
        .arg(dir.join("experiments"))
        .arg("--out")
        .arg(dir.join("pages"))
        .arg("--readme")
        .arg(dir.join("README.md"))
        .args(extra)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn setup(name: &str) -> Scratch {
    let d = Scratch::new("nq-report", name);
    std::fs::create_dir_all(d.join("experiments")).unwrap();
    std::fs::create_dir_all(d.join("pages")).unwrap();
    std::fs::write(d.join("experiments/small.toml"), SPEC).unwrap();
    std::fs::write(
        d.join("README.md"),
        "# x\n\n<!-- report:small -->\nold\n<!-- /report:small -->\n\nend\n",
    )
    .unwrap();
    d
}

#[test]
fn a_page_regenerates_byte_for_byte_and_a_changed_number_fails_the_check() {
    let d = setup("check");
    let (code, _, err) = report(&d, &["--quick", "--commit", "aaaa"]);
    assert_eq!(code, Some(0), "{err}");
    let page = std::fs::read_to_string(d.join("pages/small.md")).unwrap();
    assert!(
        page.contains("| `se3` |") && page.contains("at commit `aaaa`"),
        "{page}"
    );
    let readme = std::fs::read_to_string(d.join("README.md")).unwrap();
    assert!(
        readme.contains("| `se3-tuned` |") && !readme.contains("old"),
        "{readme}"
    );

    // Regenerated at another commit: the same page, so the check passes.
    let (code, out, err) = report(&d, &["--quick", "--check", "--commit", "bbbb"]);
    assert_eq!(code, Some(0), "{out}{err}");

    // One digit of one number changed in the committed page: the check names the page.
    let cell = page
        .lines()
        .find(|l| l.starts_with("| `se3` |"))
        .unwrap()
        .to_string();
    let number = &cell["| `se3` |".len()..];
    let digit = number.chars().find(char::is_ascii_digit).unwrap();
    let other = if digit == '7' { "8" } else { "7" };
    let edited = format!("| `se3` |{}", number.replacen(digit, other, 1));
    assert_ne!(edited, cell);
    std::fs::write(d.join("pages/small.md"), page.replace(&cell, &edited)).unwrap();
    let (code, _, err) = report(&d, &["--quick", "--check", "--commit", "bbbb"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("small.md"), "{err}");
    // --check wrote nothing.
    assert!(std::fs::read_to_string(d.join("pages/small.md"))
        .unwrap()
        .contains(&edited));
}

#[test]
fn a_bad_experiment_is_refused_naming_its_key() {
    let d = setup("bad");
    std::fs::write(
        d.join("experiments/small.toml"),
        SPEC.replace("pos_rmse_m", "pos_rmse"),
    )
    .unwrap();
    let (code, _, err) = report(&d, &["--quick"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("metric") && err.contains("pos_rmse"), "{err}");
    assert!(!d.join("pages/small.md").exists());
}

#[test]
fn a_rows_table_flies_each_row_with_its_own_overrides() {
    let d = setup("rows");
    std::fs::write(
        d.join("experiments/small.toml"),
        r#"title = "Rows"
layout = "rows"
scenarios = ["circle_wind"]
controllers = ["se3"]
set = ["duration_s=14"]
metrics = [{ column = "pos_rmse_m", scale = 1000.0, decimals = 6 }]
rows = [
  { label = "light drag", set = ["plant.cd=0.01"] },
  { label = "heavy drag", set = ["plant.cd=0.1"] },
  { label = "light drag again", set = ["plant.cd=0.01"] },
]
"#,
    )
    .unwrap();
    let (code, _, err) = report(&d, &["--commit", "c"]);
    assert_eq!(code, Some(0), "{err}");
    let page = std::fs::read_to_string(d.join("pages/small.md")).unwrap();
    let value = |label: &str| {
        page.lines()
            .find(|l| l.starts_with(&format!("| {label} |")))
            .unwrap_or_else(|| panic!("no row {label}: {page}"))
            .split('|')
            .nth(2)
            .unwrap()
            .trim()
            .to_string()
    };
    // More drag in the same wind pushes se3 further off the circle; the same row twice is the
    // same number.
    let (light, heavy) = (value("light drag"), value("heavy drag"));
    assert!(
        heavy.parse::<f64>().unwrap() > light.parse::<f64>().unwrap(),
        "{page}"
    );
    assert_eq!(light, value("light drag again"));
}

#[test]
fn a_hand_written_page_of_the_same_name_is_never_overwritten() {
    let d = setup("own");
    std::fs::write(d.join("pages/small.md"), "# my notes\n").unwrap();
    let (code, _, err) = report(&d, &["--quick"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("small.md") && err.contains("not a generated page"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(d.join("pages/small.md")).unwrap(),
        "# my notes\n"
    );
}

#[test]
fn a_block_of_a_prose_page_and_a_sweep_table_are_generated_and_checked_in_place() {
    let d = setup("block");
    std::fs::write(
        d.join("sweep.toml"),
        "scenario = \"circle_wind\"\nruns = 3\nseed = 4\ncontrollers = [\"se3\", \"se3-tuned\"]\n\
         set = [\"duration_s=12\"]\nvary = [\"plant.cd=0.01..0.1\"]\n",
    )
    .unwrap();
    std::fs::write(
        d.join("experiments/small.toml"),
        format!(
            "title = \"Sweep\"\nquick = true\npage = \"prose\"\nlayout = \"sweep\"\nsweep = \"{}\"\n\
             metrics = [{{ column = \"pos_rmse_m\", scale = 1000.0, decimals = 3 }}, \
             {{ column = \"thrust_step_mean_n\", decimals = 4, stats = [\"median\"] }}]\n",
            d.join("sweep.toml").display()
        ),
    )
    .unwrap();
    // Without its markers in the host page the block is refused, naming the key and the page.
    std::fs::write(d.join("pages/prose.md"), "# Prose\n\nwords\n").unwrap();
    let (code, _, err) = report(&d, &["--quick"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("page") && err.contains("prose.md"), "{err}");
    let prose = "# Prose\n\nbefore\n\n<!-- report:small -->\n<!-- /report:small -->\n\nafter\n";
    std::fs::write(d.join("pages/prose.md"), prose).unwrap();
    let (code, _, err) = report(&d, &["--quick", "--commit", "aaaa"]);
    assert_eq!(code, Some(0), "{err}");
    let page = std::fs::read_to_string(d.join("pages/prose.md")).unwrap();
    assert!(page.starts_with("# Prose\n\nbefore\n\n<!-- report:small -->\n| controller | failed | median pos_rmse_m | p95 pos_rmse_m | max pos_rmse_m | median thrust_step_mean_n |\n"), "{page}");
    assert!(
        page.contains("| `se3` | ") && page.contains("| `se3-tuned` | 0 / 3 |"),
        "{page}"
    );
    assert!(
        page.ends_with("do not edit by hand.\n<!-- /report:small -->\n\nafter\n"),
        "{page}"
    );
    assert!(
        !d.join("pages/small.md").exists(),
        "a block is not a page of its own"
    );
    // The same numbers as the sweep command's own statistics.
    let sweep = Command::new(env!("CARGO_BIN_EXE_neuroquad"))
        .args(["sweep", "--spec"])
        .arg(d.join("sweep.toml"))
        .arg("--out")
        .arg(d.join("sw"))
        .arg("--no-figures")
        .output()
        .unwrap();
    assert!(
        sweep.status.success(),
        "{}",
        String::from_utf8_lossy(&sweep.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("sw/sweep.json")).unwrap()).unwrap();
    let median = json["results"][1]["metrics"]["pos_rmse_m"]["median"]
        .as_f64()
        .unwrap();
    assert!(
        page.contains(&format!("| `se3-tuned` | 0 / 3 | {:.3} |", median * 1000.0)),
        "{page}"
    );
    // Checked in place at another commit; one changed digit in the block fails, naming it.
    let (code, out, err) = report(&d, &["--quick", "--check", "--commit", "bbbb"]);
    assert_eq!(code, Some(0), "{out}{err}");
    let edited = page.replacen("| 0 / 3 |", "| 1 / 3 |", 1);
    std::fs::write(d.join("pages/prose.md"), &edited).unwrap();
    let (code, _, err) = report(&d, &["--quick", "--check"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("prose.md (block small)"), "{err}");
    // A change to the sweep spec changes the block's spec hash.
    std::fs::write(d.join("pages/prose.md"), &page).unwrap();
    let spec = std::fs::read_to_string(d.join("sweep.toml")).unwrap();
    std::fs::write(d.join("sweep.toml"), spec.replace("seed = 4", "seed = 5")).unwrap();
    let (code, _, _) = report(&d, &["--quick", "--check"]);
    assert_eq!(code, Some(1));
}

#[test]
fn only_flies_the_named_experiment_and_an_unknown_name_is_refused_naming_it() {
    let d = setup("only");
    std::fs::write(
        d.join("experiments/other.toml"),
        SPEC.replace("title = \"Small\"", "title = \"Other\""),
    )
    .unwrap();
    let (code, out, err) = report(&d, &["--only", "other", "--commit", "aaaa"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("other.md"), "{out}");
    assert!(d.join("pages/other.md").exists());
    assert!(
        !d.join("pages/small.md").exists(),
        "small was not asked for"
    );
    let readme = std::fs::read_to_string(d.join("README.md")).unwrap();
    assert!(
        readme.contains("\nold\n"),
        "small's README block untouched: {readme}"
    );

    let (code, _, err) = report(&d, &["--only", "nosuch"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--only nosuch") && err.contains("small"),
        "{err}"
    );
}
