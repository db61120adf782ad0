//! Block C's position request on a large error (`braking_limit`): the velocity reference asks
//! for `(1 − K2) z3 / Ts` towards the path, so with a stiff `K2` a setpoint step asks for a
//! speed the vehicle cannot brake from within the error at the deceleration the tilt cone
//! leaves, and it overshoots. Capped at `sqrt(2 a |z3|)` along the error (the time-optimal
//! braking bound), the approach speed stays under what stops within the remaining error and
//! the vehicle arrives without the overshoot; off, the law is unchanged.

mod common;

use neuroquad_core::model::rotation_body_to_inertial;
use neuroquad_core::neural::NeuralSmcConfig;

const STEPS: usize = 600;
const K2: f64 = 0.95;
/// A deceleration well inside the tilt cone, so the velocity loop can follow the request.
const BRAKE_M_S2: f64 = 0.5;

/// The vehicle preset on ideal actuators with a stiff position loop and no position-error
/// saturation.
fn config(brake: bool) -> NeuralSmcConfig {
    let v = common::ideal_vehicle();
    NeuralSmcConfig {
        braking_limit: brake,
        braking_limit_m_s2: BRAKE_M_S2,
        position_error_limit: false,
        gains: neuroquad_core::block::BlockGains {
            k2: [K2; 3],
            ..v.gains
        },
        ..v
    }
}

/// The setpoint step ([`common::setpoint_step`]). Returns the largest ratio of the approach
/// speed to `sqrt(2 a |z|)` while more than 5 cm remain, the overshoot past the setpoint along
/// the step (m) and the error at the end (m).
fn step_response(config: NeuralSmcConfig) -> (f64, f64, f64) {
    let hold = common::SETPOINT;
    let (mut ratio, mut over) = (0.0f64, 0.0f64);
    let x = common::setpoint_step(config, STEPS, |_, x| {
        let v = rotation_body_to_inertial(x.phi, x.theta, x.psi) * x.velocity_body();
        let z = hold.x - x.x;
        if z > 0.05 {
            ratio = ratio.max(v.x / (2.0 * BRAKE_M_S2 * z).sqrt());
        }
        over = over.max(x.x - hold.x);
    });
    (ratio, over, (x.position() - hold).norm())
}

#[test]
fn the_limit_is_off_unless_asked_for() {
    assert!(!NeuralSmcConfig::default().braking_limit);
    assert!(!NeuralSmcConfig::vehicle().braking_limit);
    assert!(!NeuralSmcConfig {
        braking_limit: true,
        ..NeuralSmcConfig::default()
    }
    .is_paper());
}

#[test]
fn a_braking_aware_request_approaches_within_the_stopping_speed_and_does_not_overshoot() {
    let (ratio_on, over_on, end_on) = step_response(config(true));
    let (ratio_off, over_off, _) = step_response(config(false));
    eprintln!("on: ratio {ratio_on:.3} overshoot {over_on:.4} m end {end_on:.2e} m");
    eprintln!("off: ratio {ratio_off:.3} overshoot {over_off:.4} m");
    // Measured: the approach at most 1.49 times the stopping speed (the velocity loop's lag
    // behind a request that falls as the error closes), 0.8 cm past the setpoint and settled;
    // without the cap 6.3 times the stopping speed and 0.52 m past (the preset's bounded
    // velocity-error feedback keeps the swing from growing).
    assert!(ratio_on < 2.0, "{ratio_on}");
    assert!(ratio_off > 4.0 * ratio_on, "{ratio_off} against {ratio_on}");
    assert!(over_on < 0.015, "{over_on} m");
    assert!(over_off > 0.4, "{over_off} m");
    assert!(end_on < 1e-3, "{end_on} m");
}
