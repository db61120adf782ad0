//! The estimator stage of the loop (plant -> sensors -> estimator -> controller;
//! `docs/src/design/actuators-sensors.md`): what the controller receives as "the state" at `t_k`,
//! chosen by `[estimator] kind`:
//!
//! | kind | the controller receives |
//! | --- | --- |
//! | `truth` | the true state (the paper's idealised loop) |
//! | `noisy` | the true state plus the white noise of `[sensors]` (`position_std_m`, ...), drawn at `t_k` |
//! | `ekf` | the estimate of `neuroquad_core::estimator::Estimator` (the error-state EKF that would fly), fed by the simulated IMU and the position (and mocap attitude) frames with their latency, each frame fused at its instant by replaying the samples since |
//! | `ekf-horizon` | the estimate of `neuroquad_core::estimator::HorizonEstimator`: the same filter run as flight stacks run it (PX4's EKF2), on a delayed horizon at the fusion rate (`fusion_rate_hz`, default 100 Hz) with an output predictor carrying it to the present; no replay |
//!
//! `kind` is optional: without it a scenario whose `[sensors]` sets white noise flies `noisy`
//! (what such scenarios have always meant), any other `truth`. Nothing set is dropped: white noise with
//! `kind = "truth"`, `"ekf"` or `"ekf-horizon"` is an error, both filters need `[sensors.imu]`
//! and `[sensors.position]`, and `fusion_rate_hz` belongs to `ekf-horizon` alone.
//!
//! The `ekf-horizon` filter's horizon stays `[sensors.position] latency_s` plus one IMU interval
//! behind the latest sample (a frame reaches the filter at the first IMU instant after its
//! latency), so every frame is in its queue when the horizon reaches its instant.
//!
//! The `ekf` filter is tuned with the simulated IMU's own numbers (a well-tuned filter: its
//! densities, random walks and turn-on bias uncertainty), gravity of `[airframe]`, and starts at
//! the true initial state with its default initial uncertainty (1 cm, 1 cm/s, 0.01 rad: a
//! vehicle on a surveyed pad), aligned on the means of `alignment_s` of IMU samples at rest
//! before the run (`neuroquad_core::estimator::align`; the samples' noise from the run's
//! `ALIGNMENT` stream, so the flight's own streams are unchanged). Each IMU sample propagates it at the sample's instant; each
//! frame is fused at the first IMU instant at or after its arrival, told its true age
//! (`t_now − t_valid`: mocap frames carry time stamps), and the filter replays the samples
//! since (once per frame: a mocap frame's position and attitude are one pose update). An estimator that refuses an input ends the run with its reason.

use super::single;
use super::Simulation;
use crate::convert::{Narrow, Widen};
use crate::error::ConfigError;
use crate::plant::{FirstStage, MassProps, PlantInput, PlantState};
use crate::scenario::keys;
use crate::sensors::{Readings, SensorConfig, SensorState, Sensors};
use nalgebra::{UnitQuaternion, Vector3};
use neuroquad_core::controller::{ImuBias, ImuMeasurement, Measurements, PositionFix};
use neuroquad_core::estimator::horizon::DEFAULT_CAPACITY as HORIZON_CAPACITY;
use neuroquad_core::estimator::{
    align, AtRest, Cov, Estimator, EstimatorError, HorizonConfig, HorizonEstimator, ImuSample,
    Init, Nominal, PoseMeasurement, PositionMeasurement, DEFAULT_HISTORY,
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
    /// The on-board error-state EKF on the simulated IMU and position frames, replaying the
    /// samples since each frame's instant.
    Ekf,
    /// The same EKF on a delayed horizon at the fusion rate with an output predictor.
    EkfHorizon,
}

impl EstimatorKind {
    /// The name as written in a scenario.
    pub fn name(self) -> &'static str {
        match self {
            EstimatorKind::Truth => "truth",
            EstimatorKind::Noisy => "noisy",
            EstimatorKind::Ekf => "ekf",
            EstimatorKind::EkfHorizon => "ekf-horizon",
        }
    }

    /// True for the kinds that run an on-board filter on the simulated sensors.
    pub fn is_filter(self) -> bool {
        matches!(self, EstimatorKind::Ekf | EstimatorKind::EkfHorizon)
    }
}

/// The `ekf-horizon` filter's fusion rate without `fusion_rate_hz`, Hz (EKF2's 10 ms).
pub const DEFAULT_FUSION_RATE_HZ: f64 = 100.0;

/// The pre-flight alignment without `alignment_s`, s: the vehicle rests this long before the
/// run while the filter averages its IMU (Crazyflie's gyro calibration averages about 1 s).
pub const DEFAULT_ALIGNMENT_S: f64 = 1.0;

/// The longest pre-flight alignment accepted, s.
pub const MAX_ALIGNMENT_S: f64 = 600.0;

/// The `[estimator]` section.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorConfig {
    /// `"truth"`, `"noisy"`, `"ekf"` or `"ekf-horizon"`; absent: `noisy` if `[sensors]` sets
    /// white noise, else `truth`.
    pub kind: Option<EstimatorKind>,
    /// `ekf-horizon`: filter steps per second, Hz (absent: [`DEFAULT_FUSION_RATE_HZ`]; at most
    /// the IMU's rate).
    pub fusion_rate_hz: Option<f64>,
    /// `ekf`, `ekf-horizon`: the pre-flight alignment, s (absent: [`DEFAULT_ALIGNMENT_S`]; 0:
    /// none, the filter starts from its initial uncertainty).
    pub alignment_s: Option<f64>,
    /// The filter's arithmetic: `"f64"` (the default) or `"f32"`, the flight build's single
    /// precision ([`super::single`]).
    pub precision: Option<crate::controllers::Precision>,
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
        // f64 is every other kind's arithmetic too: only f32 without a filter is refused.
        if let (Some(p @ crate::controllers::Precision::F32), false) =
            (self.precision, kind.is_filter())
        {
            return Err(ConfigError::new(
                "estimator.precision",
                format!(
                    "is the filter's arithmetic (\"{}\"), and kind = \"{}\" runs no filter: remove the key or set kind = \"ekf\" or \"ekf-horizon\"",
                    p.name(),
                    kind.name()
                ),
            ));
        }
        if let Some(r) = self.fusion_rate_hz {
            if kind != EstimatorKind::EkfHorizon {
                return Err(ConfigError::new(
                    "estimator.fusion_rate_hz",
                    format!(
                        "the fusion rate belongs to kind = \"ekf-horizon\" (the kind is \"{}\"): remove the key or change the kind",
                        kind.name()
                    ),
                ));
            }
            keys::check("", "estimator.fusion_rate_hz", r)?;
        }
        if let Some(a) = self.alignment_s {
            if !kind.is_filter() {
                return Err(ConfigError::new(
                    "estimator.alignment_s",
                    format!(
                        "the pre-flight alignment belongs to the filters (kind = \"ekf\" or \"ekf-horizon\"; the kind is \"{}\"): remove the key or change the kind",
                        kind.name()
                    ),
                ));
            }
            keys::check("", "estimator.alignment_s", a)?;
        }
        if !kind.is_filter() {
            return Ok(());
        }
        let (Some(imu), Some(pos)) = (&built.imu, &built.position) else {
            return Err(ConfigError::new(
                "estimator.kind",
                format!(
                    "`{}` fuses an IMU with position frames: add [sensors.imu] and [sensors.position]",
                    kind.name()
                ),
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
        if kind == EstimatorKind::EkfHorizon {
            return self.validate_horizon(imu.dt, pos.period, pos.latency_s);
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

impl EstimatorConfig {
    /// The pre-flight alignment, s (0: none).
    pub fn alignment(&self) -> f64 {
        self.alignment_s.unwrap_or(DEFAULT_ALIGNMENT_S)
    }

    /// The fusion period of `ekf-horizon` for an IMU sampled every `imu_dt`: a whole number of
    /// samples, at least one.
    pub fn fusion_period(&self, imu_dt: f64) -> f64 {
        let want = 1.0 / self.fusion_rate_hz.unwrap_or(DEFAULT_FUSION_RATE_HZ);
        (want / imu_dt).round().max(1.0) * imu_dt
    }

    /// `ekf-horizon`'s own limits: the fusion rate at most the IMU's, the frames in flight and
    /// the intervals between the horizon and the present within its rings.
    fn validate_horizon(&self, imu_dt: f64, period: f64, latency: f64) -> Result<(), ConfigError> {
        let rate = self.fusion_rate_hz.unwrap_or(DEFAULT_FUSION_RATE_HZ);
        if rate > 1.0 / imu_dt + 1e-9 {
            return Err(ConfigError::new(
                "estimator.fusion_rate_hz",
                format!(
                    "{rate} Hz is above the IMU's {} Hz: the filter steps at most once per sample",
                    1.0 / imu_dt
                ),
            ));
        }
        let cap = HORIZON_CAPACITY as f64;
        let delay = latency + imu_dt;
        let intervals = (delay / self.fusion_period(imu_dt)).ceil() + 1.0;
        let frames = (delay / period).ceil() + 1.0;
        if intervals > cap || frames > cap {
            return Err(ConfigError::new(
                "sensors.position.latency_s",
                format!(
                    "{latency} s puts the ekf-horizon filter's horizon {intervals} fusion intervals and {frames} frames behind the present; it holds {HORIZON_CAPACITY} of each (raise estimator.fusion_rate_hz's period or use kind = \"ekf\")"
                ),
            ));
        }
        Ok(())
    }
}

/// A run's on-board filter: the replaying EKF or the horizon EKF (boxed: both are large).
#[derive(Debug, Clone)]
pub enum OnBoardFilter {
    /// `ekf`.
    Replay(Box<Estimator>),
    /// `ekf-horizon`.
    Horizon(Box<HorizonEstimator>),
    /// `ekf` in single precision.
    ReplaySingle(Box<neuroquad_core_f32::estimator::Estimator>),
    /// `ekf-horizon` in single precision.
    HorizonSingle(Box<neuroquad_core_f32::estimator::HorizonEstimator>),
}

impl OnBoardFilter {
    /// The estimate the controller receives now.
    pub fn state(&self) -> State {
        match self {
            OnBoardFilter::Replay(e) => e.state(),
            OnBoardFilter::Horizon(e) => e.state(),
            OnBoardFilter::ReplaySingle(e) => e.state().widen(),
            OnBoardFilter::HorizonSingle(e) => e.state().widen(),
        }
    }

    /// The estimated IMU biases (gyro, accelerometer).
    pub fn biases(&self) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            OnBoardFilter::Replay(e) => (e.gyro_bias(), e.accel_bias()),
            OnBoardFilter::Horizon(e) => (e.gyro_bias(), e.accel_bias()),
            OnBoardFilter::ReplaySingle(e) => (e.gyro_bias().widen(), e.accel_bias().widen()),
            OnBoardFilter::HorizonSingle(e) => (e.gyro_bias().widen(), e.accel_bias().widen()),
        }
    }

    /// The nominal state now and its error covariance (the horizon filter's propagated from its
    /// horizon to now: computed on each call).
    pub fn present(&self) -> (Nominal, Cov) {
        match self {
            OnBoardFilter::Replay(e) => (*e.nominal(), *e.covariance()),
            OnBoardFilter::Horizon(e) => (e.output(), e.present_covariance()),
            OnBoardFilter::ReplaySingle(e) => (e.nominal().widen(), e.covariance().widen()),
            OnBoardFilter::HorizonSingle(e) => (e.output().widen(), e.present_covariance().widen()),
        }
    }

    #[inline]
    fn propagate(&mut self, s: &ImuSample) -> Result<(), EstimatorError> {
        match self {
            OnBoardFilter::Replay(e) => e.propagate(s),
            OnBoardFilter::Horizon(e) => e.propagate(s),
            OnBoardFilter::ReplaySingle(e) => e.propagate(&s.narrow()).map_err(|e| e.widen()),
            OnBoardFilter::HorizonSingle(e) => e.propagate(&s.narrow()).map_err(|e| e.widen()),
        }
    }

    fn update_pose(&mut self, m: &PoseMeasurement) -> Result<(), EstimatorError> {
        match self {
            OnBoardFilter::Replay(e) => e.update_pose(m).map(|_| ()),
            OnBoardFilter::Horizon(e) => e.update_pose(m),
            OnBoardFilter::ReplaySingle(e) => e
                .update_pose(&m.narrow())
                .map(|_| ())
                .map_err(|e| e.widen()),
            OnBoardFilter::HorizonSingle(e) => e.update_pose(&m.narrow()).map_err(|e| e.widen()),
        }
    }

    fn update_position(&mut self, m: &PositionMeasurement) -> Result<(), EstimatorError> {
        match self {
            OnBoardFilter::Replay(e) => e.update_position(m).map(|_| ()),
            OnBoardFilter::Horizon(e) => e.update_position(m),
            OnBoardFilter::ReplaySingle(e) => e
                .update_position(&m.narrow())
                .map(|_| ())
                .map_err(|e| e.widen()),
            OnBoardFilter::HorizonSingle(e) => {
                e.update_position(&m.narrow()).map_err(|e| e.widen())
            }
        }
    }

    /// The filter at its start aligned on `rest` (`estimator::align`): restarted at `t = 0`
    /// from the corrected start with the alignment's covariance.
    fn align(&mut self, rest: &AtRest) -> Result<(), EstimatorError> {
        let wide =
            |x: &Nominal, p: &Cov, cfg: &neuroquad_core::estimator::EstimatorConfig, state| {
                let init = Init {
                    state,
                    gyro_bias: x.bg,
                    accel_bias: x.ba,
                    std: cfg.initial_std,
                };
                align(&init, p, cfg, rest)
            };
        match self {
            OnBoardFilter::Replay(e) => {
                let (init, p) = wide(e.nominal(), e.covariance(), e.config(), e.state())?;
                e.reset_with_covariance(&init, &p)
            }
            OnBoardFilter::Horizon(e) => {
                let (x, p) = (e.output(), e.present_covariance());
                let (init, p) = wide(&x, &p, &e.config().filter, e.state())?;
                e.reset_with_covariance(&init, &p)
            }
            // The flight build's arithmetic: the means rounded to f32, aligned in f32.
            OnBoardFilter::ReplaySingle(e) => {
                let (init, p) =
                    single::align(e.nominal(), e.covariance(), e.config(), e.state(), rest)?;
                e.reset_with_covariance(&init, &p).map_err(|e| e.widen())
            }
            OnBoardFilter::HorizonSingle(e) => {
                let (x, p) = (e.output(), e.present_covariance());
                let (init, p) = single::align(&x, &p, &e.config().filter, e.state(), rest)?;
                e.reset_with_covariance(&init, &p).map_err(|e| e.widen())
            }
        }
    }

    /// `self = src` without a new allocation when both are the same kind.
    fn reset_from(&mut self, src: &OnBoardFilter) {
        match (self, src) {
            (OnBoardFilter::Replay(a), OnBoardFilter::Replay(b)) => a.clone_from(b),
            (OnBoardFilter::Horizon(a), OnBoardFilter::Horizon(b)) => a.clone_from(b),
            (OnBoardFilter::ReplaySingle(a), OnBoardFilter::ReplaySingle(b)) => a.clone_from(b),
            (OnBoardFilter::HorizonSingle(a), OnBoardFilter::HorizonSingle(b)) => a.clone_from(b),
            (a, b) => *a = b.clone(),
        }
    }
}

/// The filter a simulation's episodes start from (`None` unless the kind is a filter):
/// validated once, cloned per episode.
pub(crate) fn ekf_template(
    cfg_section: &EstimatorConfig,
    kind: EstimatorKind,
    sensors: &Sensors,
    gravity: f64,
    initial: &State,
) -> Result<Option<OnBoardFilter>, ConfigError> {
    let (true, Some(imu)) = (kind.is_filter(), &sensors.imu) else {
        return Ok(None);
    };
    let cfg = imu.estimator_config(gravity);
    let init = Init::new(*initial);
    let init = Init {
        std: cfg.initial_std,
        ..init
    };
    let refused = |e: EstimatorError| ConfigError::new("estimator", e.to_string());
    let f32_refused = |e: neuroquad_core_f32::estimator::EstimatorError| refused(e.widen());
    let in_f32 = cfg_section.precision == Some(crate::controllers::Precision::F32);
    if kind == EstimatorKind::EkfHorizon {
        let latency = sensors.position.as_ref().map_or(0.0, |p| p.latency_s);
        let h = HorizonConfig {
            filter: cfg,
            fusion_period_s: cfg_section.fusion_period(imu.dt),
            delay_s: latency + imu.dt,
        };
        if in_f32 {
            return neuroquad_core_f32::estimator::HorizonEstimator::new(
                h.narrow(),
                &init.narrow(),
            )
            .map(|e| Some(OnBoardFilter::HorizonSingle(Box::new(e))))
            .map_err(f32_refused);
        }
        return HorizonEstimator::new(h, &init)
            .map(|e| Some(OnBoardFilter::Horizon(Box::new(e))))
            .map_err(refused);
    }
    if in_f32 {
        return neuroquad_core_f32::estimator::Estimator::new(cfg.narrow(), &init.narrow())
            .map(|e| Some(OnBoardFilter::ReplaySingle(Box::new(e))))
            .map_err(f32_refused);
    }
    Estimator::new(cfg, &init)
        .map(|e| Some(OnBoardFilter::Replay(Box::new(e))))
        .map_err(refused)
}

/// One run's flight software below the controller: the sensors' state, the filter, the white
/// noise stream, and the readings of the period.
#[derive(Debug, Clone)]
pub(crate) struct OnBoard {
    sensors: SensorState,
    ekf: Option<OnBoardFilter>,
    white: ChaCha8Rng,
    readings: Readings,
    arrivals: u32,
    measurements: Measurements,
    /// Why the pre-flight alignment was refused (the run fails at its first sub-step).
    refused: Option<String>,
}

impl OnBoard {
    /// The flight software of a run of `sim` seeded from `seed`.
    pub fn new(sim: &Simulation, seed: u64) -> Self {
        let mut o = OnBoard {
            sensors: sim.sensors.start(seed),
            ekf: sim.ekf.clone(),
            white: white_stream(seed),
            readings: Readings::default(),
            arrivals: 0,
            measurements: Measurements::EMPTY,
            refused: None,
        };
        o.align(sim, seed);
        o
    }

    /// Start again from `t = 0` with `seed` (the filter is reset in place: no heap).
    pub fn reset(&mut self, sim: &Simulation, seed: u64) {
        self.sensors = sim.sensors.start(seed);
        if let (Some(e), Some(t)) = (&mut self.ekf, &sim.ekf) {
            e.reset_from(t);
        }
        self.white = white_stream(seed);
        self.readings = Readings::default();
        self.arrivals = 0;
        self.measurements = Measurements::EMPTY;
        self.refused = None;
        self.align(sim, seed);
    }

    /// The pre-flight alignment (`[estimator] alignment_s`): the vehicle at rest at its start
    /// attitude for that long before `t = 0`, its IMU's samples averaged (their noise from the
    /// run's alignment stream) and the filter's start aligned on the means.
    fn align(&mut self, sim: &Simulation, seed: u64) {
        let duration = sim.scenario.estimator.alignment();
        let (Some(e), Some(imu), Some(is), true) = (
            &mut self.ekf,
            &sim.sensors.imu,
            &self.sensors.imu,
            duration > 0.0,
        ) else {
            return;
        };
        let start = &sim.initial;
        let level = UnitQuaternion::from_euler_angles(start.phi, start.theta, start.psi);
        let gravity = level.inverse() * Vector3::new(0.0, 0.0, sim.params.gravity);
        let rng = crate::sensors::noise_rng(seed, super::stream::ALIGNMENT);
        let rest = imu.at_rest(is, rng, &gravity, duration);
        if let Err(err) = e.align(&rest) {
            self.refused = Some(format!("estimator refused the pre-flight alignment: {err}"));
        }
    }

    /// The filter, when the kind is `ekf` or `ekf-horizon`.
    pub fn estimator(&self) -> Option<&OnBoardFilter> {
        self.ekf.as_ref()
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

    /// The sensor work at the end of global sub-step `n`, `None` where there is none (nor an
    /// alignment's refusal waiting to end the run): there the caller computes nothing for it.
    #[inline]
    pub fn due(&self, sim: &Simulation, n: u64) -> Option<Due> {
        let d = Due::at(&sim.sensors, n);
        (self.refused.is_some() || d.take || d.imu || d.deliver).then_some(d)
    }

    /// The sensors and the filter at the end of a global sub-step (time `t`) whose work is
    /// `due` ([`OnBoard::due`]), in plant state `s` under the input `u` held over that
    /// sub-step; the accelerometer's specific force as `force` says. Errors are the filter's
    /// refusals.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn after_substep(
        &mut self,
        sim: &Simulation,
        due: Due,
        t: f64,
        s: &PlantState,
        trig: &Trig,
        u: &PlantInput,
        mass: &MassProps,
        force: Force<'_>,
    ) -> Result<(), String> {
        if let Some(why) = self.refused.take() {
            return Err(why);
        }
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
            if due.take {
                p.take(ps, t, &s.body);
            }
        }
        if let (Some(imu), Some(is)) = (&sensors.imu, &mut st.imu) {
            if due.imu {
                let f = match force {
                    Force::Known(f) => f,
                    Force::AtStepEnd(kept) => {
                        let (f, k) = sim.plant.specific_force_keeping(mass, t, s, trig, u);
                        *kept = k;
                        f
                    }
                    Force::Inside => sim.plant.specific_force_at(mass, t, s, trig, u),
                };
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
            if due.deliver {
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
        self.measurements.bias = self.ekf.as_ref().map(|e| {
            let (gyro, accel) = e.biases();
            ImuBias { gyro, accel }
        });
        match (sim.estimator, &self.ekf) {
            (EstimatorKind::Ekf | EstimatorKind::EkfHorizon, Some(e)) => e.state(),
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

/// The specific force at a sub-step end, as [`OnBoard::after_substep`] is told to get it.
#[derive(Debug)]
pub(crate) enum Force<'a> {
    /// Computed by the caller.
    Known(Vector3<f64>),
    /// At an RK4 step's end: computed there (when the IMU samples), its loads kept here for
    /// the next step's first stage.
    AtStepEnd(&'a mut Option<FirstStage>),
    /// Inside an RK4 step, on its dense output: computed there, nothing kept.
    Inside,
}

/// The sensor work at the end of global sub-step `n`, the one rule [`OnBoard::due`] gives
/// and [`OnBoard::after_substep`] follows.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Due {
    /// The position sensor takes a frame (its own grid).
    take: bool,
    /// The IMU samples (its grid).
    imu: bool,
    /// The position frames due are delivered: at the IMU's instants, or every sub-step without
    /// an IMU.
    deliver: bool,
}

impl Due {
    #[inline]
    fn at(sensors: &Sensors, n: u64) -> Self {
        let imu = sensors.imu.as_ref().is_some_and(|i| on_grid(n, i.every));
        let position = sensors.position.as_ref();
        Due {
            take: position.is_some_and(|p| on_grid(n, p.every)),
            imu,
            deliver: position.is_some() && (imu || sensors.imu.is_none()),
        }
    }
}

/// Whether global sub-step `n` ends on a sensor's grid of `every` sub-steps.
// `u64::is_multiple_of` is newer than the workspace's rust-version (1.80).
#[allow(clippy::manual_is_multiple_of)]
#[inline]
fn on_grid(n: u64, every: usize) -> bool {
    // A sensor at the sub-step rate (the IMU's default) needs no division.
    every == 1 || n % every as u64 == 0
}

/// The white-noise stream of the `noisy` estimator (the stream the sensor noise always had).
fn white_stream(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(super::derive_seed(seed, super::stream::SENSORS))
}

/// Fuse one frame delivered at `t` (the filter's latest IMU instant): a mocap frame's position
/// and attitude together (one replay of the latency window: `Estimator::update_pose`, equal to
/// the two updates in turn), a position-only frame alone.
fn fuse(
    e: &mut OnBoardFilter,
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
            .map_err(|err| refused("pose", err)),
        _ => e
            .update_position(&PositionMeasurement {
                position: fix.position,
                std: position_std,
                latency_s,
            })
            .map_err(|err| refused("position", err)),
    }
}
