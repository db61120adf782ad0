//! A zero written to a file is `0.0`, never `-0.0`. The arithmetic gives zeros of either sign
//! on a still, noise-free flight (an Euler angle `asin(-r31)` of an exact `r31 = +0`, a sum
//! that starts from `-0.0`, the additive identity), and the sign of a zero is no fact about the
//! flight: the CSV writer writes every zero as `0.0` (`eval::number`).

use neuroquad_sim::eval::record::Recorder;
use neuroquad_sim::{Scenario, Simulation};

/// A realistic hover (motor lag and delay, mocap and IMU through the EKF) with every sensor
/// noise and bias scaled to zero, in still air.
const HOVER_REAL_QUIET: &str = r#"
name = "hover_real_quiet"
duration_s = 4.0
settle_s = 0.0
[plant]
substeps = 10
rk4_substeps = 1
drag = false
flapping = false
[actuators]
time_constant_s = 0.05
delay_steps = 1
[sensors]
noise_scale = 0.0
[sensors.imu]
rate_hz = 500.0
[sensors.position]
rate_hz = 100.0
latency_s = 0.010
[sensors.attitude]
source = "mocap"
[estimator]
kind = "ekf-horizon"
[trajectory.path]
kind = "hover"
position_m = [0.0, 0.0, 1.0]
"#;

#[test]
fn a_quiet_realistic_hover_writes_no_negative_zero() {
    let sim = Simulation::new(Scenario::from_toml(HOVER_REAL_QUIET).unwrap()).unwrap();
    let mut ctrl = sim.controller(None).unwrap();
    let mut rec = Recorder::new(Some(Vec::new()), Some(1000));
    assert!(sim.run(ctrl.as_mut(), &mut rec).completed);
    let done = rec.finish().unwrap();
    let fig = done.figure_data.unwrap();
    let csv = String::from_utf8(done.csv.unwrap()).unwrap();
    let names: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    // Not vacuous: in memory the estimate's pitch is -0.0 where the truth's is +0.0.
    let (est, truth) = (fig.col("est_theta").unwrap(), fig.col("theta").unwrap());
    assert!(
        est.iter()
            .zip(truth)
            .any(|(e, t)| *e == 0.0 && e.is_sign_negative() && t.is_sign_positive()),
        "the quiet hover no longer gives est_theta = -0.0: pick a flight that does"
    );
    let mut zeros = 0;
    for (row, line) in csv.lines().skip(1).enumerate() {
        for (name, cell) in names.iter().zip(line.split(',')) {
            let v: f64 = cell.parse().unwrap();
            if v == 0.0 {
                zeros += 1;
                assert_eq!(cell, "0.0", "{name} row {row}");
            }
        }
    }
    assert!(zeros > 1000, "{zeros} zeros written");
}
