//! Block A's rate feed-forward under a noisy estimate (`neural-smc-vehicle`'s
//! `tilt_rate_reference`). The roll/pitch references of the red boxes (eqs. 18-20) are the
//! path's acceleration plus a feedback on the estimated velocity; eq. 10 takes their rate from
//! their one-step difference, so the step-to-step change of that feedback, a differentiated
//! estimate, enters the rate reference and, through block B, the moments. With the option the
//! feed-forward is the targets' own rate (the path's jerk; zero for a hold) plus a share of
//! the rest: on a still reference with white noise on the state the law receives, the body
//! rates and the rotor work fall; off, the law is unchanged.

mod common;

use nalgebra::Vector3;
use neuroquad_core::controller::Controller;
use neuroquad_core::mixer::mix;
use neuroquad_core::model::euler_step;
use neuroquad_core::neural::{NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const STEPS: usize = 1500;
const SETTLE: usize = 250;

/// The preset on ideal actuators, the option on with `share` or off (`None`).
fn config(share: Option<f64>) -> NeuralSmcConfig {
    NeuralSmcConfig {
        tilt_rate_reference: share.is_some(),
        tilt_rate_feedback_share: share.unwrap_or(0.0),
        ..common::ideal_vehicle()
    }
}

/// Hover at 1 m on ideal actuators; the controller receives the true state with white noise
/// of `std` m/s on each body velocity. Returns the RMS of the true roll and pitch rates
/// (rad/s), the mean thrust step (N, per rotor and step) and the position RMSE (m) after the
/// settling steps.
fn hover_with_velocity_noise(config: NeuralSmcConfig, std: f64) -> (f64, f64, f64) {
    let p = QBALL_X4;
    let mut c = NeuralSmc::new(p, config);
    let hold = Vector3::new(0.0, 0.0, 1.0);
    let r = RefWindow::constant(RefPoint::hold(hold, 0.0));
    let mut x = State::at_rest(hold, 0.0);
    let mut u = Thrusts::uniform(p.hover_thrust_per_rotor());
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let noise = Normal::new(0.0, std).unwrap();
    let (mut rates, mut step_sum, mut sq, mut n) = (0.0, 0.0, 0.0, 0usize);
    for k in 0..STEPS {
        let mut seen = x;
        seen.u += noise.sample(&mut rng);
        seen.v += noise.sample(&mut rng);
        seen.w += noise.sample(&mut rng);
        let cmd = c
            .step(&seen, &r, &u)
            .map_err(|e| format!("step {k}: {e}"))
            .unwrap();
        if k >= SETTLE {
            rates += x.p * x.p + x.q * x.q;
            step_sum += common::thrust_step(&cmd.thrusts, &u);
            sq += (x.position() - hold).norm_squared();
            n += 1;
        }
        u = cmd.thrusts;
        x = euler_step(&p, &x, &mix(&p, &u));
    }
    let n = n as f64;
    ((rates / n).sqrt(), step_sum / n, (sq / n).sqrt())
}

#[test]
fn the_option_is_off_unless_asked_for() {
    assert!(!NeuralSmcConfig::default().tilt_rate_reference);
    assert!(!NeuralSmcConfig {
        tilt_rate_reference: true,
        ..NeuralSmcConfig::default()
    }
    .is_paper());
    // A share of 1 keeps the whole one-step difference: the law without the option.
    let a = hover_with_velocity_noise(config(Some(1.0)), 0.005);
    let b = hover_with_velocity_noise(config(None), 0.005);
    assert!(
        (a.0 - b.0).abs() <= 1e-12 * b.0 && (a.1 - b.1).abs() <= 1e-12 * b.1,
        "{a:?} {b:?}"
    );
}

/// Hover on ideal actuators with white noise of `std` m/s on each body velocity the law
/// receives, the law at the received state (no delay prediction, no rate observer). Returns the
/// RMS over the steps after the warm-up of block A's feed-forward, `B1 x2r + (1 − K1) z1`: the
/// step the references block A steers to move by (eq. 10; `x2r` from the telemetry's
/// `s1 = ω − x2r`).
fn feed_forward_rms(share: Option<f64>, std: f64) -> f64 {
    use neuroquad_core::block::b1_inverse;
    let config = NeuralSmcConfig {
        delay_compensation: false,
        rate_observer: false,
        ..config(share)
    };
    let k1 = config.gains.k1;
    let p = QBALL_X4;
    let mut c = NeuralSmc::new(p, config);
    let names: Vec<&str> = c.signals().iter().map(|s| s.name).collect();
    let col = |n: &str| names.iter().position(|m| *m == n).unwrap();
    let (s1, z1) = (col("s1_1"), col("z1_1"));
    let mut tel = vec![0.0; names.len()];
    let hold = Vector3::new(0.0, 0.0, 1.0);
    let r = RefWindow::constant(RefPoint::hold(hold, 0.0));
    let mut x = State::at_rest(hold, 0.0);
    let mut u = Thrusts::uniform(p.hover_thrust_per_rotor());
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let noise = Normal::new(0.0, std).unwrap();
    let (mut sq, mut n) = (0.0, 0usize);
    for k in 0..400 {
        let mut seen = x;
        seen.u += noise.sample(&mut rng);
        seen.v += noise.sample(&mut rng);
        seen.w += noise.sample(&mut rng);
        let cmd = c.step(&seen, &r, &u).unwrap();
        c.telemetry(&mut tel);
        if k >= 20 {
            let s = Vector3::new(tel[s1], tel[s1 + 1], tel[s1 + 2]);
            let z = Vector3::new(tel[z1], tel[z1 + 1], tel[z1 + 2]);
            let x2r = seen.rates() - s;
            let b1 = b1_inverse(p.ts, seen.phi, seen.theta)
                .unwrap()
                .try_inverse()
                .unwrap();
            let ff = b1 * x2r + (Vector3::repeat(1.0) - Vector3::from(k1)).component_mul(&z);
            sq += ff.x * ff.x + ff.y * ff.y;
            n += 1;
        }
        u = cmd.thrusts;
        x = euler_step(&p, &x, &mix(&p, &u));
    }
    (sq / n as f64).sqrt()
}

#[test]
fn on_a_still_reference_the_feed_forward_carries_no_differentiated_estimate() {
    // 2 mm/s of white noise on each body velocity. Measured: 2.03e-3 rad a step without the
    // option (the references' one-step difference), 4e-16 with the path's rate alone (zero
    // for a hold), 5.5e-4 with the preset's share (0.317) of the rest: 0.86 of the share.
    let off = feed_forward_rms(None, 0.002);
    let on = feed_forward_rms(Some(0.0), 0.002);
    let share = NeuralSmcConfig::vehicle().tilt_rate_feedback_share;
    let shared = feed_forward_rms(Some(share), 0.002);
    assert!(off > 1e-3, "{off}");
    assert!(on < 1e-12, "{on} rad a step, {off} without the option");
    assert!(
        shared > 0.8 * share * off && shared < 1.2 * share * off,
        "{shared} rad a step with the preset's share {share}, {off} without the option"
    );
    // Without noise the references do not move and there is nothing to feed forward.
    assert!(feed_forward_rms(None, 0.0) < 1e-12);
}

#[test]
fn the_presets_share_holds_tighter_for_no_more_rotor_work_under_velocity_noise() {
    // 5 mm/s of white noise on each body velocity. Measured: rates 0.326 against 0.619 rad/s,
    // 0.107 against 0.197 N a step, the hold 8.7 against 16.5 mm.
    let (rates_off, step_off, rmse_off) = hover_with_velocity_noise(config(None), 0.005);
    let share = NeuralSmcConfig::vehicle().tilt_rate_feedback_share;
    let (rates_on, step_on, rmse_on) = hover_with_velocity_noise(config(Some(share)), 0.005);
    assert!(
        rates_on < 0.65 * rates_off,
        "{rates_on} rad/s, {rates_off} without"
    );
    assert!(
        step_on < 0.65 * step_off,
        "{step_on} N, {step_off} N without"
    );
    assert!(
        rmse_on < 0.65 * rmse_off,
        "{rmse_on} m, {rmse_off} m without"
    );
}
