//! `moment_filter`: the law's roll, pitch and yaw moments through a first-order low-pass
//! before the mixer, inside the loop's belief. A roll-moment disturbance stepped onto a hover
//! at rest: the first command after it carries `α` of the law's moment (the law sees the same
//! state with and without the filter up to then) and the law's collective unchanged; the loop
//! then asks again for what the filter held back, and the vehicle ends up holding the
//! disturbance as without the filter.

mod common;

use neuroquad_core::controller::Controller;
use neuroquad_core::mixer::mix;
use neuroquad_core::model::euler_step;
use neuroquad_core::neural::{NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts, Wrench};

/// The disturbance roll moment, N m, from step `ONSET` on.
const MOMENT_NM: f64 = 0.05;
const ONSET: usize = 100;
const STEPS: usize = 600;
const HZ: f64 = 5.0;

fn config(on: bool) -> NeuralSmcConfig {
    NeuralSmcConfig {
        moment_filter: on,
        moment_filter_hz: HZ,
        ..common::ideal_vehicle()
    }
}

/// The hover with the roll moment stepped on at `ONSET`: the wrench of every command sent.
fn hover(config: NeuralSmcConfig) -> (Vec<Wrench>, State) {
    let p = QBALL_X4;
    let mut c = NeuralSmc::new(p, config);
    let r = RefWindow::constant(RefPoint::hold(common::SETPOINT, 0.0));
    let mut x = State::at_rest(common::SETPOINT, 0.0);
    let mut u = Thrusts::uniform(p.hover_thrust_per_rotor());
    let mut sent = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        let cmd = c
            .step(&x, &r, &u)
            .map_err(|e| format!("step {k}: {e}"))
            .unwrap();
        u = cmd.thrusts;
        sent.push(mix(&p, &u));
        let mut next = euler_step(&p, &x, &mix(&p, &u));
        if k >= ONSET {
            next.p += p.ts * MOMENT_NM / p.inertia[0];
        }
        x = next;
    }
    (sent, x)
}

#[test]
fn the_filter_is_off_unless_asked_for() {
    assert!(!NeuralSmcConfig::default().moment_filter);
    assert!(!NeuralSmcConfig::vehicle().moment_filter);
    assert!(!NeuralSmcConfig {
        moment_filter: true,
        ..NeuralSmcConfig::default()
    }
    .is_paper());
}

#[test]
fn the_first_command_after_a_moment_step_carries_alpha_of_the_law_and_the_rest_follows() {
    let (off, x_off) = hover(config(false));
    let (on, x_on) = hover(config(true));
    let alpha = 1.0 - (-2.0 * core::f64::consts::PI * HZ * QBALL_X4.ts).exp();
    // The law first sees the disturbance at ONSET + 1; until then both runs hold the hover.
    let k = ONSET + 1;
    let base = off[k - 1].roll;
    assert!((on[k - 1].roll - base).abs() < 1e-9);
    let (d_off, d_on) = (off[k].roll - base, on[k].roll - base);
    assert!(d_off.abs() > 1e-3, "the law reacts: {d_off} N m");
    assert!(
        (d_on - alpha * d_off).abs() < 1e-6 * d_off.abs(),
        "first roll command change {d_on} N m, alpha {alpha} of {d_off} N m"
    );
    assert!((on[k].thrust - off[k].thrust).abs() < 1e-9);
    // Settled: both hold the disturbance with the same roll moment and attitude.
    let (m_off, m_on) = (off[STEPS - 1].roll, on[STEPS - 1].roll);
    assert!(
        (m_on - m_off).abs() < 0.02 * MOMENT_NM,
        "{m_on} N m with the filter, {m_off} N m without"
    );
    assert!(
        (x_on.phi - x_off.phi).abs() < 1e-3,
        "{} vs {}",
        x_on.phi,
        x_off.phi
    );
}
