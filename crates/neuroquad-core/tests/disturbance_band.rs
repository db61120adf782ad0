//! `disturbance_band`: the velocity disturbance the law rejects passes a slow low-pass kept
//! within a band of the fast one. A hold in a small force that changes every few periods (as
//! turbulence's does) works the rotors less with it, and a large force step is rejected nearly
//! as without it, where the same slow low-pass without the band lets the vehicle drift farther.

mod common;

use nalgebra::Vector3;
use neuroquad_core::controller::{Controller, ImuMeasurement, Measurements};
use neuroquad_core::mixer::mix;
use neuroquad_core::model::{euler_step, rotation_body_to_inertial};
use neuroquad_core::neural::{NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const STEPS: usize = 1500;
const SETTLE: usize = 250;
/// The step of [`hold`]'s large force: at 10 s.
const STEP_AT: usize = 500;
/// The slow low-pass's time constant, s.
const SLOW_S: f64 = 0.3;

fn config(band: bool) -> NeuralSmcConfig {
    NeuralSmcConfig {
        disturbance_band: band,
        disturbance_band_tau_s: SLOW_S,
        disturbance_band_m_s2: 0.5,
        ..common::ideal_vehicle()
    }
}

/// The fast low-pass alone at the slow one's time constant: what the band adds to.
fn slow_without_band() -> NeuralSmcConfig {
    NeuralSmcConfig {
        disturbance_tau_s: SLOW_S,
        ..config(false)
    }
}

/// Hover at 1 m on ideal actuators with the true state, in a horizontal force per unit mass
/// (inertial x and y) that the IMU measures with the delivered thrust (ten samples a period).
/// The force is redrawn every 4 periods (`std` m/s² on each axis) and, from [`STEP_AT`],
/// `step` m/s² more along x. Returns the mean thrust step after the settling steps (N, per
/// rotor and step; up to `STEP_AT`) and the largest position error after the step (m).
fn hold(config: NeuralSmcConfig, std: f64, step: f64) -> (f64, f64) {
    let p = QBALL_X4;
    let mut c = NeuralSmc::new(p, config);
    let at = Vector3::new(0.0, 0.0, 1.0);
    let r = RefWindow::constant(RefPoint::hold(at, 0.0));
    let mut x = State::at_rest(at, 0.0);
    let mut u = Thrusts::uniform(p.hover_thrust_per_rotor());
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let n = Normal::new(0.0, std).unwrap();
    let mut force = Vector3::zeros();
    let (mut step_sum, mut count, mut worst) = (0.0, 0usize, 0.0f64);
    for k in 0..STEPS {
        if k % 4 == 0 {
            force = Vector3::new(n.sample(&mut rng), n.sample(&mut rng), 0.0);
        }
        let d = if k >= STEP_AT {
            force + Vector3::new(step, 0.0, 0.0)
        } else {
            force
        };
        let rot = rotation_body_to_inertial(x.phi, x.theta, x.psi);
        let body = rot.transpose() * d;
        let w = mix(&p, &u);
        let mut m = Measurements::EMPTY;
        for i in 1..=10 {
            m.push_imu(ImuMeasurement {
                t: (k as f64 - 1.0 + i as f64 / 10.0) * p.ts,
                gyro: x.rates(),
                specific_force: body + Vector3::new(0.0, 0.0, w.thrust / p.mass),
            });
        }
        let cmd = c
            .step_measured(&m, &x, &r, &u)
            .map_err(|e| format!("step {k}: {e}"))
            .unwrap();
        if (SETTLE..STEP_AT).contains(&k) {
            step_sum += common::thrust_step(&cmd.thrusts, &u);
            count += 1;
        }
        if k >= STEP_AT {
            worst = worst.max((x.position() - at).norm());
        }
        u = cmd.thrusts;
        let mut next = euler_step(&p, &x, &mix(&p, &u));
        let rot = rotation_body_to_inertial(next.phi, next.theta, next.psi);
        next.set_velocity_body(next.velocity_body() + rot.transpose() * d * p.ts);
        x = next;
    }
    (step_sum / count as f64, worst)
}

#[test]
fn the_band_is_off_unless_asked_for() {
    assert!(!NeuralSmcConfig::default().disturbance_band);
    assert!(!NeuralSmcConfig::vehicle().disturbance_band);
    assert!(!NeuralSmcConfig {
        disturbance_band: true,
        ..NeuralSmcConfig::default()
    }
    .is_paper());
}

#[test]
fn a_small_changing_force_works_the_rotors_less_with_the_band() {
    let (off, _) = hold(config(false), 0.3, 0.0);
    let (on, _) = hold(config(true), 0.3, 0.0);
    // Measured: 0.071 N a step with the band, 0.115 N without.
    assert!(
        on < 0.75 * off,
        "thrust step {on} N with the band, {off} N without"
    );
}

#[test]
fn a_large_force_step_passes_the_band_less_the_band() {
    let (_, fast) = hold(config(false), 0.0, 3.0);
    let (_, banded) = hold(config(true), 0.0, 3.0);
    let (_, slow) = hold(slow_without_band(), 0.0, 3.0);
    // Measured: 0.119 m off without the band, 0.139 m with it, 0.204 m with the slow
    // low-pass alone.
    assert!(
        banded < 1.2 * fast,
        "{banded} m off with the band, {fast} m without"
    );
    assert!(
        slow > 1.25 * banded,
        "{slow} m off with the slow low-pass alone"
    );
}
