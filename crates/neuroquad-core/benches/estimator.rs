//! Cost of the on-board estimator (divan): `cargo bench -p neuroquad-core --bench estimator`.
//!
//! One IMU propagation (nominal mid-point step + `F P Fᵀ + Q` on the 15-state covariance), one
//! position update and one attitude update on the newest instant, and position updates whose
//! latency makes the filter replay 5 and 50 IMU intervals (10 ms and 100 ms at 500 Hz), and a
//! mocap frame's pose update (position and attitude, one replay of 5 intervals).
//!
//! Both filters on the stream of a mocap lab, per IMU sample: 500 Hz samples with a pose frame
//! every 5th sample delivered 10 ms (5 samples) late, for the replaying filter (`lab_replay`)
//! and the horizon filter at 100 Hz (`lab_horizon`); each iteration is one 20 ms control period
//! (10 samples, 2 frames), and the throughput column counts IMU samples (its inverse is the
//! estimator's cost per IMU sample).

use divan::counter::ItemsCount;
use divan::{black_box, Bencher};
use nalgebra::UnitQuaternion;
use nalgebra::Vector3;
use neuroquad_core::estimator::{
    AttitudeMeasurement, Estimator, EstimatorConfig, HorizonConfig, HorizonEstimator, ImuSample,
    Init, PoseMeasurement, PositionMeasurement,
};
use neuroquad_core::State;

fn main() {
    divan::main();
}

const DT: f64 = 0.002;

/// The `k`-th sample of a gently turning, accelerating vehicle (every branch exercised).
fn sample(k: usize) -> ImuSample {
    let t = k as f64 * DT;
    ImuSample {
        gyro: Vector3::new(0.2 * t.sin(), -0.1 * t.cos(), 0.3),
        accel: Vector3::new(0.3 * t.cos(), 0.2, 10.0 + 0.1 * t.sin()),
        dt: DT,
    }
}

/// A filter that has flown 200 samples (its history is full).
fn flown() -> Estimator {
    let init = Init::new(State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0));
    let mut e = Estimator::new(EstimatorConfig::default(), &init).expect("valid");
    for k in 0..200 {
        e.propagate(&sample(k)).expect("finite");
    }
    e
}

fn fix(latency_s: f64) -> PositionMeasurement {
    PositionMeasurement {
        position: Vector3::new(0.01, -0.01, 1.0),
        std: Vector3::repeat(1e-3),
        latency_s,
    }
}

#[divan::bench]
fn propagate(b: Bencher) {
    let mut e = flown();
    let mut k = 200;
    b.bench_local(|| {
        k += 1;
        e.propagate(black_box(&sample(k))).expect("finite");
    });
}

/// Each iteration fuses into a fresh copy (a slot takes one fix); the copy is outside the timing.
fn bench_fix(b: Bencher, m: PositionMeasurement) {
    let e = flown();
    b.with_inputs(|| e.clone())
        .bench_local_refs(|e| e.update_position(black_box(&m)).expect("accepted"));
}

#[divan::bench]
fn update_position_now(b: Bencher) {
    bench_fix(b, fix(0.0));
}

#[divan::bench]
fn update_position_10ms_replay_5(b: Bencher) {
    bench_fix(b, fix(0.010));
}

#[divan::bench]
fn update_position_100ms_replay_50(b: Bencher) {
    bench_fix(b, fix(0.100));
}

#[divan::bench]
fn update_attitude_now(b: Bencher) {
    let e = flown();
    let m = AttitudeMeasurement::from_euler(0.01, -0.01, 0.05, 0.01, 0.0);
    b.with_inputs(|| e.clone())
        .bench_local_refs(|e| e.update_attitude(black_box(&m)).expect("accepted"));
}

#[divan::bench]
fn update_pose_10ms_replay_5(b: Bencher) {
    let e = flown();
    let m = PoseMeasurement {
        position: Vector3::new(0.01, -0.01, 1.0),
        position_std: Vector3::repeat(1e-3),
        attitude: UnitQuaternion::from_euler_angles(0.01, -0.01, 0.05),
        attitude_std: 0.01,
        latency_s: 0.010,
    };
    b.with_inputs(|| e.clone())
        .bench_local_refs(|e| e.update_pose(black_box(&m)).expect("accepted"));
}

#[divan::bench]
fn state_output(b: Bencher) {
    let e = flown();
    b.bench_local(|| black_box(&e).state());
}

/// The frame taken at sample `k - 5` (10 ms old at sample `k`), when `k` is a multiple of 5.
// `usize::is_multiple_of` is newer than the workspace's rust-version (1.80).
#[allow(clippy::manual_is_multiple_of)]
fn lab_frame(k: usize) -> Option<PoseMeasurement> {
    (k % 5 == 0).then(|| PoseMeasurement {
        position: Vector3::new(0.01, -0.01, 1.0),
        position_std: Vector3::repeat(1e-3),
        attitude: UnitQuaternion::from_euler_angles(0.01, -0.01, 0.3 * (k - 5) as f64 * DT),
        attitude_std: 0.01,
        latency_s: 0.010,
    })
}

#[divan::bench]
fn lab_replay(b: Bencher) {
    let mut e = flown();
    let mut k = 200;
    b.counter(ItemsCount::new(10usize)).bench_local(|| {
        for _ in 0..10 {
            k += 1;
            e.propagate(black_box(&sample(k))).expect("finite");
            if let Some(m) = lab_frame(k) {
                e.update_pose(black_box(&m)).expect("accepted");
            }
        }
    });
}

#[divan::bench]
fn lab_horizon(b: Bencher) {
    let init = Init::new(State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0));
    let cfg = HorizonConfig {
        delay_s: 0.012,
        ..HorizonConfig::default()
    };
    let mut e = <HorizonEstimator>::new(cfg, &init).expect("valid");
    for k in 0..200 {
        e.propagate(&sample(k)).expect("finite");
    }
    let mut k = 200;
    b.counter(ItemsCount::new(10usize)).bench_local(|| {
        for _ in 0..10 {
            k += 1;
            e.propagate(black_box(&sample(k))).expect("finite");
            if let Some(m) = lab_frame(k) {
                e.update_pose(black_box(&m)).expect("accepted");
            }
        }
    });
}
