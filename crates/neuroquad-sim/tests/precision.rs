//! A controller flown in single precision (`[controller] precision = "f32"`, the flight
//! build's arithmetic) against the same controller in double precision: it completes wherever
//! f64 does and its position RMSE is within 5 % (or 0.2 mm, whichever is larger). The pairs are
//! those whose f64 flight is not chaotic (a change of 1e-7 in a belief does not move its RMSE by
//! more than the tolerance; `se3` on the `_real` scenarios is, in f64 alone), among them
//! `neural-smc-vehicle` on `crazyflie`, whose speed terms' two regressors (`Ts |v| v` and
//! `Ts v`) are nearly colinear on a constant-speed circle (the identifier's covariance is then
//! kept as it is where the eigenvalue clamp has nothing to clamp: `ekf::clamp_eigenvalues`).

use neuroquad_sim::eval::run::summarise;
use neuroquad_sim::eval::summary::Summary;
use neuroquad_sim::source::{load, ScenarioSource};
use neuroquad_sim::Simulation;

fn fly(scenario: &str, controller: &str, precision: &str) -> Summary {
    let set = vec![format!("controller.precision=\"{precision}\"")];
    let sc = load(&ScenarioSource::Builtin(scenario.into()), &set).unwrap();
    summarise(&Simulation::new(sc).unwrap(), controller).unwrap()
}

/// f32 completes as f64 does, its RMSE within 5 % of f64's (or 0.2 mm).
fn same_flight(scenario: &str, controller: &str) {
    let share = 0.05;
    let (d, s) = (
        fly(scenario, controller, "f64"),
        fly(scenario, controller, "f32"),
    );
    assert_eq!(
        d.completed, s.completed,
        "{scenario} {controller}: {:?} / {:?}",
        d.error, s.error
    );
    let tol = (share * d.pos_rmse_m).max(2e-4);
    println!(
        "{scenario:>16} {controller:>20}: f64 {:.3} mm, f32 {:.3} mm",
        d.pos_rmse_m * 1e3,
        s.pos_rmse_m * 1e3
    );
    assert!(
        (s.pos_rmse_m - d.pos_rmse_m).abs() <= tol,
        "{scenario} {controller}: f32 {} m against f64 {} m",
        s.pos_rmse_m,
        d.pos_rmse_m
    );
}

#[test]
fn every_controller_flies_circle_wind_in_f32_as_in_f64() {
    for c in neuroquad_sim::controllers::NAMES {
        same_flight("circle_wind", c);
    }
}

#[test]
fn the_real_vehicle_controllers_fly_the_real_scenarios_in_f32_as_in_f64() {
    for s in ["circle_wind_real", "circle_fast", "crazyflie"] {
        for c in ["se3-tuned", "indi", "neural-smc-vehicle"] {
            same_flight(s, c);
        }
    }
}

#[test]
fn the_f32_controller_is_not_the_f64_one() {
    // The key reaches the controller: the two precisions fly different bits.
    let (d, s) = (
        fly("circle_wind", "se3", "f64"),
        fly("circle_wind", "se3", "f32"),
    );
    assert_ne!(d.pos_rmse_m.to_bits(), s.pos_rmse_m.to_bits());
}

/// `rossler_real` flown two hours with the controller and the on-board filter `kind` in f32,
/// the present covariance checked positive definite (Cholesky) every second: the checks, the
/// smallest eigenvalue of P seen and the position RMSE after the first 10 s, m.
fn two_hours_in_f32(kind: &str) -> (usize, f64, f64) {
    let set = [
        "duration_s=7200".to_string(),
        "controller.precision=\"f32\"".to_string(),
        format!("estimator.kind=\"{kind}\""),
        "estimator.precision=\"f32\"".to_string(),
    ];
    let sc = load(&ScenarioSource::Builtin("rossler_real".into()), &set).unwrap();
    let sim = Simulation::new(sc).unwrap();
    let mut ctrl = sim.controller(None).unwrap();
    let mut ep = sim.episode();
    let (mut checks, mut min_eig, mut sq, mut n) = (0usize, f64::MAX, 0.0, 0usize);
    while ep.is_running() {
        let obs = ep.observation();
        let cmd = ctrl
            .step_measured(ep.measurements(), &obs.state, &obs.reference, &obs.applied)
            .expect("the controller flies");
        let tr = ep
            .step_command(&cmd, ctrl.predicted_next())
            .expect("the episode steps");
        if ep.k().is_multiple_of(50) {
            let (_, p) = ep.estimator().expect("a filter flies").present();
            assert!(
                p.cholesky().is_some(),
                "P is not positive definite at t = {}",
                tr.t
            );
            min_eig = min_eig.min(p.symmetric_eigenvalues().min());
            checks += 1;
        }
        if tr.t > 10.0 {
            sq += (tr.state.body.position() - tr.reference.pos).norm_squared();
            n += 1;
        }
    }
    let rmse = (sq / n as f64).sqrt();
    println!(
        "rossler_real, 2 h, controller and {kind} in f32: {checks} checks, smallest eigenvalue of P {min_eig:.3e}, position RMSE {:.2} mm",
        rmse * 1e3
    );
    (checks, min_eig, rmse)
}

#[test]
fn the_f32_estimator_keeps_its_covariance_positive_definite_over_two_hours_of_rossler_real() {
    // The flight build's arithmetic for the whole flight software: the controller and the
    // on-board filter in f32 (the replaying `ekf`, the filter the C ABI flies), two hours.
    let (checks, min_eig, rmse) = two_hours_in_f32("ekf");
    assert_eq!(checks, 7200);
    assert!(min_eig > 0.0);
    // f64 flies it at 2.0 mm (`neuroquad run rossler_real --set duration_s=7200`).
    assert!(rmse < 2.5e-3, "{rmse} m");
}

#[test]
fn the_f32_horizon_filter_flies_two_hours_of_rossler_real() {
    // The horizon filter's instants are `real::Time`: kept in f32 (its float), the IMU
    // interval stops resolving after a few minutes and the vehicle is lost at about 310 s.
    let (checks, min_eig, rmse) = two_hours_in_f32("ekf-horizon");
    assert_eq!(checks, 7200);
    assert!(min_eig > 0.0);
    // f64 flies it at 2.0 mm (`neuroquad run rossler_real --set duration_s=7200`).
    assert!(rmse < 2.5e-3, "{rmse} m");
}

#[test]
fn f32_without_a_filter_is_refused_naming_the_key() {
    let set = ["estimator.precision=\"f32\"".to_string()];
    // circle_wind flies the truth: no filter to run in f32.
    let sc = load(&ScenarioSource::Builtin("circle_wind".into()), &set);
    let err = match sc {
        Err(e) => e.to_string(),
        Ok(sc) => match Simulation::new(sc) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted"),
        },
    };
    assert!(err.contains("estimator.precision"), "{err}");
}
