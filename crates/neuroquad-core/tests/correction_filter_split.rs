//! The translational correction's two parts on their own filters (`correction_filter.split`):
//! with one low-pass on the velocity-error feedback less the disturbance, a force the IMU
//! measures reaches the roll/pitch moments through the feedback's noise filter, a second lag
//! after the disturbance's own; split, the disturbance passes only its own (here none) and the
//! moments answer a measured force step within the periods the feedback filter takes to rise.
//! With both cut-offs equal the split is the shared filter (the filter is linear).

mod common;

use nalgebra::Vector3;
use neuroquad_core::controller::Controller;
use neuroquad_core::measurements::{ImuMeasurement, Measurements};
use neuroquad_core::neural::{NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};

const FROM: usize = 100;

fn split(disturbance_hz: f64) -> NeuralSmcConfig {
    NeuralSmcConfig {
        correction_filter_split: true,
        correction_filter_disturbance_hz: disturbance_hz,
        ..common::ideal_vehicle()
    }
}

/// The requested pitch moment (N m) at each step of a hold at rest whose IMU measures
/// `0.5 m/s²` more specific force along body x from step `FROM` (the state the controller
/// receives stays at rest: only the measurement shows the force).
fn pitch_after_a_force_step(config: NeuralSmcConfig, steps: usize) -> Vec<f64> {
    let p = QBALL_X4;
    let mut c = NeuralSmc::new(p, config);
    let hold = Vector3::new(0.0, 0.0, 1.0);
    let x = State::at_rest(hold, 0.0);
    let r = RefWindow::constant(RefPoint::hold(hold, 0.0));
    let hover = Thrusts::uniform(p.hover_thrust_per_rotor());
    let mut out = Vec::new();
    for k in 0..steps {
        let mut m = Measurements::EMPTY;
        for i in 0..10 {
            let extra = if k >= FROM { 0.5 } else { 0.0 };
            m.push_imu(ImuMeasurement {
                t: (k as f64 - 1.0 + (i + 1) as f64 / 10.0) * p.ts,
                gyro: Vector3::zeros(),
                specific_force: Vector3::new(extra, 0.0, p.gravity),
            });
        }
        out.push(c.step_measured(&m, &x, &r, &hover).unwrap().requested.pitch);
    }
    out
}

#[test]
fn the_split_is_off_unless_asked_for() {
    assert!(!NeuralSmcConfig::default().correction_filter_split);
    assert!(!NeuralSmcConfig::vehicle().correction_filter_split);
}

#[test]
fn split_the_measured_force_reaches_the_moments_without_the_feedback_filter() {
    let shared = pitch_after_a_force_step(common::ideal_vehicle(), FROM + 3);
    let own = pitch_after_a_force_step(split(0.0), FROM + 3);
    // Before the step both hold the same (the filters are at rest on the same input).
    assert!((shared[FROM - 1] - own[FROM - 1]).abs() < 1e-9);
    let answer = |v: &[f64], k: usize| (v[k] - v[FROM - 1]).abs();
    // The first period after the step: the shared filter passes a fraction of what the
    // split one does.
    let (a, b) = (answer(&shared, FROM), answer(&own, FROM));
    assert!(b > 1e-4, "split: {b} N m");
    assert!(a < 0.5 * b, "shared {a} N m, split {b} N m");
}

#[test]
fn with_equal_cut_offs_the_split_is_the_shared_filter() {
    let hz = common::ideal_vehicle().correction_filter_hz;
    let shared = pitch_after_a_force_step(common::ideal_vehicle(), FROM + 20);
    let own = pitch_after_a_force_step(split(hz), FROM + 20);
    for (k, (a, b)) in shared.iter().zip(own.iter()).enumerate() {
        assert!((a - b).abs() < 1e-9, "step {k}: {a} against {b}");
    }
}
