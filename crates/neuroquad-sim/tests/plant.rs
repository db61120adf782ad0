//! Physics facts the truth plant must get right, one test per behaviour.

use nalgebra::Vector3;
use neuroquad_core::mixer::unmix;
use neuroquad_core::model;
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::state::{State, Thrusts, Wrench};
use neuroquad_sim::plant::{Loads, MassProps, Plant, PlantConfig, PlantError, PlantInput};

/// A plant of Table II with the effects of `cfg`.
fn plant_of(cfg: PlantConfig) -> Plant {
    Plant::new(QBALL_X4, cfg).unwrap()
}

/// Integrate the rigid body `x` over `duration` in `n` RK4 sub-steps with thrusts and wind held.
fn integrate(
    plant: &Plant,
    x: &State,
    t: &Thrusts,
    wind: &Vector3<f64>,
    duration: f64,
    n: usize,
) -> State {
    let u = PlantInput {
        command: *t,
        wind: *wind,
    };
    plant
        .integrate(&nominal(), &plant.initial_state(*x), &u, duration, n)
        .body
}

/// The loads on the body in state `x` under thrusts `t` and the inertial wind.
fn loads_on(plant: &Plant, x: &State, t: &Thrusts, wind: &Vector3<f64>) -> Loads {
    let u = PlantInput {
        command: *t,
        wind: *wind,
    };
    plant.loads(0.0, &plant.initial_state(*x), &u)
}

fn bare() -> PlantConfig {
    PlantConfig {
        drag: false,
        flapping: false,
        ..PlantConfig::default()
    }
}

fn nominal() -> MassProps {
    MassProps {
        mass: QBALL_X4.mass,
        inertia: QBALL_X4.inertia,
    }
}

#[test]
fn hover_with_mg_over_4_stays_put_for_10_s() {
    let plant = plant_of(PlantConfig::default());
    let x0 = State::at_rest(Vector3::new(0.3, -0.2, 1.0), 0.4);
    let t = Thrusts::uniform(QBALL_X4.hover_thrust_per_rotor());
    let mut x = x0;
    for _ in 0..500 {
        x = integrate(&plant, &x, &t, &Vector3::zeros(), QBALL_X4.ts, 10);
    }
    let dev = x.add_scaled(-1.0, &x0);
    let worst = dev.to_array().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(worst < 1e-9, "hover drifted by {worst:e}");
}

#[test]
fn free_fall_matches_g() {
    let plant = plant_of(bare());
    let x0 = State::at_rest(Vector3::new(0.0, 0.0, 100.0), 0.0);
    let t_end = 2.0;
    let x = integrate(
        &plant,
        &x0,
        &Thrusts::default(),
        &Vector3::zeros(),
        t_end,
        200,
    );
    let g = QBALL_X4.gravity;
    assert!((x.z - (100.0 - 0.5 * g * t_end * t_end)).abs() < 1e-9);
    assert!((x.w + g * t_end).abs() < 1e-9);
}

#[test]
fn drag_terminal_velocity_is_sqrt_mg_over_cd() {
    let cd = 0.05;
    let plant = plant_of(PlantConfig {
        drag: true,
        cd,
        flapping: false,
        ..PlantConfig::default()
    });
    let mut x = State::at_rest(Vector3::new(0.0, 0.0, 0.0), 0.0);
    // Falling with rotors off in still air: drag = Cd w^2 balances m g.
    for _ in 0..60 {
        x = integrate(&plant, &x, &Thrusts::default(), &Vector3::zeros(), 1.0, 100);
    }
    let expect = (QBALL_X4.mass * QBALL_X4.gravity / cd).sqrt();
    assert!(
        (x.w.abs() - expect).abs() < 1e-6 * expect,
        "terminal {} vs {expect}",
        x.w
    );
    // And a vehicle held still in a wind is pushed with Cd |V| V.
    let loads = loads_on(
        &plant,
        &State::default(),
        &Thrusts::default(),
        &Vector3::new(3.0, 0.0, 0.0),
    );
    assert!((loads.drag.x - cd * 9.0).abs() < 1e-12 && loads.drag.y.abs() < 1e-15);
}

/// A manoeuvring state and input, used for the integrator checks.
fn manoeuvre() -> (State, Thrusts) {
    let x = State {
        phi: 0.3,
        theta: -0.2,
        psi: 0.5,
        p: 1.0,
        q: -0.7,
        r: 0.4,
        x: 0.0,
        y: 0.0,
        z: 1.0,
        u: 1.5,
        v: -0.5,
        w: 0.2,
    };
    (x, Thrusts([3.0, 4.2, 3.9, 3.1]))
}

#[test]
fn rk4_error_shrinks_sixteenfold_when_the_step_halves() {
    let plant = plant_of(PlantConfig::default());
    let (x0, t) = manoeuvre();
    let wind = Vector3::new(1.0, -0.5, 0.0);
    let dur = 0.5;
    let truth = integrate(&plant, &x0, &t, &wind, dur, 4096);
    let err = |n: usize| {
        let x = integrate(&plant, &x0, &t, &wind, dur, n);
        let d = x.add_scaled(-1.0, &truth).to_array();
        d.iter().map(|v| v * v).sum::<f64>().sqrt()
    };
    for n in [8, 16, 32] {
        let ratio = err(n) / err(2 * n);
        assert!(
            (13.0..19.0).contains(&ratio),
            "n = {n}: error ratio {ratio} is not ~16"
        );
    }
}

#[test]
fn without_flapping_and_drag_the_plant_is_eq_4() {
    let plant = plant_of(bare());
    let (x0, t) = manoeuvre();
    let u: Wrench = neuroquad_core::mixer::mix(&QBALL_X4, &t);
    // Eq. (4) integrated by a much finer RK4 of the core's nominal model.
    let mut fine = x0;
    let n = 2000;
    let h = QBALL_X4.ts / n as f64;
    let f = |x: &State| model::derivative(&QBALL_X4, x, &u, Vector3::zeros());
    for _ in 0..n {
        let k1 = f(&fine);
        let k2 = f(&fine.add_scaled(0.5 * h, &k1));
        let k3 = f(&fine.add_scaled(0.5 * h, &k2));
        let k4 = f(&fine.add_scaled(h, &k3));
        fine = fine
            .add_scaled(h / 6.0, &k1)
            .add_scaled(h / 3.0, &k2)
            .add_scaled(h / 3.0, &k3)
            .add_scaled(h / 6.0, &k4);
    }
    let x = integrate(&plant, &x0, &t, &Vector3::zeros(), QBALL_X4.ts, 10);
    let d = x.add_scaled(-1.0, &fine).to_array();
    let worst = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(worst < 1e-9, "plant and eq. (4) differ by {worst:e}");
    // The derivatives themselves agree exactly (same physics, two codings).
    let u = PlantInput {
        command: t,
        wind: Vector3::zeros(),
    };
    let dp = plant
        .derivative(&nominal(), 0.0, &plant.initial_state(x0), &u)
        .body
        .to_array();
    let dm = f(&x0).to_array();
    for i in 0..12 {
        assert!((dp[i] - dm[i]).abs() < 1e-12, "component {i}");
    }
}

#[test]
fn lateral_air_flow_makes_flapping_force_and_moment_of_the_predicted_sign_and_size() {
    let alpha = 5.0f64.to_radians();
    let vs = 5.0;
    let plant = plant_of(PlantConfig {
        drag: false,
        flapping: true,
        flap_angle_deg: 5.0,
        flap_saturation_m_s: vs,
        ..PlantConfig::default()
    });
    let t = QBALL_X4.hover_thrust_per_rotor();
    let thrusts = Thrusts::uniform(t);
    // Vehicle still, 2 m/s wind along +x: every rotor sees u_rel = 2, delta_u = 0.4.
    let loads = loads_on(
        &plant,
        &State::default(),
        &thrusts,
        &Vector3::new(2.0, 0.0, 0.0),
    );
    let du = 2.0 / vs;
    for f in loads.flap {
        assert!((f[0] - du).abs() < 1e-12 && f[1].abs() < 1e-12);
    }
    let fx = 4.0 * t * du * alpha.sin();
    assert!(
        (loads.force.x - fx).abs() < 1e-12,
        "force {}",
        loads.force.x
    );
    assert!((loads.force.z - 4.0 * t * alpha.cos()).abs() < 1e-12);
    // Downwind force at hub height d above the centre of mass pitches the nose down-wind: +q.
    let my = QBALL_X4.rotor_height * fx;
    assert!(
        (loads.moment.y - my).abs() < 1e-12,
        "moment {}",
        loads.moment.y
    );
    assert!(loads.moment.x.abs() < 1e-12);
    // Moving at +2 m/s in still air is the same flow seen from the rotor, reversed.
    let moving = State {
        u: 2.0,
        ..State::default()
    };
    let l2 = loads_on(&plant, &moving, &thrusts, &Vector3::zeros());
    assert!((l2.force.x + fx).abs() < 1e-12);
    // The disturbance saturates at |delta| = 1.
    let l3 = loads_on(
        &plant,
        &State::default(),
        &thrusts,
        &Vector3::new(0.0, -50.0, 0.0),
    );
    assert!(l3.flap.iter().all(|f| (f[1] + 1.0).abs() < 1e-12));
}

#[test]
fn with_zero_flap_angle_moments_are_those_of_eq_5() {
    let plant = plant_of(bare());
    let w = Wrench {
        roll: 0.2,
        pitch: -0.1,
        yaw: 0.05,
        thrust: 15.0,
    };
    let t = unmix(&QBALL_X4, &w);
    let loads = loads_on(&plant, &State::default(), &t, &Vector3::zeros());
    assert!((loads.moment - w.moments()).norm() < 1e-12);
    assert!((loads.force.z - w.thrust).abs() < 1e-12);
}

#[test]
fn thrust_limits_and_the_euler_singularity_are_enforced() {
    let plant = plant_of(PlantConfig::default());
    let t = plant.limit_thrusts(&Thrusts([-1.0, 20.0, f64::NAN, 7.0]));
    assert_eq!(t.0, [0.0, 15.0, 0.0, 7.0]);
    let x = State {
        theta: std::f64::consts::FRAC_PI_2,
        ..State::default()
    };
    assert!(matches!(
        plant.check(&plant.initial_state(x), 1.0),
        Err(PlantError::PitchSingular { .. })
    ));
    let x = State {
        v: f64::INFINITY,
        ..State::default()
    };
    assert_eq!(
        plant.check(&plant.initial_state(x), 2.0),
        Err(PlantError::NonFinite { t: 2.0, field: "v" })
    );
}

#[test]
fn every_plant_parameter_is_recorded_in_the_summary() {
    use neuroquad_sim::runner::NullObserver;
    use neuroquad_sim::summary::Summary;
    for b in neuroquad_sim::scenario::BUILTINS.iter() {
        let mut sc = neuroquad_sim::scenario::builtin(b.name).unwrap().unwrap();
        sc.duration_s = 11.0;
        sc.events.clear();
        let rk4_set = usize::from(sc.plant.rk4_substeps.is_some());
        let sim = neuroquad_sim::Simulation::new(sc).unwrap();
        let mut ctrl = sim.controller(Some("se3")).unwrap();
        let out = sim.run(ctrl.as_mut(), &mut NullObserver);
        let summary = Summary::new(&sim, ctrl.as_ref(), &out);
        let mut n = 0;
        sim.plant().visit_params(&mut |k, v| {
            assert_eq!(
                summary.params.get(k),
                Some(&v),
                "{}: plant parameter `{k}`",
                b.name
            );
            n += 1;
        });
        // substeps, the rotors' 3, drag's 2, inertia_scale, and the actuators' time constants
        // (rising, falling) and delay; the RK4 step count where the scenario sets it.
        assert_eq!(n, 10 + rk4_set, "{}", b.name);
        // The sensors, the estimator and the controllers' model report theirs too.
        let mut m = 0;
        sim.sensors().visit_params(&mut |k, v| {
            assert_eq!(summary.params.get(k), Some(&v), "{}: `{k}`", b.name);
            m += 1;
        });
        sim.controller_model().visit_params(&mut |k, v| {
            assert_eq!(summary.params.get(k), Some(&v), "{}: `{k}`", b.name);
            m += 1;
        });
        // White noise 4 + model 9, and for the real vehicle IMU 7 + mocap 6 (circle_fast
        // has the paper scenarios' white noise).
        let real = b.name.ends_with("_real");
        assert_eq!(m, if real { 26 } else { 13 }, "{}", b.name);
        assert!(summary.params.contains_key("estimator.kind_ekf"));
    }
}

#[test]
fn the_kept_first_stage_gives_the_same_step_bit_for_bit_and_only_for_its_inputs() {
    // A flying, tilted, spinning state with drag, flapping and lagging motors off their
    // command: the accelerometer's loads at the state are the next RK4 step's first stage.
    let plant = Plant::new(QBALL_X4, PlantConfig::default())
        .unwrap()
        .with_actuators(&neuroquad_sim::plant::ActuatorConfig {
            time_constant_s: 0.05,
            ..Default::default()
        })
        .unwrap();
    let mut x = State::at_rest(Vector3::new(0.3, -0.2, 1.0), 0.4);
    (x.phi, x.theta, x.p, x.q, x.r, x.u, x.v, x.w) = (0.2, -0.1, 0.5, -0.3, 0.2, 1.2, -0.4, 0.1);
    let mut s = plant.initial_state(x);
    s.actuators.thrust = [2.4, 2.7, 2.5, 2.6];
    let u = PlantInput {
        command: Thrusts([2.9, 2.2, 2.6, 2.8]),
        wind: Vector3::new(2.0, -0.5, 0.1),
    };
    let (mp, h) = (nominal(), 0.002);
    let trig = model::Trig::of(&s.body);
    let (f, kept) = plant.specific_force_keeping(&mp, 0.0, &s, &trig, &u);
    assert_eq!(f, plant.specific_force(&mp, 0.0, &s, &trig, &u));
    let kept = kept.expect("kept without user effects");
    let fresh = plant.rk4_from(&mp, 0.0, &s, &trig, &u, h);
    assert_eq!(
        plant.rk4_after(&mp, 0.0, &s, &trig, &u, h, Some(&kept)),
        fresh
    );
    // Another wind or command is not the kept one: computed afresh, the same step again.
    let gust = PlantInput {
        wind: u.wind + Vector3::new(0.5, 0.0, 0.0),
        ..u
    };
    assert_eq!(
        plant.rk4_after(&mp, 0.0, &s, &trig, &gust, h, Some(&kept)),
        plant.rk4_from(&mp, 0.0, &s, &trig, &gust, h)
    );
    assert_ne!(
        plant.rk4_from(&mp, 0.0, &s, &trig, &gust, h),
        fresh,
        "the gust moves the step"
    );
}
