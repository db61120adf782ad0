//! `incremental_moments`: the rotational sliding mode of `neural-smc-vehicle` asks for an
//! increment on the IMU's angular acceleration, so a disturbance moment is measured (within a
//! few IMU periods) instead of learned by the rate neurons' EKF (which is tuned to the gyro's
//! noise and takes about half a second); without IMU samples the option changes nothing.

mod common;

use nalgebra::Vector3;
use neuroquad_core::controller::{Controller, ImuMeasurement, Measurements};
use neuroquad_core::mixer::mix;
use neuroquad_core::model::euler_step;
use neuroquad_core::neural::{NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};

const STEP_AT: usize = 100;

fn config(incremental: bool) -> NeuralSmcConfig {
    NeuralSmcConfig {
        incremental_moments: incremental,
        // A 12 Hz filter (the preset's is slower, tuned against the gyro's noise, which this
        // hover has none of): the numbers below are measured with it.
        incremental_filter_hz: 12.0,
        ..common::ideal_vehicle()
    }
}

/// Hover at 1 m on ideal actuators; from step `STEP_AT` a constant roll moment `md` (N m)
/// acts on the vehicle. The controller receives the true state and ten gyro and
/// specific-force samples a period (`imu`), or none. Returns the roll angle at every step
/// and the controller's measured angular disturbance at the last step.
fn hover_under_a_moment(
    incremental: bool,
    imu: bool,
    md: f64,
    steps: usize,
) -> (Vec<f64>, Option<Vector3<f64>>) {
    let p = QBALL_X4;
    let mut c = NeuralSmc::new(p, config(incremental));
    let hold = Vector3::new(0.0, 0.0, 1.0);
    let r = RefWindow::constant(RefPoint::hold(hold, 0.0));
    let mut x = State::at_rest(hold, 0.0);
    let mut u = Thrusts::uniform(p.hover_thrust_per_rotor());
    let mut prev = x;
    let mut roll = Vec::new();
    for k in 0..steps {
        let mut m = Measurements::EMPTY;
        if imu {
            // Ten samples over the period that ends at t_k: the rates between the two ends,
            // the specific force of the thrust delivered over it.
            let w = mix(&p, &u);
            for i in 1..=10 {
                let s = i as f64 / 10.0;
                m.push_imu(ImuMeasurement {
                    t: (k as f64 - 1.0 + s) * p.ts,
                    gyro: prev.rates() * (1.0 - s) + x.rates() * s,
                    specific_force: Vector3::new(0.0, 0.0, w.thrust / p.mass),
                });
            }
        }
        let cmd = c.step_measured(&m, &x, &r, &u).unwrap();
        u = cmd.thrusts;
        prev = x;
        x = euler_step(&p, &x, &mix(&p, &u));
        if k + 1 >= STEP_AT {
            let mut w = x.rates();
            w.x += p.ts * md / p.inertia[0];
            x.set_rates(w);
        }
        roll.push(x.phi);
    }
    (roll, c.measured_angular_disturbance())
}

#[test]
fn a_constant_disturbance_moment_is_measured_and_rejected_within_a_few_imu_periods() {
    let p = QBALL_X4;
    let md = 0.05;
    let steps = STEP_AT + 40;
    let (with, dist) = hover_under_a_moment(true, true, md, steps);
    let (without, none) = hover_under_a_moment(false, true, md, steps);
    assert!(none.is_none());
    // The measured disturbance is the moment's angular acceleration, within 2 %.
    let d = dist.unwrap();
    let expect = md / p.inertia[0];
    assert!(
        (d.x - expect).abs() < 0.02 * expect,
        "{d:?} against {expect}"
    );
    assert!(
        d.y.abs() < 0.02 * expect && d.z.abs() < 0.02 * expect,
        "{d:?}"
    );
    let peak = |v: &[f64]| v[STEP_AT..].iter().fold(0.0f64, |a, b| a.max(b.abs()));
    // With the option the roll the moment causes peaks within five periods at 3.6 mrad and is
    // within 2.2 mrad 40 periods (0.8 s) on; without it the rate neurons' EKF (tuned to the
    // gyro's noise) has not learnt the moment by then and the roll is at 23 mrad.
    let (pw, po) = (peak(&with), peak(&without));
    assert!(pw < 3.8e-3, "peak roll with the option {pw} rad");
    assert!(with[steps - 1].abs() < 3e-3, "{}", with[steps - 1]);
    assert!(po > 5.0 * pw, "peak roll without {po} against {pw} with");
    assert!(without[steps - 1] > without[steps - 10], "{without:?}");
}

#[test]
fn without_imu_samples_the_option_changes_nothing() {
    let steps = STEP_AT + 40;
    let (a, da) = hover_under_a_moment(true, false, 0.05, steps);
    let (b, _) = hover_under_a_moment(false, false, 0.05, steps);
    assert_eq!(a, b);
    assert!(da.is_none());
}
