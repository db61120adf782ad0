//! The on-board estimator in single precision (`[estimator] precision = "f32"`): the core's
//! filters from `neuroquad-core-f32`, fed the simulated IMU and fixes rounded to `f32`, their
//! estimate and covariance widened exactly. What a flight controller with a single-precision
//! FPU runs (the C ABI's flight build), flown in closed loop.

use nalgebra::{UnitQuaternion, Vector3};
use neuroquad_core::estimator as wide;
use neuroquad_core_f32::estimator as narrow;

fn v(x: &Vector3<f64>) -> Vector3<f32> {
    x.map(|c| c as f32)
}

fn w(x: &Vector3<f32>) -> Vector3<f64> {
    x.map(f64::from)
}

/// A unit quaternion component by component (rounded, as the C ABI's flight build takes it).
fn q(x: &UnitQuaternion<f64>) -> UnitQuaternion<f32> {
    UnitQuaternion::new_unchecked(x.into_inner().cast::<f32>())
}

fn q_back(x: &UnitQuaternion<f32>) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(x.into_inner().cast::<f64>())
}

/// The filter's tuning in single precision.
pub fn config(c: &wide::EstimatorConfig) -> narrow::EstimatorConfig {
    let s = &c.initial_std;
    narrow::EstimatorConfig {
        gravity: c.gravity as f32,
        gyro_noise_density: c.gyro_noise_density as f32,
        accel_noise_density: c.accel_noise_density as f32,
        gyro_bias_random_walk: c.gyro_bias_random_walk as f32,
        accel_bias_random_walk: c.accel_bias_random_walk as f32,
        max_imu_dt: c.max_imu_dt as f32,
        innovation_gate: c.innovation_gate as f32,
        variance_floor: c.variance_floor as f32,
        initial_std: narrow::InitialStd {
            position: s.position as f32,
            velocity: s.velocity as f32,
            attitude: s.attitude as f32,
            gyro_bias: s.gyro_bias as f32,
            accel_bias: s.accel_bias as f32,
        },
    }
}

/// The horizon filter's timing in single precision.
pub fn horizon_config(c: &wide::HorizonConfig) -> narrow::HorizonConfig {
    narrow::HorizonConfig {
        filter: config(&c.filter),
        fusion_period_s: c.fusion_period_s as f32,
        delay_s: c.delay_s as f32,
    }
}

/// The starting point in single precision.
pub fn init(i: &wide::Init, tuning: &narrow::EstimatorConfig) -> narrow::Init {
    narrow::Init {
        state: state(&i.state),
        gyro_bias: v(&i.gyro_bias),
        accel_bias: v(&i.accel_bias),
        std: tuning.initial_std,
    }
}

fn state(x: &neuroquad_core::State) -> neuroquad_core_f32::State {
    neuroquad_core_f32::State::from_array(x.to_array().map(|c| c as f32))
}

/// An estimate widened to f64 (exact).
pub fn state_back(x: &neuroquad_core_f32::State) -> neuroquad_core::State {
    neuroquad_core::State::from_array(x.to_array().map(f64::from))
}

/// An IMU sample rounded to f32.
pub fn sample(s: &wide::ImuSample) -> narrow::ImuSample {
    narrow::ImuSample {
        gyro: v(&s.gyro),
        accel: v(&s.accel),
        dt: s.dt as f32,
    }
}

/// A position fix rounded to f32.
pub fn position(m: &wide::PositionMeasurement) -> narrow::PositionMeasurement {
    narrow::PositionMeasurement {
        position: v(&m.position),
        std: v(&m.std),
        latency_s: m.latency_s as f32,
    }
}

/// A pose fix rounded to f32.
pub fn pose(m: &wide::PoseMeasurement) -> narrow::PoseMeasurement {
    narrow::PoseMeasurement {
        position: v(&m.position),
        position_std: v(&m.position_std),
        attitude: q(&m.attitude),
        attitude_std: m.attitude_std as f32,
        latency_s: m.latency_s as f32,
    }
}

/// The nominal state widened to f64.
pub fn nominal(x: &narrow::Nominal) -> wide::Nominal {
    wide::Nominal {
        p: w(&x.p),
        v: w(&x.v),
        q: q_back(&x.q),
        bg: w(&x.bg),
        ba: w(&x.ba),
    }
}

/// The covariance widened to f64.
pub fn covariance(p: &narrow::Cov) -> wide::Cov {
    p.cast::<f64>()
}

/// A refusal of the single-precision filter as the f64 filter's.
pub fn error(e: narrow::EstimatorError) -> wide::EstimatorError {
    use narrow::EstimatorError as N;
    use wide::EstimatorError as W;
    let cfg = |c: narrow::ConfigError| match c {
        narrow::ConfigError::NotFinite(k) => wide::ConfigError::NotFinite(k),
        narrow::ConfigError::NotPositive(k) => wide::ConfigError::NotPositive(k),
        narrow::ConfigError::Negative(k) => wide::ConfigError::Negative(k),
    };
    match e {
        N::Config(c) => W::Config(cfg(c)),
        N::NonFinite(k) => W::NonFinite(k),
        N::NotPositive(k) => W::NotPositive(k),
        N::BadInterval { dt, max } => W::BadInterval {
            dt: f64::from(dt),
            max: f64::from(max),
        },
        N::NegativeLatency(l) => W::NegativeLatency(f64::from(l)),
        N::TooOld {
            latency_s,
            covered_s,
        } => W::TooOld {
            latency_s: f64::from(latency_s),
            covered_s: f64::from(covered_s),
        },
        N::SlotTaken(k) => W::SlotTaken(k),
        N::Gated { nis, gate } => W::Gated {
            nis: f64::from(nis),
            gate: f64::from(gate),
        },
        N::Numerical(k) => W::Numerical(k),
        N::QueueFull => W::QueueFull,
    }
}

/// The pre-flight alignment (`estimator::align`) in the flight build's arithmetic: the filter's
/// present start and covariance, the means at rest rounded to f32.
pub fn align(
    x: &narrow::Nominal,
    p: &narrow::Cov,
    cfg: &narrow::EstimatorConfig,
    state: neuroquad_core_f32::State,
    rest: &wide::AtRest,
) -> Result<(narrow::Init, narrow::Cov), wide::EstimatorError> {
    let init = narrow::Init {
        state,
        gyro_bias: x.bg,
        accel_bias: x.ba,
        std: cfg.initial_std,
    };
    let rest = narrow::AtRest {
        gyro_mean: v(&rest.gyro_mean),
        accel_mean: v(&rest.accel_mean),
        duration_s: rest.duration_s as f32,
    };
    narrow::align(&init, p, cfg, &rest).map_err(error)
}
