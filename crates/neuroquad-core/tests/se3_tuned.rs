//! Closed-loop tests of `se3-tuned` on a small truth plant: the nominal model of eq. (4)
//! integrated by RK4 (10 sub-steps per `Ts`), behind a first-order rotor lag (integrated
//! exactly per sub-step) and a transport delay of whole periods, optionally with a heavier
//! vehicle than the controller believes in. The numbers each test measures are printed
//! (`cargo test -- --nocapture`).

use nalgebra::Vector3;
use neuroquad_core::mixer;
use neuroquad_core::model::derivative;
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::se3_tuned::{ActuatorBelief, Se3Tuned, Se3TunedDesign};
use neuroquad_core::{Controller, Params, RefPoint, RefWindow, State, Thrusts};

const SUBSTEPS: usize = 10;

/// The truth: its own mass, rotor time constant and delay.
struct Plant {
    params: Params,
    tau: f64,
    delay: usize,
}

/// A circle of radius 1 m and period 10 s at 1 m altitude (0.63 m/s, 0.39 m/s^2), analytic.
fn circle(t: f64) -> RefPoint {
    let w = 2.0 * core::f64::consts::PI / 10.0;
    let (s, c) = (w * t).sin_cos();
    RefPoint {
        pos: Vector3::new(c, s, 1.0),
        vel: Vector3::new(-w * s, w * c, 0.0),
        acc: Vector3::new(-w * w * c, -w * w * s, 0.0),
        yaw: 0.0,
        yaw_rate: 0.0,
    }
}

/// Fly `seconds` of the circle from on the path at rest; position RMSE over the last half, and
/// the mean thrust step per rotor.
fn fly(plant: &Plant, mut ctrl: Se3Tuned, seconds: f64) -> (f64, f64) {
    let ts = QBALL_X4.ts;
    let n = (seconds / ts) as usize;
    let mut x = State::at_rest(circle(0.0).pos, 0.0);
    x.set_velocity_body(circle(0.0).vel);
    let hover = Thrusts::uniform(plant.params.hover_thrust_per_rotor());
    let mut queue = vec![hover; plant.delay];
    let mut delivered = hover;
    let (mut se, mut count, mut steps, mut last) = (0.0, 0usize, 0.0, None::<Thrusts>);
    for k in 0..n {
        let t = k as f64 * ts;
        let w = RefWindow {
            points: [circle(t), circle(t + ts), circle(t + 2.0 * ts)],
        };
        let cmd = ctrl.step(&x, &w, &delivered).unwrap().thrusts;
        if let Some(l) = last {
            steps += (0..4).map(|i| (cmd.0[i] - l.0[i]).abs()).sum::<f64>() / 4.0;
        }
        last = Some(cmd);
        queue.push(cmd);
        let arriving = queue.remove(0);
        let h = ts / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let at = |t0: &Thrusts, dt: f64| {
                Thrusts(core::array::from_fn(|i| {
                    if plant.tau > 0.0 {
                        arriving.0[i] + (t0.0[i] - arriving.0[i]) * (-dt / plant.tau).exp()
                    } else {
                        arriving.0[i]
                    }
                }))
            };
            let f = |s: &State, th: &Thrusts| {
                derivative(
                    &plant.params,
                    s,
                    &mixer::mix(&plant.params, th),
                    Vector3::zeros(),
                )
            };
            let (t0, tm, t1) = (delivered, at(&delivered, h / 2.0), at(&delivered, h));
            let k1 = f(&x, &t0);
            let k2 = f(&x.add_scaled(h / 2.0, &k1), &tm);
            let k3 = f(&x.add_scaled(h / 2.0, &k2), &tm);
            let k4 = f(&x.add_scaled(h, &k3), &t1);
            x = x.rk4_combine(h / 6.0, &k1, &k2, &k3, &k4);
            delivered = t1;
        }
        if !x.is_finite() || (x.position() - circle(t + ts).pos).norm() > 20.0 {
            return (f64::INFINITY, f64::INFINITY);
        }
        if k >= n / 2 {
            se += (x.position() - circle(t + ts).pos).norm_squared();
            count += 1;
        }
    }
    ((se / count as f64).sqrt(), steps / (n - 1) as f64)
}

/// A design with a position loop at `pos_wn` (integrator at a quarter of it) and an attitude
/// loop three times faster; these tests do not depend on the tuned defaults.
fn design(pos_wn: f64) -> Se3TunedDesign {
    let mut d = Se3TunedDesign::DEFAULT;
    d.poles.pos_wn = pos_wn;
    d.poles.pos_wi = pos_wn / 4.0;
    d.poles.att_wn = 3.0 * pos_wn;
    d.yaw_wn = 1.5 * pos_wn;
    d.lag_inversion = 0.5;
    d.delay_predictor = true;
    d
}

fn believing(tau: f64, delay: u32) -> Se3Tuned {
    Se3Tuned::new(
        QBALL_X4,
        design(5.0),
        ActuatorBelief {
            time_constant_s: tau,
            delay_steps: delay,
        },
    )
}

#[test]
fn told_about_the_lag_and_delay_it_tracks_better_than_blind() {
    let plant = Plant {
        params: QBALL_X4,
        tau: 0.05,
        delay: 1,
    };
    let (blind, blind_step) = fly(&plant, believing(0.0, 0), 30.0);
    let (aware, aware_step) = fly(&plant, believing(0.05, 1), 30.0);
    let (ideal, _) = fly(
        &Plant {
            params: QBALL_X4,
            tau: 0.0,
            delay: 0,
        },
        believing(0.0, 0),
        30.0,
    );
    println!(
        "circle RMSE: ideal actuators {ideal:.2e} m; tau 0.05 s + 1 period: blind {blind:.2e} m ({blind_step:.3} N/step), told {aware:.2e} m ({aware_step:.3} N/step)"
    );
    // Measured: blind is lost (the loops designed for ideal rotors are unstable behind the lag
    // and the delay), told flies to a fraction of a micrometre in this disturbance-free world.
    assert!(
        !blind.is_finite() || aware < 0.01 * blind,
        "aware {aware} vs blind {blind}"
    );
    assert!(aware < 1e-5 && ideal < 1e-5, "aware {aware}, ideal {ideal}");
}

#[test]
fn the_predictor_and_the_lag_inversion_each_help() {
    let plant = Plant {
        params: QBALL_X4,
        tau: 0.05,
        delay: 1,
    };
    let with = |predictor: bool, inversion: f64| {
        let d = Se3TunedDesign {
            delay_predictor: predictor,
            lag_inversion: inversion,
            ..design(6.0)
        };
        let c = Se3Tuned::new(
            QBALL_X4,
            d,
            ActuatorBelief {
                time_constant_s: 0.05,
                delay_steps: 1,
            },
        );
        fly(&plant, c, 30.0)
    };
    let (both, _) = with(true, 0.5);
    let (no_pred, _) = with(false, 0.5);
    let (no_inv, _) = with(true, 0.0);
    println!("tau 0.05 s + 1 period, pos_wn 6: both {both:.2e} m, no predictor {no_pred:.2e} m, no inversion {no_inv:.2e} m");
    // Measured: 9e-8 m, 3.9 m (nearly lost) and 7e-2 m (a limit cycle).
    assert!(both < 1e-6, "{both}");
    assert!(
        no_pred > 1e3 * both && no_inv > 1e3 * both,
        "{no_pred} {no_inv}"
    );
}

#[test]
fn the_integrator_removes_the_bias_of_an_unknown_payload() {
    let heavy = Params {
        mass: 1.4 * 1.25,
        ..QBALL_X4
    };
    let plant = Plant {
        params: heavy,
        tau: 0.0,
        delay: 0,
    };
    let (with_i, _) = fly(&plant, believing(0.0, 0), 30.0);
    let mut no_i = design(5.0);
    no_i.poles.pos_wi = 0.0;
    let (without, _) = fly(
        &plant,
        Se3Tuned::new(QBALL_X4, no_i, ActuatorBelief::IDEAL),
        30.0,
    );
    // Without it the 25 % payload sags by m g / 4 / kz.
    println!("payload +25 %: RMSE with integrator {with_i:.2e} m, without {without:.2e} m");
    assert!(with_i < 0.2 * without, "{with_i} vs {without}");
}
