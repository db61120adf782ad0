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
