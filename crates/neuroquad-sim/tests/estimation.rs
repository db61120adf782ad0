//! The estimator stage and the controllers' model: the `ekf` estimator's covariance against its
//! actual error over long closed-loop flights (NEES), `est_rmse` for each kind, the
//! `[estimator]` rules, `[controller.model]`, and determinism of the real-vehicle scenarios.

use nalgebra::{Matrix3, UnitQuaternion};
use neuroquad_core::estimator::{IP, ITH, IV};
use neuroquad_sim::eval::record::Recorder;
use neuroquad_sim::eval::run::summarise;
use neuroquad_sim::scenario::builtin;
use neuroquad_sim::{EstimatorKind, Scenario, Simulation};

/// Chi-square quantile (Wilson-Hilferty; relative error under 1e-3 for k > 100).
fn chi2_quantile(k: f64, z: f64) -> f64 {
    let c = 2.0 / (9.0 * k);
    k * (1.0 - c + z * c.sqrt()).powi(3)
}

#[test]
fn the_ekf_covariance_matches_its_actual_error_over_long_closed_loop_flights() {
    nees_over_long_closed_loop_flights("ekf");
}

#[test]
fn the_horizon_ekf_present_covariance_matches_its_actual_error_over_long_closed_loop_flights() {
    nees_over_long_closed_loop_flights("ekf-horizon");
}

fn nees_over_long_closed_loop_flights(kind: &str) {
    // circle_wind_real (turbulence, flapping, motor lag, delay, model error) flown by se3 for
    // 300 s with three seeds. Each group's NEES is sampled where its normalised errors have
    // decorrelated (as in the core estimator's own test: position and velocity every 1 s,
    // attitude every 10 s), after a 20 s start. The present estimate against the present
    // truth (the horizon filter's covariance propagated to the present).
    let sc = neuroquad_sim::source::load(
        &neuroquad_sim::source::ScenarioSource::Builtin("circle_wind_real".into()),
        &[
            "duration_s=300".to_string(),
            format!("estimator.kind={kind}"),
        ],
    )
    .unwrap();
    let sim = Simulation::new(sc).unwrap();
    let spacing = [1.0, 1.0, 10.0];
    let (mut sum, mut n) = ([0.0_f64; 3], [0usize; 3]);
    for seed in [1u64, 2, 3] {
        let mut ep = sim.episode_seeded(seed);
        let mut ctrl = sim.controller_seeded(Some("se3"), seed).unwrap();
        while ep.is_running() {
            let obs = ep.observation();
            if obs.t >= 20.0 - 1e-9 {
                let (x, cov) = ep.estimator().unwrap().present();
                let truth = ep.state().body;
                let q = UnitQuaternion::from_euler_angles(truth.phi, truth.theta, truth.psi);
                let errors = [
                    (IP, truth.position() - x.p),
                    (IV, q * truth.velocity_body() - x.v),
                    (ITH, (x.q.inverse() * q).scaled_axis()),
                ];
                for (i, (off, e)) in errors.iter().enumerate() {
                    if ((obs.t / spacing[i]).round() * spacing[i] - obs.t).abs() < 1e-9 {
                        let p: Matrix3<f64> = cov.fixed_view::<3, 3>(*off, *off).into_owned();
                        sum[i] += e.dot(&p.cholesky().unwrap().solve(e));
                        n[i] += 1;
                    }
                }
            }
            let cmd = ctrl.step(&obs.state, &obs.reference, &obs.applied).unwrap();
            ep.step_command(&cmd, None).unwrap();
        }
        assert!(ep.outcome().completed, "seed {seed}: {:?}", ep.error());
    }
    for (i, name) in ["position", "velocity", "attitude"].iter().enumerate() {
        let m = n[i] as f64;
        let (lo, hi) = (
            chi2_quantile(3.0 * m, -2.576) / m,
            chi2_quantile(3.0 * m, 2.576) / m,
        );
        let mean = sum[i] / m;
        println!(
            "{kind} {name}: mean NEES {mean:.3} over {} samples (99 % bounds [{lo:.3}, {hi:.3}] for 3 dof)",
            n[i]
        );
        assert!(
            mean > lo && mean < hi,
            "{kind} {name} NEES {mean} outside [{lo}, {hi}]"
        );
    }
}

#[test]
fn est_rmse_scores_what_the_controller_received() {
    let sc = |extra: &[&str]| {
        let mut settings = vec!["duration_s=30".to_string()];
        settings.extend(extra.iter().map(|s| s.to_string()));
        neuroquad_sim::source::load(
            &neuroquad_sim::source::ScenarioSource::Builtin("circle_wind".into()),
            &settings,
        )
        .unwrap()
    };
    // The paper's truth: nothing to score, no key in summary.json.
    let truth = summarise(&Simulation::new(sc(&[])).unwrap(), "se3").unwrap();
    assert!(truth.est_rmse.is_none());
    let json = neuroquad_sim::eval::files::json_text(&truth);
    assert!(!json.contains("est_rmse"));
    // White noise: the RMSE is the configured deviation (1000 samples x 3 axes: 1.3 %).
    let noisy = Simulation::new(sc(&["sensors.position_std_m=0.002"])).unwrap();
    assert_eq!(noisy.estimator_kind(), EstimatorKind::Noisy);
    let e = summarise(&noisy, "se3").unwrap().est_rmse.unwrap();
    assert!((e.position_m / 0.002 - 1.0).abs() < 0.05, "{e:?}");
    assert_eq!(e.attitude_rad, 0.0);
    // The EKF on 1 mm mocap frames: better than one frame.
    let real = builtin("circle_wind_real").unwrap().unwrap();
    let sim = Simulation::new(Scenario {
        duration_s: 30.0,
        ..real
    })
    .unwrap();
    let e = summarise(&sim, "se3").unwrap().est_rmse.unwrap();
    println!("ekf est_rmse {e:?}");
    assert!(e.position_m < 5e-4 && e.attitude_rad < 2e-3, "{e:?}");
}

fn with(extra: &str) -> Result<Scenario, neuroquad_sim::ConfigError> {
    Scenario::from_toml(&format!(
        "name = \"t\"\nduration_s = 2.0\nsettle_s = 0.0\n[plant]\nsubsteps = 10\n[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]\n{extra}\n"
    ))
}

#[test]
fn the_estimator_kind_drops_nothing_that_was_set() {
    let field = |extra: &str| with(extra).unwrap_err().field;
    // Without a kind, white noise flies `noisy` (as before [estimator] existed), else truth.
    assert_eq!(with("").unwrap().estimator_kind(), EstimatorKind::Truth);
    let s = with("[sensors]\nrate_std_rad_s = 0.01").unwrap();
    assert_eq!(s.estimator_kind(), EstimatorKind::Noisy);
    assert_eq!(
        field("[sensors]\nposition_std_m = 0.01\n[estimator]\nkind = \"truth\""),
        "sensors.position_std_m"
    );
    let ekf = "[sensors.imu]\nrate_hz = 500.0\n[sensors.position]\n[estimator]\nkind = \"ekf\"";
    assert_eq!(with(ekf).unwrap().estimator_kind(), EstimatorKind::Ekf);
    assert_eq!(
        field(&format!("[sensors]\nvelocity_std_m_s = 0.1\n{ekf}")),
        "sensors.velocity_std_m_s"
    );
    assert_eq!(
        field("[sensors.imu]\n[estimator]\nkind = \"ekf\""),
        "estimator.kind"
    );
    assert_eq!(
        field("[sensors.imu]\nrate_hz = 500.0\n[sensors.position]\nlatency_s = 0.2\n[estimator]\nkind = \"ekf\""),
        "sensors.position.latency_s"
    );
    assert_eq!(
        field("[sensors.imu]\nrate_hz = 50.0\n[sensors.position]\n[estimator]\nkind = \"ekf\""),
        "sensors.position.rate_hz"
    );
    assert_eq!(field("[estimator]\nkind = \"kalman\""), "estimator.kind");
    assert_eq!(field("[estimator]\nkinds = \"ekf\""), "estimator.kinds");
    // The horizon filter: its fusion rate is its own key, at most the IMU's rate, positive;
    // its rings bound the latency (0.5 s at 100 Hz: 51 intervals behind the present).
    let horizon =
        "[sensors.imu]\nrate_hz = 500.0\n[sensors.position]\n[estimator]\nkind = \"ekf-horizon\"";
    assert_eq!(
        with(horizon).unwrap().estimator_kind(),
        EstimatorKind::EkfHorizon
    );
    with(&format!("{horizon}\nfusion_rate_hz = 250.0")).unwrap();
    for bad in [
        "[sensors.imu]\nrate_hz = 500.0\n[sensors.position]\n[estimator]\nkind = \"ekf\"\nfusion_rate_hz = 100.0",
        &format!("{horizon}\nfusion_rate_hz = 1000.0"),
        &format!("{horizon}\nfusion_rate_hz = -5.0"),
    ] {
        assert_eq!(field(bad), "estimator.fusion_rate_hz", "{bad}");
    }
    assert_eq!(
        field("[sensors.imu]\nrate_hz = 500.0\n[sensors.position]\nlatency_s = 0.5\n[estimator]\nkind = \"ekf-horizon\""),
        "sensors.position.latency_s"
    );
}

#[test]
fn the_pre_flight_alignment_starts_the_filters_on_the_imus_biases() {
    // The turn-on gyro bias (1 deg/s = 1.7e-2 rad/s per axis) is known at t = 0 to the noise
    // of a 1 s mean (2.4e-4 rad/s), for both filters and after a reset; without the alignment
    // the filter starts from zero.
    for kind in ["ekf", "ekf-horizon"] {
        let base = format!(
            "[sensors.imu]\nrate_hz = 500.0\n[sensors.position]\n[estimator]\nkind = \"{kind}\""
        );
        let sim = Simulation::new(with(&base).unwrap()).unwrap();
        let mut ep = sim.episode_seeded(3);
        for seed in [3u64, 4] {
            ep.reset(seed);
            let truth = ep.sensors().imu.as_ref().unwrap().gyro_bias;
            let (gyro, _) = ep.estimator().unwrap().biases();
            println!("{kind} seed {seed}: gyro bias {truth:?}, estimate at t = 0 {gyro:?}");
            assert!(truth.norm() > 5e-3);
            assert!(
                (gyro - truth).amax() < 1e-3,
                "{kind}: {gyro:?} against {truth:?}"
            );
        }
        let off = Simulation::new(with(&format!("{base}\nalignment_s = 0.0")).unwrap()).unwrap();
        let (gyro, accel) = off.episode_seeded(3).estimator().unwrap().biases();
        assert_eq!((gyro.norm(), accel.norm()), (0.0, 0.0));
    }
    // The key belongs to the filters, in [0, 600] s.
    let field = |extra: &str| with(extra).unwrap_err().field;
    let ekf = "[sensors.imu]\nrate_hz = 500.0\n[sensors.position]\n[estimator]\nkind = \"ekf\"";
    for bad in [
        "[estimator]\nkind = \"truth\"\nalignment_s = 1.0".to_string(),
        format!("{ekf}\nalignment_s = -1.0"),
        format!("{ekf}\nalignment_s = 601.0"),
    ] {
        assert_eq!(field(&bad), "estimator.alignment_s", "{bad}");
    }
}

#[test]
fn the_controllers_are_built_from_what_they_believe() {
    let sc = with("[actuators]\ntime_constant_s = 0.03\ndelay_steps = 2\n[controller.model]\nmass_kg = 1.26\ninertia_kg_m2 = [0.027, 0.027, 0.036]").unwrap();
    let m = sc.controller_model();
    assert_eq!(m.params.mass, 1.26);
    assert_eq!(m.params.inertia, [0.027, 0.027, 0.036]);
    // Unset keys are the truth's: the vehicle's arm and limit, the actuators' lag and delay.
    assert_eq!((m.params.arm, m.params.thrust_max), (0.2, 15.0));
    assert_eq!((m.actuator_time_constant_s, m.delay_steps), (0.03, 2));
    let sim = Simulation::new(sc).unwrap();
    assert_eq!(sim.params().mass, 1.4, "the plant flies the truth");
    let s = summarise(&sim, "neural-smc").unwrap();
    assert_eq!(s.params["model.mass"], 1.26);
    assert_eq!(s.params["model.delay_steps"], 2.0);
    assert_eq!(s.params["mass_nominal"], 1.4);
    // The sliding mode's bound v2,0 = Ts 4 Tmax / m is the model's.
    assert!((s.params["ctrl.v2_0"] - 0.02 * 60.0 / 1.26).abs() < 1e-12);
    // Without the table the model is the truth.
    let plain = with("").unwrap();
    assert_eq!(plain.controller_model().params, plain.params());
    let field = |extra: &str| with(extra).unwrap_err().field;
    assert_eq!(
        field("[controller.model]\nmass_kg = 0.0"),
        "controller.model.mass_kg"
    );
    assert_eq!(
        field("[controller.model]\ninertia_kg_m2 = [0.03, -0.03, 0.04]"),
        "controller.model.inertia_kg_m2[1]"
    );
    assert_eq!(
        field("[controller.model]\nthrust_max_n = 3.0"),
        "controller.model.thrust_max_n"
    );
    assert_eq!(
        field("[controller.model]\ndelay_steps = 40"),
        "controller.model.delay_steps"
    );
    assert_eq!(
        field("[controller.model]\nactuator_time_constant_s = -1.0"),
        "controller.model.actuator_time_constant_s"
    );
    assert_eq!(
        field("[controller.model]\nmas_kg = 1.0"),
        "controller.model.mas_kg"
    );
}

/// What the controllers believe is a vehicle like the true one: the same ranges
/// (`neuroquad_core::params::RANGES`, which the C ABI checks too), whether a key is written or
/// a scale carries the airframe's value out of them (the error then names the scale).
#[test]
fn the_believed_vehicle_is_held_to_the_cores_ranges() {
    let refusal = |extra: &str| {
        let e = with(extra).unwrap_err();
        (e.field, e.reason)
    };
    let (field, reason) = refusal("[controller.model]\nk_s_m = 50.0");
    assert_eq!(field, "controller.model.k_s_m");
    assert_eq!(reason, "must lie in (0, 10] (got 50)");
    let (field, reason) = refusal(
        "[airframe]\nmass_kg = 200.0\nthrust_max_n = 1e6\n[controller.model]\nmass_scale = 100.0",
    );
    assert_eq!(field, "controller.model.mass_scale");
    assert_eq!(
        reason,
        "scales the mass to 20000 kg, which must lie in [0.001, 10000]"
    );
    let (field, _) = refusal("[controller.model]\ninertia_scale = 1e-6");
    assert_eq!(field, "controller.model.inertia_scale");
    // Inside the ranges, the scaled model flies.
    assert!(with(
        "[airframe]\nmass_kg = 50.0\nthrust_max_n = 1e6\n[controller.model]\nmass_scale = 100.0"
    )
    .is_ok());
}

/// `timeseries.csv` of a short se3 flight of `name` with `seed`.
fn csv(name: &str, seed: u64) -> String {
    let mut sc = builtin(name).unwrap().unwrap();
    sc.duration_s = 10.0;
    sc.settle_s = 2.0;
    sc.seed = seed;
    // rossler's payload steps come after a 10 s flight (events after the end are refused).
    sc.events.retain(|e| e.t_s < sc.duration_s);
    let sim = Simulation::new(sc).unwrap();
    let mut ctrl = sim.controller(Some("se3")).unwrap();
    let mut rec = Recorder::new(Some(Vec::new()), None);
    sim.run(ctrl.as_mut(), &mut rec);
    String::from_utf8(rec.finish().unwrap().csv.unwrap()).unwrap()
}

#[test]
fn the_real_vehicle_is_reproducible_from_its_seed_and_reset() {
    for name in ["circle_wind_real", "rossler_real"] {
        assert_eq!(csv(name, 7), csv(name, 7), "{name}");
        assert_ne!(csv(name, 7), csv(name, 8), "{name}");
    }
    // A reset episode flies the same as a fresh one (sensors, biases and filter restart).
    let mut sc = builtin("circle_wind_real").unwrap().unwrap();
    sc.duration_s = 3.0;
    sc.settle_s = 1.0;
    let sim = Simulation::new(sc).unwrap();
    let fly = |ep: &mut neuroquad_sim::Episode<&Simulation>| {
        let mut ctrl = sim.controller_seeded(Some("se3"), ep.seed()).unwrap();
        let mut out = Vec::new();
        while ep.is_running() {
            let obs = ep.observation();
            let cmd = ctrl.step(&obs.state, &obs.reference, &obs.applied).unwrap();
            ep.step_command(&cmd, None).unwrap();
            out.push(obs.state);
        }
        out
    };
    let mut ep = sim.episode_seeded(5);
    let first = fly(&mut ep);
    ep.reset(5);
    assert_eq!(fly(&mut ep), first);
    // The estimate is not the truth, and its measurements are logged.
    let text = csv("circle_wind_real", 2);
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for c in [
        "est_x",
        "meas_x",
        "meas_age_s",
        "imu_az",
        "ctrl_T1",
        "cmd_T4",
    ] {
        assert!(header.contains(&c), "{c}");
    }
}
