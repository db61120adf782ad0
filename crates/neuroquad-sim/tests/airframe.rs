//! A controller brought to an airframe: the `X` rotor layout in the plant and the mixer, and the
//! built-in `crazyflie` (RotorPy's published Crazyflie numbers) flown at 100-500 Hz by the
//! controllers as they ship, with the budget, tilt and per-step gains the core's `airframe`
//! module derives.

use nalgebra::Vector3;
use neuroquad_core::mixer::mix;
use neuroquad_core::params::{Layout, QBALL_X4};
use neuroquad_core::{NeuralSmcConfig, Params, State, Thrusts};
use neuroquad_sim::eval::run::summarise;
use neuroquad_sim::eval::summary::Summary;
use neuroquad_sim::plant::rotors::Rotors;
use neuroquad_sim::plant::PlantConfig;
use neuroquad_sim::source::{load, ScenarioSource};
use neuroquad_sim::Simulation;

/// The built-in `scenario` with `settings`, flown by `controller`.
fn fly(scenario: &str, controller: &str, settings: &[&str]) -> Summary {
    let all: Vec<String> = settings.iter().map(|s| s.to_string()).collect();
    let sc = load(&ScenarioSource::Builtin(scenario.into()), &all).unwrap();
    summarise(&Simulation::new(sc).unwrap(), controller).unwrap()
}

#[test]
fn the_x_plant_makes_the_moments_the_x_mixer_says() {
    let p = Params {
        layout: Layout::X,
        ..QBALL_X4
    };
    let rotors = Rotors::new(&p, &PlantConfig::default()).unwrap();
    let t = Thrusts([2.0, 3.0, 5.0, 7.0]);
    let loads = rotors.loads(&State::default(), &Vector3::zeros(), &t);
    let w = mix(&p, &t);
    assert!((loads.moment.x - w.roll).abs() < 1e-12, "{loads:?} {w:?}");
    assert!((loads.moment.y - w.pitch).abs() < 1e-12);
    assert!((loads.moment.z - w.yaw).abs() < 1e-12);
    assert!((loads.force.z - w.thrust).abs() < 1e-12);
    // Rotor 1 sits front-left and turns clockwise seen from above: alone it lifts the left
    // side (positive roll about b1) and the nose (negative pitch about b2) and yaws the body
    // counter-clockwise (positive about b3).
    let one = mix(&p, &Thrusts([1.0, 0.0, 0.0, 0.0]));
    assert!(one.roll > 0.0 && one.pitch < 0.0 && one.yaw > 0.0);
}

#[test]
fn flapping_in_x_tilts_the_thrust_downwind_like_plus() {
    // Hovering in a headwind along +b1: each layout's flapped force points downwind (-b1) by
    // the same amount, since every rotor sees the same air.
    let c = PlantConfig {
        flapping: true,
        flap_angle_deg: 5.0,
        ..PlantConfig::default()
    };
    let t = Thrusts::uniform(3.5);
    let wind = Vector3::new(2.0, 0.0, 0.0);
    let force = |layout| {
        let p = Params { layout, ..QBALL_X4 };
        Rotors::new(&p, &c)
            .unwrap()
            .loads(&State::default(), &wind, &t)
            .force
    };
    let (plus, x) = (force(Layout::Plus), force(Layout::X));
    assert!(plus.x > 0.0, "{plus:?}");
    assert!((plus - x).norm() < 1e-12, "{plus:?} {x:?}");
}

#[test]
fn a_layout_that_does_not_exist_is_refused_by_its_key() {
    let e = load(
        &ScenarioSource::Builtin("crazyflie".into()),
        &["airframe.layout=\"h\"".to_string()],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("airframe.layout"), "{e}");
    assert!(e.contains("\"+\" or \"x\""), "{e}");
}

#[test]
fn the_qball_flies_its_circle_in_x_as_in_plus() {
    for c in ["se3-tuned", "neural-smc-vehicle"] {
        let plus = fly("circle_wind_real", c, &["duration_s=30", "settle_s=10"]);
        let x = fly(
            "circle_wind_real",
            c,
            &["duration_s=30", "settle_s=10", "airframe.layout=\"x\""],
        );
        assert!(plus.completed && x.completed, "{c}: {:?}", x.error);
        assert!(x.pos_rmse_m < 1.5 * plus.pos_rmse_m, "{c}: {x:?}");
    }
}

#[test]
fn the_crazyflie_flies_out_of_the_box_at_100_to_500_hz() {
    // Measured on the scenario's 20 s circle: se3-tuned 3.8 mm at every rate;
    // neural-smc-vehicle 2.4 mm at 100 Hz, 2.8 mm at 200 Hz and at 500 Hz. The 500 Hz bound
    // fails if the tilt-rate feedback share is not scaled with the period (a slow oscillation)
    // or if the actuator identification replays too short a span of the lag.
    let rates = [
        ("0.01", 0.005, 0.003),
        ("0.005", 0.005, 0.0035),
        ("0.002", 0.005, 0.0035),
    ];
    for (ts, se3, neural) in rates {
        let set = format!("airframe.ts_s={ts}");
        let s = fly("crazyflie", "se3-tuned", &[&set]);
        assert!(s.completed, "se3-tuned at {ts}: {:?}", s.error);
        assert!(s.pos_rmse_m < se3, "se3-tuned at {ts}: {}", s.pos_rmse_m);
        let n = fly("crazyflie", "neural-smc-vehicle", &[&set]);
        assert!(n.completed, "neural-smc-vehicle at {ts}: {:?}", n.error);
        assert!(
            n.pos_rmse_m < neural,
            "neural-smc-vehicle at {ts}: {}",
            n.pos_rmse_m
        );
    }
}

#[test]
fn without_the_scale_law_the_neural_gains_lose_or_miss_the_crazyflie_at_500_hz() {
    // The preset's per-step contractions as tuned at 20 ms, written back over the scaled ones.
    let g = NeuralSmcConfig::vehicle().gains;
    let n = "controller.neural_smc";
    let keys = [
        "airframe.ts_s=0.002".to_string(),
        format!("{n}.k1={}", g.k1[0]),
        format!("{n}.k2={}", g.k2[0]),
        format!("{n}.k3={}", g.k3),
    ];
    let keys: Vec<&str> = keys.iter().map(String::as_str).collect();
    let unscaled = fly("crazyflie", "neural-smc-vehicle", &keys);
    // Lost, or kept upright by the bounded velocity-error feedback and metres off the circle
    // (measured: 1.29 m RMSE, 2.6 m at most), where the scaled gains fly it at millimetres.
    assert!(
        !unscaled.completed || unscaled.pos_rmse_m > 0.5,
        "{unscaled:?}"
    );
    let scaled = fly("crazyflie", "neural-smc-vehicle", &["airframe.ts_s=0.002"]);
    assert!(scaled.completed && scaled.pos_rmse_m < 0.005, "{scaled:?}");
}
