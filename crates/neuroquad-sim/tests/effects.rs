//! Effects from outside the crate: built here, registered with `Simulation::with_effect`, and
//! flown, without touching the plant's code.

mod common;

use common::RisingForce;
use nalgebra::Vector3;
use neuroquad_core::state::Thrusts;
use neuroquad_sim::plant::{Effect, EffectInput, Loads, PlantError, MAX_EFFECT_STATES};
use neuroquad_sim::runner::NullObserver;
use neuroquad_sim::{Scenario, Simulation, Status};

/// A constant force in body axes at the centre of mass.
#[derive(Debug)]
struct BodyForce(Vector3<f64>);

impl Effect for BodyForce {
    fn name(&self) -> &str {
        "body_force"
    }
    fn apply(&self, _: &EffectInput<'_>, _: &[f64], loads: &mut Loads, _: &mut [f64]) {
        loads.force += self.0;
    }
    fn visit_params(&self, visit: &mut dyn FnMut(&str, f64)) {
        visit("fx_n", self.0.x);
    }
}

/// A state that grows without bound (`s' = s²` from 1 blows up at t = 1 s).
#[derive(Debug)]
struct Blowup;

impl Effect for Blowup {
    fn name(&self) -> &str {
        "blowup"
    }
    fn state_names(&self) -> &'static [&'static str] {
        &["blowup_s"]
    }
    fn initial_state(&self, s: &mut [f64]) {
        s[0] = 1.0;
    }
    fn apply(&self, _: &EffectInput<'_>, s: &[f64], _: &mut Loads, d: &mut [f64]) {
        d[0] = s[0] * s[0];
    }
}

/// Hover at 1 m in still air, drag off, for `duration_s`.
fn hover(duration_s: f64) -> Scenario {
    Scenario::from_toml(&format!(
        r#"
        name = "hover"
        duration_s = {duration_s}
        settle_s = 0.0
        [plant]
        drag = false
        [trajectory.path]
        kind = "hover"
        position_m = [0.0, 0.0, 1.0]
        "#
    ))
    .unwrap()
}

#[test]
fn a_constant_body_force_accelerates_the_open_loop_vehicle_at_f_over_m() {
    let f = Vector3::new(0.3, -0.2, 0.0);
    let sim = Simulation::new(hover(2.0))
        .unwrap()
        .with_effect(BodyForce(f))
        .unwrap();
    let m = sim.params().mass;
    let hover_thrust = Thrusts::uniform(sim.params().hover_thrust_per_rotor());
    let mut ep = sim.episode();
    while ep.is_running() {
        ep.step(&hover_thrust).unwrap();
    }
    // Level attitude is kept (no moment), so x - x0 = F t² / (2m) on each horizontal axis.
    let x = ep.state().body;
    let t = 2.0;
    assert!((x.x - f.x * t * t / (2.0 * m)).abs() < 1e-12, "x = {}", x.x);
    assert!((x.y - f.y * t * t / (2.0 * m)).abs() < 1e-12, "y = {}", x.y);
    assert!((x.z - 1.0).abs() < 1e-9 && x.phi.abs() < 1e-12 && x.theta.abs() < 1e-12);
    // Its parameters are reported with the plant's.
    let mut fx = None;
    sim.plant().visit_params(&mut |k, v| {
        if k == "effect.body_force.fx_n" {
            fx = Some(v);
        }
    });
    assert_eq!(fx, Some(0.3));
}

#[test]
fn the_se3_baseline_leans_into_a_steady_body_force_and_its_integrator_removes_the_offset() {
    // 1 N along +b1 on a 1.4 kg vehicle. Pitched by θ, b1 = (cos θ, 0, −sin θ) and
    // b3 = (sin θ, 0, cos θ): holding position needs T sin θ + F cos θ = 0 and
    // T cos θ − F sin θ = m g, so sin θ = −F / (m g).
    let f = 1.0;
    let sim = Simulation::new(hover(60.0))
        .unwrap()
        .with_effect(BodyForce(Vector3::new(f, 0.0, 0.0)))
        .unwrap();
    let mut ctrl = sim.controller(Some("se3")).unwrap();
    let mut ep = sim.episode();
    while ep.is_running() {
        let obs = ep.observation();
        let cmd = ctrl.step(&obs.state, &obs.reference, &obs.applied).unwrap();
        ep.step_command(&cmd, None).unwrap();
    }
    assert_eq!(ep.status(), Status::Completed);
    let p = sim.params();
    let x = ep.state().body;
    let expect = -(f / (p.mass * p.gravity)).asin();
    assert!(
        (x.theta - expect).abs() < 1e-9,
        "theta {} vs {expect}",
        x.theta
    );
    assert!(
        (x.position() - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-9,
        "offset {:?}",
        x.position()
    );
}

#[test]
fn an_effect_state_is_integrated_with_the_rigid_body() {
    let (f, tau) = (0.7, 0.5);
    let sim = Simulation::new(hover(3.0))
        .unwrap()
        .with_effect(RisingForce {
            axis: Vector3::x(),
            f,
            tau,
        })
        .unwrap();
    let m = sim.params().mass;
    let hover_thrust = Thrusts::uniform(sim.params().hover_thrust_per_rotor());
    let mut ep = sim.episode();
    assert_eq!(ep.state().effects.as_slice(), &[0.0]);
    while ep.is_running() {
        ep.step(&hover_thrust).unwrap();
    }
    let t = 3.0;
    let s = ep.state();
    let force = f * (1.0 - (-t / tau).exp());
    // u = ∫ F/m = (f/m) (t − τ (1 − e^{−t/τ})); RK4 at 4 ms on a 0.5 s time constant is
    // accurate to ~1e-13 here.
    let u = f / m * (t - tau * (1.0 - (-t / tau).exp()));
    assert!((s.effects.as_slice()[0] - force).abs() < 2e-12);
    assert!((s.body.u - u).abs() < 1e-12, "u = {} vs {u}", s.body.u);
}

#[test]
fn a_diverging_effect_state_stops_the_run_naming_it() {
    let sim = Simulation::new(hover(3.0))
        .unwrap()
        .with_effect(Blowup)
        .unwrap();
    let mut ctrl = sim.controller(Some("se3")).unwrap();
    let out = sim.run(ctrl.as_mut(), &mut NullObserver);
    assert!(!out.completed);
    let err = out.error.unwrap();
    assert!(err.contains("blowup_s"), "{err}");
    // s = 1 / (1 − t): it leaves f64 shortly after t = 1 s.
    assert!((50..=52).contains(&out.steps), "{} steps", out.steps);
    let e = PlantError::NonFinite {
        t: 1.0,
        field: "blowup_s",
    };
    assert!(err.contains(&e.to_string()[..24]), "{err}");
}

#[test]
fn effects_beyond_the_state_capacity_are_refused() {
    let mut sim = Simulation::new(hover(1.0)).unwrap();
    for _ in 0..MAX_EFFECT_STATES {
        sim = sim
            .with_effect(RisingForce {
                axis: Vector3::x(),
                f: 0.0,
                tau: 1.0,
            })
            .unwrap();
    }
    let e = sim
        .with_effect(RisingForce {
            axis: Vector3::x(),
            f: 0.0,
            tau: 1.0,
        })
        .unwrap_err();
    assert_eq!(e.field, "effects");
    assert!(e.reason.contains("rising_force"), "{e}");
}
