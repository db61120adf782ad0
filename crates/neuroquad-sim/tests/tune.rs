//! The tuning procedure (`neuroquad_sim::tune`): deterministic for a seed, and it never reads a
//! scenario results are reported on.

use neuroquad_sim::eval::EvalError;
use neuroquad_sim::scenario::BUILTINS;
use neuroquad_sim::tune::{
    tune, FileLoader, Loader, Objective, Parameter, Scale, TuneSpec, REPORT_SCENARIOS,
};
use std::sync::Mutex;

const TRAIN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/train");

/// The committed spec's training files, short runs, two keys, a tiny budget.
fn tiny(seed: u64) -> TuneSpec {
    let committed = TuneSpec::from_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tunes/se3_tuned.toml"
    )))
    .unwrap();
    TuneSpec {
        seed,
        budget: 2,
        draws: 1,
        // The committed real-vehicle settings, and long enough for every training file's
        // events and gusts (later ones are refused).
        set: committed
            .set
            .iter()
            .cloned()
            .chain(["duration_s=31".into(), "settle_s=4".into()])
            .collect(),
        parameters: vec![
            Parameter {
                key: "controller.se3_tuned.pos_wn_rad_s".into(),
                start: 5.0,
                lo: 1.0,
                hi: 16.0,
                scale: Scale::Log,
            },
            Parameter {
                key: "controller.se3_tuned.att_zeta".into(),
                start: 0.9,
                lo: 0.4,
                hi: 1.5,
                scale: Scale::Linear,
            },
        ],
        objective: Objective::default(),
        ..committed
    }
}

/// A loader that remembers what it read (path and the scenario's name).
#[derive(Default)]
struct Watching(Mutex<Vec<(String, String)>>);

impl Loader for Watching {
    fn load(&self, path: &str, settings: &[String]) -> Result<toml::Value, EvalError> {
        let v = FileLoader.load(path, settings)?;
        let name = v
            .get("name")
            .and_then(|n| n.as_str())
            .unwrap_or("")
            .to_string();
        self.0.lock().unwrap().push((path.to_string(), name));
        Ok(v)
    }
}

#[test]
fn the_procedure_is_deterministic_for_a_seed() {
    let quiet = |_: &neuroquad_sim::tune::Evaluation| {};
    let a = tune(&tiny(7), &FileLoader, &quiet).unwrap();
    let b = tune(&tiny(7), &FileLoader, &quiet).unwrap();
    let objectives = |r: &neuroquad_sim::tune::TuneRecord| {
        r.history.iter().map(|e| e.objective).collect::<Vec<_>>()
    };
    assert!(a.evaluations >= 3, "{}", a.evaluations);
    // The keys `tune --out` checks an existing file against before the search are the record's.
    let keys: Vec<String> = match serde_json::to_value(&a).unwrap() {
        serde_json::Value::Object(m) => m.keys().cloned().collect(),
        other => panic!("a record is an object: {other}"),
    };
    assert_eq!(keys, neuroquad_sim::tune::TuneRecord::KEYS);
    assert_eq!(objectives(&a), objectives(&b));
    assert_eq!(a.best.values.0, b.best.values.0);
    // The same bytes in the record (the history holds every value the search tried).
    let json = |r| neuroquad_sim::eval::files::json_text(r);
    assert_eq!(json(&a), json(&b));
    // The start in the record is the history's first evaluation.
    assert_eq!(a.start.objective, a.history[0].objective);
    assert!(a.best.objective <= a.start.objective);
    // Another seed draws another training set (run seeds and the varied keys).
    let c = tune(&tiny(8), &FileLoader, &quiet).unwrap();
    assert_ne!(a.training[0].seed, c.training[0].seed);
    assert_ne!(a.training[0].values, c.training[0].values);
    assert_ne!(objectives(&a)[0], objectives(&c)[0]);
}

#[test]
fn the_tuner_never_reads_a_scenario_it_is_reported_on() {
    let watching = Watching::default();
    tune(&tiny(1), &watching, &|_| {}).unwrap();
    let read = watching.0.into_inner().unwrap();
    assert_eq!(
        read.len(),
        tiny(1).train.len(),
        "each file read once: {read:?}"
    );
    for (path, name) in &read {
        assert!(path.contains("scenarios/train/"), "{path}");
        assert!(!REPORT_SCENARIOS.contains(&name.as_str()), "{name}");
        assert!(BUILTINS.iter().all(|b| b.name != name), "{name}");
    }
    // A report scenario in the training set is refused by name, before anything flies.
    let mut spec = tiny(1);
    spec.train = vec![concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/circle_wind.toml"
    )
    .into()];
    let err = tune(&spec, &FileLoader, &|_| {}).unwrap_err();
    assert!(
        err.is_input() && err.to_string().contains("reported on"),
        "{err}"
    );
    // A built-in name is not a file: the file loader refuses it.
    spec.train = vec!["rossler".into()];
    let err = tune(&spec, &FileLoader, &|_| {}).unwrap_err();
    assert!(err.to_string().contains("not a file"), "{err}");
}

#[test]
fn a_misspelt_key_is_bad_input_not_a_bad_candidate() {
    let mut spec = tiny(1);
    spec.parameters[0].key = "controller.se3_tuned.pos_wn".into();
    let err = tune(&spec, &FileLoader, &|_| {}).unwrap_err();
    assert!(
        err.is_input() && err.to_string().contains("pos_wn"),
        "{err}"
    );
    assert!(std::path::Path::new(TRAIN).is_dir());
}

#[test]
fn the_geometric_objective_is_the_geometric_mean_of_the_runs_costs() {
    let quiet = |_: &neuroquad_sim::tune::Evaluation| {};
    let mut spec = tiny(3);
    spec.budget = 1;
    spec.draws = 2;
    spec.objective.geometric = true;
    let r = tune(&spec, &FileLoader, &quiet).unwrap();
    let runs = &r.start.runs;
    let logs: f64 = runs.iter().map(|s| s.cost.ln()).sum();
    let geometric = (logs / runs.len() as f64).exp();
    let arithmetic = runs.iter().map(|s| s.cost).sum::<f64>() / runs.len() as f64;
    assert!((r.start.objective - geometric).abs() < 1e-12 * geometric);
    // The runs differ by more than rounding, so the two means do too.
    assert!(
        r.start.objective < arithmetic,
        "{geometric} vs {arithmetic}"
    );
}

#[test]
fn a_group_flies_under_its_own_settings_and_leaves_the_spec_runs_as_they_were() {
    use neuroquad_sim::tune::{spec_training_set, TrainGroup};
    let plain = tiny(4);
    let mut grouped = plain.clone();
    grouped.groups = vec![TrainGroup {
        train: vec![format!("{TRAIN}/train_ideal_catch_up.toml")],
        draws: 2,
        set: vec!["duration_s=12.5".into()],
        vary: vec!["controller.model.mass_scale=0.9..1.1".into()],
        cost_floor_m: 0.0,
    }];
    let a = spec_training_set(&plain, &FileLoader).unwrap();
    let b = spec_training_set(&grouped, &FileLoader).unwrap();
    assert_eq!(b.len(), a.len() + 2);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((&x.name, x.seed, &x.values), (&y.name, y.seed, &y.values));
    }
    let seeds: Vec<u64> = b.iter().map(|r| r.seed).collect();
    for (i, s) in seeds.iter().enumerate() {
        assert!(!seeds[..i].contains(s), "run {i} repeats a seed: {seeds:?}");
    }
    let extra = &b[a.len()..];
    for (draw, run) in extra.iter().enumerate() {
        assert_eq!(
            (run.name.as_str(), run.draw),
            ("train_ideal_catch_up", draw)
        );
        // The group's settings and draws, not the spec's (its `set` states the EKF).
        assert!(plain.set.iter().any(|s| s == "estimator.kind=ekf"));
        assert_eq!(run.base["estimator"]["kind"].as_str(), Some("noisy"));
        assert_eq!(run.base["duration_s"].as_float(), Some(12.5));
        assert_eq!(run.values.len(), 1);
        assert_eq!(run.values[0].0, "controller.model.mass_scale");
    }
    assert_ne!(extra[0].values, extra[1].values);
    // A group is checked as the spec's own list is.
    grouped.groups[0].draws = 0;
    let err = grouped.check().unwrap_err();
    assert!(err.to_string().contains("groups[0].draws"), "{err}");
}

#[test]
fn a_groups_floor_holds_its_runs_costs_and_no_other() {
    use neuroquad_sim::tune::{score, spec_training_set, TrainGroup};
    let mut spec = tiny(5);
    spec.train.truncate(1);
    // A floor far above what the ideal catch-up costs (tens of millimetres), so it binds.
    let floor = 3.0;
    spec.groups = vec![TrainGroup {
        train: vec![format!("{TRAIN}/train_ideal_catch_up.toml")],
        draws: 1,
        set: vec!["duration_s=12.5".into()],
        vary: vec![],
        cost_floor_m: floor,
    }];
    let runs = spec_training_set(&spec, &FileLoader).unwrap();
    let floors: Vec<f64> = runs.iter().map(|r| r.cost_floor_m).collect();
    assert_eq!(floors, [0.0, floor]);
    let start: Vec<f64> = spec.parameters.iter().map(|p| p.start).collect();
    let (objective, scores) = score(&spec, &runs, &start);
    assert!(scores[0].completed && scores[1].completed, "{scores:?}");
    assert!(scores[0].cost < 0.5, "{}", scores[0].cost);
    assert!(scores[1].pos_rmse_m < 0.5, "{}", scores[1].pos_rmse_m);
    assert_eq!(scores[1].cost, floor);
    assert!((objective - (scores[0].cost + floor) / 2.0).abs() < 1e-12);
    // A negative floor is bad input naming the key.
    spec.groups[0].cost_floor_m = -1.0;
    let err = spec.check().unwrap_err();
    assert!(err.to_string().contains("groups[0].cost_floor_m"), "{err}");
}
