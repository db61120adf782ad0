//! Cost of one `neural-smc` step and of each option of `neural-smc-vehicle` (divan):
//! `cargo bench -p neuroquad-core --bench neural_smc`.
//!
//! `neural-smc` (the paper's law); `neural-smc-vehicle` as the `_real` scenarios fly it
//! (0.05 s lag, one period of delay) and with two periods; the preset with each option off
//! alone, so the difference to the preset is that option's cost.

use divan::{black_box, Bencher};
use nalgebra::Vector3;
use neuroquad_core::neural::{ActuatorModel, NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::QBALL_X4;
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
    run(
        b,
        vehicle(1, |c| {
            c.reaching_rot = [0.0; 3];
            c.reaching_climb = 0.0;
        }),
    );
}

#[divan::bench]
fn vehicle_with_rate_bound(b: Bencher) {
    run(b, vehicle(1, |c| c.v_rate_max = [0.2, 0.1]));
}
