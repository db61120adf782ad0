//! Cost of one `neural-smc` step and of each option of `neural-smc-vehicle` (divan):
//! `cargo bench -p neuroquad-core --bench neural_smc`.
//!
//! `neural-smc` (the paper's law); `neural-smc-vehicle` as the `_real` scenarios fly it
//! (0.05 s lag, one period of delay) and with two periods; the preset with each option off
//! alone, so the difference to the preset is that option's cost; and with the lap learner on.

mod common;

use common::run;
use divan::Bencher;
use neuroquad_core::neural::{ActuatorModel, NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::QBALL_X4;

fn main() {
    divan::main();
}

/// The vehicle preset believing a 0.05 s lag and `delay` periods, changed by `edit`.
fn vehicle(delay: usize, edit: impl Fn(&mut NeuralSmcConfig)) -> NeuralSmc {
    let mut c = NeuralSmcConfig {
        actuator: ActuatorModel {
            time_constant_s: 0.05,
            delay_steps: delay,
        },
        ..NeuralSmcConfig::vehicle()
    };
    edit(&mut c);
    NeuralSmc::new(QBALL_X4, c)
}

#[divan::bench]
fn neural_smc(b: Bencher) {
    run(b, NeuralSmc::from_params(QBALL_X4));
}

#[divan::bench]
fn vehicle_delay_1(b: Bencher) {
    run(b, vehicle(1, |_| {}));
}

#[divan::bench]
fn vehicle_delay_2(b: Bencher) {
    run(b, vehicle(2, |_| {}));
}

#[divan::bench]
fn vehicle_without_delay_compensation(b: Bencher) {
    run(b, vehicle(1, |c| c.delay_compensation = false));
}

#[divan::bench]
fn vehicle_without_lag_compensation(b: Bencher) {
    run(b, vehicle(1, |c| c.lag_compensation = false));
}

#[divan::bench]
fn vehicle_without_rate_observer(b: Bencher) {
    run(b, vehicle(1, |c| c.rate_observer_gain = 1.0));
}

#[divan::bench]
fn vehicle_without_speed_terms(b: Bencher) {
    run(b, vehicle(1, |c| c.speed_terms = false));
}

#[divan::bench]
fn vehicle_without_reaching_laws(b: Bencher) {
    run(b, vehicle(1, |c| c.reaching = false));
}

#[divan::bench]
fn vehicle_with_lap_learner(b: Bencher) {
    run(
        b,
        vehicle(1, |c| {
            c.repeat = neuroquad_core::repetitive::RepetitiveConfig {
                enabled: true,
                period_s: 3.6,
                ..Default::default()
            }
        }),
    );
}

#[divan::bench]
fn vehicle_without_actuator_id(b: Bencher) {
    run(b, vehicle(1, |c| c.actuator_id.enabled = false));
}
