//! The robustness frontier (`neuroquad_sim::eval::frontier`): the axis values reach the
//! scenario each point flies, a frontier is deterministic, and flying it again reads what is
//! there instead of flying it.

use neuroquad_sim::eval::frontier::{self, Axis, FrontierSpec};
use neuroquad_sim::Scenario;
use std::path::{Path, PathBuf};

fn spec() -> FrontierSpec {
    FrontierSpec {
        scenario: "circle_wind_real".into(),
        seeds: 2,
        seed: Some(5),
        controllers: vec!["se3".into(), "se3-tuned".into()],
        set: vec!["duration_s=2".into(), "settle_s=0.5".into()],
        axes: vec![
            Axis {
                name: "lag".into(),
                label: None,
                keys: vec!["actuators.time_constant_s".into()],
                values: vec![0.0, 0.08],
            },
            Axis {
                name: "model".into(),
                label: None,
                keys: vec![
                    "controller.model.mass_scale".into(),
                    "controller.model.inertia_scale".into(),
                ],
                values: vec![0.8, 1.25],
            },
        ],
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nq_frontier_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The scenario a point's sweep flew (its `definition.base_toml`).
fn flown_scenario(dir: &Path) -> Scenario {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    Scenario::from_toml(v["definition"]["base_toml"].as_str().unwrap()).unwrap()
}

#[test]
fn axis_values_reach_the_scenario_and_the_flight() {
    let s = spec();
    let out = tmp("reach");
    let f = frontier::fly(&s, &out, &|_, _| {}).unwrap();
    // 2 axes x 2 values x 2 controllers.
    assert_eq!(f.points.len(), 8);
    for (i, v) in [0.0, 0.08].into_iter().enumerate() {
        let sc = flown_scenario(&frontier::point_dir(&out, &s.axes[0], i));
        assert_eq!(sc.actuators.time_constant_s, v);
        // The other axis stays at the scenario's value.
        assert_eq!(sc.controller.model.mass_scale, Some(0.9));
    }
    for (i, v) in [0.8, 1.25].into_iter().enumerate() {
        let sc = flown_scenario(&frontier::point_dir(&out, &s.axes[1], i));
        // Both keys of the axis, together.
        assert_eq!(sc.controller.model.mass_scale, Some(v));
        assert_eq!(sc.controller.model.inertia_scale, Some(v));
        assert_eq!(sc.actuators.time_constant_s, 0.05);
    }
    // The lag reaches the flight: se3's error changes with it (the metric is scored).
    let p95 = |axis: &str, value: f64, c: &str| {
        f.points
            .iter()
            .find(|p| p.axis == axis && p.value == value && p.controller == c)
            .unwrap()
            .p95
            .unwrap()
    };
    assert_ne!(p95("lag", 0.0, "se3"), p95("lag", 0.08, "se3"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_frontier_is_deterministic_and_a_second_flight_reads_what_is_there() {
    let s = spec();
    let (a, b) = (tmp("a"), tmp("b"));
    frontier::fly(&s, &a, &|_, _| {}).unwrap();
    frontier::fly(&s, &b, &|_, _| {}).unwrap();
    for f in ["frontier.csv", "frontier.json"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    // Flying again reads every point: no point folder is rewritten (timing.json is the one
    // file that differs between two flights of a sweep).
    let timing = frontier::point_dir(&a, &s.axes[1], 1).join("timing.json");
    let before = std::fs::read(&timing).unwrap();
    let csv = std::fs::read(a.join("frontier.csv")).unwrap();
    frontier::fly(&s, &a, &|_, _| {}).unwrap();
    assert_eq!(std::fs::read(&timing).unwrap(), before);
    assert_eq!(std::fs::read(a.join("frontier.csv")).unwrap(), csv);
    // A changed spec flies the points it changes: one more seed changes every point.
    let more = FrontierSpec { seeds: 3, ..s };
    let f = frontier::fly(&more, &a, &|_, _| {}).unwrap();
    assert!(f.points.iter().all(|p| p.runs == 3));
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn a_bad_axis_is_input_naming_it() {
    let mut s = spec();
    s.axes[1].keys[0] = "controller.model.mass_scal".into();
    let e = s.plans().unwrap_err();
    assert!(e.is_input(), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("axes[1] (model)") && text.contains("mass_scal"),
        "{text}"
    );
    let mut s = spec();
    s.axes[0].name = "../up".into();
    assert!(s.plans().unwrap_err().to_string().contains("axes[0].name"));
}

#[test]
fn zero_seeds_is_input_naming_seeds() {
    // `seeds = 0` (or `--seeds 0`) was refused as each point's sweep's `runs`, a key the user
    // never wrote.
    let mut s = spec();
    s.seeds = 0;
    let e = s.plans().unwrap_err();
    assert!(e.is_input(), "{e}");
    let text = e.to_string();
    assert!(
        text.starts_with("seeds:") && !text.contains("runs"),
        "{text}"
    );
}

#[test]
fn the_committed_frontier_and_combined_sweep_specs_are_valid() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../sweeps/");
    let f = FrontierSpec::from_file(Path::new(&format!("{root}frontier_circle_wind_real.toml")))
        .unwrap();
    let plans = f.plans().unwrap();
    assert_eq!(plans.len(), 8 + 6 + 7 + 11);
    // Every controller by default.
    assert_eq!(f.controllers(), neuroquad_sim::controllers::NAMES);
    let s = neuroquad_sim::eval::sweep::SweepSpec::from_file(Path::new(&format!(
        "{root}circle_wind_real_combined.toml"
    )))
    .unwrap();
    let plan = neuroquad_sim::eval::sweep::Plan::new(&s).unwrap();
    assert_eq!(plan.definition().runs, 200);
    assert_eq!(plan.definition().vary.len(), 4);
}
