//! The benchmark suite (`scenarios/suite/`): its files are the named suite, it spans the regimes
//! it claims, it is disjoint from the training set, and the tuner refuses every one of it.

use neuroquad_sim::eval::suite::{load_suite, SUITE_SCENARIOS};
use neuroquad_sim::tune::training::{is_report_scenario, training_set, FileLoader};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

#[test]
fn the_suite_folder_is_the_named_suite_and_every_scenario_is_realistic() {
    let suite = load_suite(&root().join("scenarios/suite"), &[]).unwrap();
    let names: Vec<&str> = suite.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, SUITE_SCENARIOS, "file order is name order");
    assert!(suite.len() >= 8);
    let mut delay2 = false;
    let mut imu_attitude = false;
    let mut fault = false;
    let mut slew = false;
    let mut max_speed = 0.0f64;
    for s in &suite {
        assert_eq!(s.plant.substeps, 10, "{}", s.name);
        assert!(s.actuators.time_constant_s > 0.0, "{}", s.name);
        assert!(s.actuators.delay_steps >= 1, "{}", s.name);
        assert!(
            s.sensors.imu.is_some() && s.sensors.position.is_some(),
            "{}",
            s.name
        );
        delay2 |= s.actuators.delay_steps == 2;
        fault |= !s.actuators.faults.is_empty();
        slew |= s.actuators.rate_limit_n_s.is_some();
        imu_attitude |=
            s.sensors.attitude.source == neuroquad_sim::sensors::position::AttitudeSource::Imu;
        let sim = neuroquad_sim::Simulation::new(s.clone()).unwrap();
        let mut cursor = sim.reference().cursor();
        for _ in 0..sim.steps() {
            max_speed = max_speed.max(cursor.window().points[0].vel.norm());
            cursor.advance(sim.reference());
        }
    }
    assert!(delay2 && fault && slew && imu_attitude);
    assert!((2.9..=3.1).contains(&max_speed), "{max_speed}");
}

#[test]
fn the_tuner_refuses_every_suite_scenario_and_the_training_set_is_disjoint() {
    for name in SUITE_SCENARIOS {
        assert!(is_report_scenario(name), "{name}");
    }
    for entry in std::fs::read_dir(root().join("scenarios/suite")).unwrap() {
        let path = entry.unwrap().path().to_string_lossy().into_owned();
        let err =
            training_set(std::slice::from_ref(&path), 1, 1, &[], &[], &FileLoader).unwrap_err();
        assert!(err.to_string().contains("reported on"), "{path}: {err}");
    }
    for entry in std::fs::read_dir(root().join("scenarios/train")).unwrap() {
        let path = entry.unwrap().path().to_string_lossy().into_owned();
        let run = training_set(std::slice::from_ref(&path), 1, 1, &[], &[], &FileLoader).unwrap();
        assert!(!SUITE_SCENARIOS.contains(&run[0].name.as_str()), "{path}");
    }
}
