//! `[controller.indi]`: the keys of `indi` (`neuroquad_core::indi`), every one optional over
//! the tuned defaults (`IndiDesign::DEFAULT`, found by `neuroquad tune --spec tunes/indi.toml`).
//!
//! ```toml
//! [controller.indi]
//! pos_wn_rad_s = 3.0               # position loop natural frequency
//! pos_zeta = 0.9                   # position loop damping
//! pos_wi_rad_s = 0.5               # integrator rate (ki = pos_wi pos_wn^2); 0: none
//! position_error_limit_m = 0.5     # the P term's error limit
//! integral_accel_limit_m_s2 = 2.0  # the integrator's clamp per axis
//! att_wn_rad_s = 16.0              # roll/pitch attitude loop natural frequency
//! att_zeta = 0.8                   # attitude loops' damping
//! yaw_wn_rad_s = 5.0               # yaw loop natural frequency
//! attitude_rate_limit_rad_s = 8.0  # the attitude loop's rate request limit
//! filter_hz = 8.0                  # low-pass cut-off on measurement and command
//! lag_inversion = 0.5              # share of the one-period inversion of the believed lag
//! delay_predictor = true           # laws on the state predicted over the believed delay
//! max_tilt_deg = 45.0              # largest commanded tilt
//! min_lift_fraction = 0.05         # lift floor, fraction of m g
//! ```
//!
//! Ranges: the natural frequencies, `position_error_limit_m`, `integral_accel_limit_m_s2`,
//! `attitude_rate_limit_rad_s` and `filter_hz` (0, 1000]; `pos_wi_rad_s` [0, 1000]; the
//! damping ratios (0, 10]; `lag_inversion` [0, 1]; `max_tilt_deg` (0, 85];
//! `min_lift_fraction` (0, 1). `filter_hz` must stay below the Nyquist frequency of the
//! control rate (`0.5 / Ts`).
//!
//! What `indi` believes about its actuators is the scenario's `[controller.model]`, as for
//! `se3-tuned`.

use crate::error::{above, in_range, ConfigError};
use neuroquad_core::indi::IndiDesign;
use neuroquad_core::params::Params;
use serde::Deserialize;

/// `[controller.indi]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IndiTable {
    /// Natural frequency of the position loop, rad/s.
    pub pos_wn_rad_s: Option<f64>,
    /// Damping ratio of the position loop.
    pub pos_zeta: Option<f64>,
    /// Integrator rate, rad/s (0: none).
    pub pos_wi_rad_s: Option<f64>,
    /// Largest position error the proportional term acts on, m.
    pub position_error_limit_m: Option<f64>,
    /// The integrator's clamp per axis, m/s².
    pub integral_accel_limit_m_s2: Option<f64>,
    /// Natural frequency of the roll and pitch loop, rad/s.
    pub att_wn_rad_s: Option<f64>,
    /// Damping ratio of the attitude loops.
    pub att_zeta: Option<f64>,
    /// Natural frequency of the yaw loop, rad/s.
    pub yaw_wn_rad_s: Option<f64>,
    /// Largest body rate the attitude error asks for, rad/s.
    pub attitude_rate_limit_rad_s: Option<f64>,
    /// Low-pass cut-off on measurement and command, Hz.
    pub filter_hz: Option<f64>,
    /// Share of the one-period lag inversion, in [0, 1].
    pub lag_inversion: Option<f64>,
    /// Evaluate the laws on the state predicted over the believed delay.
    pub delay_predictor: Option<bool>,
    /// Largest commanded tilt, degrees.
    pub max_tilt_deg: Option<f64>,
    /// Lift floor as a fraction of `m g`.
    pub min_lift_fraction: Option<f64>,
}

impl IndiTable {
    /// The design: [`IndiDesign::DEFAULT`] with this table's keys on top.
    pub fn design(&self) -> IndiDesign {
        let d = IndiDesign::DEFAULT;
        IndiDesign {
            pos_wn: self.pos_wn_rad_s.unwrap_or(d.pos_wn),
            pos_zeta: self.pos_zeta.unwrap_or(d.pos_zeta),
            pos_wi: self.pos_wi_rad_s.unwrap_or(d.pos_wi),
            position_error_limit: self
                .position_error_limit_m
                .unwrap_or(d.position_error_limit),
            integral_accel_limit: self
                .integral_accel_limit_m_s2
                .unwrap_or(d.integral_accel_limit),
            att_wn: self.att_wn_rad_s.unwrap_or(d.att_wn),
            att_zeta: self.att_zeta.unwrap_or(d.att_zeta),
            yaw_wn: self.yaw_wn_rad_s.unwrap_or(d.yaw_wn),
            attitude_rate_limit: self
                .attitude_rate_limit_rad_s
                .unwrap_or(d.attitude_rate_limit),
            filter_hz: self.filter_hz.unwrap_or(d.filter_hz),
            lag_inversion: self.lag_inversion.unwrap_or(d.lag_inversion),
            delay_predictor: self.delay_predictor.unwrap_or(d.delay_predictor),
            max_tilt: self.max_tilt_deg.map_or(d.max_tilt, f64::to_radians),
            min_lift_fraction: self.min_lift_fraction.unwrap_or(d.min_lift_fraction),
        }
    }

    /// Check every key that is set; errors name the key relative to the table.
    pub fn validate(&self, params: &Params) -> Result<(), ConfigError> {
        for (key, v) in [
            ("pos_wn_rad_s", self.pos_wn_rad_s),
            ("position_error_limit_m", self.position_error_limit_m),
            ("integral_accel_limit_m_s2", self.integral_accel_limit_m_s2),
            ("att_wn_rad_s", self.att_wn_rad_s),
            ("yaw_wn_rad_s", self.yaw_wn_rad_s),
            ("attitude_rate_limit_rad_s", self.attitude_rate_limit_rad_s),
            ("filter_hz", self.filter_hz),
        ] {
            if let Some(v) = v {
                above(key, v, 0.0, 1000.0)?;
            }
        }
        for (key, v) in [("pos_zeta", self.pos_zeta), ("att_zeta", self.att_zeta)] {
            if let Some(v) = v {
                above(key, v, 0.0, 10.0)?;
            }
        }
        if let Some(v) = self.pos_wi_rad_s {
            in_range("pos_wi_rad_s", v, 0.0, 1000.0)?;
        }
        if let Some(v) = self.lag_inversion {
            in_range("lag_inversion", v, 0.0, 1.0)?;
        }
        if let Some(v) = self.max_tilt_deg {
            above("max_tilt_deg", v, 0.0, 85.0)?;
        }
        if let Some(v) = self.min_lift_fraction {
            if !(v > 0.0 && v < 1.0) {
                return Err(ConfigError::new(
                    "min_lift_fraction",
                    format!("must lie in (0, 1) (got {v})"),
                ));
            }
        }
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
        t.validate(&QBALL_X4).unwrap();
        let bad = IndiTable {
            filter_hz: Some(30.0),
            ..Default::default()
        };
        assert_eq!(bad.validate(&QBALL_X4).unwrap_err().field, "filter_hz");
        let bad = IndiTable {
            lag_inversion: Some(-0.1),
            ..Default::default()
        };
        assert_eq!(bad.validate(&QBALL_X4).unwrap_err().field, "lag_inversion");
    }
}
