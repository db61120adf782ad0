//! Experiments declared once, results generated: an experiment file (`experiments/*.toml`)
//! names scenarios, controllers, overrides and one metric of the [metric table](crate::eval::table);
//! [`render`] flies every scenario × controller pair (summaries only, in parallel, collected in
//! pair order) and lays the metric out as a Markdown table, rows the controllers and columns
//! the scenarios. Runs are bit-deterministic, so a page regenerated from the same spec on the
//! same code is the same bytes: [`same_page`] compares two pages ignoring only the commit stamp,
//! which is how a committed page is checked against its spec.
//!
//! ```toml
//! title = "Headline"
//! description = "Position RMSE in mm after the settle window."
//! quick = true                      # regenerated and checked by `neuroquad report --quick`
//! scenarios = ["rossler", "circle_wind"]
//! controllers = []                  # every controller (`controllers::NAMES`)
//! set = []                          # KEY=VALUE overrides applied to every scenario
//! metric = "pos_rmse_m"             # a column of eval::table
//! scale = 1000.0                    # shown value = metric x scale
//! decimals = 2
//! ```
//!
//! A page carries the spec's hash (FNV-1a 64 of the file's bytes) and the commit it was made at;
//! it has no timings, so it does not depend on the machine.

use crate::eval::compare;
use crate::eval::run::summarise;
use crate::eval::summary::Summary;
use crate::eval::sweep::journal::fnv1a64;
use crate::eval::table;
use crate::eval::EvalError;
use crate::Simulation;
use rayon::prelude::*;
use serde::Deserialize;

/// One experiment, as its file declares it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// The page's title.
    pub title: String,
    /// A paragraph under the title: what the table shows.
    #[serde(default)]
    pub description: String,
    /// Quick experiments are regenerated and checked by `neuroquad report --quick` (and CI).
    #[serde(default)]
    pub quick: bool,
    /// Built-in names or scenario files, in column order.
    pub scenarios: Vec<String>,
    /// Controllers in row order; empty for every controller.
    #[serde(default)]
    pub controllers: Vec<String>,
    /// `KEY=VALUE` overrides applied to every scenario.
    #[serde(default)]
    pub set: Vec<String>,
    /// The metric shown: a column name of the metric table (`pos_rmse_m`).
    pub metric: String,
    /// The shown value is the metric times `scale` (1000 for mm from m).
    #[serde(default = "one")]
    pub scale: f64,
    /// Decimals shown (at most 12).
    #[serde(default = "two")]
    pub decimals: usize,
}

fn one() -> f64 {
    1.0
}

fn two() -> usize {
    2
}

/// A generated page.
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    /// The experiment's name (its file stem).
    pub name: String,
    /// The whole page.
    pub markdown: String,
    /// The table alone (what a README block shows).
    pub table: String,
}

fn input(name: &str, key: &str, reason: impl Into<String>) -> EvalError {
    EvalError::Input {
        key: format!("experiments/{name}.toml: {key}"),
        reason: reason.into(),
    }
}

/// Parse an experiment file's text; errors name the key.
pub fn parse(name: &str, text: &str) -> Result<Experiment, EvalError> {
    let value: toml::Value = text
        .parse()
        .map_err(|e: toml::de::Error| input(name, "syntax", e.message().trim().to_string()))?;
    let exp: Experiment = serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        input(name, &path, e.into_inner().to_string())
    })?;
    if exp.scenarios.is_empty() {
        return Err(input(name, "scenarios", "names no scenario"));
    }
    if !(exp.scale.is_finite() && exp.scale > 0.0) {
        return Err(input(name, "scale", "must be finite and positive"));
    }
    if exp.decimals > 12 {
        return Err(input(name, "decimals", "at most 12"));
    }
    if !table::columns(0).iter().any(|c| c.name == exp.metric) {
        return Err(input(
            name,
            "metric",
            format!("`{}` is not a metric of eval::table", exp.metric),
        ));
    }
    Ok(exp)
}

/// The spec's hash: FNV-1a 64 of its bytes, 16 hex digits.
pub fn spec_hash(text: &str) -> String {
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

/// Fly the experiment `name` (its file's `text`) and lay out its page, stamped with `commit`.
pub fn render(name: &str, text: &str, commit: &str) -> Result<Page, EvalError> {
    let exp = parse(name, text)?;
    let scenarios = compare::load_scenarios(&exp.scenarios, &exp.set)?;
    let controllers = compare::controllers(&exp.controllers)?;
    let pairs = compare::pairs(&scenarios, &controllers);
    let summaries: Vec<Summary> = pairs
        .par_iter()
        .map(|&(sc, c)| {
            let origin = sc.name.clone();
            let sim = Simulation::new(sc.clone()).map_err(|error| EvalError::Config {
                origin: origin.clone(),
                error,
            })?;
            summarise(&sim, c).map_err(|error| EvalError::Config { origin, error })
        })
        .collect::<Result<_, _>>()?;
    let column = table::columns(0)
        .into_iter()
        .find(|c| c.name == exp.metric)
        .expect("checked by parse");

    let mut t = String::from("| controller |");
    for sc in &scenarios {
        t.push_str(&format!(" `{}` |", sc.name));
    }
    t.push_str("\n| --- |");
    t.push_str(&" --- |".repeat(scenarios.len()));
    t.push('\n');
    for (ci, c) in controllers.iter().enumerate() {
        t.push_str(&format!("| `{c}` |"));
        for si in 0..scenarios.len() {
            let s = &summaries[si * controllers.len() + ci];
            let cell = if !s.completed {
                format!("lost at {:.2} s", s.sim_s)
            } else {
                match column.value(s) {
                    Some(v) => format!("{:.*}", exp.decimals, v * exp.scale),
                    None => "-".into(),
                }
            };
            t.push_str(&format!(" {cell} |"));
        }
        t.push('\n');
    }

    let command = if exp.quick {
        "neuroquad report --quick"
    } else {
        "neuroquad report"
    };
    let mut md = format!("# {}\n\n", exp.title);
    if !exp.description.trim().is_empty() {
        md.push_str(exp.description.trim());
        md.push_str("\n\n");
    }
    md.push_str(&t);
    md.push_str(&format!(
        "\nGenerated by `{command}` from `experiments/{name}.toml` (spec `{}`) at commit \
         `{commit}`; do not edit by hand.\n",
        spec_hash(text)
    ));
    Ok(Page {
        name: name.to_string(),
        markdown: md,
        table: t,
    })
}

/// The page without its commit stamp: two pages made from the same spec on code that flies
/// the same are equal here whatever commit each was made at.
fn unstamped(page: &str) -> String {
    match page.rfind(" at commit `") {
        Some(i) => match page[i + 12..].find('`') {
            Some(j) => format!("{}{}", &page[..i], &page[i + 12 + j + 1..]),
            None => page.to_string(),
        },
        None => page.to_string(),
    }
}

/// Whether two pages agree in everything but the commit they were made at.
pub fn same_page(a: &str, b: &str) -> bool {
    unstamped(a) == unstamped(b)
}

/// The markers of a generated block in another document (the README's headline table).
pub fn block_markers(name: &str) -> (String, String) {
    (
        format!("<!-- report:{name} -->"),
        format!("<!-- /report:{name} -->"),
    )
}

/// `doc` with the block of experiment `name` replaced by `table`; `None` when `doc` has no
/// such block.
pub fn splice(doc: &str, name: &str, table: &str) -> Option<String> {
    let (open, close) = block_markers(name);
    let start = doc.find(&open)? + open.len();
    let end = start + doc[start..].find(&close)?;
    Some(format!("{}\n{}{}", &doc[..start], table, &doc[end..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_page_differs_only_in_its_commit_stamp_or_not_at_all() {
        let a = "x\n\nGenerated by `r` from `e` (spec `1`) at commit `abc`; do not edit.\n";
        let b = a.replace("abc", "def0123");
        assert!(same_page(a, &b));
        assert!(!same_page(a, &a.replace("x", "y")));
    }

    #[test]
    fn a_block_is_replaced_between_its_markers_only() {
        let doc = "a\n<!-- report:h -->\nold\n<!-- /report:h -->\nb\n";
        let out = splice(doc, "h", "new\n").unwrap();
        assert_eq!(out, "a\n<!-- report:h -->\nnew\n<!-- /report:h -->\nb\n");
        assert!(splice("no block", "h", "t").is_none());
    }

    #[test]
    fn a_bad_spec_names_its_key() {
        let e = parse(
            "x",
            "title = \"t\"\nscenarios = [\"rossler\"]\nmetric = \"nope\"\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("metric") && e.contains("nope"), "{e}");
        let e = parse(
            "x",
            "title = \"t\"\nscenarios = []\nmetric = \"pos_rmse_m\"\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("scenarios"), "{e}");
        let e = parse("x", "titel = \"t\"\n").unwrap_err().to_string();
        assert!(e.contains("titel"), "{e}");
    }
}
