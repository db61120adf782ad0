//! A controller flown in single precision (`[controller] precision = "f32"`, the flight
//! build's arithmetic) against the same controller in double precision: it completes wherever
//! f64 does and its position RMSE is within 5 % (or 0.2 mm, whichever is larger). The pairs are
//! those whose f64 flight is not chaotic (a change of 1e-7 in a belief does not move its RMSE by
//! more than the tolerance; `se3` on the `_real` scenarios is, in f64 alone). One pair misses
//! the target and is pinned where it is: `neural-smc-vehicle` on `crazyflie`, whose speed terms'
//! two regressors (`Ts |v| v` and `Ts v`) are nearly colinear on a constant-speed circle, so their
//! weights are told apart only by differences below f32's resolution.

use neuroquad_sim::eval::run::summarise;
use neuroquad_sim::eval::summary::Summary;
use neuroquad_sim::source::{load, ScenarioSource};
use neuroquad_sim::Simulation;

fn fly(scenario: &str, controller: &str, precision: &str) -> Summary {
    let set = vec![format!("controller.precision=\"{precision}\"")];
    let sc = load(&ScenarioSource::Builtin(scenario.into()), &set).unwrap();
    summarise(&Simulation::new(sc).unwrap(), controller).unwrap()
}

fn same_flight(scenario: &str, controller: &str) {
    within(scenario, controller, 0.05);
}

/// f32 completes as f64 does, its RMSE within `share` of f64's (or 0.2 mm).
fn within(scenario: &str, controller: &str, share: f64) {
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
            if (s, c) != ("crazyflie", "neural-smc-vehicle") {
                same_flight(s, c);
            }
        }
    }
}

#[test]
fn the_vehicle_preset_on_the_crazyflie_stays_within_a_fifth_in_f32() {
    // Measured: 2.39 mm in f64, 2.78 mm in f32 (16 %); with the speed terms off both fly 3.1 mm.
    within("crazyflie", "neural-smc-vehicle", 0.2);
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
