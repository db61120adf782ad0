//! Cost of one `se3-tuned` step (divan): `cargo bench -p neuroquad-core --bench se3_tuned`.
//!
//! `se3` for reference; `se3-tuned` with every option (feed-forward, anti-windup) and no
//! actuator belief; the same told about a 0.05 s lag and a delay of 1 and 2 periods (the
//! predictor rolls the model over the delay); and with the feed-forward off.

mod common;

use common::run;
use divan::Bencher;
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::se3::Se3Controller;
use neuroquad_core::se3_tuned::{ActuatorBelief, Se3Tuned, Se3TunedDesign};

fn main() {
    divan::main();
}

#[divan::bench]
fn se3(b: Bencher) {
    run(b, Se3Controller::from_params(QBALL_X4));
}

#[divan::bench]
fn se3_tuned_ideal_actuators(b: Bencher) {
    run(b, Se3Tuned::from_params(QBALL_X4));
}

#[divan::bench]
fn se3_tuned_no_feedforward(b: Bencher) {
    let d = Se3TunedDesign {
        jerk_feedforward: false,
        snap_feedforward: false,
        ..Se3TunedDesign::DEFAULT
    };
    run(b, Se3Tuned::new(QBALL_X4, d, ActuatorBelief::IDEAL));
}

#[divan::bench(args = [1, 2])]
fn se3_tuned_lag_and_delay(b: Bencher, delay: u32) {
    let belief = ActuatorBelief {
        time_constant_s: 0.05,
        delay_steps: delay,
    };
    run(b, Se3Tuned::new(QBALL_X4, Se3TunedDesign::DEFAULT, belief));
}
