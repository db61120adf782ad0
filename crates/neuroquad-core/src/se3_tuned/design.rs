//! The design of `se3-tuned`: the pole targets (the same [`Se3Design`] the Table II baseline
//! derives its gains from) plus every option the tuned law adds, each a named field with its
//! documented default.

use crate::se3::Se3Design;

/// Everything `se3-tuned` is configured by. `[controller.se3_tuned]` in a scenario sets these
/// fields by the same names (`pos_wn_rad_s`, ..., `lag_inversion`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3TunedDesign {
    /// Pole targets and limits of the position and attitude loops, as for `se3`
    /// (gains by [`crate::se3::Se3Gains::from_design`]).
    pub poles: Se3Design,
    /// Natural frequency of the yaw axis, rad/s (damping `poles.att_zeta`); `poles.att_wn` sets
    /// roll and pitch only.
    pub yaw_wn: f64,
    /// Largest position error the proportional term acts on, m (`inf`: none): large errors are
    /// closed at about `kx L / kv` m/s, the speed the tilt-limited loop can still brake from.
    pub position_error_limit: f64,
    /// Largest body rate the attitude loop's angle error asks for, rad/s (`inf`: Lee's law as
    /// printed). Reached only by large attitude errors, where the moment saturates.
    pub attitude_rate_limit: f64,
    /// Feed the reference jerk forward: the desired body rate `Omega_d` follows the turning of
    /// the desired thrust direction (Lee et al.'s `Omega_d` from `F'`), instead of the heading
    /// rate alone.
    pub jerk_feedforward: bool,
    /// Feed the reference snap forward: the desired angular acceleration `Omega_d'` enters the
    /// moment (`+ J R' Rd Omega_d'`). Only acts with `jerk_feedforward`.
    pub snap_feedforward: bool,
    /// Include the derivative of the feedback terms in `F'` (`-kx ev - kv ea`, with the
    /// acceleration `ea` from the thrust the actuator model delivers): Lee's full `Omega_d`.
    pub force_derivative_feedback: bool,
    /// Back-calculation time constant of the integrator's anti-windup, s (`inf`: conditional
    /// integration and clamping only). See the module documentation.
    pub antiwindup_tracking_s: f64,
    /// Run the law on the state predicted over the believed transport delay with the commands
    /// in flight (no effect when the belief has no delay).
    pub delay_predictor: bool,
    /// Share, in [0, 1], of the exact one-period inversion of the believed rotor lag: 0 sends
    /// the law's wrench as it is, 1 asks for the command that makes the delivered wrench reach
    /// the law's at the end of the period (no effect when the belief has no lag).
    pub lag_inversion: f64,
}

impl Se3TunedDesign {
    /// The defaults: the gains found by `neuroquad tune` (see `docs/decisions.md`, "se3-tuned",
    /// for the command, the training set, the seed and the budget) and every option on.
    pub const DEFAULT: Se3TunedDesign = Se3TunedDesign {
        // `neuroquad tune --spec tunes/se3_tuned.toml --out tunes/se3_tuned.record.json`
        // (seed 1, 300 Nelder-Mead iterations, 736 evaluations, objective 0.02474 -> 0.01228 m
        // on scenarios/train/): the record's best values, as printed.
        poles: Se3Design {
            pos_wn: 5.980214458021884,
            pos_zeta: 0.5824876731288249,
            pos_wi: 2.934471582809316,
            att_wn: 17.449480456634305,
            att_zeta: 0.5183686559394957,
            max_tilt: core::f64::consts::FRAC_PI_4,
            integral_error_limit: 0.2,
            integral_force_fraction: 0.5,
            min_lift_fraction: 0.05,
        },
        yaw_wn: 4.9233596788811465,
        position_error_limit: 0.5668391164628923,
        attitude_rate_limit: 36.75738908720152,
        jerk_feedforward: true,
        snap_feedforward: true,
        force_derivative_feedback: false,
        antiwindup_tracking_s: 0.06629467082351329,
        delay_predictor: true,
        lag_inversion: 0.5,
    };
}

impl Default for Se3TunedDesign {
    fn default() -> Self {
        Se3TunedDesign::DEFAULT
    }
}
