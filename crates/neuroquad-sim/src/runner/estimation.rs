//! The estimator stage of the loop (plant -> sensors -> estimator -> controller;
//! `docs/src/design/actuators-sensors.md`): what the controller receives as "the state" at `t_k`,
//! chosen by `[estimator] kind`:
//!
//! | kind | the controller receives |
//! | --- | --- |
//! | `truth` | the true state (the paper's idealised loop) |
//! | `noisy` | the true state plus the white noise of `[sensors]` (`position_std_m`, ...), drawn at `t_k` |
//! | `ekf` | the estimate of `neuroquad_core::estimator::Estimator` (the error-state EKF that would fly), fed by the simulated IMU and the position (and mocap attitude) frames with their latency |
//!
//! `kind` is optional: without it a scenario whose `[sensors]` sets white noise flies `noisy`
//! (what such scenarios have always meant), any other `truth`. Nothing set is dropped: white noise with
//! `kind = "truth"` or `"ekf"` is an error, and `ekf` needs `[sensors.imu]` and
//! `[sensors.position]`.
//!
//! The `ekf` filter is tuned with the simulated IMU's own numbers (a well-tuned filter: its
//! densities, random walks and turn-on bias uncertainty), gravity of `[airframe]`, and starts at
//! the true initial state with its default initial uncertainty (1 cm, 1 cm/s, 0.01 rad: a
//! vehicle on a surveyed pad). Each IMU sample propagates it at the sample's instant; each
//! frame is fused at the first IMU instant at or after its arrival, told its true age
//! (`t_now − t_valid`: mocap frames carry time stamps), and the filter replays the samples
//! since (once per frame: a mocap frame's position and attitude are one pose update). An estimator that refuses an input ends the run with its reason.

use super::Simulation;
use crate::error::ConfigError;
use crate::plant::{MassProps, PlantInput, PlantState};
use crate::sensors::{Readings, SensorConfig, SensorState, Sensors};
use nalgebra::Vector3;
use neuroquad_core::controller::{ImuBias, ImuMeasurement, Measurements, PositionFix};
use neuroquad_core::estimator::{
    Estimator, EstimatorError, ImuSample, Init, PoseMeasurement, PositionMeasurement,
    DEFAULT_HISTORY,
};
use neuroquad_core::model::Trig;
use neuroquad_core::state::State;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// What the controller receives (`[estimator] kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorKind {
    /// The true state.
    Truth,
    /// The true state plus `[sensors]` white noise.
    Noisy,
    /// The on-board error-state EKF on the simulated IMU and position frames.
    Ekf,
}

impl EstimatorKind {
    /// The name as written in a scenario.
    pub fn name(self) -> &'static str {
        match self {
            EstimatorKind::Truth => "truth",
            EstimatorKind::Noisy => "noisy",
            EstimatorKind::Ekf => "ekf",
        }
    }
}

/// The `[estimator]` section.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorConfig {
    /// `"truth"`, `"noisy"` or `"ekf"`; absent: `noisy` if `[sensors]` sets white noise, else
    /// `truth`.
    pub kind: Option<EstimatorKind>,
}

impl EstimatorConfig {
    /// The kind that flies with the sensors `sensors`.
    pub fn resolve(&self, sensors: &SensorConfig) -> EstimatorKind {
        self.kind.unwrap_or(if sensors.is_noiseless() {
            EstimatorKind::Truth
        } else {
            EstimatorKind::Noisy
        })
    }

    /// Check the kind against the sensors (`built` from `sensors`). Errors carry the full
    /// dotted key (`estimator.kind`, `sensors.position_std_m`, `sensors.position.latency_s`).
    pub fn validate(&self, sensors: &SensorConfig, built: &Sensors) -> Result<(), ConfigError> {
        let kind = self.resolve(sensors);
        if let (Some(k), Some((key, v))) = (self.kind, sensors.white_noise_key()) {
            if k != EstimatorKind::Noisy {
                return Err(ConfigError::new(
                    format!("sensors.{key}"),
                    format!(
                        "white noise on the state ({v}) is what the `noisy` estimator gives the controller; with estimator.kind = \"{}\" it would be ignored: set kind = \"noisy\" or remove the key",
                        k.name()
                    ),
                ));
            }
        }
        if kind != EstimatorKind::Ekf {
            return Ok(());
        }
        let (Some(imu), Some(pos)) = (&built.imu, &built.position) else {
            return Err(ConfigError::new(
                "estimator.kind",
                "`ekf` fuses an IMU with position frames: add [sensors.imu] and [sensors.position]",
            ));
        };
        let max_dt = neuroquad_core::estimator::EstimatorConfig::default().max_imu_dt;
        if imu.dt > max_dt {
            return Err(ConfigError::new(
                "sensors.imu.rate_hz",
                format!(
                    "the ekf estimator needs IMU samples at least every {max_dt} s (got {} s)",
                    imu.dt
                ),
            ));
        }
        if pos.period < imu.dt - 1e-12 {
            return Err(ConfigError::new(
                "sensors.position.rate_hz",
                format!(
                    "the ekf estimator fuses at most one frame per IMU interval: {} Hz is above the IMU's {} Hz",
                    1.0 / pos.period,
                    1.0 / imu.dt
                ),
            ));
        }
        // A frame reaches the filter at the first IMU instant after its latency: up to one
        // interval older than that, which the filter's history must still cover.
        let covered = (DEFAULT_HISTORY - 1) as f64 * imu.dt;
        if pos.latency_s + imu.dt > covered + 1e-12 {
            return Err(ConfigError::new(
                "sensors.position.latency_s",
                format!(
                    "{} s (plus one IMU interval) is older than the {covered} s the estimator's history covers at {} Hz",
                    pos.latency_s,
                    1.0 / imu.dt
                ),
            ));
        }
        Ok(())
    }
}

/// The filter a simulation's episodes start from (`None` unless the kind is `ekf`): validated
/// once, cloned per episode.
pub(crate) fn ekf_template(
    kind: EstimatorKind,
    sensors: &Sensors,
    gravity: f64,
    initial: &State,
) -> Result<Option<Box<Estimator>>, ConfigError> {
    let (EstimatorKind::Ekf, Some(imu)) = (kind, &sensors.imu) else {
        return Ok(None);
    };
    let cfg = imu.estimator_config(gravity);
    let init = Init::new(*initial);
    let init = Init {
        std: cfg.initial_std,
        ..init
    };
    Estimator::new(cfg, &init)
        .map(|e| Some(Box::new(e)))
        .map_err(|e| ConfigError::new("estimator", e.to_string()))
}

/// One run's flight software below the controller: the sensors' state, the filter, the white
/// noise stream, and the readings of the period.
#[derive(Debug, Clone)]
pub(crate) struct OnBoard {
    sensors: SensorState,
    ekf: Option<Box<Estimator>>,
    white: ChaCha8Rng,
    readings: Readings,
    arrivals: u32,
    measurements: Measurements,
}

impl OnBoard {
    /// The flight software of a run of `sim` seeded from `seed`.
    pub fn new(sim: &Simulation, seed: u64) -> Self {
        OnBoard {
            sensors: sim.sensors.start(seed),
            ekf: sim.ekf.clone(),
            white: white_stream(seed),
            readings: Readings::default(),
            arrivals: 0,
            measurements: Measurements::EMPTY,
        }
    }

    /// Start again from `t = 0` with `seed` (the filter is reset in place: no heap).
    pub fn reset(&mut self, sim: &Simulation, seed: u64) {
        self.sensors = sim.sensors.start(seed);
        if let (Some(e), Some(t)) = (&mut self.ekf, &sim.ekf) {
            e.clone_from(t);
        }
        self.white = white_stream(seed);
        self.readings = Readings::default();
        self.arrivals = 0;
        self.measurements = Measurements::EMPTY;
    }

    /// The filter, when the kind is `ekf`.
    pub fn estimator(&self) -> Option<&Estimator> {
        self.ekf.as_deref()
    }

    /// The sensors' state.
    pub fn sensors(&self) -> &SensorState {
        &self.sensors
    }

    /// A control period starts.
    #[inline]
    pub fn begin_period(&mut self) {
        self.arrivals = 0;
        self.measurements.clear_imu();
    }

    /// The sensors and the filter at the end of global sub-step `n` (time `t`), in plant state
    /// `s` under the input `u` held over that sub-step. Errors are the filter's refusals.
    #[allow(clippy::too_many_arguments)]
    pub fn after_substep(
        &mut self,
        sim: &Simulation,
        n: u64,
        t: f64,
        s: &PlantState,
        trig: &Trig,
        u: &PlantInput,
        mass: &MassProps,
    ) -> Result<(), String> {
        let sensors = &sim.sensors;
        let OnBoard {
            sensors: st,
            ekf,
            readings,
            arrivals,
            measurements,
            ..
        } = self;
        if let (Some(p), Some(ps)) = (&sensors.position, &mut st.position) {
            if on_grid(n, p.every) {
                p.take(ps, t, &s.body);
            }
        }
        let mut imu_due = false;
        if let (Some(imu), Some(is)) = (&sensors.imu, &mut st.imu) {
            if on_grid(n, imu.every) {
                imu_due = true;
                let f = sim.plant.specific_force(mass, t, s, trig, u);
                let r = imu.sample(is, t, &s.body.rates(), &f);
                readings.imu = Some(r);
                measurements.push_imu(ImuMeasurement {
                    t: r.t,
                    gyro: r.gyro,
                    specific_force: r.accel,
                });
                if let Some(e) = ekf {
                    e.propagate(&ImuSample {
                        gyro: r.gyro,
                        accel: r.accel,
                        dt: imu.dt,
                    })
                    .map_err(|e| {
                        format!("estimator refused the IMU sample at t = {t:.3} s: {e}")
                    })?;
                }
            }
        }
        if let (Some(p), Some(ps)) = (&sensors.position, &mut st.position) {
            if imu_due || sensors.imu.is_none() {
                let mut failed = None;
                p.deliver(ps, t, |fix| {
                    readings.fix = Some(*fix);
                    *arrivals += 1;
                    if let (Some(e), None) = (ekf.as_mut(), &failed) {
                        failed = fuse(e, fix, t, p.std_m, p.attitude_std_rad).err();
                    }
                });
                if let Some(e) = failed {
                    return Err(e);
                }
            }
        }
        Ok(())
    }

    /// What the controller receives at the control instant `t` whose true state is `x`.
    pub fn estimate(&mut self, sim: &Simulation, t: f64, x: &State) -> State {
        self.readings.arrivals = sim.sensors.position.is_some().then_some(self.arrivals);
        self.measurements.fix = self.readings.fix.map(|f| PositionFix {
            position: f.position,
            attitude: f.attitude,
            age_s: (t - f.t_valid).max(0.0),
            new: self.arrivals > 0,
        });
        self.measurements.bias = self.ekf.as_deref().map(|e| ImuBias {
            gyro: e.gyro_bias(),
            accel: e.accel_bias(),
        });
        match (sim.estimator, &self.ekf) {
            (EstimatorKind::Ekf, Some(e)) => e.state(),
            (EstimatorKind::Noisy, _) if !sim.scenario.sensors.is_noiseless() => {
                sim.sensors.white_noise(x, &mut self.white)
            }
            _ => *x,
        }
    }

    /// The controller's measurements at the last control instant: the IMU samples of the
    /// period that ended there and the latest fix with its age (empty without sensors).
    pub fn measurements(&self) -> &Measurements {
        &self.measurements
    }

    /// The raw measurements held at the last control instant.
    pub fn readings(&self) -> &Readings {
        &self.readings
    }
}

/// Whether global sub-step `n` ends on a sensor's grid of `every` sub-steps.
// `u64::is_multiple_of` is newer than the workspace's rust-version (1.80).
#[allow(clippy::manual_is_multiple_of)]
#[inline]
fn on_grid(n: u64, every: usize) -> bool {
    n % every as u64 == 0
}

/// The white-noise stream of the `noisy` estimator (the stream the sensor noise always had).
fn white_stream(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(super::derive_seed(seed, super::stream::SENSORS))
}

/// Fuse one frame delivered at `t` (the filter's latest IMU instant): a mocap frame's position
/// and attitude together (one replay of the latency window: `Estimator::update_pose`, equal to
/// the two updates in turn), a position-only frame alone.
fn fuse(
    e: &mut Estimator,
    fix: &crate::sensors::Fix,
    t: f64,
    std_m: f64,
    attitude_std: Option<f64>,
) -> Result<(), String> {
    let latency_s = (t - fix.t_valid).max(0.0);
    let refused = |what: &str, err: EstimatorError| {
        format!(
            "estimator refused the {what} frame of t = {:.3} s at t = {t:.3} s: {err}",
            fix.t_valid
        )
    };
    let position_std = Vector3::repeat(std_m.max(1e-9));
    match (fix.attitude, attitude_std) {
        (Some(q), Some(sd)) => e
            .update_pose(&PoseMeasurement {
                position: fix.position,
                position_std,
                attitude: q,
                attitude_std: sd.max(1e-9),
                latency_s,
            })
            .map(|_| ())
            .map_err(|err| refused("pose", err)),
        _ => e
            .update_position(&PositionMeasurement {
                position: fix.position,
                std: position_std,
                latency_s,
            })
            .map(|_| ())
            .map_err(|err| refused("position", err)),
    }
}
