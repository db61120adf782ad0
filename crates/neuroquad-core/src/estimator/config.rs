//! The estimator's tuning: IMU noise in datasheet units, the initial uncertainty, and their
//! validation.
//!
//! Defaults describe a Bosch BMI088, the IMU of many small flight controllers (Crazyflie 2.1,
//! Pixhawk 4/6 class boards):
//!
//! | quantity | default | source |
//! | --- | --- | --- |
//! | gyro noise density | 0.014 deg/s/√Hz = 2.443e-4 rad/s/√Hz | BMI088 data sheet BST-BMI088-DS001, gyroscope "rate noise density" (typ.) |
//! | accelerometer noise density | 190 µg/√Hz = 1.863e-3 m/s²/√Hz | same data sheet, accelerometer output noise density at ±3 g: 160 µg/√Hz on x, y, 190 on z; we take the worst axis for all three |
//! | gyro bias random walk | 1.9393e-5 rad/s²/√Hz | the data sheet gives none; Allan-variance value of the ADIS16448 in the EuRoC MAV data set's `imu0/sensor.yaml` (Kalibr's reference IMU, the number visual-inertial projects start from) |
//! | accelerometer bias random walk | 3.0e-3 m/s³/√Hz | same EuRoC / Kalibr file |
//! | initial gyro bias std | 1 deg/s = 0.01745 rad/s | BMI088 zero-rate offset (typ. ±1 deg/s) |
//! | initial accelerometer bias std | 20 mg = 0.196 m/s² | BMI088 accelerometer offset (typ. 20 mg) |
//! | gravity | 10 m/s² | Table II of the paper (the truth plant uses the same value; a real vehicle uses its local g) |
//!
//! A flight controller integrating an ICM-42688-P (2.8 mdeg/s/√Hz, 70 µg/√Hz) would lower the
//! white-noise densities by about 5 and 2.7; the bias random walks are the numbers most worth
//! measuring on one's own unit (an Allan variance over a few hours at rest).

use crate::real::Real;

/// 1-sigma initial uncertainty per axis of each error-state group (the initial covariance is
/// diagonal with these squared).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialStd {
    /// Position, m.
    pub position: Real,
    /// Velocity, m/s (isotropic, so the same in inertial and body axes).
    pub velocity: Real,
    /// Attitude, rad (each component of the local rotation-vector error).
    pub attitude: Real,
    /// Gyro bias, rad/s.
    pub gyro_bias: Real,
    /// Accelerometer bias, m/s^2.
    pub accel_bias: Real,
}

impl Default for InitialStd {
    /// A vehicle at rest on a known pad: 1 cm, 1 cm/s, 0.01 rad (0.6 deg), and the BMI088's
    /// typical offsets (1 deg/s, 20 mg) for the biases.
    fn default() -> Self {
        InitialStd {
            position: 0.01,
            velocity: 0.01,
            attitude: 0.01,
            gyro_bias: (1.0 as Real).to_radians(),
            accel_bias: 20e-3 * G0,
        }
    }
}

impl InitialStd {
    fn fields(&self) -> [(&'static str, Real); 5] {
        [
            ("initial_std.position", self.position),
            ("initial_std.velocity", self.velocity),
            ("initial_std.attitude", self.attitude),
            ("initial_std.gyro_bias", self.gyro_bias),
            ("initial_std.accel_bias", self.accel_bias),
        ]
    }

    /// Every field finite and strictly positive, and so its square, the variance `P` starts
    /// from (a zero variance would make `P` singular; a std of 1e200 squares to infinity, one
    /// of 1e-200 to zero).
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (name, v) in self.fields() {
            if !v.is_finite() || !(v * v).is_finite() {
                return Err(ConfigError::NotFinite(name));
            }
            if v <= 0.0 || v * v <= 0.0 {
                return Err(ConfigError::NotPositive(name));
            }
        }
        Ok(())
    }
}

/// Standard gravity, m/s^2, used only to convert the data sheet's `g` units.
const G0: Real = 9.80665;

/// Tuning of the error-state EKF. Units are the data sheets': white-noise *densities* and bias
/// random-walk densities, not per-sample standard deviations (the filter converts them for each
/// sample's own `dt`, see the module doc of [`crate::estimator`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorConfig {
    /// Gravitational acceleration, m/s^2 (inertial `-z`).
    pub gravity: Real,
    /// Gyro white-noise density `sigma_g`, rad/s/√Hz (angle random walk).
    pub gyro_noise_density: Real,
    /// Accelerometer white-noise density `sigma_a`, m/s^2/√Hz (velocity random walk).
    pub accel_noise_density: Real,
    /// Gyro bias random-walk density `sigma_bg`, rad/s^2/√Hz (0: a constant bias).
    pub gyro_bias_random_walk: Real,
    /// Accelerometer bias random-walk density `sigma_ba`, m/s^3/√Hz (0: a constant bias).
    pub accel_bias_random_walk: Real,
    /// Longest IMU interval accepted, s: a longer gap is refused (the linearisation is no longer
    /// trustworthy; re-initialise instead).
    pub max_imu_dt: Real,
    /// Chi-square gate on the normalised innovation squared of each 3-D update
    /// (`f64::INFINITY`: no gate). 16.27 is the 99.9 % point for 3 degrees of freedom.
    pub innovation_gate: Real,
    /// Floor on each diagonal entry of `P` after an update (state units squared).
    pub variance_floor: Real,
    /// Initial uncertainty used by [`crate::estimator::Init::new`].
    pub initial_std: InitialStd,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        EstimatorConfig {
            gravity: crate::params::QBALL_X4.gravity,
            gyro_noise_density: (0.014 as Real).to_radians(),
            accel_noise_density: 190e-6 * G0,
            gyro_bias_random_walk: 1.9393e-5,
            accel_bias_random_walk: 3.0e-3,
            max_imu_dt: 0.05,
            innovation_gate: Real::INFINITY,
            variance_floor: 1e-18,
            initial_std: InitialStd::default(),
        }
    }
}

/// Why a configuration was refused: the field, by name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConfigError {
    /// The field is NaN or infinite.
    NotFinite(&'static str),
    /// The field must be strictly positive.
    NotPositive(&'static str),
    /// The field must be zero or positive.
    Negative(&'static str),
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ConfigError::NotFinite(k) => write!(f, "{k}: must be a finite number"),
            ConfigError::NotPositive(k) => write!(f, "{k}: must be greater than zero"),
            ConfigError::Negative(k) => write!(f, "{k}: must not be negative"),
        }
    }
}

impl EstimatorConfig {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive: [(&'static str, Real); 5] = [
            ("gravity", self.gravity),
            ("gyro_noise_density", self.gyro_noise_density),
            ("accel_noise_density", self.accel_noise_density),
            ("max_imu_dt", self.max_imu_dt),
            ("variance_floor", self.variance_floor),
        ];
        let non_negative: [(&'static str, Real); 2] = [
            ("gyro_bias_random_walk", self.gyro_bias_random_walk),
            ("accel_bias_random_walk", self.accel_bias_random_walk),
        ];
        for (name, v) in positive.iter().chain(non_negative.iter()) {
            if !v.is_finite() {
                return Err(ConfigError::NotFinite(name));
            }
        }
        for (name, v) in positive {
            if v <= 0.0 {
                return Err(ConfigError::NotPositive(name));
            }
        }
        for (name, v) in non_negative {
            if v < 0.0 {
                return Err(ConfigError::Negative(name));
            }
        }
        // The gate may be infinite (off) but not NaN, zero or negative.
        if self.innovation_gate.is_nan() {
            return Err(ConfigError::NotFinite("innovation_gate"));
        }
        if self.innovation_gate <= 0.0 {
            return Err(ConfigError::NotPositive("innovation_gate"));
        }
        self.initial_std.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_convert_the_data_sheet_units() {
        let c = EstimatorConfig::default();
        c.validate().unwrap();
        // 0.014 deg/s/√Hz and 190 µg/√Hz by hand.
        assert!((c.gyro_noise_density - 2.443461e-4).abs() < 1e-9);
        assert!((c.accel_noise_density - 1.8632635e-3).abs() < 1e-9);
        assert!((c.initial_std.accel_bias - 0.196133).abs() < 1e-9);
    }

    #[test]
    fn each_bad_field_is_named() {
        let d = EstimatorConfig::default;
        let cases = [
            (
                EstimatorConfig {
                    gyro_noise_density: 0.0,
                    ..d()
                },
                ConfigError::NotPositive("gyro_noise_density"),
            ),
            (
                EstimatorConfig {
                    accel_bias_random_walk: -1.0,
                    ..d()
                },
                ConfigError::Negative("accel_bias_random_walk"),
            ),
            (
                EstimatorConfig {
                    gravity: Real::NAN,
                    ..d()
                },
                ConfigError::NotFinite("gravity"),
            ),
            (
                EstimatorConfig {
                    innovation_gate: Real::NAN,
                    ..d()
                },
                ConfigError::NotFinite("innovation_gate"),
            ),
            (
                EstimatorConfig {
                    initial_std: InitialStd {
                        attitude: 0.0,
                        ..InitialStd::default()
                    },
                    ..d()
                },
                ConfigError::NotPositive("initial_std.attitude"),
            ),
        ];
        for (c, want) in cases {
            assert_eq!(c.validate(), Err(want));
        }
        // Constant biases (zero random walk) and no gate are legitimate.
        EstimatorConfig {
            gyro_bias_random_walk: 0.0,
            innovation_gate: Real::INFINITY,
            ..d()
        }
        .validate()
        .unwrap();
    }
}
