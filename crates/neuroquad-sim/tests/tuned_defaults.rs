//! The tuned defaults are the tuning record's best: `indi`'s `IndiDesign::DEFAULT` against
//! `tunes/indi.record.json` (written by `neuroquad tune --spec tunes/indi.toml`).

use neuroquad_core::indi::IndiDesign;
use neuroquad_sim::scenario::builtin;
use neuroquad_sim::source::{load, ScenarioSource};

#[test]
fn indi_defaults_are_the_records_best() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tunes/indi.record.json"
    ))
    .unwrap();
    let record: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(record["spec"]["controller"], "indi");
    let best = record["best"]["values"].as_object().unwrap();
    assert_eq!(best.len(), 10);
    let settings: Vec<String> = best
        .iter()
        .map(|(k, v)| {
            assert!(k.starts_with("controller.indi."), "{k}");
            format!("{k}={}", v.as_f64().unwrap())
        })
        .collect();
    assert!(builtin("circle_wind_real").is_some());
    let sc = load(&ScenarioSource::from_arg("circle_wind_real"), &settings).unwrap();
    assert_eq!(
        sc.controller.indi.design(),
        IndiDesign::DEFAULT,
        "set IndiDesign::DEFAULT to the record's best: {settings:?}"
    );
}

/// The record's best values as `--set` settings, each key under `prefix`.
fn best(record: &str, controller: &str, prefix: &str, n: usize) -> Vec<(String, f64)> {
    let path = format!("{}/../../tunes/{record}", env!("CARGO_MANIFEST_DIR"));
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(record["spec"]["controller"], controller);
    let best = record["best"]["values"].as_object().unwrap();
    assert_eq!(best.len(), n);
    best.iter()
        .map(|(k, v)| {
            assert!(k.starts_with(prefix), "{k}");
            (k.clone(), v.as_f64().unwrap())
        })
        .collect()
}

#[test]
fn se3_tuned_defaults_are_the_records_best() {
    use neuroquad_core::se3_tuned::Se3TunedDesign;
    let best = best(
        "se3_tuned.record.json",
        "se3-tuned",
        "controller.se3_tuned.",
        10,
    );
    let settings: Vec<String> = best.iter().map(|(k, v)| format!("{k}={v}")).collect();
    let sc = load(&ScenarioSource::from_arg("circle_wind_real"), &settings).unwrap();
    assert_eq!(
        sc.controller.se3_tuned.design(),
        Se3TunedDesign::DEFAULT,
        "set Se3TunedDesign::DEFAULT to the record's best: {settings:?}"
    );
}

#[test]
fn the_vehicle_presets_gains_are_the_records_best_rounded() {
    use neuroquad_core::neural::{NeuralSmcConfig, OPTIONS};
    // `NeuralSmcConfig::vehicle` writes the record's best to three significant digits.
    let preset = NeuralSmcConfig::vehicle();
    for (key, v) in best(
        "neural_smc_vehicle.record.json",
        "neural-smc-vehicle",
        "controller.neural_smc.",
        16,
    ) {
        let key = key.trim_start_matches("controller.neural_smc.");
        let row = OPTIONS
            .iter()
            .find(|d| d.key == key)
            .unwrap_or_else(|| panic!("the record's {key} is no option"));
        for i in 0..row.len {
            let have = (row.get)(&preset, i);
            let digits = 10f64.powi(2 - v.abs().log10().floor() as i32);
            let want = (v * digits).round() / digits;
            assert!(
                (have - want).abs() <= 1e-12 * want.abs(),
                "{key}[{i}]: the preset has {have}, the record's best {v} is {want} to three digits"
            );
        }
    }
}

#[test]
fn every_tuning_spec_names_keys_the_scenario_accepts() {
    // A renamed key in a spec would make `neuroquad tune` fail at its first evaluation: each
    // spec's settings and its parameters at their start load on its first training scenario,
    // and the controller it tunes resolves.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tunes");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let spec = neuroquad_sim::tune::spec::TuneSpec::from_file(&path).unwrap();
        let mut settings = spec.set.clone();
        settings.extend(
            spec.parameters
                .iter()
                .map(|p| format!("{}={}", p.key, p.start)),
        );
        let train = path.parent().unwrap().join(&spec.train[0]);
        let sc = load(
            &ScenarioSource::from_arg(train.to_str().unwrap()),
            &settings,
        )
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let sim = neuroquad_sim::Simulation::new(sc).unwrap();
        sim.controller_spec(Some(&spec.controller))
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        n += 1;
    }
    assert_eq!(n, 4);
}
