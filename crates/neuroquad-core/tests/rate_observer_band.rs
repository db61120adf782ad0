//! The body-rate observer under a rotational model error (`rate_observer.band`): the observer
//! predicts the rates with the identified model and corrects by a share `L` of the measured
//! ones, so an angular acceleration the model mispredicts biases the rates the law reads by
//! about `(1 − L) / L` times the per-period error, and the sliding mode steers those rates
//! instead of the vehicle's. Here the vehicle is 1.5 times as hard to turn as believed and
//! starts at rest on a circle that already moves at 1 m/s, so it rolls into the catch-up, out
//! of it and into the turn with large moments: with the observed rates kept within a band of
//! the measured ones it settles on the circle, without the band it lags its attitude
//! references and swings. With the model exact the band never acts.

mod common;

use nalgebra::Vector3;
use neuroquad_core::block::BlockGains;
use neuroquad_core::controller::Controller;
use neuroquad_core::mixer::mix;
use neuroquad_core::model::euler_step;
use neuroquad_core::neural::{NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::{Params, QBALL_X4};
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};

/// Control periods flown (8 s).
const STEPS: usize = 400;
/// The error counts from here on (2 s): the catch-up from rest is left out.
const SETTLE: usize = 100;
const BAND_RAD_S: f64 = 0.1;

/// A 1 m radius circle at 1 m/s, 1 m up.
fn circle(t: f64) -> RefPoint {
    let (s, c) = t.sin_cos();
    RefPoint {
        pos: Vector3::new(c, s, 1.0),
        vel: Vector3::new(-s, c, 0.0),
        acc: Vector3::new(-c, -s, 0.0),
        yaw: 0.0,
        yaw_rate: 0.0,
    }
}

/// The vehicle preset on ideal actuators with the bounded velocity-error feedback and a fast
/// translational loop (the preset's gains; the bound not grown with the path's speed), the
/// band on or off.
fn config(band: bool) -> NeuralSmcConfig {
    let v = common::ideal_vehicle();
    NeuralSmcConfig {
        feedback_limit: true,
        feedback_limit_m_s2: 2.74,
        feedback_limit_per_path_speed: 0.0,
        rate_observer_band: band,
        rate_observer_band_rad_s: BAND_RAD_S,
        gains: BlockGains {
            k1: [0.78; 3],
            k2: [0.948; 3],
            k3: 0.839,
        },
        ..v
    }
}

/// The circle flown from rest at its start by a plant whose inertia is `scale` times the
/// believed one: the position error at every step, m.
fn fly(band: bool, scale: f64) -> Vec<f64> {
    let believed = QBALL_X4;
    let plant = Params {
        inertia: believed.inertia.map(|i| i * scale),
        ..believed
    };
    let ts = believed.ts;
    let mut c = NeuralSmc::new(believed, config(band));
    let mut x = State::at_rest(circle(0.0).pos, 0.0);
    let mut u = Thrusts::uniform(believed.hover_thrust_per_rotor());
    let mut errors = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        let t = k as f64 * ts;
        let r = RefWindow {
            points: [circle(t), circle(t + ts), circle(t + 2.0 * ts)],
        };
        errors.push((x.position() - r.points[0].pos).norm());
        let cmd = c
            .step(&x, &r, &u)
            .map_err(|e| format!("step {k}: {e}"))
            .unwrap();
        u = cmd.thrusts;
        x = euler_step(&plant, &x, &mix(&plant, &u));
    }
    errors
}

fn rmse_after_settle(errors: &[f64]) -> f64 {
    let tail = &errors[SETTLE..];
    (tail.iter().map(|e| e * e).sum::<f64>() / tail.len() as f64).sqrt()
}

#[test]
fn the_band_is_off_unless_asked_for() {
    assert!(!NeuralSmcConfig::default().rate_observer_band);
}

#[test]
fn a_banded_observer_settles_a_vehicle_harder_to_turn_than_believed() {
    let on = rmse_after_settle(&fly(true, 1.5));
    let off = rmse_after_settle(&fly(false, 1.5));
    // Measured: 33.4 mm with the band, 84.0 mm without.
    assert!(on < 0.5 * off, "{on} m against {off} m");
    assert!(on < 0.04, "{on} m");
}

#[test]
fn with_the_model_exact_the_band_never_acts() {
    assert_eq!(fly(true, 1.0), fly(false, 1.0));
}
