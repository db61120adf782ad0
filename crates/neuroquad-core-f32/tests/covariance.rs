//! The covariances of the single-precision core stay symmetric positive definite: the
//! identifier's decoupled EKF (`ekf::NeuronFilter`, two and three weights) under regressors of
//! every scale and long stretches of weak excitation, and the on-board estimator over a two-hour
//! flight (a smooth analytic 3-D motion, IMU samples with white noise and bias random walk,
//! mocap-like and GNSS-like fixes with latency and dropouts). PD is checked in f64 on the f32
//! matrix (Cholesky, eigenvalues), every few steps.
//!
//! `cargo test -p neuroquad-core-f32 --test covariance -- --nocapture` prints what each measures.

use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};
use neuroquad_core_f32::ekf::{EkfConfig, NeuronFilter};
use neuroquad_core_f32::estimator::{
    AttitudeMeasurement, Estimator, EstimatorConfig, ImuSample, Init, PositionMeasurement,
};
use neuroquad_core_f32::model::euler_rate_matrix;
use neuroquad_core_f32::State;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Whether an f32 matrix is exactly symmetric and has a Cholesky factor, and its smallest and
/// largest eigenvalues, in f64. A matrix smaller than 15 x 15 is padded on the diagonal with its
/// own `p[(0, 0)]`, which lies between its extreme eigenvalues, so they are unchanged.
fn spd<const N: usize>(p: &SMatrix<f32, N, N>) -> (bool, bool, f64, f64) {
    let mut m = SMatrix::<f64, 15, 15>::from_diagonal_element(f64::from(p[(0, 0)]));
    for i in 0..N {
        for j in 0..N {
            m[(i, j)] = f64::from(p[(i, j)]);
        }
    }
    let symmetric = *p == p.transpose();
    let eig = m.symmetric_eigenvalues();
    (symmetric, m.cholesky().is_some(), eig.min(), eig.max())
}

/// A regressor of `N` entries spanning six decades, or (in stretches of weak excitation) one
/// direction repeated with a tiny wobble.
fn regressor<const N: usize>(
    rng: &mut ChaCha8Rng,
    k: usize,
    held: &SVector<f32, N>,
) -> SVector<f32, N> {
    if (k / 2000) % 2 == 1 {
        held + SVector::<f32, N>::from_fn(|_, _| 1e-6 * rng.sample::<f32, _>(StandardNormal))
    } else {
        SVector::<f32, N>::from_fn(|_, _| {
            let decade: f32 = rng.random_range(-4.0..2.0);
            rng.sample::<f32, _>(StandardNormal) * 10f32.powf(decade)
        })
    }
}

fn filter_stays_spd<const N: usize>(cfg: &EkfConfig, seed: u64) -> (f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut f = NeuronFilter::<N>::new(cfg);
    let mut w = SVector::<f32, N>::zeros();
    let mut held = SVector::<f32, N>::repeat(0.3);
    let (mut lo, mut hi) = (f64::MAX, 0.0_f64);
    for k in 0..200_000 {
        if k % 2000 == 0 {
            held = regressor(&mut rng, 0, &held);
        }
        let h = regressor(&mut rng, k, &held);
        let e: f32 = rng.sample::<f32, _>(StandardNormal) * 10f32.powf(rng.random_range(-6.0..0.0));
        f.update(&mut w, &h, e, cfg);
        if k % 50 == 0 {
            let (symmetric, chol, min, max) = spd(&f.p);
            assert!(symmetric, "P not symmetric at update {k}: {:?}", f.p);
            assert!(
                chol && min > 0.0,
                "P not positive definite at update {k}: {:?}",
                f.p
            );
            lo = lo.min(min);
            hi = hi.max(max);
        }
        assert!(w.iter().all(|v| v.is_finite()));
    }
    (lo, hi)
}

#[test]
fn the_identifiers_filters_stay_symmetric_positive_definite_in_f32() {
    let rate = EkfConfig::default();
    let vehicle_rate = EkfConfig {
        q: 6e-8,
        r: 6e-5,
        ..EkfConfig::default()
    };
    for (name, cfg) in [("default", rate), ("vehicle rate neurons", vehicle_rate)] {
        let (lo2, hi2) = filter_stays_spd::<2>(&cfg, 1);
        let (lo3, hi3) = filter_stays_spd::<3>(&cfg, 2);
        println!(
            "{name}: eigenvalues of P in [{lo2:.3e}, {hi2:.3e}] (2 weights), [{lo3:.3e}, {hi3:.3e}] (3 weights); bounds [{:e}, {:e}]",
            cfg.p_min, cfg.p_max
        );
        // The bounds hold to the rounding of the largest eigenvalue.
        assert!(hi2 <= f64::from(cfg.p_max) * 1.001 && hi3 <= f64::from(cfg.p_max) * 1.001);
    }
}

const G: f64 = 10.0;

/// A smooth flight: about +-1 m horizontally, 0.3 m vertically, tilts of 0.2-0.25 rad and a
/// yaw that winds at 0.4 rad/s. Position, attitude, body rates and specific force at `t`.
fn truth(
    t: f64,
) -> (
    Vector3<f64>,
    UnitQuaternion<f64>,
    Vector3<f64>,
    Vector3<f64>,
    State,
) {
    let s = |a: f64, w: f64, c: f64| {
        let (sn, co) = (w * t + c).sin_cos();
        (a * sn, a * w * co, -a * w * w * sn)
    };
    let (x, y, z) = (s(1.0, 0.5, 0.0), s(0.8, 0.7, 0.5), s(0.3, 0.9, 0.0));
    let (phi, theta, pw) = (s(0.25, 1.1, 0.0), s(0.2, 0.9, 0.3), s(0.3, 0.6, 0.0));
    let psi = (0.4 * t + pw.0, 0.4 + pw.1);
    let q = UnitQuaternion::from_euler_angles(phi.0, theta.0, psi.0);
    let w_inv = euler_rate_matrix(phi.0 as f32, theta.0 as f32)
        .try_inverse()
        .expect("away from the singularity")
        .cast::<f64>();
    let rates = w_inv * Vector3::new(phi.1, theta.1, psi.1);
    let p = Vector3::new(x.0, y.0, 1.0 + z.0);
    let v = Vector3::new(x.1, y.1, z.1);
    let a = Vector3::new(x.2, y.2, z.2);
    let f = q.inverse() * (a + Vector3::new(0.0, 0.0, G));
    let mut st = State::default();
    st.set_attitude(Vector3::new(phi.0, theta.0, psi.0).cast());
    st.set_rates(rates.cast());
    st.set_position(p.cast());
    st.set_velocity_body((q.inverse() * v).cast());
    (p, q, rates, f, st)
}

fn normal3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::from_fn(|_, _| rng.sample(StandardNormal))
}

/// Fly `seconds` at 500 Hz with fixes at `fix_hz` (position std `pos_std`, attitude when
/// `att_std` is some), `latency` s late, a fraction `dropout` lost; check P every second.
/// Returns (checks, smallest eigenvalue, largest position error).
fn estimator_stays_spd(
    seconds: f64,
    fix_hz: f64,
    pos_std: f64,
    att_std: Option<f64>,
    latency: f64,
    dropout: f64,
    seed: u64,
) -> (usize, f64, f64) {
    let cfg = EstimatorConfig {
        gravity: G as f32,
        ..EstimatorConfig::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let h: f64 = 1.0 / 500.0;
    let init = Init::new(truth(0.0).4);
    let mut est = <Estimator>::new(cfg, &init).expect("valid");
    let (mut bg, mut ba) = (
        normal3(&mut rng) * f64::from(init.std.gyro_bias),
        normal3(&mut rng) * f64::from(init.std.accel_bias),
    );
    let sg = f64::from(cfg.gyro_noise_density) / h.sqrt();
    let sa = f64::from(cfg.accel_noise_density) / h.sqrt();
    let every = (500.0 / fix_hz).round() as usize;
    let lag = (latency * 500.0).round() as usize;
    let mut queue: Vec<(usize, Vector3<f64>, UnitQuaternion<f64>)> = Vec::new();
    let steps = (seconds * 500.0).round() as usize;
    let (mut checks, mut min_eig, mut worst) = (0usize, f64::MAX, 0.0_f64);
    for k in 1..=steps {
        let t = k as f64 * h;
        let (p, q, w, f, _) = truth(t);
        let gyro = w + bg + normal3(&mut rng) * sg;
        let accel = f + ba + normal3(&mut rng) * sa;
        est.propagate(&ImuSample {
            gyro: gyro.cast(),
            accel: accel.cast(),
            dt: h as f32,
        })
        .expect("finite sample");
        bg += normal3(&mut rng) * (f64::from(cfg.gyro_bias_random_walk) * h.sqrt());
        ba += normal3(&mut rng) * (f64::from(cfg.accel_bias_random_walk) * h.sqrt());
        if k % every == 0 && rng.random::<f64>() >= dropout {
            let pos = p + normal3(&mut rng) * pos_std;
            let att =
                q * UnitQuaternion::from_scaled_axis(normal3(&mut rng) * att_std.unwrap_or(0.0));
            queue.push((k, pos, att));
        }
        while let Some(&(km, pos, att)) = queue.first() {
            if km + lag > k {
                break;
            }
            queue.remove(0);
            let age = ((k - km) as f64 * h) as f32;
            est.update_position(&PositionMeasurement {
                position: pos.cast(),
                std: Vector3::repeat(pos_std as f32),
                latency_s: age,
            })
            .expect("position fix accepted");
            if let Some(s) = att_std {
                est.update_attitude(&AttitudeMeasurement {
                    attitude: UnitQuaternion::new_normalize(att.into_inner().cast()),
                    std: s as f32,
                    latency_s: age,
                })
                .expect("attitude fix accepted");
            }
        }
        if k % 500 == 0 {
            let (symmetric, chol, min, _) = spd(est.covariance());
            assert!(symmetric, "P not symmetric at t = {t}");
            assert!(
                chol && min > 0.0,
                "P not positive definite at t = {t}: smallest eigenvalue {min:e}"
            );
            min_eig = min_eig.min(min);
            checks += 1;
            if t > 20.0 {
                worst = worst.max((est.nominal().p.cast::<f64>() - p).norm());
            }
        }
        assert!(
            est.state().is_finite(),
            "the estimate is not finite at t = {t}"
        );
    }
    (checks, min_eig, worst)
}

#[test]
fn the_estimators_covariance_stays_positive_definite_over_two_hours_of_mocap() {
    // 3.6e6 IMU samples; 100 Hz position (1 mm) and attitude (0.5 deg), 10 ms late.
    let (checks, min_eig, worst) = estimator_stays_spd(
        7200.0,
        100.0,
        1e-3,
        Some(0.5_f64.to_radians()),
        0.010,
        0.0,
        7,
    );
    println!(
        "mocap, 2 h: {checks} checks, smallest eigenvalue of P {min_eig:.3e}, largest position error {:.2} mm",
        worst * 1e3
    );
    assert_eq!(checks, 7200);
    assert!(worst < 0.01, "position error {worst} m");
}

#[test]
fn the_estimators_covariance_stays_positive_definite_with_gnss_like_fixes() {
    // 5 Hz position only, 0.5 m, 100 ms late, 30 % lost: the covariance grows most between fixes.
    let (checks, min_eig, worst) = estimator_stays_spd(1200.0, 5.0, 0.5, None, 0.100, 0.3, 11);
    println!(
        "GNSS-like, 20 min: {checks} checks, smallest eigenvalue of P {min_eig:.3e}, largest position error {worst:.3} m"
    );
    assert_eq!(checks, 1200);
    assert!(worst < 2.5, "position error {worst} m");
}
