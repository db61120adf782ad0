//! Tests of the reference trajectories (`neuroquad_sim::trajectory`).

use nalgebra::Vector3;
use neuroquad_core::reference::RefPoint;
use neuroquad_sim::trajectory::{PathConfig, Reference, TrajectoryConfig, YawConfig};
use proptest::prelude::*;
use serde::Deserialize;
use std::f64::consts::{PI, TAU};

const TS: f64 = 0.02;

/// A scenario file with only a `[trajectory]` section, as the scenario layer will nest it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    trajectory: TrajectoryConfig,
}

fn parse(s: &str) -> Result<TrajectoryConfig, toml::de::Error> {
    toml::from_str::<File>(s).map(|f| f.trajectory)
}

fn cfg(path: PathConfig, yaw: YawConfig, join_s: f64) -> TrajectoryConfig {
    TrajectoryConfig { path, yaw, join_s }
}

/// Build a reference starting (at rest) at the path's own start point.
fn build(c: &TrajectoryConfig, secs: f64) -> Reference {
    let steps = (secs / TS).round() as usize;
    Reference::new(c, TS, steps, &c.start_point(TS)).expect("valid config")
}

fn analytic_paths() -> Vec<PathConfig> {
    vec![
        PathConfig::Hover {
            position_m: [0.5, -0.3, 1.2],
        },
        PathConfig::Circle {
            radius_m: 1.5,
            period_s: 12.0,
            altitude_m: 1.0,
            center_m: [0.3, -0.2],
        },
        PathConfig::Helix {
            radius_m: 1.0,
            period_s: 10.0,
            altitude_m: 0.5,
            climb_m_s: 0.05,
            center_m: [0.0, 0.0],
        },
        PathConfig::Figure8 {
            half_width_m: 1.2,
            period_s: 15.0,
            altitude_m: 1.5,
            center_m: [-0.1, 0.4],
        },
    ]
}

#[test]
fn circle_radius_period_and_speed_are_exact() {
    let (r, t, alt, c) = (1.0, 40.0, 1.0, [0.5, -0.25]);
    let conf = cfg(
        PathConfig::Circle {
            radius_m: r,
            period_s: t,
            altitude_m: alt,
            center_m: c,
        },
        YawConfig::default(),
        0.0,
    );
    let re = build(&conf, 120.0);
    let speed = TAU * r / t;
    let lap = (t / TS).round() as usize;
    for k in 0..re.len() {
        let p = re.point(k);
        let d = Vector3::new(p.pos.x - c[0], p.pos.y - c[1], 0.0);
        assert!((d.norm() - r).abs() < 1e-12, "radius at {k}");
        assert!((p.pos.z - alt).abs() < 1e-15);
        assert!((p.vel.norm() - speed).abs() < 1e-12, "speed at {k}");
        assert!(
            (p.acc.norm() - speed * speed / r).abs() < 1e-12,
            "centripetal at {k}"
        );
        // Velocity is tangent to the circle.
        assert!(p.vel.dot(&d).abs() < 1e-12);
        if k + lap < re.len() {
            assert!(
                (re.point(k + lap).pos - p.pos).norm() < 1e-9,
                "period at {k}"
            );
        }
    }
    assert!((re.peak_speed() - speed).abs() < 1e-12);
    assert!((re.peak_accel() - speed * speed / r).abs() < 1e-12);
    assert_eq!(re.peak_vertical_accel(), 0.0);
    // Starts at (cx + R, cy) and runs counter-clockwise.
    let p0 = re.point(0);
    assert!((p0.pos - Vector3::new(c[0] + r, c[1], alt)).norm() < 1e-15);
    assert!(p0.vel.y > 0.0);
}

/// Largest central-difference errors (velocity, acceleration, yaw rate) of a reference built at
/// period `ts`, joining from a point off the path.
fn fd_errors(path: &PathConfig, ts: f64) -> (f64, f64, f64) {
    let start = RefPoint::hold(Vector3::new(-0.4, 0.7, 0.0), 0.3);
    let join_s = 5.0;
    let c = cfg(
        path.clone(),
        YawConfig::Ramp {
            rate_deg_s: 5.0,
            start_deg: 10.0,
        },
        join_s,
    );
    let steps = (40.0 / ts).round() as usize;
    let re = Reference::new(&c, ts, steps, &start).unwrap();
    let (mut ev, mut ea, mut ey) = (0.0_f64, 0.0_f64, 0.0_f64);
    for k in 1..re.len() - 1 {
        let (a, b, m) = (re.point(k - 1), re.point(k + 1), re.point(k));
        let v_fd = (b.pos - a.pos) / (2.0 * ts);
        let a_fd = (b.pos - 2.0 * m.pos + a.pos) / (ts * ts);
        let y_fd = (b.yaw - a.yaw) / (2.0 * ts);
        ev = ev.max((v_fd - m.vel).norm());
        ey = ey.max((y_fd - m.yaw_rate).abs());
        // The quintic smoothstep has continuous s, s', s'' but a jerk step at the end of the
        // join; a second difference straddling that step is off by O(ts) (ts/6 times the jump),
        // not O(ts^2). Skip the one sample whose stencil straddles it.
        let t = k as f64 * ts;
        if (t - join_s).abs() > 0.999 * ts {
            ea = ea.max((a_fd - m.acc).norm());
        }
    }
    (ev, ea, ey)
}

/// Central differences of the position table agree with the stored velocity and acceleration to
/// O(Ts^2), for every analytic path, with a yaw ramp and a join from a point off the path (the
/// join's derivatives come from the product rule, so they are checked too). O(Ts^2) is checked
/// by halving Ts: the error must drop about fourfold.
#[test]
fn analytic_derivatives_match_finite_differences() {
    for path in analytic_paths() {
        let (ev, ea, ey) = fd_errors(&path, TS);
        let (ev2, ea2, ey2) = fd_errors(&path, TS / 2.0);
        // Constants: |p'''| / 6 and |p''''| / 12 of a 5 s join over ~2 m are below 0.5.
        assert!(ev < 0.5 * TS * TS, "{path:?}: velocity FD error {ev}");
        assert!(ea < 0.5 * TS * TS, "{path:?}: acceleration FD error {ea}");
        assert!(ey < 0.5 * TS * TS, "{path:?}: yaw-rate FD error {ey}");
        for (e1, e2, what) in [(ev, ev2, "vel"), (ea, ea2, "acc"), (ey, ey2, "yaw")] {
            // Second order (or already at rounding level).
            assert!(e1 < 1e-9 || e1 / e2 > 3.5, "{path:?}: {what} {e1} -> {e2}");
        }
    }
}

/// Replays the explicit-Euler recursion independently and compares every sample.
#[test]
fn rossler_is_the_euler_recursion() {
    let c = cfg(PathConfig::paper_rossler(), YawConfig::default(), 0.0);
    let re = build(&c, 200.0);
    let (a, b, cc, tau) = (0.2, 0.2, 5.7, 5.0);
    let h = TS / tau;
    let f = |x: [f64; 3]| [-x[1] - x[2], x[0] + a * x[1], b + x[2] * (x[0] - cc)];
    let mut x = [1.0, 1.0, 0.0];
    let step = |x: &mut [f64; 3]| {
        let d = f(*x);
        for i in 0..3 {
            x[i] += h * d[i];
        }
    };
    for _ in 0..50_000 {
        step(&mut x);
    }
    let scale = [0.1, 0.1, 0.05];
    let offset = [0.0, 0.0, 1.0];
    for k in 0..re.len() {
        let p = re.point(k);
        let d = f(x);
        for i in 0..3 {
            assert!(
                (p.pos[i] - (offset[i] + scale[i] * x[i])).abs() < 1e-12,
                "pos {k}"
            );
            assert!((p.vel[i] - scale[i] * d[i] / tau).abs() < 1e-12, "vel {k}");
        }
        step(&mut x);
    }
    // The burn-in leaves the start on the attractor: the first sample is where start_point says.
    assert_eq!(re.point(0).pos, c.start_point(TS).pos);
}

#[test]
fn rossler_euler_difference_equals_velocity() {
    let c = cfg(PathConfig::paper_rossler(), YawConfig::default(), 0.0);
    let re = build(&c, 400.0);
    let mut worst = 0.0_f64;
    for k in 0..re.len() - 1 {
        let d = (re.point(k + 1).pos - re.point(k).pos) / TS;
        worst = worst.max((d - re.point(k).vel).norm());
    }
    // Exact up to rounding of positions of order 1 m divided by Ts.
    assert!(worst < 1e-12, "Euler difference vs velocity: {worst}");
}

#[test]
fn rossler_acceleration_is_the_derivative_of_velocity() {
    let c = cfg(PathConfig::paper_rossler(), YawConfig::default(), 0.0);
    let re = build(&c, 400.0);
    let mut worst = 0.0_f64;
    for k in 1..re.len() - 1 {
        let d = (re.point(k + 1).vel - re.point(k - 1).vel) / (2.0 * TS);
        worst = worst.max((d - re.point(k).acc).norm());
    }
    assert!(worst < 1e-2 * re.peak_accel(), "acc vs FD of vel: {worst}");
}

#[test]
fn rossler_stays_in_the_expected_box_for_the_whole_paper_run() {
    let c = TrajectoryConfig::paper_rossler();
    let re = build(&c, 1600.0);
    let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
    for k in 0..re.len() {
        let p = re.point(k).pos;
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    }
    assert!(lo.x > -1.2 && hi.x < 1.3, "x range {} .. {}", lo.x, hi.x);
    assert!(lo.y > -1.2 && hi.y < 1.0, "y range {} .. {}", lo.y, hi.y);
    assert!(lo.z >= 1.0 && hi.z < 2.3, "z range {} .. {}", lo.z, hi.z);
    // About +-1 m across: the attractor really does fill the box.
    assert!(hi.x - lo.x > 1.5 && hi.y - lo.y > 1.5 && hi.z - lo.z > 0.8);
    // A first estimate of the peak speed said "under 0.7 m/s". With the specified recipe that
    // holds for the horizontal and the vertical speed separately (about 0.52 and 0.68 m/s), but
    // the 3D speed peaks near 0.77 m/s where the Z spike collapses (fast descent while moving
    // horizontally).
    let (mut h_speed, mut v_speed) = (0.0_f64, 0.0_f64);
    for k in 0..re.len() {
        let v = re.point(k).vel;
        h_speed = h_speed.max(v.xy().norm());
        v_speed = v_speed.max(v.z.abs());
    }
    assert!(h_speed < 0.7, "peak horizontal speed {h_speed}");
    assert!(v_speed < 0.7, "peak vertical speed {v_speed}");
    assert!(re.peak_speed() < 0.8, "peak speed {}", re.peak_speed());
    assert!(re.peak_speed() > 0.3);
    println!(
        "rossler 1600 s @ Ts = {TS}: peak speed {:.4} m/s (horizontal {h_speed:.4}, \
         vertical {v_speed:.4}), peak accel {:.4} m/s^2, \
         peak vertical accel {:.4} m/s^2, box x [{:.3}, {:.3}] y [{:.3}, {:.3}] z [{:.3}, {:.3}] m",
        re.peak_speed(),
        re.peak_accel(),
        re.peak_vertical_accel(),
        lo.x,
        hi.x,
        lo.y,
        hi.y,
        lo.z,
        hi.z
    );
    let circle = build(&TrajectoryConfig::paper_circle(), 120.0);
    println!(
        "circle 120 s (with 5 s join): peak speed {:.4} m/s, peak accel {:.4} m/s^2, \
         peak vertical accel {:.4} m/s^2",
        circle.peak_speed(),
        circle.peak_accel(),
        circle.peak_vertical_accel()
    );
}

#[test]
fn yaw_ramp_is_five_deg_per_second_and_unwrapped() {
    let c = TrajectoryConfig {
        join_s: 0.0,
        ..TrajectoryConfig::paper_rossler()
    };
    let re = build(&c, 1600.0);
    let rate = 5.0_f64.to_radians();
    for k in 0..re.len() - 1 {
        let (p, q) = (re.point(k), re.point(k + 1));
        assert!(((q.yaw - p.yaw) / TS - rate).abs() < 1e-9, "slope at {k}");
        assert_eq!(p.yaw_rate, rate);
    }
    let end = re.point(80_000);
    // 1600 s * 5 deg/s = 8000 deg, more than 22 turns; never wrapped.
    assert!((end.yaw - 8000.0_f64.to_radians()).abs() < 1e-9);
    assert!(end.yaw > 2.0 * TAU);
}

#[test]
fn join_starts_at_rest_at_the_start_and_ends_on_the_path() {
    let start = RefPoint::hold(Vector3::new(0.2, -0.5, 0.0), -0.4);
    let join_s = 5.0;
    for path in analytic_paths()
        .into_iter()
        .chain([PathConfig::paper_rossler()])
    {
        let yaw = YawConfig::Ramp {
            rate_deg_s: 5.0,
            start_deg: 0.0,
        };
        let joined =
            Reference::new(&cfg(path.clone(), yaw.clone(), join_s), TS, 1000, &start).unwrap();
        let plain = Reference::new(&cfg(path.clone(), yaw, 0.0), TS, 1000, &start).unwrap();
        let p0 = joined.point(0);
        assert_eq!(p0.pos, start.pos, "{path:?}");
        assert_eq!(p0.vel, Vector3::zeros());
        assert_eq!(p0.acc, Vector3::zeros());
        assert_eq!(p0.yaw, start.yaw);
        assert_eq!(p0.yaw_rate, 0.0);
        let k_end = (join_s / TS).round() as usize;
        for k in k_end..joined.len() {
            assert_eq!(joined.point(k), plain.point(k), "{path:?} at {k}");
        }
        // Inside the join the blend is strictly between start and path.
        let mid = joined.point(k_end / 2);
        assert_ne!(mid, plain.point(k_end / 2));
    }
}

#[test]
fn join_of_yaw_takes_the_short_way_round() {
    let start = RefPoint::hold(Vector3::new(0.0, 0.0, 1.0), 350.0_f64.to_radians());
    let c = cfg(
        PathConfig::Hover {
            position_m: [0.0, 0.0, 1.0],
        },
        YawConfig::Hold { yaw_deg: 0.0 },
        2.0,
    );
    let re = Reference::new(&c, TS, 500, &start).unwrap();
    // The path's 0 deg is read as 360 deg: a 10 deg turn, not 350 deg back.
    assert!((re.point(500).yaw - TAU).abs() < 1e-12);
    for k in 0..re.len() {
        assert!(re.point(k).yaw >= start.yaw - 1e-12);
    }
}

#[test]
fn zero_join_is_the_path_from_step_zero() {
    let c = cfg(PathConfig::paper_circle(), YawConfig::default(), 0.0);
    let re = Reference::new(&c, TS, 10, &RefPoint::default()).unwrap();
    let p0 = re.point(0);
    assert!((p0.pos - Vector3::new(1.0, 0.0, 1.0)).norm() < 1e-15);
    assert!((p0.vel.y - TAU / 40.0).abs() < 1e-15);
}

#[test]
fn window_is_three_consecutive_points_and_the_end_holds() {
    let c = TrajectoryConfig::paper_circle();
    let steps = 100;
    let re = build(&c, steps as f64 * TS);
    assert_eq!(re.len(), steps + 3);
    assert!(!re.is_empty());
    for k in 0..re.len() + 5 {
        let w = re.window(k);
        for i in 0..3 {
            assert_eq!(w.points[i], re.point(k + i));
        }
        assert!(w.is_finite());
    }
    let last = re.point(re.len() - 1);
    assert!(last.vel.norm() > 0.0);
    for k in [re.len(), re.len() + 1, usize::MAX - 1, usize::MAX] {
        let p = re.point(k);
        assert_eq!(p.pos, last.pos);
        assert_eq!(p.yaw, last.yaw);
        assert_eq!(p.vel, Vector3::zeros());
        assert_eq!(p.acc, Vector3::zeros());
        assert_eq!(p.yaw_rate, 0.0);
    }
    // No overflow at the very end of the index range.
    let w = re.window(usize::MAX);
    assert_eq!(w.points[2].pos, last.pos);
}

#[test]
fn start_point_is_the_path_at_time_zero() {
    let c = TrajectoryConfig::paper_circle();
    let s = c.start_point(TS);
    assert!((s.pos - Vector3::new(1.0, 0.0, 1.0)).norm() < 1e-15);
    assert_eq!(s.vel, Vector3::zeros());
    let h = cfg(
        PathConfig::Hover {
            position_m: [1.0, 2.0, 3.0],
        },
        YawConfig::Hold { yaw_deg: 90.0 },
        5.0,
    );
    let s = h.start_point(TS);
    assert_eq!(s.pos, Vector3::new(1.0, 2.0, 3.0));
    assert!((s.yaw - PI / 2.0).abs() < 1e-15);
    let r = TrajectoryConfig::paper_rossler().start_point(TS);
    assert!(r.pos.z >= 1.0 && r.pos.z < 2.3 && r.pos.x.abs() < 1.3);
}

fn err_field(c: &TrajectoryConfig) -> String {
    c.validate().expect_err("should be invalid").field
}

#[test]
fn validation_errors_name_their_field() {
    let circle = |radius_m: f64, period_s: f64, altitude_m: f64| {
        cfg(
            PathConfig::Circle {
                radius_m,
                period_s,
                altitude_m,
                center_m: [0.0, 0.0],
            },
            YawConfig::default(),
            5.0,
        )
    };
    assert!(circle(1.0, 40.0, 1.0).validate().is_ok());
    assert_eq!(err_field(&circle(-1.0, 40.0, 1.0)), "path.radius_m");
    assert_eq!(err_field(&circle(0.0, 40.0, 1.0)), "path.radius_m");
    assert_eq!(err_field(&circle(1.0, 0.0, 1.0)), "path.period_s");
    assert_eq!(err_field(&circle(1.0, f64::NAN, 1.0)), "path.period_s");
    assert_eq!(err_field(&circle(1.0, 40.0, f64::NAN)), "path.altitude_m");
    assert_eq!(
        err_field(&circle(f64::INFINITY, 40.0, 1.0)),
        "path.radius_m"
    );

    let mut c = circle(1.0, 40.0, 1.0);
    c.join_s = -1.0;
    assert_eq!(err_field(&c), "join_s");
    c.join_s = f64::NAN;
    assert_eq!(err_field(&c), "join_s");

    let mut c = circle(1.0, 40.0, 1.0);
    c.path = PathConfig::Circle {
        radius_m: 1.0,
        period_s: 40.0,
        altitude_m: 1.0,
        center_m: [0.0, f64::NAN],
    };
    assert_eq!(err_field(&c), "path.center_m[1]");

    c.path = PathConfig::Helix {
        radius_m: 1.0,
        period_s: 40.0,
        altitude_m: 1.0,
        climb_m_s: f64::NAN,
        center_m: [0.0, 0.0],
    };
    assert_eq!(err_field(&c), "path.climb_m_s");
    c.path = PathConfig::Figure8 {
        half_width_m: -2.0,
        period_s: 40.0,
        altitude_m: 1.0,
        center_m: [0.0, 0.0],
    };
    assert_eq!(err_field(&c), "path.half_width_m");
    c.path = PathConfig::Hover {
        position_m: [0.0, f64::NAN, 1.0],
    };
    assert_eq!(err_field(&c), "path.position_m[1]");

    let rossler = |f: &dyn Fn(&mut PathConfig)| {
        let mut p = PathConfig::paper_rossler();
        f(&mut p);
        cfg(p, YawConfig::default(), 5.0)
    };
    let set_tau = |p: &mut PathConfig| {
        if let PathConfig::Rossler { tau_s, .. } = p {
            *tau_s = 0.0;
        }
    };
    let set_c = |p: &mut PathConfig| {
        if let PathConfig::Rossler { c, .. } = p {
            *c = f64::NAN;
        }
    };
    let set_scale = |p: &mut PathConfig| {
        if let PathConfig::Rossler { scale, .. } = p {
            scale[2] = f64::INFINITY;
        }
    };
    assert_eq!(err_field(&rossler(&set_tau)), "path.tau_s");
    assert_eq!(err_field(&rossler(&set_c)), "path.c");
    assert_eq!(err_field(&rossler(&set_scale)), "path.scale[2]");

    let mut c = circle(1.0, 40.0, 1.0);
    c.yaw = YawConfig::Ramp {
        rate_deg_s: f64::NAN,
        start_deg: 0.0,
    };
    assert_eq!(err_field(&c), "yaw.rate_deg_s");
    c.yaw = YawConfig::Ramp {
        rate_deg_s: 5.0,
        start_deg: f64::INFINITY,
    };
    assert_eq!(err_field(&c), "yaw.start_deg");
    c.yaw = YawConfig::Hold { yaw_deg: f64::NAN };
    assert_eq!(err_field(&c), "yaw.yaw_deg");

    // Reference::new validates too, and checks its own arguments.
    let c = circle(-1.0, 40.0, 1.0);
    let e = Reference::new(&c, TS, 10, &RefPoint::default()).unwrap_err();
    assert_eq!(e.field, "path.radius_m");
    assert_eq!(e.within("trajectory").field, "trajectory.path.radius_m");
    let c = circle(1.0, 40.0, 1.0);
    for ts in [0.0, -0.01, f64::NAN] {
        let e = Reference::new(&c, ts, 10, &RefPoint::default()).unwrap_err();
        assert_eq!(e.field, "ts");
    }
    let bad_start = RefPoint::hold(Vector3::new(f64::NAN, 0.0, 0.0), 0.0);
    let e = Reference::new(&c, TS, 10, &bad_start).unwrap_err();
    assert_eq!(e.field, "start");
    let e = Reference::new(&c, TS, usize::MAX, &RefPoint::default()).unwrap_err();
    assert_eq!(e.field, "steps");
}

#[test]
fn a_diverging_rossler_is_an_error_not_a_panic() {
    // ts / tau = 2: explicit Euler blows up.
    let c = cfg(PathConfig::paper_rossler(), YawConfig::default(), 0.0);
    let e = Reference::new(&c, 10.0, 100, &RefPoint::default()).unwrap_err();
    assert_eq!(e.field, "path.tau_s");
    // start_point does not panic either.
    let _ = c.start_point(10.0);
}

#[test]
fn toml_sections_parse() {
    let c = parse(
        r#"
        [trajectory.path]
        kind = "circle"
        radius_m = 1.0
        period_s = 40.0
        altitude_m = 1.0
        "#,
    )
    .unwrap();
    assert_eq!(c, TrajectoryConfig::paper_circle());
    assert_eq!(c.join_s, 5.0);
    assert_eq!(c.yaw, YawConfig::Hold { yaw_deg: 0.0 });

    let c = parse(
        r#"
        [trajectory.path]
        kind = "rossler"
        [trajectory.yaw]
        kind = "ramp"
        rate_deg_s = 5.0
        "#,
    )
    .unwrap();
    assert_eq!(c, TrajectoryConfig::paper_rossler());

    let c = parse(
        r#"
        [trajectory]
        join_s = 0.0
        [trajectory.path]
        kind = "rossler"
        tau_s = 4.0
        burn_in_steps = 10
        offset_m = [0.0, 0.0, 2.0]
        [trajectory.yaw]
        kind = "hold"
        yaw_deg = 30.0
        "#,
    )
    .unwrap();
    assert_eq!(c.join_s, 0.0);
    match c.path {
        PathConfig::Rossler {
            a,
            tau_s,
            burn_in_steps,
            offset_m,
            initial_state,
            scale,
            ..
        } => {
            assert_eq!((a, tau_s, burn_in_steps), (0.2, 4.0, 10));
            assert_eq!(offset_m, [0.0, 0.0, 2.0]);
            assert_eq!(initial_state, [1.0, 1.0, 0.0]);
            assert_eq!(scale, [0.1, 0.1, 0.05]);
        }
        other => panic!("parsed {other:?}"),
    }

    for (src, want) in [
        (
            "[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]",
            PathConfig::Hover {
                position_m: [0.0, 0.0, 1.0],
            },
        ),
        (
            "[trajectory.path]\nkind = \"helix\"\nradius_m = 1.0\nperiod_s = 20.0\naltitude_m = 0.5\nclimb_m_s = 0.1\ncenter_m = [1.0, 2.0]",
            PathConfig::Helix {
                radius_m: 1.0,
                period_s: 20.0,
                altitude_m: 0.5,
                climb_m_s: 0.1,
                center_m: [1.0, 2.0],
            },
        ),
        (
            "[trajectory.path]\nkind = \"figure8\"\nhalf_width_m = 1.0\nperiod_s = 30.0\naltitude_m = 1.0",
            PathConfig::Figure8 {
                half_width_m: 1.0,
                period_s: 30.0,
                altitude_m: 1.0,
                center_m: [0.0, 0.0],
            },
        ),
    ] {
        assert_eq!(parse(src).unwrap().path, want);
    }
}

#[test]
fn toml_errors_name_the_problem() {
    let unknown_kind = parse("[trajectory.path]\nkind = \"spiral\"\nradius_m = 1.0").unwrap_err();
    assert!(
        unknown_kind.to_string().contains("spiral"),
        "{unknown_kind}"
    );

    let unknown_key = parse(
        "[trajectory.path]\nkind = \"circle\"\nradius_m = 1.0\nperiod_s = 40.0\naltitude_m = 1.0\nradius = 2.0",
    )
    .unwrap_err();
    assert!(unknown_key.to_string().contains("radius"), "{unknown_key}");

    let unknown_top = parse(
        "[trajectory]\njoin = 1.0\n[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]",
    )
    .unwrap_err();
    assert!(unknown_top.to_string().contains("join"), "{unknown_top}");

    let unknown_yaw = parse(
        "[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]\n[trajectory.yaw]\nkind = \"ramp\"\nrate = 5.0",
    )
    .unwrap_err();
    assert!(unknown_yaw.to_string().contains("rate"), "{unknown_yaw}");

    let missing = parse("[trajectory.path]\nkind = \"circle\"\nradius_m = 1.0").unwrap_err();
    assert!(missing.to_string().contains("period_s"), "{missing}");
}

proptest! {
    // No regression files: this test writes nothing into the source tree.
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::with_cases(64)
    })]

    /// Any positive radius and period: constant speed 2 pi R / T after the join, no panics,
    /// everything finite.
    #[test]
    fn circle_speed_for_any_size(
        r in 0.01f64..50.0,
        t in 0.5f64..500.0,
        // A join is none (0) or at least 1 ms: shorter ones are refused naming `join_s`.
        join in prop_oneof![Just(0.0), 0.001f64..10.0],
    ) {
        let c = cfg(
            PathConfig::Circle { radius_m: r, period_s: t, altitude_m: 1.0, center_m: [0.0, 0.0] },
            YawConfig::Ramp { rate_deg_s: 5.0, start_deg: 0.0 },
            join,
        );
        let re = Reference::new(&c, TS, 600, &RefPoint::default()).unwrap();
        let speed = TAU * r / t;
        for k in 0..re.len() {
            let p = re.point(k);
            prop_assert!(re.window(k).is_finite());
            if k as f64 * TS >= join {
                prop_assert!((p.vel.norm() - speed).abs() <= 1e-9 * speed.max(1.0));
            }
        }
    }
}

#[test]
fn random_access_and_the_cursor_give_the_same_bits_across_checkpoints() {
    // The reference is generated on demand (never stored for the whole run): a cursor walks it
    // in order, `point(k)` re-steps the Rossler recursion from a checkpoint. Both must give
    // exactly the samples of the one sequential recursion, at and around every checkpoint.
    for c in [
        cfg(
            PathConfig::paper_rossler(),
            YawConfig::Ramp {
                rate_deg_s: 5.0,
                start_deg: 0.0,
            },
            5.0,
        ),
        TrajectoryConfig::paper_circle(),
    ] {
        let re = build(&c, 30.0);
        let mut cur = re.cursor();
        for k in 0..re.len() + 3 {
            let w = *cur.window();
            assert_eq!(w, re.window(k), "window {k}");
            assert_eq!(w.points[0], re.point(k), "point {k}");
            cur.advance(&re);
        }
        // Past the end the last position and yaw are held still.
        let last = re.point(re.len() - 1);
        assert_eq!(re.point(re.len() + 10), RefPoint::hold(last.pos, last.yaw));
    }
}
