//! What the controller benchmarks share: the inputs of one step and the timed loop.

use divan::{black_box, Bencher};
use nalgebra::Vector3;
use neuroquad_core::{Controller, RefPoint, RefWindow, State, Thrusts};

/// A tilted, moving, turning state and a curving reference window (every branch exercised).
pub fn inputs() -> (State, RefWindow) {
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

pub fn run(bencher: Bencher, mut c: impl Controller) {
    let (x, w) = inputs();
    let applied = Thrusts::uniform(3.5);
    bencher.bench_local(|| black_box(c.step(black_box(&x), black_box(&w), &applied)));
}
