//! The horizon filter (`HorizonEstimator`) against a known truth and against the replaying
//! filter (`Estimator`) on the same samples: a smooth analytic 3-D flight, a 500 Hz IMU with
//! the data sheet's noise and bias random walk, 100 Hz mocap frames (1 mm, 0.5 deg) delivered
//! 10 ms late.
//!
//! `cargo test -p neuroquad-core --test horizon -- --nocapture` prints what each test measures.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use neuroquad_core::estimator::{
    Estimator, EstimatorConfig, HorizonConfig, HorizonEstimator, ImuSample, Init, PoseMeasurement,
    IP, ITH, IV,
};
use neuroquad_core::model::euler_rate_matrix;
use neuroquad_core::State;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

const G: f64 = 10.0;
const IMU_HZ: f64 = 500.0;
const FIX_EVERY: usize = 5; // 100 Hz
const LATENCY: f64 = 0.010;
const POS_STD: f64 = 1e-3;

/// The true motion at `t`: position, velocity, attitude, body rates, specific force.
struct Truth {
    p: Vector3<f64>,
    v: Vector3<f64>,
    q: UnitQuaternion<f64>,
    w: Vector3<f64>,
    f: Vector3<f64>,
}

fn sinus(a: f64, w: f64, c: f64, t: f64) -> (f64, f64, f64) {
    let (s, co) = (w * t + c).sin_cos();
    (a * s, a * w * co, -a * w * w * s)
}

/// About +-1 m, up to 0.9 m/s, tilts of 0.2-0.25 rad, yaw winding at 0.4 rad/s.
fn truth(t: f64) -> Truth {
    let x = sinus(1.0, 0.5, 0.0, t);
    let y = sinus(0.8, 0.7, 0.5, t);
    let z = sinus(0.3, 0.9, 0.0, t);
    let phi = sinus(0.25, 1.1, 0.0, t);
    let theta = sinus(0.2, 0.9, 0.3, t);
    let psi_w = sinus(0.3, 0.6, 0.0, t);
    let psi = (0.4 * t + psi_w.0, 0.4 + psi_w.1);
    let rates = Vector3::new(phi.1, theta.1, psi.1);
    let w = euler_rate_matrix(phi.0, theta.0).try_inverse().unwrap() * rates;
    let q = UnitQuaternion::from_euler_angles(phi.0, theta.0, psi.0);
    let a = Vector3::new(x.2, y.2, z.2);
    Truth {
        p: Vector3::new(x.0, y.0, 1.0 + z.0),
        v: Vector3::new(x.1, y.1, z.1),
        q,
        w,
        f: q.inverse() * (a + Vector3::new(0.0, 0.0, G)),
    }
}

fn initial() -> Init {
    let tr = truth(0.0);
    let (phi, theta, psi) = tr.q.euler_angles();
    let mut s = State {
        phi,
        theta,
        psi,
        ..State::default()
    };
    s.set_position(tr.p);
    s.set_velocity_body(tr.q.inverse() * tr.v);
    Init::new(s)
}

fn normal3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::from_fn(|_, _| rng.sample(StandardNormal))
}

/// The sensors' stream of one run: each IMU sample with the frames delivered at its instant.
fn stream(seed: u64, seconds: f64) -> Vec<(ImuSample, Vec<PoseMeasurement>)> {
    let cfg = EstimatorConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let h = 1.0 / IMU_HZ;
    let init = initial();
    let mut bg = normal3(&mut rng) * init.std.gyro_bias;
    let mut ba = normal3(&mut rng) * init.std.accel_bias;
    let att_std = 0.5_f64.to_radians();
    let mut queue: Vec<(f64, Vector3<f64>, UnitQuaternion<f64>)> = Vec::new();
    let mut out = Vec::new();
    for k in 1..=(seconds * IMU_HZ).round() as usize {
        let t = k as f64 * h;
        let tr = truth(t);
        let gyro = tr.w + bg + normal3(&mut rng) * (cfg.gyro_noise_density / h.sqrt());
        let accel = tr.f + ba + normal3(&mut rng) * (cfg.accel_noise_density / h.sqrt());
        bg += normal3(&mut rng) * (cfg.gyro_bias_random_walk * h.sqrt());
        ba += normal3(&mut rng) * (cfg.accel_bias_random_walk * h.sqrt());
        if k % FIX_EVERY == 0 {
            let p = tr.p + normal3(&mut rng) * POS_STD;
            let q = tr.q * UnitQuaternion::from_scaled_axis(normal3(&mut rng) * att_std);
            queue.push((t, p, q));
        }
        let mut fixes = Vec::new();
        while let Some(&(tm, p, q)) = queue.first() {
            if tm + LATENCY > t + 1e-9 {
                break;
            }
            queue.remove(0);
            fixes.push(PoseMeasurement {
                position: p,
                position_std: Vector3::repeat(POS_STD),
                attitude: q,
                attitude_std: att_std,
                latency_s: t - tm,
            });
        }
        out.push((ImuSample { gyro, accel, dt: h }, fixes));
    }
    out
}

fn horizon_cfg() -> HorizonConfig {
    HorizonConfig {
        filter: EstimatorConfig::default(),
        fusion_period_s: 0.01,
        delay_s: LATENCY + 1.0 / IMU_HZ,
    }
}

/// Chi-square quantile (Wilson-Hilferty; relative error under 1e-3 for k > 100).
fn chi2_quantile(k: f64, z: f64) -> f64 {
    let c = 2.0 / (9.0 * k);
    k * (1.0 - c + z * c.sqrt()).powi(3)
}

#[test]
fn nees_at_the_horizon_lies_inside_its_chi_square_bounds() {
    // The filter's state at its horizon against the truth of that instant, 12 seeds x 180 s
    // after a 20 s start, each group sampled where its normalised errors have decorrelated
    // (as the replaying filter's test: position and velocity every 1 s, attitude every 10 s).
    let spacing = [1.0, 1.0, 10.0];
    let (mut sum, mut n) = ([0.0_f64; 3], [0usize; 3]);
    let mut last = -1.0;
    for seed in 0..12 {
        let mut e = <HorizonEstimator>::new(horizon_cfg(), &initial()).unwrap();
        for (s, fixes) in stream(200 + seed, 200.0) {
            e.propagate(&s).unwrap();
            for f in &fixes {
                e.update_pose(f).unwrap();
            }
            let th = e.horizon();
            if th < 20.0 - 1e-9 || th == last {
                continue;
            }
            last = th;
            let (x, tr) = (e.nominal(), truth(th));
            let errors = [
                (IP, tr.p - x.p),
                (IV, tr.v - x.v),
                (ITH, (x.q.inverse() * tr.q).scaled_axis()),
            ];
            for (i, (off, err)) in errors.iter().enumerate() {
                if ((th / spacing[i]).round() * spacing[i] - th).abs() < 1e-9 {
                    let p: Matrix3<f64> = e.covariance().fixed_view::<3, 3>(*off, *off).into();
                    sum[i] += err.dot(&p.cholesky().unwrap().solve(err));
                    n[i] += 1;
                }
            }
        }
        assert_eq!(e.rejected(), 0);
    }
    for (i, name) in ["position", "velocity", "attitude"].iter().enumerate() {
        let m = n[i] as f64;
        let (lo, hi) = (
            chi2_quantile(3.0 * m, -2.576) / m,
            chi2_quantile(3.0 * m, 2.576) / m,
        );
        let mean = sum[i] / m;
        println!(
            "{name}: mean NEES {mean:.3} over {} samples (99 % bounds [{lo:.3}, {hi:.3}])",
            n[i]
        );
        assert!(
            mean > lo && mean < hi,
            "{name} NEES {mean} outside [{lo}, {hi}]"
        );
    }
}

/// RMS over the run (after 5 s) of position, velocity and attitude errors of the present
/// estimate, for the horizon filter, the replaying filter, and of their difference.
fn present_errors(seed: u64) -> [[f64; 3]; 3] {
    let mut h = <HorizonEstimator>::new(horizon_cfg(), &initial()).unwrap();
    let mut r = <Estimator>::new(EstimatorConfig::default(), &initial()).unwrap();
    let h_s = 1.0 / IMU_HZ;
    let mut sq = [[0.0; 3]; 3];
    let mut n = 0.0;
    for (k, (s, fixes)) in stream(seed, 60.0).into_iter().enumerate() {
        h.propagate(&s).unwrap();
        r.propagate(&s).unwrap();
        for f in &fixes {
            h.update_pose(f).unwrap();
            r.update_pose(f).unwrap();
        }
        let t = (k + 1) as f64 * h_s;
        if t < 5.0 {
            continue;
        }
        let tr = truth(t);
        let (xh, xr) = (h.output(), *r.nominal());
        let d = |a: &neuroquad_core::estimator::Nominal,
                 p: &Vector3<f64>,
                 v: &Vector3<f64>,
                 q: &UnitQuaternion<f64>| {
            [
                (a.p - p).norm_squared(),
                (a.v - v).norm_squared(),
                (a.q.inverse() * q).angle().powi(2),
            ]
        };
        let rows = [
            d(&xh, &tr.p, &tr.v, &tr.q),
            d(&xr, &tr.p, &tr.v, &tr.q),
            d(&xh, &xr.p, &xr.v, &xr.q),
        ];
        for (acc, row) in sq.iter_mut().zip(rows) {
            for (a, v) in acc.iter_mut().zip(row) {
                *a += v;
            }
        }
        n += 1.0;
    }
    sq.map(|row| row.map(|v| (v / n).sqrt()))
}

#[test]
fn the_present_estimate_matches_the_replaying_filter() {
    // Same samples, same frames: the horizon filter's output predictor against the replaying
    // filter, which re-propagates every sample since each frame. Measured over 3 seeds x 55 s:
    // errors within a few per cent of the replaying filter's, and the two estimates apart by
    // a fraction of either's error.
    for seed in [1, 2, 3] {
        let [h, r, d] = present_errors(seed);
        println!(
            "seed {seed}: horizon rms error p {:.3e} m v {:.3e} m/s att {:.3e} rad; replaying p {:.3e} v {:.3e} att {:.3e}; apart p {:.3e} v {:.3e} att {:.3e}",
            h[0], h[1], h[2], r[0], r[1], r[2], d[0], d[1], d[2]
        );
        for i in 0..3 {
            assert!(h[i] < 1.1 * r[i], "group {i}: {} against {}", h[i], r[i]);
            assert!(
                d[i] < 0.5 * r[i],
                "group {i}: apart {} against {}",
                d[i],
                r[i]
            );
        }
    }
}

#[test]
fn at_one_sample_per_interval_and_no_delay_it_is_the_per_sample_filter() {
    // Fusion period = the IMU interval, horizon delay 0, frames on time: the horizon filter
    // steps exactly where the replaying filter does, with the same nominal step and the same
    // Kalman gain (its covariance in the standard form, its bias Jacobians to first order),
    // so the two estimates agree to far below the noise (measured 1e-9 m, 1e-10 rad).
    let cfg = HorizonConfig {
        filter: EstimatorConfig::default(),
        fusion_period_s: 1.0 / IMU_HZ,
        delay_s: 0.0,
    };
    let mut h = <HorizonEstimator>::new(cfg, &initial()).unwrap();
    let mut r = <Estimator>::new(EstimatorConfig::default(), &initial()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut dp, mut dq): (f64, f64) = (0.0, 0.0);
    for k in 1..=5000 {
        let t = k as f64 / IMU_HZ;
        let tr = truth(t);
        let s = ImuSample {
            gyro: tr.w + normal3(&mut rng) * 1e-3,
            accel: tr.f + normal3(&mut rng) * 1e-2,
            dt: 1.0 / IMU_HZ,
        };
        h.propagate(&s).unwrap();
        r.propagate(&s).unwrap();
        if k % FIX_EVERY == 0 {
            let m = PoseMeasurement {
                position: tr.p + normal3(&mut rng) * POS_STD,
                position_std: Vector3::repeat(POS_STD),
                attitude: tr.q,
                attitude_std: 0.01,
                latency_s: 0.0,
            };
            h.update_pose(&m).unwrap();
            r.update_pose(&m).unwrap();
        }
        let (a, b) = (h.output(), *r.nominal());
        dp = dp.max((a.p - b.p).norm());
        dq = dq.max((a.q.inverse() * b.q).angle());
        assert_eq!(h.horizon(), h.time());
    }
    println!("largest difference over 10 s: position {dp:.2e} m, attitude {dq:.2e} rad");
    assert!(dp < 1e-7 && dq < 1e-8, "{dp:e} {dq:e}");
    // The covariances too, relative to their size.
    let rel = (h.covariance() - r.covariance()).abs().max() / r.covariance().abs().max();
    println!("covariance relative difference {rel:.2e}");
    assert!(rel < 1e-3, "{rel:e}");
}

#[test]
fn a_fix_older_than_the_horizon_is_refused_and_changes_nothing() {
    let mut e = <HorizonEstimator>::new(horizon_cfg(), &initial()).unwrap();
    for (s, _) in stream(3, 0.2) {
        e.propagate(&s).unwrap();
    }
    let before = (e.output(), *e.covariance());
    let m = PoseMeasurement {
        position: Vector3::zeros(),
        position_std: Vector3::repeat(POS_STD),
        attitude: UnitQuaternion::identity(),
        attitude_std: 0.01,
        latency_s: 0.05,
    };
    let err = e.update_pose(&m).unwrap_err();
    assert!(
        matches!(
            err,
            neuroquad_core::estimator::EstimatorError::TooOld { .. }
        ),
        "{err:?}"
    );
    assert_eq!((e.output(), *e.covariance()), before);
}
