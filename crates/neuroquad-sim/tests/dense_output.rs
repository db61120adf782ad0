//! `plant.rk4_substeps`: RK4 over several sub-steps with the sensors on its dense output. The
//! Hermite interpolant is exact on cubics; the key equal to `plant.substeps` is the default bit
//! for bit; on the realistic world the IMU samples and the truth of the coarse integration
//! agree with the fine one's, and the closed loop scores within a fraction of a percent; the
//! key is refused unless it divides `plant.substeps`.

mod common;

use common::RisingForce;
use nalgebra::Vector3;
use neuroquad_core::state::{State, Thrusts};
use neuroquad_sim::plant::dense::hermite;
use neuroquad_sim::plant::PlantState;
use neuroquad_sim::runner::NullObserver;
use neuroquad_sim::scenario::builtin;
use neuroquad_sim::{Scenario, Simulation};

/// `circle_wind_real` for `seconds` (scored after its first third at most), with RK4 over
/// `rk4` steps a period, its sensors noiseless if asked.
fn real(seconds: f64, rk4: Option<usize>, noiseless: bool) -> Simulation {
    Simulation::new(real_scenario(seconds, rk4, noiseless)).unwrap()
}

fn real_scenario(seconds: f64, rk4: Option<usize>, noiseless: bool) -> Scenario {
    let mut sc = builtin("circle_wind_real").unwrap().unwrap();
    sc.duration_s = seconds;
    sc.settle_s = sc.settle_s.min(seconds / 3.0);
    sc.plant.rk4_substeps = rk4;
    if noiseless {
        sc.sensors.noise_scale = Some(0.0);
    }
    sc
}

#[test]
fn the_interpolant_is_exact_on_cubics() {
    // y(t) = a + b t + c t^2 + d t^3 per component, over a step of h from t0.
    let (t0, h) = (0.3, 0.02);
    let poly = |t: f64, i: usize| {
        let k = i as f64;
        (1.0 + k) + (0.5 - k) * t + 0.7 * k * t * t - (2.0 + k) * t * t * t
    };
    let slope = |t: f64, i: usize| {
        let k = i as f64;
        (0.5 - k) + 1.4 * k * t - 3.0 * (2.0 + k) * t * t
    };
    let at = |t: f64, f: &dyn Fn(f64, usize) -> f64| PlantState {
        body: State::from_array(core::array::from_fn(|i| f(t, i))),
        ..PlantState::default()
    };
    let (y0, y1) = (at(t0, &poly), at(t0 + h, &poly));
    let (f0, f1) = (at(t0, &slope), at(t0 + h, &slope));
    for theta in [0.0, 0.1, 0.25, 0.5, 0.9, 1.0] {
        let y = hermite(&y0, &f0, &y1, &f1, theta, h).body.to_array();
        for (i, v) in y.iter().enumerate() {
            let want = poly(t0 + theta * h, i);
            assert!(
                (v - want).abs() < 1e-14,
                "theta {theta}, component {i}: {v} against {want}"
            );
        }
    }
}

#[test]
fn rk4_substeps_equal_to_substeps_is_the_default_bit_for_bit() {
    let fly = |sim: &Simulation| {
        let mut ctrl = sim.controller(Some("se3-tuned")).unwrap();
        let mut ep = sim.episode();
        let mut states = Vec::new();
        while ep.is_running() {
            let obs = ep.observation();
            let cmd = ctrl
                .step_measured(ep.measurements(), &obs.state, &obs.reference, &obs.applied)
                .unwrap();
            states.push((ep.step_command(&cmd, None).unwrap().state, obs.state));
        }
        states
    };
    let a = fly(&real(4.0, None, false));
    let b = fly(&real(4.0, Some(10), false));
    assert_eq!(a.len(), 200);
    assert!(a == b, "rk4_substeps = substeps changed the run");
}

/// The IMU samples and the true states of `steps` periods under a fixed command near hover
/// (open loop: the two integrations see the same input).
fn open_loop(sim: &Simulation, steps: usize) -> (Vec<[f64; 6]>, Vec<State>) {
    let mut ep = sim.episode();
    let hover = sim.params().hover_thrust_per_rotor();
    let thrusts = Thrusts([hover * 1.02, hover * 0.99, hover * 1.01, hover * 0.985]);
    let (mut imu, mut truth) = (Vec::new(), Vec::new());
    for _ in 0..steps {
        let tr = ep.step(&thrusts).unwrap();
        truth.push(tr.state.body);
        for m in ep.measurements().imu() {
            imu.push([
                m.gyro.x,
                m.gyro.y,
                m.gyro.z,
                m.specific_force.x,
                m.specific_force.y,
                m.specific_force.z,
            ]);
        }
    }
    (imu, truth)
}

#[test]
fn the_dense_output_samples_what_the_fine_integration_does() {
    // Noiseless sensors: a sample is the truth's rate and specific force at its instant.
    let steps = 50;
    let (imu_fine, truth_fine) = open_loop(&real(10.0, None, true), steps);
    // Bounds on (gyro rad/s, specific force m/s^2, position m) at 4, 10 and 20 ms RK4 steps,
    // 1.5 times what is measured over one second of an open-loop turn at up to 0.6 rad/s
    // (3.6e-9, 5.8e-10, 1.2e-9; 1.2e-7, 2.4e-8, 5.1e-8; 2.0e-6, 3.8e-7, 8.1e-7): far below the
    // IMU's own noise (about 5e-3 rad/s and 4e-2 m/s^2 a sample).
    let bounds = [
        (5, [5.4e-9, 8.7e-10, 1.8e-9]),
        (2, [1.8e-7, 3.6e-8, 7.6e-8]),
        (1, [3e-6, 5.7e-7, 1.2e-6]),
    ];
    let mut gyro_errors = Vec::new();
    for (rk4, bound) in bounds {
        let (imu, truth) = open_loop(&real(10.0, Some(rk4), true), steps);
        assert_eq!(
            imu.len(),
            imu_fine.len(),
            "rk4_substeps = {rk4}: the IMU keeps its rate"
        );
        assert_eq!(imu.len(), 10 * steps);
        let worst = |i: std::ops::Range<usize>| {
            imu.iter()
                .zip(&imu_fine)
                .flat_map(|(a, b)| i.clone().map(move |k| (a[k] - b[k]).abs()))
                .fold(0.0, f64::max)
        };
        let pos = truth
            .iter()
            .zip(&truth_fine)
            .map(|(a, b)| (a.position() - b.position()).norm())
            .fold(0.0, f64::max);
        let got = [worst(0..3), worst(3..6), pos];
        for (what, (g, b)) in ["gyro", "specific force", "position"]
            .iter()
            .zip(got.iter().zip(bound))
        {
            assert!(
                *g < b,
                "rk4_substeps = {rk4}: {what} off by {g:e} (bound {b:e})"
            );
        }
        gyro_errors.push(got[0]);
    }
    // Fourth order: halving the step from 20 to 10 ms divides the error by about 16.
    let ratio = gyro_errors[2] / gyro_errors[1];
    assert!(ratio > 10.0, "20 ms / 10 ms error ratio {ratio}");
}

#[test]
fn the_dense_output_carries_the_effects_states() {
    // With a user effect the integrator steps the whole plant state; the samples inside a step
    // still follow the fine integration (measured: 1.6e-7 m/s^2 at one RK4 step a period).
    let sim = |rk4| {
        Simulation::new(real_scenario(10.0, rk4, true))
            .unwrap()
            .with_effect(RisingForce {
                axis: Vector3::y(),
                f: 0.8,
                tau: 0.3,
            })
            .unwrap()
    };
    let (fine, _) = open_loop(&sim(None), 25);
    let (coarse, truth) = open_loop(&sim(Some(1)), 25);
    assert_eq!(fine.len(), coarse.len());
    let worst = fine
        .iter()
        .zip(&coarse)
        .flat_map(|(a, b)| (3..6).map(move |k| (a[k] - b[k]).abs()))
        .fold(0.0, f64::max);
    // Left at the step's start, the effect's state would put the samples off by up to
    // 0.8 N x 0.02 s / 0.3 s / 1.4 kg, about 4e-2 m/s^2.
    assert!(worst < 2.5e-7, "specific force off by {worst:e} m/s^2");
    // The force pushed the vehicle sideways: the effect's state reached the loads.
    // (measured: 42 mm in half a second)
    assert!(truth.last().unwrap().y.abs() > 0.02);
}

#[test]
fn the_closed_loop_scores_as_the_fine_integration_does() {
    let score = |rk4: Option<usize>| {
        let sim = real(30.0, rk4, false);
        let mut ctrl = sim.controller(Some("se3-tuned")).unwrap();
        let out = sim.run(ctrl.as_mut(), &mut NullObserver);
        assert!(out.completed);
        out.metrics
    };
    let fine = score(None);
    for rk4 in [5, 2, 1] {
        let m = score(Some(rk4));
        let dp = (m.pos_rmse_m / fine.pos_rmse_m - 1.0).abs();
        // Measured at 30 s: within 1.1 % (position) and 0.02 % (estimate).
        assert!(
            dp < 0.02,
            "rk4_substeps = {rk4}: pos_rmse {} against {}",
            m.pos_rmse_m,
            fine.pos_rmse_m
        );
        let (e, f) = (m.est_rmse.unwrap(), fine.est_rmse.unwrap());
        for (a, b) in [
            (e.attitude_rad, f.attitude_rad),
            (e.rates_rad_s, f.rates_rad_s),
            (e.position_m, f.position_m),
            (e.velocity_m_s, f.velocity_m_s),
        ] {
            assert!(
                (a / b - 1.0).abs() < 0.01,
                "rk4_substeps = {rk4}: est_rmse {a} against {b}"
            );
        }
    }
}

#[test]
fn rk4_substeps_must_divide_substeps() {
    let text = |rk4: &str| {
        format!(
            "name = \"t\"\nduration_s = 1.0\nsettle_s = 0.0\n[plant]\nsubsteps = 10\nrk4_substeps = {rk4}\n[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]\n"
        )
    };
    for bad in ["0", "3", "20"] {
        let e = Scenario::from_toml(&text(bad)).unwrap_err();
        assert_eq!(e.field, "plant.rk4_substeps", "{bad}: {e}");
        assert!(e.reason.contains("divide"), "{bad}: {}", e.reason);
    }
    for good in ["1", "2", "5", "10"] {
        assert!(Scenario::from_toml(&text(good)).is_ok(), "{good}");
    }
}
