//! The design of `se3-tuned`: the pole targets (the same [`Se3Design`] the Table II baseline
//! derives its gains from) plus every option the tuned law adds, each a named field with its
//! documented default.

use crate::real::{self, Real};

use crate::opt;
use crate::options::{Bounds, OptionDef};
use crate::repetitive::RepetitiveConfig;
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
    pub yaw_wn: Real,
    /// Largest position error the proportional term acts on, m (`inf`: none): large errors are
    /// closed at about `kx L / kv` m/s, the speed the tilt-limited loop can still brake from.
    pub position_error_limit: Real,
    /// Largest body rate the attitude loop's angle error asks for, rad/s (`inf`: Lee's law as
    /// printed). Reached only by large attitude errors, where the moment saturates.
    pub attitude_rate_limit: Real,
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
    pub antiwindup_tracking_s: Real,
    /// Run the law on the state predicted over the believed transport delay with the commands
    /// in flight (no effect when the belief has no delay).
    pub delay_predictor: bool,
    /// Let the prediction include the integrator's force (what the integral action has learnt
    /// the model lacks: a wrong mass, drag, wind), so that a vehicle hovering with a wrong
    /// model mass is predicted to hover (`predictor.rs`). Only acts with `delay_predictor`.
    pub predictor_integral: bool,
    /// Share, in [0, 1], of the exact one-period inversion of the believed rotor lag: 0 sends
    /// the law's wrench as it is, 1 asks for the command that makes the delivered wrench reach
    /// the law's at the end of the period (no effect when the belief has no lag).
    pub lag_inversion: Real,
    /// The lap learner ([`crate::repetitive`]): the error that repeats every lap of a
    /// periodic path removed from the reference the law tracks; off by default (only the
    /// scenario knows its lap).
    pub repeat: RepetitiveConfig,
}

impl Se3TunedDesign {
    /// The defaults: the gains found by `neuroquad tune` (see `docs/src/design/se3.md` for the
    /// command, the training set, the seed and the budget) and every option on.
    pub const DEFAULT: Se3TunedDesign = Se3TunedDesign {
        // `neuroquad tune --spec tunes/se3_tuned.toml --out tunes/se3_tuned.record.json`
        // (the training set on the real vehicle, motor lag 0.02-0.08 s, delay 0-2
        // periods, IMU + mocap through the EKF, sensor noise 0.5-2x, model mass and inertia
        // +-20 %; seed 1, 200 Nelder-Mead iterations, 442 evaluations, objective 0.9612 ->
        // 0.02231 m, warm started from the first tuning on ideal rotors,
        // tunes/se3_tuned_ideal.toml): the record's best values, as printed.
        poles: Se3Design {
            pos_wn: 4.487242664318157,
            pos_zeta: 0.5294321416617422,
            pos_wi: 3.131884888109348,
            att_wn: 14.277009100143081,
            att_zeta: 0.690742607292516,
            max_tilt: real::consts::FRAC_PI_4,
            integral_error_limit: 0.2,
            integral_force_fraction: 0.5,
            min_lift_fraction: 0.05,
        },
        yaw_wn: 6.687672355876025,
        position_error_limit: 0.8465027287120034,
        attitude_rate_limit: 37.73366177283611,
        jerk_feedforward: true,
        snap_feedforward: true,
        force_derivative_feedback: false,
        antiwindup_tracking_s: 0.05776132393251171,
        delay_predictor: true,
        predictor_integral: true,
        lag_inversion: 0.8019342437413404,
        repeat: RepetitiveConfig::OFF,
    };
}

impl Default for Se3TunedDesign {
    fn default() -> Self {
        Se3TunedDesign::DEFAULT
    }
}

/// `se3-tuned`'s own options (beyond the pole targets), in reference-page order.
const OWN: [OptionDef<Se3TunedDesign>; 19] =
    {
        let poles: [OptionDef<Se3TunedDesign>; 9] = crate::se3_pole_options!(|c| c.poles);
        [
            poles[0],
            poles[1],
            poles[2],
            poles[3],
            poles[4],
            poles[5],
            poles[6],
            poles[7],
            poles[8],
            opt!(
                "yaw_wn_rad_s",
                "rad/s",
                Real,
                Bounds::above(0.0, 1000.0),
                "Natural frequency of the yaw axis (`att_wn_rad_s` sets roll and pitch).",
                |c| c.yaw_wn
            ),
            opt!(
                "position_error_limit_m",
                "m",
                Real,
                Bounds::above(0.0, Real::INFINITY),
                "Largest position error the proportional term acts on (inf: no limit).",
                |c| c.position_error_limit
            ),
            opt!(
                "attitude_rate_limit_rad_s",
                "rad/s",
                Real,
                Bounds::above(0.0, Real::INFINITY),
                "Largest body rate the attitude error asks for (inf: no limit).",
                |c| c.attitude_rate_limit
            ),
            opt!("jerk_feedforward", Flag, needs [],
            "Feed the reference jerk forward into the desired body rate.",
            |c| c.jerk_feedforward),
            opt!("snap_feedforward", Flag, needs [],
            "Feed the reference snap forward into the desired angular acceleration.",
            |c| c.snap_feedforward),
            opt!("force_derivative_feedback", Flag, needs [],
            "Lee's derivative of the feedback terms in the desired rate.",
            |c| c.force_derivative_feedback),
            opt!("antiwindup_tracking_s", "s", Real, Bounds::above(0.0, Real::INFINITY),
            "Back-calculation time constant of the integrator's anti-windup (inf: clamping only).",
            |c| c.antiwindup_tracking_s),
            opt!("delay_predictor", Flag, needs [],
            "Run the law on the state predicted over the believed delay.",
            |c| c.delay_predictor),
            opt!("predictor_integral", Flag, needs [],
            "Include the integrator's force in the prediction (acts with `delay_predictor`).",
            |c| c.predictor_integral),
            opt!(
                "lag_inversion",
                "",
                Real,
                Bounds::closed(0.0, 1.0),
                "Share of the one-period inversion of the believed rotor lag.",
                |c| c.lag_inversion
            ),
        ]
    };

/// Every option of `se3-tuned` (`[controller.se3_tuned]`), declared once: the pole targets
/// under `[controller.se3]`'s names, its additions and the lap learner.
pub const OPTIONS: [OptionDef<Se3TunedDesign>; 24] =
    crate::options::concat(&OWN, &crate::lap_learner_options!());
