//! The filters' clocks in single precision: the instants are `real::Time`, so ten minutes of
//! 500 Hz IMU samples put the filter at 600 s, where an `f32` sum of the intervals is seconds
//! off (its spacing near 600 s is 61 us, a 2 ms interval rounds by up to 0.8 %).

use nalgebra::Vector3;
use neuroquad_core_f32::estimator::{
    Estimator, EstimatorConfig, HorizonConfig, HorizonEstimator, ImuSample, Init,
};
use neuroquad_core_f32::State;

const DT: f32 = 0.002;
const SAMPLES: usize = 300_000;

/// At rest, level: the accelerometer reads gravity.
fn at_rest(g: f32) -> ImuSample {
    ImuSample {
        gyro: Vector3::zeros(),
        accel: Vector3::new(0.0, 0.0, g),
        dt: DT,
    }
}

/// The exact sum of `SAMPLES` intervals of `DT` (as f32 holds it), s.
fn exact() -> f64 {
    f64::from(DT) * SAMPLES as f64
}

#[test]
fn the_replaying_filter_keeps_time_over_ten_minutes() {
    let init = Init::new(State::default());
    let cfg = EstimatorConfig::default();
    let mut e = <Estimator>::new(cfg, &init).expect("valid");
    let s = at_rest(cfg.gravity);
    for _ in 0..SAMPLES {
        e.propagate(&s).expect("propagates");
    }
    let err = (e.time() - exact()).abs();
    println!(
        "ekf: {} s after {SAMPLES} samples, {err:.3e} s off",
        e.time()
    );
    assert!(err < 1e-6, "{err} s");
}

#[test]
fn the_horizon_filter_keeps_time_over_ten_minutes() {
    let init = Init::new(State::default());
    let cfg = HorizonConfig::default();
    let mut e = <HorizonEstimator>::new(cfg, &init).expect("valid");
    let s = at_rest(cfg.filter.gravity);
    for _ in 0..SAMPLES {
        e.propagate(&s).expect("propagates");
    }
    let err = (e.time() - exact()).abs();
    // The horizon stays `delay_s` to `delay_s` plus a fusion period (10 ms: five samples)
    // behind the latest sample. The interval ends are sums of the intervals' own f32 lengths,
    // within 2e-5 s of the sample clock after ten minutes.
    let lag = e.time() - e.horizon();
    println!(
        "ekf-horizon: {} s, {err:.3e} s off, horizon {lag:.6} s behind",
        e.time()
    );
    assert!(err < 1e-6, "{err} s");
    assert!((0.02 - 2e-5..=0.03 + 2e-5).contains(&lag), "{lag} s");
}
