//! Errors of the simulator. Every configuration error names the field (a dotted path such as
//! `wind.turbulence.w20_kt`) and the reason, so a user can fix the file without reading code.
//!
//! The checks a section's `validate` uses: [`finite`], [`positive`], [`non_negative`] and,
//! for every numeric key, its documented range with [`in_range`] (`[lo, hi]`) or [`above`]
//! (`(lo, hi]`); [`count`] for integers that drive a loop or an allocation; [`each`] for
//! arrays. A section validates its keys relative to itself (`cd`, `gusts[1].start_s`) and the
//! scenario prefixes the section with [`ConfigError::within`]; a new section (like the
//! sensors, actuators, estimator) adds its `validate` to [`Scenario::validate`] and lists its
//! ranges in its docs and the schema doc of `scenario.rs`.
//!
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

/// Check `lo <= v <= hi` (and finite), naming the field and its documented range. Every
/// numeric key of a scenario goes through this or [`above`]: a value that is finite but absurd
/// (`1e300` m) is refused before any work, never flown.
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
