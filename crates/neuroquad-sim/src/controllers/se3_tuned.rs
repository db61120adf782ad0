//! `[controller.se3_tuned]`: the keys of `se3-tuned` (the rows of
//! `neuroquad_core::se3_tuned::OPTIONS`): the pole targets and limits `[controller.se3]` has,
//! under the same names, over the tuned defaults, plus its additions (a separate yaw
//! bandwidth, the feed-forward, anti-windup and actuator options) and the lap learner
//! (`[controller.se3_tuned.lap_learner]`). Every key is optional; a missing one keeps
//! `Se3TunedDesign::DEFAULT` (the gains `neuroquad tune` found, `tunes/se3_tuned.record.json`).
//!
//! ```toml
//! [controller.se3_tuned]
//! pos_wn_rad_s = 8.0               # the [controller.se3] keys, same meaning
//! yaw_wn_rad_s = 8.0               # yaw bandwidth (att_wn_rad_s: roll and pitch)
//! position_error_limit_m = 0.2     # the P term's error limit; inf: none
//! delay_predictor = true           # law on the state predicted over the believed delay
//! lag_inversion = 0.5              # share of the one-period inversion of the believed lag
//! ```
//!
//! What the controller believes about its actuators (rotor time constant, delay) is not a key
//! of this table: it is the scenario's model of the vehicle (`[controller.model]`).

use super::config::attitude_stable;
use super::options::{Declared, OptionTable};
use crate::error::ConfigError;
use neuroquad_core::options::OptionDef;
use neuroquad_core::params::Params;
use neuroquad_core::se3_tuned::{Se3TunedDesign, OPTIONS};

impl Declared for Se3TunedDesign {
    const ROWS: &'static [OptionDef<Self>] = &OPTIONS;
    const RENAMED: &'static [(&'static str, &'static str)] = &[(
        "repeat",
        "write lap_learner (with lap_learner.enabled = true)",
    )];
}

/// `[controller.se3_tuned]`.
pub type Se3TunedTable = OptionTable<Se3TunedDesign>;

impl OptionTable<Se3TunedDesign> {
    /// The design: [`Se3TunedDesign::DEFAULT`] with this table's keys on top.
    pub fn design(&self) -> Se3TunedDesign {
        self.apply(Se3TunedDesign::DEFAULT)
    }

    /// Check every key that is set, and that the sampled attitude loop of the resulting gains
    /// is stable; errors name the key relative to the table.
    pub fn validate_for(&self, params: &Params) -> Result<(), ConfigError> {
        self.validate()?;
        let wn = self.get("att_wn_rad_s").is_some();
        let zeta = self.get("att_zeta").is_some();
        attitude_stable(params, &self.design().poles, wn, zeta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use neuroquad_core::params::QBALL_X4;

    #[test]
    fn an_empty_table_is_the_core_default_and_bad_keys_are_named() {
        let t = Se3TunedTable::default();
        assert_eq!(t.design(), Se3TunedDesign::DEFAULT);
        t.validate_for(&QBALL_X4).unwrap();
        let field = |text: &str| {
            Se3TunedTable::from_toml(text)
                .unwrap()
                .validate_for(&QBALL_X4)
                .unwrap_err()
                .field
        };
        assert_eq!(field("lag_inversion = 1.5"), "lag_inversion");
        assert_eq!(
            field("antiwindup_tracking_s = -1.0"),
            "antiwindup_tracking_s"
        );
        assert_eq!(field("att_wn_rad_s = 150.0"), "att_wn_rad_s");
        assert_eq!(field("[repeat]\nperiod_s = 3.6"), "repeat");
        Se3TunedTable::from_toml("antiwindup_tracking_s = inf")
            .unwrap()
            .validate_for(&QBALL_X4)
            .unwrap();
    }
}
