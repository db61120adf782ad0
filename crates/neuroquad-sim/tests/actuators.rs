//! The actuator slot with dynamics: the first-order thrust lag against its exact solution, the
//! rigid body's RK4 on a thrust that varies within a sub-step, the slew limit, the transport
//! delay row by row in `timeseries.csv`, rotor faults, what the controller is told, and the
//! validation of every `[actuators]` key.

use nalgebra::Vector3;
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::state::{State, Thrusts};
use neuroquad_sim::eval::record::Recorder;
use neuroquad_sim::plant::{ActuatorConfig, MassProps, Plant, PlantConfig, PlantInput};
use neuroquad_sim::{Scenario, Simulation, Transition};

const TAU: f64 = 0.05;

fn bare_plant(a: &ActuatorConfig, substeps: usize) -> Plant {
    let cfg = PlantConfig {
        drag: false,
        flapping: false,
        substeps,
        ..PlantConfig::default()
    };
    Plant::new(QBALL_X4, cfg)
        .unwrap()
        .with_actuators(a)
        .unwrap()
}

fn nominal() -> MassProps {
    MassProps {
        mass: QBALL_X4.mass,
        inertia: QBALL_X4.inertia,
    }
}

/// A brisk figure-eight (1 m half-width, 8 s) at 1 m, drag off, with `extra` (TOML) sections.
fn figure8(extra: &str, seconds: f64) -> Simulation {
    let sc = Scenario::from_toml(&format!(
        r#"
        name = "hover"
        duration_s = {seconds}
        settle_s = 0.0
        [plant]
        drag = false
        [trajectory.path]
        kind = "figure8"
        half_width_m = 1.0
        period_s = 8.0
        altitude_m = 1.0
        {extra}
        "#
    ))
    .unwrap();
    Simulation::new(sc).unwrap()
}

/// Fly `sim` with `controller` step by step; every transition.
fn fly(sim: &Simulation, controller: &str) -> Vec<Transition> {
    let mut ctrl = sim.controller(Some(controller)).unwrap();
    let mut ep = sim.episode();
    let mut out = Vec::new();
    while ep.is_running() {
        let obs = ep.observation();
        let cmd = ctrl.step(&obs.state, &obs.reference, &obs.applied).unwrap();
        out.push(ep.step_command(&cmd, ctrl.predicted_next()).unwrap());
    }
    out
}

#[test]
fn a_thrust_step_follows_one_minus_exp_at_every_substep_and_the_body_integrates_it() {
    // Hover thrust, then a held command of 5 N on every rotor: T(t) = c + (T0 - c) e^{-t/tau}.
    // The vertical velocity is then w(t) = (4/m) [c t + (T0 - c) tau (1 - e^{-t/tau})] - g t.
    let a = ActuatorConfig {
        time_constant_s: TAU,
        ..ActuatorConfig::default()
    };
    let (t0, c) = (QBALL_X4.hover_thrust_per_rotor(), 5.0);
    let u = PlantInput {
        command: Thrusts::uniform(c),
        wind: Vector3::zeros(),
    };
    let (m, g) = (QBALL_X4.mass, QBALL_X4.gravity);
    let w_exact = |t: f64| 4.0 / m * (c * t + (t0 - c) * TAU * (1.0 - (-t / TAU).exp())) - g * t;
    let mut errors = Vec::new();
    for substeps in [5, 10, 20] {
        let plant = bare_plant(&a, substeps);
        let h = QBALL_X4.ts / substeps as f64;
        let mut s = plant.initial_state(State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0));
        let mut worst_thrust = 0.0_f64;
        // 0.2 s = four time constants, at the resolution of the sub-steps.
        let n = (0.2 / h).round() as usize;
        for i in 1..=n {
            s = plant.rk4(&nominal(), (i - 1) as f64 * h, &s, &u, h);
            let t = i as f64 * h;
            let exact = c + (t0 - c) * (-t / TAU).exp();
            for thrust in s.actuators.thrust {
                worst_thrust = worst_thrust.max((thrust - exact).abs());
            }
            // Delivered = the actuator state; the step response is 1 - e^{-t/tau} of the step.
            let frac = (plant.delivered(&s, &u.command).0[0] - t0) / (c - t0);
            assert!((frac - (1.0 - (-t / TAU).exp())).abs() < 1e-12, "t = {t}");
        }
        let w_err = (s.body.w - w_exact(0.2)).abs();
        println!(
            "{substeps} sub-steps: worst thrust error {worst_thrust:.1e} N, vertical speed error {w_err:.2e} m/s"
        );
        assert!(worst_thrust < 1e-13, "{worst_thrust}");
        errors.push(w_err);
    }
    // RK4 on the exact thrust path: fourth order (measured: 16.0 per halving, 3.0e-9 m/s at
    // 5 sub-steps).
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!((14.0..18.0).contains(&ratio), "order ratio {ratio}");
    }
    assert!(errors[0] < 3.5e-9, "{}", errors[0]);
}

#[test]
fn falling_thrust_uses_its_own_time_constant_and_the_slew_limit_binds_exactly() {
    let t0 = QBALL_X4.hover_thrust_per_rotor();
    let a = ActuatorConfig {
        time_constant_s: TAU,
        time_constant_down_s: Some(0.1),
        rate_limit_n_s: Some(40.0),
        ..ActuatorConfig::default()
    };
    let plant = bare_plant(&a, 10);
    let h = 0.002;
    // Rotor 1 rises to 6 N (2.5 N away: slew-limited until |c - T| = r tau = 2 N, 12.5 ms),
    // rotor 2 falls to 3 N (0.5 N: pure lag with the falling constant).
    let u = PlantInput {
        command: Thrusts([6.0, 3.0, t0, t0]),
        wind: Vector3::zeros(),
    };
    let mut s = plant.initial_state(State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0));
    let mut last = s.actuators.thrust;
    for i in 1..=100 {
        s = plant.rk4(&nominal(), (i - 1) as f64 * h, &s, &u, h);
        let t = i as f64 * h;
        let t1 = (6.0 - t0 - 40.0 * TAU) / 40.0;
        let up = if t <= t1 {
            t0 + 40.0 * t
        } else {
            6.0 - 40.0 * TAU * (-(t - t1) / TAU).exp()
        };
        let down = 3.0 + (t0 - 3.0) * (-t / 0.1).exp();
        assert!((s.actuators.thrust[0] - up).abs() < 1e-12, "t = {t}");
        assert!((s.actuators.thrust[1] - down).abs() < 1e-12, "t = {t}");
        for (r, (now, before)) in s.actuators.thrust.iter().zip(last).enumerate().take(2) {
            let slope = (now - before).abs() / h;
            assert!(slope <= 40.0 * (1.0 + 1e-12), "rotor {r} slope {slope}");
        }
        last = s.actuators.thrust;
    }
}

#[test]
fn logged_thrusts_obey_the_discrete_lag_to_1e_12_in_closed_loop() {
    for down in [TAU, 0.08] {
        let sim = figure8(
            &format!("[actuators]\ntime_constant_s = {TAU}\ntime_constant_down_s = {down}\n"),
            10.0,
        );
        let trs = fly(&sim, "se3");
        assert_eq!(trs.len(), 500);
        let ts = sim.params().ts;
        let mut worst = 0.0_f64;
        for w in trs.windows(2) {
            for i in 0..4 {
                let (tk, c) = (w[0].delivered.0[i], w[0].command.0[i]);
                let tau = if c >= tk { TAU } else { down };
                let next = c + (tk - c) * (-ts / tau).exp();
                worst = worst.max((w[1].delivered.0[i] - next).abs());
            }
        }
        println!("tau_down {down}: worst |T[k+1] - (cmd + (T - cmd) e^(-Ts/tau))| = {worst:.1e} N");
        assert!(worst < 1e-12, "{worst}");
        // The lag is visible: the delivered thrust is not the command.
        assert!(trs
            .iter()
            .any(|t| (t.delivered.0[0] - t.command.0[0]).abs() > 1e-3));
    }
}

/// The named columns of a CSV text, as numbers.
fn columns(csv: &str, names: &[&str]) -> Vec<Vec<f64>> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| header.iter().position(|h| h == n).unwrap())
        .collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    idx.iter()
        .map(|&i| rows.iter().map(|r| r[i]).collect())
        .collect()
}

#[test]
fn delay_steps_shift_the_command_by_exactly_that_many_rows_of_the_output() {
    let hover_thrust = QBALL_X4.hover_thrust_per_rotor();
    for d in [1usize, 3] {
        let sim = figure8(&format!("[actuators]\ndelay_steps = {d}\n"), 4.0);
        let mut ctrl = sim.controller(Some("se3")).unwrap();
        let mut rec = Recorder::new(Some(Vec::new()), None);
        assert!(sim.run(ctrl.as_mut(), &mut rec).completed);
        let csv = String::from_utf8(rec.finish().unwrap().csv.unwrap()).unwrap();
        for r in 1..=4 {
            let c = columns(
                &csv,
                &[
                    &format!("ctrl_T{r}"),
                    &format!("cmd_T{r}"),
                    &format!("T{r}"),
                ],
            );
            let (ctrl_t, cmd, delivered) = (&c[0], &c[1], &c[2]);
            assert_eq!(ctrl_t.len(), 200);
            for k in 0..ctrl_t.len() {
                let expect = if k < d { hover_thrust } else { ctrl_t[k - d] };
                assert_eq!(
                    cmd[k].to_bits(),
                    expect.to_bits(),
                    "d = {d}, rotor {r}, row {k}"
                );
                // No lag: the rotors deliver the command.
                assert_eq!(delivered[k], cmd[k]);
            }
            // The controller's output moves, so the shift is not vacuous.
            assert!(ctrl_t.windows(2).any(|w| w[0] != w[1]));
        }
    }
}

#[test]
fn without_dynamics_the_three_thrust_quadruples_are_equal() {
    let mut sc = neuroquad_sim::scenario::builtin("circle_wind")
        .unwrap()
        .unwrap();
    sc.duration_s = 12.0;
    let sim = Simulation::new(sc).unwrap();
    let mut ctrl = sim.controller(None).unwrap();
    let mut rec = Recorder::new(Some(Vec::new()), None);
    sim.run(ctrl.as_mut(), &mut rec);
    let csv = String::from_utf8(rec.finish().unwrap().csv.unwrap()).unwrap();
    for r in 1..=4 {
        let c = columns(
            &csv,
            &[
                &format!("T{r}"),
                &format!("ctrl_T{r}"),
                &format!("cmd_T{r}"),
            ],
        );
        assert_eq!(c[0], c[1], "rotor {r}");
        assert_eq!(c[0], c[2], "rotor {r}");
    }
}

#[test]
fn the_controller_is_told_what_was_sent_never_the_delivered_thrust() {
    let sim = figure8(
        &format!("[actuators]\ntime_constant_s = {TAU}\ndelay_steps = 2\n[controller.model]\nthrust_max_n = 4.0\n"),
        4.0,
    );
    let mut ctrl = sim.controller(Some("se3")).unwrap();
    let mut ep = sim.episode();
    let hover_thrust = Thrusts::uniform(QBALL_X4.hover_thrust_per_rotor());
    assert_eq!(ep.observation().applied, hover_thrust);
    let mut last_sent = None;
    let mut differs = false;
    while ep.is_running() {
        let obs = ep.observation();
        if let Some(sent) = last_sent {
            assert_eq!(obs.applied, sent);
        }
        // A request above the believed limit is clamped by the flight software and reported.
        let cmd = ctrl.step(&obs.state, &obs.reference, &obs.applied).unwrap();
        let req = Thrusts(cmd.thrusts.0.map(|t| t + 1.0));
        let tr = ep.step(&req).unwrap();
        assert!(tr.sent.0.iter().all(|t| *t <= 4.0));
        differs |= tr.sent != tr.delivered;
        last_sent = Some(tr.sent);
    }
    assert!(
        differs,
        "the lag and the delay never separated sent and delivered"
    );
}

#[test]
fn a_lost_rotor_delivers_nothing_from_the_event_on_and_a_damaged_one_its_fraction() {
    let sim = figure8(
        &format!(
            "[actuators]\ntime_constant_s = {TAU}\n\
             [[actuators.faults]]\nrotor = 3\nt_s = 0.5\nefficiency = 0.5\n\
             [[actuators.faults]]\nrotor = 2\nt_s = 1.0\nefficiency = 0.0\n"
        ),
        3.0,
    );
    let trs = fly(&sim, "se3");
    let mut after = 0;
    for tr in &trs {
        let a = &tr.state.actuators;
        if tr.t >= 1.0 - 1e-9 {
            assert_eq!(tr.delivered.0[1], 0.0, "t = {}", tr.t);
            after += 1;
        } else {
            assert!(tr.delivered.0[1] > 0.0, "t = {}", tr.t);
        }
        let eff3 = if tr.t >= 0.5 - 1e-9 { 0.5 } else { 1.0 };
        assert_eq!(tr.delivered.0[2], eff3 * a.thrust[2], "t = {}", tr.t);
        // The motor itself still spins (its lag state is not zero).
        assert!(a.thrust[1] > 0.0);
    }
    assert!(after > 10, "only {after} steps after the loss");
}

#[test]
fn every_actuator_key_is_validated_by_name() {
    let cases = [
        ("time_constant_s = -0.1", "actuators.time_constant_s"),
        ("time_constant_down_s = nan", "actuators.time_constant_down_s"),
        ("rate_limit_n_s = 0.0", "actuators.rate_limit_n_s"),
        ("delay_steps = 33", "actuators.delay_steps"),
        (
            "[[actuators.faults]]\nrotor = 5\nt_s = 1.0\nefficiency = 0.0",
            "actuators.faults[0].rotor",
        ),
        (
            "[[actuators.faults]]\nrotor = 1\nt_s = 1.0\nefficiency = 1.5",
            "actuators.faults[0].efficiency",
        ),
        (
            "[[actuators.faults]]\nrotor = 1\nt_s = -1.0\nefficiency = 0.5",
            "actuators.faults[0].t_s",
        ),
        (
            "[[actuators.faults]]\nrotor = 1\nt_s = 2.0\nefficiency = 0.5\n[[actuators.faults]]\nrotor = 2\nt_s = 1.0\nefficiency = 0.5",
            "actuators.faults[1].t_s",
        ),
        ("delay_stepz = 1", "actuators.delay_stepz"),
    ];
    for (toml, field) in cases {
        let body = if toml.starts_with("[[") {
            toml.to_string()
        } else {
            format!("[actuators]\n{toml}")
        };
        let text = format!(
            "name = \"t\"\nduration_s = 2.0\nsettle_s = 0.0\n[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]\n{body}\n"
        );
        let e = Scenario::from_toml(&text).unwrap_err();
        assert_eq!(e.field, field, "{toml}: {e}");
    }
}
