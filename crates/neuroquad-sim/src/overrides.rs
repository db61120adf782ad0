//! Setting one key of a scenario by its dotted path (`plant.cd`, `events[0].mass_scale`,
//! `wind.turbulence.w20_kt`, `initial.offset_m[0]`) on the parsed [`toml::Value`], before
//! [`Scenario::from_value`](crate::Scenario::from_value) turns it into a scenario.
//!
//! Editing the TOML value rather than the typed scenario means every key of the schema is
//! reachable without a hand-written setter per field, and the edited value goes through the same
//! parsing and validation as a file: a typo (`plant.cdd`) is rejected by `deny_unknown_fields`,
//! a value out of range by [`Scenario::validate`](crate::Scenario::validate). Sweeps
//! (`neuroquad sweep --vary`) and replays (`neuroquad run --set`) both go through [`apply`], so a
//! replayed sweep run is built from exactly the same value.
//!
//! Rules of [`set_dotted`]:
//!
//! - a missing table on the way is created (`wind.turbulence.w20_kt` on a still-air scenario
//!   adds a `[wind.turbulence]` table);
//! - an array index must name an existing element, or the next one (`events[0]` on a scenario
//!   without events appends an empty table: the other required keys, e.g. `t_s`, then have to be
//!   set too or parsing says they are missing);
//! - a number keeps the kind of the value it replaces: an integer key stays an integer (a
//!   non-integral value for it is an error), a float key stays a float;
//! - replacing a table, an array, a string or a boolean with a different kind is an error.
//!
//! [`apply`] adds what the schema knows: arrays with defaults are created whole when missing
//! (`initial.offset_m[0]` starts from `[0, 0, 0]`), and the turbulence intensity, which the schema
//! takes in exactly one form, drops the other forms when one is set (setting `w20_kt` on a
//! scenario with `intensity = "light"` replaces the named intensity).

use crate::error::ConfigError;
use crate::scenario::{InitialConfig, VehicleConfig};
use toml::Value;

/// One step of a dotted path.
#[derive(Debug, Clone, PartialEq)]
pub enum PathStep {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

/// Parse a dotted path such as `events[0].mass_scale` into its steps.
pub fn parse_path(key: &str) -> Result<Vec<PathStep>, ConfigError> {
    let bad = |why: &str| ConfigError::new(key, format!("not a valid key path: {why}"));
    if key.is_empty() {
        return Err(bad("empty"));
    }
    let mut steps = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(bad(&format!(
                "`{part}` must start with a key made of letters, digits, '_' or '-'"
            )));
        }
        steps.push(PathStep::Key(name.to_string()));
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .filter(|_| rest.starts_with('['))
                .ok_or_else(|| bad(&format!("malformed index in `{part}`")))?;
            let idx: usize = rest[1..close]
                .parse()
                .map_err(|_| bad(&format!("`{}` is not an array index", &rest[1..close])))?;
            steps.push(PathStep::Index(idx));
            rest = &rest[close + 1..];
        }
    }
    Ok(steps)
}

/// The value at a dotted path (`actuators.time_constant_s`, `events[0].t_s`) of a scenario's
/// TOML value; `None` when the scenario does not write it (the schema's default then holds).
pub fn get_dotted<'a>(root: &'a Value, key: &str) -> Result<Option<&'a Value>, ConfigError> {
    let mut v = root;
    for step in parse_path(key)? {
        let next = match (&step, v) {
            (PathStep::Key(k), Value::Table(t)) => t.get(k),
            (PathStep::Index(i), Value::Array(a)) => a.get(*i),
            _ => None,
        };
        match next {
            Some(n) => v = n,
            None => return Ok(None),
        }
    }
    Ok(Some(v))
}

/// The dotted text of the first `n` steps (for error messages).
fn prefix(steps: &[PathStep]) -> String {
    let mut s = String::new();
    for st in steps {
        match st {
            PathStep::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            PathStep::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// `new`, converted to the kind of `old` where that is lossless; an error naming `key` otherwise.
fn coerce(old: Option<&Value>, new: Value, key: &str) -> Result<Value, ConfigError> {
    let Some(old) = old else { return Ok(new) };
    match (old, new) {
        (Value::Float(_), Value::Integer(n)) => Ok(Value::Float(n as f64)),
        (Value::Integer(_), Value::Float(f)) => {
            if f.is_finite() && f.fract() == 0.0 && f.abs() < 9.0e15 {
                Ok(Value::Integer(f as i64))
            } else {
                Err(ConfigError::new(
                    key,
                    format!("is an integer; cannot set it to {}", crate::error::Num(f)),
                ))
            }
        }
        (o, n) if std::mem::discriminant(o) == std::mem::discriminant(&n) => {
            if matches!(o, Value::Table(_) | Value::Array(_)) {
                Err(ConfigError::new(
                    key,
                    format!("is {}; set one of its elements instead", kind(o)),
                ))
            } else {
                Ok(n)
            }
        }
        (o, n) => Err(ConfigError::new(
            key,
            format!("is {}; cannot set it to {}", kind(o), kind(&n)),
        )),
    }
}

/// An empty container of the kind the next step needs.
fn container_for(next: &PathStep) -> Value {
    match next {
        PathStep::Key(_) => Value::Table(Default::default()),
        PathStep::Index(_) => Value::Array(Vec::new()),
    }
}

/// Set the value at dotted path `key` in `root` (see the module documentation for the rules).
pub fn set_dotted(root: &mut Value, key: &str, value: Value) -> Result<(), ConfigError> {
    set_with_defaults(root, key, value, &|_| None)
}

fn set_with_defaults(
    root: &mut Value,
    key: &str,
    value: Value,
    default_of: &dyn Fn(&str) -> Option<Value>,
) -> Result<(), ConfigError> {
    let steps = parse_path(key)?;
    let mut cur = root;
    for (n, step) in steps.iter().enumerate() {
        let last = n + 1 == steps.len();
        let here = prefix(&steps[..=n]);
        let parent = prefix(&steps[..n]);
        match step {
            PathStep::Key(k) => {
                let Value::Table(t) = cur else {
                    return Err(ConfigError::new(
                        key,
                        format!("`{parent}` is {}, not a table", kind(cur)),
                    ));
                };
                if last {
                    let v = coerce(t.get(k), value, key)?;
                    t.insert(k.clone(), v);
                    return Ok(());
                }
                if !t.contains_key(k) {
                    let fresh = default_of(&here).unwrap_or_else(|| container_for(&steps[n + 1]));
                    t.insert(k.clone(), fresh);
                }
                cur = t.get_mut(k).expect("inserted above");
            }
            PathStep::Index(i) => {
                let Value::Array(a) = cur else {
                    return Err(ConfigError::new(
                        key,
                        format!("`{parent}` is {}, not an array", kind(cur)),
                    ));
                };
                if *i > a.len() || (*i == a.len() && last && !a.is_empty()) {
                    return Err(ConfigError::new(
                        key,
                        format!("`{parent}` has {} element(s); no index {i}", a.len()),
                    ));
                }
                if last {
                    if *i == a.len() {
                        a.push(value);
                    } else {
                        a[*i] = coerce(Some(&a[*i]), value, key)?;
                    }
                    return Ok(());
                }
                if *i == a.len() {
                    a.push(container_for(&steps[n + 1]));
                }
                cur = &mut a[*i];
            }
        }
    }
    unreachable!("a parsed path has at least one step")
}

/// Turbulence intensity keys: the schema takes exactly one of these forms.
const TURBULENCE_FORMS: [(&str, &[&str]); 4] = [
    ("intensity", &["w20_kt", "sigma_m_s", "length_m"]),
    ("w20_kt", &["intensity", "sigma_m_s", "length_m"]),
    ("sigma_m_s", &["intensity", "w20_kt"]),
    ("length_m", &["intensity", "w20_kt"]),
];

/// Default of a schema array that [`apply`] creates whole when a path indexes into it.
fn schema_default(path: &str) -> Option<Value> {
    let arr = |a: [f64; 3]| Some(Value::Array(a.iter().map(|&x| Value::Float(x)).collect()));
    match path {
        "initial.offset_m" => arr(InitialConfig::default().offset_m),
        "airframe.inertia_kg_m2" => arr(VehicleConfig::default().inertia_kg_m2),
        _ => None,
    }
}

/// Set `key` on a scenario's TOML value, with the scenario schema's rules on top of
/// [`set_dotted`]: missing default arrays are created whole, and setting one form of the
/// turbulence intensity removes the other forms.
pub fn apply(root: &mut Value, key: &str, value: Value) -> Result<(), ConfigError> {
    set_with_defaults(root, key, value, &schema_default)?;
    let steps = parse_path(key)?;
    if let [PathStep::Key(w), PathStep::Key(t), PathStep::Key(form)] = steps.as_slice() {
        if w == "wind" && t == "turbulence" {
            if let Some((_, others)) = TURBULENCE_FORMS.iter().find(|(f, _)| f == form) {
                if let Some(Value::Table(turb)) =
                    root.get_mut("wind").and_then(|w| w.get_mut("turbulence"))
                {
                    for o in others.iter() {
                        turb.remove(*o);
                    }
                }
            }
        }
    }
    Ok(())
}

/// Parse the VALUE of a `KEY=VALUE` setting: TOML syntax (`0.05`, `12`, `true`, `"se3"`,
/// `[0.0, 1.0, 0.0]`), or else the bare text as a string (`--set controller.name=se3`).
pub fn parse_value(text: &str) -> Value {
    let text = text.trim();
    match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| Value::String(text.into())),
        Err(_) => Value::String(text.into()),
    }
}

/// Split `KEY=VALUE` and apply it with [`apply`].
pub fn apply_setting(root: &mut Value, setting: &str) -> Result<(), ConfigError> {
    let (key, value) = setting.split_once('=').ok_or_else(|| {
        ConfigError::new(
            setting,
            "expected KEY=VALUE (e.g. plant.cd=0.05 or events[0].mass_scale=1.3)",
        )
    })?;
    let key = key.trim();
    let parsed = parse_value(value);
    // A number no `f64` holds (`1e400`) is not TOML, so it would read as the string
    // `"1e400"`: refused as the number it was meant to be.
    if let Value::String(text) = &parsed {
        let digits = text.chars().any(|c| c.is_ascii_digit());
        if digits
            && text
                .replace('_', "")
                .parse::<f64>()
                .is_ok_and(|v| !v.is_finite())
        {
            return Err(crate::error::out_of_range(key, text));
        }
    }
    apply(root, key, parsed)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(text: &str) -> Value {
        Value::Table(toml::from_str(text).unwrap())
    }

    #[test]
    fn paths_parse_keys_and_indices() {
        assert_eq!(
            parse_path("events[0].mass_scale").unwrap(),
            vec![
                PathStep::Key("events".into()),
                PathStep::Index(0),
                PathStep::Key("mass_scale".into())
            ]
        );
        assert_eq!(parse_path("a.b[1][2]").unwrap().len(), 4);
        for bad in ["", "a..b", "a[x]", "a[1", "[0]", "a b"] {
            let e = parse_path(bad).unwrap_err();
            assert_eq!(e.field, bad);
        }
    }

    #[test]
    fn nested_tables_are_set_and_floats_stay_floats() {
        let mut v = doc("[plant]\ncd = 0.05\nsubsteps = 10\n");
        set_dotted(&mut v, "plant.cd", Value::Integer(1)).unwrap();
        assert_eq!(v["plant"]["cd"], Value::Float(1.0));
        set_dotted(&mut v, "plant.substeps", Value::Float(5.0)).unwrap();
        assert_eq!(v["plant"]["substeps"], Value::Integer(5));
    }

    #[test]
    fn missing_tables_are_created() {
        let mut v = doc("[wind]\n");
        set_dotted(&mut v, "wind.turbulence.w20_kt", Value::Float(20.0)).unwrap();
        assert_eq!(v["wind"]["turbulence"]["w20_kt"], Value::Float(20.0));
        set_dotted(&mut v, "sensors.position_std_m", Value::Float(0.01)).unwrap();
        assert_eq!(v["sensors"]["position_std_m"], Value::Float(0.01));
    }

    #[test]
    fn array_elements_are_set_and_the_next_one_appended() {
        let mut v = doc("[[events]]\nt_s = 1.0\nmass_scale = 1.25\n");
        set_dotted(&mut v, "events[0].mass_scale", Value::Float(1.5)).unwrap();
        assert_eq!(v["events"][0]["mass_scale"], Value::Float(1.5));
        set_dotted(&mut v, "events[1].t_s", Value::Float(3.0)).unwrap();
        assert_eq!(v["events"][1]["t_s"], Value::Float(3.0));
        let e = set_dotted(&mut v, "events[5].t_s", Value::Float(3.0)).unwrap_err();
        assert_eq!(e.field, "events[5].t_s");
        assert!(e.reason.contains("2 element(s)"), "{e}");
        // Indexing into a fixed array: in range only.
        let mut v = doc("[initial]\noffset_m = [0.0, 0.0, 0.0]\n");
        set_dotted(&mut v, "initial.offset_m[2]", Value::Float(0.5)).unwrap();
        assert_eq!(v["initial"]["offset_m"][2], Value::Float(0.5));
        assert!(set_dotted(&mut v, "initial.offset_m[3]", Value::Float(0.5)).is_err());
    }

    #[test]
    fn type_errors_name_the_key() {
        let mut v = doc("[plant]\ncd = 0.05\nsubsteps = 10\ndrag = true\n");
        let e = set_dotted(&mut v, "plant.substeps", Value::Float(2.5)).unwrap_err();
        assert_eq!(e.field, "plant.substeps");
        assert!(e.reason.contains("integer"), "{e}");
        let e = set_dotted(&mut v, "plant.drag", Value::Float(1.0)).unwrap_err();
        assert!(e.reason.contains("boolean"), "{e}");
        let e = set_dotted(&mut v, "plant", Value::Float(1.0)).unwrap_err();
        assert!(e.reason.contains("table"), "{e}");
        let e = set_dotted(&mut v, "plant.cd.x", Value::Float(1.0)).unwrap_err();
        assert_eq!(e.field, "plant.cd.x");
        assert!(
            e.reason.contains("`plant.cd` is a number, not a table"),
            "{e}"
        );
        let e = set_dotted(&mut v, "plant[0]", Value::Float(1.0)).unwrap_err();
        assert!(e.reason.contains("not an array"), "{e}");
    }

    #[test]
    fn apply_knows_default_arrays_and_turbulence_forms() {
        let mut v = doc("name = \"x\"\n[wind.turbulence]\nintensity = \"light\"\n");
        apply(&mut v, "initial.offset_m[1]", Value::Float(0.3)).unwrap();
        assert_eq!(
            v["initial"]["offset_m"],
            Value::Array(vec![
                Value::Float(0.0),
                Value::Float(0.3),
                Value::Float(0.0)
            ])
        );
        apply(&mut v, "wind.turbulence.w20_kt", Value::Float(22.0)).unwrap();
        let turb = v["wind"]["turbulence"].as_table().unwrap();
        assert!(!turb.contains_key("intensity"));
        assert_eq!(turb["w20_kt"], Value::Float(22.0));
    }

    #[test]
    fn values_parse_as_toml_or_text() {
        assert_eq!(parse_value("0.05"), Value::Float(0.05));
        assert_eq!(parse_value("12"), Value::Integer(12));
        assert_eq!(parse_value("true"), Value::Boolean(true));
        assert_eq!(parse_value("se3"), Value::String("se3".into()));
        assert_eq!(parse_value("\"se3\""), Value::String("se3".into()));
        // The shortest round-trip text of an f64 reads back to the same bits.
        let x = 0.012_345_678_901_234_567_f64;
        assert_eq!(parse_value(&format!("{x:?}")), Value::Float(x));
        assert!(apply_setting(&mut doc(""), "plant.cd").is_err());
    }
}
