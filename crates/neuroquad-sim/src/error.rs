//! Errors of the simulator. Every configuration error names the field (a dotted path such as
//! `wind.turbulence.w20_kt`) and the reason, so a user can fix the file without reading code.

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
