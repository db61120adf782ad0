//! `[controller]`: the controller's parameters from the scenario, validated like every other
//! table, reaching the controller that flies (whichever name flies), and settable by dotted
//! path as `--set` / `--vary` do.

use neuroquad_core::neural::{AngleLaw, NeuralSmcConfig};
use neuroquad_core::rhonn::Structure;
use neuroquad_sim::overrides::apply_setting;
use neuroquad_sim::runner::NullObserver;
use neuroquad_sim::{ControllerSpec, Scenario, Simulation};

const BASE: &str = r#"
name = "t"
duration_s = 12.0
settle_s = 2.0
[trajectory.path]
kind = "circle"
radius_m = 1.0
period_s = 20.0
altitude_m = 1.0
"#;

fn parse(extra: &str) -> Result<Scenario, neuroquad_sim::ConfigError> {
    Scenario::from_toml(&format!("{BASE}\n{extra}"))
}

fn sim(extra: &str) -> Simulation {
    Simulation::new(parse(extra).unwrap()).unwrap()
}

/// `(key, value)` of every parameter the controller `name` reports.
fn params(sim: &Simulation, name: &str) -> Vec<(String, f64)> {
    let c = sim.controller(Some(name)).unwrap();
    let mut out = Vec::new();
    c.visit_params(&mut |k, v| out.push((k.to_string(), v)));
    out
}

fn param(sim: &Simulation, name: &str, key: &str) -> f64 {
    params(sim, name)
        .into_iter()
        .find(|(k, _)| k == key)
        .unwrap_or_else(|| panic!("{name} reports no {key}"))
        .1
}

#[test]
fn every_bad_key_or_value_names_its_dotted_key() {
    let cases = [
        (
            "[controller.neural_smc]\nk1 = 1.0",
            "controller.neural_smc.k1",
        ),
        (
            "[controller.neural_smc]\nk1 = [0.8, 0.0, 0.8]",
            "controller.neural_smc.k1[1]",
        ),
        (
            "[controller.neural_smc]\nk2 = [0.9, 0.9]",
            "controller.neural_smc.k2",
        ),
        (
            "[controller.neural_smc]\nk3 = \"fast\"",
            "controller.neural_smc.k3",
        ),
        (
            "[controller.neural_smc]\nk4 = 0.5",
            "controller.neural_smc.k4",
        ),
        (
            "[controller.neural_smc]\nstructure = \"literall\"",
            "controller.neural_smc.structure",
        ),
        (
            "[controller.neural_smc]\ntilt_max_deg = 90.0",
            "controller.neural_smc.tilt_max_deg",
        ),
        (
            "[controller.neural_smc.tilt_shaping]\nshare = 0.0",
            "controller.neural_smc.tilt_shaping.share",
        ),
        (
            "[controller.neural_smc]\nwarmup_steps = -1",
            "controller.neural_smc.warmup_steps",
        ),
        (
            "[controller.neural_smc]\nwarmup_steps = 2.5",
            "controller.neural_smc.warmup_steps",
        ),
        (
            "[controller.neural_smc]\ndisturbance_tau_s = -0.1",
            "controller.neural_smc.disturbance_tau_s",
        ),
        (
            "[controller.neural_smc.rate_training]\np_max = 1e-7",
            "controller.neural_smc.rate_training.p_max",
        ),
        (
            "[controller.neural_smc.rate_training]\np0 = 1e5",
            "controller.neural_smc.rate_training.p0",
        ),
        (
            "[controller.neural_smc.velocity_training]\nr = 0.0",
            "controller.neural_smc.velocity_training.r",
        ),
        (
            "[controller.neural_smc.velocity_training]\nqq = 1.0",
            "controller.neural_smc.velocity_training.qq",
        ),
        (
            "[controller.neural_smc.lag_compensation]\nshare = 1.5",
            "controller.neural_smc.lag_compensation.share",
        ),
        (
            "[controller.neural_smc.reaching]\nrot = [0.5, 1.0, 0.5]",
            "controller.neural_smc.reaching.rot[1]",
        ),
        (
            "[controller.neural_smc.reaching]\nclimb = -0.1",
            "controller.neural_smc.reaching.climb",
        ),
        (
            "[controller.neural_smc.rate_observer]\ngain = 0.0",
            "controller.neural_smc.rate_observer.gain",
        ),
        (
            "[controller.neural_smc.actuator_id]\ntau_ratio = 1.0",
            "controller.neural_smc.actuator_id.tau_ratio",
        ),
        (
            "[controller.neural_smc.actuator_id]\nwindow_s = 0.0",
            "controller.neural_smc.actuator_id.window_s",
        ),
        (
            "[controller.neural_smc.lag_compensation]\nenabled = 1",
            "controller.neural_smc.lag_compensation.enabled",
        ),
        (
            "[controller.neural_smc.lap_learner]\nperiod_s = -3.6",
            "controller.neural_smc.lap_learner.period_s",
        ),
        (
            "[controller.neural_smc.lap_learner]\nharmonics = 5",
            "controller.neural_smc.lap_learner.harmonics",
        ),
        (
            "[controller.neural_smc.lap_learner]\nlaps = 0.0",
            "controller.neural_smc.lap_learner.laps",
        ),
        (
            "[controller.neural_smc.lap_learner]\nlag_s = inf",
            "controller.neural_smc.lap_learner.lag_s",
        ),
        (
            "[controller.neural_smc.speed_terms]\nenabled = true\nq = -1.0",
            "controller.neural_smc.speed_terms.q",
        ),
        (
            "[controller.neural_smc.se3]\nenabled = true",
            "controller.neural_smc.se3",
        ),
        (
            "[controller.se3_tuned]\nlag_inversion = 1.5",
            "controller.se3_tuned.lag_inversion",
        ),
        (
            "[controller.indi]\nfilter_hz = 30.0",
            "controller.indi.filter_hz",
        ),
        ("[controller.se3]\npos_wnn = 2.0", "controller.se3.pos_wnn"),
        (
            "[controller.se3]\nmin_lift_fraction = 1.5",
            "controller.se3.min_lift_fraction",
        ),
        (
            "[controller.se3]\nmax_tilt_deg = 0.0",
            "controller.se3.max_tilt_deg",
        ),
        // A gain outside a family table is not silently ignored.
        ("[controller]\nk1 = 0.8", "controller.k1"),
        // A dotted key inside [controller] is checked like its table.
        (
            "[controller]\nneural_smc.k1 = 2.0",
            "controller.neural_smc.k1",
        ),
        ("[controller]\nname = \"pidd\"", "controller.name"),
    ];
    for (extra, field) in cases {
        match parse(extra) {
            Ok(_) => panic!("accepted:\n{extra}"),
            Err(e) => assert_eq!(e.field, field, "{extra}\n-> {e}"),
        }
    }
}

#[test]
fn an_attitude_loop_the_sample_rate_cannot_hold_is_refused() {
    // 15 rad/s at Ts = 0.02 s gives a discrete pole radius of 0.71; 100 rad/s leaves the unit
    // circle (wn Ts = 2).
    assert!(parse("[controller.se3]\natt_wn_rad_s = 30.0").is_ok());
    let e = parse("[controller.se3]\natt_wn_rad_s = 100.0").unwrap_err();
    assert_eq!(e.field, "controller.se3.att_wn_rad_s");
    assert!(e.reason.contains("unstable"), "{e}");
}

#[test]
fn writing_every_default_out_changes_nothing() {
    let d = NeuralSmcConfig::default();
    let explicit = format!(
        r#"
        [controller.neural_smc]
        structure = "rate-carry"
        k1 = {k1:?}
        k2 = {k2:?}
        k3 = {k3:?}
        angle_law = "look-ahead"
        zoh_correction = true
        beta = {beta:?}
        tilt_max_deg = 45.0
        tilt_cone = true
        tau_max_nm = {tau:?}
        disturbance_tau_s = {dtau:?}
        learning = true
        warmup_steps = {warm}
        [controller.neural_smc.tilt_shaping]
        enabled = true
        share = {share:?}
        moving_target = false
        [controller.neural_smc.rate_training]
        eta = {eta:?}
        p0 = {p0:?}
        q = {q:?}
        r = {r:?}
        p_min = {pmin:?}
        p_max = {pmax:?}
        [controller.neural_smc.velocity_training]
        q = {vq:?}
        r = {vr:?}
        [controller.neural_smc.reaching]
        enabled = false
        [controller.neural_smc.lap_learner]
        enabled = false
        [controller.se3]
        pos_wn_rad_s = 2.0
        pos_zeta = 1.0
        pos_wi_rad_s = 0.5
        att_wn_rad_s = 15.0
        att_zeta = 0.9
        max_tilt_deg = 45.0
        integral_error_limit_m = 0.2
        integral_force_fraction = 0.5
        min_lift_fraction = 0.05
        "#,
        k1 = d.gains.k1,
        k2 = d.gains.k2,
        k3 = d.gains.k3,
        beta = d.beta,
        share = d.tilt_accel_share,
        tau = d.tau_max_nm,
        dtau = d.disturbance_tau_s,
        warm = d.warmup_steps,
        eta = d.ekf.eta,
        p0 = d.ekf.p0,
        q = d.ekf.q,
        r = d.ekf.r,
        pmin = d.ekf.p_min,
        pmax = d.ekf.p_max,
        vq = d.ekf_velocity.q,
        vr = d.ekf_velocity.r,
    );
    let (plain, spelled) = (sim(""), sim(&explicit));
    // `neural-smc-vehicle` is a preset with values of its own under the same keys: a key the
    // scenario writes wins over the preset (that is how an ablation turns an option off), so
    // the core defaults written out change it by design (see `the_vehicle_preset_..`).
    for name in neuroquad_sim::controllers::NAMES
        .iter()
        .filter(|n| **n != "neural-smc-vehicle")
    {
        assert_eq!(
            plain.controller_spec(Some(name)).unwrap(),
            spelled.controller_spec(Some(name)).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn the_family_table_reaches_every_controller_of_the_family_and_presets_fix_their_keys() {
    let s = sim(
        "[controller]\nname = \"se3\"\n[controller.neural_smc]\nk1 = 0.7\nstructure = \"literal\"\nangle_law = \"held-one-step\"\n[controller.neural_smc.velocity_training]\nq = 1e-3",
    );
    let spec = |name| match s.controller_spec(Some(name)).unwrap() {
        ControllerSpec::NeuralSmc { config, .. } => config,
        other => panic!("{other:?}"),
    };
    for name in ["neural-smc", "neural-smc-literal", "nominal-smc"] {
        let c = spec(name);
        assert_eq!(c.gains.k1, [0.7; 3], "{name}");
        assert_eq!(c.angle_law, AngleLaw::HeldOneStep, "{name}");
        assert_eq!(c.ekf_velocity.q, 1e-3, "{name}");
        assert_eq!(c.ekf_velocity.r, NeuralSmcConfig::default().ekf_velocity.r);
        assert_eq!(param(&s, name, "k1_theta"), 0.7, "{name}");
        assert_eq!(param(&s, name, "velocity_training_q"), 1e-3, "{name}");
    }
    assert_eq!(spec("neural-smc").structure, Structure::Literal);
    let nominal = spec("nominal-smc");
    assert_eq!(nominal.structure, Structure::RateCarry);
    assert!(!nominal.learning && nominal.initial_weights == [0.0; 9]);
    assert_eq!(param(&s, "nominal-smc", "learning"), 0.0);
    // The scenario names se3; its own table is empty, so it flies the default design.
    assert_eq!(s.controller_name(None), "se3");
    assert!((param(&s, "se3", "kx_x") - 8.4).abs() < 1e-12);
}

#[test]
fn se3_design_targets_set_its_gains() {
    // kx = m (wn² + 2 ζ wn wi), kv = m (2 ζ wn + wi), kR = J wn_att².
    let s = sim("[controller.se3]\npos_wn_rad_s = 3.0\natt_wn_rad_s = 20.0\nmax_tilt_deg = 30.0");
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(close(param(&s, "se3", "kx_y"), 1.4 * (9.0 + 3.0)));
    assert!(close(param(&s, "se3", "kv_z"), 1.4 * (6.0 + 0.5)));
    assert!(close(param(&s, "se3", "kr_3"), 0.04 * 400.0));
    assert!(close(param(&s, "se3", "max_tilt_rad"), 30f64.to_radians()));
    assert_eq!(param(&s, "se3", "pos_wn_rad_s"), 3.0);
    assert!(close(param(&s, "se3", "max_tilt_deg"), 30.0));
    // Every reported name appears once.
    let names: Vec<String> = params(&s, "se3").into_iter().map(|(k, _)| k).collect();
    let mut unique = names.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), names.len(), "{names:?}");
}

#[test]
fn dotted_settings_reach_the_flying_controller() {
    // What `--set controller.neural_smc.k1=...` and `--vary controller.neural_smc.k1=...` do.
    let fly = |setting: &str| {
        let mut v: toml::Value = toml::from_str(BASE).unwrap();
        apply_setting(&mut v, setting).unwrap();
        let sim = Simulation::new(Scenario::from_value(v).unwrap()).unwrap();
        let mut ctrl = sim.controller(None).unwrap();
        let k1 = param(&sim, "neural-smc", "k1_phi");
        (sim.run(ctrl.as_mut(), &mut NullObserver), k1)
    };
    let (slow, k_slow) = fly("controller.neural_smc.k1=0.9");
    let (fast, k_fast) = fly("controller.neural_smc.k1=0.7");
    assert_eq!((k_slow, k_fast), (0.9, 0.7));
    assert!(slow.completed && fast.completed);
    assert_ne!(slow.metrics.pos_rmse_m, fast.metrics.pos_rmse_m);
    // An out-of-range value is refused by the same validation as a file.
    let mut v: toml::Value = toml::from_str(BASE).unwrap();
    apply_setting(&mut v, "controller.neural_smc.k3=1.5").unwrap();
    assert_eq!(
        Scenario::from_value(v).unwrap_err().field,
        "controller.neural_smc.k3"
    );
}

#[test]
fn the_vehicle_preset_is_the_core_preset_and_a_written_key_wins_over_it() {
    let spec = |s: &Simulation| match s.controller_spec(Some("neural-smc-vehicle")).unwrap() {
        ControllerSpec::NeuralSmc { config, .. } => config,
        other => panic!("{other:?}"),
    };
    let plain = spec(&sim(""));
    let preset = NeuralSmcConfig::vehicle();
    assert_eq!(
        NeuralSmcConfig {
            initial_weights: preset.initial_weights,
            actuator: preset.actuator,
            ..plain
        },
        preset
    );
    // The believed actuators are [controller.model]'s.
    let s = sim("[actuators]\ntime_constant_s = 0.04\ndelay_steps = 2");
    assert_eq!(spec(&s).actuator.time_constant_s, 0.04);
    assert_eq!(spec(&s).actuator.delay_steps, 2);
    // One option off, the others as the preset has them.
    let off = spec(&sim(
        "[controller.neural_smc.lag_compensation]\nenabled = false",
    ));
    assert!(!off.lag_compensation && off.delay_compensation && off.train_on_delivered);
    assert_eq!(off.reaching_rot, preset.reaching_rot);
}

#[test]
fn a_lap_learner_must_learn_a_whole_number_of_the_paths_laps() {
    use neuroquad_sim::source::{load, ScenarioSource};
    let fast = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        load(&ScenarioSource::Builtin("circle_fast".into()), &sets)
    };
    // circle_fast: a 3.6 s lap, learned at 3.6 s.
    assert!(fast(&[]).is_ok());
    // The path's lap changed alone: refused, naming the learner's key.
    let err = fast(&["trajectory.path.period_s=3"])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("controller.neural_smc.lap_learner.period_s"),
        "{err}"
    );
    // Both changed, or a pattern of two laps: accepted; off is always accepted.
    assert!(fast(&[
        "trajectory.path.period_s=3",
        "controller.neural_smc.lap_learner.period_s=3"
    ])
    .is_ok());
    assert!(fast(&["controller.neural_smc.lap_learner.period_s=7.2"]).is_ok());
    // se3-tuned's learner likewise.
    let err = fast(&[
        "controller.se3_tuned.lap_learner.enabled=true",
        "controller.se3_tuned.lap_learner.period_s=5",
    ])
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("controller.se3_tuned.lap_learner.period_s"),
        "{err}"
    );
    // Its table's own ranges name the key under `lap_learner`.
    let err = fast(&["controller.se3_tuned.lap_learner.lag_s=-1"])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("controller.se3_tuned.lap_learner.lag_s"),
        "{err}"
    );
    // Enabled without a period: refused, naming the period.
    let s = load(
        &ScenarioSource::Builtin("rossler".into()),
        &["controller.se3_tuned.lap_learner.enabled=true".to_string()],
    )
    .unwrap();
    let err = Simulation::new(s)
        .and_then(|s| s.controller_spec(Some("se3-tuned")).map(|_| ()))
        .unwrap_err();
    assert_eq!(
        err.field, "controller.se3_tuned.lap_learner.period_s",
        "{err}"
    );
}

#[test]
fn an_option_without_the_option_it_needs_is_refused_naming_both() {
    // imu_disturbance and incremental_moments subtract the believed delivered thrust, which
    // train_on_delivered keeps: off in the scenario (the vehicle preset has it on), or off in
    // the preset (neural-smc).
    for option in ["imu_disturbance", "incremental_moments"] {
        let other = if option == "imu_disturbance" {
            "incremental_moments"
        } else {
            "imu_disturbance"
        };
        for (name, extra) in [
            (
                "neural-smc-vehicle",
                // The preset's other option off too, or it is refused first.
                format!(
                    "[controller.neural_smc]\n{option}.enabled = true\n{other}.enabled = false\n\
                     train_on_delivered.enabled = false"
                ),
            ),
            (
                "neural-smc",
                format!("[controller.neural_smc]\n{option}.enabled = true"),
            ),
        ] {
            let scenario = parse(&format!("[controller]\nname = \"se3\"\n{extra}")).unwrap();
            let err = Simulation::new(scenario)
                .unwrap()
                .controller_spec(Some(name))
                .unwrap_err();
            assert_eq!(
                err.field,
                format!("controller.neural_smc.{option}.enabled"),
                "{name}"
            );
            assert!(
                err.to_string()
                    .contains("controller.neural_smc.train_on_delivered.enabled = true"),
                "{name}: {err}"
            );
        }
        // With what it needs it is accepted.
        let s = sim(&format!("[controller.neural_smc]\n{option}.enabled = true"));
        assert!(s.controller_spec(Some("neural-smc-vehicle")).is_ok());
    }
    // actuator_id feeds the features that model the actuators: without any of them it is
    // refused, naming the three.
    let s =
        sim("[controller]\nname = \"se3\"\n[controller.neural_smc.actuator_id]\nenabled = true");
    let err = s.controller_spec(Some("neural-smc")).unwrap_err();
    assert_eq!(err.field, "controller.neural_smc.actuator_id.enabled");
    for needed in [
        "delay_compensation",
        "lag_compensation",
        "train_on_delivered",
    ] {
        assert!(err.reason.contains(needed), "{err}");
    }
    // A feature's key written for a controller that has the feature off would do nothing:
    // refused, naming both.
    let s =
        sim("[controller]\nname = \"se3\"\n[controller.neural_smc.lag_compensation]\nshare = 0.5");
    let err = s.controller_spec(Some("neural-smc")).unwrap_err();
    assert_eq!(err.field, "controller.neural_smc.lag_compensation.share");
    assert!(
        err.reason
            .contains("controller.neural_smc.lag_compensation.enabled"),
        "{err}"
    );
    assert!(s.controller_spec(Some("neural-smc-vehicle")).is_ok());
}

#[test]
fn old_keys_are_refused_naming_the_new_one() {
    for (extra, field, new) in [
        (
            "[controller.neural_smc]\nlag_inversion_share = 0.5",
            "controller.neural_smc.lag_inversion_share",
            "lag_compensation.share",
        ),
        (
            "[controller.neural_smc]\nlag_compensation = false",
            "controller.neural_smc.lag_compensation",
            "lag_compensation.enabled",
        ),
        (
            "[controller.neural_smc.ekf]\nq = 1.0",
            "controller.neural_smc.ekf",
            "rate_training",
        ),
        (
            "[controller.neural_smc.ekf_velocity]\nq = 1.0",
            "controller.neural_smc.ekf_velocity",
            "velocity_training",
        ),
        (
            "[controller.neural_smc.repeat]\nperiod_s = 3.6",
            "controller.neural_smc.repeat",
            "lap_learner",
        ),
        (
            "[controller.se3_tuned.repeat]\nperiod_s = 3.6",
            "controller.se3_tuned.repeat",
            "lap_learner",
        ),
        (
            "[controller.neural_smc]\nv1_rate_max = 0.2",
            "controller.neural_smc.v1_rate_max",
            "removed",
        ),
        (
            "[controller.neural_smc]\ntilt_accel_share = inf",
            "controller.neural_smc.tilt_accel_share",
            "tilt_shaping.enabled = false",
        ),
        (
            "[controller.neural_smc]\nactuator_id_tau_ratio = 1.5",
            "controller.neural_smc.actuator_id_tau_ratio",
            "actuator_id.tau_ratio",
        ),
    ] {
        let e = parse(extra).unwrap_err();
        assert_eq!(e.field, field, "{extra}");
        assert!(e.reason.contains(new), "{extra}: {e}");
    }
}
