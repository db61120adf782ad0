//! `nq_sim_*`: loading errors name the key, an ended episode refuses to step, bad thrusts are
//! refused, a reset replays the same episode.

use core::ffi::{c_char, CStr};
use core::ptr::{null, null_mut};
use neuroquad_ffi::sim::*;
use neuroquad_ffi::types::*;
use neuroquad_ffi::NqStatus;
use std::ffi::CString;

fn load(source: NqScenarioSource, text: &str, settings: &[&str]) -> (NqStatus, *mut NqSim, String) {
    let t = CString::new(text).unwrap();
    let owned: Vec<CString> = settings.iter().map(|s| CString::new(*s).unwrap()).collect();
    let ptrs: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
    let mut h = null_mut();
    let mut err = [0 as c_char; 256];
    let s = unsafe {
        nq_sim_new(
            source as u32,
            t.as_ptr(),
            ptrs.as_ptr(),
            ptrs.len(),
            &mut h,
            err.as_mut_ptr(),
            err.len(),
        )
    };
    let msg = unsafe { CStr::from_ptr(err.as_ptr()) }
        .to_string_lossy()
        .into_owned();
    (s, h, msg)
}

#[test]
fn loading_errors_name_what_to_fix() {
    let (s, h, msg) = load(NqScenarioSource::Builtin, "circle_wind", &["plant.cdd=0.1"]);
    assert_eq!(s, NqStatus::Scenario);
    assert!(h.is_null());
    assert!(msg.contains("plant.cdd"), "{msg}");
    let (s, _, msg) = load(NqScenarioSource::Builtin, "nope", &[]);
    assert_eq!(s, NqStatus::Scenario);
    assert!(msg.contains("rossler"), "{msg}");
    let (s, _, msg) = load(NqScenarioSource::Toml, "name = ", &[]);
    assert_eq!(s, NqStatus::Scenario, "{msg}");
    let (s, _, _) = load(NqScenarioSource::File, "/nonexistent/scenario.toml", &[]);
    assert_eq!(s, NqStatus::Scenario);
    let t = CString::new("rossler").unwrap();
    let mut h = null_mut();
    unsafe {
        assert_eq!(
            nq_sim_new(7, t.as_ptr(), null(), 0, &mut h, null_mut(), 0),
            NqStatus::InvalidInput
        );
        assert_eq!(
            nq_sim_new(1, null(), null(), 0, &mut h, null_mut(), 0),
            NqStatus::NullPointer
        );
        assert_eq!(
            nq_sim_new(1, t.as_ptr(), null(), 1, &mut h, null_mut(), 0),
            NqStatus::NullPointer
        );
        assert_eq!(
            nq_sim_new(1, t.as_ptr(), null(), 0, null_mut(), null_mut(), 0),
            NqStatus::NullPointer
        );
        let bad = [0xffu8, 0];
        let s = nq_sim_new(1, bad.as_ptr().cast(), null(), 0, &mut h, null_mut(), 0);
        assert_eq!(s, NqStatus::InvalidString);
        // A message longer than the buffer is truncated, NUL-terminated.
        let mut tiny = [1 as c_char; 8];
        let n = CString::new("nope").unwrap();
        assert_eq!(
            nq_sim_new(1, n.as_ptr(), null(), 0, &mut h, tiny.as_mut_ptr(), 8),
            NqStatus::Scenario
        );
        assert_eq!(CStr::from_ptr(tiny.as_ptr()).to_bytes().len(), 7);
    }
}

fn run_hover(h: *mut NqSim) -> Vec<NqTransition> {
    let hover = NqThrusts { thrust: [3.5; 4] };
    let mut out = Vec::new();
    loop {
        let mut tr = NqTransition::default();
        match unsafe { nq_sim_step(h, &hover, &mut tr) } {
            NqStatus::Ok => out.push(tr),
            NqStatus::Ended => return out,
            s => panic!("{s:?}"),
        }
    }
}

#[test]
fn an_ended_episode_refuses_and_a_reset_replays_it() {
    let (s, h, msg) = load(
        NqScenarioSource::Auto,
        "circle_wind",
        &["duration_s=2", "settle_s=1"],
    );
    assert_eq!(s, NqStatus::Ok, "{msg}");
    let mut steps = 0;
    assert_eq!(unsafe { nq_sim_steps(h, &mut steps) }, NqStatus::Ok);
    assert_eq!(steps, 100);
    let mut seed = 0;
    assert_eq!(unsafe { nq_sim_seed(h, &mut seed) }, NqStatus::Ok);
    let first = run_hover(h);
    assert_eq!(first.len(), 100);
    assert_eq!(first.last().unwrap().status, NqSimStatus::Completed as u32);
    let mut o = NqObservation::default();
    assert_eq!(unsafe { nq_sim_observe(h, &mut o) }, NqStatus::Ok);
    assert_eq!((o.k, o.status), (100, NqSimStatus::Completed as u32));
    unsafe { assert_eq!(nq_sim_reset(h, seed), NqStatus::Ok) };
    assert_eq!(run_hover(h), first, "same seed, same episode");
    unsafe { assert_eq!(nq_sim_reset(h, seed + 1), NqStatus::Ok) };
    assert_ne!(run_hover(h), first, "another seed, another turbulence draw");
    unsafe { nq_sim_free(h) };
}

#[test]
fn bad_thrusts_are_refused_and_the_true_state_is_not_the_measured_one() {
    let (s, h, msg) = load(
        NqScenarioSource::Builtin,
        "rossler",
        &["sensors.position_std_m=0.01"],
    );
    assert_eq!(s, NqStatus::Ok, "{msg}");
    let nan = NqThrusts {
        thrust: [3.5, f64::NAN, 3.5, 3.5],
    };
    unsafe {
        assert_eq!(nq_sim_step(h, &nan, null_mut()), NqStatus::NonFiniteInput);
        assert_eq!(nq_sim_step(h, null(), null_mut()), NqStatus::NullPointer);
        assert_eq!(
            nq_sim_step(null_mut(), &nan, null_mut()),
            NqStatus::NullPointer
        );
        let mut o = NqObservation::default();
        let mut truth = NqState::default();
        assert_eq!(nq_sim_observe(h, &mut o), NqStatus::Ok);
        assert_eq!(nq_sim_true_state(h, &mut truth), NqStatus::Ok);
        assert_eq!(o.k, 0, "the refused step was not flown");
        assert_ne!(o.state.x, truth.x, "position noise is on");
        assert_eq!(o.state.phi, truth.phi, "attitude noise is off");
        // A caller's abort ends the episode with its reason.
        let reason = CString::new("controller refused").unwrap();
        assert_eq!(nq_sim_abort(h, reason.as_ptr()), NqStatus::Ok);
        let mut st = 0;
        assert_eq!(nq_sim_status(h, &mut st), NqStatus::Ok);
        assert_eq!(st, NqSimStatus::Failed as u32);
        let mut buf = [0 as c_char; 64];
        assert_eq!(nq_sim_error(h, buf.as_mut_ptr(), buf.len()), NqStatus::Ok);
        assert_eq!(
            CStr::from_ptr(buf.as_ptr()).to_str().unwrap(),
            "controller refused"
        );
        let hover = NqThrusts { thrust: [3.5; 4] };
        assert_eq!(nq_sim_step(h, &hover, null_mut()), NqStatus::Ended);
        nq_sim_free(h);
        nq_sim_free(null_mut());
    }
}

#[test]
fn transitions_follow_the_thrust_chain_and_readings_are_the_sensors() {
    // No simulated sensor: the readings are empty, every flag 0.
    let (s, h, msg) = load(NqScenarioSource::Builtin, "rossler", &[]);
    assert_eq!(s, NqStatus::Ok, "{msg}");
    let mut r = NqReadings {
        has_imu: 7,
        ..NqReadings::default()
    };
    assert_eq!(unsafe { nq_sim_readings(h, &mut r) }, NqStatus::Ok);
    assert_eq!(r, NqReadings::default());
    unsafe { nq_sim_free(h) };

    // circle_wind_real: 0.05 s rotor lag, one period of delay, 500 Hz IMU, 100 Hz mocap with
    // 10 ms latency and attitude fixes.
    let (s, h, msg) = load(
        NqScenarioSource::Builtin,
        "circle_wind_real",
        &["duration_s=1", "settle_s=0"],
    );
    assert_eq!(s, NqStatus::Ok, "{msg}");
    let (ts, tau) = (0.02, 0.05);
    let a = f64::exp(-ts / tau);
    let mut prev: Option<NqTransition> = None;
    let mut accel_error = Vec::new();
    for k in 0..20u64 {
        let mut o = NqObservation::default();
        let mut r = NqReadings::default();
        let mut truth = NqState::default();
        unsafe {
            assert_eq!(nq_sim_observe(h, &mut o), NqStatus::Ok);
            assert_eq!(nq_sim_readings(h, &mut r), NqStatus::Ok);
            assert_eq!(nq_sim_true_state(h, &mut truth), NqStatus::Ok);
        }
        // A negative thrust on rotor 4 every other step: the flight software clamps it.
        let mut t = NqThrusts { thrust: [3.5; 4] };
        if k % 2 == 1 {
            t.thrust[3] = -1.0;
        }
        let mut tr = NqTransition::default();
        assert_eq!(unsafe { nq_sim_step(h, &t, &mut tr) }, NqStatus::Ok);
        assert_eq!(tr.requested, t);
        assert_eq!(tr.sent.thrust[3], if k % 2 == 1 { 0.0 } else { 3.5 });
        assert_eq!(
            tr.saturated,
            (k % 2) as u8,
            "a clamped request is saturation"
        );
        if let Some(p) = prev {
            // The observation reports what was sent, not what the rotors deliver.
            assert_eq!(o.applied, p.sent);
            // One period of transport delay: the motors get last period's command...
            assert_eq!(tr.command, p.sent, "k = {k}");
            // ... and the rotors follow it with the first-order lag, exactly.
            for i in 0..4 {
                let want = p.command.thrust[i] + (p.delivered.thrust[i] - p.command.thrust[i]) * a;
                assert!((tr.delivered.thrust[i] - want).abs() < 1e-12, "k = {k}");
            }
        }
        prev = Some(tr);

        assert_eq!(r.has_position_sensor, 1);
        if k == 0 {
            // Nothing was sampled before t = 0.
            assert_eq!((r.has_imu, r.has_fix, r.arrivals), (0, 0, 0));
        } else {
            // The IMU sample of the control instant: specific force along b3 is the thrust
            // delivered at t_k over the true mass, plus the accelerometer's turn-on bias
            // (20 mg 1-sigma, constant here) and its white noise (0.03-0.04 m/s^2 with drag and
            // flapping).
            assert_eq!(r.has_imu, 1);
            assert!((r.imu.t - o.t).abs() < 1e-12, "{} vs {}", r.imu.t, o.t);
            let thrust: f64 = tr.delivered.thrust.iter().sum();
            accel_error.push(r.imu.accel[2] - thrust / tr.mass);
            // 100 Hz frames at a 50 Hz control rate, 10 ms old on arrival, with attitude.
            assert_eq!((r.has_fix, r.fix.has_attitude), (1, 1));
            // (The first period delivers only the frame taken at 10 ms: none is taken at 0.)
            assert_eq!(r.arrivals, if k == 1 { 1 } else { 2 }, "k = {k}");
            let age = r.fix.t_arrived - r.fix.t_valid;
            assert!((0.010 - 1e-9..0.012).contains(&age), "{age}");
            assert!(r.fix.t_arrived <= o.t + 1e-12);
            let q = r.fix.attitude;
            let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
            assert!((n - 1.0).abs() < 1e-12);
            // The true position at the frame's instant, back from t_k along the velocity.
            let x: neuroquad_core::State = truth.into();
            let rot = neuroquad_core::model::rotation_body_to_inertial(x.phi, x.theta, x.psi);
            let then = x.position() - rot * x.velocity_body() * (o.t - r.fix.t_valid);
            let d = (then - nalgebra::Vector3::from(r.fix.position)).norm();
            assert!(d < 0.006, "mocap 1 mm per axis: {d} m off");
        }
    }
    // The rotor-4 dips move the thrust by up to 0.8 m/s^2 per step; the accelerometer follows
    // them, offset by one bias.
    let lo = accel_error.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = accel_error
        .iter()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(hi - lo < 0.25, "{accel_error:?}");
    assert!(lo.abs() < 0.8 && hi.abs() < 0.8, "{accel_error:?}");
    unsafe { nq_sim_free(h) };
}
