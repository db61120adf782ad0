//! `[controller.indi]`: the keys of `indi` (the rows of `neuroquad_core::indi::OPTIONS`), every
//! one optional over the tuned defaults (`IndiDesign::DEFAULT`, found by
//! `neuroquad tune --spec tunes/indi.toml`).
//!
//! ```toml
//! [controller.indi]
//! pos_wn_rad_s = 3.0               # position loop natural frequency
//! att_wn_rad_s = 16.0              # roll/pitch attitude loop natural frequency
//! filter_hz = 8.0                  # low-pass cut-off on measurement and command
//! lag_inversion = 0.5              # share of the one-period inversion of the believed lag
//! delay_predictor = true           # laws on the state predicted over the believed delay
//! ```
//!
//! `filter_hz` must also stay below the Nyquist frequency of the control rate (`0.5 / Ts`).
//! What `indi` believes about its actuators is the scenario's `[controller.model]`, as for
//! `se3-tuned`.

use super::options::{Declared, OptionTable};
use crate::error::ConfigError;
use neuroquad_core::indi::{IndiDesign, OPTIONS};
use neuroquad_core::options::OptionDef;
use neuroquad_core::params::Params;

impl Declared for IndiDesign {
    const ROWS: &'static [OptionDef<Self>] = &OPTIONS;
    const RENAMED: &'static [(&'static str, &'static str)] = &[];
}

/// `[controller.indi]`.
pub type IndiTable = OptionTable<IndiDesign>;

impl OptionTable<IndiDesign> {
    /// The design: [`IndiDesign::DEFAULT`] with this table's keys on top.
    pub fn design(&self) -> IndiDesign {
        self.apply(IndiDesign::DEFAULT)
    }

    /// Check every key that is set, and the filter against the control rate; errors name the
    /// key relative to the table.
    pub fn validate_for(&self, params: &Params) -> Result<(), ConfigError> {
        self.validate()?;
        let nyquist = 0.5 / params.ts;
        let hz = self.design().filter_hz;
        if hz >= nyquist {
            return Err(ConfigError::new(
                "filter_hz",
                format!(
                    "{hz} Hz is at or above the control rate's Nyquist frequency ({nyquist} Hz)"
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use neuroquad_core::params::QBALL_X4;

    #[test]
    fn an_empty_table_is_the_core_default_and_bad_keys_are_named() {
        let t = IndiTable::default();
        assert_eq!(t.design(), IndiDesign::DEFAULT);
        t.validate_for(&QBALL_X4).unwrap();
        let field = |text: &str| {
            IndiTable::from_toml(text)
                .unwrap()
                .validate_for(&QBALL_X4)
                .unwrap_err()
                .field
        };
        assert_eq!(field("filter_hz = 30.0"), "filter_hz");
        assert_eq!(field("lag_inversion = -0.1"), "lag_inversion");
    }
}
