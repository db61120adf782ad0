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
            format!("must be greater than zero (got {v})"),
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
            format!("must not be negative (got {v})"),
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
            format!("must lie in [{lo}, {hi}] (got {v})"),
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
            format!("must lie in ({lo}, {hi}] (got {v})"),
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
