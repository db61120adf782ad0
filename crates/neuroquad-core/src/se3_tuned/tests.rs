//! Unit tests of `se3-tuned` at one step (closed-loop tests: `tests/se3_tuned.rs`).

use crate::real::{self, Real};

use super::*;
use crate::params::QBALL_X4;
use crate::reference::RefPoint;
use crate::se3::{Se3Controller, Se3Design};

fn hover_ref(yaw: Real) -> RefWindow {
    RefWindow::constant(RefPoint::hold(Vector3::new(0.0, 0.0, 1.0), yaw))
}

/// Every addition off, no integrator: the design `se3` flies with these poles.
fn bare(poles: Se3Design) -> Se3TunedDesign {
    Se3TunedDesign {
        poles,
        yaw_wn: poles.att_wn,
        position_error_limit: Real::INFINITY,
        attitude_rate_limit: Real::INFINITY,
        jerk_feedforward: false,
        snap_feedforward: false,
        force_derivative_feedback: false,
        antiwindup_tracking_s: Real::INFINITY,
        delay_predictor: false,
        predictor_integral: false,
        lag_inversion: 0.0,
        repeat: crate::repetitive::RepetitiveConfig::OFF,
    }
}

#[test]
fn hover_is_exact_and_quiet() {
    let mut c = Se3Tuned::from_params(QBALL_X4);
    let x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.4);
    let cmd = c.step(&x, &hover_ref(0.4), &Thrusts::default()).unwrap();
    for t in cmd.thrusts.0 {
        assert!((t - 3.5).abs() < 1e-12, "{t}");
    }
    assert!(!cmd.saturated);
    let mut tel = [Real::NAN; SIGNALS.len()];
    c.telemetry(&mut tel);
    assert!(tel.iter().all(|v| v.abs() < 1e-12), "{tel:?}");
    assert_eq!(c.name(), "se3-tuned");
    assert_eq!(c.signals().len(), tel.len());
}

#[test]
fn with_every_addition_off_it_is_se3() {
    // No integrator (the two integrators differ by design), no feed-forward, no belief: the
    // same force and moment as the Table II baseline, on a moving, tilted, turning state.
    let poles = Se3Design {
        pos_wi: 0.0,
        ..Se3Design::DEFAULT
    };
    let mut a = Se3Tuned::new(QBALL_X4, bare(poles), ActuatorBelief::IDEAL);
    let mut b = Se3Controller::from_design(QBALL_X4, &poles);
    let x = State {
        phi: 0.1,
        theta: -0.05,
        psi: 0.3,
        p: 0.2,
        q: -0.1,
        r: 0.05,
        x: 0.2,
        y: -0.1,
        z: 0.9,
        u: 0.3,
        v: -0.2,
        w: 0.1,
    };
    let mut r = RefPoint::hold(Vector3::new(0.0, 0.0, 1.0), 0.5);
    r.vel = Vector3::new(0.1, 0.2, 0.0);
    r.acc = Vector3::new(-0.3, 0.1, 0.2);
    r.yaw_rate = 0.1;
    let w = RefWindow::constant(r);
    for _ in 0..3 {
        let ca = a.step(&x, &w, &Thrusts::default()).unwrap();
        let cb = b.step(&x, &w, &Thrusts::default()).unwrap();
        for i in 0..4 {
            assert!((ca.thrusts.0[i] - cb.thrusts.0[i]).abs() < 1e-12);
        }
        assert!((ca.requested.roll - cb.requested.roll).abs() < 1e-12);
    }
}

#[test]
fn reference_jerk_turns_the_desired_rate() {
    // A reference whose x acceleration grows at 1 m/s^3: the thrust direction pitches forward
    // at about j / g = 0.1 rad/s, which the feed-forward asks of q.
    let mut c = Se3Tuned::from_params(QBALL_X4);
    let at = |i: usize| {
        let mut p = RefPoint::hold(Vector3::new(0.0, 0.0, 1.0), 0.0);
        p.acc = Vector3::new(0.02 * i as Real, 0.0, 0.0);
        p
    };
    let w = RefWindow {
        points: [at(0), at(1), at(2)],
    };
    let x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0);
    c.step(&x, &w, &Thrusts::default()).unwrap();
    let mut tel = [0.0; SIGNALS.len()];
    c.telemetry(&mut tel);
    let q_d = tel[3];
    assert!((q_d - 0.1).abs() < 1e-3, "q_d = {q_d}");
    assert!(tel[2].abs() < 1e-9 && tel[4].abs() < 1e-9);
}

#[test]
fn integrator_holds_and_unwinds_while_the_tilt_is_cut() {
    let x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0);
    let near = RefWindow::constant(RefPoint::hold(Vector3::new(-0.05, 0.0, 1.0), 0.0));
    let far = RefWindow::constant(RefPoint::hold(Vector3::new(-5.0, 0.0, 1.0), 0.0));
    let tel = |c: &Se3Tuned| {
        let mut t = [0.0; SIGNALS.len()];
        c.telemetry(&mut t);
        t
    };
    // Below the tilt cut: plain integration, xi += Ts ki ex.
    let mut c = Se3Tuned::from_params(QBALL_X4);
    c.step(&x, &near, &Thrusts::default()).unwrap();
    let ki = c.gains().ki[0];
    assert!((c.integral().x - 0.02 * ki * 0.05).abs() < 1e-12);
    assert_eq!(tel(&c)[11], 0.0, "nothing held");
    // Far away the cone cuts: an unwound integrator is held where it is (conditional
    // integration), and back-calculation never winds it the other way.
    let mut c = Se3Tuned::from_params(QBALL_X4);
    for _ in 0..200 {
        c.step(&x, &far, &Thrusts::default()).unwrap();
    }
    assert_eq!((tel(&c)[10], tel(&c)[11]), (1.0, 1.0), "cut and held");
    assert_eq!(c.integral().x, 0.0);
    // Wound up near the target, then cut: it bleeds toward zero by Ts |dF| / Tt a step, and
    // stops there.
    let mut c = Se3Tuned::from_params(QBALL_X4);
    for _ in 0..50 {
        c.step(&x, &near, &Thrusts::default()).unwrap();
    }
    let wound = c.integral().x;
    assert!(wound > 0.5, "{wound}");
    c.step(&x, &far, &Thrusts::default()).unwrap();
    let once = c.integral().x;
    assert!(once < wound && once >= 0.0, "{wound} -> {once}");
    for _ in 0..200 {
        c.step(&x, &far, &Thrusts::default()).unwrap();
    }
    assert_eq!(c.integral().x, 0.0);
}

#[test]
fn lag_inversion_scales_the_step_by_the_documented_gain() {
    let belief = ActuatorBelief {
        time_constant_s: 0.05,
        delay_steps: 0,
    };
    let a = real::exp(-0.02 / 0.05);
    let mut design = Se3TunedDesign::DEFAULT;
    let x = State::at_rest(Vector3::new(0.0, 0.0, 0.99), 0.0);
    let r = hover_ref(0.0);
    let mut blind = Se3Tuned::new(
        QBALL_X4,
        Se3TunedDesign {
            lag_inversion: 0.0,
            ..design
        },
        belief,
    );
    let step0 = blind.step(&x, &r, &Thrusts::default()).unwrap().thrusts.0[0] - 3.5;
    for share in [0.5, 1.0] {
        design.lag_inversion = share;
        let mut c = Se3Tuned::new(QBALL_X4, design, belief);
        let step = c.step(&x, &r, &Thrusts::default()).unwrap().thrusts.0[0] - 3.5;
        let gain = 1.0 + share * (1.0 / (1.0 - a) - 1.0);
        // Each step is a thrust near 3.6 N less 3.5, rounded to half an ulp of 3.6 (an ulp of
        // one), and `step0` is scaled by the gain (up to 3): 4 ulps of one; f32 1.2e-7 measured.
        assert!(
            (step - gain * step0).abs() < crate::real::ulps(1e-12, 4.0),
            "{share}: {step} vs {step0}"
        );
    }
}

#[test]
fn overflowing_inputs_give_a_finite_command() {
    let mut c = Se3Tuned::new(
        QBALL_X4,
        Se3TunedDesign::DEFAULT,
        ActuatorBelief {
            time_constant_s: 0.05,
            delay_steps: 2,
        },
    );
    let x = State {
        x: Real::MAX * 0.95,
        u: Real::MAX * 0.95,
        p: real::sqrt(Real::MAX) * 0.75,
        ..State::default()
    };
    let far = RefWindow::constant(RefPoint::hold(
        Vector3::new(-Real::MAX * 0.95, 0.0, 0.0),
        Real::MAX * 1e-8,
    ));
    for _ in 0..3 {
        let cmd = c.step(&x, &far, &Thrusts::default()).unwrap();
        assert!(cmd.thrusts.0.iter().all(|t| t.is_finite() && *t >= 0.0));
        assert!(c.integral().iter().all(|v| v.is_finite()));
    }
}
