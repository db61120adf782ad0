//! Scenario files: the built-ins parse, and every validation error names its field.

use neuroquad_sim::scenario::{builtin, Scenario, BUILTINS};

const MINIMAL: &str = r#"
name = "t"
duration_s = 20.0
[trajectory.path]
kind = "hover"
position_m = [0.0, 0.0, 1.0]
"#;

fn with(extra: &str) -> String {
    format!("{MINIMAL}\n{extra}")
}

/// Parse `text` and return the error's field, failing the test if it parses.
fn field_of(text: &str) -> String {
    match Scenario::from_toml(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.field,
    }
}

#[test]
fn builtins_parse_validate_and_match_the_paper() {
    for b in BUILTINS.iter() {
        let s = builtin(b.name).unwrap().unwrap();
        assert_eq!(s.name, b.name);
    }
    let r = builtin("rossler").unwrap().unwrap();
    assert_eq!(r.duration_s, 1600.0);
    assert_eq!(r.events.len(), 2);
    assert_eq!((r.events[0].t_s, r.events[0].mass_scale), (400.0, 1.25));
    assert_eq!((r.events[1].t_s, r.events[1].mass_scale), (1200.0, 1.0));
    assert!(!r.plant.flapping && r.plant.drag && r.wind.is_calm());
    let c = builtin("circle_wind").unwrap().unwrap();
    assert!(c.plant.flapping && c.plant.flap_angle_deg == 5.0 && c.plant.drag);
    assert_eq!(c.wind.mean_speed_m_s, 2.0);
    assert!(c.wind.turbulence.is_some());
    assert_eq!(c.duration_s, 120.0);
}

#[test]
fn the_shipped_files_are_the_builtins() {
    for b in BUILTINS.iter() {
        let path = format!(
            "{}/../../scenarios/{}.toml",
            env!("CARGO_MANIFEST_DIR"),
            b.name
        );
        assert_eq!(std::fs::read_to_string(path).unwrap(), b.toml);
    }
}

#[test]
fn a_typo_in_a_key_names_the_key_and_its_table() {
    assert_eq!(
        field_of(&with("[airframe]\nmas_kg = 1.4")),
        "airframe.mas_kg"
    );
    // The old name of the table is refused naming the new one.
    let old = Scenario::from_toml(&format!(
        "{}\n[vehicle]\nmass_kg = 1.4",
        "name = \"t\"\nduration_s = 1.0\n[trajectory.path]\nkind = \"hover\""
    ))
    .unwrap_err();
    assert_eq!(old.field, "vehicle");
    assert!(old.reason.contains("[airframe]"), "{old}");
    // Appended after the file's last table, the key belongs to that table (TOML).
    assert_eq!(
        field_of(&with("durration = 3")),
        "trajectory.path.durration"
    );
    assert_eq!(
        field_of(&format!("durration = 3\n{}", with(""))),
        "durration"
    );
    assert_eq!(field_of(&with("[plant]\ncdd = 0.1")), "plant.cdd");
    assert_eq!(
        field_of(&with(
            "[[events]]\nt_s = 1.0\nmass_scale = 1.1\n[[events]]\nt_s = 2.0\nmas_scale = 1.0"
        )),
        "events[1].mas_scale"
    );
}

#[test]
fn a_missing_required_key_is_named() {
    let text = "name = \"t\"\n[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]\n";
    assert_eq!(field_of(text), "duration_s");
}

#[test]
fn a_wrong_type_is_named() {
    assert_eq!(field_of(&with("[plant]\ncd = \"high\"")), "plant.cd");
}

#[test]
fn vehicle_values_are_checked() {
    assert_eq!(
        field_of(&with("[airframe]\nmass_kg = -1.4")),
        "airframe.mass_kg"
    );
    assert_eq!(field_of(&with("[airframe]\nts_s = 0.0")), "airframe.ts_s");
    assert_eq!(
        field_of(&with("[airframe]\ninertia_kg_m2 = [0.03, -0.03, 0.04]")),
        "airframe.inertia_kg_m2[1]"
    );
    assert_eq!(
        field_of(&with("[airframe]\nthrust_max_n = 3.0")),
        "airframe.thrust_max_n"
    );
    assert_eq!(
        field_of(&with("[airframe]\ngravity_m_s2 = nan")),
        "airframe.gravity_m_s2"
    );
    let e = Scenario::from_toml(&with("[airframe]\nthrust_max_n = 3.0")).unwrap_err();
    assert!(e.reason.contains("hover"), "{e}");
}

#[test]
fn run_level_values_are_checked() {
    let base = |d: &str, s: &str| {
        format!("name = \"t\"\nduration_s = {d}\nsettle_s = {s}\n[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]\n")
    };
    assert_eq!(field_of(&base("-1.0", "0.0")), "duration_s");
    assert_eq!(field_of(&base("inf", "0.0")), "duration_s");
    assert_eq!(field_of(&base("10.0", "-1.0")), "settle_s");
    assert_eq!(field_of(&base("10.0", "10.0")), "settle_s");
    assert_eq!(field_of(&base("0.001", "0.0")), "duration_s");
    assert_eq!(
        field_of(&MINIMAL.replace("name = \"t\"", "name = \"a/b\"")),
        "name"
    );
    assert_eq!(
        field_of(&MINIMAL.replace("name = \"t\"", "name = \"\"")),
        "name"
    );
}

#[test]
fn plant_values_are_checked() {
    assert_eq!(field_of(&with("[plant]\nsubsteps = 0")), "plant.substeps");
    assert_eq!(field_of(&with("[plant]\ncd = -0.1")), "plant.cd");
    assert_eq!(
        field_of(&with("[plant]\nflap_angle_deg = 95.0")),
        "plant.flap_angle_deg"
    );
    assert_eq!(
        field_of(&with("[plant]\nflap_saturation_m_s = 0.0")),
        "plant.flap_saturation_m_s"
    );
    assert_eq!(
        field_of(&with("[plant]\ninertia_scale = -2.0")),
        "plant.inertia_scale"
    );
}

#[test]
fn mass_events_are_checked() {
    let ev = |t: f64, m: f64| format!("[[events]]\nt_s = {t:?}\nmass_scale = {m:?}\n");
    assert_eq!(field_of(&with(&ev(-1.0, 1.2))), "events[0].t_s");
    assert_eq!(field_of(&with(&ev(1.0, -1.2))), "events[0].mass_scale");
    assert_eq!(
        field_of(&with(&format!("{}{}", ev(5.0, 1.2), ev(2.0, 1.0)))),
        "events[1].t_s"
    );
    // A payload the rotors cannot lift: 4.5 x 1.4 kg needs 15.75 N per rotor.
    let e = Scenario::from_toml(&with(&ev(1.0, 4.5))).unwrap_err();
    assert_eq!(e.field, "events[0].mass_scale");
    assert!(e.reason.contains("hover"));
    assert_eq!(
        field_of(&with(
            "[[events]]\nt_s = 1.0\nmass_scale = 1.1\ninertia_scale = 0.0"
        )),
        "events[0].inertia_scale"
    );
}

#[test]
fn sensors_initial_and_controller_are_checked() {
    assert_eq!(
        field_of(&with("[sensors]\nposition_std_m = -0.1")),
        "sensors.position_std_m"
    );
    assert_eq!(
        field_of(&with("[sensors]\nrate_std_rad_s = nan")),
        "sensors.rate_std_rad_s"
    );
    assert_eq!(
        field_of(&with("[initial]\noffset_m = [0.0, inf, 0.0]")),
        "initial.offset_m[1]"
    );
    assert_eq!(
        field_of(&with("[controller]\nname = \"pidd\"")),
        "controller.name"
    );
}

#[test]
fn absurd_sizes_and_escaping_names_are_refused() {
    let base = |d: &str| {
        format!("name = \"t\"\nduration_s = {d}\n[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]\n")
    };
    assert_eq!(field_of(&base("1e15")), "duration_s");
    assert_eq!(
        field_of(&with("[plant]\nsubsteps = 100000")),
        "plant.substeps"
    );
    assert_eq!(
        field_of(&MINIMAL.replace("name = \"t\"", "name = \"..\"")),
        "name"
    );
    assert_eq!(
        field_of(&MINIMAL.replace("name = \"t\"", "name = \".hidden\"")),
        "name"
    );
}

#[test]
fn an_edited_value_names_the_key_like_a_file_does() {
    let mut v: toml::Value = toml::from_str(MINIMAL).unwrap();
    v.as_table_mut()
        .unwrap()
        .insert("plant".into(), toml::from_str("cdd = 1.0").unwrap());
    let e = Scenario::from_value(v).unwrap_err();
    assert_eq!(e.field, "plant.cdd");
}

#[test]
fn a_number_no_float_holds_names_its_full_dotted_key_and_line() {
    let refused = |text: &str| {
        let e = Scenario::from_toml(text).unwrap_err();
        assert!(
            e.reason.contains("`1e400`") && e.reason.contains("out of range"),
            "{e}"
        );
        let line = 1 + text[..text.find("1e400").unwrap()].matches('\n').count();
        assert!(e.reason.contains(&format!("(line {line})")), "{e}");
        e.field
    };
    // In an inline table, within an inline table, in a table, in an inline array of tables
    // and in the second of an array of tables: the key the user wrote, in full.
    assert_eq!(
        refused(&format!(
            "actuators = {{ time_constant_s = 1e400 }}\n{MINIMAL}"
        )),
        "actuators.time_constant_s"
    );
    assert_eq!(
        refused(&format!(
            "actuators = {{ delay_steps = 1, faults = [{{ rotor = 0, t_s = 1e400 }}] }}\n{MINIMAL}"
        )),
        "actuators.faults[0].t_s"
    );
    assert_eq!(
        refused(&with(
            "[actuators]\ntime_constant_s = 0.05 # a = { b = 1e0 }\nrate_limit_n_s = 1e400"
        )),
        "actuators.rate_limit_n_s"
    );
    assert_eq!(
        refused(&with(
            "[[events]]\nt_s = 1.0\nmass_scale = 1.1\n[[events]]\nt_s = 2.0\nmass_scale = 1e400"
        )),
        "events[1].mass_scale"
    );
    assert_eq!(
        refused(&with(
            "[trajectory]\nlook = { path = [\n  1.0,\n  1e400,\n] }"
        )),
        "trajectory.look.path[1]"
    );
}
