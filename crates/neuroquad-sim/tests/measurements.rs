//! What the controller measures each period (`Episode::measurements`): the IMU samples of the
//! period just flown and the latest position fix with its age; empty on the idealised loop.

use neuroquad_core::controller::MAX_IMU_SAMPLES;
use neuroquad_sim::scenario::builtin;
use neuroquad_sim::Simulation;

#[test]
fn a_real_vehicle_period_carries_its_imu_samples_and_the_fix_with_its_age() {
    let mut sc = builtin("circle_wind_real").unwrap().unwrap();
    sc.duration_s = 1.0;
    sc.settle_s = 0.0;
    let sim = Simulation::new(sc).unwrap();
    let mut ctrl = sim.controller(Some("se3")).unwrap();
    let mut ep = sim.episode();
    assert!(
        ep.measurements().is_empty(),
        "nothing is measured before t = 0"
    );
    let ts = sim.params().ts;
    let mut periods = 0;
    while ep.is_running() {
        let obs = ep.observation();
        let m = *ep.measurements();
        if obs.k > 0 {
            // 500 Hz IMU, 50 Hz control: ten samples, the last at the control instant.
            assert_eq!(m.imu().len(), 10.min(MAX_IMU_SAMPLES));
            assert_eq!(m.dropped(), 0);
            let last = m.latest_imu().unwrap();
            assert!((last.t - obs.t).abs() < 1e-9, "{} vs {}", last.t, obs.t);
            assert!((m.imu()[0].t - (obs.t - ts + 0.002)).abs() < 1e-9);
            // Near hover the accelerometer reads about +g along b3 (noise, biases, wind).
            let fz = m.imu().iter().map(|s| s.specific_force.z).sum::<f64>() / 10.0;
            assert!((fz - 9.81).abs() < 1.5, "f_z = {fz}");
            // 100 Hz mocap with 10 ms latency: a new frame each period, 10-20 ms old.
            let fix = m.fix.expect("mocap delivers every period");
            assert!(fix.new);
            assert!(fix.attitude.is_some());
            assert!((0.0099..=0.0201).contains(&fix.age_s), "age {}", fix.age_s);
            assert!((fix.position - obs.state.position()).norm() < 0.05);
            periods += 1;
        }
        let cmd = ctrl
            .step_measured(ep.measurements(), &obs.state, &obs.reference, &obs.applied)
            .unwrap();
        ep.step_command(&cmd, None).unwrap();
    }
    assert_eq!(periods, 49);
}

#[test]
fn the_idealised_loop_measures_nothing() {
    let mut sc = builtin("circle_wind").unwrap().unwrap();
    sc.duration_s = 0.5;
    sc.settle_s = 0.0;
    let sim = Simulation::new(sc).unwrap();
    let mut ctrl = sim.controller(Some("se3")).unwrap();
    let mut ep = sim.episode();
    while ep.is_running() {
        assert!(ep.measurements().is_empty());
        let obs = ep.observation();
        let cmd = ctrl
            .step_measured(ep.measurements(), &obs.state, &obs.reference, &obs.applied)
            .unwrap();
        ep.step_command(&cmd, None).unwrap();
    }
}
