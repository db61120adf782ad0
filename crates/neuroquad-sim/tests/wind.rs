//! Statistical and behavioural tests of the wind model: the turbulence must have the requested
//! variance at any step, the Dryden correlation shape, the MIL-F-8785C numbers, and every
//! configuration error must name its field.

use nalgebra::Vector3;
use neuroquad_sim::wind::{GustConfig, Intensity, TurbulenceConfig, Wind, WindConfig};
use proptest::prelude::*;

fn explicit(sigma: [f64; 3], length: [f64; 3]) -> TurbulenceConfig {
    TurbulenceConfig {
        intensity: None,
        w20_kt: None,
        sigma_m_s: Some(sigma),
        length_m: Some(length),
        altitude_m: None,
        min_airspeed_m_s: None,
    }
}

fn turbulent(sigma: [f64; 3], length: [f64; 3]) -> WindConfig {
    WindConfig {
        turbulence: Some(explicit(sigma, length)),
        ..WindConfig::default()
    }
}

fn parse(text: &str) -> WindConfig {
    toml::from_str(text).unwrap_or_else(|e| panic!("{text}: {e}"))
}

/// Measured standard deviation of each inertial axis (= u, v, w for mean direction 0).
fn measured_sigma(
    cfg: &WindConfig,
    seed: u64,
    dt: f64,
    seconds: f64,
    airspeed: impl Fn(usize) -> f64,
) -> [f64; 3] {
    let mut wind = Wind::new(cfg, seed).unwrap();
    let steps = (seconds / dt) as usize;
    let mut sq = Vector3::zeros();
    for i in 0..steps {
        wind.advance(dt, airspeed(i));
        sq += wind.turbulence().component_mul(&wind.turbulence());
    }
    let var = sq / steps as f64;
    [var.x.sqrt(), var.y.sqrt(), var.z.sqrt()]
}

#[test]
fn output_sigma_matches_request_at_three_steps() {
    let sigma = [1.5, 1.0, 0.7];
    let cfg = turbulent(sigma, [20.0, 20.0, 5.0]);
    // 20 000 s at V = 10 m/s is 10 000 correlation times of u (L/V = 2 s). The coarse 0.5 s
    // step (V dt / L_w = 1) checks that nothing relies on the step being small.
    for (dt, seed) in [(0.002, 11), (0.02, 12), (0.5, 13)] {
        let got = measured_sigma(&cfg, seed, dt, 20_000.0, |_| 10.0);
        println!("dt = {dt}: measured sigma {got:?} for requested {sigma:?}");
        for i in 0..3 {
            let rel = got[i] / sigma[i] - 1.0;
            assert!(
                rel.abs() < 0.10,
                "dt = {dt}, axis {i}: {} vs {}",
                got[i],
                sigma[i]
            );
        }
    }
}

#[test]
fn output_sigma_holds_when_airspeed_jumps_every_step() {
    // The stationary law of the filter states does not depend on V, so an airspeed that
    // changes at every step (here 0 -> floor, 3, 25 m/s, and negative) must not change sigma.
    let sigma = [1.2, 0.8, 0.5];
    let cfg = turbulent(sigma, [15.0, 15.0, 4.0]);
    let speeds = [0.0, 3.0, 25.0, -12.0, 7.0];
    let got = measured_sigma(&cfg, 5, 0.01, 40_000.0, |i| speeds[(i * 7 + i / 3) % 5]);
    println!("jumping airspeed: measured sigma {got:?} for requested {sigma:?}");
    for i in 0..3 {
        assert!(
            (got[i] / sigma[i] - 1.0).abs() < 0.10,
            "axis {i}: {}",
            got[i]
        );
    }
}

#[test]
fn light_turbulence_sigma_from_the_standard() {
    // The MIL-F-8785C sigmas, not just a unit variance: light, 10 ft, dt = 0.005 and hover
    // (the 1 m/s floor gives L_u / V = 23 s, so run long).
    let cfg = WindConfig {
        turbulence: Some(TurbulenceConfig {
            intensity: Some(Intensity::Light),
            w20_kt: None,
            sigma_m_s: None,
            length_m: None,
            altitude_m: None,
            min_airspeed_m_s: Some(4.0),
        }),
        ..WindConfig::default()
    };
    let want = Wind::new(&cfg, 0).unwrap().sigma();
    let got = measured_sigma(&cfg, 21, 0.005, 50_000.0, |_| 0.0);
    println!("light @ 10 ft, hover: measured {got:?} for requested {want:?}");
    for i in 0..3 {
        assert!(
            (got[i] / want[i] - 1.0).abs() < 0.10,
            "axis {i}: {}",
            got[i]
        );
    }
}

/// Normalised autocorrelation of a series at the given lags (in samples).
fn autocorrelation(x: &[f64], lags: &[usize]) -> Vec<f64> {
    let var = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
    lags.iter()
        .map(|&lag| {
            let n = x.len() - lag;
            let c = (0..n).map(|i| x[i] * x[i + lag]).sum::<f64>() / n as f64;
            c / var
        })
        .collect()
}

#[test]
fn correlation_times_match_dryden() {
    // V = 10 m/s, dt = 0.02 s: L = 20 m gives L/V = 2 s = 100 samples, L_w = 5 m gives 25.
    let (dt, v) = (0.02, 10.0);
    let cfg = turbulent([1.0, 1.0, 1.0], [20.0, 20.0, 5.0]);
    let mut wind = Wind::new(&cfg, 3).unwrap();
    let n = (60_000.0 / dt) as usize;
    let (mut u, mut vv, mut w) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for _ in 0..n {
        wind.advance(dt, v);
        let t = wind.turbulence();
        u.push(t.x);
        vv.push(t.y);
        w.push(t.z);
    }
    // First order: R(tau)/sigma^2 = exp(-tau V / L).
    let ru = autocorrelation(&u, &[100, 50]);
    // Second order: R(tau)/sigma^2 = (1 - tau V / (2L)) exp(-tau V / L); at tau = L/V that is
    // exp(-1)/2 = 0.184, half the first-order value, and at 2 L/V it crosses zero.
    let dryden2 = |s: f64| (1.0 - s / 2.0) * (-s).exp();
    let rv = autocorrelation(&vv, &[50, 100]);
    let rw = autocorrelation(&w, &[25, 50]);
    println!(
        "u: r(L/V) = {:.4} (want {:.4}), r(L/2V) = {:.4} (want {:.4})",
        ru[0],
        (-1f64).exp(),
        ru[1],
        (-0.5f64).exp()
    );
    println!(
        "v: r(L/2V) = {:.4} (want {:.4}), r(L/V) = {:.4} (want {:.4})",
        rv[0],
        dryden2(0.5),
        rv[1],
        dryden2(1.0)
    );
    println!(
        "w: r(L/V) = {:.4} (want {:.4}), r(2L/V) = {:.4} (want {:.4})",
        rw[0],
        dryden2(1.0),
        rw[1],
        dryden2(2.0)
    );
    let tol = 0.035;
    assert!((ru[0] - (-1f64).exp()).abs() < tol, "u at L/V: {}", ru[0]);
    assert!(
        (ru[1] - (-0.5f64).exp()).abs() < tol,
        "u at L/2V: {}",
        ru[1]
    );
    assert!((rv[0] - dryden2(0.5)).abs() < tol, "v at L/2V: {}", rv[0]);
    assert!((rv[1] - dryden2(1.0)).abs() < tol, "v at L/V: {}", rv[1]);
    assert!((rw[0] - dryden2(1.0)).abs() < tol, "w at L/V: {}", rw[0]);
    assert!((rw[1] - dryden2(2.0)).abs() < tol, "w at 2L/V: {}", rw[1]);
}

#[test]
fn mil_f_8785c_light_at_10_ft() {
    // Hand computation, h = 10 ft (the default 1 m is below the 10 ft clamp):
    //   0.177 + 0.000823 * 10 = 0.18523
    //   L_u = L_v = 10 / 0.18523^1.2 = 10 / 0.132207 = 75.639 ft = 23.0548 m;  L_w = 10 ft = 3.048 m
    //   sigma_w = 0.1 * 15 kt = 1.5 kt = 1.5 * 1852/3600 = 0.771667 m/s
    //   sigma_u = sigma_v = 1.5 / 0.18523^0.4 = 1.5 / 0.509430 = 2.944467 kt = 1.514765 m/s
    let t = TurbulenceConfig {
        intensity: Some(Intensity::Light),
        w20_kt: None,
        sigma_m_s: None,
        length_m: None,
        altitude_m: None,
        min_airspeed_m_s: None,
    };
    let (s, l) = t.resolve().unwrap();
    let close = |a: f64, b: f64| (a - b).abs() < 1e-4 * b;
    assert!(close(s[2], 0.771_667), "sigma_w {}", s[2]);
    assert!(close(s[0], 1.514_765) && s[1] == s[0], "sigma_u {:?}", s);
    assert!(close(l[0], 23.0548) && l[1] == l[0], "L_u {:?}", l);
    assert!(close(l[2], 3.048), "L_w {}", l[2]);
    // w20_kt = 15 is the same as "light"; an explicit altitude below 10 ft clamps the same way.
    let same = TurbulenceConfig {
        intensity: None,
        w20_kt: Some(15.0),
        altitude_m: Some(0.5),
        ..t.clone()
    };
    assert_eq!(same.resolve().unwrap(), (s, l));
}

#[test]
fn mil_f_8785c_moderate_at_100_m() {
    // h = 100 / 0.3048 = 328.084 ft; 0.177 + 0.000823 h = 0.447013
    //   L_u = 328.084 / 0.447013^1.2 = 862.18 ft = 262.794 m;  L_w = 100 m
    //   sigma_w = 3 kt = 1.543333 m/s;  sigma_u = 3 / 0.447013^0.4 kt = 2.129765 m/s
    let wind = Wind::new(
        &parse("[turbulence]\nintensity = \"moderate\"\naltitude_m = 100.0\n"),
        0,
    )
    .unwrap();
    let (s, l) = (wind.sigma(), wind.length());
    let close = |a: f64, b: f64| (a - b).abs() < 1e-4 * b;
    assert!(close(s[0], 2.129_765) && close(s[2], 1.543_333), "{s:?}");
    assert!(close(l[0], 262.794) && close(l[2], 100.0), "{l:?}");
}

#[test]
fn same_seed_same_sequence_different_seed_different() {
    let cfg =
        parse("mean_speed_m_s = 3.0\nmean_dir_deg = 30.0\n[turbulence]\nintensity = \"severe\"\n");
    let run = |seed: u64| -> Vec<[u64; 3]> {
        let mut w = Wind::new(&cfg, seed).unwrap();
        (0..2000)
            .map(|i| {
                // Varying step and airspeed, to exercise the coefficient cache too.
                w.advance(if i % 3 == 0 { 0.002 } else { 0.005 }, (i % 11) as f64);
                let v = w.velocity(i as f64 * 0.004);
                [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
            })
            .collect()
    };
    assert_eq!(run(42), run(42));
    let (a, b) = (run(42), run(43));
    assert!(a.iter().zip(&b).all(|(x, y)| x != y));
}

#[test]
fn gust_rises_and_falls_back() {
    let cfg = WindConfig {
        gusts: vec![GustConfig {
            start_s: 2.0,
            duration_s: 4.0,
            amplitude_m_s: [1.0, -2.0, 0.5],
        }],
        ..WindConfig::default()
    };
    let w = Wind::new(&cfg, 0).unwrap();
    let amp = Vector3::new(1.0, -2.0, 0.5);
    for t in [0.0, 1.999, 2.0, 6.0, 6.001, 100.0] {
        assert!(w.velocity(t).norm() < 1e-12, "t = {t}: {}", w.velocity(t));
    }
    assert!(
        (w.velocity(4.0) - amp).norm() < 1e-12,
        "peak {}",
        w.velocity(4.0)
    );
    assert!((w.velocity(3.0) - amp * 0.5).norm() < 1e-12);
    // Symmetric about the middle, and never beyond the peak.
    for i in 0..=400 {
        let t = 2.0 + 4.0 * i as f64 / 400.0;
        let v = w.velocity(t);
        assert!((v - w.velocity(8.0 - t)).norm() < 1e-12);
        assert!(v.norm() <= amp.norm() + 1e-12);
    }
}

#[test]
fn overlapping_gusts_add_to_mean() {
    let cfg = parse(
        "mean_speed_m_s = 2.0\n\
         [[gusts]]\nstart_s = 0.0\nduration_s = 2.0\namplitude_m_s = [1.0, 0.0, 0.0]\n\
         [[gusts]]\nstart_s = 0.5\nduration_s = 1.0\namplitude_m_s = [0.0, 0.0, -3.0]\n",
    );
    let w = Wind::new(&cfg, 0).unwrap();
    assert!((w.velocity(1.0) - Vector3::new(3.0, 0.0, -3.0)).norm() < 1e-12);
    assert!((w.velocity(3.0) - Vector3::new(2.0, 0.0, 0.0)).norm() < 1e-12);
}

#[test]
fn mean_wind_direction_and_vertical() {
    let w = |dir: f64| {
        Wind::new(
            &WindConfig {
                mean_speed_m_s: 5.0,
                mean_dir_deg: dir,
                mean_vertical_m_s: -0.5,
                ..WindConfig::default()
            },
            0,
        )
        .unwrap()
    };
    assert!((w(90.0).mean() - Vector3::new(0.0, 5.0, -0.5)).norm() < 1e-12);
    assert!((w(0.0).mean() - Vector3::new(5.0, 0.0, -0.5)).norm() < 1e-12);
    assert!((w(180.0).mean() - Vector3::new(-5.0, 0.0, -0.5)).norm() < 1e-12);
    assert!((w(-90.0).velocity(7.0) - Vector3::new(0.0, -5.0, -0.5)).norm() < 1e-12);
}

#[test]
fn turbulence_axes_follow_the_mean_wind() {
    let along = |dir: f64, speed: f64, sigma: [f64; 3]| {
        let mut cfg = turbulent(sigma, [10.0, 10.0, 3.0]);
        cfg.mean_speed_m_s = speed;
        cfg.mean_dir_deg = dir;
        let mut w = Wind::new(&cfg, 9).unwrap();
        w.advance(0.1, 5.0);
        w.turbulence()
    };
    // Calm mean, default direction: u is along +x.
    let t = along(0.0, 0.0, [1.0, 0.0, 0.0]);
    assert!(t.x.abs() > 0.0 && t.y == 0.0 && t.z == 0.0, "{t}");
    // Wind toward +y: u along y, v (to its left) along -x, w vertical.
    let t = along(90.0, 4.0, [1.0, 0.0, 0.0]);
    assert!(t.x.abs() < 1e-12 * t.y.abs() && t.z == 0.0, "{t}");
    let tv = along(90.0, 4.0, [0.0, 1.0, 0.0]);
    let tv0 = along(0.0, 4.0, [0.0, 1.0, 0.0]);
    assert!(
        (tv - Vector3::new(-tv0.y, 0.0, 0.0)).norm() < 1e-12,
        "{tv} vs {tv0}"
    );
    let tw = along(90.0, 4.0, [0.0, 0.0, 1.0]);
    assert!(tw.x == 0.0 && tw.y == 0.0 && tw.z != 0.0, "{tw}");
}

#[test]
fn velocity_is_mean_plus_turbulence_plus_gusts() {
    let cfg = parse(
        "mean_speed_m_s = 3.0\nmean_dir_deg = 45.0\nmean_vertical_m_s = 0.2\n\
         [turbulence]\nw20_kt = 20.0\naltitude_m = 5.0\nmin_airspeed_m_s = 2.0\n\
         [[gusts]]\nstart_s = 1.0\nduration_s = 2.0\namplitude_m_s = [0.0, 1.0, 0.0]\n",
    );
    let mut w = Wind::new(&cfg, 1).unwrap();
    for _ in 0..100 {
        w.advance(0.01, 0.0);
    }
    let expect = w.mean() + w.turbulence() + Vector3::new(0.0, 1.0, 0.0);
    assert!((w.velocity(2.0) - expect).norm() < 1e-12);
    assert!(w.turbulence().norm() > 0.0);
}

#[test]
fn calm_wind_is_zero() {
    let mut w = Wind::calm();
    w.advance(0.01, 3.0);
    assert_eq!(w.velocity(1.0), Vector3::zeros());
    assert_eq!(w.sigma(), [0.0; 3]);
    assert_eq!(w.length(), [0.0; 3]);
    let d = Wind::new(&WindConfig::default(), 0).unwrap();
    assert_eq!(d.velocity(5.0), Vector3::zeros());
}

#[test]
fn is_calm() {
    assert!(WindConfig::default().is_calm());
    assert!(parse("[turbulence]\nw20_kt = 0.0\n").is_calm());
    assert!(
        parse("[[gusts]]\nstart_s = 1.0\nduration_s = 1.0\namplitude_m_s = [0.0, 0.0, 0.0]\n")
            .is_calm()
    );
    assert!(!parse("mean_speed_m_s = 0.1\n").is_calm());
    assert!(!parse("mean_vertical_m_s = -0.1\n").is_calm());
    assert!(!parse("[turbulence]\nintensity = \"light\"\n").is_calm());
    assert!(!parse("[turbulence]\n").is_calm()); // invalid: not provably calm
    assert!(!parse(
        "[[gusts]]\nstart_s = 1.0\nduration_s = 1.0\namplitude_m_s = [0.0, 0.1, 0.0]\n"
    )
    .is_calm());
}

#[test]
fn all_three_intensity_forms_parse() {
    for text in [
        "[turbulence]\nintensity = \"light\"\n",
        "[turbulence]\nintensity = \"moderate\"\n",
        "[turbulence]\nintensity = \"severe\"\n",
        "[turbulence]\nw20_kt = 22.5\naltitude_m = 30.0\n",
        "[turbulence]\nsigma_m_s = [1.0, 1.0, 0.5]\nlength_m = [30.0, 30.0, 5.0]\n",
    ] {
        let cfg = parse(text);
        cfg.validate().unwrap_or_else(|e| panic!("{text}: {e}"));
    }
    let s = |i: &str| {
        Wind::new(&parse(&format!("[turbulence]\nintensity = \"{i}\"\n")), 0)
            .unwrap()
            .sigma()[2]
    };
    assert!((s("moderate") / s("light") - 2.0).abs() < 1e-12);
    assert!((s("severe") / s("light") - 3.0).abs() < 1e-12);
}

#[test]
fn unknown_fields_are_rejected() {
    assert!(toml::from_str::<WindConfig>("mean_speed = 3.0\n").is_err());
    assert!(
        toml::from_str::<WindConfig>("[turbulence]\nintensity = \"light\"\nsigma = 1.0\n").is_err()
    );
    assert!(toml::from_str::<WindConfig>("[turbulence]\nintensity = \"extreme\"\n").is_err());
    assert!(toml::from_str::<WindConfig>(
        "[[gusts]]\nstart_s = 1.0\nduration_s = 1.0\namplitude_m_s = [0.0, 0.0, 0.0]\npeak = 1\n"
    )
    .is_err());
}

#[test]
fn every_validation_error_names_its_field() {
    let gust = "[[gusts]]\nstart_s = 0.0\nduration_s = 1.0\namplitude_m_s = [1.0, 0.0, 0.0]\n";
    let cases: &[(&str, &str)] = &[
        ("mean_speed_m_s = -1.0\n", "mean_speed_m_s"),
        ("mean_speed_m_s = nan\n", "mean_speed_m_s"),
        ("mean_dir_deg = inf\n", "mean_dir_deg"),
        ("mean_vertical_m_s = nan\n", "mean_vertical_m_s"),
        ("[turbulence]\n", "turbulence"),
        ("[turbulence]\nmin_airspeed_m_s = 2.0\n", "turbulence"),
        ("[turbulence]\nintensity = \"light\"\nw20_kt = 15.0\n", "turbulence.w20_kt"),
        ("[turbulence]\nintensity = \"light\"\nsigma_m_s = [1.0, 1.0, 1.0]\nlength_m = [1.0, 1.0, 1.0]\n", "turbulence.sigma_m_s"),
        ("[turbulence]\nw20_kt = 15.0\nlength_m = [1.0, 1.0, 1.0]\n", "turbulence.length_m"),
        ("[turbulence]\nw20_kt = -1.0\n", "turbulence.w20_kt"),
        ("[turbulence]\nw20_kt = nan\n", "turbulence.w20_kt"),
        ("[turbulence]\nw20_kt = inf\n", "turbulence.w20_kt"),
        ("[turbulence]\nsigma_m_s = [1.0, 1.0, 1.0]\n", "turbulence.length_m"),
        ("[turbulence]\nlength_m = [1.0, 1.0, 1.0]\n", "turbulence.sigma_m_s"),
        ("[turbulence]\nsigma_m_s = [1.0, -1.0, 1.0]\nlength_m = [1.0, 1.0, 1.0]\n", "turbulence.sigma_m_s[1]"),
        ("[turbulence]\nsigma_m_s = [1.0, 1.0, nan]\nlength_m = [1.0, 1.0, 1.0]\n", "turbulence.sigma_m_s[2]"),
        ("[turbulence]\nsigma_m_s = [1.0, 1.0, 1.0]\nlength_m = [1.0, 1.0, 0.0]\n", "turbulence.length_m[2]"),
        ("[turbulence]\nsigma_m_s = [1.0, 1.0, 1.0]\nlength_m = [inf, 1.0, 1.0]\n", "turbulence.length_m[0]"),
        ("[turbulence]\nsigma_m_s = [1.0, 1.0, 1.0]\nlength_m = [1.0, 1.0, 1.0]\naltitude_m = 5.0\n", "turbulence.altitude_m"),
        ("[turbulence]\nintensity = \"light\"\naltitude_m = -1.0\n", "turbulence.altitude_m"),
        ("[turbulence]\nintensity = \"light\"\naltitude_m = 400.0\n", "turbulence.altitude_m"),
        ("[turbulence]\nintensity = \"light\"\naltitude_m = nan\n", "turbulence.altitude_m"),
        ("[turbulence]\nintensity = \"light\"\nmin_airspeed_m_s = 0.0\n", "turbulence.min_airspeed_m_s"),
        ("[turbulence]\nintensity = \"light\"\nmin_airspeed_m_s = inf\n", "turbulence.min_airspeed_m_s"),
        ("[[gusts]]\nstart_s = -1.0\nduration_s = 1.0\namplitude_m_s = [1.0, 0.0, 0.0]\n", "gusts[0].start_s"),
        ("[[gusts]]\nstart_s = nan\nduration_s = 1.0\namplitude_m_s = [1.0, 0.0, 0.0]\n", "gusts[0].start_s"),
    ];
    let gust_cases: &[(&str, &str)] = &[
        (
            "[[gusts]]\nstart_s = 1.0\nduration_s = -1.0\namplitude_m_s = [1.0, 0.0, 0.0]\n",
            "gusts[1].duration_s",
        ),
        (
            "[[gusts]]\nstart_s = 1.0\nduration_s = 0.0\namplitude_m_s = [1.0, 0.0, 0.0]\n",
            "gusts[1].duration_s",
        ),
        (
            "[[gusts]]\nstart_s = 1.0\nduration_s = inf\namplitude_m_s = [1.0, 0.0, 0.0]\n",
            "gusts[1].duration_s",
        ),
        (
            "[[gusts]]\nstart_s = 1.0\nduration_s = 1.0\namplitude_m_s = [1.0, 0.0, nan]\n",
            "gusts[1].amplitude_m_s[2]",
        ),
    ];
    let with_gust: Vec<(String, &str)> = gust_cases
        .iter()
        .map(|(t, f)| (format!("{gust}{t}"), *f))
        .collect();
    let all = cases
        .iter()
        .map(|(t, f)| (t.to_string(), *f))
        .chain(with_gust);
    for (text, field) in all {
        let cfg = parse(&text);
        let err = cfg.validate().expect_err(&text);
        assert_eq!(err.field, field, "{text}: {err}");
        assert!(!err.reason.is_empty());
        // Wind::new validates, with the same error.
        assert_eq!(Wind::new(&cfg, 0).unwrap_err(), err);
        // And the scenario can place it in its section.
        assert_eq!(err.clone().within("wind").field, format!("wind.{field}"));
    }
}

#[test]
fn extreme_steps_and_airspeeds_stay_finite() {
    let mut w = Wind::new(&parse("[turbulence]\nintensity = \"severe\"\n"), 4).unwrap();
    for (dt, v) in [
        (1e-300, 0.0),
        (1e-12, 1e-300),
        (f64::MAX, 1e300),
        (1.0, f64::INFINITY),
        (1.0, f64::NAN),
        (f64::INFINITY, 1.0),
        (0.01, -f64::MAX),
        (1e-9, 5.0),
    ] {
        w.advance(dt, v);
        let t = w.turbulence();
        assert!(t.iter().all(|x| x.is_finite()), "dt = {dt}, V = {v}: {t}");
    }
    assert!(w.velocity(f64::NAN).iter().all(|x| x.is_finite()));
}

proptest! {
    // Failures are shrunk and printed; no regression file next to an integration test.
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn any_finite_schedule_gives_finite_wind(
        steps in prop::collection::vec((1e-7f64..2.0, -80.0f64..80.0), 1..200),
        sigma in prop::array::uniform3(0.0f64..10.0),
        length in prop::array::uniform3(0.1f64..1000.0),
        dir in -720.0f64..720.0,
        seed in any::<u64>(),
    ) {
        let mut cfg = turbulent(sigma, length);
        cfg.mean_dir_deg = dir;
        cfg.mean_speed_m_s = 2.0;
        let mut w = Wind::new(&cfg, seed).unwrap();
        let mut t = 0.0;
        for (dt, v) in steps {
            w.advance(dt, v);
            t += dt;
            let vel = w.velocity(t);
            prop_assert!(vel.iter().all(|x| x.is_finite()));
            // Horizontal turbulence never leaks into z, whatever the direction.
            if sigma[2] == 0.0 {
                prop_assert_eq!(w.turbulence().z, 0.0);
            }
        }
    }
}
