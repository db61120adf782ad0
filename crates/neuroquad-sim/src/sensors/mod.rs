//! The sensors between the plant and the flight software (plant -> sensors -> estimator
//! -> controller; `docs/src/design/actuators-sensors.md`): what the vehicle can know about itself.
//! Each is a model with its own parameters (from `[sensors]`), validation and random streams,
//! sampled at RK4 sub-step ends inside the control period; the estimator
//! ([`crate::runner::estimation`]) turns their readings into the state the controller receives.
//!
//! | sensor | module | what it models | `[sensors]` keys |
//! | --- | --- | --- | --- |
//! | white noise on the state | this module | zero-mean Gaussian noise on each component of the true state at `t_k` (the `noisy` estimator) | `attitude_std_rad`, `rate_std_rad_s`, `position_std_m`, `velocity_std_m_s` |
//! | IMU | [`imu`] | gyro + accelerometer: white noise density, bias random walk, turn-on bias | `[sensors.imu]` |
//! | position (mocap, GNSS) | [`position`] | frames at their own rate with noise, latency and dropouts | `[sensors.position]` |
//! | mocap attitude | [`position`] | an attitude fix with each position frame | `[sensors.attitude]` |
//!
//! ```toml
//! [sensors.imu]            # Bosch BMI088 by default
//! rate_hz = 500.0
//! [sensors.position]       # mocap-like by default
//! rate_hz = 100.0
//! std_m = 0.001
//! latency_s = 0.010
//! dropout = 0.0
//! [sensors.attitude]
//! source = "mocap"         # or "imu" (default: no attitude fixes)
//! std_deg = 0.5
//! ```
//!
//! `[sensors] noise_scale` (default 1) multiplies every noise number of every
//! sensor at once: the white noise, the IMU's noise densities, bias random walks and turn-on
//! biases, the position frames' and the mocap attitude's standard deviations (the EKF is told
//! the scaled IMU numbers, as it is told the unscaled ones). One key, so a sweep or the
//! robustness frontier varies "the sensors are k times worse" as one number.
//!
//! Seeds: the white noise keeps its stream (`stream::SENSORS`, a ChaCha8 as the wind's); the IMU,
//! the position noise, the attitude noise and the dropouts each have their own
//! ([`crate::runner::stream`]), so adding a sensor changes no other number of a run, and the
//! paper scenarios keep their bytes. The simulated sensors draw from [`NoiseRng`]
//! (Xoshiro256++): simulation noise needs a generator that passes the statistical test
//! batteries, not a cryptographic one, and theirs is drawn at every IMU sample, where ChaCha8's
//! block refills cost more than the arithmetic of the sample. Normal draws are `rand_distr`'s
//! ziggurat ([`StandardNormal`]); a noise whose deviation is zero draws nothing.

pub mod imu;
pub mod position;

pub use imu::{Imu, ImuConfig, ImuReading, ImuState};
pub use position::{
    AttitudeConfig, AttitudeSource, Fix, PositionConfig, PositionSensor, PositionState,
};

use crate::error::ConfigError;
use crate::runner::{derive_seed, stream};
use crate::scenario::keys;
use nalgebra::Vector3;
use neuroquad_core::state::State;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Deserialize;

/// The generator of the simulated sensors' streams (IMU, position frames, mocap attitude,
/// dropouts, the IMU at rest during the alignment): Xoshiro256++, seeded through SplitMix64.
pub type NoiseRng = rand_xoshiro::Xoshiro256PlusPlus;

/// Stream `stream` of the run seeded from `seed`.
pub fn noise_rng(seed: u64, stream: u64) -> NoiseRng {
    NoiseRng::seed_from_u64(derive_seed(seed, stream))
}

/// Three independent standard normal draws from `rng`, in axis order (every sensor's noise
/// vector: the order is part of the run's random stream). Always inlined: the IMU draws four
/// of these a sample, and a call costs a fifth of the draws.
#[inline(always)]
pub(crate) fn normal3<R: Rng + ?Sized>(rng: &mut R) -> Vector3<f64> {
    let mut n = || -> f64 { StandardNormal.sample(rng) };
    let x = n();
    let y = n();
    Vector3::new(x, y, n())
}

/// `sd` times three standard normal draws from `rng`; zero, drawing nothing, when `sd` is zero
/// (a sensor without that noise leaves its stream where it is).
#[inline(always)]
pub(crate) fn scaled_normal3<R: Rng + ?Sized>(rng: &mut R, sd: f64) -> Vector3<f64> {
    if sd == 0.0 {
        Vector3::zeros()
    } else {
        normal3(rng) * sd
    }
}

/// The `[sensors]` section: the white noise of the `noisy` estimator (zero by default) and the
/// simulated sensors (absent unless their table is given).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// White noise: standard deviation on phi, theta, psi, rad.
    pub attitude_std_rad: f64,
    /// White noise: standard deviation on p, q, r, rad/s.
    pub rate_std_rad_s: f64,
    /// White noise: standard deviation on x, y, z, m.
    pub position_std_m: f64,
    /// White noise: standard deviation on u, v, w, m/s.
    pub velocity_std_m_s: f64,
    /// `[sensors.imu]`: the IMU.
    pub imu: Option<ImuConfig>,
    /// `[sensors.position]`: the position sensor (mocap or GNSS).
    pub position: Option<PositionConfig>,
    /// `[sensors.attitude]`: where attitude comes from (the IMU alone, or mocap fixes).
    pub attitude: AttitudeConfig,
    /// Multiplies every noise number of every sensor (absent: 1).
    pub noise_scale: Option<f64>,
}

impl SensorConfig {
    /// True when no white noise is configured (the simulated sensors do not count: they reach
    /// the controller only through the `ekf` estimator).
    pub fn is_noiseless(&self) -> bool {
        self.attitude_std_rad == 0.0
            && self.rate_std_rad_s == 0.0
            && self.position_std_m == 0.0
            && self.velocity_std_m_s == 0.0
    }

    /// The first white-noise key that is set, with its value.
    pub fn white_noise_key(&self) -> Option<(&'static str, f64)> {
        [
            ("attitude_std_rad", self.attitude_std_rad),
            ("rate_std_rad_s", self.rate_std_rad_s),
            ("position_std_m", self.position_std_m),
            ("velocity_std_m_s", self.velocity_std_m_s),
        ]
        .into_iter()
        .find(|(_, v)| *v != 0.0)
    }

    /// The sensors for a control period `ts` integrated in `substeps` sub-steps; errors name
    /// the key relative to `[sensors]`.
    pub fn build(&self, ts: f64, substeps: usize) -> Result<Sensors, ConfigError> {
        let check = |key: &str, v: f64| keys::check("sensors", key, v);
        check("attitude_std_rad", self.attitude_std_rad)?;
        check("rate_std_rad_s", self.rate_std_rad_s)?;
        check("position_std_m", self.position_std_m)?;
        check("velocity_std_m_s", self.velocity_std_m_s)?;
        let k = check("noise_scale", self.noise_scale.unwrap_or(1.0))?;
        let h = ts / substeps as f64;
        let imu = self
            .imu
            .as_ref()
            .map(|c| c.build(ts, h).map_err(|e| e.within("imu")))
            .transpose()?
            .map(|i| Imu {
                gyro_noise: i.gyro_noise * k,
                accel_noise: i.accel_noise * k,
                gyro_walk: i.gyro_walk * k,
                accel_walk: i.accel_walk * k,
                gyro_bias: i.gyro_bias * k,
                accel_bias: i.accel_bias * k,
                ..i
            });
        if self.attitude.source == AttitudeSource::Mocap && self.position.is_none() {
            return Err(ConfigError::new(
                "attitude.source",
                "`mocap` attitude fixes come with the mocap's position frames: add [sensors.position]",
            ));
        }
        let position = self
            .position
            .as_ref()
            .map(|c| {
                c.build(h, &self.attitude).map_err(|e| {
                    if e.field.starts_with("attitude.") {
                        e
                    } else {
                        e.within("position")
                    }
                })
            })
            .transpose()?
            .map(|p| PositionSensor {
                std_m: p.std_m * k,
                attitude_std_rad: p.attitude_std_rad.map(|a| a * k),
                ..p
            });
        Ok(Sensors {
            white: [
                self.attitude_std_rad * k,
                self.rate_std_rad_s * k,
                self.position_std_m * k,
                self.velocity_std_m_s * k,
            ],
            imu,
            position,
        })
    }
}

/// The sensors of a scenario, built and validated (immutable; each run has a [`SensorState`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    /// White-noise standard deviations: attitude, rates, position, velocity.
    white: [f64; 4],
    /// The IMU, if any.
    pub imu: Option<Imu>,
    /// The position sensor, if any.
    pub position: Option<PositionSensor>,
}

/// One run's sensors: their random streams, biases and frames on their way.
#[derive(Debug, Clone)]
pub struct SensorState {
    /// The IMU's, if any.
    pub imu: Option<ImuState>,
    /// The position sensor's, if any.
    pub position: Option<PositionState>,
}

/// The raw measurements the flight software holds at a control instant `t_k`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Readings {
    /// The latest IMU sample (the one at `t_k` when the IMU runs).
    pub imu: Option<ImuReading>,
    /// The latest position frame delivered by `t_k`.
    pub fix: Option<Fix>,
    /// Frames delivered during the period that ended at `t_k` (`None`: no position sensor).
    pub arrivals: Option<u32>,
}

impl Sensors {
    /// True when a simulated sensor (IMU or position) runs.
    pub fn any(&self) -> bool {
        self.imu.is_some() || self.position.is_some()
    }

    /// The sensors' state at the start of a run seeded from `seed` (the run's seed).
    pub fn start(&self, seed: u64) -> SensorState {
        let rng = |s: u64| noise_rng(seed, s);
        SensorState {
            imu: self.imu.map(|i| i.start(rng(stream::IMU))),
            position: self.position.map(|p| {
                p.start(
                    rng(stream::POSITION),
                    rng(stream::ATTITUDE_FIX),
                    rng(stream::DROPOUT),
                )
            }),
        }
    }

    /// The `noisy` estimator's measurement: the true state plus independent Gaussian noise per
    /// component (one draw per component from `rng`, in state order).
    pub fn white_noise(&self, x: &State, rng: &mut ChaCha8Rng) -> State {
        let mut n = || -> f64 { StandardNormal.sample(rng) };
        let mut a = x.to_array();
        for (i, v) in a.iter_mut().enumerate() {
            let std = match i {
                0..=2 => self.white[0],
                3..=5 => self.white[1],
                6..=8 => self.white[2],
                _ => self.white[3],
            };
            *v += std * n();
        }
        State::from_array(a)
    }

    /// Report every sensor parameter: the white noise as `sensors.<key>`, then each simulated
    /// sensor's own.
    pub fn visit_params(&self, visit: &mut dyn FnMut(&str, f64)) {
        visit("sensors.attitude_std_rad", self.white[0]);
        visit("sensors.rate_std_rad_s", self.white[1]);
        visit("sensors.position_std_m", self.white[2]);
        visit("sensors.velocity_std_m_s", self.white[3]);
        if let Some(i) = &self.imu {
            i.visit_params(visit);
        }
        if let Some(p) = &self.position {
            p.visit_params(visit);
        }
    }
}
