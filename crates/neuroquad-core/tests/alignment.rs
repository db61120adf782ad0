//! The pre-flight alignment (`estimator::align`): the IMU's means at rest as two updates of the
//! filter's start. The gyro bias is learnt to the noise of the mean, the vertical accelerometer
//! bias too, a wrong start tilt is levelled, and a filter aligned at rest holds its tilt where
//! the unaligned one drifts at the gyro bias.

use nalgebra::{UnitQuaternion, Vector3};
use neuroquad_core::estimator::{
    align, AtRest, Estimator, EstimatorConfig, EstimatorError, HorizonConfig, HorizonEstimator,
    ImuSample, Init, IBA, IBG,
};
use neuroquad_core::State;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const DT: f64 = 0.002;

fn gyro_bias() -> Vector3<f64> {
    Vector3::new(0.02, -0.015, 0.01)
}

fn accel_bias() -> Vector3<f64> {
    Vector3::new(0.1, -0.15, 0.2)
}

fn normal3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::from_fn(|_, _| StandardNormal.sample(rng))
}

/// `seconds` of samples at rest, level, of an IMU with the configuration's densities and the
/// biases above.
fn samples(cfg: &EstimatorConfig, seconds: f64, seed: u64) -> Vec<ImuSample> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let root = DT.sqrt();
    (0..(seconds / DT).round() as usize)
        .map(|_| ImuSample {
            gyro: gyro_bias() + normal3(&mut rng) * (cfg.gyro_noise_density / root),
            accel: Vector3::new(0.0, 0.0, cfg.gravity)
                + accel_bias()
                + normal3(&mut rng) * (cfg.accel_noise_density / root),
            dt: DT,
        })
        .collect()
}

fn means(s: &[ImuSample]) -> AtRest {
    let n = s.len() as f64;
    AtRest {
        gyro_mean: s.iter().map(|x| x.gyro).sum::<Vector3<f64>>() / n,
        accel_mean: s.iter().map(|x| x.accel).sum::<Vector3<f64>>() / n,
        duration_s: n * DT,
    }
}

fn level_start() -> Init {
    Init::new(State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.3))
}

/// The tilt between two attitudes, rad.
fn tilt_error(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let z = Vector3::z();
    (a * z).angle(&(b * z))
}

#[test]
fn the_gyro_bias_and_the_vertical_accelerometer_bias_are_learnt_to_the_noise_of_the_mean() {
    let cfg = EstimatorConfig::default();
    let init = level_start();
    let rest = means(&samples(&cfg, 1.0, 1));
    let (aligned, p) = align(&init, &init.covariance(), &cfg, &rest).unwrap();
    let sg = cfg.gyro_noise_density / rest.duration_s.sqrt();
    let sa = cfg.accel_noise_density / rest.duration_s.sqrt();
    let eg = aligned.gyro_bias - gyro_bias();
    println!("gyro bias error {eg:?} (mean's noise {sg:.2e} rad/s; prior 1 deg/s = 1.7e-2)");
    for i in 0..3 {
        assert!(eg[i].abs() < 4.0 * sg, "axis {i}: {}", eg[i]);
        // The posterior is the mean's noise (the prior is 100 times wider).
        let sd = p[(IBG + i, IBG + i)].sqrt();
        assert!((sd / sg - 1.0).abs() < 0.01, "axis {i}: {sd} against {sg}");
    }
    let ez = aligned.accel_bias[2] - accel_bias()[2];
    println!("vertical accelerometer bias error {ez:.2e} m/s² (mean's noise {sa:.2e})");
    assert!(ez.abs() < 4.0 * sa);
    assert!(p[(IBA + 2, IBA + 2)].sqrt() < 1.01 * sa);
    // Horizontally, tilt and bias are one number at rest: their sum is what the mean says.
    let q = UnitQuaternion::from_euler_angles(
        aligned.state.phi,
        aligned.state.theta,
        aligned.state.psi,
    );
    let predicted = q.inverse() * Vector3::new(0.0, 0.0, cfg.gravity) + aligned.accel_bias;
    let miss = predicted - rest.accel_mean;
    println!("predicted specific force less the mean {miss:?}");
    assert!(miss.norm() < 4.0 * sa);
    // The heading is not observed at rest: the yaw moves only at second order in the levelling
    // (1e-5 rad here); the position is left as it was.
    assert!((aligned.state.psi - 0.3).abs() < 1e-4);
    assert_eq!(aligned.state.position(), init.state.position());
}

#[test]
fn a_wrong_start_tilt_is_levelled_by_the_accelerometer() {
    // The start is 0.05 rad off in roll with 0.1 rad of uncertainty, the accelerometer's bias
    // known to 1e-4 m/s²: the accelerometer's mean levels the start (the sign of the model's
    // Jacobian).
    let cfg = EstimatorConfig {
        initial_std: neuroquad_core::estimator::InitialStd {
            attitude: 0.1,
            accel_bias: 1e-4,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut init = level_start();
    init.state.phi = 0.05;
    init.std = cfg.initial_std;
    let mut rest = means(&samples(&cfg, 1.0, 2));
    rest.accel_mean -= accel_bias();
    let (aligned, _) = align(&init, &init.covariance(), &cfg, &rest).unwrap();
    println!(
        "roll {:.2e} rad, pitch {:.2e} rad after alignment (0.05 before)",
        aligned.state.phi, aligned.state.theta
    );
    assert!(aligned.state.phi.abs() < 1e-3 && aligned.state.theta.abs() < 1e-3);
}

#[test]
fn an_aligned_filter_holds_its_tilt_at_rest_where_the_unaligned_one_drifts_at_the_gyro_bias() {
    let cfg = EstimatorConfig::default();
    let init = level_start();
    let rest = means(&samples(&cfg, 1.0, 3));
    let (aligned, p0) = align(&init, &init.covariance(), &cfg, &rest).unwrap();
    let truth = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3);
    let flight = samples(&cfg, 2.0, 4);
    let mut plain = Estimator::<8>::new(cfg, &init).unwrap();
    let mut replay = Estimator::<8>::with_covariance(cfg, &aligned, &p0).unwrap();
    let mut horizon = HorizonEstimator::<16>::new(
        HorizonConfig {
            filter: cfg,
            fusion_period_s: 0.01,
            delay_s: 0.02,
        },
        &init,
    )
    .unwrap();
    horizon.reset_with_covariance(&aligned, &p0).unwrap();
    for s in &flight {
        plain.propagate(s).unwrap();
        replay.propagate(s).unwrap();
        horizon.propagate(s).unwrap();
    }
    let e_plain = tilt_error(&plain.nominal().q, &truth);
    let e_replay = tilt_error(&replay.nominal().q, &truth);
    let e_horizon = tilt_error(&horizon.output().q, &truth);
    println!(
        "tilt error after 2 s at rest: {e_plain:.2e} rad unaligned, {e_replay:.2e} aligned (ekf), {e_horizon:.2e} aligned (ekf-horizon)"
    );
    // Unaligned: the roll/pitch bias (0.025 rad/s) integrates to about 0.05 rad.
    assert!(e_plain > 0.03);
    // Aligned: the tilt the levelling left (the share of the horizontal accelerometer bias the
    // prior gives the tilt, about a fifth of 0.018 rad), and no drift.
    let q0 = UnitQuaternion::from_euler_angles(
        aligned.state.phi,
        aligned.state.theta,
        aligned.state.psi,
    );
    let left = tilt_error(&q0, &truth);
    println!("tilt error left by the levelling {left:.2e} rad");
    assert!(left < 5e-3);
    for e in [e_replay, e_horizon] {
        assert!((e - left).abs() < 5e-4, "{e} against {left}");
    }
}

#[test]
fn a_bad_mean_or_duration_is_refused_by_name() {
    let cfg = EstimatorConfig::default();
    let init = level_start();
    let p0 = init.covariance();
    let good = means(&samples(&cfg, 0.1, 5));
    let cases = [
        (
            AtRest {
                duration_s: 0.0,
                ..good
            },
            EstimatorError::NotPositive("duration_s"),
        ),
        (
            AtRest {
                duration_s: f64::NAN,
                ..good
            },
            EstimatorError::NonFinite("duration_s"),
        ),
        (
            AtRest {
                gyro_mean: Vector3::new(f64::NAN, 0.0, 0.0),
                ..good
            },
            EstimatorError::NonFinite("gyro_mean"),
        ),
        (
            AtRest {
                accel_mean: Vector3::new(0.0, f64::INFINITY, 0.0),
                ..good
            },
            EstimatorError::NonFinite("accel_mean"),
        ),
    ];
    for (rest, want) in cases {
        assert_eq!(align(&init, &p0, &cfg, &rest).err(), Some(want));
    }
}
