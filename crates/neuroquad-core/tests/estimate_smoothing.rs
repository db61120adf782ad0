//! `estimate_smoothing`: the law of `neural-smc-vehicle` sees the estimate with the steps an
//! estimator makes at each position fix spread over a low-pass, the part of its change the
//! IMU explains passed at once. A hold whose estimate steps at 4 Hz fixes (as a GNSS-aided
//! filter's does) works the rotors several times less with it, the hold as tight; without
//! IMU samples the option changes nothing.

mod common;

use nalgebra::Vector3;
use neuroquad_core::controller::{Controller, ImuMeasurement, Measurements};
use neuroquad_core::measurements::PositionFix;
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
/// Control periods between fixes: 4 Hz at the Q-ball's 50 Hz.
const FIX_EVERY: usize = 12;

fn config(smoothing: bool) -> NeuralSmcConfig {
    NeuralSmcConfig {
        estimate_smoothing: smoothing,
        // Half the fix interval: 0.12 s.
        estimate_smoothing_per_fix: 0.5,
        ..common::ideal_vehicle()
    }
}

/// Hover at 1 m on ideal actuators. The estimate is the true state plus an error in
/// position (`std_p` m) and inertial velocity (`std_v` m/s) that a new fix redraws every
/// `FIX_EVERY` periods and that holds in between (the IMU propagates the estimate exactly
/// between fixes). The controller receives ten IMU samples a period (the true rates and the
/// delivered thrust's specific force), or none. Returns the mean thrust step (N, per rotor
/// and step) and the true position RMSE (m) after the settling steps.
fn hover_with_fix_steps(config: NeuralSmcConfig, imu: bool, std_p: f64, std_v: f64) -> (f64, f64) {
    let p = QBALL_X4;
    let mut c = NeuralSmc::new(p, config);
    let hold = Vector3::new(0.0, 0.0, 1.0);
    let r = RefWindow::constant(RefPoint::hold(hold, 0.0));
    let mut x = State::at_rest(hold, 0.0);
    let mut prev = x;
    let mut u = Thrusts::uniform(p.hover_thrust_per_rotor());
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (np, nv) = (
        Normal::new(0.0, std_p).unwrap(),
        Normal::new(0.0, std_v).unwrap(),
    );
    let (mut ep, mut ev) = (Vector3::zeros(), Vector3::zeros());
    let (mut step_sum, mut sq, mut n) = (0.0, 0.0, 0usize);
    for k in 0..STEPS {
        if k % FIX_EVERY == 0 {
            ep = Vector3::from_fn(|_, _| np.sample(&mut rng));
            ev = Vector3::from_fn(|_, _| nv.sample(&mut rng));
        }
        let mut seen = x;
        seen.set_position(x.position() + ep);
        let rot = rotation_body_to_inertial(x.phi, x.theta, x.psi);
        seen.set_velocity_body(x.velocity_body() + rot.transpose() * ev);
        let mut m = Measurements::EMPTY;
        m.fix = Some(PositionFix {
            position: seen.position(),
            attitude: None,
            age_s: 0.0,
            new: k % FIX_EVERY == 0,
        });
        if imu {
            let w = mix(&p, &u);
            for i in 1..=10 {
                let s = i as f64 / 10.0;
                m.push_imu(ImuMeasurement {
                    t: (k as f64 - 1.0 + s) * p.ts,
                    gyro: prev.rates() * (1.0 - s) + x.rates() * s,
                    specific_force: Vector3::new(0.0, 0.0, w.thrust / p.mass),
                });
            }
        }
        let cmd = c
            .step_measured(&m, &seen, &r, &u)
            .map_err(|e| format!("step {k}: {e}"))
            .unwrap();
        if k >= SETTLE {
            step_sum += common::thrust_step(&cmd.thrusts, &u);
            sq += (x.position() - hold).norm_squared();
            n += 1;
        }
        u = cmd.thrusts;
        prev = x;
        x = euler_step(&p, &x, &mix(&p, &u));
    }
    (step_sum / n as f64, (sq / n as f64).sqrt())
}

#[test]
fn the_smoothing_is_off_unless_asked_for() {
    assert!(!NeuralSmcConfig::default().estimate_smoothing);
    assert!(!NeuralSmcConfig {
        estimate_smoothing: true,
        ..NeuralSmcConfig::default()
    }
    .is_paper());
}

#[test]
fn fix_steps_work_the_rotors_less_with_the_smoothing() {
    // 1 cm and 1 cm/s of error redrawn at every fix. Measured: 0.066 N a step without the
    // smoothing, 0.018 N with it at half the fix interval; the hold 14.4 mm and 13.6 mm.
    let (step_off, rmse_off) = hover_with_fix_steps(config(false), true, 0.01, 0.01);
    let (step_on, rmse_on) = hover_with_fix_steps(config(true), true, 0.01, 0.01);
    assert!(
        step_on < 0.35 * step_off,
        "thrust step {step_on} N with the smoothing, {step_off} N without"
    );
    assert!(rmse_on < rmse_off, "{rmse_on} m, {rmse_off} m");
}

#[test]
fn without_imu_samples_the_option_changes_nothing() {
    let off = hover_with_fix_steps(config(false), false, 0.01, 0.01);
    let on = hover_with_fix_steps(config(true), false, 0.01, 0.01);
    assert_eq!(off, on);
}
