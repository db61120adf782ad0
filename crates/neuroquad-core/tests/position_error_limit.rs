//! Block C's position feedback on a large error (`neural-smc-vehicle`'s
//! `position_error_limit`): the velocity reference asks for `(1 − K2) z3 / Ts` towards the
//! path, so a setpoint step asks for a speed proportional to the step, which the tilt cone
//! (45°, at most g of horizontal acceleration) cannot brake from in time once `K2` is stiff.
//! With the error saturated in norm to `L` the request is at most `(1 − K2) L / Ts`: the
//! vehicle approaches at that speed and stops without the overshoot; off, the law is unchanged.

mod common;

use neuroquad_core::model::rotation_body_to_inertial;
use neuroquad_core::neural::NeuralSmcConfig;
use neuroquad_core::params::QBALL_X4;

const STEPS: usize = 600;
const K2: f64 = 0.93;
const LIMIT_M: f64 = 0.1;

fn config(limit: bool) -> NeuralSmcConfig {
    let v = common::ideal_vehicle();
    NeuralSmcConfig {
        position_error_limit: limit,
        position_error_limit_m: LIMIT_M,
        gains: neuroquad_core::block::BlockGains {
            k2: [K2; 3],
            ..v.gains
        },
        ..v
    }
}

/// The setpoint step ([`common::setpoint_step`]). Returns the largest horizontal speed (m/s),
/// the overshoot past the setpoint along the step (m) and the error at the end, 12 s after the
/// step (m).
fn step_response(config: NeuralSmcConfig) -> (f64, f64, f64) {
    let hold = common::SETPOINT;
    let (mut speed, mut over) = (0.0f64, 0.0f64);
    let x = common::setpoint_step(config, STEPS, |_, x| {
        let v = rotation_body_to_inertial(x.phi, x.theta, x.psi) * x.velocity_body();
        speed = speed.max(v.xy().norm());
        over = over.max(x.x - hold.x);
    });
    (speed, over, (x.position() - hold).norm())
}

#[test]
fn the_limit_is_off_unless_asked_for() {
    assert!(!NeuralSmcConfig::default().position_error_limit);
}

#[test]
fn a_saturated_error_asks_for_a_bounded_speed_and_stops_without_overshoot() {
    let (speed_on, over_on, end_on) = step_response(config(true));
    let (speed_off, over_off, _) = step_response(config(false));
    eprintln!("on: speed {speed_on:.3} m/s overshoot {over_on:.4} m end {end_on:.2e} m");
    eprintln!("off: speed {speed_off:.3} m/s overshoot {over_off:.4} m");
    // The request is at most the bound; the velocity loop overshoots it by about a half
    // (0.51 m/s against 0.35).
    let bound = (1.0 - K2) * LIMIT_M / QBALL_X4.ts;
    assert!(
        speed_on < 1.55 * bound,
        "{speed_on} m/s against {bound} m/s"
    );
    assert!(speed_off > 2.0 * bound, "{speed_off} m/s");
    assert!(
        over_on < 0.05 * over_off,
        "{over_on} m against {over_off} m"
    );
    assert!(end_on < 6e-3, "{end_on} m");
}
