//! The simulated sensors against their configuration: the IMU's white noise and bias random
//! walk statistics, the position sensor's rate, latency and dropout fraction in a flown
//! episode, their independent seed streams, and the validation of every `[sensors]` key.

use nalgebra::UnitQuaternion;
use nalgebra::Vector3;
use neuroquad_core::state::State;
use neuroquad_sim::plant::PlantState;
use neuroquad_sim::runner::{derive_seed, stream};
use neuroquad_sim::sensors::{
    noise_rng, AttitudeConfig, AttitudeSource, ImuConfig, PositionConfig, Readings,
};
use neuroquad_sim::{Scenario, Simulation};

fn scenario(extra: &str, seconds: f64) -> Simulation {
    let sc = Scenario::from_toml(&format!(
        r#"
        name = "sensed"
        duration_s = {seconds}
        settle_s = 0.0
        seed = 4
        [plant]
        substeps = 10
        [trajectory.path]
        kind = "circle"
        radius_m = 0.5
        period_s = 10.0
        altitude_m = 1.0
        {extra}
        "#
    ))
    .unwrap();
    Simulation::new(sc).unwrap()
}

/// One flown step: what the flight software held at `t` and the truth there.
struct Step {
    t: f64,
    readings: Readings,
    estimate: State,
    state: PlantState,
}

/// Fly `sim` with se3; every step.
fn fly(sim: &Simulation) -> Vec<Step> {
    let mut ctrl = sim.controller(Some("se3")).unwrap();
    let mut ep = sim.episode();
    let mut out = Vec::new();
    while ep.is_running() {
        let obs = ep.observation();
        let readings = *ep.readings();
        let cmd = ctrl.step(&obs.state, &obs.reference, &obs.applied).unwrap();
        let tr = ep.step_command(&cmd, None).unwrap();
        out.push(Step {
            t: tr.t,
            readings,
            estimate: obs.state,
            state: tr.state,
        });
    }
    out
}

#[test]
fn imu_bias_random_walk_variance_grows_linearly_at_the_configured_rate() {
    // 100 Hz samples (Ts 20 ms in 10 ms sub-steps), no turn-on bias: b(t) ~ N(0, sigma_b^2 t).
    let cfg = ImuConfig {
        rate_hz: Some(100.0),
        gyro_bias_deg_s: Some(0.0),
        accel_bias_mg: Some(0.0),
        ..ImuConfig::default()
    };
    let imu = cfg.build(0.02, 0.01).unwrap();
    assert_eq!(imu.walk_every, 2);
    let (runs, checkpoints) = (2000, [100usize, 200, 300, 400]);
    let mut sq_g = [0.0; 4];
    let mut sq_a = [0.0; 4];
    let mut white = (0.0, 0usize);
    let f = Vector3::new(0.0, 0.0, 10.0);
    for run in 0..runs {
        let mut s = imu.start(noise_rng(run, stream::IMU));
        for j in 1..=400 {
            let before = s.gyro_bias;
            let r = imu.sample(&mut s, j as f64 * imu.dt, &Vector3::zeros(), &f);
            // The biases walk after a control period's last sample (every second one here)
            // and hold over the others.
            assert_eq!(s.gyro_bias == before, j % 2 == 1, "sample {j}");
            if run < 100 {
                let n = r.gyro - before;
                white.0 += n.norm_squared();
                white.1 += 3;
            }
            if let Some(c) = checkpoints.iter().position(|&c| c == j) {
                sq_g[c] += s.gyro_bias.norm_squared() / 3.0;
                sq_a[c] += s.accel_bias.norm_squared() / 3.0;
            }
        }
    }
    for (c, &j) in checkpoints.iter().enumerate() {
        let t = j as f64 * imu.dt;
        let g = sq_g[c] / runs as f64 / (imu.gyro_walk.powi(2) * t);
        let a = sq_a[c] / runs as f64 / (imu.accel_walk.powi(2) * t);
        println!("t = {t} s: variance / (sigma_b^2 t) = {g:.4} (gyro), {a:.4} (accel)");
        // 6000 squared normals per estimate: 1.8 % (1 sigma).
        assert!((g - 1.0).abs() < 0.055, "gyro at {t} s: {g}");
        assert!((a - 1.0).abs() < 0.055, "accel at {t} s: {a}");
    }
    // The white noise of density sigma sampled every dt has deviation sigma / sqrt(dt).
    let sd = (white.0 / white.1 as f64).sqrt() * imu.dt.sqrt() / imu.gyro_noise;
    println!("gyro white noise: {sd:.4} of the density's");
    assert!((sd - 1.0).abs() < 0.01, "{sd}");
}

/// Mean, variance and lag-1 autocorrelation of `x`.
fn moments(x: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let lag1 = x
        .windows(2)
        .map(|w| (w[0] - mean) * (w[1] - mean))
        .sum::<f64>()
        / ((n - 1.0) * var);
    (mean, var, lag1)
}

#[test]
fn imu_white_noise_is_zero_mean_white_and_of_the_density_s_deviation() {
    // 500 Hz, no turn-on bias, no random walk: a sample minus the truth is the white noise
    // alone, per axis N(0, sigma^2 / dt), independent from sample to sample and across axes.
    let cfg = ImuConfig {
        rate_hz: Some(500.0),
        gyro_bias_deg_s: Some(0.0),
        accel_bias_mg: Some(0.0),
        gyro_bias_walk_rad_s2_rthz: Some(0.0),
        accel_bias_walk_m_s3_rthz: Some(0.0),
        ..ImuConfig::default()
    };
    let imu = cfg.build(0.02, 0.002).unwrap();
    let n = 200_000;
    let (w, f) = (Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.5, 0.0, 9.8));
    let mut s = imu.start(noise_rng(9, stream::IMU));
    let mut axes: Vec<Vec<f64>> = (0..6).map(|_| Vec::with_capacity(n)).collect();
    for j in 0..n {
        let r = imu.sample(&mut s, j as f64 * imu.dt, &w, &f);
        let e = [r.gyro - w, r.accel - f];
        for k in 0..6 {
            axes[k].push(e[k / 3][k % 3]);
        }
    }
    // Without a random walk the biases stay exactly where they started.
    assert_eq!(s.gyro_bias, Vector3::zeros());
    assert_eq!(s.accel_bias, Vector3::zeros());
    let sd = [imu.gyro_noise, imu.accel_noise].map(|d| d / imu.dt.sqrt());
    // Sampling tolerances, about 4 standard errors: the mean's sd / sqrt(n), the variance's
    // sqrt(2 / n) (0.32 %), a correlation's 1 / sqrt(n) (0.0022).
    let root_n = (n as f64).sqrt();
    for (k, x) in axes.iter().enumerate() {
        let (mean, var, lag1) = moments(x);
        let sigma = sd[k / 3];
        println!(
            "axis {k}: mean {:.2e} sd, variance {:.4} of sigma^2/dt, lag-1 {lag1:.4}",
            mean / sigma,
            var / sigma.powi(2)
        );
        assert!(mean.abs() < 4.0 * sigma / root_n, "axis {k}: mean {mean:e}");
        assert!(
            (var / sigma.powi(2) - 1.0).abs() < 0.013,
            "axis {k}: {var:e}"
        );
        assert!(lag1.abs() < 4.0 / root_n, "axis {k}: lag-1 {lag1}");
    }
    for (a, b) in [(0, 1), (1, 2), (0, 3), (2, 5), (3, 4)] {
        let c = axes[a]
            .iter()
            .zip(&axes[b])
            .map(|(x, y)| x * y)
            .sum::<f64>()
            / (n as f64 * sd[a / 3] * sd[b / 3]);
        assert!(c.abs() < 4.0 / root_n, "axes {a}, {b}: correlation {c}");
    }
}

#[test]
fn mocap_attitude_noise_is_a_body_axis_rotation_of_the_configured_spread() {
    // Frames of one fixed attitude (yaw beyond pi/2: its half angle outside the sine kernel's
    // range too): q_true^-1 q_m is Exp(n) with n ~ N(0, sigma^2 I) in body axes.
    let att = AttitudeConfig {
        source: AttitudeSource::Mocap,
        std_deg: 2.0,
    };
    let p = PositionConfig::default().build(0.002, &att).unwrap();
    let sigma = 2.0f64.to_radians();
    let mut s = p.start(
        noise_rng(3, stream::POSITION),
        noise_rng(3, stream::ATTITUDE_FIX),
        noise_rng(3, stream::DROPOUT),
    );
    let x = State {
        phi: 0.3,
        theta: -0.2,
        psi: 2.9,
        ..State::at_rest(Vector3::new(0.1, 0.2, 1.0), 0.0)
    };
    let truth = UnitQuaternion::from_euler_angles(x.phi, x.theta, x.psi);
    let n = 50_000;
    let mut axes: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(n)).collect();
    for j in 0..n {
        let t = j as f64 * p.period;
        assert!(p.take(&mut s, t, &x));
        p.deliver(&mut s, t + 1.0, |f| {
            let e = (truth.inverse() * f.attitude.unwrap()).scaled_axis();
            for k in 0..3 {
                axes[k].push(e[k]);
            }
        });
    }
    assert_eq!(axes[0].len(), n);
    let root_n = (n as f64).sqrt();
    for (k, e) in axes.iter().enumerate() {
        let (mean, var, lag1) = moments(e);
        println!(
            "axis {k}: mean {:.2e} sd, sd {:.4} of sigma, lag-1 {lag1:.4}",
            mean / sigma,
            var.sqrt() / sigma
        );
        assert!(mean.abs() < 4.0 * sigma / root_n, "axis {k}: mean {mean:e}");
        // The variance's standard error is sqrt(2 / n) = 0.63 %.
        assert!(
            (var / sigma.powi(2) - 1.0).abs() < 0.026,
            "axis {k}: {var:e}"
        );
        assert!(lag1.abs() < 4.0 / root_n, "axis {k}: lag-1 {lag1}");
    }
}

#[test]
fn position_frames_come_at_their_rate_with_their_latency_and_dropout_fraction() {
    let (rate, latency, dropout) = (100.0, 0.013, 0.25);
    let sim = scenario(
        &format!(
            "[sensors.imu]\nrate_hz = 500.0\n[sensors.position]\nrate_hz = {rate}\nstd_m = 0.002\nlatency_s = {latency}\ndropout = {dropout}\n"
        ),
        60.0,
    );
    let trs = fly(&sim);
    assert_eq!(trs.len(), 3000);
    let mut ep = sim.episode();
    let mut ctrl = sim.controller(Some("se3")).unwrap();
    while ep.is_running() {
        let obs = ep.observation();
        let cmd = ctrl.step(&obs.state, &obs.reference, &obs.applied).unwrap();
        ep.step_command(&cmd, None).unwrap();
    }
    let ps = ep.sensors().position.as_ref().unwrap();
    // One frame every 10 ms for 60 s.
    assert_eq!(ps.taken, 6000);
    let lost = ps.lost as f64 / ps.taken as f64;
    println!("lost {lost:.4} of the frames (configured {dropout})");
    // Binomial: sigma = sqrt(p (1 - p) / n) = 0.0056.
    assert!((lost - dropout).abs() < 0.017, "{lost}");
    // The arrivals of each period, the last one's in the final readings.
    let arrived: u32 = trs
        .iter()
        .map(|t| t.readings.arrivals.unwrap())
        .sum::<u32>()
        - trs[0].readings.arrivals.unwrap()
        + ep.readings().arrivals.unwrap();
    // Every frame is delivered, lost, or still on its way at the end (at most two: 14 ms).
    let in_flight = ps.taken - ps.lost - arrived as u64;
    assert!(in_flight <= 2, "{in_flight}");
    let mut noise = Vec::new();
    for tr in &trs {
        let Some(fix) = tr.readings.fix else { continue };
        // On the 10 ms grid, delivered at the first 2 ms IMU instant after the 13 ms latency.
        let j = fix.t_valid * rate;
        assert!((j - j.round()).abs() < 1e-6, "t_valid {}", fix.t_valid);
        assert!(
            (fix.t_arrived - fix.t_valid - 0.014).abs() < 1e-9,
            "arrived {} after",
            fix.t_arrived - fix.t_valid
        );
        assert!(fix.t_arrived <= tr.t + 1e-9);
        // A frame of a control instant against the truth logged there.
        let k = (fix.t_valid / 0.02).round() as usize;
        if (k as f64 * 0.02 - fix.t_valid).abs() < 1e-9 {
            noise.push(fix.position - trs[k].state.body.position());
        }
    }
    let sd =
        (noise.iter().map(|n| n.norm_squared()).sum::<f64>() / (3 * noise.len()) as f64).sqrt();
    println!("position noise {sd:.5} m over {} frames", noise.len());
    assert!((sd / 0.002 - 1.0).abs() < 0.05, "{sd}");
}

#[test]
fn gnss_like_frames_without_an_imu_arrive_once_every_ten_periods() {
    let sim = scenario(
        "[sensors.position]\nrate_hz = 5.0\nstd_m = 1.5\nlatency_s = 0.1\n",
        4.0,
    );
    let trs = fly(&sim);
    let arrivals: Vec<u32> = trs.iter().map(|t| t.readings.arrivals.unwrap()).collect();
    // Frames at 0.2, 0.4, ... s arrive 0.1 s later: at the control instants 0.3, 0.5, ... s,
    // which the step starting there reports.
    for (k, a) in arrivals.iter().enumerate() {
        let expect = u32::from(k >= 15 && (k - 15) % 10 == 0);
        assert_eq!(*a, expect, "step {k}");
    }
    let last = trs.last().unwrap().readings.fix.unwrap();
    assert!((trs.last().unwrap().t - last.t_valid - 0.18).abs() < 1e-9);
}

/// The delivered frames of a run, by their instant.
fn frames(sim: &Simulation) -> Vec<(f64, Vector3<f64>)> {
    let mut out: Vec<(f64, Vector3<f64>)> = Vec::new();
    for tr in fly(sim) {
        if let Some(f) = tr.readings.fix {
            if out.last().map(|l| l.0) != Some(f.t_valid) {
                out.push((f.t_valid, f.position));
            }
        }
    }
    out
}

#[test]
fn each_sensor_draws_from_its_own_stream() {
    // Dropouts do not move the noise of the frames that arrive.
    let a = frames(&scenario("[sensors.position]\n", 5.0));
    let b = frames(&scenario("[sensors.position]\ndropout = 0.5\n", 5.0));
    assert!(b.len() < a.len());
    let mut matched = 0;
    for (t, p) in &b {
        // (The readings hold the latest frame of each period: the two runs log different ones
        // where a dropout hit.)
        if let Some(same) = a.iter().find(|(ta, _)| ta == t) {
            assert_eq!(same.1, *p, "frame of t = {t}");
            matched += 1;
        }
    }
    assert!(matched > 50, "{matched}");
    // Adding an IMU changes neither the frames nor the truth-estimator flight.
    let c = frames(&scenario(
        "[sensors.position]\n[sensors.imu]\nrate_hz = 500.0\n",
        5.0,
    ));
    assert_eq!(a, c);
    // The white noise keeps its stream: the observations of `noisy` are the same with and
    // without simulated sensors beside it.
    let noisy = "[sensors]\nposition_std_m = 0.003\n";
    let with = format!("{noisy}[sensors.position]\n[sensors.imu]\n");
    let obs = |sim: &Simulation| -> Vec<State> { fly(sim).iter().map(|t| t.estimate).collect() };
    assert_eq!(obs(&scenario(noisy, 3.0)), obs(&scenario(&with, 3.0)));
    // The streams are the run's: derive_seed of its seed.
    assert_ne!(
        derive_seed(4, stream::IMU),
        derive_seed(4, stream::POSITION)
    );
}

#[test]
fn without_sensors_the_readings_are_empty() {
    let trs = fly(&scenario("", 1.0));
    assert!(trs.iter().all(|t| t.readings == Readings::default()));
}

#[test]
fn every_sensor_key_is_validated_by_name() {
    let cases = [
        ("[sensors.imu]\nrate_hz = 300.0", "sensors.imu.rate_hz"),
        ("[sensors.imu]\nrate_hz = 25.0", "sensors.imu.rate_hz"),
        (
            "[sensors.imu]\ngyro_noise_deg_s_rthz = -1.0",
            "sensors.imu.gyro_noise_deg_s_rthz",
        ),
        (
            "[sensors.imu]\naccel_bias_mg = nan",
            "sensors.imu.accel_bias_mg",
        ),
        ("[sensors.imu]\nrate = 500.0", "sensors.imu.rate"),
        (
            "[sensors.position]\nrate_hz = 30.0",
            "sensors.position.rate_hz",
        ),
        (
            "[sensors.position]\ndropout = 1.0",
            "sensors.position.dropout",
        ),
        (
            "[sensors.position]\nstd_m = -0.001",
            "sensors.position.std_m",
        ),
        (
            "[sensors.position]\nlatency_s = 1.0",
            "sensors.position.latency_s",
        ),
        (
            "[sensors.attitude]\nsource = \"mocap\"",
            "sensors.attitude.source",
        ),
        (
            "[sensors.position]\n[sensors.attitude]\nsource = \"mocap\"\nstd_deg = -1.0",
            "sensors.attitude.std_deg",
        ),
        (
            "[sensors.attitude]\nsource = \"gps\"",
            "sensors.attitude.source",
        ),
        ("[sensors]\nnoise_scale = -1.0", "sensors.noise_scale"),
        ("[sensors]\nnoise_scale = 101.0", "sensors.noise_scale"),
    ];
    for (toml, field) in cases {
        let text = format!(
            "name = \"t\"\nduration_s = 2.0\nsettle_s = 0.0\n[plant]\nsubsteps = 10\n[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]\n{toml}\n"
        );
        let e = Scenario::from_toml(&text).unwrap_err();
        assert_eq!(e.field, field, "{toml}: {e}");
    }
}

#[test]
fn noise_scale_multiplies_every_sensor_noise() {
    // The same seed draws the same normals: at k = 2 each frame's error is twice that at k = 1,
    // at k = 0 the frames are the truth (the flight itself receives the truth: it is the same).
    let run = |k: f64| {
        frames(&scenario(
            &format!("[sensors]\nnoise_scale = {k}\n[sensors.position]\nstd_m = 0.002\n"),
            3.0,
        ))
    };
    let (f0, f1, f2) = (run(0.0), run(1.0), run(2.0));
    assert_eq!(f0.len(), f1.len());
    let mut worst = 0.0f64;
    for ((a, b), c) in f0.iter().zip(&f1).zip(&f2) {
        assert_eq!((a.0, b.0), (c.0, c.0));
        let (e1, e2) = (b.1 - a.1, c.1 - a.1);
        assert!(e1.norm() > 1e-5, "noise at k = 1: {e1}");
        worst = worst.max((e2 - 2.0 * e1).norm());
    }
    assert!(worst < 1e-15, "{worst:e}");
    // The IMU's numbers (which the EKF is told) scale too.
    let sc = |k: f64| {
        Scenario::from_toml(&format!(
            "name = \"t\"\nduration_s = 1.0\nsettle_s = 0.0\n[plant]\nsubsteps = 10\n[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]\n[sensors]\nnoise_scale = {k}\n[sensors.imu]\nrate_hz = 500.0\n"
        ))
        .unwrap()
    };
    let imu = |k: f64| sc(k).sensors.build(0.02, 10).unwrap().imu.unwrap();
    let (i1, i3) = (imu(1.0), imu(3.0));
    assert_eq!(i3.gyro_noise, 3.0 * i1.gyro_noise);
    assert_eq!(i3.accel_bias, 3.0 * i1.accel_bias);
    assert_eq!(i3.dt, i1.dt);
}
