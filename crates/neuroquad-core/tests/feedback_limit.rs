//! The tilt law's velocity-error feedback on a large error (`feedback_limit`): the roll/pitch
//! references add `(1 − k3) (v_r − v) / Ts` to the path's acceleration, so with a stiff
//! velocity loop a setpoint step (the velocity reference at `(1 − K2) L / Ts` at once) asks
//! for a tilt at the cone, which the attitude loop follows at its limit behind the motor lag
//! and the delay (the training set's setpoint step is lost so). Saturated in horizontal norm
//! to `a`, the request stays within `atan(a / g)` of upright and the vehicle settles; off,
//! the law is unchanged.

use nalgebra::Vector3;
use neuroquad_core::controller::Controller;
use neuroquad_core::mixer::mix;
use neuroquad_core::model::euler_step;
use neuroquad_core::neural::{ActuatorIdConfig, NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};

const STEPS: usize = 600;
const LIMIT_M_S2: f64 = 3.0;

/// The vehicle preset with a stiff translational loop (`K2 = 0.93`, `k3 = 0.82`), the
/// learned terms at zero and the plant's (ideal) actuators believed.
fn config(limit: bool) -> NeuralSmcConfig {
    let v = NeuralSmcConfig::vehicle();
    NeuralSmcConfig {
        feedback_limit: limit,
        feedback_limit_m_s2: LIMIT_M_S2,
        gains: neuroquad_core::block::BlockGains {
            k2: [0.93; 3],
            k3: 0.82,
            ..v.gains
        },
        initial_weights: [0.0; 9],
        actuator_id: ActuatorIdConfig {
            enabled: false,
            ..v.actuator_id
        },
        ..v
    }
}

/// A 1 m horizontal setpoint step from hover on ideal actuators with the true state. Returns
/// the largest tilt (rad) and the largest error over the last 6 of the 12 s after it (m).
fn step_response(config: NeuralSmcConfig) -> (f64, f64) {
    let p = QBALL_X4;
    let mut c = NeuralSmc::new(p, config);
    let hold = Vector3::new(0.0, 0.0, 1.0);
    let r = RefWindow::constant(RefPoint::hold(hold, 0.0));
    let mut x = State::at_rest(Vector3::new(-1.0, 0.0, 1.0), 0.0);
    let mut u = Thrusts::uniform(p.hover_thrust_per_rotor());
    let (mut tilt, mut late) = (0.0f64, 0.0f64);
    for k in 0..STEPS {
        let cmd = c
            .step(&x, &r, &u)
            .map_err(|e| format!("step {k}: {e}"))
            .unwrap();
        u = cmd.thrusts;
        x = euler_step(&p, &x, &mix(&p, &u));
        tilt = tilt.max((x.phi.cos() * x.theta.cos()).acos());
        if k >= STEPS / 2 {
            late = late.max((x.position() - hold).norm());
        }
    }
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
