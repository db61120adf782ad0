//! `nq_estimator_*`: the estimator through the ABI gives the core's numbers bit for bit for
//! both history lengths, and every refusal is the documented status with the filter unchanged.

use core::ffi::c_void;
use core::ptr::{null, null_mut};
use nalgebra::{UnitQuaternion, Vector3};
use neuroquad_core::estimator::{
    AttitudeMeasurement, Estimator, EstimatorConfig, ImuSample, Init, PositionMeasurement,
};
use neuroquad_core::state::State;
use neuroquad_ffi::estimator::*;
use neuroquad_ffi::types::NqState;
use neuroquad_ffi::NqStatus;

/// Context memory for `history` (8-byte aligned).
fn memory(history: u32) -> Vec<u64> {
    vec![0; nq_estimator_size(history) / 8 + 1]
}

fn config() -> NqEstimatorConfig {
    let mut c = NqEstimatorConfig::from(EstimatorConfig::default());
    assert_eq!(unsafe { nq_estimator_config_default(&mut c) }, NqStatus::Ok);
    c
}

fn start() -> (NqEstimatorInit, Init) {
    let s = State::at_rest(Vector3::new(0.5, -0.2, 1.0), 0.3);
    let init = Init::new(s);
    (
        NqEstimatorInit {
            state: s.into(),
            gyro_bias: [0.0; 3],
            accel_bias: [0.0; 3],
            std: init.std.into(),
        },
        init,
    )
}

fn new_ctx(mem: &mut [u64], history: u32) -> *mut NqEstimator {
    let (init, _) = start();
    let c = config();
    let p: *mut c_void = mem.as_mut_ptr().cast();
    assert_eq!(
        unsafe { nq_estimator_init(p, mem.len() * 8, history, &c, &init) },
        NqStatus::Ok
    );
    p.cast()
}

/// A turning, climbing motion's IMU sample at step `k` (500 Hz).
fn sample(k: usize) -> NqImuSample {
    let t = k as f64 * 0.002;
    NqImuSample {
        gyro: [0.2 * (1.3 * t).sin(), -0.1 * (0.7 * t).cos(), 0.3],
        accel: [0.4 * (0.9 * t).sin(), 0.2, 10.0 + 0.5 * (2.0 * t).sin()],
        dt: 0.002,
    }
}

fn same<const N: usize>(history: u32) {
    let mut mem = memory(history);
    let ctx = new_ctx(&mut mem, history);
    let (_, init) = start();
    let mut core = Estimator::<N>::new(EstimatorConfig::default(), &init).unwrap();
    assert_eq!(unsafe { nq_estimator_history(ctx) }, history);
    for k in 1..=400 {
        let s = sample(k);
        assert_eq!(unsafe { nq_estimator_propagate(ctx, &s) }, NqStatus::Ok);
        core.propagate(&ImuSample {
            gyro: s.gyro.into(),
            accel: s.accel.into(),
            dt: s.dt,
        })
        .unwrap();
        if k % 10 == 0 {
            // A position fix 10 samples (20 ms) old, an attitude fix 4 samples old.
            let m = NqPositionMeasurement {
                position: [0.5 + 1e-3 * k as f64, -0.2, 1.0],
                std: [0.01; 3],
                latency_s: 0.02,
            };
            let mut rep = NqUpdateReport::default();
            assert_eq!(
                unsafe { nq_estimator_update_position(ctx, &m, &mut rep) },
                NqStatus::Ok
            );
            let want = core
                .update_position(&PositionMeasurement {
                    position: m.position.into(),
                    std: m.std.into(),
                    latency_s: m.latency_s,
                })
                .unwrap();
            assert_eq!(
                (rep.nis.to_bits(), rep.replayed as usize),
                (want.nis.to_bits(), want.replayed)
            );
            let q = UnitQuaternion::from_euler_angles(0.01, -0.02, 0.3 + 0.0006 * k as f64);
            let a = NqAttitudeMeasurement {
                quaternion: [q.w, q.i, q.j, q.k],
                std: 0.01,
                latency_s: 0.008,
            };
            assert_eq!(
                unsafe { nq_estimator_update_attitude(ctx, &a, null_mut()) },
                NqStatus::Ok
            );
            core.update_attitude(&AttitudeMeasurement {
                attitude: q,
                std: 0.01,
                latency_s: 0.008,
            })
            .unwrap();
        }
    }
    let mut x = NqState::default();
    assert_eq!(unsafe { nq_estimator_state(ctx, &mut x) }, NqStatus::Ok);
    assert_eq!(x, NqState::from(core.state()));
    let mut sd = NqEstimatorStd::default();
    assert_eq!(unsafe { nq_estimator_std(ctx, &mut sd) }, NqStatus::Ok);
    assert_eq!(sd.position, <[f64; 3]>::from(core.std().position));
    let (mut lat, mut t) = (0.0, 0.0);
    assert_eq!(
        unsafe { nq_estimator_max_latency(ctx, &mut lat) },
        NqStatus::Ok
    );
    assert_eq!(unsafe { nq_estimator_time(ctx, &mut t) }, NqStatus::Ok);
    assert_eq!((lat, t), (core.max_latency(), core.time()));
    // The history covers (N - 1) intervals once full.
    assert!((lat - (N - 1) as f64 * 0.002).abs() < 1e-12, "{lat}");
}

#[test]
fn both_histories_give_the_cores_numbers() {
    same::<16>(NQ_ESTIMATOR_HISTORY_SMALL);
    same::<64>(NQ_ESTIMATOR_HISTORY_DEFAULT);
}

#[test]
fn sizes_follow_the_history() {
    let (small, large) = (nq_estimator_size(16), nq_estimator_size(64));
    // About 2.1 kB per instant, as the core documents.
    let per = (large - small) as f64 / 48.0;
    assert!((2000.0..2200.0).contains(&per), "{per}");
    assert!(small <= NQ_ESTIMATOR_SMALL_CONTEXT_MAX, "{small}");
    assert!(large <= NQ_ESTIMATOR_DEFAULT_CONTEXT_MAX, "{large}");
    assert_eq!(nq_estimator_size(32), 0);
    assert_eq!(nq_estimator_align(16), 8);
    assert_eq!(nq_estimator_align(3), 0);
}

#[test]
fn bad_memory_and_configuration_are_refused() {
    let (init, _) = start();
    let c = config();
    let mut mem = memory(16);
    let p: *mut c_void = mem.as_mut_ptr().cast();
    let n = nq_estimator_size(16);
    unsafe {
        assert_eq!(
            nq_estimator_init(p, n, 32, &c, &init),
            NqStatus::UnsupportedHistory
        );
        assert_eq!(
            nq_estimator_init(p, n - 8, 16, &c, &init),
            NqStatus::BufferTooSmall
        );
        assert_eq!(
            nq_estimator_init(p, n, 64, &c, &init),
            NqStatus::BufferTooSmall
        );
        let odd = p.cast::<u8>().add(4).cast::<c_void>();
        assert_eq!(
            nq_estimator_init(odd, n, 16, &c, &init),
            NqStatus::Misaligned
        );
        assert_eq!(
            nq_estimator_init(null_mut(), n, 16, &c, &init),
            NqStatus::NullPointer
        );
        assert_eq!(
            nq_estimator_init(p, n, 16, null(), &init),
            NqStatus::NullPointer
        );
        let mut bad = c;
        bad.gyro_noise_density = 0.0;
        assert_eq!(
            nq_estimator_init(p, n, 16, &bad, &init),
            NqStatus::InvalidConfig
        );
        bad = c;
        bad.innovation_gate = f64::NAN;
        assert_eq!(
            nq_estimator_init(p, n, 16, &bad, &init),
            NqStatus::InvalidConfig
        );
        let mut bad_init = init;
        bad_init.state.theta = f64::NAN;
        assert_eq!(
            nq_estimator_init(p, n, 16, &c, &bad_init),
            NqStatus::NonFiniteInput
        );
        // The failed init left no context behind.
        let s = sample(1);
        assert_eq!(
            nq_estimator_propagate(p.cast(), &s),
            NqStatus::NotInitialised
        );
        assert_eq!(nq_estimator_history(p.cast()), 0);
    }
}

#[test]
fn refused_inputs_leave_the_filter_unchanged() {
    let mut mem = memory(16);
    let ctx = new_ctx(&mut mem, 16);
    for k in 1..=20 {
        assert_eq!(
            unsafe { nq_estimator_propagate(ctx, &sample(k)) },
            NqStatus::Ok
        );
    }
    let snapshot = || {
        let mut x = NqState::default();
        assert_eq!(unsafe { nq_estimator_state(ctx, &mut x) }, NqStatus::Ok);
        x
    };
    let before = snapshot();
    let mut s = sample(21);
    s.gyro[1] = f64::NAN;
    let fix = |latency_s: f64, std: f64| NqPositionMeasurement {
        position: [0.5, -0.2, 1.0],
        std: [std; 3],
        latency_s,
    };
    let mut rep = NqUpdateReport::default();
    unsafe {
        assert_eq!(nq_estimator_propagate(ctx, &s), NqStatus::NonFiniteInput);
        s = sample(21);
        s.dt = 0.0;
        assert_eq!(nq_estimator_propagate(ctx, &s), NqStatus::BadInterval);
        s.dt = 1.0; // above max_imu_dt
        assert_eq!(nq_estimator_propagate(ctx, &s), NqStatus::BadInterval);
        assert_eq!(nq_estimator_propagate(ctx, null()), NqStatus::NullPointer);
        // 16 instants cover 15 intervals (30 ms at 500 Hz): 40 ms is too old.
        assert_eq!(
            nq_estimator_update_position(ctx, &fix(0.04, 0.01), &mut rep),
            NqStatus::TooOld
        );
        assert_eq!(
            nq_estimator_update_position(ctx, &fix(-0.01, 0.01), &mut rep),
            NqStatus::InvalidInput
        );
        assert_eq!(
            nq_estimator_update_position(ctx, &fix(0.0, 0.0), &mut rep),
            NqStatus::InvalidInput
        );
        assert_eq!(
            nq_estimator_update_position(ctx, &fix(f64::NAN, 0.01), &mut rep),
            NqStatus::NonFiniteInput
        );
        let zero = NqAttitudeMeasurement {
            quaternion: [0.0; 4],
            std: 0.01,
            latency_s: 0.0,
        };
        assert_eq!(
            nq_estimator_update_attitude(ctx, &zero, &mut rep),
            NqStatus::NonFiniteInput
        );
    }
    assert_eq!(snapshot(), before, "refusals changed the filter");
    unsafe {
        assert_eq!(
            nq_estimator_update_position(ctx, &fix(0.01, 0.01), &mut rep),
            NqStatus::Ok
        );
        assert_eq!(rep.replayed, 5);
        assert_eq!(
            nq_estimator_update_position(ctx, &fix(0.01, 0.01), &mut rep),
            NqStatus::SlotTaken
        );
    }
}

#[test]
fn a_gated_update_reports_its_nis() {
    let mut mem = memory(16);
    let (init, _) = start();
    let mut c = config();
    c.innovation_gate = 16.27;
    let p: *mut c_void = mem.as_mut_ptr().cast();
    assert_eq!(
        unsafe { nq_estimator_init(p, mem.len() * 8, 16, &c, &init) },
        NqStatus::Ok
    );
    let ctx: *mut NqEstimator = p.cast();
    assert_eq!(
        unsafe { nq_estimator_propagate(ctx, &sample(1)) },
        NqStatus::Ok
    );
    // 1 m off with a 1 cm claim: far outside the gate.
    let m = NqPositionMeasurement {
        position: [1.5, -0.2, 1.0],
        std: [0.01; 3],
        latency_s: 0.0,
    };
    let mut rep = NqUpdateReport::default();
    assert_eq!(
        unsafe { nq_estimator_update_position(ctx, &m, &mut rep) },
        NqStatus::Gated
    );
    assert!(rep.nis > 16.27, "{}", rep.nis);
}

#[test]
fn a_controller_context_is_not_an_estimator() {
    let mut mem = vec![0u64; 1024];
    let p: *mut c_void = mem.as_mut_ptr().cast();
    let params = neuroquad_ffi::types::NqParams::from(neuroquad_core::Params::default());
    let mut cfg = neuroquad_ffi::config::NqControllerConfig::core_defaults();
    unsafe {
        assert_eq!(
            neuroquad_ffi::controller::nq_controller_config_default(0, &mut cfg),
            NqStatus::Ok
        );
        let s = neuroquad_ffi::controller::nq_controller_init(p, 8192, 0, &params, &cfg);
        assert_eq!(s, NqStatus::Ok);
        let mut x = NqState::default();
        assert_eq!(
            nq_estimator_state(p.cast(), &mut x),
            NqStatus::NotInitialised
        );
        assert_eq!(
            nq_estimator_reset(p.cast(), &start().0),
            NqStatus::NotInitialised
        );
    }
}
