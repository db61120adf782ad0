//! `[controller.se3_tuned]`: the keys of `se3-tuned` (`neuroquad_core::se3_tuned`): the pole
//! targets and limits `[controller.se3]` has, under the same names, over the tuned defaults,
//! plus its additions (a separate yaw bandwidth, the feed-forward, anti-windup and actuator
//! options). Every key is optional; a missing one keeps
//! `Se3TunedDesign::DEFAULT` (the gains `neuroquad tune` found).
//!
//! ```toml
//! [controller.se3_tuned]
//! pos_wn_rad_s = 8.0               # the [controller.se3] keys, same meaning
//! yaw_wn_rad_s = 8.0               # yaw bandwidth (att_wn_rad_s: roll and pitch)
//! position_error_limit_m = 0.2     # the P term's error limit; inf: none
//! attitude_rate_limit_rad_s = 6.0  # the attitude loop's rate request limit; inf: none
//! jerk_feedforward = true          # Omega_d from the reference jerk
//! snap_feedforward = true          # Omega_d' from the reference snap
//! force_derivative_feedback = false
//! antiwindup_tracking_s = 0.5      # back-calculation time constant; inf: none
//! delay_predictor = true           # law on the state predicted over the believed delay
//! predictor_integral = true        # the prediction includes the integrator's force
//! lag_inversion = 0.5              # share of the one-period inversion of the believed lag
//! ```
//!
//! Ranges: the `[controller.se3]` keys as there; `yaw_wn_rad_s` (0, 1000];
//! `position_error_limit_m`, `attitude_rate_limit_rad_s`, `antiwindup_tracking_s` (0, inf]
//! (`inf` switches the limit off); `lag_inversion` [0, 1]. The lap learner is the sub-table
//! `[controller.se3_tuned.repeat]` ([`super::config::RepeatTable`], as for the neural family).
//!
//! What the controller believes about its actuators (rotor time constant, delay) is not a key
//! of this table: it is the scenario's model of the vehicle (`[controller.model]`).

use super::config::{RepeatTable, Se3Table};
use crate::error::{above, positive, ConfigError};
use neuroquad_core::params::Params;
use neuroquad_core::se3_tuned::Se3TunedDesign;
use serde::Deserialize;

/// `[controller.se3_tuned]`. The first nine keys are [`Se3Table`]'s.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Se3TunedTable {
    /// Natural frequency of the position loop, rad/s, > 0.
    pub pos_wn_rad_s: Option<f64>,
    /// Damping ratio of the position loop, > 0.
    pub pos_zeta: Option<f64>,
    /// Real pole of the position integrator, rad/s, >= 0 (0: no integrator).
    pub pos_wi_rad_s: Option<f64>,
    /// Natural frequency of the attitude loop, rad/s, > 0 (the sampled loop must stay stable).
    pub att_wn_rad_s: Option<f64>,
    /// Damping ratio of the attitude loop, > 0.
    pub att_zeta: Option<f64>,
    /// Largest commanded tilt, degrees, in (0, 90).
    pub max_tilt_deg: Option<f64>,
    /// Integrator input limit, m, >= 0.
    pub integral_error_limit_m: Option<f64>,
    /// Integrator output limit as a fraction of `m g`, >= 0.
    pub integral_force_fraction: Option<f64>,
    /// Lift floor as a fraction of `m g`, in (0, 1).
    pub min_lift_fraction: Option<f64>,
    /// Natural frequency of the yaw axis, rad/s, > 0 (`att_wn_rad_s` sets roll and pitch).
    pub yaw_wn_rad_s: Option<f64>,
    /// Largest position error the proportional term acts on, m, > 0 (`inf`: none).
    pub position_error_limit_m: Option<f64>,
    /// Largest body rate the attitude error asks for, rad/s, > 0 (`inf`: none).
    pub attitude_rate_limit_rad_s: Option<f64>,
    /// Feed the reference jerk forward into the desired body rate.
    pub jerk_feedforward: Option<bool>,
    /// Feed the reference snap forward into the desired angular acceleration.
    pub snap_feedforward: Option<bool>,
    /// Lee's derivative of the feedback terms in the desired rate.
    pub force_derivative_feedback: Option<bool>,
    /// Back-calculation time constant of the anti-windup, s, > 0 (`inf`: none).
    pub antiwindup_tracking_s: Option<f64>,
    /// Evaluate the law on the state predicted over the believed delay.
    pub delay_predictor: Option<bool>,
    /// Include the integrator's force in the prediction.
    pub predictor_integral: Option<bool>,
    /// Share of the one-period lag inversion, in [0, 1].
    pub lag_inversion: Option<f64>,
    /// The lap learner (`[controller.se3_tuned.repeat]`, off unless `period_s` is set).
    pub repeat: RepeatTable,
}

impl Se3TunedTable {
    /// The pole keys, as an `[controller.se3]` table.
    fn poles(&self) -> Se3Table {
        Se3Table {
            pos_wn_rad_s: self.pos_wn_rad_s,
            pos_zeta: self.pos_zeta,
            pos_wi_rad_s: self.pos_wi_rad_s,
            att_wn_rad_s: self.att_wn_rad_s,
            att_zeta: self.att_zeta,
            max_tilt_deg: self.max_tilt_deg,
            integral_error_limit_m: self.integral_error_limit_m,
            integral_force_fraction: self.integral_force_fraction,
            min_lift_fraction: self.min_lift_fraction,
        }
    }

    /// The design: [`Se3TunedDesign::DEFAULT`] with this table's keys on top.
    pub fn design(&self) -> Se3TunedDesign {
        let d = Se3TunedDesign::DEFAULT;
        Se3TunedDesign {
            poles: self.poles().design_over(d.poles),
            yaw_wn: self.yaw_wn_rad_s.unwrap_or(d.yaw_wn),
            position_error_limit: self
                .position_error_limit_m
                .unwrap_or(d.position_error_limit),
            attitude_rate_limit: self
                .attitude_rate_limit_rad_s
                .unwrap_or(d.attitude_rate_limit),
            jerk_feedforward: self.jerk_feedforward.unwrap_or(d.jerk_feedforward),
            snap_feedforward: self.snap_feedforward.unwrap_or(d.snap_feedforward),
            force_derivative_feedback: self
                .force_derivative_feedback
                .unwrap_or(d.force_derivative_feedback),
            antiwindup_tracking_s: self
                .antiwindup_tracking_s
                .unwrap_or(d.antiwindup_tracking_s),
            delay_predictor: self.delay_predictor.unwrap_or(d.delay_predictor),
            predictor_integral: self.predictor_integral.unwrap_or(d.predictor_integral),
            lag_inversion: self.lag_inversion.unwrap_or(d.lag_inversion),
            repeat: self.repeat.config(d.repeat),
        }
    }

    /// Check every key that is set (the pole keys as `[controller.se3]` checks them, over the
    /// tuned poles); errors name the key relative to the table.
    pub fn validate(&self, params: &Params) -> Result<(), ConfigError> {
        self.poles()
            .validate_over(params, Se3TunedDesign::DEFAULT.poles)?;
        if let Some(v) = self.yaw_wn_rad_s {
            above("yaw_wn_rad_s", v, 0.0, 1000.0)?;
        }
        for (key, v) in [
            ("position_error_limit_m", self.position_error_limit_m),
            ("attitude_rate_limit_rad_s", self.attitude_rate_limit_rad_s),
        ] {
            // `inf` is allowed: no limit.
            if let Some(v) = v.filter(|v| v.is_nan() || *v <= 0.0) {
                positive(key, v)?;
            }
        }
        if let Some(v) = self.antiwindup_tracking_s {
            // `inf` is allowed: it turns the back-calculation off.
            if v.is_nan() || v <= 0.0 {
                positive("antiwindup_tracking_s", v)?;
            }
        }
        if let Some(v) = self.lag_inversion {
            if !(0.0..=1.0).contains(&v) {
                return Err(ConfigError::new(
                    "lag_inversion",
                    format!("must lie in [0, 1] (a share of the one-period inversion; got {v})"),
                ));
            }
        }
        self.repeat.validate().map_err(|e| e.within("repeat"))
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
        t.validate(&QBALL_X4).unwrap();
        let bad = Se3TunedTable {
            lag_inversion: Some(1.5),
            ..Default::default()
        };
        assert_eq!(bad.validate(&QBALL_X4).unwrap_err().field, "lag_inversion");
        let bad = Se3TunedTable {
            antiwindup_tracking_s: Some(-1.0),
            ..Default::default()
        };
        assert_eq!(
            bad.validate(&QBALL_X4).unwrap_err().field,
            "antiwindup_tracking_s"
        );
        let inf = Se3TunedTable {
            antiwindup_tracking_s: Some(f64::INFINITY),
            ..Default::default()
        };
        inf.validate(&QBALL_X4).unwrap();
        let hot = Se3TunedTable {
            att_wn_rad_s: Some(150.0),
            ..Default::default()
        };
        assert_eq!(hot.validate(&QBALL_X4).unwrap_err().field, "att_wn_rad_s");
    }
}
