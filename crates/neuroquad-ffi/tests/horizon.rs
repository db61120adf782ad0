//! `nq_horizon_*`: the delayed-horizon filter through the ABI gives the core's numbers bit for
//! bit, fuses each fix once when the horizon reaches it, and refuses bad input with the
//! documented status and the filter unchanged.

use core::ffi::c_void;
use core::ptr::{null, null_mut};
use nalgebra::{UnitQuaternion, Vector3};
use neuroquad_core::estimator::{
    HorizonConfig, HorizonEstimator, ImuSample, Init, PoseMeasurement, PositionMeasurement,
};
use neuroquad_core::state::State;
use neuroquad_ffi::estimator::{
    nq_estimator_config_default, nq_estimator_init, nq_estimator_size, NqEstimatorInit,
    NqEstimatorStd, NqImuSample, NqPositionMeasurement, NQ_ESTIMATOR_HISTORY_SMALL,
};
use neuroquad_ffi::horizon::*;
use neuroquad_ffi::types::NqState;
use neuroquad_ffi::NqStatus;

/// Context memory (8-byte aligned).
fn memory() -> Vec<u64> {
    vec![0; nq_horizon_size() / 8 + 1]
}

fn config() -> NqHorizonConfig {
    let mut c = NqHorizonConfig::from(HorizonConfig::default());
    assert_eq!(unsafe { nq_horizon_config_default(&mut c) }, NqStatus::Ok);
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

fn new_ctx(mem: &mut [u64], c: &NqHorizonConfig) -> *mut NqHorizon {
    let (init, _) = start();
    let p: *mut c_void = mem.as_mut_ptr().cast();
    assert_eq!(
        unsafe { nq_horizon_init(p, mem.len() * 8, c, &init) },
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

fn state(ctx: *mut NqHorizon) -> NqState {
    let mut x = NqState::default();
    assert_eq!(unsafe { nq_horizon_state(ctx, &mut x) }, NqStatus::Ok);
    x
}

fn fixes(ctx: *mut NqHorizon) -> NqHorizonFixes {
    let mut f = NqHorizonFixes::default();
    assert_eq!(unsafe { nq_horizon_fixes(ctx, &mut f) }, NqStatus::Ok);
    f
}

#[test]
fn the_abi_gives_the_cores_numbers() {
    let mut mem = memory();
    let ctx = new_ctx(&mut mem, &config());
    let (_, init) = start();
    let mut core = <HorizonEstimator>::new(HorizonConfig::default(), &init).unwrap();
    let mut sent = 0;
    for k in 1..=400 {
        let s = sample(k);
        assert_eq!(unsafe { nq_horizon_propagate(ctx, &s) }, NqStatus::Ok);
        core.propagate(&ImuSample {
            gyro: s.gyro.into(),
            accel: s.accel.into(),
            dt: s.dt,
        })
        .unwrap();
        if k % 5 == 0 {
            // A mocap frame 6 ms old every 10 ms, a position fix 4 ms old every 20 ms.
            let q = UnitQuaternion::from_euler_angles(0.01, -0.02, 0.3 + 0.0006 * k as f64);
            let m = NqPoseMeasurement {
                position: [0.5 + 1e-3 * k as f64, -0.2, 1.0],
                position_std: [0.01; 3],
                quaternion: [q.w, q.i, q.j, q.k],
                attitude_std: 0.01,
                latency_s: 0.006,
            };
            assert_eq!(unsafe { nq_horizon_update_pose(ctx, &m) }, NqStatus::Ok);
            core.update_pose(&PoseMeasurement {
                position: m.position.into(),
                position_std: m.position_std.into(),
                attitude: q,
                attitude_std: 0.01,
                latency_s: 0.006,
            })
            .unwrap();
            sent += 1;
        }
        if k % 10 == 3 {
            let m = NqPositionMeasurement {
                position: [0.5 + 1e-3 * k as f64, -0.2, 1.01],
                std: [0.02; 3],
                latency_s: 0.004,
            };
            assert_eq!(unsafe { nq_horizon_update_position(ctx, &m) }, NqStatus::Ok);
            core.update_position(&PositionMeasurement {
                position: m.position.into(),
                std: m.std.into(),
                latency_s: m.latency_s,
            })
            .unwrap();
            sent += 1;
        }
        assert_eq!(state(ctx), NqState::from(core.state()), "sample {k}");
    }
    let mut sd = NqEstimatorStd::default();
    assert_eq!(unsafe { nq_horizon_std(ctx, &mut sd) }, NqStatus::Ok);
    let p = core.covariance();
    for i in 0..3 {
        assert_eq!(sd.position[i], p[(i, i)].sqrt());
        assert_eq!(sd.accel_bias[i], p[(12 + i, 12 + i)].sqrt());
    }
    let (mut t, mut th) = (0.0, 0.0);
    assert_eq!(unsafe { nq_horizon_time(ctx, &mut t) }, NqStatus::Ok);
    assert_eq!(
        unsafe { nq_horizon_horizon_time(ctx, &mut th) },
        NqStatus::Ok
    );
    assert_eq!((t, th), (core.time(), core.horizon()));
    // The horizon stays between delay_s and delay_s + one fusion period behind.
    assert!((0.02 - 1e-9..0.03 + 1e-9).contains(&(t - th)), "{t} {th}");
    // Every fix older than the horizon was fused once; the rest wait in the queue.
    let f = fixes(ctx);
    assert_eq!((f.fused, f.rejected), (core.fused(), 0));
    assert!(
        (sent - 4..=sent).contains(&f.fused),
        "{} of {sent}",
        f.fused
    );
}

#[test]
fn bad_memory_and_configuration_are_refused() {
    let (init, _) = start();
    let c = config();
    let mut mem = memory();
    let p: *mut c_void = mem.as_mut_ptr().cast();
    let n = nq_horizon_size();
    assert!(n <= NQ_HORIZON_CONTEXT_MAX, "{n}");
    assert_eq!(nq_horizon_align(), NQ_HORIZON_CONTEXT_ALIGN);
    unsafe {
        assert_eq!(
            nq_horizon_init(p, n - 8, &c, &init),
            NqStatus::BufferTooSmall
        );
        let odd = p.cast::<u8>().add(4).cast::<c_void>();
        assert_eq!(nq_horizon_init(odd, n, &c, &init), NqStatus::Misaligned);
        assert_eq!(
            nq_horizon_init(null_mut(), n, &c, &init),
            NqStatus::NullPointer
        );
        assert_eq!(nq_horizon_init(p, n, null(), &init), NqStatus::NullPointer);
        assert_eq!(nq_horizon_init(p, n, &c, null()), NqStatus::NullPointer);
        // A good init, then failing ones on the same memory: no context is left behind.
        assert_eq!(nq_horizon_init(p, n, &c, &init), NqStatus::Ok);
        let mut bad = c;
        bad.fusion_period_s = 0.0;
        assert_eq!(nq_horizon_init(p, n, &bad, &init), NqStatus::InvalidConfig);
        bad = c;
        bad.delay_s = f64::NAN;
        assert_eq!(nq_horizon_init(p, n, &bad, &init), NqStatus::InvalidConfig);
        bad = c;
        bad.filter.gyro_noise_density = 0.0;
        assert_eq!(nq_horizon_init(p, n, &bad, &init), NqStatus::InvalidConfig);
        let mut bad_init = init;
        bad_init.state.theta = f64::NAN;
        assert_eq!(
            nq_horizon_init(p, n, &c, &bad_init),
            NqStatus::NonFiniteInput
        );
        assert_eq!(
            nq_horizon_propagate(p.cast(), &sample(1)),
            NqStatus::NotInitialised
        );
    }
}

#[test]
fn refused_inputs_leave_the_filter_unchanged() {
    let mut mem = memory();
    let ctx = new_ctx(&mut mem, &config());
    for k in 1..=40 {
        assert_eq!(
            unsafe { nq_horizon_propagate(ctx, &sample(k)) },
            NqStatus::Ok
        );
    }
    let before = (state(ctx), fixes(ctx));
    let fix = |latency_s: f64, std: f64| NqPositionMeasurement {
        position: [0.5, -0.2, 1.0],
        std: [std; 3],
        latency_s,
    };
    let mut s = sample(41);
    s.accel[2] = f64::INFINITY;
    unsafe {
        assert_eq!(nq_horizon_propagate(ctx, &s), NqStatus::NonFiniteInput);
        s = sample(41);
        s.dt = 0.0;
        assert_eq!(nq_horizon_propagate(ctx, &s), NqStatus::BadInterval);
        s.dt = 1.0; // above max_imu_dt
        assert_eq!(nq_horizon_propagate(ctx, &s), NqStatus::BadInterval);
        assert_eq!(nq_horizon_propagate(ctx, null()), NqStatus::NullPointer);
        // The horizon is 20-30 ms behind: a fix 40 ms old is behind it.
        assert_eq!(
            nq_horizon_update_position(ctx, &fix(0.04, 0.01)),
            NqStatus::TooOld
        );
        assert_eq!(
            nq_horizon_update_position(ctx, &fix(-0.01, 0.01)),
            NqStatus::InvalidInput
        );
        assert_eq!(
            nq_horizon_update_position(ctx, &fix(0.0, 0.0)),
            NqStatus::InvalidInput
        );
        assert_eq!(
            nq_horizon_update_position(ctx, &fix(f64::NAN, 0.01)),
            NqStatus::NonFiniteInput
        );
        let zero = NqPoseMeasurement {
            position: [0.5, -0.2, 1.0],
            position_std: [0.01; 3],
            quaternion: [0.0; 4],
            attitude_std: 0.01,
            latency_s: 0.0,
        };
        assert_eq!(nq_horizon_update_pose(ctx, &zero), NqStatus::NonFiniteInput);
        let (init, _) = start();
        let mut bad = init;
        bad.std.velocity = 0.0;
        assert_eq!(nq_horizon_reset(ctx, &bad), NqStatus::InvalidConfig);
        bad = init;
        bad.accel_bias[0] = f64::NAN;
        assert_eq!(nq_horizon_reset(ctx, &bad), NqStatus::NonFiniteInput);
    }
    assert_eq!(
        (state(ctx), fixes(ctx)),
        before,
        "refusals changed the filter"
    );
    // A fix of an instant earlier than one already queued is refused: fixes are fused in order.
    unsafe {
        assert_eq!(
            nq_horizon_update_position(ctx, &fix(0.005, 0.01)),
            NqStatus::Ok
        );
        assert_eq!(
            nq_horizon_update_position(ctx, &fix(0.01, 0.01)),
            NqStatus::TooOld
        );
    }
    // The queue holds NQ_HORIZON_CAPACITY fixes.
    let queued = (1..NQ_HORIZON_CAPACITY)
        .map(|_| unsafe { nq_horizon_update_position(ctx, &fix(0.001, 0.01)) })
        .collect::<Vec<_>>();
    assert!(queued.iter().all(|s| *s == NqStatus::Ok), "{queued:?}");
    assert_eq!(
        unsafe { nq_horizon_update_position(ctx, &fix(0.001, 0.01)) },
        NqStatus::QueueFull
    );
}

#[test]
fn a_gated_fix_is_counted_as_rejected() {
    let mut c = config();
    c.filter.innovation_gate = 16.27;
    let mut mem = memory();
    let ctx = new_ctx(&mut mem, &c);
    // 1 m off with a 1 cm claim, at the horizon's own instant (fused at once).
    let far = NqPositionMeasurement {
        position: [1.5, -0.2, 1.0],
        std: [0.01; 3],
        latency_s: 0.0,
    };
    assert_eq!(
        unsafe { nq_horizon_update_position(ctx, &far) },
        NqStatus::Ok
    );
    assert_eq!(
        fixes(ctx),
        NqHorizonFixes {
            fused: 0,
            rejected: 1
        }
    );
    // Reset forgets the counts and the past.
    let (init, _) = start();
    assert_eq!(unsafe { nq_horizon_reset(ctx, &init) }, NqStatus::Ok);
    assert_eq!(fixes(ctx), NqHorizonFixes::default());
    let mut t = 1.0;
    assert_eq!(unsafe { nq_horizon_time(ctx, &mut t) }, NqStatus::Ok);
    assert_eq!(t, 0.0);
}

#[test]
fn an_estimator_context_is_not_a_horizon_filter() {
    let mut mem = vec![0u64; nq_estimator_size(NQ_ESTIMATOR_HISTORY_SMALL) / 8 + 1];
    let p: *mut c_void = mem.as_mut_ptr().cast();
    let (init, _) = start();
    let mut ec = neuroquad_ffi::estimator::NqEstimatorConfig::from(
        neuroquad_core::estimator::EstimatorConfig::default(),
    );
    unsafe {
        assert_eq!(nq_estimator_config_default(&mut ec), NqStatus::Ok);
        assert_eq!(
            nq_estimator_init(p, mem.len() * 8, NQ_ESTIMATOR_HISTORY_SMALL, &ec, &init),
            NqStatus::Ok
        );
        let mut x = NqState::default();
        assert_eq!(nq_horizon_state(p.cast(), &mut x), NqStatus::NotInitialised);
        assert_eq!(
            nq_horizon_propagate(p.cast(), &sample(1)),
            NqStatus::NotInitialised
        );
        assert_eq!(nq_horizon_state(null_mut(), &mut x), NqStatus::NullPointer);
    }
}

#[test]
fn an_absurd_finite_sample_is_refused_and_the_filter_goes_on() {
    // A gyro of 1e300 rad/s is finite, but the interval accumulated with it is not: the core
    // refuses it, the filter is unchanged, and every later sample is fused as if it had not
    // come (the same numbers as a filter that never saw it).
    let mut mem = memory();
    let ctx = new_ctx(&mut mem, &config());
    let mut twin_mem = memory();
    let twin = new_ctx(&mut twin_mem, &config());
    for k in 1..=10 {
        for c in [ctx, twin] {
            assert_eq!(unsafe { nq_horizon_propagate(c, &sample(k)) }, NqStatus::Ok);
        }
    }
    let before = state(ctx);
    let mut absurd = sample(11);
    absurd.gyro[0] = 1e300;
    assert_eq!(
        unsafe { nq_horizon_propagate(ctx, &absurd) },
        NqStatus::NonFiniteInput
    );
    assert_eq!(state(ctx), before);
    for k in 11..=40 {
        for c in [ctx, twin] {
            assert_eq!(
                unsafe { nq_horizon_propagate(c, &sample(k)) },
                NqStatus::Ok,
                "sample {k}"
            );
        }
        assert_eq!(state(ctx), state(twin), "sample {k}");
    }
}
