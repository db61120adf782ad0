//! The on-board estimator against a known truth: a smooth analytic 3-D flight (position, 3-2-1
//! attitude and their derivatives in closed form), IMU samples synthesised from it (true rates
//! and specific force + seeded white noise of the data sheet density + bias random walk), and
//! mocap/GNSS-like position and attitude fixes with noise, latency and dropouts.
//!
//! The numbers each test measures are printed (`cargo test -p neuroquad-core --test estimator
//! -- --nocapture` shows them).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use neuroquad_core::estimator::{
    AttitudeMeasurement, Estimator, EstimatorConfig, EstimatorError, ImuSample, Init,
    PoseMeasurement, PositionMeasurement, IP, ITH, IV, N_ERR,
};
use neuroquad_core::model::euler_rate_matrix;
use neuroquad_core::State;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

const G: f64 = 10.0;

/// The true motion at one instant.
#[derive(Clone, Copy, Debug)]
struct Truth {
    p: Vector3<f64>,
    v: Vector3<f64>,
    a: Vector3<f64>,
    q: UnitQuaternion<f64>,
    /// Body rates, rad/s.
    w: Vector3<f64>,
    euler: Vector3<f64>,
}

impl Truth {
    /// Specific force in body axes: `Rᵀ (a − g_I)`.
    fn specific_force(&self) -> Vector3<f64> {
        self.q.inverse() * (self.a + Vector3::new(0.0, 0.0, G))
    }

    fn state(&self) -> State {
        let mut s = State::default();
        s.set_attitude(self.euler);
        s.set_rates(self.w);
        s.set_position(self.p);
        s.set_velocity_body(self.q.inverse() * self.v);
        s
    }
}

/// `A sin(w t + c)` and its first two derivatives.
fn sinus(a: f64, w: f64, c: f64, t: f64) -> (f64, f64, f64) {
    let (s, co) = (w * t + c).sin_cos();
    (a * s, a * w * co, -a * w * w * s)
}

/// A smooth flight: about +-1 m horizontally, 0.3 m vertically, up to 0.9 m/s, tilts of
/// 0.2-0.25 rad and a yaw that winds at 0.4 rad/s (past +-pi after 8 s).
fn truth(t: f64) -> Truth {
    let x = sinus(1.0, 0.5, 0.0, t);
    let y = sinus(0.8, 0.7, 0.5, t);
    let z = sinus(0.3, 0.9, 0.0, t);
    let phi = sinus(0.25, 1.1, 0.0, t);
    let theta = sinus(0.2, 0.9, 0.3, t);
    let psi_w = sinus(0.3, 0.6, 0.0, t);
    let psi = (0.4 * t + psi_w.0, 0.4 + psi_w.1);
    let euler = Vector3::new(phi.0, theta.0, psi.0);
    let rates = Vector3::new(phi.1, theta.1, psi.1);
    // [phi', theta', psi']' = W [p, q, r]': the body rates are W⁻¹ times the Euler rates.
    let w = euler_rate_matrix(phi.0, theta.0)
        .try_inverse()
        .expect("away from the singularity")
        * rates;
    Truth {
        p: Vector3::new(x.0, y.0, 1.0 + z.0),
        v: Vector3::new(x.1, y.1, z.1),
        a: Vector3::new(x.2, y.2, z.2),
        q: UnitQuaternion::from_euler_angles(phi.0, theta.0, psi.0),
        w,
        euler,
    }
}

fn normal3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::from_fn(|_, _| rng.sample(StandardNormal))
}

/// What the sensors do in one run.
#[derive(Clone, Copy, Debug)]
struct Setup {
    imu_hz: f64,
    duration: f64,
    /// White noise and bias random walk at the configured densities (else exact samples).
    noise: bool,
    /// True initial biases; `None` draws them from the filter's initial uncertainty.
    biases: Option<(Vector3<f64>, Vector3<f64>)>,
    /// Bias random walk in the truth.
    bias_walk: bool,
    /// Position (and attitude) fixes per second; 0 for none.
    fix_hz: f64,
    pos_std: f64,
    att_std: Option<f64>,
    /// True latency of the fixes, s.
    latency: f64,
    /// The latency the filter is told (the naive filter is told 0).
    told_latency: f64,
    /// Fraction of fixes lost.
    dropout: f64,
}

impl Default for Setup {
    /// A mocap-like lab: 500 Hz IMU, 100 Hz position (1 mm) and attitude (0.5 deg), 10 ms.
    fn default() -> Self {
        Setup {
            imu_hz: 500.0,
            duration: 60.0,
            noise: true,
            biases: None,
            bias_walk: true,
            fix_hz: 100.0,
            pos_std: 1e-3,
            att_std: Some(0.5_f64.to_radians()),
            latency: 0.010,
            told_latency: 0.010,
            dropout: 0.0,
        }
    }
}

/// One sample of the run handed to the observer: time, estimator, truth, true biases.
struct Obs<'a> {
    t: f64,
    est: &'a Estimator,
    truth: Truth,
    bg: Vector3<f64>,
    ba: Vector3<f64>,
}

/// Fly `setup` with seed `seed`, calling `observe` after every IMU sample (and the fixes
/// delivered at that instant).
fn run(setup: &Setup, cfg: &EstimatorConfig, seed: u64, mut observe: impl FnMut(&Obs)) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let h = 1.0 / setup.imu_hz;
    let steps = (setup.duration * setup.imu_hz).round() as usize;
    let init = Init::new(truth(0.0).state());
    let (mut bg, mut ba) = setup.biases.unwrap_or_else(|| {
        (
            normal3(&mut rng) * init.std.gyro_bias,
            normal3(&mut rng) * init.std.accel_bias,
        )
    });
    let mut est = <Estimator>::new(*cfg, &init).expect("valid");
    let sg = cfg.gyro_noise_density / h.sqrt();
    let sa = cfg.accel_noise_density / h.sqrt();
    let fix_every = if setup.fix_hz > 0.0 {
        (setup.imu_hz / setup.fix_hz).round() as usize
    } else {
        usize::MAX
    };
    // Fixes taken but not yet delivered: (instant, position, attitude).
    let mut queue: Vec<(f64, PositionMeasurement, Option<AttitudeMeasurement>)> = Vec::new();
    for k in 1..=steps {
        let t = k as f64 * h;
        let tr = truth(t);
        let (mut gyro, mut accel) = (tr.w + bg, tr.specific_force() + ba);
        if setup.noise {
            gyro += normal3(&mut rng) * sg;
            accel += normal3(&mut rng) * sa;
        }
        est.propagate(&ImuSample { gyro, accel, dt: h })
            .expect("finite sample");
        if setup.noise && setup.bias_walk {
            bg += normal3(&mut rng) * (cfg.gyro_bias_random_walk * h.sqrt());
            ba += normal3(&mut rng) * (cfg.accel_bias_random_walk * h.sqrt());
        }
        // Take a fix of the state at this instant (delivered `latency` later).
        if k % fix_every == 0 {
            let lost = setup.dropout > 0.0 && rng.random::<f64>() < setup.dropout;
            let mut pos = tr.p;
            let mut att = tr.q;
            if setup.noise {
                pos += normal3(&mut rng) * setup.pos_std;
                if let Some(s) = setup.att_std {
                    att *= UnitQuaternion::from_scaled_axis(normal3(&mut rng) * s);
                }
            }
            if !lost {
                let p = PositionMeasurement {
                    position: pos,
                    std: Vector3::repeat(setup.pos_std),
                    latency_s: 0.0,
                };
                let a = setup.att_std.map(|s| AttitudeMeasurement {
                    attitude: att,
                    std: s,
                    latency_s: 0.0,
                });
                queue.push((t, p, a));
            }
        }
        // Deliver the fixes whose latency has elapsed, telling the filter `told_latency` (its
        // measured age when the filter is honest).
        while let Some(&(tm, mut p, a)) = queue.first() {
            if tm + setup.latency > t + 1e-9 {
                break;
            }
            queue.remove(0);
            let age = t - tm;
            let told = if setup.told_latency == setup.latency {
                age
            } else {
                setup.told_latency
            };
            p.latency_s = told;
            est.update_position(&p).expect("position fix accepted");
            if let Some(mut a) = a {
                a.latency_s = told;
                est.update_attitude(&a).expect("attitude fix accepted");
            }
        }
        observe(&Obs {
            t,
            est: &est,
            truth: tr,
            bg,
            ba,
        });
    }
}

/// Errors of the estimate (estimate minus truth; attitude as the local rotation vector).
fn errors(o: &Obs) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let x = o.est.nominal();
    (
        x.p - o.truth.p,
        x.v - o.truth.v,
        (x.q.inverse() * o.truth.q).scaled_axis(),
    )
}

/// `eᵀ P⁻¹ e` of one 3-D group.
fn nees(o: &Obs, off: usize, e: &Vector3<f64>) -> f64 {
    let p: Matrix3<f64> = o.est.covariance().fixed_view::<3, 3>(off, off).into_owned();
    e.dot(&(p.cholesky().expect("SPD block").solve(e)))
}

/// Chi-square quantile (Wilson-Hilferty; relative error under 1e-3 for k > 100).
fn chi2_quantile(k: f64, z: f64) -> f64 {
    let c = 2.0 / (9.0 * k);
    k * (1.0 - c + z * c.sqrt()).powi(3)
}

#[test]
fn noise_free_dead_reckoning_converges_at_second_order() {
    // Exact samples, exact start, no fixes: the error is the mid-point rule's alone.
    let cfg = EstimatorConfig::default();
    let mut err = Vec::new();
    for hz in [250.0, 500.0, 1000.0] {
        let setup = Setup {
            imu_hz: hz,
            duration: 10.0,
            noise: false,
            biases: Some((Vector3::zeros(), Vector3::zeros())),
            fix_hz: 0.0,
            ..Setup::default()
        };
        let (mut ep, mut eth, mut ev_body, mut e_rate) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
        run(&setup, &cfg, 1, |o| {
            let (p, _, th) = errors(o);
            ep = ep.max(p.norm());
            eth = eth.max(th.norm());
            let s = o.est.state();
            let ts = o.truth.state();
            ev_body = ev_body.max((s.velocity_body() - ts.velocity_body()).norm());
            e_rate = e_rate.max((s.rates() - ts.rates()).norm());
        });
        println!(
            "{hz} Hz: max position error {ep:.3e} m, attitude {eth:.3e} rad, body velocity {ev_body:.3e} m/s, rates {e_rate:.1e} rad/s over 10 s"
        );
        // Rates are the gyro minus a zero bias: exact.
        assert!(e_rate < 1e-14);
        err.push((ep, eth));
    }
    for w in err.windows(2) {
        let (rp, rt) = (w[0].0 / w[1].0, w[0].1 / w[1].1);
        println!("halving dt divides the errors by {rp:.3} (position), {rt:.3} (attitude)");
        assert!((3.6..4.4).contains(&rp), "position order {rp}");
        assert!((3.6..4.4).contains(&rt), "attitude order {rt}");
    }
    // At 1 kHz, 10 s of dead reckoning on exact samples: 52 µm and 0.14 µrad (measured).
    assert!(err[2].0 < 6e-5 && err[2].1 < 1.6e-7, "{:?}", err[2]);
}

#[test]
fn nees_lies_inside_its_chi_square_bounds() {
    // 12 seeds x 180 s after a 20 s start-up. The chi-square bounds of a mean hold for
    // independent samples, so each group is sampled at a spacing where its normalised errors
    // have decorrelated (measured autocorrelation on this flight: position and velocity
    // -0.1..0.0 at 0.5 s; attitude 0.6-0.75 at 1 s, 0.12-0.16 at 5 s, so every 10 s).
    let cfg = EstimatorConfig::default();
    let setup = Setup {
        duration: 200.0,
        ..Setup::default()
    };
    let spacing = [1.0, 1.0, 10.0];
    let (mut sum, mut n) = ([0.0_f64; 3], [0usize; 3]);
    for seed in 0..12 {
        run(&setup, &cfg, 100 + seed, |o| {
            if o.t < 20.0 - 1e-9 {
                return;
            }
            let (ep, ev, eth) = errors(o);
            let groups = [(IP, ep), (IV, ev), (ITH, eth)];
            for (i, (off, e)) in groups.iter().enumerate() {
                if ((o.t / spacing[i]).round() * spacing[i] - o.t).abs() < 1e-9 {
                    sum[i] += nees(o, *off, e);
                    n[i] += 1;
                }
            }
        });
    }
    let names = ["position", "velocity", "attitude"];
    for (i, name) in names.iter().enumerate() {
        let m = n[i] as f64;
        let (lo, hi) = (
            chi2_quantile(3.0 * m, -2.576) / m,
            chi2_quantile(3.0 * m, 2.576) / m,
        );
        let mean = sum[i] / m;
        println!(
            "{name}: mean NEES {mean:.3} over {} samples (99 % bounds [{lo:.3}, {hi:.3}] for 3 dof)",
            n[i]
        );
        assert!(
            mean > lo && mean < hi,
            "{name} NEES {mean} outside [{lo}, {hi}]"
        );
    }
}

#[test]
fn constant_biases_converge_when_excited() {
    let bg = Vector3::new(0.01, -0.015, 0.012); // 0.6-0.9 deg/s
    let ba = Vector3::new(0.15, -0.1, 0.2); // 10-20 mg
    let cfg = EstimatorConfig::default();
    let setup = Setup {
        duration: 120.0,
        biases: Some((bg, ba)),
        bias_walk: false,
        ..Setup::default()
    };
    let mut last = None;
    run(&setup, &cfg, 7, |o| {
        if o.t > 119.99 {
            last = Some((o.est.gyro_bias(), o.est.accel_bias(), o.est.std()));
        }
    });
    let (eg, ea, sd) = last.expect("ran");
    for i in 0..3 {
        let (dg, da) = (eg[i] - bg[i], ea[i] - ba[i]);
        println!(
            "axis {i}: gyro bias error {dg:+.2e} rad/s (sigma {:.1e}), accel bias error {da:+.2e} m/s^2 (sigma {:.1e})",
            sd.gyro_bias[i], sd.accel_bias[i]
        );
        assert!(dg.abs() < 3.0 * sd.gyro_bias[i] && dg.abs() < 0.05 * bg[i].abs());
        assert!(da.abs() < 3.0 * sd.accel_bias[i] && da.abs() < 0.05 * ba[i].abs());
    }
}

/// RMS position and attitude error over t >= 10 s.
fn rmse(setup: &Setup, seed: u64) -> (f64, f64) {
    let (mut sp, mut sth, mut n) = (0.0, 0.0, 0.0);
    run(setup, &EstimatorConfig::default(), seed, |o| {
        if o.t >= 10.0 {
            let (ep, _, eth) = errors(o);
            sp += ep.norm_squared();
            sth += eth.norm_squared();
            n += 1.0;
        }
    });
    ((sp / n).sqrt(), (sth / n).sqrt())
}

#[test]
fn latency_aware_updates_beat_naive_ones() {
    let base = Setup {
        latency: 0.020,
        told_latency: 0.020,
        duration: 40.0,
        ..Setup::default()
    };
    let aware = rmse(&base, 3);
    let naive = rmse(
        &Setup {
            told_latency: 0.0,
            ..base
        },
        3,
    );
    // The same fixes without any delay: the best the delayed filter can hope for.
    let on_time = rmse(
        &Setup {
            latency: 0.0,
            told_latency: 0.0,
            ..base
        },
        3,
    );
    // A latency off the IMU grid (13 ms at 2 ms samples) exercises the offset tau.
    let off_grid = rmse(
        &Setup {
            latency: 0.013,
            told_latency: 0.013,
            ..base
        },
        3,
    );
    for (name, r) in [
        ("on time", on_time),
        ("aware, 20 ms", aware),
        ("aware, 13 ms off-grid", off_grid),
        ("naive, 20 ms", naive),
    ] {
        println!(
            "{name}: position RMSE {:.3e} m, attitude RMSE {:.3e} rad",
            r.0, r.1
        );
    }
    assert!(
        aware.0 < 0.3 * naive.0,
        "position: aware {aware:?} naive {naive:?}"
    );
    assert!(
        aware.1 < 0.5 * naive.1,
        "attitude: aware {aware:?} naive {naive:?}"
    );
    // Knowing the latency recovers nearly all of the on-time accuracy.
    assert!(aware.0 < 1.3 * on_time.0 && off_grid.0 < 1.3 * on_time.0);
}

/// A short deterministic flight: `k` IMU samples from rest with a constant yaw rate.
fn hover<const N: usize>(est: &mut Estimator<N>, k: usize) {
    for _ in 0..k {
        est.propagate(&ImuSample {
            gyro: Vector3::new(0.01, -0.02, 0.3),
            accel: Vector3::new(0.2, -0.1, G),
            dt: 0.002,
        })
        .unwrap();
    }
}

fn fix(p: [f64; 3], latency: f64) -> PositionMeasurement {
    PositionMeasurement {
        position: Vector3::from(p),
        std: Vector3::repeat(0.01),
        latency_s: latency,
    }
}

#[test]
fn a_delayed_fix_gives_the_on_time_estimate() {
    let init = Init::new(State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0));
    let cfg = EstimatorConfig::default();
    // On time: the fix at sample 10, then 7 more samples.
    let mut a = <Estimator>::new(cfg, &init).unwrap();
    hover(&mut a, 10);
    a.update_position(&fix([0.02, 0.01, 1.0], 0.0)).unwrap();
    a.update_attitude(&AttitudeMeasurement::from_euler(0.01, 0.0, 0.05, 0.01, 0.0))
        .unwrap();
    hover(&mut a, 7);
    // Delayed: the same fix delivered 7 samples (14 ms) later.
    let mut b = <Estimator>::new(cfg, &init).unwrap();
    hover(&mut b, 17);
    let r = b.update_position(&fix([0.02, 0.01, 1.0], 0.014)).unwrap();
    assert_eq!(r.replayed, 7);
    b.update_attitude(&AttitudeMeasurement::from_euler(
        0.01, 0.0, 0.05, 0.01, 0.014,
    ))
    .unwrap();
    let (sa, sb) = (a.state().to_array(), b.state().to_array());
    let dx = sa
        .iter()
        .zip(sb)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let dp = (a.covariance() - b.covariance()).abs().max();
    println!("delayed vs on-time: state {dx:.1e}, covariance {dp:.1e}");
    assert!(dx < 1e-14 && dp < 1e-18, "{dx} {dp}");
}

/// The mocap frame `j` of a wobbling flight: a position and an attitude off the filter's.
fn frame(j: usize, latency_s: f64) -> PoseMeasurement {
    let s = j as f64;
    PoseMeasurement {
        position: Vector3::new(0.004 * s.sin(), -0.003 * s.cos(), 1.0 + 0.002 * s.sin()),
        position_std: Vector3::new(0.001, 0.0012, 0.0015),
        attitude: UnitQuaternion::from_euler_angles(0.01 * s.cos(), -0.008, 0.3 * s * 0.01),
        attitude_std: 0.0087,
        latency_s,
    }
}

#[test]
fn a_pose_update_equals_position_then_attitude_to_the_last_bit() {
    // 100 Hz frames with 10 ms latency on a 500 Hz IMU (the _real scenarios): each frame
    // replays 5 intervals, and the replay passes the previous frame's instant.
    let init = Init::new(State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0));
    let cfg = EstimatorConfig::default();
    let mut joint = <Estimator>::new(cfg, &init).unwrap();
    let mut seq = <Estimator>::new(cfg, &init).unwrap();
    for j in 0..200 {
        for e in [&mut joint, &mut seq] {
            for i in 0..5 {
                let t = (5 * j + i) as f64 * 0.002;
                e.propagate(&ImuSample {
                    gyro: Vector3::new(0.3 * t.sin(), -0.2 * t.cos(), 0.3),
                    accel: Vector3::new(0.5 * t.cos(), -0.1, G + 0.2 * t.sin()),
                    dt: 0.002,
                })
                .unwrap();
            }
        }
        if j < 2 {
            continue;
        }
        let m = frame(j, 0.010);
        let r = joint.update_pose(&m).unwrap();
        let rp = seq.update_position(&m.position_part()).unwrap();
        let ra = seq.update_attitude(&m.attitude_part()).unwrap();
        assert_eq!(r.replayed, 5);
        assert_eq!((r.replayed, r.replayed), (rp.replayed, ra.replayed));
        assert_eq!((r.position_nis, r.attitude_nis), (rp.nis, ra.nis));
    }
    assert_eq!(joint.nominal(), seq.nominal());
    assert_eq!(joint.covariance(), seq.covariance());
    assert_eq!(joint.state(), seq.state());
}

#[test]
fn a_pose_update_is_all_or_nothing() {
    let init = Init::new(State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0));
    let cfg = EstimatorConfig {
        innovation_gate: 16.27,
        ..EstimatorConfig::default()
    };
    let mut e = <Estimator>::new(cfg, &init).unwrap();
    hover(&mut e, 20);
    let before = (*e.nominal(), *e.covariance());
    // A good position with an attitude 0.5 rad off: the attitude is gated, nothing is fused.
    let mut m = frame(3, 0.010);
    m.position = e.nominal().p;
    m.attitude = e.nominal().q * UnitQuaternion::from_euler_angles(0.5, 0.0, 0.0);
    let err = e.update_pose(&m).unwrap_err();
    assert!(matches!(err, EstimatorError::Gated { .. }), "{err:?}");
    assert_eq!((*e.nominal(), *e.covariance()), before);
    // The slot is still free for the position alone.
    e.update_position(&m.position_part()).unwrap();
    // Now its position slot is taken: the pose is refused and its attitude not attached.
    let after = (*e.nominal(), *e.covariance());
    m.attitude = e.nominal().q;
    assert_eq!(
        e.update_pose(&m).unwrap_err(),
        EstimatorError::SlotTaken("position")
    );
    assert_eq!((*e.nominal(), *e.covariance()), after);
    e.update_attitude(&m.attitude_part()).unwrap();
    // Bad halves are named as their own updates name them.
    let mut bad = frame(3, 0.004);
    bad.attitude_std = 0.0;
    assert_eq!(
        e.update_pose(&bad).unwrap_err(),
        EstimatorError::NotPositive("attitude_std")
    );
    bad.position_std.y = f64::NAN;
    assert_eq!(
        e.update_pose(&bad).unwrap_err(),
        EstimatorError::NonFinite("position_std")
    );
}

#[test]
fn out_of_order_fixes_give_the_in_order_estimate() {
    let init = Init::new(State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0));
    let cfg = EstimatorConfig::default();
    let early = fix([0.03, 0.0, 1.0], 0.030);
    let late = fix([0.0, -0.02, 1.01], 0.010);
    let mut a = <Estimator>::new(cfg, &init).unwrap();
    let mut b = <Estimator>::new(cfg, &init).unwrap();
    hover(&mut a, 40);
    hover(&mut b, 40);
    a.update_position(&early).unwrap();
    a.update_position(&late).unwrap();
    b.update_position(&late).unwrap();
    b.update_position(&early).unwrap();
    assert_eq!(a.state(), b.state());
    assert_eq!(a.covariance(), b.covariance());
}

#[test]
fn fixes_older_than_the_history_are_refused() {
    let init = Init::new(State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0));
    let mut e = Estimator::<16>::new(EstimatorConfig::default(), &init).unwrap();
    hover(&mut e, 100);
    // 16 instants cover 15 intervals of 2 ms.
    assert!(
        (e.max_latency() - 0.030).abs() < 1e-12,
        "{}",
        e.max_latency()
    );
    let before = (e.state(), *e.covariance());
    let err = e.update_position(&fix([0.0, 0.0, 1.0], 0.031)).unwrap_err();
    assert!(matches!(err, EstimatorError::TooOld { .. }), "{err:?}");
    assert_eq!((e.state(), *e.covariance()), before);
    // The oldest instant itself is still accepted, and the same slot cannot take a second fix.
    e.update_position(&fix([0.0, 0.0, 1.0], 0.030)).unwrap();
    let err = e.update_position(&fix([0.0, 0.0, 1.0], 0.030)).unwrap_err();
    assert_eq!(err, EstimatorError::SlotTaken("position"));
}

#[test]
fn covariance_stays_spd_over_1e5_steps_with_gnss_like_fixes() {
    // 10^5 IMU samples (200 s at 500 Hz), position only at 5 Hz, 0.5 m, 100 ms latency, 30 %
    // dropouts: the regime where the covariance grows most between fixes.
    let cfg = EstimatorConfig::default();
    let setup = Setup {
        duration: 200.0,
        fix_hz: 5.0,
        pos_std: 0.5,
        att_std: None,
        latency: 0.100,
        told_latency: 0.100,
        dropout: 0.3,
        ..Setup::default()
    };
    let (mut steps, mut worst_asym, mut min_eig, mut max_pos_sigmas) =
        (0usize, 0.0_f64, f64::MAX, 0.0_f64);
    run(&setup, &cfg, 11, |o| {
        steps += 1;
        let p = o.est.covariance();
        worst_asym = worst_asym.max((p - p.transpose()).abs().max());
        if steps % 1000 == 0 {
            let eig = p.symmetric_eigenvalues();
            min_eig = min_eig.min(eig.min());
            assert!(p.cholesky().is_some(), "not SPD at t = {}", o.t);
            if o.t > 20.0 {
                let (ep, _, _) = errors(o);
                max_pos_sigmas = max_pos_sigmas.max(nees(o, IP, &ep).sqrt());
            }
        }
        assert!(o.est.state().is_finite());
        let _ = (o.bg, o.ba);
    });
    println!(
        "{steps} steps: max asymmetry {worst_asym:e}, smallest eigenvalue {min_eig:.2e}, largest position error {max_pos_sigmas:.2} sigma (Mahalanobis)"
    );
    assert_eq!(steps, 100_000);
    assert_eq!(worst_asym, 0.0);
    assert!(min_eig > 0.0);
    // Mahalanobis distance of a 3-D Gaussian: 5 sigma is a 1e-5 tail.
    assert!(max_pos_sigmas < 5.0);
    assert_eq!(N_ERR, 15);
}

#[test]
fn non_finite_and_malformed_inputs_are_refused_without_change() {
    let init = Init::new(State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0));
    let mut e = Estimator::<8>::new(EstimatorConfig::default(), &init).unwrap();
    for _ in 0..5 {
        e.propagate(&ImuSample {
            gyro: Vector3::zeros(),
            accel: Vector3::new(0.0, 0.0, G),
            dt: 0.002,
        })
        .unwrap();
    }
    let before = (e.state(), *e.covariance(), e.time());
    let ok = ImuSample {
        gyro: Vector3::zeros(),
        accel: Vector3::new(0.0, 0.0, G),
        dt: 0.002,
    };
    let bad_samples = [
        (
            ImuSample {
                gyro: Vector3::new(f64::NAN, 0.0, 0.0),
                ..ok
            },
            EstimatorError::NonFinite("gyro"),
        ),
        (
            ImuSample {
                accel: Vector3::new(0.0, f64::INFINITY, 0.0),
                ..ok
            },
            EstimatorError::NonFinite("accel"),
        ),
        (
            ImuSample { dt: f64::NAN, ..ok },
            EstimatorError::NonFinite("dt"),
        ),
        (
            ImuSample { dt: 0.0, ..ok },
            EstimatorError::BadInterval { dt: 0.0, max: 0.05 },
        ),
        (
            ImuSample { dt: -0.002, ..ok },
            EstimatorError::BadInterval {
                dt: -0.002,
                max: 0.05,
            },
        ),
        (
            ImuSample { dt: 0.5, ..ok },
            EstimatorError::BadInterval { dt: 0.5, max: 0.05 },
        ),
    ];
    for (s, want) in bad_samples {
        assert_eq!(e.propagate(&s), Err(want));
    }
    let good = fix([0.0, 0.0, 1.0], 0.0);
    let bad_fixes = [
        (
            PositionMeasurement {
                position: Vector3::new(0.0, f64::NAN, 0.0),
                ..good
            },
            EstimatorError::NonFinite("position"),
        ),
        (
            PositionMeasurement {
                std: Vector3::new(0.0, 0.01, 0.01),
                ..good
            },
            EstimatorError::NotPositive("position_std"),
        ),
        (
            PositionMeasurement {
                std: Vector3::repeat(f64::INFINITY),
                ..good
            },
            EstimatorError::NonFinite("position_std"),
        ),
        (
            PositionMeasurement {
                latency_s: -0.001,
                ..good
            },
            EstimatorError::NegativeLatency(-0.001),
        ),
        (
            PositionMeasurement {
                latency_s: f64::NAN,
                ..good
            },
            EstimatorError::NonFinite("latency_s"),
        ),
    ];
    for (m, want) in bad_fixes {
        assert_eq!(e.update_position(&m), Err(want));
    }
    let att = AttitudeMeasurement::from_euler(0.0, 0.0, 0.0, 0.01, 0.0);
    let nan_q = AttitudeMeasurement {
        attitude: UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0)),
        ..att
    };
    assert_eq!(
        e.update_attitude(&nan_q),
        Err(EstimatorError::NonFinite("attitude"))
    );
    assert_eq!(
        e.update_attitude(&AttitudeMeasurement { std: -1.0, ..att }),
        Err(EstimatorError::NotPositive("attitude_std"))
    );
    assert_eq!((e.state(), *e.covariance(), e.time()), before);
    // A non-finite initial state or configuration is refused too.
    let s = State {
        theta: f64::NAN,
        ..State::default()
    };
    assert_eq!(
        Estimator::<8>::new(EstimatorConfig::default(), &Init::new(s)).err(),
        Some(EstimatorError::NonFinite("theta"))
    );
    let cfg = EstimatorConfig {
        accel_noise_density: -1.0,
        ..EstimatorConfig::default()
    };
    assert!(matches!(
        Estimator::<8>::new(cfg, &init).err(),
        Some(EstimatorError::Config(_))
    ));
}
