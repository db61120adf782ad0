//! The book's metric reference (`docs/src/reference/metrics.md`) is generated from the one
//! metric table, `eval::table::METRICS`: this test renders the page and fails when the
//! committed one differs, so a metric added, renamed or re-described cannot be missing from the
//! book (or listed there after it is gone). `NQ_BLESS_BOOK=1 cargo test -p neuroquad-sim --test
//! book_metrics` rewrites the page.

use std::fmt::Write as _;
use std::path::PathBuf;

use neuroquad_sim::eval::table::METRICS;

fn page() -> String {
    let mut s = String::new();
    s.push_str("# Metrics\n\n");
    s.push_str(
        "<!-- Generated from neuroquad_sim::eval::table::METRICS by \
         `NQ_BLESS_BOOK=1 cargo test -p neuroquad-sim --test book_metrics`; do not edit. -->\n\n",
    );
    s.push_str(
        "Every metric of `summary.json`, in its order, with its unit and meaning. `sweep.csv`, \
         `sweep.json`, `comparison.md`, `comparison.csv` and the figures are derived from this \
         table. Headline metrics are the columns of the comparison's first table, the bar \
         charts and the sweep figures. `mass_phases[k].*` has one column per mass phase, \
         `lap_rmse_m[k]` one per lap. Identity, settings, `params` and wall-clock fields \
         (`wall_s`, `steps_per_s`, `cost_s`) are not metrics. How they are scored: \
         [metrics and evaluation](../design/metrics.md).\n\n",
    );
    s.push_str("| column | unit | headline | what it measures |\n| --- | --- | --- | --- |\n");
    for m in METRICS {
        let name = if m.per_phase {
            format!("mass_phases[k].{}", m.name)
        } else if m.per_lap {
            format!("{}[k]", m.name)
        } else {
            m.name.to_string()
        };
        let headline = if m.headline { "yes" } else { "" };
        let description = m.description.replace('|', "\\|");
        writeln!(s, "| `{name}` | {} | {headline} | {description} |", m.unit).unwrap();
    }
    s
}

#[test]
fn the_books_metric_reference_lists_every_metric_of_the_table() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/src/reference/metrics.md");
    let want = page();
    if std::env::var_os("NQ_BLESS_BOOK").is_some() {
        std::fs::write(&path, &want).unwrap();
        return;
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "{} differs from eval::table::METRICS; regenerate it with \
         NQ_BLESS_BOOK=1 cargo test -p neuroquad-sim --test book_metrics",
        path.display()
    );
}
