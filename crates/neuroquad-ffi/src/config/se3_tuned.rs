//! The `se3_tuned` section: the core's `Se3TunedDesign` (the tuned SE(3) baseline's pole
//! targets and every option it adds: yaw bandwidth, limits, jerk and snap feed-forward,
//! anti-windup, delay predictor, lag inversion) field for field, and the `ActuatorBelief` it is
//! built with (what the simulator's `[controller.model]` says about the rotors: time constant
//! and transport delay). `Se3Tuned::new(params, design, belief)` takes exactly these two plus
//! the parameters `nq_controller_init` receives.
//!
//! The belief is part of this section, not of `NqParams` or a shared field: a field every kind
//! carried would look honoured by the kinds that ignore it. The `neural_smc` section reuses
//! [`NqActuatorBelief`] for its `actuator` (the core's `ActuatorModel`), with its own delay
//! limit (`NQ_NEURAL_SMC_MAX_DELAY_STEPS`).

use super::{bad, flag, non_negative, Invalid, NqRepetitiveConfig, NqSe3Design};
use crate::nq_core::se3_tuned::{ActuatorBelief, Se3TunedDesign, MAX_DELAY_STEPS, OPTIONS};
use crate::types::{double, real};
use core::ffi::CStr;

/// The longest transport delay, in control periods, a controller can be told about
/// (`NqActuatorBelief::delay_steps`; the core's `se3_tuned::MAX_DELAY_STEPS`).
pub const NQ_MAX_DELAY_STEPS: u32 = 8;
const _: () = assert!(NQ_MAX_DELAY_STEPS as usize == MAX_DELAY_STEPS);

/// What a controller believes about the path from its output to the rotors (the core's
/// `ActuatorBelief` for `se3-tuned`, `ActuatorModel` for the `neural_smc` family; the
/// simulator's `[controller.model]` `actuator_time_constant_s` and `delay_steps`). The truth
/// may differ: this is the controller's model.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqActuatorBelief {
    /// Time constant of the first-order rotor lag, s, finite and >= 0 (0: the rotors follow
    /// at once).
    pub time_constant_s: f64,
    /// Whole control periods between the controller's output and the motors, at most
    /// `NQ_MAX_DELAY_STEPS` (`se3_tuned.belief`) or `NQ_NEURAL_SMC_MAX_DELAY_STEPS`
    /// (`neural_smc.actuator`).
    pub delay_steps: u32,
}

/// The design of `se3-tuned` (`Se3TunedDesign`; see its documentation for each meaning).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqSe3TunedDesign {
    /// Pole targets and limits of the position and attitude loops, as for `se3`.
    pub poles: NqSe3Design,
    /// Natural frequency of the yaw axis, rad/s, > 0 (`poles.att_wn` sets roll and pitch).
    pub yaw_wn: f64,
    /// Largest position error the proportional term acts on, m, > 0 (+infinity: none).
    pub position_error_limit: f64,
    /// Largest body rate the attitude loop's angle error asks for, rad/s, > 0 (+infinity:
    /// none).
    pub attitude_rate_limit: f64,
    /// Back-calculation time constant of the integrator's anti-windup, s, > 0 (+infinity:
    /// conditional integration and clamping only).
    pub antiwindup_tracking_s: f64,
    /// Share, in [0, 1], of the one-period inversion of the believed rotor lag.
    pub lag_inversion: f64,
    /// 1: the desired body rate follows the reference jerk.
    pub jerk_feedforward: u8,
    /// 1: the desired angular acceleration follows the reference snap (with
    /// `jerk_feedforward`).
    pub snap_feedforward: u8,
    /// 1: Lee's derivative of the feedback terms in the desired rate.
    pub force_derivative_feedback: u8,
    /// 1: the law runs on the state predicted over the believed delay.
    pub delay_predictor: u8,
    /// 1: the prediction includes the integrator's force (what the integral action learnt
    /// the model lacks: a wrong mass, drag, wind); acts only with `delay_predictor`.
    pub predictor_integral: u8,
    /// The lap learner (runs with `enabled = 1` and `period_s > 0`).
    pub repeat: NqRepetitiveConfig,
}

/// The `se3_tuned` family (`se3-tuned`): its design and its belief about the actuators.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqSe3TunedConfig {
    /// The design (defaults: the gains `neuroquad tune` found, every option on).
    pub design: NqSe3TunedDesign,
    /// What it believes about its rotors (default: ideal, no lag, no delay).
    pub belief: NqActuatorBelief,
}

impl From<ActuatorBelief> for NqActuatorBelief {
    fn from(b: ActuatorBelief) -> Self {
        let ActuatorBelief {
            time_constant_s,
            delay_steps,
        } = b;
        NqActuatorBelief {
            time_constant_s: double(time_constant_s),
            delay_steps,
        }
    }
}

impl From<NqActuatorBelief> for ActuatorBelief {
    fn from(b: NqActuatorBelief) -> Self {
        ActuatorBelief {
            time_constant_s: real(b.time_constant_s),
            delay_steps: b.delay_steps,
        }
    }
}

impl From<Se3TunedDesign> for NqSe3TunedDesign {
    fn from(d: Se3TunedDesign) -> Self {
        // Exhaustive: a field added to the core's design fails to compile here.
        let Se3TunedDesign {
            poles,
            yaw_wn,
            position_error_limit,
            attitude_rate_limit,
            jerk_feedforward,
            snap_feedforward,
            force_derivative_feedback,
            antiwindup_tracking_s,
            delay_predictor,
            predictor_integral,
            lag_inversion,
            repeat,
        } = d;
        NqSe3TunedDesign {
            poles: poles.into(),
            yaw_wn: double(yaw_wn),
            position_error_limit: double(position_error_limit),
            attitude_rate_limit: double(attitude_rate_limit),
            antiwindup_tracking_s: double(antiwindup_tracking_s),
            lag_inversion: double(lag_inversion),
            jerk_feedforward: jerk_feedforward as u8,
            snap_feedforward: snap_feedforward as u8,
            force_derivative_feedback: force_derivative_feedback as u8,
            delay_predictor: delay_predictor as u8,
            predictor_integral: predictor_integral as u8,
            repeat: repeat.into(),
        }
    }
}

impl NqSe3TunedDesign {
    /// The core's design; `None` for a flag other than 0/1 (`validate_se3_tuned` names it).
    pub fn to_core(&self) -> Option<Se3TunedDesign> {
        let d = self;
        Some(Se3TunedDesign {
            poles: d.poles.into(),
            yaw_wn: real(d.yaw_wn),
            position_error_limit: real(d.position_error_limit),
            attitude_rate_limit: real(d.attitude_rate_limit),
            jerk_feedforward: flag(d.jerk_feedforward)?,
            snap_feedforward: flag(d.snap_feedforward)?,
            force_derivative_feedback: flag(d.force_derivative_feedback)?,
            antiwindup_tracking_s: real(d.antiwindup_tracking_s),
            delay_predictor: flag(d.delay_predictor)?,
            predictor_integral: flag(d.predictor_integral)?,
            lag_inversion: real(d.lag_inversion),
            repeat: NqRepetitiveConfig {
                enabled: flag(d.repeat.enabled)? as u8,
                ..d.repeat
            }
            .into(),
        })
    }
}

impl NqSe3TunedConfig {
    /// The core's defaults: `Se3TunedDesign::DEFAULT`, ideal actuators.
    pub fn core_defaults() -> Self {
        NqSe3TunedConfig {
            design: Se3TunedDesign::DEFAULT.into(),
            belief: ActuatorBelief::IDEAL.into(),
        }
    }
}

/// The C field path of `se3-tuned`'s option `key` (its `[controller.se3_tuned]` key).
fn field(key: &str) -> &'static CStr {
    match key {
        "pos_wn_rad_s" => c"config.se3_tuned.design.poles.pos_wn",
        "pos_zeta" => c"config.se3_tuned.design.poles.pos_zeta",
        "pos_wi_rad_s" => c"config.se3_tuned.design.poles.pos_wi",
        "att_wn_rad_s" => c"config.se3_tuned.design.poles.att_wn",
        "att_zeta" => c"config.se3_tuned.design.poles.att_zeta",
        "max_tilt_deg" => c"config.se3_tuned.design.poles.max_tilt",
        "integral_error_limit_m" => c"config.se3_tuned.design.poles.integral_error_limit",
        "integral_force_fraction" => c"config.se3_tuned.design.poles.integral_force_fraction",
        "min_lift_fraction" => c"config.se3_tuned.design.poles.min_lift_fraction",
        "yaw_wn_rad_s" => c"config.se3_tuned.design.yaw_wn",
        "position_error_limit_m" => c"config.se3_tuned.design.position_error_limit",
        "attitude_rate_limit_rad_s" => c"config.se3_tuned.design.attitude_rate_limit",
        "antiwindup_tracking_s" => c"config.se3_tuned.design.antiwindup_tracking_s",
        "lag_inversion" => c"config.se3_tuned.design.lag_inversion",
        "lap_learner.period_s" => c"config.se3_tuned.design.repeat.period_s",
        "lap_learner.harmonics" => c"config.se3_tuned.design.repeat.harmonics",
        "lap_learner.laps" => c"config.se3_tuned.design.repeat.laps",
        "lap_learner.lag_s" => c"config.se3_tuned.design.repeat.lag_s",
        _ => c"config.se3_tuned.design",
    }
}

/// Check the `se3_tuned` section: flags 0/1, then the design against the core's rows of
/// `se3-tuned`'s options (the ranges of the simulator's `[controller.se3_tuned]` table), and
/// the belief (the ranges of `[controller.model]`).
pub(crate) fn validate_se3_tuned(c: &NqSe3TunedConfig) -> Result<(), Invalid> {
    let d = &c.design;
    for (v, name) in [
        (
            d.jerk_feedforward,
            c"config.se3_tuned.design.jerk_feedforward",
        ),
        (
            d.snap_feedforward,
            c"config.se3_tuned.design.snap_feedforward",
        ),
        (
            d.force_derivative_feedback,
            c"config.se3_tuned.design.force_derivative_feedback",
        ),
        (
            d.delay_predictor,
            c"config.se3_tuned.design.delay_predictor",
        ),
        (
            d.predictor_integral,
            c"config.se3_tuned.design.predictor_integral",
        ),
        (d.repeat.enabled, c"config.se3_tuned.design.repeat.enabled"),
    ] {
        if v > 1 {
            return Err(bad(name));
        }
    }
    let core = d.to_core().ok_or(bad(c"config.se3_tuned.design"))?;
    crate::nq_core::options::check_all(&OPTIONS, &core).map_err(|e| bad(field(e.key)))?;
    non_negative(
        c.belief.time_constant_s,
        c"config.se3_tuned.belief.time_constant_s",
    )?;
    if c.belief.delay_steps > NQ_MAX_DELAY_STEPS {
        return Err(bad(c"config.se3_tuned.belief.delay_steps"));
    }
    Ok(())
}
