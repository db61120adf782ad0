//! What the vehicle-option tests share: the vehicle preset on a hover that starts in
//! equilibrium on ideal actuators, and the rotor work of a step.
// Each test file compiles this module on its own and uses part of it.
#![allow(dead_code)]

use neuroquad_core::neural::{ActuatorIdConfig, NeuralSmcConfig};
use neuroquad_core::state::Thrusts;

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
