//! What the vehicle-option tests share: the vehicle preset on a hover that starts in
//! equilibrium on ideal actuators, a 1 m setpoint step flown on it, and the rotor work of a
//! step.
// Each test file compiles this module on its own and uses part of it.
#![allow(dead_code)]

use nalgebra::Vector3;
use neuroquad_core::controller::Controller;
use neuroquad_core::mixer::mix;
use neuroquad_core::model::euler_step;
use neuroquad_core::neural::{ActuatorIdConfig, NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};

/// The setpoint of [`setpoint_step`]: 1 m along +x from where the vehicle hovers at rest.
pub const SETPOINT: Vector3<f64> = Vector3::new(0.0, 0.0, 1.0);

/// A 1 m horizontal setpoint step from hover on ideal actuators with the true state, `steps`
/// control periods: `each(k, x)` sees the state after every step. Returns the last state.
pub fn setpoint_step(
    config: NeuralSmcConfig,
    steps: usize,
    mut each: impl FnMut(usize, &State),
) -> State {
    let p = QBALL_X4;
    let mut c = NeuralSmc::new(p, config);
    let r = RefWindow::constant(RefPoint::hold(SETPOINT, 0.0));
    let mut x = State::at_rest(SETPOINT - Vector3::new(1.0, 0.0, 0.0), 0.0);
    let mut u = Thrusts::uniform(p.hover_thrust_per_rotor());
    for k in 0..steps {
        let cmd = c
            .step(&x, &r, &u)
            .map_err(|e| format!("step {k}: {e}"))
            .unwrap();
        u = cmd.thrusts;
        x = euler_step(&p, &x, &mix(&p, &u));
        each(k, &x);
    }
    x
}

/// The vehicle preset with the learned terms at zero (hover starts in equilibrium) and the
/// plant's actuators believed (ideal: no identification among others).
pub fn ideal_vehicle() -> NeuralSmcConfig {
    let v = NeuralSmcConfig::vehicle();
    NeuralSmcConfig {
        initial_weights: [0.0; 9],
        actuator_id: ActuatorIdConfig {
            enabled: false,
            ..v.actuator_id
        },
        ..v
    }
}

/// The mean over the rotors of the thrust change from `before` to `after`, N.
pub fn thrust_step(after: &Thrusts, before: &Thrusts) -> f64 {
    after
        .0
        .iter()
        .zip(before.0.iter())
        .map(|(a, b)| (a - b).abs())
        .sum::<f64>()
        / 4.0
}
