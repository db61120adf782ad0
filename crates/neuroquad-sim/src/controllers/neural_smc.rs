//! `[controller.neural_smc]`: the paper's controller and its presets (`neural-smc`,
//! `neural-smc-vehicle`, `neural-smc-literal`, `nominal-smc`), one key per field of
//! [`NeuralSmcConfig`] (see its docs for what each does).
//!
//! The options beyond the paper, each off in `neural-smc` and on in
//! `neural-smc-vehicle` unless said (`docs/src/design/neural-smc-vehicle.md` has what each
//! buys and costs):
//!
//! ```toml
//! [controller.neural_smc]
//! delay_compensation = true   # run the law D periods ahead with the commands in flight
//! lag_compensation = true     # invert the believed rotor lag ...
//! lag_inversion_share = 0.5   # ... by this share of the end-of-period inverse, [0, 1]
//! train_on_delivered = true   # train the identifier on the estimated delivered thrust
//! reaching_rot = 0.6          # S1 contracts by this per step, [0, 1) (0: the paper)
//! reaching_climb = 0.6        # the climb-rate error likewise, [0, 1)
//! rate_observer_gain = 0.3    # body-rate observer gain, (0, 1] (1: the gyro, the paper)
//! speed_terms = true          # drag/flapping regressors in the velocity neurons
//! shape_moving_target = true  # tilt shaper relative to the target's own motion
//! v1_rate_max = inf           # rate bound on v1, rad/s per step, (0, inf] (off in both)
//! v2_rate_max = inf           # rate bound on v2, m/s per step, (0, inf] (off in both)
//! actuator_id = true          # identify the lag and delay on-line around [controller.model]'s
//! actuator_id_tau_ratio = 1.7 # ... candidates tau/r, tau, r tau x delay -1, 0, +1, [1.05, 4]
//! actuator_id_window_s = 2.0  # ... forgetting window of their costs, s, [0.1, 100]
//! imu_disturbance = true      # the velocity disturbance from the IMU (needs train_on_delivered)
//! imu_disturbance_blend_s = 1.0 # ... its mean from the identifier, low-pass time constant, s
//! incremental_moments = false # block B's moments an increment on the measured angular
//!                             # acceleration (INDI inner loop; needs train_on_delivered)
//! incremental_filter_hz = 12.0 # ... cut-off of the filter on gyro and believed moment, Hz
//! correction_filter_hz = 0.0  # low-pass on the tilt law's translational correction, Hz,
//!                             # [0, 1000] (0: off)
//! ```
//!
//! The lap learner (`neuroquad_core::repetitive`, `[controller.neural_smc.repeat]`, see
//! [`RepeatTable`]) is off in every preset: only the scenario knows its lap (`circle_fast`
//! sets `period_s`).
//!
//! The vehicle preset also sets `k1 = 0.7` and the rate neurons' `ekf.q = 6e-8`,
//! `ekf.r = 6e-5`. A key the scenario writes wins over the preset, so each option can be
//! turned off alone (`--set controller.neural_smc.lag_compensation=false`): the ablations.

use super::config::{AngleLawKey, EkfTable, Gain3, RepeatTable, StructureKey};
use crate::error::{above, count, in_range, positive, ConfigError};
use neuroquad_core::block::BlockGains;
use neuroquad_core::ekf::SpeedEkfConfig;
use neuroquad_core::neural::{ActuatorIdConfig, AngleLaw, NeuralSmcConfig};
use neuroquad_core::rhonn::Structure;
use serde::Deserialize;

/// `[controller.neural_smc.ekf_speed]`: the speed terms' weights in the velocity neurons'
/// joint filters (`R`, `η` and the eigenvalue bounds are `ekf_velocity`'s); a missing key
/// keeps the core's default.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeedEkfTable {
    /// Initial variance of each speed-term weight, > 0.
    pub p0: Option<f64>,
    /// Random-walk variance per step of each speed-term weight, >= 0.
    pub q: Option<f64>,
}

impl SpeedEkfTable {
    /// `base` with this table's keys on top.
    pub fn config(&self, base: SpeedEkfConfig) -> SpeedEkfConfig {
        SpeedEkfConfig {
            p0: self.p0.unwrap_or(base.p0),
            q: self.q.unwrap_or(base.q),
        }
    }

    fn validate(&self) -> Result<(), ConfigError> {
        if let Some(v) = self.p0 {
            above("p0", v, 0.0, 1e12)?;
        }
        if let Some(v) = self.q {
            in_range("q", v, 0.0, 1e12)?;
        }
        Ok(())
    }
}

/// `[controller.neural_smc]`: the paper's controller (RHONN + EKF, block control, saturated
/// sliding mode) and its presets. Each key is a field of [`NeuralSmcConfig`]; see its docs.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NeuralSmcTable {
    /// RHONN rate-neuron structure: `"rate-carry"` or `"literal"`.
    pub structure: Option<StructureKey>,
    /// `K1`, attitude error contraction per step, in (0, 1): one number or `[roll, pitch, yaw]`.
    pub k1: Option<Gain3>,
    /// `K2`, position error contraction per step, in (0, 1): one number or `[x, y, z]`.
    pub k2: Option<Gain3>,
    /// `k3`, horizontal velocity error contraction per step of the tilt law, in (0, 1).
    pub k3: Option<f64>,
    /// Angle-reference law: `"look-ahead"` or `"held-one-step"`.
    pub angle_law: Option<AngleLawKey>,
    /// Zero-order-hold correction of block C's velocity references.
    pub zoh_correction: Option<bool>,
    /// Sigmoid slope `β` of the high-order terms, > 0.
    pub beta: Option<f64>,
    /// Largest roll or pitch reference, degrees, in (0, 90).
    pub tilt_max_deg: Option<f64>,
    /// Apply the tilt limit to the total tilt (cone) instead of each axis.
    pub tilt_cone: Option<bool>,
    /// Share of the sliding mode's budget the references' own motion may use, > 0 (`inf`: no
    /// shaping).
    pub tilt_accel_share: Option<f64>,
    /// Moment budget `τ_max` of the rotational sliding mode, N m, > 0.
    pub tau_max_nm: Option<f64>,
    /// Low-pass time constant of the learned terms used by the control law, s, >= 0.
    pub disturbance_tau_s: Option<f64>,
    /// Train the weights on-line.
    pub learning: Option<bool>,
    /// Steps after start during which the law uses the nominal drift.
    pub warmup_steps: Option<u32>,
    /// EKF of the rate neurons `x4..x6`.
    pub ekf: EkfTable,
    /// EKF of the velocity neurons `x10..x12`.
    pub ekf_velocity: EkfTable,
    /// Beyond the paper: speed-dependent terms `Ts |v| v_i`, `Ts v_i` in the velocity neurons
    /// (drag, blade flapping), default off.
    pub speed_terms: Option<bool>,
    /// The speed terms' weights in the velocity neurons' EKF.
    pub ekf_speed: SpeedEkfTable,
    /// Beyond the paper: shape the tilt references relative to their targets' motion.
    pub shape_moving_target: Option<bool>,
    /// Vehicle option: run the law `D` periods ahead with the commands in flight.
    pub delay_compensation: Option<bool>,
    /// Vehicle option: invert the believed rotor lag.
    pub lag_compensation: Option<bool>,
    /// Share of the lag inverse, in [0, 1].
    pub lag_inversion_share: Option<f64>,
    /// Vehicle option: train the identifier on the estimated delivered thrust.
    pub train_on_delivered: Option<bool>,
    /// Rotational reaching law, in [0, 1): one number or `[roll, pitch, yaw]`.
    pub reaching_rot: Option<Gain3>,
    /// Climb-rate reaching law, in [0, 1).
    pub reaching_climb: Option<f64>,
    /// Gain of the body-rate observer, in (0, 1] (1: the measured rates).
    pub rate_observer_gain: Option<f64>,
    /// Rate bound `δ1` of the rotational control `v1` per step, rad/s, (0, inf] (inf: none).
    pub v1_rate_max: Option<f64>,
    /// Rate bound `δ2` of the climb control `v2` per step, m/s, (0, inf] (inf: none).
    pub v2_rate_max: Option<f64>,
    /// The lap learner (off unless `period_s` is set).
    pub repeat: RepeatTable,
    /// Vehicle option: identify the actuators' lag and delay on-line among candidates around
    /// `[controller.model]`'s and compensate with the best.
    pub actuator_id: Option<bool>,
    /// Ratio between neighbouring candidate time constants, in [1.05, 4].
    pub actuator_id_tau_ratio: Option<f64>,
    /// Forgetting window of the candidates' costs, s, in [0.1, 100].
    pub actuator_id_window_s: Option<f64>,
    /// Vehicle option (needs `train_on_delivered`): the velocity disturbance from the IMU's
    /// specific force less the believed delivered thrust, its mean from the identifier.
    pub imu_disturbance: Option<bool>,
    /// Time constant of the low-pass that moves the measured disturbance's mean to the
    /// identifier's, s, in (0, 100].
    pub imu_disturbance_blend_s: Option<f64>,
    /// Vehicle option (needs `train_on_delivered`): block B's moments an increment on the
    /// measured angular acceleration (the disturbance moment from the IMU, INDI's inner loop).
    pub incremental_moments: Option<bool>,
    /// Cut-off of the filter on gyro and believed moment, Hz, in (0, 1000].
    pub incremental_filter_hz: Option<f64>,
    /// Cut-off of the low-pass on the tilt law's translational correction, Hz, in [0, 1000]
    /// (0: off).
    pub correction_filter_hz: Option<f64>,
}

impl NeuralSmcTable {
    /// The configuration: `neuroquad-core`'s defaults with this table's keys on top (initial
    /// weights are the default's; the simulator draws them from the run's seed).
    pub fn config(&self) -> NeuralSmcConfig {
        self.config_over(NeuralSmcConfig::default())
    }

    /// The configuration `d` (a preset's, e.g. [`NeuralSmcConfig::vehicle`]) with this
    /// table's keys on top: a key the scenario sets wins over the preset's value, so each
    /// option of a preset can be turned off in turn (the ablations).
    pub fn config_over(&self, d: NeuralSmcConfig) -> NeuralSmcConfig {
        NeuralSmcConfig {
            structure: match self.structure {
                None => d.structure,
                Some(StructureKey::Literal) => Structure::Literal,
                Some(StructureKey::RateCarry) => Structure::RateCarry,
            },
            gains: BlockGains {
                k1: self.k1.map_or(d.gains.k1, |g| g.values()),
                k2: self.k2.map_or(d.gains.k2, |g| g.values()),
                k3: self.k3.unwrap_or(d.gains.k3),
            },
            ekf: self.ekf.config(d.ekf),
            ekf_velocity: self.ekf_velocity.config(d.ekf_velocity),
            disturbance_tau_s: self.disturbance_tau_s.unwrap_or(d.disturbance_tau_s),
            beta: self.beta.unwrap_or(d.beta),
            tilt_max_rad: self.tilt_max_deg.map_or(d.tilt_max_rad, f64::to_radians),
            tilt_cone: self.tilt_cone.unwrap_or(d.tilt_cone),
            tilt_accel_share: self.tilt_accel_share.unwrap_or(d.tilt_accel_share),
            tau_max_nm: self.tau_max_nm.unwrap_or(d.tau_max_nm),
            initial_weights: d.initial_weights,
            learning: self.learning.unwrap_or(d.learning),
            angle_law: match self.angle_law {
                None => d.angle_law,
                Some(AngleLawKey::LookAhead) => AngleLaw::LookAhead,
                Some(AngleLawKey::HeldOneStep) => AngleLaw::HeldOneStep,
            },
            zoh_correction: self.zoh_correction.unwrap_or(d.zoh_correction),
            warmup_steps: self.warmup_steps.unwrap_or(d.warmup_steps),
            speed_terms: self.speed_terms.unwrap_or(d.speed_terms),
            ekf_speed: self.ekf_speed.config(d.ekf_speed),
            shape_moving_target: self.shape_moving_target.unwrap_or(d.shape_moving_target),
            actuator: d.actuator,
            delay_compensation: self.delay_compensation.unwrap_or(d.delay_compensation),
            lag_compensation: self.lag_compensation.unwrap_or(d.lag_compensation),
            lag_inversion_share: self.lag_inversion_share.unwrap_or(d.lag_inversion_share),
            train_on_delivered: self.train_on_delivered.unwrap_or(d.train_on_delivered),
            reaching_rot: self.reaching_rot.map_or(d.reaching_rot, |g| g.values()),
            reaching_climb: self.reaching_climb.unwrap_or(d.reaching_climb),
            rate_observer_gain: self.rate_observer_gain.unwrap_or(d.rate_observer_gain),
            v_rate_max: [
                self.v1_rate_max.unwrap_or(d.v_rate_max[0]),
                self.v2_rate_max.unwrap_or(d.v_rate_max[1]),
            ],
            repeat: self.repeat.config(d.repeat),
            actuator_id: ActuatorIdConfig {
                enabled: self.actuator_id.unwrap_or(d.actuator_id.enabled),
                tau_ratio: self
                    .actuator_id_tau_ratio
                    .unwrap_or(d.actuator_id.tau_ratio),
                window_s: self.actuator_id_window_s.unwrap_or(d.actuator_id.window_s),
            },
            imu_disturbance: self.imu_disturbance.unwrap_or(d.imu_disturbance),
            imu_disturbance_blend_s: self
                .imu_disturbance_blend_s
                .unwrap_or(d.imu_disturbance_blend_s),
            incremental_moments: self.incremental_moments.unwrap_or(d.incremental_moments),
            incremental_filter_hz: self
                .incremental_filter_hz
                .unwrap_or(d.incremental_filter_hz),
            correction_filter_hz: self.correction_filter_hz.unwrap_or(d.correction_filter_hz),
        }
    }

    /// Check every key that is set; errors name it relative to the table.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let schur = |key: &str, v: f64| {
            if v > 0.0 && v < 1.0 {
                Ok(())
            } else {
                Err(ConfigError::new(
                    key,
                    format!(
                        "must lie strictly between 0 and 1 (a Schur contraction per step; got {v})"
                    ),
                ))
            }
        };
        if let Some(g) = &self.k1 {
            g.check("k1", schur)?;
        }
        if let Some(g) = &self.k2 {
            g.check("k2", schur)?;
        }
        if let Some(v) = self.k3 {
            schur("k3", v)?;
        }
        if let Some(v) = self.beta {
            above("beta", v, 0.0, 100.0)?;
        }
        if let Some(v) = self.tilt_max_deg {
            positive("tilt_max_deg", v)?;
            if v >= 90.0 {
                return Err(ConfigError::new(
                    "tilt_max_deg",
                    format!("must be below 90 degrees (got {v})"),
                ));
            }
        }
        if let Some(v) = self.tilt_accel_share {
            // `inf` is allowed: it turns the reference shaping off.
            if v.is_nan() || v <= 0.0 {
                return Err(ConfigError::new(
                    "tilt_accel_share",
                    format!("must be greater than zero (inf turns the shaping off; got {v})"),
                ));
            }
        }
        if let Some(v) = self.tau_max_nm {
            above("tau_max_nm", v, 0.0, 100.0)?;
        }
        if let Some(v) = self.disturbance_tau_s {
            in_range("disturbance_tau_s", v, 0.0, 100.0)?;
        }
        if let Some(v) = self.warmup_steps {
            count("warmup_steps", v as usize, 0, 1_000_000)?;
        }
        if let Some(v) = self.lag_inversion_share {
            in_range("lag_inversion_share", v, 0.0, 1.0)?;
        }
        // A reaching law contracts the sliding variable by a factor per step: [0, 1).
        let reaching = |key: &str, v: f64| {
            if (0.0..1.0).contains(&v) {
                Ok(())
            } else {
                Err(ConfigError::new(
                    key,
                    format!("must lie in [0, 1) (a contraction per step; 0 is the paper's one-step reach; got {v})"),
                ))
            }
        };
        if let Some(g) = &self.reaching_rot {
            g.check("reaching_rot", reaching)?;
        }
        if let Some(v) = self.reaching_climb {
            reaching("reaching_climb", v)?;
        }
        if let Some(v) = self.rate_observer_gain {
            above("rate_observer_gain", v, 0.0, 1.0)?;
        }
        for (key, v) in [
            ("v1_rate_max", self.v1_rate_max),
            ("v2_rate_max", self.v2_rate_max),
        ] {
            // `inf` is allowed: no bound.
            if let Some(v) = v.filter(|v| *v != f64::INFINITY) {
                above(key, v, 0.0, 1e6)?;
            }
        }
        self.repeat.validate().map_err(|e| e.within("repeat"))?;
        if let Some(v) = self.actuator_id_tau_ratio {
            in_range("actuator_id_tau_ratio", v, 1.05, 4.0)?;
        }
        if let Some(v) = self.actuator_id_window_s {
            in_range("actuator_id_window_s", v, 0.1, 100.0)?;
        }
        if let Some(v) = self.imu_disturbance_blend_s {
            above("imu_disturbance_blend_s", v, 0.0, 100.0)?;
        }
        if let Some(v) = self.incremental_filter_hz {
            above("incremental_filter_hz", v, 0.0, 1000.0)?;
        }
        if let Some(v) = self.correction_filter_hz {
            in_range("correction_filter_hz", v, 0.0, 1000.0)?;
        }
        let d = NeuralSmcConfig::default();
        self.ekf.validate(d.ekf).map_err(|e| e.within("ekf"))?;
        self.ekf_velocity
            .validate(d.ekf_velocity)
            .map_err(|e| e.within("ekf_velocity"))?;
        self.ekf_speed
            .validate()
            .map_err(|e| e.within("ekf_speed"))?;
        Ok(())
    }
}
