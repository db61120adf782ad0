//! The tilt law's velocity-error feedback on a large error (`feedback_limit`): the roll/pitch
//! references add `(1 − k3) (v_r − v) / Ts` to the path's acceleration, so with a stiff
//! velocity loop a setpoint step (the velocity reference at `(1 − K2) L / Ts` at once) asks
//! for a tilt at the cone, which the attitude loop follows at its limit behind the motor lag
//! and the delay (the training set's setpoint step is lost so). Saturated in horizontal norm
//! to `a`, the request stays within `atan(a / g)` of upright and the vehicle settles; off,
//! the law is unchanged. With `feedback_limit.per_path_speed` the bound grows with the
//! path's speed: a vehicle that starts at rest behind a moving path catches up sooner, and one
//! on a path at rest meets the bound as it is.

mod common;

use neuroquad_core::neural::NeuralSmcConfig;
use neuroquad_core::params::QBALL_X4;

const STEPS: usize = 600;
const LIMIT_M_S2: f64 = 3.0;

/// The vehicle preset on ideal actuators with a stiff translational loop (`K2 = 0.93`,
/// `k3 = 0.82`).
fn config(limit: bool) -> NeuralSmcConfig {
    let v = common::ideal_vehicle();
    NeuralSmcConfig {
        feedback_limit: limit,
        feedback_limit_m_s2: LIMIT_M_S2,
        gains: neuroquad_core::block::BlockGains {
            k2: [0.93; 3],
            k3: 0.82,
            ..v.gains
        },
        ..v
    }
}

/// The setpoint step ([`common::setpoint_step`]). Returns the largest tilt (rad) and the
/// largest error over the last 6 of the 12 s after it (m).
fn step_response(config: NeuralSmcConfig) -> (f64, f64) {
    let (mut tilt, mut late) = (0.0f64, 0.0f64);
    common::setpoint_step(config, STEPS, |k, x| {
        tilt = tilt.max((x.phi.cos() * x.theta.cos()).acos());
        if k >= STEPS / 2 {
            late = late.max((x.position() - common::SETPOINT).norm());
        }
    });
    (tilt, late)
}

#[test]
fn the_limit_is_off_unless_asked_for() {
    assert!(!NeuralSmcConfig::default().feedback_limit);
    assert_eq!(
        NeuralSmcConfig::default().feedback_limit_per_path_speed,
        0.0
    );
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

/// A 1 m radius circle at 1 m/s, 1 m up.
fn circle(t: f64) -> neuroquad_core::reference::RefPoint {
    let (s, c) = t.sin_cos();
    neuroquad_core::reference::RefPoint {
        pos: nalgebra::Vector3::new(c, s, 1.0),
        vel: nalgebra::Vector3::new(-s, c, 0.0),
        acc: nalgebra::Vector3::new(-c, -s, 0.0),
        yaw: 0.0,
        yaw_rate: 0.0,
    }
}

/// The circle flown from rest at its start (the path already at 1 m/s) with the bound grown
/// by `per_path_speed`: the position error at every step, m.
fn catch_up(per_path_speed: f64) -> Vec<f64> {
    use neuroquad_core::controller::Controller;
    let p = QBALL_X4;
    let v = common::ideal_vehicle();
    let config = NeuralSmcConfig {
        feedback_limit: true,
        feedback_limit_m_s2: 2.74,
        feedback_limit_per_path_speed: per_path_speed,
        gains: neuroquad_core::block::BlockGains {
            k1: [0.78; 3],
            k2: [0.948; 3],
            k3: 0.839,
        },
        ..v
    };
    let mut c = neuroquad_core::neural::NeuralSmc::new(p, config);
    let mut x = neuroquad_core::state::State::at_rest(circle(0.0).pos, 0.0);
    let mut u = neuroquad_core::state::Thrusts::uniform(p.hover_thrust_per_rotor());
    (0..STEPS / 2)
        .map(|k| {
            let t = k as f64 * p.ts;
            let r = neuroquad_core::reference::RefWindow {
                points: [circle(t), circle(t + p.ts), circle(t + 2.0 * p.ts)],
            };
            let e = (x.position() - r.points[0].pos).norm();
            u = c.step(&x, &r, &u).unwrap().thrusts;
            x = neuroquad_core::model::euler_step(&p, &x, &neuroquad_core::mixer::mix(&p, &u));
            e
        })
        .collect()
}

/// When the error first falls below `m` after the start, s.
fn first_below(errors: &[f64], m: f64) -> f64 {
    let k = errors.iter().skip(10).position(|e| *e < m).unwrap() + 10;
    k as f64 * QBALL_X4.ts
}

#[test]
fn a_bound_grown_with_the_path_speed_lets_the_vehicle_catch_up_with_a_moving_path() {
    let grown = catch_up(1.0);
    let bounded = catch_up(0.0);
    let peak = |e: &[f64]| e.iter().cloned().fold(0.0f64, f64::max);
    // Measured: within 5 cm at 0.84 s, at most 0.294 m behind, with the bound grown by 1 m/s^2
    // at the path's 1 m/s; at 1.02 s and 0.335 m with the bound as it is.
    let (on, off) = (first_below(&grown, 0.05), first_below(&bounded, 0.05));
    assert!(on + 0.15 < off, "{on} s against {off} s");
    assert!(
        peak(&grown) < peak(&bounded) - 0.03,
        "{} m against {} m",
        peak(&grown),
        peak(&bounded)
    );
}

#[test]
fn a_path_at_rest_meets_the_bound_as_it_is() {
    let grown = NeuralSmcConfig {
        feedback_limit_per_path_speed: 1.0,
        ..config(true)
    };
    let path = |c: NeuralSmcConfig| {
        let mut xs = Vec::new();
        common::setpoint_step(c, STEPS, |_, x| xs.push(*x));
        xs
    };
    assert_eq!(path(grown), path(config(true)));
}
