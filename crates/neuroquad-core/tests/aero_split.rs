//! `aero_split`: the measured velocity disturbance split into a model of its speed-dependent
//! part, put back unfiltered at the state the law runs at, and the residual, which alone
//! passes the low-passes. On a fast circle in a linear drag the drag rotates with the
//! velocity; with the split (and a drag belief equal to the truth) it reaches the tilt without
//! the filters' lag and the vehicle tracks the circle closer than through the filters.

mod common;

use nalgebra::Vector3;
use neuroquad_core::controller::{Controller, ImuMeasurement, Measurements};
use neuroquad_core::mixer::mix;
use neuroquad_core::model::{euler_step, rotation_body_to_inertial};
use neuroquad_core::neural::{NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};

/// The true linear drag per unit mass, 1/s.
const DRAG_PER_S: f64 = 0.4;
const STEPS: usize = 1500;
const SETTLE: usize = 500;

fn config(split: bool, drag: f64) -> NeuralSmcConfig {
    NeuralSmcConfig {
        aero_split: split,
        aero_split_drag_per_s: drag,
        ..common::ideal_vehicle()
    }
}

/// A circle of radius 2 m and period 6 s (2.1 m/s) at 1 m, sampled at k, k+1, k+2.
fn circle(k: usize, ts: f64) -> RefWindow {
    let w = 2.0 * core::f64::consts::PI / 6.0;
    let r = 2.0;
    let pt = |t: f64| RefPoint {
        pos: Vector3::new(r * (w * t).cos() - r, r * (w * t).sin(), 1.0),
        vel: Vector3::new(-r * w * (w * t).sin(), r * w * (w * t).cos(), 0.0),
        acc: Vector3::new(-r * w * w * (w * t).cos(), -r * w * w * (w * t).sin(), 0.0),
        yaw: 0.0,
        yaw_rate: 0.0,
    };
    let t = k as f64 * ts;
    RefWindow {
        points: [pt(t), pt(t + ts), pt(t + 2.0 * ts)],
    }
}

/// The circle on ideal actuators with the true state, in the horizontal drag
/// `−DRAG_PER_S (u, v)` in body axes, which the IMU measures with the delivered thrust (ten
/// samples a period). Returns the position RMSE after the settling steps, m.
fn circle_rmse(config: NeuralSmcConfig) -> f64 {
    let p = QBALL_X4;
    let mut c = NeuralSmc::new(p, config);
    let mut x = State::at_rest(circle(0, p.ts).now().pos, 0.0);
    let mut u = Thrusts::uniform(p.hover_thrust_per_rotor());
    let (mut sum, mut n) = (0.0, 0usize);
    for k in 0..STEPS {
        let r = circle(k, p.ts);
        if k >= SETTLE {
            sum += (x.position() - r.now().pos).norm_squared();
            n += 1;
        }
        let vb = x.velocity_body();
        let drag = Vector3::new(-DRAG_PER_S * vb.x, -DRAG_PER_S * vb.y, 0.0);
        let w = mix(&p, &u);
        let mut m = Measurements::EMPTY;
        for i in 1..=10 {
            m.push_imu(ImuMeasurement {
                t: (k as f64 - 1.0 + i as f64 / 10.0) * p.ts,
                gyro: x.rates(),
                specific_force: drag + Vector3::new(0.0, 0.0, w.thrust / p.mass),
            });
        }
        let cmd = c
            .step_measured(&m, &x, &r, &u)
            .map_err(|e| format!("step {k}: {e}"))
            .unwrap();
        u = cmd.thrusts;
        let mut next = euler_step(&p, &x, &mix(&p, &u));
        let rot = rotation_body_to_inertial(next.phi, next.theta, next.psi);
        let d = rotation_body_to_inertial(x.phi, x.theta, x.psi) * drag;
        next.set_velocity_body(next.velocity_body() + rot.transpose() * d * p.ts);
        x = next;
    }
    (sum / n as f64).sqrt()
}

#[test]
fn the_split_is_off_unless_asked_for() {
    assert!(!NeuralSmcConfig::default().aero_split);
    assert!(!NeuralSmcConfig::vehicle().aero_split);
    assert!(!NeuralSmcConfig {
        aero_split: true,
        ..NeuralSmcConfig::default()
    }
    .is_paper());
}

#[test]
fn a_rotating_drag_is_tracked_closer_with_the_split() {
    let off = circle_rmse(config(false, 0.0));
    let on = circle_rmse(config(true, DRAG_PER_S));
    // Measured: 8.5 mm without the option (the speed terms learn the drag, the filters carry
    // what they miss), 8.1 mm with it and no drag belief, 1.1 mm with the belief.
    assert!(on < 0.25 * off, "{on} m with the split, {off} m without");
}
