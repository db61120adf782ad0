//! A `[controller.*]` table read against its controller's declared options
//! (`neuroquad_core::options`): the keys the scenario wrote, each parsed by its row's kind,
//! checked against its row's range and applied over a preset, so a key the scenario writes wins
//! over the preset's value.
//!
//! What the table accepts is exactly its core rows: a feature beyond the core law is a sub-table
//! (`[controller.neural_smc.lag_compensation]`, `enabled = true`, `share = 0.9`); a per-axis
//! value is one number or three; a flag is `true` or `false`; a choice is one of its names. An
//! unknown key is an error listing the table's keys, a renamed key an error naming the new one.

use crate::error::ConfigError;
use neuroquad_core::options::{self, Kind, OptionDef, OptionError, Refusal};
use serde::{Deserialize, Deserializer};
use std::marker::PhantomData;
use toml::Value;

/// A controller configuration with declared options.
pub trait Declared: Sized + 'static {
    /// Its rows.
    const ROWS: &'static [OptionDef<Self>];
    /// Keys it no longer has, each with the key (or what) that replaces it.
    const RENAMED: &'static [(&'static str, &'static str)];
}

/// One key the scenario wrote: its row and its value(s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Written {
    /// The row's index in [`Declared::ROWS`].
    pub row: usize,
    /// The values (one per element; a scalar written for a per-axis key fills all three).
    pub values: [f64; 3],
}

/// A controller's table as the scenario wrote it (kept as TOML until checked, so every error
/// names the key as written).
#[derive(Debug, Clone, PartialEq)]
pub struct OptionTable<C> {
    raw: toml::Table,
    _c: PhantomData<fn() -> C>,
}

impl<C> Default for OptionTable<C> {
    fn default() -> Self {
        OptionTable {
            raw: toml::Table::new(),
            _c: PhantomData,
        }
    }
}

impl<'de, C> Deserialize<'de> for OptionTable<C> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(OptionTable {
            raw: toml::Table::deserialize(d)?,
            _c: PhantomData,
        })
    }
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(f) => Some(*f),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// `e`'s message, with every key it names relative to the table.
pub fn refusal_text(e: &OptionError, prefix: &str) -> String {
    match e.refusal {
        Refusal::Needs(keys) => {
            let keys: Vec<String> = keys.iter().map(|k| format!("{prefix}{k} = true")).collect();
            format!("needs {} (it is false)", keys.join(" or "))
        }
        Refusal::Inconsistent(why) => format!("{why} (got {})", e.value),
        r => format!("{r} (got {})", e.value),
    }
}

impl<C: Declared> OptionTable<C> {
    /// A table from TOML text (for tests and front ends).
    pub fn from_toml(text: &str) -> Result<Self, toml::de::Error> {
        Ok(OptionTable {
            raw: toml::from_str(text)?,
            _c: PhantomData,
        })
    }

    /// Whether the scenario wrote no key.
    pub fn is_empty(&self) -> bool {
        self.raw.is_empty()
    }

    /// The keys the scenario wrote, parsed and checked; errors name the key relative to the
    /// table (`k1[2]`, `lag_compensation.share`).
    pub fn written(&self) -> Result<Vec<Written>, ConfigError> {
        let mut out = Vec::new();
        for (k, v) in &self.raw {
            match v {
                Value::Table(sub) if is_group::<C>(k) => {
                    for (s, v) in sub {
                        let key = format!("{k}.{s}");
                        out.push(parse::<C>(&key, v)?);
                    }
                }
                _ => out.push(parse::<C>(k, v)?),
            }
        }
        Ok(out)
    }

    /// Check every key that is set; errors name it relative to the table.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.written().map(|_| ())
    }

    /// `base` (a preset) with this table's keys on top. Keys that do not parse are skipped:
    /// [`OptionTable::validate`] refuses them before anything is built.
    pub fn apply(&self, mut base: C) -> C {
        for w in self.written().unwrap_or_default() {
            let def = &C::ROWS[w.row];
            for (i, v) in w.values.iter().enumerate().take(def.len) {
                (def.set)(&mut base, i, *v);
            }
        }
        base
    }

    /// The value the scenario wrote for `key` (element 0), if it wrote it.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.written()
            .ok()?
            .into_iter()
            .find(|w| C::ROWS[w.row].key == key)
            .map(|w| w.values[0])
    }

    /// A key the scenario wrote for a feature that is off in `resolved` without the scenario
    /// saying so (it would do nothing; a feature the scenario turns off with its `enabled =
    /// false` keeps its keys, so an ablation can turn a written feature off): the first such
    /// key and its feature's `enabled` key.
    pub fn unread(&self, resolved: &C) -> Option<(&'static str, String)> {
        let written = self.written().ok()?;
        for w in &written {
            let def = &C::ROWS[w.row];
            if def.is_enabled_flag() {
                continue;
            }
            if let Some(group) = def.group() {
                let said = written.iter().any(|o| {
                    let d = &C::ROWS[o.row];
                    d.is_enabled_flag() && d.group() == Some(group)
                });
                if !said && !options::group_on(C::ROWS, resolved, Some(group)) {
                    return Some((def.key, format!("{group}.enabled")));
                }
            }
        }
        None
    }
}

/// Whether `k` is a feature group of `C` (some row's key starts with `k.`).
fn is_group<C: Declared>(k: &str) -> bool {
    C::ROWS.iter().any(|d| d.group().is_some_and(|g| g == k))
}

fn parse<C: Declared>(key: &str, v: &Value) -> Result<Written, ConfigError> {
    let Some(row) = C::ROWS.iter().position(|d| d.key == key) else {
        if let Some((_, new)) = C::RENAMED.iter().find(|(old, _)| *old == key) {
            return Err(ConfigError::new(key, format!("is no longer a key: {new}")));
        }
        if is_group::<C>(key) {
            return Err(ConfigError::new(
                key,
                format!(
                    "is a feature's table, not {}: write {key}.enabled = true or false",
                    kind_of(v)
                ),
            ));
        }
        let known: Vec<&str> = C::ROWS.iter().map(|d| d.key).collect();
        return Err(ConfigError::new(
            key,
            format!("unknown key (known: {})", known.join(", ")),
        ));
    };
    let def = &C::ROWS[row];
    let bad = |what: &str| ConfigError::new(key, format!("must be {what}, not {}", kind_of(v)));
    let value = |v: &Value, index: Option<usize>| -> Result<f64, ConfigError> {
        let name = match index {
            Some(i) => format!("{key}[{i}]"),
            None => key.to_string(),
        };
        let x = match (def.kind, v) {
            (Kind::Flag, Value::Boolean(b)) => *b as u8 as f64,
            (Kind::Flag, _) => return Err(bad("true or false")),
            (Kind::Choice(names), Value::String(s)) => match names.iter().position(|n| n == s) {
                Some(i) => i as f64,
                None => {
                    let names: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
                    return Err(ConfigError::new(
                        name,
                        format!("must be one of {} (got \"{s}\")", names.join(", ")),
                    ));
                }
            },
            (Kind::Choice(_), _) => return Err(bad("a string")),
            (Kind::Real | Kind::Count, v) => number(v).ok_or_else(|| bad("a number"))?,
        };
        options::check(def, index, x).map_err(|e| ConfigError::new(name, refusal_text(&e, "")))?;
        Ok(x)
    };
    let values = match (def.len, v) {
        (3, Value::Array(a)) => {
            if a.len() != 3 {
                return Err(ConfigError::new(
                    key,
                    format!("must be one number or an array of three (got {})", a.len()),
                ));
            }
            [
                value(&a[0], Some(0))?,
                value(&a[1], Some(1))?,
                value(&a[2], Some(2))?,
            ]
        }
        _ => [value(v, None)?; 3],
    };
    Ok(Written { row, values })
}

#[cfg(test)]
mod tests {
    use super::*;
    use neuroquad_core::neural::NeuralSmcConfig;

    fn table(text: &str) -> OptionTable<NeuralSmcConfig> {
        OptionTable::from_toml(text).unwrap()
    }

    #[test]
    fn keys_parse_by_kind_and_errors_name_them() {
        let t = table("k1 = [0.8, 0.8, 0.7]\nstructure = \"literal\"\n[lag_compensation]\nenabled = true\nshare = 0.5");
        let c = t.apply(NeuralSmcConfig::default());
        assert_eq!(c.gains.k1, [0.8, 0.8, 0.7]);
        assert!(c.lag_compensation);
        assert_eq!(c.lag_inversion_share, 0.5);
        assert_eq!(c.structure, neuroquad_core::rhonn::Structure::Literal);
        let e = |text: &str| table(text).validate().unwrap_err();
        assert_eq!(e("k1 = [0.8, 0.8, 1.0]").field, "k1[2]");
        assert_eq!(e("lag_compensation = false").field, "lag_compensation");
        assert!(e("lag_compensation = false")
            .reason
            .contains("lag_compensation.enabled"));
        // Written off beside its keys: an ablation of a written feature.
        let off = table("[lag_compensation]\nenabled = false\nshare = 0.5");
        off.validate().unwrap();
        assert_eq!(off.unread(&off.config()), None);
        // Written without turning the feature on, over a preset that has it off: unread.
        let unread = table("[lag_compensation]\nshare = 0.5");
        assert_eq!(
            unread.unread(&unread.config()),
            Some((
                "lag_compensation.share",
                "lag_compensation.enabled".to_string()
            ))
        );
        assert_eq!(e("structure = \"other\"").field, "structure");
        assert_eq!(e("nope = 1").field, "nope");
    }
}
