//! `neural-smc-vehicle`: the paper's law with the options that fly the real vehicle.
//! Each option, turned off alone (`[controller.neural_smc]` over the preset), changes the
//! flight in the direction `docs/src/design/neural-smc-vehicle.md` documents, on shortened
//! `_real` scenarios; the speed terms and the lap learner make the fast repeated circle's laps
//! better.

use neuroquad_sim::eval::run::summarise;
use neuroquad_sim::eval::summary::Summary;
use neuroquad_sim::source::{load, ScenarioSource};
use neuroquad_sim::Simulation;

const VEHICLE: &str = "neural-smc-vehicle";

/// `scenario` cut to `duration_s` (events after the end dropped) with `settings`, flown by
/// `controller`.
fn fly(scenario: &str, duration_s: f64, controller: &str, settings: &[&str]) -> Summary {
    summarise(&cut(scenario, duration_s, settings), controller).unwrap()
}

/// The built-in `scenario` with `settings`, cut to `duration_s` (events after the end
/// dropped, scoring from at most half-way).
fn cut(scenario: &str, duration_s: f64, settings: &[&str]) -> Simulation {
    let all: Vec<String> = settings.iter().map(|s| s.to_string()).collect();
    let mut sc = load(&ScenarioSource::Builtin(scenario.into()), &all).unwrap();
    sc.duration_s = duration_s;
    sc.settle_s = sc.settle_s.min(duration_s / 2.0);
    sc.events.retain(|e| e.t_s < sc.duration_s);
    Simulation::new(sc).unwrap()
}

/// 40 s of `circle_wind_real` (30 s scored) flown by the vehicle preset with `settings`.
fn circle(settings: &[&str]) -> Summary {
    fly("circle_wind_real", 40.0, VEHICLE, settings)
}

fn step(s: &Summary) -> f64 {
    assert!(s.completed, "{:?}", s.error);
    s.thrust_step_mean_n
}

#[test]
fn the_vehicle_preset_flies_the_real_circle_the_paper_law_does_not() {
    let v = circle(&[]);
    assert!(v.completed, "{:?}", v.error);
    assert!(
        v.pos_rmse_m < 0.015 && v.thrust_step_mean_n < 0.10,
        "rmse {} step {}",
        v.pos_rmse_m,
        v.thrust_step_mean_n
    );
    let paper = fly("circle_wind_real", 40.0, "neural-smc", &[]);
    assert!(!paper.completed, "neural-smc flew the real vehicle");
}

#[test]
fn each_vehicle_option_changes_the_flight_in_its_documented_direction() {
    let n = |k: &str| format!("controller.neural_smc.{k}");
    let preset = step(&circle(&[]));
    // Delay compensation: without it the law acts on a state one period old and the attitude
    // loop rings (mean thrust step about 10x).
    let no_delay = step(&circle(&[&n("delay_compensation.enabled=false")]));
    assert!(no_delay > 5.0 * preset, "{no_delay} vs {preset}");
    // Reaching laws: the one-step reach passes more of the noise into the commands (1.3x
    // the thrust step against the preset's Λ = 0.22).
    let one_step = circle(&[&n("reaching.rot=0")]);
    assert!(
        step(&one_step) > 1.15 * preset,
        "{} vs {preset}",
        step(&one_step)
    );
    // The rate neurons' EKF tuned to the gyro noise: the default (Q = 10, R = 1) copies the
    // noise into the moments (about 1.3x the thrust step).
    let noisy_ekf = step(&circle(&[
        &n("rate_training.q=10"),
        &n("rate_training.r=1"),
    ]));
    assert!(noisy_ekf > 1.15 * preset, "{noisy_ekf} vs {preset}");
    // Lag compensation (gain 2.7 at the preset's share 0.87, tau = 0.05 s) costs no rotor
    // work nominally (0.040 N off against 0.038 N on) ...
    let no_lag = step(&circle(&[&n("lag_compensation.enabled=false")]));
    assert!(no_lag > 0.9 * preset, "{no_lag} vs {preset}");
    // ... and what it buys is margin: believing no delay and the lag 40 % short (two periods
    // of phase short), the vehicle is lost without it (at 8 s) and flies with it. (The margins
    // below are measured without the actuator identification, which corrects that belief
    // within a second.)
    let short = "controller.model.delay_steps=0";
    let lag_short = "controller.model.actuator_time_constant_s=0.03";
    let circle = |s: &[&str]| {
        let mut all = vec!["controller.neural_smc.actuator_id.enabled=false"];
        all.extend_from_slice(s);
        circle(&all)
    };
    assert!(circle(&[short]).completed);
    assert!(circle(&[short, lag_short]).completed);
    assert!(!circle(&[short, lag_short, &n("lag_compensation.enabled=false")]).completed);
    // The rate observer and the slow rate-neuron EKF (Q = R / 1000): believing no delay, the
    // gyro read directly rings (thrust steps about 25x), and so do rate weights free to follow
    // each step's error (Q = R / 10: about 1.3x).
    let observed = step(&circle(&[short]));
    let gyro = step(&circle(&[short, &n("rate_observer.gain=1")]));
    assert!(gyro > 4.0 * observed, "{gyro} vs {observed}");
    // (Measured without incremental_moments, believing the true delay: with it the IMU, not
    // the rate weights, gives the moments their disturbance part, and the rate neurons' Q
    // changes nothing; without it and believing no delay the vehicle is lost either way.
    // Measured: 1.40x the thrust step.)
    let im_off = n("incremental_moments.enabled=false");
    let slow_weights = step(&circle(&[&im_off]));
    let fast_weights = step(&circle(&[&im_off, &n("rate_training.q=6e-6")]));
    assert!(
        fast_weights > 1.3 * slow_weights,
        "{fast_weights} vs {slow_weights}"
    );
    assert_eq!(
        step(&circle(&[short, &n("rate_training.q=6e-6")])),
        observed
    );
    // The climb-rate reaching law: believing no delay, lost without it.
    assert!(!circle(&[short, &n("reaching.climb=0")]).completed);
    // Training on the commanded thrust, which the lag and the delay make wrong by up to a
    // period's change, loses the vehicle (imu_disturbance, which needs the delivered thrust,
    // off with it).
    assert!(
        !circle(&[
            &n("train_on_delivered.enabled=false"),
            &n("imu_disturbance.enabled=false"),
            &n("incremental_moments.enabled=false")
        ])
        .completed
    );
}

/// `circle_fast` in full (ten laps of 3.6 s at 2.6 m/s, Cd 0.1, flapping) by `controller`.
fn fast(controller: &str, settings: &[&str]) -> Summary {
    fly("circle_fast", 41.02, controller, settings)
}

const NO_REPEAT: &str = "controller.neural_smc.lap_learner.enabled=false";

fn last(s: &Summary) -> f64 {
    *s.lap_rmse_m.last().unwrap()
}

fn first(s: &Summary) -> f64 {
    s.lap_rmse_m[0]
}

#[test]
fn the_speed_terms_learn_the_fast_circle_and_the_paper_law_repeats_its_error() {
    // Without the lap learner, to see the identifier's part alone.
    let with = fast(VEHICLE, &[NO_REPEAT]);
    let without = fast(
        VEHICLE,
        &[NO_REPEAT, "controller.neural_smc.speed_terms.enabled=false"],
    );
    let paper = fast("neural-smc", &[NO_REPEAT]);
    assert_eq!(with.lap_rmse_m.len(), 10);
    // With the speed terms every lap is over 6.5x better than without them (6.8x measured).
    assert!(
        last(&without) > 6.5 * last(&with),
        "{} vs {}",
        last(&without),
        last(&with)
    );
    // Neither the paper's law nor the preset without speed terms improves lap to lap (within
    // 5 %): their error is the unlearned drag and flapping, the same every lap.
    for s in [&paper, &without] {
        assert!(last(s) > 0.95 * first(s), "{:?}", s.lap_rmse_m);
    }
    // With them, no lap is worse than the first, and the laps stay alike: what is left
    // repeats (last / first 0.94 measured).
    assert!(
        with.lap_rmse_m.iter().all(|l| *l <= first(&with) * 1.02),
        "{:?}",
        with.lap_rmse_m
    );
    assert!(last(&with) > 0.85 * first(&with), "{:?}", with.lap_rmse_m);
}

#[test]
fn the_lap_learner_removes_the_error_that_repeats_lap_by_lap() {
    // circle_fast tells the neural family its lap (lap_learner.period_s = 3.6).
    let on = fast(VEHICLE, &[]);
    let off = fast(VEHICLE, &[NO_REPEAT]);
    // Measured: 4.16 -> 1.26 mm (0.30) on.
    assert!(last(&on) < 0.33 * first(&on), "{:?}", on.lap_rmse_m);
    assert!(
        last(&on) < 0.25 * last(&off),
        "{} vs {}",
        last(&on),
        last(&off)
    );
    // It learns lap after lap: each of the first four laps better than the one before
    // (measured: by 39, 26, 17 and 10 %).
    assert!(
        on.lap_rmse_m.windows(2).take(4).all(|w| w[1] < 0.92 * w[0]),
        "{:?}",
        on.lap_rmse_m
    );
    // Against the tuned baseline on the last lap (target >= 2x; measured 24x) ...
    let se3 = fast("se3-tuned", &[]);
    assert!(
        last(&se3) > 20.0 * last(&on),
        "{} vs {}",
        last(&se3),
        last(&on)
    );
    // ... and against it carrying the same learner (measured 21 -> 3.6 mm, 0.17: it learns
    // too, slower; 2.8x behind the default).
    let se3_rep = fast(
        "se3-tuned",
        &[
            "controller.se3_tuned.lap_learner.enabled=true",
            "controller.se3_tuned.lap_learner.period_s=3.6",
        ],
    );
    assert!(
        last(&se3_rep) < 0.25 * first(&se3_rep),
        "{:?}",
        se3_rep.lap_rmse_m
    );
    assert!(
        last(&se3_rep) > 2.5 * last(&on),
        "{} vs {}",
        last(&se3_rep),
        last(&on)
    );
    // The learner moves only the reference: the rotors work as hard as without it (measured
    // 0.00342 against 0.00334 N per step).
    assert!(
        on.thrust_step_mean_n < 1.1 * off.thrust_step_mean_n,
        "{} vs {}",
        on.thrust_step_mean_n,
        off.thrust_step_mean_n
    );
}

/// The vehicle preset's actuator identification (`actuator_id`): it flies the joint corners of
/// a wrong belief that lose the vehicle or make it ring without it, and leaves the flight with
/// the true belief as it was.
#[test]
fn actuator_identification_flies_the_wrong_belief_corners() {
    let model = |tau: f64, d: usize| {
        [
            format!("controller.model.actuator_time_constant_s={tau}"),
            format!("controller.model.delay_steps={d}"),
        ]
    };
    let off = "controller.neural_smc.actuator_id.enabled=false";
    // The true belief (0.05 s, one period): the true model explains the rates best, the
    // belief stays, the flight is the same.
    let truth = circle(&[]);
    let truth_off = circle(&[off]);
    assert_eq!(truth.pos_rmse_m, truth_off.pos_rmse_m);
    assert_eq!(step(&truth), step(&truth_off));
    // Believing the lag 40 % short and no delay: two periods of phase short. Without
    // identification the preset rings: its rotor commands swing over 0.5-6.5 N, 13 times the
    // rotor work of 90 s with it (0.43 against 0.033 N a step; the bounded velocity-error
    // feedback keeps the position error near, 7.2 against 6.7 mm); with it the belief moves
    // within a second and the flight is close to the true belief's.
    let [tau, d] = model(0.03, 0);
    let ringing = fly("circle_wind_real", 90.0, VEHICLE, &[&tau, &d, off]);
    let identified = fly("circle_wind_real", 90.0, VEHICLE, &[&tau, &d]);
    assert!(
        step(&ringing) > 10.0 * step(&identified) && ringing.pos_rmse_m > identified.pos_rmse_m,
        "{} N {} m vs {} N {} m",
        step(&ringing),
        ringing.pos_rmse_m,
        step(&identified),
        identified.pos_rmse_m
    );
    let on = circle(&[&tau, &d]);
    assert!(
        on.pos_rmse_m < 1.2 * truth.pos_rmse_m && step(&on) < 1.1 * step(&truth),
        "{} {} vs {} {}",
        on.pos_rmse_m,
        step(&on),
        truth.pos_rmse_m,
        step(&truth)
    );
    // Believing it 40 % long and two periods: the over-inverted lag rings at 0.82 N per step
    // without identification, 0.107 N with it (and 11.9 mm instead of 18.3 mm).
    let [tau, d] = model(0.07, 2);
    let on = circle(&[&tau, &d]);
    let without = circle(&[&tau, &d, off]);
    assert!(
        step(&on) < 0.12 && step(&without) > 5.0 * step(&on),
        "{} vs {}",
        step(&on),
        step(&without)
    );
    assert!(
        on.pos_rmse_m < without.pos_rmse_m && on.pos_rmse_m < 0.015,
        "{} vs {}",
        on.pos_rmse_m,
        without.pos_rmse_m
    );
}

#[test]
fn actuator_identification_keeps_a_true_belief_in_a_quiet_flight() {
    // The ideal rossler (no lag, no delay, no noise, believed so): every candidate's cost is
    // tiny and their ratios are noise; with a relative switching test alone the preset chose a
    // period of delay that is not there at 194 s (0.18 N thrust jumps). The absolute floor
    // keeps the belief: the flight is the same with and without identification.
    let on = fly("rossler", 400.0, VEHICLE, &[]);
    let off = fly(
        "rossler",
        400.0,
        VEHICLE,
        &["controller.neural_smc.actuator_id.enabled=false"],
    );
    assert!(on.completed && off.completed);
    assert_eq!(on.thrust_step_mean_n, off.thrust_step_mean_n);
    assert_eq!(on.pos_rmse_m, off.pos_rmse_m);
}

#[test]
fn the_telemetry_shows_the_chosen_actuator_model_and_the_lap_correction() {
    use neuroquad_sim::eval::recorded::record;
    let telemetry = |scenario: &str, duration_s: f64, settings: &[&str]| {
        let sim = cut(scenario, duration_s, settings);
        let mut c = sim.controller(Some(VEHICLE)).unwrap();
        record(&sim, c.as_mut()).table
    };
    // Believing 0.03 s and no delay (truth 0.05 s, one period): the belief starts there and
    // moves to the candidate (0.051 s, 1) within a second.
    let t = telemetry(
        "circle_wind_real",
        5.0,
        &[
            "controller.model.actuator_time_constant_s=0.03",
            "controller.model.delay_steps=0",
        ],
    );
    let tau = t.column("act_tau_s").unwrap();
    let delay = t.column("act_delay").unwrap();
    assert_eq!((tau[0], delay[0]), (0.03, 0.0));
    let last = tau.len() - 1;
    assert!(
        (tau[last] - 0.051).abs() < 1e-9 && delay[last] == 1.0,
        "{} {}",
        tau[last],
        delay[last]
    );
    let switched = delay.iter().position(|d| *d == 1.0).unwrap();
    assert!(switched as f64 * 0.02 < 1.0, "switched at step {switched}");
    // circle_fast: the lap learner's shift grows from zero to the size of the error it
    // removes (millimetres); without it the column is zero.
    let rep = |sets: &[&str]| {
        let t = telemetry("circle_fast", 41.02, sets);
        let x = t.column("lap_x").unwrap();
        let y = t.column("lap_y").unwrap();
        x.iter()
            .zip(&y)
            .map(|(a, b)| a.hypot(*b))
            .collect::<Vec<_>>()
    };
    let on = rep(&[]);
    assert_eq!(on[0], 0.0);
    let peak = on.iter().cloned().fold(0.0, f64::max);
    assert!(peak > 1e-3 && peak < 2e-2, "{peak}");
    assert!(rep(&[NO_REPEAT]).iter().all(|v| *v == 0.0));
}
