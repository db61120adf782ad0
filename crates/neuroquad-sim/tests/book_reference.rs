//! The book's reference pages of the scenario keys (`docs/src/reference/scenario-keys.md`) and
//! of the controller options (`docs/src/reference/controller-options.md`) are generated: the
//! controller options from the rows every controller declares in `neuroquad-core` (the ones
//! parsing and validation check), the scenario keys by asking the scenario parser itself which
//! keys each table accepts (an unknown key's error lists them), with the unit, default and range
//! `scenario::KEYS` declares for each. This test renders both pages and fails when a committed
//! one differs, and fails when the parser accepts a key `scenario::KEYS` does not declare or
//! `KEYS` declares a key the parser refuses. `NQ_BLESS_BOOK=1 cargo test -p neuroquad-sim --test
//! book_reference` rewrites them.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::PathBuf;

use neuroquad_core::options::{Kind, OptionDef};
use neuroquad_sim::overrides::set_dotted;
use neuroquad_sim::Scenario;
use toml::Value;

/// A scenario with only the keys the parser requires.
const BASE: &str = r#"
name = "t"
duration_s = 12.0
[trajectory.path]
kind = "circle"
radius_m = 1.0
period_s = 20.0
altitude_m = 1.0
"#;

/// The parser's error for `BASE` with `settings` applied (`None` when it accepts them).
fn refusal(settings: &[(&str, Value)]) -> Option<(String, String)> {
    let mut v: Value = toml::from_str(BASE).unwrap();
    for (k, x) in settings {
        set_dotted(&mut v, k, x.clone()).ok()?;
    }
    Scenario::from_value(v).err().map(|e| (e.field, e.reason))
}

/// The names between backticks after `marker` in `reason` (serde's "expected one of `a`, `b`").
fn listed(reason: &str, marker: &str) -> Option<Vec<String>> {
    let rest = &reason[reason.find(marker)? + marker.len()..];
    if rest.trim_start().starts_with("there are no fields") {
        return Some(Vec::new());
    }
    Some(
        rest.split('`')
            .skip(1)
            .step_by(2)
            .map(str::to_string)
            .collect(),
    )
}

/// The keys of the table at `path` (dotted, `events[0]`-style), each with what it is, walked
/// through the parser; `fixed` are keys that must be set for the table to parse (a tagged
/// variant's `kind`).
fn walk(path: &str, fixed: &[(String, Value)], out: &mut BTreeSet<String>) {
    let join = |k: &str| {
        if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        }
    };
    let probe = |key: String, v: Value| {
        let mut s: Vec<(&str, Value)> =
            fixed.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
        s.push((key.as_str(), v));
        refusal(&s)
    };
    let Some((field, reason)) = probe(join("zzz"), Value::Integer(1)) else {
        return;
    };
    // A controller's option table: its keys are the controller's declared rows (the other page).
    if reason.starts_with("unknown key (known:") {
        out.insert(format!("{}.*", path));
        return;
    }
    let fields = match listed(&reason, "expected one of").or_else(|| listed(&reason, "expected")) {
        Some(f) if reason.starts_with("unknown field") && field.ends_with("zzz") => f,
        _ => {
            // A tagged table needs its tag first: walk each variant.
            if let Some(tag) = reason
                .strip_prefix("missing field `")
                .and_then(|r| r.split('`').next())
            {
                let tag = tag.to_string();
                let Some((_, r)) = probe(join(&tag), Value::String("zzz".into())) else {
                    return;
                };
                for variant in listed(&r, "expected one of").unwrap_or_default() {
                    let mut f = fixed.to_vec();
                    f.push((join(&tag), Value::String(variant.clone())));
                    out.insert(format!("{} = \"{variant}\"", join(&tag)));
                    walk(path, &f, out);
                }
            }
            return;
        }
    };
    for f in fields {
        let key = join(&f);
        // A sub-table answers a key of its own with its own list of fields.
        match probe(format!("{key}.zzz"), Value::Integer(1)) {
            Some((fld, r))
                if fld.ends_with(".zzz")
                    && (r.starts_with("unknown field") || r.starts_with("unknown key"))
                    || r.starts_with("missing field") =>
            {
                walk(&key, fixed, out);
                continue;
            }
            _ => {}
        }
        // An array of tables likewise, element by element.
        let arr = Value::Array(vec![Value::Table(
            [("zzz".to_string(), Value::Integer(1))]
                .into_iter()
                .collect(),
        )]);
        match probe(key.clone(), arr) {
            Some((fld, r)) if fld.ends_with("zzz") && r.starts_with("unknown field") => {
                walk(&format!("{key}[0]"), fixed, out);
                continue;
            }
            _ => {}
        }
        if !out.iter().any(|k| k.starts_with(&format!("{key} = "))) {
            out.insert(key);
        }
    }
}

/// The default of `def` in `c`, as a scenario writes it.
fn value<C>(def: &OptionDef<C>, c: &C) -> String {
    let one = |i: usize| {
        let v = (def.get)(c, i);
        match def.kind {
            Kind::Flag => (v == 1.0).to_string(),
            Kind::Choice(names) => format!("\"{}\"", names[v as usize]),
            Kind::Count => format!("{v}"),
            Kind::Real if v == f64::INFINITY => "inf".to_string(),
            Kind::Real => {
                // Twelve significant digits (45 degrees is FRAC_PI_4 converted back).
                let v: f64 = format!("{v:.11e}").parse().unwrap();
                if v != 0.0 && !(1e-3..1e5).contains(&v.abs()) {
                    format!("{v:e}")
                } else {
                    format!("{v}")
                }
            }
        }
    };
    if def.len == 1 || (0..def.len).all(|i| (def.get)(c, i) == (def.get)(c, 0)) {
        one(0)
    } else {
        format!("[{}]", (0..def.len).map(one).collect::<Vec<_>>().join(", "))
    }
}

fn range<C>(def: &OptionDef<C>) -> String {
    match def.kind {
        Kind::Flag => "true, false".to_string(),
        Kind::Choice(names) => names
            .iter()
            .map(|n| format!("\"{n}\""))
            .collect::<Vec<_>>()
            .join(", "),
        Kind::Real | Kind::Count => def.range.to_string(),
    }
}

/// One controller family's table: key, unit, range, the default of each preset, what it does.
fn family<C>(s: &mut String, table: &str, rows: &[OptionDef<C>], presets: &[(&str, C)]) {
    writeln!(s, "## `[controller.{table}]`\n").unwrap();
    let heads: Vec<String> = presets.iter().map(|(n, _)| format!("`{n}`")).collect();
    writeln!(
        s,
        "| key | unit | values | {} | what it does |",
        heads.join(" | ")
    )
    .unwrap();
    writeln!(
        s,
        "| --- | --- | --- |{} --- |",
        " --- |".repeat(presets.len())
    )
    .unwrap();
    for def in rows {
        let defaults: Vec<String> = presets.iter().map(|(_, c)| value(def, c)).collect();
        let mut doc = def.doc.replace('|', "\\|");
        if !def.needs.is_empty() {
            let needs: Vec<String> = def.needs.iter().map(|k| format!("`{k}`")).collect();
            write!(doc, " Needs {}.", needs.join(" or ")).unwrap();
        }
        let key = if def.len == 3 {
            format!("`{}` (one number or `[{}]`)", def.key, def.axes.join(", "))
        } else {
            format!("`{}`", def.key)
        };
        let unit = if def.unit.is_empty() { "1" } else { def.unit };
        writeln!(
            s,
            "| {key} | {unit} | {} | {} | {doc} |",
            range(def).replace('|', "\\|"),
            defaults.join(" | ")
        )
        .unwrap();
    }
    s.push('\n');
}

fn options_page() -> String {
    use neuroquad_core::indi::IndiDesign;
    use neuroquad_core::neural::NeuralSmcConfig;
    use neuroquad_core::se3::Se3Design;
    use neuroquad_core::se3_tuned::Se3TunedDesign;
    let mut s = String::new();
    s.push_str("# Controller options\n\n");
    s.push_str(
        "<!-- Generated from the option rows of neuroquad-core (neural::OPTIONS, se3::OPTIONS, \
         se3_tuned::OPTIONS, indi::OPTIONS) by \
         `NQ_BLESS_BOOK=1 cargo test -p neuroquad-sim --test book_reference`; do not edit. -->\n\n",
    );
    s.push_str(
        "Every option of every built-in controller, declared once in `neuroquad-core`: a \
         scenario's `[controller.*]` table is parsed and checked against these rows, the C ABI \
         sets the neural family's by the same keys (`nq_neural_smc_set`), and `summary.json`'s \
         `params` report their values (the key with `.` as `_`, an axis appended: `k1_phi`). A \
         feature beyond the core law is a sub-table with its own `enabled` (the one way to turn \
         it off); its other keys are read only while it is on, and one written for a controller \
         that has the feature off is refused unless the scenario turns it off itself. A feature \
         that needs another is refused without it, naming both. Ranges: `(` and `)` exclude \
         the end, `[` and `]` include it. The defaults are each preset's; a key the scenario \
         writes wins over the preset (`neural-smc-literal` and `nominal-smc` are `neural-smc` \
         with the structure, and for `nominal-smc` the weights and learning, fixed). What each \
         controller is: [controllers](../guides/controllers.md).\n\n",
    );
    family(
        &mut s,
        "neural_smc",
        &neuroquad_core::neural::OPTIONS,
        &[
            ("neural-smc", NeuralSmcConfig::default()),
            ("neural-smc-vehicle", NeuralSmcConfig::vehicle()),
        ],
    );
    family(
        &mut s,
        "se3",
        &neuroquad_core::se3::OPTIONS,
        &[("se3", Se3Design::DEFAULT)],
    );
    family(
        &mut s,
        "se3_tuned",
        &neuroquad_core::se3_tuned::OPTIONS,
        &[("se3-tuned", Se3TunedDesign::DEFAULT)],
    );
    family(
        &mut s,
        "indi",
        &neuroquad_core::indi::OPTIONS,
        &[("indi", IndiDesign::DEFAULT)],
    );
    s
}

fn keys_page() -> String {
    let mut walked = BTreeSet::new();
    walk("", &[], &mut walked);
    let keys: Vec<String> = walked.iter().map(|k| k.replace("[0]", "[i]")).collect();
    let declared = neuroquad_sim::scenario::KEYS;
    let missing: Vec<&String> = keys
        .iter()
        .filter(|k| !declared.iter().any(|d| d.key == k.as_str()))
        .collect();
    let stale: Vec<&str> = declared
        .iter()
        .map(|d| d.key)
        .filter(|d| !keys.iter().any(|k| k == d))
        .collect();
    assert!(
        missing.is_empty() && stale.is_empty(),
        "scenario::KEYS and the parser disagree: keys the parser accepts that KEYS does not \
         declare: {missing:?}; keys KEYS declares that the parser refuses: {stale:?}"
    );
    let mut s = String::new();
    s.push_str("# Scenario keys\n\n");
    s.push_str(
        "<!-- Generated by asking the scenario parser which keys each table accepts \
         (neuroquad_sim::Scenario), with units, defaults and ranges from \
         neuroquad_sim::scenario::KEYS, by `NQ_BLESS_BOOK=1 cargo test -p neuroquad-sim --test \
         book_reference`; do not edit. -->\n\n",
    );
    s.push_str(
        "Every key a scenario file may hold, as the parser accepts it: an unknown key is an \
         error naming it, a value out of range is refused naming the key, `neuroquad check \
         FILE` validates a scenario without flying it. A sweep or `--set` names a key by its \
         dotted path (`controller.neural_smc.k1`, `events[0].mass_scale`; `[i]` below is an \
         array's element). The controllers' tables (`controller.<family>.*`) are on \
         [controller options](controller-options.md), with unit, range and default. Unit `1` \
         is dimensionless; a range `[lo, hi]` includes its ends, `(` or `)` leaves one out, \
         and `each` applies it to every element of an array; `required` has no default. \
         Units, defaults and ranges are declared once (`neuroquad_sim::scenario::KEYS`), and \
         a test flies every default given as a value and every finite end of every number range \
         through the parser. What a run \
         flew with is in `summary.json`'s `params`.\n\n",
    );
    s.push_str("| key | unit | default | range |\n| --- | --- | --- | --- |\n");
    for k in &keys {
        let d = declared.iter().find(|d| d.key == k.as_str()).unwrap();
        let default = if d.default.is_empty() {
            String::new()
        } else if d
            .default
            .starts_with(|c: char| c.is_ascii_digit() || "-[\"".contains(c))
            || d.default == "true"
            || d.default == "false"
        {
            format!("`{}`", d.default)
        } else {
            d.default.to_string()
        };
        writeln!(s, "| `{k}` | {} | {default} | {} |", d.unit, d.range()).unwrap();
    }
    s
}

fn check(page: &str, want: &str) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../docs/src/reference")
        .join(page);
    if std::env::var_os("NQ_BLESS_BOOK").is_some() {
        std::fs::write(&path, want).unwrap();
        return;
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "{} differs from the declarations; regenerate it with \
         NQ_BLESS_BOOK=1 cargo test -p neuroquad-sim --test book_reference",
        path.display()
    );
}

#[test]
fn the_books_controller_options_list_every_declared_option() {
    check("controller-options.md", &options_page());
}

#[test]
fn the_books_scenario_keys_list_every_key_the_parser_accepts() {
    let page = keys_page();
    // The walk reaches every section and the tables below them (a parser that stopped
    // answering would list nothing).
    for key in [
        "`duration_s`",
        "`airframe.mass_kg`",
        "`plant.cd`",
        "`events[i].t_s`",
        "`controller.neural_smc.*`",
        "`controller.model.mass_scale`",
        "`wind.turbulence.w20_kt`",
    ] {
        assert!(page.contains(key), "{key} missing:\n{page}");
    }
    check("scenario-keys.md", &page);
}
