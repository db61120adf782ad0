//! The options of `neural-smc-vehicle` that are properties of the law alone: the rate bound on
//! the sliding-mode controls holds step to step whatever the measurements do, and the preset
//! with the actuator model off is still a valid controller on any noisy input.

use nalgebra::Vector3;
use neuroquad_core::controller::Controller;
use neuroquad_core::neural::{ActuatorModel, NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};

/// A circle of radius 0.8 m and period `period_s` at 1 m, sampled at k, k+1, k+2.
fn fast_circle(k: usize, ts: f64, period_s: f64) -> RefWindow {
    let w = 2.0 * core::f64::consts::PI / period_s;
    let r = 0.8;
    let pt = |t: f64| RefPoint {
        pos: Vector3::new(r * (w * t).cos() - r, r * (w * t).sin(), 1.0),
        vel: Vector3::new(-r * w * (w * t).sin(), r * w * (w * t).cos(), 0.0),
        acc: Vector3::new(-r * w * w * (w * t).cos(), -r * w * w * (w * t).sin(), 0.0),
        yaw: 0.0,
        yaw_rate: 0.0,
    };
    let t = k as f64 * ts;
    RefWindow {
        points: [pt(t), pt(t + ts), pt(t + 2.0 * ts)],
    }
}

/// Position RMSE (m) over the last 10 s of 20 s on [`fast_circle`], the plant the Euler step
/// of eq. (4) behind a transport delay of `delay` periods that the controller believes.
fn circle_rmse_behind_delay(delay: usize, period_s: f64) -> f64 {
    use neuroquad_core::mixer::mix;
    use neuroquad_core::model::euler_step;
    let p = QBALL_X4;
    let config = NeuralSmcConfig {
        actuator: ActuatorModel {
            time_constant_s: 0.0,
            delay_steps: delay,
        },
        ..NeuralSmcConfig::vehicle()
    };
    let mut c = NeuralSmc::new(p, config);
    let hover = Thrusts::uniform(p.hover_thrust_per_rotor());
    let mut x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0);
    let mut line = std::collections::VecDeque::from(vec![hover; delay]);
    let mut applied = hover;
    let (mut sum, mut n) = (0.0, 0);
    for k in 0..1000 {
        let w = fast_circle(k, p.ts, period_s);
        if k >= 500 {
            sum += (x.position() - w.now().pos).norm_squared();
            n += 1;
        }
        let cmd = c.step(&x, &w, &applied).unwrap();
        applied = cmd.thrusts;
        line.push_back(cmd.thrusts);
        let at_motors = line.pop_front().unwrap();
        x = euler_step(&p, &x, &mix(&p, &at_motors));
    }
    (sum / n as f64).sqrt()
}

#[test]
fn behind_a_delay_the_predicted_law_tracks_a_turning_path_as_without_it() {
    // The law run D periods ahead reads the reference beyond the window it is given: the
    // extrapolation must keep the path's jerk, or the tilt references lose their rate
    // feed-forward and the attitude lags the turn. Measured here (from rest, the start of the
    // turn included): 2.0 mm at 8 s a lap and 7.1 mm at 4 s without the delay, 1.8-1.9 and
    // 4.3-5.7 mm behind one or two periods; with the acceleration held beyond the window,
    // 6.0 mm at 8 s behind one period.
    for period in [8.0, 4.0] {
        let free = circle_rmse_behind_delay(0, period);
        for delay in [1, 2] {
            let rmse = circle_rmse_behind_delay(delay, period);
            assert!(
                rmse < 1.1 * free,
                "period {period} s, delay {delay}: {rmse} m against {free} m without the delay"
            );
        }
    }
}

/// Hover measurements at rest with the IMU reading `extra` (m/s², body axes) on top of the
/// hover thrust's specific force from step `from` on; the velocity disturbance the law uses
/// (`NeuralSmc::measured_disturbance`) at each step.
fn measured_after_a_force_step(
    extra: Vector3<f64>,
    from: usize,
    steps: usize,
) -> Vec<Vector3<f64>> {
    use neuroquad_core::controller::{ImuMeasurement, Measurements};
    let p = QBALL_X4;
    let config = NeuralSmcConfig {
        actuator: ActuatorModel {
            time_constant_s: 0.05,
            delay_steps: 1,
        },
        imu_disturbance: true,
        ..NeuralSmcConfig::vehicle()
    };
    let mut c = NeuralSmc::new(p, config);
    let x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0);
    let r = RefWindow::constant(RefPoint::hold(Vector3::new(0.0, 0.0, 1.0), 0.0));
    let hover = Thrusts::uniform(p.hover_thrust_per_rotor());
    let mut out = Vec::new();
    for k in 0..steps {
        let mut m = Measurements::EMPTY;
        // Ten 500 Hz samples over the period that ends at t_k.
        for i in 0..10 {
            let f = Vector3::new(0.0, 0.0, p.gravity)
                + if k >= from { extra } else { Vector3::zeros() };
            m.push_imu(ImuMeasurement {
                t: (k as f64 - 1.0 + (i + 1) as f64 / 10.0) * p.ts,
                gyro: Vector3::zeros(),
                specific_force: f,
            });
        }
        c.step_measured(&m, &x, &r, &hover).unwrap();
        out.push(
            c.measured_disturbance()
                .unwrap_or_else(|| Vector3::repeat(f64::NAN)),
        );
    }
    out
}

#[test]
fn a_force_step_is_measured_within_one_period_of_imu_samples() {
    // 0.5 m/s² along body x from step 100: the disturbance the law uses moves by Ts 0.5 m/s
    // per step at once (the identifier sees a state at rest and learns nothing, so only the
    // measurement can show it); the blend towards the identifier's mean takes it back over
    // `imu_disturbance_blend_s` (0.76 s), not within a step.
    let p = QBALL_X4;
    let d = measured_after_a_force_step(Vector3::new(0.5, 0.0, 0.0), 100, 110);
    // The y axis saw no force: it carries what moves anyway (the identifier's start from
    // its initial weights), so x − y is the force's part alone.
    let part = |v: &Vector3<f64>| v.x - v.y;
    assert!(part(&d[99]).abs() < 1e-9);
    let expect = 0.5 * p.ts;
    let jump = part(&d[100]);
    assert!(
        (jump - expect).abs() < 0.03 * expect,
        "jump {jump} against {expect}"
    );
    assert!((d[100].z - d[100].y).abs() < 1e-9);
    // Ten periods later most of it is still there (the blend's time constant is 38 periods).
    assert!(part(&d[109]) > 0.75 * expect, "{:?}", d[109]);
}

#[test]
fn without_imu_samples_the_option_changes_nothing() {
    // The idealised loop hands the controller no samples: the option is then the preset.
    let p = QBALL_X4;
    let model = ActuatorModel {
        time_constant_s: 0.05,
        delay_steps: 1,
    };
    let mut a = NeuralSmc::new(
        p,
        NeuralSmcConfig {
            actuator: model,
            ..NeuralSmcConfig::vehicle()
        },
    );
    let mut b = NeuralSmc::new(
        p,
        NeuralSmcConfig {
            actuator: model,
            imu_disturbance: !NeuralSmcConfig::vehicle().imu_disturbance,
            ..NeuralSmcConfig::vehicle()
        },
    );
    let mut xa = State::at_rest(Vector3::new(0.1, -0.1, 0.9), 0.1);
    let (mut ua, mut ub) = (
        Thrusts::uniform(p.hover_thrust_per_rotor()),
        Thrusts::uniform(p.hover_thrust_per_rotor()),
    );
    for k in 0..300 {
        let w = fast_circle(k, p.ts, 8.0);
        let ca = a.step(&xa, &w, &ua).unwrap();
        let cb = b.step(&xa, &w, &ub).unwrap();
        assert_eq!(ca, cb, "step {k}");
        ua = ca.thrusts;
        ub = cb.thrusts;
        xa = neuroquad_core::model::euler_step(&p, &xa, &neuroquad_core::mixer::mix(&p, &ua));
    }
}
