//! Errors of the simulator. Every configuration error names the field (a dotted path such as
//! `wind.turbulence.w20_kt`) and the reason, so a user can fix the file without reading code.
//!
//! A scenario key's range is declared once, in [`scenario::KEYS`], and a section's `validate`
//! checks it with [`scenario::keys::check`]; the checks here ([`finite`], [`positive`],
//! [`non_negative`], [`in_range`], [`above`], [`count`], [`each`]) serve the other inputs (the
//! task's and the sweep's arguments). A section validates its keys relative to itself (`cd`,
//! `gusts[1].start_s`) and the scenario prefixes the section with [`ConfigError::within`]; a
//! new section adds its keys to `KEYS` and its `validate` to [`Scenario::validate`].
//!
//! [`scenario::KEYS`]: crate::scenario::KEYS
//! [`scenario::keys::check`]: crate::scenario::keys::check
//! [`Scenario::validate`]: crate::scenario::Scenario::validate

use thiserror::Error;

mod toml_key;

/// A scenario, plant, wind or trajectory setting that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {reason}")]
pub struct ConfigError {
    /// Dotted path of the offending field.
    pub field: String,
    /// What is wrong with it.
    pub reason: String,
}

impl ConfigError {
    /// Build an error for `field`.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        ConfigError {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Prefix the field path with a parent section (`plant` + `cd` -> `plant.cd`).
    pub fn within(mut self, parent: &str) -> Self {
        self.field = format!("{parent}.{}", self.field);
        self
    }
}

/// A number as a message shows it: as written for everyday magnitudes (`0.05`, `200000`), in
/// exponent form outside them (`1e300`, `2.5e-9`), never hundreds of digits. The bounds of
/// the plain form are where `{}` of an `f64` stops being short.
#[derive(Debug, Clone, Copy)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// What to say of a number written in a file or a `--set` that no `f64` holds (`1e400`, whose
/// magnitude is beyond the largest float, about 1.8e308), named by `key`.
pub fn out_of_range(key: &str, written: &str) -> ConfigError {
    ConfigError::new(key, format!("`{written}` {OUT_OF_RANGE}"))
}

/// Why a number no `f64` holds is refused.
const OUT_OF_RANGE: &str =
    "is out of range: not a finite number (a number's magnitude must be at most about 1.8e308)";

/// The message of a TOML syntax error in `text`: the parser's, except for a number no `f64`
/// holds ([`toml_number_error`]).
pub fn toml_message(text: &str, e: &toml::de::Error) -> String {
    toml_number_error(text, e)
        .map_or_else(|| e.to_string().trim_end().to_string(), |c| c.to_string())
}

/// A TOML syntax error in `text` that is a number no `f64` holds (the parser says only
/// "invalid floating-point number"), as [`out_of_range`] says it: named by the full dotted key
/// the value has in the file (its table's header, then its key, within any inline tables and
/// arrays: `actuators.time_constant_s`, `events[1].t_s`, `gains[2]`), with its line. `None` for
/// any other error.
pub fn toml_number_error(text: &str, e: &toml::de::Error) -> Option<ConfigError> {
    let span = e.span()?;
    if !e.message().contains("floating-point") || !text.is_char_boundary(span.start) {
        return None;
    }
    let line_start = text[..span.start].rfind('\n').map_or(0, |i| i + 1);
    let token: String = text[span.start..]
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.' | '_'))
        .collect();
    let is_big = token
        .replace('_', "")
        .parse::<f64>()
        .is_ok_and(|v| v.is_infinite());
    let key = toml_key::key_at(text, span.start).filter(|_| is_big)?;
    let number = text[..line_start].lines().count() + 1;
    Some(ConfigError::new(
        key,
        format!("`{token}` (line {number}) {OUT_OF_RANGE}"),
    ))
}

/// Check that a number is finite, naming the field if it is not.
pub fn finite(field: &str, v: f64) -> Result<f64, ConfigError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ConfigError::new(field, "must be a finite number"))
    }
}

/// Check that a number is finite and strictly positive.
pub fn positive(field: &str, v: f64) -> Result<f64, ConfigError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ConfigError::new(
            field,
            format!("must be greater than zero (got {})", Num(v)),
        ))
    }
}

/// Check that a number is finite and not negative.
pub fn non_negative(field: &str, v: f64) -> Result<f64, ConfigError> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(ConfigError::new(
            field,
            format!("must not be negative (got {})", Num(v)),
        ))
    }
}

/// Check `lo <= v <= hi` (and finite), naming the field and its range: a value that is finite
/// but absurd (`1e300` m) is refused before any work, never flown.
pub fn in_range(field: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ConfigError> {
    finite(field, v)?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(ConfigError::new(
            field,
            format!("must lie in [{}, {}] (got {})", Num(lo), Num(hi), Num(v)),
        ))
    }
}

/// Check `lo < v <= hi` (and finite): a strictly positive quantity with an upper bound.
pub fn above(field: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ConfigError> {
    finite(field, v)?;
    if v > lo && v <= hi {
        Ok(v)
    } else {
        Err(ConfigError::new(
            field,
            format!("must lie in ({}, {}] (got {})", Num(lo), Num(hi), Num(v)),
        ))
    }
}

/// Check a count that drives a loop or an allocation: `lo <= n <= hi`.
pub fn count(field: &str, n: usize, lo: usize, hi: usize) -> Result<usize, ConfigError> {
    if (lo..=hi).contains(&n) {
        Ok(n)
    } else {
        Err(ConfigError::new(
            field,
            format!("must be between {lo} and {hi} (got {n})"),
        ))
    }
}

/// Check each element of an array with `check`, naming `field[i]`.
pub fn each(
    field: &str,
    v: &[f64],
    check: impl Fn(&str, f64) -> Result<f64, ConfigError>,
) -> Result<(), ConfigError> {
    for (i, x) in v.iter().enumerate() {
        check(&format!("{field}[{i}]"), *x)?;
    }
    Ok(())
}
