//! The IMU: a three-axis gyro and accelerometer at the centre of mass, sampled at its own rate
//! inside the control period (`[sensors.imu]`; equations in
//! `docs/src/design/actuators-sensors.md`).
//!
//! Sample `j` at `t_j` reads
//!
//! ```text
//! ω_m = ω(t_j) + b_g(t_j) + σ_g/√Δ n_g     f_m = F(t_j)/m + b_a(t_j) + σ_a/√Δ n_a
//! b(t_{k+1}+) = b(t_k+) + σ_b √Ts w_k       (each axis; n, w ~ N(0, 1), Δ = 1/rate)
//! ```
//!
//! The biases walk once per control period `Ts`, after its last sample, and hold over the
//! period's samples: at every control instant their law is the walk's at the sample rate
//! (variance `σ_b² t`), and inside a period they stay within `σ_b √Ts` of it, about 1 % of an
//! accelerometer sample's white noise and 0.05 % of a gyro sample's at the BMI088's numbers. That
//! draws six normals a period instead of six a sample.
//!
//! `ω` is the true body rate and `F/m` the specific force: every load on the body but gravity
//! (rotors, drag, user effects) over the true mass, in body axes, from the plant's loads at that
//! instant (the delivered thrusts and the wind held over the sub-step that ends there). A white
//! noise of density `σ` sampled every `Δ` has per-sample deviation `σ/√Δ`; a bias random walk of
//! density `σ_b` has variance `σ_b² t` after `t` seconds. The turn-on bias `b_0` is drawn once
//! per run. Units are the data sheets': noise densities in deg/s/√Hz and µg/√Hz, turn-on biases
//! in deg/s and mg; the random walks in rad/s²/√Hz and m/s³/√Hz (Allan-variance units, as
//! Kalibr and the EuRoC data set give them; data sheets such as the BMI088's give none).
//! Defaults: the Bosch BMI088 of `neuroquad_core::estimator::EstimatorConfig::default()` (one
//! place for the numbers).
//!
//! The sample instants are RK4 sub-step ends: the rate must give a whole number of samples per
//! control period and a whole number of sub-steps per sample (default: one sample per sub-step).
//!
//! Not modelled: scale factor, misalignment, cross-axis and g-sensitivity, bias instability
//! (flicker) beyond the random walk, temperature, quantisation, saturation, aliasing of
//! vibration, the lever arm between the IMU and the centre of mass, on-chip filtering.

use super::{scaled_normal3, NoiseRng};
use crate::error::ConfigError;
use crate::scenario::keys;
use nalgebra::Vector3;
use neuroquad_core::estimator::{AtRest, EstimatorConfig};
use serde::Deserialize;

/// Standard gravity, m/s², to convert the data sheets' `g` units (not the simulation's `g`).
pub const G0: f64 = 9.80665;

/// The `[sensors.imu]` table. Every key is optional (the BMI088 defaults of the estimator).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImuConfig {
    /// Sample rate, Hz (default: one sample per RK4 sub-step).
    pub rate_hz: Option<f64>,
    /// Gyro white-noise density, deg/s/√Hz (BMI088: 0.014).
    pub gyro_noise_deg_s_rthz: Option<f64>,
    /// Accelerometer white-noise density, µg/√Hz (BMI088: 190 on z at ±3 g).
    pub accel_noise_ug_rthz: Option<f64>,
    /// Gyro bias random walk, rad/s²/√Hz (0: a constant bias).
    pub gyro_bias_walk_rad_s2_rthz: Option<f64>,
    /// Accelerometer bias random walk, m/s³/√Hz (0: a constant bias).
    pub accel_bias_walk_m_s3_rthz: Option<f64>,
    /// 1-sigma turn-on gyro bias per axis, deg/s (BMI088: 1).
    pub gyro_bias_deg_s: Option<f64>,
    /// 1-sigma turn-on accelerometer bias per axis, mg (BMI088: 20).
    pub accel_bias_mg: Option<f64>,
}

/// An IMU's numbers in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Imu {
    /// Sample interval, s.
    pub dt: f64,
    /// Sub-steps per sample.
    pub every: usize,
    /// Samples per control period: the biases walk once every so many samples.
    pub walk_every: usize,
    /// Gyro noise density, rad/s/√Hz.
    pub gyro_noise: f64,
    /// Accelerometer noise density, m/s²/√Hz.
    pub accel_noise: f64,
    /// Gyro bias random walk, rad/s²/√Hz.
    pub gyro_walk: f64,
    /// Accelerometer bias random walk, m/s³/√Hz.
    pub accel_walk: f64,
    /// Turn-on gyro bias 1-sigma, rad/s.
    pub gyro_bias: f64,
    /// Turn-on accelerometer bias 1-sigma, m/s².
    pub accel_bias: f64,
}

/// How many whole `unit`s make `span` (within rounding), if any.
pub(crate) fn whole(span: f64, unit: f64) -> Option<usize> {
    let n = (span / unit).round();
    (n >= 1.0 && (n * unit - span).abs() <= 1e-9 * span.max(unit)).then_some(n as usize)
}

impl ImuConfig {
    /// The IMU for a control period `ts` integrated in sub-steps of `h` (validated: errors name
    /// the key relative to `[sensors.imu]`).
    pub fn build(&self, ts: f64, h: f64) -> Result<Imu, ConfigError> {
        let d = EstimatorConfig::default();
        let opt = |key: &str, v: Option<f64>, default: f64, scale: f64| {
            v.map_or(Ok(default), |v| {
                keys::check("sensors.imu", key, v).map(|v| v * scale)
            })
        };
        let rate = match self.rate_hz {
            Some(r) => keys::check("sensors.imu", "rate_hz", r)?,
            None => 1.0 / h,
        };
        let dt = 1.0 / rate;
        let every = whole(dt, h).ok_or_else(|| {
            ConfigError::new(
                "rate_hz",
                format!(
                    "{rate} Hz: its period ({dt} s) must be a whole number of RK4 sub-steps (Ts / plant.substeps = {h} s)"
                ),
            )
        })?;
        let walk_every = whole(ts, dt).ok_or_else(|| {
            ConfigError::new(
                "rate_hz",
                format!(
                    "{rate} Hz: a control period (Ts = {ts} s) must hold a whole number of samples"
                ),
            )
        })?;
        let imu = Imu {
            dt,
            every,
            walk_every,
            gyro_noise: opt(
                "gyro_noise_deg_s_rthz",
                self.gyro_noise_deg_s_rthz,
                d.gyro_noise_density,
                core::f64::consts::PI / 180.0,
            )?,
            accel_noise: opt(
                "accel_noise_ug_rthz",
                self.accel_noise_ug_rthz,
                d.accel_noise_density,
                1e-6 * G0,
            )?,
            gyro_walk: opt(
                "gyro_bias_walk_rad_s2_rthz",
                self.gyro_bias_walk_rad_s2_rthz,
                d.gyro_bias_random_walk,
                1.0,
            )?,
            accel_walk: opt(
                "accel_bias_walk_m_s3_rthz",
                self.accel_bias_walk_m_s3_rthz,
                d.accel_bias_random_walk,
                1.0,
            )?,
            gyro_bias: opt(
                "gyro_bias_deg_s",
                self.gyro_bias_deg_s,
                d.initial_std.gyro_bias,
                core::f64::consts::PI / 180.0,
            )?,
            accel_bias: opt(
                "accel_bias_mg",
                self.accel_bias_mg,
                d.initial_std.accel_bias,
                1e-3 * G0,
            )?,
        };
        Ok(imu)
    }
}

/// One IMU sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuReading {
    /// Its instant, s.
    pub t: f64,
    /// Angular rate in body axes, rad/s.
    pub gyro: Vector3<f64>,
    /// Specific force in body axes, m/s² (level at rest: `[0, 0, +g]`).
    pub accel: Vector3<f64>,
}

/// One run's IMU: its random stream and its biases now.
#[derive(Debug, Clone)]
pub struct ImuState {
    rng: NoiseRng,
    /// Samples since the biases last walked.
    since_walk: usize,
    /// The white noises' per-sample deviations `σ/√Δ` (gyro, accelerometer) of the IMU that
    /// started the run, computed once: a square root and two divisions each sample would lie on
    /// the path from the reading to the estimator's update.
    white_sd: [f64; 2],
    /// Gyro bias now, rad/s.
    pub gyro_bias: Vector3<f64>,
    /// Accelerometer bias now, m/s².
    pub accel_bias: Vector3<f64>,
}

impl Imu {
    /// A run's IMU drawn from `rng` (its turn-on biases first).
    pub fn start(&self, mut rng: NoiseRng) -> ImuState {
        let gyro_bias = scaled_normal3(&mut rng, self.gyro_bias);
        let accel_bias = scaled_normal3(&mut rng, self.accel_bias);
        let root = self.dt.sqrt();
        ImuState {
            rng,
            since_walk: 0,
            white_sd: [self.gyro_noise / root, self.accel_noise / root],
            gyro_bias,
            accel_bias,
        }
    }

    /// The sample at `t` of the true body rates `rates` and specific force `specific_force`;
    /// after a control period's last sample the biases then walk one period. The draws, in this
    /// order: the gyro's white noise, the accelerometer's, and after a period's last sample the
    /// gyro bias's step, the accelerometer bias's (three each, none for a density of zero).
    /// `s` is the state [`Imu::start`] gave for this IMU (it keeps the white noises'
    /// deviations).
    #[inline]
    pub fn sample(
        &self,
        s: &mut ImuState,
        t: f64,
        rates: &Vector3<f64>,
        specific_force: &Vector3<f64>,
    ) -> ImuReading {
        let [gyro_sd, accel_sd] = s.white_sd;
        // The generator is drawn from as a local and written back once: through `s` its state
        // would be stored after each of the sample's draws and loaded before the next.
        let mut local = s.rng.clone();
        let rng = &mut local;
        let gyro = rates + s.gyro_bias + scaled_normal3(rng, gyro_sd);
        let accel = specific_force + s.accel_bias + scaled_normal3(rng, accel_sd);
        s.since_walk += 1;
        if s.since_walk >= self.walk_every {
            s.since_walk = 0;
            let root = (self.walk_every as f64 * self.dt).sqrt();
            s.gyro_bias += scaled_normal3(rng, self.gyro_walk * root);
            s.accel_bias += scaled_normal3(rng, self.accel_walk * root);
        }
        s.rng = local;
        ImuReading { t, gyro, accel }
    }

    /// What this IMU reads at rest for `duration_s` before the run, its state `s` at the run's
    /// start (the turn-on biases, held: their walk over a few seconds is a ten-thousandth of
    /// their spread) under the true specific force at rest `specific_force` (gravity in body
    /// axes): the means of the samples of that span, each sample's white noise drawn from `rng`
    /// (at least one sample).
    pub fn at_rest(
        &self,
        s: &ImuState,
        mut rng: NoiseRng,
        specific_force: &Vector3<f64>,
        duration_s: f64,
    ) -> AtRest {
        let n = (duration_s / self.dt).round().max(1.0) as usize;
        let [gyro_sd, accel_sd] = s.white_sd;
        let (mut gyro, mut accel) = (Vector3::zeros(), Vector3::zeros());
        for _ in 0..n {
            gyro += scaled_normal3(&mut rng, gyro_sd);
            accel += scaled_normal3(&mut rng, accel_sd);
        }
        let k = 1.0 / n as f64;
        AtRest {
            gyro_mean: s.gyro_bias + gyro * k,
            accel_mean: specific_force + s.accel_bias + accel * k,
            duration_s: n as f64 * self.dt,
        }
    }

    /// The estimator's tuning for this IMU: its densities and turn-on bias uncertainty (floored
    /// at 1e-9: a perfectly known bias would make the filter's covariance singular), gravity
    /// `gravity`.
    pub fn estimator_config(&self, gravity: f64) -> EstimatorConfig {
        let mut c = EstimatorConfig {
            gravity,
            gyro_noise_density: self.gyro_noise.max(1e-12),
            accel_noise_density: self.accel_noise.max(1e-12),
            gyro_bias_random_walk: self.gyro_walk,
            accel_bias_random_walk: self.accel_walk,
            ..EstimatorConfig::default()
        };
        c.initial_std.gyro_bias = self.gyro_bias.max(1e-9);
        c.initial_std.accel_bias = self.accel_bias.max(1e-9);
        c
    }

    /// Report the IMU's numbers (SI) as `sensors.imu.<name>`.
    pub fn visit_params(&self, visit: &mut dyn FnMut(&str, f64)) {
        visit("sensors.imu.rate_hz", 1.0 / self.dt);
        visit("sensors.imu.gyro_noise_rad_s_rthz", self.gyro_noise);
        visit("sensors.imu.accel_noise_m_s2_rthz", self.accel_noise);
        visit("sensors.imu.gyro_bias_walk_rad_s2_rthz", self.gyro_walk);
        visit("sensors.imu.accel_bias_walk_m_s3_rthz", self.accel_walk);
        visit("sensors.imu.gyro_bias_rad_s", self.gyro_bias);
        visit("sensors.imu.accel_bias_m_s2", self.accel_bias);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::{noise_rng, normal3};

    #[test]
    fn a_sample_draws_its_white_noise_at_the_deviation_of_the_imu_that_started_it() {
        let built = ImuConfig::default().build(0.02, 0.002).unwrap();
        // Densities changed after the build, as `SensorConfig::build`'s `noise_scale` does.
        let imu = Imu {
            gyro_noise: built.gyro_noise * 3.0,
            accel_noise: built.accel_noise * 0.5,
            ..built
        };
        let mut s = imu.start(noise_rng(7, 1));
        let mut rng = s.rng.clone();
        let (rates, f) = (Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.2, 0.0, 9.8));
        let (bg, ba) = (s.gyro_bias, s.accel_bias);
        let r = imu.sample(&mut s, 0.0, &rates, &f);
        // The general form: `σ/√Δ` of this IMU's numbers, at the sample.
        let root = imu.dt.sqrt();
        assert_eq!(
            r.gyro,
            rates + bg + normal3(&mut rng) * (imu.gyro_noise / root)
        );
        assert_eq!(
            r.accel,
            f + ba + normal3(&mut rng) * (imu.accel_noise / root)
        );
    }
}
