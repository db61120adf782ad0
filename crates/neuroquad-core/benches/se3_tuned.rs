//! Cost of one `se3-tuned` step (divan): `cargo bench -p neuroquad-core --bench se3_tuned`.
//!
//! `se3` for reference; `se3-tuned` with every option (feed-forward, anti-windup) and no
//! actuator belief; the same told about a 0.05 s lag and a delay of 1 and 2 periods (the
//! predictor rolls the model over the delay); and with the feed-forward off.

use divan::{black_box, Bencher};
use nalgebra::Vector3;
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::se3::Se3Controller;
use neuroquad_core::se3_tuned::{ActuatorBelief, Se3Tuned, Se3TunedDesign};
use neuroquad_core::{Controller, RefPoint, RefWindow, State, Thrusts};

fn main() {
    divan::main();
}

/// A tilted, moving, turning state and a curving reference window (every branch exercised).
fn inputs() -> (State, RefWindow) {
    let x = State {
        phi: 0.05,
        theta: -0.04,
        psi: 0.3,
        p: 0.1,
        q: -0.05,
        r: 0.02,
        x: 0.9,
        y: 0.1,
        z: 1.0,
        u: 0.1,
        v: 0.6,
        w: 0.0,
    };
    let at = |t: f64| RefPoint {
        pos: Vector3::new(t.cos(), t.sin(), 1.0),
        vel: Vector3::new(-t.sin(), t.cos(), 0.0),
        acc: Vector3::new(-t.cos(), -t.sin(), 0.0),
        yaw: 0.3,
        yaw_rate: 0.0,
    };
    (
        x,
        RefWindow {
            points: [at(0.0), at(0.02), at(0.04)],
        },
    )
}

fn run(bencher: Bencher, mut c: impl Controller) {
    let (x, w) = inputs();
    let applied = Thrusts::uniform(3.5);
    bencher.bench_local(|| black_box(c.step(black_box(&x), black_box(&w), &applied)));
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
