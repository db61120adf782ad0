//! Experiments declared once, results generated: an experiment file (`experiments/*.toml`)
//! names scenarios, controllers, overrides and one metric of the [metric table](crate::eval::table);
//! [`render`] flies every scenario × controller pair (summaries only, in parallel, collected in
//! pair order) and lays the results out as a Markdown table: `layout = "grid"` (the default)
//! shows one metric with the controllers as rows and the scenarios as columns; `layout =
//! "pairs"` one row per scenario × controller with a column per entry of `metrics`; `layout =
//! "rows"` one row per entry of `rows` (a label and its own `KEY=VALUE` overrides: an ablation,
//! a belief table) with a column per scenario × controller × metric; `layout = "sweep"` flies
//! the Monte-Carlo sweep a sweep spec declares (`sweep = "sweeps/NAME.toml"`, the file
//! `neuroquad sweep --spec` reads) and shows a row per controller: failures and, per entry of
//! `metrics`, the statistics over the completed runs that its `stats` names (median, p95, max);
//! `layout = "settings"` flies nothing and shows what the scenarios' files write: a row per
//! scenario, a column per entry of `keys` (dotted paths, as `--set` takes them; "default" where
//! a file leaves a key to the schema), so a page of prose can state a scenario's settings from
//! the file that declares them; `layout = "spread"` compares a `candidate` (overrides: the
//! single-precision controller) with the baseline under a `tolerance`, beside the spread of the
//! baseline's own flights under each of `perturbations`.
//! An experiment with `page = "NAME"` is a block of another page rather than a page of its own:
//! its table (with its stamp) replaces what lies between `<!-- report:EXPERIMENT -->` and
//! `<!-- /report:EXPERIMENT -->` in `NAME.md`, so a page of prose can hold generated tables.
//! Runs are bit-deterministic, so a page regenerated from the same spec on the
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
//! ```toml
//! title = "Every controller"
//! layout = "pairs"
//! scenarios = ["rossler"]
//! metrics = [
//!   { column = "pos_rmse_m", label = "pos_rmse (mm)", scale = 1000.0, decimals = 2 },
//!   { column = "thrust_step_mean_n", label = "thrust step (N)", decimals = 3 },
//! ]
//! ```
//!
//! A page carries the spec's hash (FNV-1a 64 of the file's bytes) and the commit it was made at;
//! it has no timings, so it does not depend on the machine.

use crate::eval::compare;
use crate::eval::run::summarise;
use crate::eval::summary::Summary;
use crate::eval::sweep::journal::fnv1a64;
use crate::eval::sweep::SweepSpec;
use crate::eval::EvalError;
use crate::scenario::Scenario;
use crate::Simulation;
use rayon::prelude::*;
use serde::Deserialize;

mod layout;
mod page;
mod spread;

use layout::{grid, known_columns, pairs_table, rows_table, settings_table, sweep_table};
pub use page::{block, block_markers, is_generated, same_page, splice};
use spread::{spread_table, variants};
pub use spread::{Candidate, Tolerance};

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
    /// Built-in names or scenario files, in column order (none for a sweep).
    #[serde(default)]
    pub scenarios: Vec<String>,
    /// The sweep spec a `sweep` table flies (a path, as `neuroquad sweep --spec` takes it).
    #[serde(default)]
    pub sweep: Option<String>,
    /// The page this experiment's table is a block of (its file stem in the output folder);
    /// without it the experiment is a page of its own.
    #[serde(default)]
    pub page: Option<String>,
    /// Controllers in row order; empty for every controller.
    #[serde(default)]
    pub controllers: Vec<String>,
    /// `KEY=VALUE` overrides applied to every scenario.
    #[serde(default)]
    pub set: Vec<String>,
    /// How the table is laid out.
    #[serde(default)]
    pub layout: Layout,
    /// The metric a grid shows: a column name of the metric table (`pos_rmse_m`).
    #[serde(default)]
    pub metric: Option<String>,
    /// The shown value is the metric times `scale` (1000 for mm from m).
    #[serde(default = "one")]
    pub scale: f64,
    /// Decimals shown (at most 12).
    #[serde(default = "two")]
    pub decimals: usize,
    /// The columns of a `pairs` or `rows` table, in order.
    #[serde(default)]
    pub metrics: Vec<Shown>,
    /// The rows of a `rows` table: each flies every scenario × controller with its overrides.
    #[serde(default)]
    pub rows: Vec<Row>,
    /// The header of a `rows` table's first column (default `variant`).
    #[serde(default)]
    pub row_header: Option<String>,
    /// The scenario keys a `settings` table shows (dotted paths: `actuators.time_constant_s`).
    #[serde(default)]
    pub keys: Vec<String>,
    /// The baseline's name in a `spread` table (default `baseline`; the precision page names
    /// it `f64`).
    #[serde(default)]
    pub baseline: Option<String>,
    /// What a `spread` table compares with the baseline.
    #[serde(default)]
    pub candidate: Option<Candidate>,
    /// A `spread` table's perturbations: each a `KEY=VALUE` override flown once on the baseline
    /// and once on the candidate.
    #[serde(default)]
    pub perturbations: Vec<String>,
    /// A `spread` table's target on its metric.
    #[serde(default)]
    pub tolerance: Option<Tolerance>,
}

/// One row of a `rows` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Row {
    /// The row's label (first column).
    pub label: String,
    /// `KEY=VALUE` overrides for this row, after the experiment's own `set`.
    #[serde(default)]
    pub set: Vec<String>,
    /// The controller this row flies, when rows differ in controller (then every row names
    /// one and the experiment's `controllers` is empty).
    #[serde(default)]
    pub controller: Option<String>,
}

/// The layout of an experiment's table.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Layout {
    /// One metric: a row per controller, a column per scenario.
    #[default]
    Grid,
    /// A row per scenario × controller (scenario-major), a column per entry of `metrics`.
    Pairs,
    /// A row per entry of `rows`, a column per scenario × controller × entry of `metrics`.
    Rows,
    /// A row per controller of a Monte-Carlo sweep: failures, then per entry of `metrics`
    /// the statistics its `stats` names.
    Sweep,
    /// A row per scenario, a column per entry of `keys`: what the scenario's file writes.
    Settings,
    /// A row per controller × scenario: a candidate against the baseline under a tolerance,
    /// beside both flown under each perturbation, and the verdict.
    Spread,
}

/// A statistic of a sweep table's column, over a controller's completed runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stat {
    /// The median.
    Median,
    /// The 95th percentile.
    P95,
    /// The largest value.
    Max,
}

impl Stat {
    fn label(self) -> &'static str {
        match self {
            Stat::Median => "median",
            Stat::P95 => "p95",
            Stat::Max => "max",
        }
    }

    fn of(self, s: &crate::eval::stats::Stats) -> Option<f64> {
        match self {
            Stat::Median => s.median,
            Stat::P95 => s.p95,
            Stat::Max => s.max,
        }
    }
}

fn all_stats() -> Vec<Stat> {
    vec![Stat::Median, Stat::P95, Stat::Max]
}

/// One column of a `pairs` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shown {
    /// A column name of the metric table.
    pub column: String,
    /// The header (default: the column name).
    #[serde(default)]
    pub label: Option<String>,
    /// The shown value is the metric times `scale`.
    #[serde(default = "one")]
    pub scale: f64,
    /// Decimals shown (at most 12); without it, the comparison's format (four decimals,
    /// scientific notation below 1e-3: `compare::md_num`).
    #[serde(default)]
    pub decimals: Option<usize>,
    /// The statistics a `sweep` table shows of this column, in order.
    #[serde(default = "all_stats")]
    pub stats: Vec<Stat>,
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
    /// The page this is a block of (`Experiment::page`); `None` for a page of its own.
    pub page: Option<String>,
    /// The whole page (for a block: the table and its stamp).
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
    if exp.layout == Layout::Sweep {
        if exp.sweep.is_none() {
            return Err(input(
                name,
                "sweep",
                "a sweep table needs the sweep spec it flies",
            ));
        }
        for (key, empty) in [
            ("scenarios", exp.scenarios.is_empty()),
            ("controllers", exp.controllers.is_empty()),
            ("set", exp.set.is_empty()),
            ("rows", exp.rows.is_empty()),
        ] {
            if !empty {
                return Err(input(
                    name,
                    key,
                    "a sweep table takes its scenario, controllers and overrides from its sweep spec",
                ));
            }
        }
    } else {
        if exp.sweep.is_some() {
            return Err(input(name, "sweep", "goes with layout = \"sweep\""));
        }
        if (exp.layout == Layout::Settings) == exp.keys.is_empty() {
            return Err(input(
                name,
                "keys",
                "keys go with layout = \"settings\", and that layout needs them",
            ));
        }
        if exp.scenarios.is_empty() {
            return Err(input(name, "scenarios", "names no scenario"));
        }
    }
    if let Some(page) = &exp.page {
        if page.is_empty()
            || page == name
            || !page
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(input(
                name,
                "page",
                format!("`{page}` is not the file stem of another page (letters, digits, - and _)"),
            ));
        }
    }
    let spread = exp.layout == Layout::Spread;
    for (key, given) in [
        ("candidate", exp.candidate.is_some()),
        ("perturbations", !exp.perturbations.is_empty()),
        ("tolerance", exp.tolerance.is_some()),
    ] {
        if given != spread {
            return Err(input(
                name,
                key,
                "candidate, perturbations and tolerance go with layout = \"spread\", and that \
                 layout needs them",
            ));
        }
    }
    if exp.baseline.is_some() && !spread {
        return Err(input(
            name,
            "baseline",
            "baseline names the baseline of a layout = \"spread\" table and goes with no other layout",
        ));
    }
    if let Some(tol) = &exp.tolerance {
        for (key, v) in [("relative", tol.relative), ("absolute", tol.absolute)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(input(
                    name,
                    &format!("tolerance.{key}"),
                    "must be finite and not negative",
                ));
            }
        }
    }
    if spread {
        if !exp.rows.is_empty() {
            return Err(input(name, "rows", "a spread table's rows are its pairs"));
        }
        if exp.metrics.len() != 1 {
            return Err(input(
                name,
                "metrics",
                "a spread table compares one metric: name exactly one",
            ));
        }
        for (i, p) in exp.perturbations.iter().enumerate() {
            if !p.contains('=') {
                return Err(input(
                    name,
                    &format!("perturbations[{i}]"),
                    format!("`{p}` is not KEY=VALUE"),
                ));
            }
        }
    }
    let shown = match exp.layout {
        Layout::Settings => {
            for (key, empty) in [
                ("controllers", exp.controllers.is_empty()),
                ("metric", exp.metric.is_none()),
                ("metrics", exp.metrics.is_empty()),
                ("rows", exp.rows.is_empty()),
            ] {
                if !empty {
                    return Err(input(
                        name,
                        key,
                        "a settings table flies nothing: it shows the scenarios' `keys`",
                    ));
                }
            }
            for (i, k) in exp.keys.iter().enumerate() {
                crate::overrides::parse_path(k)
                    .map_err(|e| input(name, &format!("keys[{i}]"), e.to_string()))?;
            }
            Vec::new()
        }
        Layout::Grid => {
            if !exp.metrics.is_empty() {
                return Err(input(
                    name,
                    "metrics",
                    "a grid shows `metric`; metrics need layout = \"pairs\"",
                ));
            }
            let column = exp
                .metric
                .clone()
                .ok_or_else(|| input(name, "metric", "a grid needs the metric it shows"))?;
            vec![(
                "metric".to_string(),
                Shown {
                    column,
                    label: None,
                    scale: exp.scale,
                    decimals: Some(exp.decimals),
                    stats: all_stats(),
                },
            )]
        }
        Layout::Sweep => {
            if exp.metric.is_some() {
                return Err(input(name, "metric", "this layout shows `metrics`"));
            }
            if exp.metrics.is_empty() {
                return Err(input(name, "metrics", "names no metric"));
            }
            for (i, m) in exp.metrics.iter().enumerate() {
                if m.stats.is_empty() {
                    return Err(input(
                        name,
                        &format!("metrics[{i}].stats"),
                        "names no statistic",
                    ));
                }
            }
            exp.metrics
                .iter()
                .enumerate()
                .map(|(i, m)| (format!("metrics[{i}]"), m.clone()))
                .collect()
        }
        Layout::Pairs | Layout::Rows | Layout::Spread => {
            if exp.metric.is_some() {
                return Err(input(name, "metric", "this layout shows `metrics`"));
            }
            let named = exp.rows.iter().filter(|r| r.controller.is_some()).count();
            if named > 0 && (named < exp.rows.len() || !exp.controllers.is_empty()) {
                return Err(input(
                    name,
                    "rows",
                    "when a row names its controller, every row does and `controllers` is empty",
                ));
            }
            if !spread && (exp.layout == Layout::Rows) == exp.rows.is_empty() {
                return Err(input(
                    name,
                    "rows",
                    "rows go with layout = \"rows\", and that layout needs them",
                ));
            }
            if exp.metrics.is_empty() {
                return Err(input(name, "metrics", "names no metric"));
            }
            exp.metrics
                .iter()
                .enumerate()
                .map(|(i, m)| (format!("metrics[{i}]"), m.clone()))
                .collect()
        }
    };
    for (key, m) in &shown {
        if !(m.scale.is_finite() && m.scale > 0.0) {
            return Err(input(
                name,
                &format!("{key}.scale").replace("metric.", ""),
                "must be finite and positive",
            ));
        }
        if m.decimals.is_some_and(|d| d > 12) {
            return Err(input(
                name,
                &format!("{key}.decimals").replace("metric.", ""),
                "at most 12",
            ));
        }
        if !known_columns().iter().any(|c| c.name == m.column) {
            return Err(input(
                name,
                key,
                format!("`{}` is not a metric of eval::table", m.column),
            ));
        }
    }
    Ok(exp)
}

/// The spec's hash: FNV-1a 64 of its bytes, 16 hex digits.
pub fn spec_hash(text: &str) -> String {
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

/// Fly the experiment `name` (its file's `text`) and lay out its page, stamped with `commit`.
/// A sweep table reads its sweep spec from the path it names; that file's bytes are part of
/// the spec's hash.
pub fn render(name: &str, text: &str, commit: &str) -> Result<Page, EvalError> {
    let exp = parse(name, text)?;
    if exp.layout == Layout::Sweep {
        let path = exp.sweep.clone().expect("checked by parse");
        let spec_text = crate::eval::files::read_input(std::path::Path::new(&path))
            .map_err(|e| input(name, "sweep", format!("{path}: {e}")))?;
        let spec = SweepSpec::from_file(std::path::Path::new(&path))?;
        let t = sweep_table(name, &exp, &spec)?;
        return Ok(stamp(name, &exp, &format!("{text}{spec_text}"), t, commit));
    }
    if exp.layout == Layout::Settings {
        let t = settings_table(name, &exp)?;
        return Ok(stamp(name, &exp, text, t, commit));
    }
    let own = exp.rows.iter().all(|r| r.controller.is_some()) && !exp.rows.is_empty();
    let controllers = if own {
        Vec::new()
    } else {
        compare::controllers(&exp.controllers)?
    };
    let row_controllers: Vec<Vec<String>> = if own {
        exp.rows
            .iter()
            .map(|r| compare::controllers(&[r.controller.clone().expect("checked")]))
            .collect::<Result<_, _>>()?
    } else {
        Vec::new()
    };
    let row_sets: Vec<Vec<String>> = if exp.layout == Layout::Spread {
        variants(&exp)
    } else if exp.layout == Layout::Rows {
        exp.rows
            .iter()
            .map(|r| exp.set.iter().chain(&r.set).cloned().collect())
            .collect()
    } else {
        vec![exp.set.clone()]
    };
    // Every row's scenarios are loaded (and so checked) before anything flies.
    let row_scenarios: Vec<Vec<Scenario>> = row_sets
        .iter()
        .map(|set| compare::load_scenarios(&exp.scenarios, set))
        .collect::<Result<_, _>>()?;
    let scenarios = &row_scenarios[0];
    let pairs: Vec<(&Scenario, &str)> = row_scenarios
        .iter()
        .enumerate()
        .flat_map(|(i, scs)| compare::pairs(scs, row_controllers.get(i).unwrap_or(&controllers)))
        .collect();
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
    let t = match exp.layout {
        Layout::Grid => grid(&exp, scenarios, &controllers, &summaries),
        Layout::Pairs => pairs_table(&exp, &summaries),
        Layout::Rows => rows_table(&exp, scenarios, &controllers, &summaries),
        Layout::Spread => spread_table(&exp, scenarios, &controllers, &summaries),
        Layout::Sweep | Layout::Settings => unreachable!("laid out above"),
    };
    Ok(stamp(name, &exp, text, t, commit))
}

/// The page (or block) of a laid-out table: title and description for a page, the stamp for
/// both. `hashed` is what the spec's hash is taken of.
fn stamp(name: &str, exp: &Experiment, hashed: &str, t: String, commit: &str) -> Page {
    let command = if exp.quick {
        "neuroquad report --quick"
    } else {
        "neuroquad report"
    };
    let mut md = String::new();
    if exp.page.is_none() {
        md.push_str(&format!("# {}\n\n", exp.title));
        if !exp.description.trim().is_empty() {
            md.push_str(exp.description.trim());
            md.push_str("\n\n");
        }
    }
    md.push_str(&t);
    md.push_str(&format!(
        "\nGenerated by `{command}` from `experiments/{name}.toml` (spec `{}`) at commit \
         `{commit}`; do not edit by hand.\n",
        spec_hash(hashed)
    ));
    Page {
        name: name.to_string(),
        page: exp.page.clone(),
        markdown: md,
        table: t,
    }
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
    fn a_settings_table_shows_what_the_files_write() {
        let spec = "title = \"t\"\nlayout = \"settings\"\nscenarios = [\"rossler\", \"rossler_real\"]\nkeys = [\"actuators.delay_steps\"]\n";
        let p = render("x", spec, "c").unwrap();
        assert!(p.table.contains("| `rossler` | default |"), "{}", p.table);
        assert!(p.table.contains("| `rossler_real` | `1` |"), "{}", p.table);
        let typo = spec.replace("delay_steps", "delay_stepz");
        let e = render("x", &typo, "c").unwrap_err().to_string();
        assert!(e.contains("keys[0]") && e.contains("delay_stepz"), "{e}");
        let flies = format!("{spec}metrics = [{{ column = \"pos_rmse_m\" }}]\n");
        let e = parse("x", &flies).unwrap_err().to_string();
        assert!(e.contains("metrics"), "{e}");
        let grid = spec.replace("layout = \"settings\"\n", "metric = \"pos_rmse_m\"\n");
        let e = parse("x", &grid).unwrap_err().to_string();
        assert!(e.contains("keys"), "{e}");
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
        let pairs = "title = \"t\"\nscenarios = [\"rossler\"]\nlayout = \"pairs\"\n";
        let e = parse("x", pairs).unwrap_err().to_string();
        assert!(e.contains("metrics"), "{e}");
        let bad = format!("{pairs}metrics = [{{ column = \"pos_rmse_m\", decimals = 13 }}]\n");
        let e = parse("x", &bad).unwrap_err().to_string();
        assert!(e.contains("metrics[0].decimals"), "{e}");
        let rows = format!(
            "{pairs}metrics = [{{ column = \"pos_rmse_m\" }}]\nrows = [{{ label = \"a\" }}]\n"
        );
        let e = parse("x", &rows).unwrap_err().to_string();
        assert!(e.contains("rows"), "{e}");
        assert!(parse("x", &rows.replace("\"pairs\"", "\"rows\"")).is_ok());
        let mixed = rows.replace("\"pairs\"", "\"rows\"").replace(
            "rows = [{ label = \"a\" }]",
            "rows = [{ label = \"a\", controller = \"se3\" }, { label = \"b\" }]",
        );
        let e = parse("x", &mixed).unwrap_err().to_string();
        assert!(e.contains("every row"), "{e}");
        let e = parse("x", "titel = \"t\"\n").unwrap_err().to_string();
        assert!(e.contains("titel"), "{e}");
    }

    #[test]
    fn a_sweep_table_takes_everything_but_its_columns_from_its_sweep_spec() {
        let sweep = "title = \"t\"\nlayout = \"sweep\"\nmetrics = [{ column = \"pos_rmse_m\" }]\n";
        let e = parse("x", sweep).unwrap_err().to_string();
        assert!(e.contains("x.toml: sweep"), "{e}");
        let ok = format!("{sweep}sweep = \"s.toml\"\n");
        let exp = parse("x", &ok).unwrap();
        assert_eq!(exp.metrics[0].stats, all_stats());
        for (key, line) in [
            ("scenarios", "scenarios = [\"rossler\"]"),
            ("controllers", "controllers = [\"se3\"]"),
            ("set", "set = [\"duration_s=1\"]"),
        ] {
            let e = parse("x", &format!("{ok}{line}\n"))
                .unwrap_err()
                .to_string();
            assert!(e.contains(&format!("x.toml: {key}")), "{e}");
        }
        let e = parse(
            "x",
            &ok.replace("\"pos_rmse_m\" }", "\"pos_rmse_m\", stats = [] }"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("metrics[0].stats"), "{e}");
        let e = parse(
            "x",
            &ok.replace("\"pos_rmse_m\" }", "\"pos_rmse_m\", stats = [\"mean\"] }"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("mean"), "{e}");
        let e = parse("x", "title = \"t\"\nscenarios = [\"rossler\"]\nmetric = \"pos_rmse_m\"\nsweep = \"s.toml\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("x.toml: sweep"), "{e}");
        let e = parse("x", &format!("{ok}page = \"../up\"\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("x.toml: page"), "{e}");
        let e = parse("x", &format!("{ok}page = \"x\"\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("x.toml: page"), "its own page: {e}");
    }

    #[test]
    fn a_spread_table_needs_its_candidate_perturbations_and_tolerance() {
        let base =
            "title = \"t\"\nscenarios = [\"rossler\"]\nmetrics = [{ column = \"pos_rmse_m\" }]\n";
        let spread = format!(
            "{base}layout = \"spread\"\ncandidate = {{ label = \"f32\", set = [] }}\n\
             perturbations = [\"initial.offset_m[0]=1e-7\"]\n\
             tolerance = {{ relative = 0.05, absolute = 2e-4 }}\n"
        );
        assert!(parse("x", &spread).is_ok());
        for key in ["candidate", "perturbations", "tolerance"] {
            let without: String = spread
                .lines()
                .filter(|l| !l.starts_with(key))
                .map(|l| format!("{l}\n"))
                .collect();
            let e = parse("x", &without).unwrap_err().to_string();
            assert!(e.contains(&format!("x.toml: {key}")), "{e}");
        }
        let e = parse(
            "x",
            &format!("{base}layout = \"pairs\"\nperturbations = [\"a=1\"]\n"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("x.toml: perturbations"), "{e}");
        let e = parse(
            "x",
            &format!("{base}layout = \"pairs\"\nbaseline = \"f64\"\n"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("x.toml: baseline"), "{e}");
        let e = parse("x", &spread.replace("1e-7\"", "1e-7\", \"oops\""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("perturbations[1]") && e.contains("oops"), "{e}");
        let e = parse("x", &spread.replace("relative = 0.05", "relative = -1"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("tolerance.relative"), "{e}");
        let two = spread.replace(
            "{ column = \"pos_rmse_m\" }",
            "{ column = \"pos_rmse_m\" }, { column = \"pos_max_err_m\" }",
        );
        let e = parse("x", &two).unwrap_err().to_string();
        assert!(e.contains("x.toml: metrics"), "{e}");
    }

    #[test]
    fn a_block_is_read_between_its_markers() {
        let doc = "a\n<!-- report:h -->\nbody\n<!-- /report:h -->\nb\n";
        assert_eq!(block(doc, "h"), Some("body\n"));
        assert_eq!(block(doc, "g"), None);
        assert_eq!(block("<!-- report:h -->", "h"), None, "no closing marker");
    }
}
