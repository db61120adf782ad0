//! The tilt law's velocity-error feedback on a large error (`feedback_limit`): the roll/pitch
//! references add `(1 − k3) (v_r − v) / Ts` to the path's acceleration, so with a stiff
//! velocity loop a setpoint step (the velocity reference at `(1 − K2) L / Ts` at once) asks
//! for a tilt at the cone, which the attitude loop follows at its limit behind the motor lag
//! and the delay (the training set's setpoint step is lost so). Saturated in horizontal norm
//! to `a`, the request stays within `atan(a / g)` of upright and the vehicle settles; off,
//! the law is unchanged.

mod common;

use neuroquad_core::neural::NeuralSmcConfig;
use neuroquad_core::params::QBALL_X4;

const STEPS: usize = 600;
const LIMIT_M_S2: f64 = 3.0;

/// The vehicle preset on ideal actuators with a stiff translational loop (`K2 = 0.93`,
/// `k3 = 0.82`).
fn config(limit: bool) -> NeuralSmcConfig {
    let v = common::ideal_vehicle();
    NeuralSmcConfig {
        feedback_limit: limit,
        feedback_limit_m_s2: LIMIT_M_S2,
        gains: neuroquad_core::block::BlockGains {
            k2: [0.93; 3],
            k3: 0.82,
            ..v.gains
        },
        ..v
    }
}

/// The setpoint step ([`common::setpoint_step`]). Returns the largest tilt (rad) and the
/// largest error over the last 6 of the 12 s after it (m).
fn step_response(config: NeuralSmcConfig) -> (f64, f64) {
    let (mut tilt, mut late) = (0.0f64, 0.0f64);
    common::setpoint_step(config, STEPS, |k, x| {
        tilt = tilt.max((x.phi.cos() * x.theta.cos()).acos());
        if k >= STEPS / 2 {
            late = late.max((x.position() - common::SETPOINT).norm());
        }
    });
    (tilt, late)
}

#[test]
fn the_limit_is_off_unless_asked_for() {
    assert!(!NeuralSmcConfig::default().feedback_limit);
    assert!(!NeuralSmcConfig {
        feedback_limit: true,
        ..NeuralSmcConfig::default()
    }
    .is_paper());
}

#[test]
fn a_saturated_feedback_asks_for_a_tilt_within_its_bound_and_settles() {
    let (tilt_on, late_on) = step_response(config(true));
    let (tilt_off, late_off) = step_response(config(false));
    // Measured: 16.7 deg and 9 cm with the limit; 44.6 deg (the cone) and swings of 74 cm
    // without it.
    let bound = (LIMIT_M_S2 / QBALL_X4.gravity).atan();
    assert!(tilt_on < 1.1 * bound, "{tilt_on} rad against {bound} rad");
    assert!(tilt_off > 2.0 * bound, "{tilt_off} rad");
    assert!(late_on < 0.2 * late_off, "{late_on} m against {late_off} m");
    assert!(late_on < 0.12, "{late_on} m");
}
