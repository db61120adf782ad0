//! The `neural_smc` section: the core's `NeuralSmcConfig` field for field, the paper's law
//! (RHONN structure, eq. 6; block-control gains, eqs. 7-20; the EKF of each neuron group; the
//! saturated sliding mode's budget, eqs. 21-23; the angle-reference law) and every option
//! beyond the paper that flies it on a real vehicle (`neural-smc-vehicle`): the speed terms of
//! the velocity neurons with their EKF tuning, the moving-target tilt shaper, the actuators it
//! believes in (`NqActuatorBelief`, reused from `se3-tuned`), delay and lag compensation,
//! training on the delivered thrust, the reaching laws, the body-rate observer, the rate
//! bound of `v1`, `v2` and the on-line actuator identification (`actuator_id`).
//!
//! The believed actuators are part of this section, as for `se3-tuned`: the core reads them
//! only when a vehicle option is on (`delay_compensation`, `lag_compensation`,
//! `train_on_delivered`), and the simulator fills them from `[controller.model]` for every
//! kind of the family, so `nq_sim_controller_setup` returns them and a round trip is exact.

use super::{bad, flag, non_negative, positive, Invalid, NqActuatorBelief, NqRepetitiveConfig};
use core::ffi::CStr;
use neuroquad_core::block::BlockGains;
use neuroquad_core::ekf::{EkfConfig, SpeedEkfConfig};
use neuroquad_core::neural::{
    ActuatorIdConfig, ActuatorModel, AngleLaw, NeuralSmcConfig, MAX_DELAY_STEPS,
};
use neuroquad_core::rhonn::Structure;

/// The longest transport delay, in control periods, `neural_smc.actuator.delay_steps` may
/// hold (the core's `neural::MAX_DELAY_STEPS`, the simulator's limit of
/// `[controller.model] delay_steps` too; `se3-tuned`'s predictor covers `NQ_MAX_DELAY_STEPS`).
pub const NQ_NEURAL_SMC_MAX_DELAY_STEPS: u32 = 32;
const _: () = assert!(NQ_NEURAL_SMC_MAX_DELAY_STEPS as usize == MAX_DELAY_STEPS);

/// The RHONN rate-neuron structure (`NqNeuralSmcConfig::structure`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NqStructure {
    /// Eq. (6) as printed: the rate neurons carry no x_{4..6,k} term.
    Literal = 0,
    /// The rate neurons also carry x_{4..6,k} with a unit weight (the default).
    RateCarry = 1,
}

/// The roll/pitch reference law (`NqNeuralSmcConfig::angle_law`).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NqAngleLaw {
    /// Block D's rows solved at step k and held one step (the simple law).
    HeldOneStep = 0,
    /// Reference-acceleration feed-forward over the look-ahead window (the default).
    LookAhead = 1,
}

/// Decoupled-EKF tuning of one neuron group (`EkfConfig`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqEkfConfig {
    /// Learning rate eta, > 0.
    pub eta: f64,
    /// Initial covariance P0 = p0 I, in [p_min, p_max].
    pub p0: f64,
    /// Process noise Q = q I, >= 0.
    pub q: f64,
    /// Measurement noise R, > 0.
    pub r: f64,
    /// Floor on the eigenvalues of P, > 0.
    pub p_min: f64,
    /// Ceiling on the eigenvalues of P, >= p_min.
    pub p_max: f64,
}

/// The speed terms' weights in the velocity neurons' joint EKF (`SpeedEkfConfig`; R, eta
/// and the eigenvalue bounds are `ekf_velocity`'s). Read only with `speed_terms` 1.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqSpeedEkfConfig {
    /// Initial variance of each speed-term weight, > 0.
    pub p0: f64,
    /// Random-walk variance per step of each speed-term weight, >= 0.
    pub q: f64,
}

/// The Schur gains of the block transformation (`BlockGains`), each strictly in (0, 1).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqBlockGains {
    /// K1, attitude error contraction per step, [roll, pitch, yaw].
    pub k1: [f64; 3],
    /// K2, position error contraction per step, [x, y, z].
    pub k2: [f64; 3],
    /// k3, horizontal velocity error contraction per step of the tilt law.
    pub k3: f64,
}

/// The `neural_smc` family (`neural-smc`, `neural-smc-literal`, `nominal-smc`,
/// `neural-smc-vehicle`): the core's `NeuralSmcConfig`, field for field (see its documentation
/// for each meaning). The fields from `ekf_speed` on are the options beyond the paper: all off
/// (the paper's law) in every kind's default but `neural-smc-vehicle`'s.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqNeuralSmcConfig {
    /// An `NqStructure` value.
    pub structure: u32,
    /// An `NqAngleLaw` value.
    pub angle_law: u32,
    /// K1, K2, k3.
    pub gains: NqBlockGains,
    /// EKF of the rate neurons x4..x6.
    pub ekf: NqEkfConfig,
    /// EKF of the velocity neurons x10..x12.
    pub ekf_velocity: NqEkfConfig,
    /// Low-pass time constant of the learned velocity terms the law uses, s, >= 0 (0: none).
    pub disturbance_tau_s: f64,
    /// Sigmoid slope beta of the high-order terms, > 0.
    pub beta: f64,
    /// Largest roll or pitch reference, rad, in (0, pi/2).
    pub tilt_max_rad: f64,
    /// Share of the rotational sliding mode's budget the tilt references may use, > 0
    /// (+infinity turns the shaping off).
    pub tilt_accel_share: f64,
    /// Moment budget tau_max of the rotational sliding mode, N m, > 0.
    pub tau_max_nm: f64,
    /// Initial adapted weights [w41, w42, w51, w52, w61, w62, w10_5, w11_5, w12_5]. The
    /// simulator draws them uniformly on [0, 1] from the run's seed (ChaCha8); the default is
    /// 0.5 each. `nq_sim_controller_setup` gives the ones a Rust run of a scenario uses.
    pub initial_weights: [f64; 9],
    /// P0 and Q of the speed terms' weights (with `speed_terms`).
    pub ekf_speed: NqSpeedEkfConfig,
    /// What the controller believes about its actuators (the simulator's
    /// `[controller.model]`): rotor time constant, s, finite and >= 0, and transport delay,
    /// control periods, at most `NQ_NEURAL_SMC_MAX_DELAY_STEPS`. Read only by the vehicle
    /// options (`delay_compensation`, `lag_compensation`, `train_on_delivered`).
    pub actuator: NqActuatorBelief,
    /// Share in [0, 1] of the end-of-period inverse of the believed lag that
    /// `lag_compensation` commands (1: the full inverse; 0: the law's request itself).
    pub lag_inversion_share: f64,
    /// Reaching law of the rotational sliding mode, S1 contracted by this per step, each in
    /// [0, 1) [roll, pitch, yaw] (0: the paper's one-step reach).
    pub reaching_rot: [f64; 3],
    /// Reaching law of the climb rate, in [0, 1) (0: the paper's one-step reach).
    pub reaching_climb: f64,
    /// Gain L of the body-rate observer the law reads, in (0, 1] (1: the measured rates, the
    /// paper).
    pub rate_observer_gain: f64,
    /// Largest change per step of v1 (norm, rad/s) and v2 (m/s), each > 0 (+infinity: no
    /// bound, the paper).
    pub v_rate_max: [f64; 2],
    /// The lap-periodic learner (off at `period_s = 0`).
    pub repeat: NqRepetitiveConfig,
    /// Control steps at the start during which the law uses the nominal drift.
    pub warmup_steps: u32,
    /// 1: the tilt limit applies to the total tilt (cone); 0: per axis.
    pub tilt_cone: u8,
    /// 1: train the weights on-line; 0: frozen at `initial_weights`.
    pub learning: u8,
    /// 1: zero-order-hold correction of block C's velocity references.
    pub zoh_correction: u8,
    /// 1: the velocity neurons carry the speed terms Ts |v| v_i and Ts v_i (drag, flapping).
    pub speed_terms: u8,
    /// 1: shape the tilt references relative to their targets' own motion.
    pub shape_moving_target: u8,
    /// 1: run the law at the state `actuator.delay_steps` periods ahead, predicted with the
    /// commands in flight.
    pub delay_compensation: u8,
    /// 1: command what moves the believed lag's delivered thrust towards the law's request
    /// (`lag_inversion_share` of the inverse).
    pub lag_compensation: u8,
    /// 1: train the identifier on the mean thrust the believed actuators delivered over the
    /// last period instead of the command sent.
    pub train_on_delivered: u8,
    /// 1: identify the actuators on-line among the candidates `actuator` x {1/r, 1, r} in
    /// time constant and {-1, 0, +1} periods of delay, and compensate with the one that
    /// explains the measured body rates best (needs a vehicle option on to act).
    pub actuator_id: u8,
    /// Ratio r between neighbouring candidate time constants of `actuator_id`, in [1.05, 4].
    pub actuator_id_tau_ratio: f64,
    /// Forgetting window of `actuator_id`'s costs, s, in [0.1, 100].
    pub actuator_id_window_s: f64,
    /// 1: the velocity disturbance the law rejects is the IMU's mean specific force less the
    /// believed delivered thrust, its mean moved to the identifier's (needs
    /// `train_on_delivered`; the C ABI's step passes no IMU samples yet, so the law then uses
    /// the learned terms as with 0).
    pub imu_disturbance: u8,
    /// Time constant of the low-pass that moves the measured disturbance's mean to the
    /// identifier's, s, in (0, 100].
    pub imu_disturbance_blend_s: f64,
    /// 1: the rotational sliding mode asks for an increment on the IMU's filtered angular
    /// acceleration, the disturbance moment measured instead of modelled (needs
    /// `train_on_delivered`; without IMU samples, as the C ABI's step passes today, the law
    /// uses the identifier's drift as with 0).
    pub incremental_moments: u8,
    /// Cut-off of the filter on gyro and believed moment of `incremental_moments`, Hz, in
    /// (0, 1000].
    pub incremental_filter_hz: f64,
    /// Cut-off of the low-pass on the tilt law's translational correction (the velocity-error
    /// feedback less the disturbance), Hz, in [0, 1000]; 0 is off.
    pub correction_filter_hz: f64,
}

impl From<EkfConfig> for NqEkfConfig {
    fn from(c: EkfConfig) -> Self {
        let EkfConfig {
            eta,
            p0,
            q,
            r,
            p_min,
            p_max,
        } = c;
        NqEkfConfig {
            eta,
            p0,
            q,
            r,
            p_min,
            p_max,
        }
    }
}

impl From<NqEkfConfig> for EkfConfig {
    fn from(c: NqEkfConfig) -> Self {
        EkfConfig {
            eta: c.eta,
            p0: c.p0,
            q: c.q,
            r: c.r,
            p_min: c.p_min,
            p_max: c.p_max,
        }
    }
}

impl From<SpeedEkfConfig> for NqSpeedEkfConfig {
    fn from(c: SpeedEkfConfig) -> Self {
        let SpeedEkfConfig { p0, q } = c;
        NqSpeedEkfConfig { p0, q }
    }
}

impl From<NqSpeedEkfConfig> for SpeedEkfConfig {
    fn from(c: NqSpeedEkfConfig) -> Self {
        SpeedEkfConfig { p0: c.p0, q: c.q }
    }
}

impl From<ActuatorModel> for NqActuatorBelief {
    /// A delay beyond `u32` (never flown: the core caps it at `MAX_DELAY_STEPS`) saturates.
    fn from(m: ActuatorModel) -> Self {
        let ActuatorModel {
            time_constant_s,
            delay_steps,
        } = m;
        NqActuatorBelief {
            time_constant_s,
            delay_steps: u32::try_from(delay_steps).unwrap_or(u32::MAX),
        }
    }
}

impl From<NqActuatorBelief> for ActuatorModel {
    fn from(b: NqActuatorBelief) -> Self {
        ActuatorModel {
            time_constant_s: b.time_constant_s,
            delay_steps: b.delay_steps as usize,
        }
    }
}

impl From<NeuralSmcConfig> for NqNeuralSmcConfig {
    fn from(c: NeuralSmcConfig) -> Self {
        // Exhaustive: a field added to the core's config fails to compile here.
        let NeuralSmcConfig {
            structure,
            gains: BlockGains { k1, k2, k3 },
            ekf,
            ekf_velocity,
            disturbance_tau_s,
            beta,
            tilt_max_rad,
            tilt_cone,
            tilt_accel_share,
            tau_max_nm,
            initial_weights,
            learning,
            angle_law,
            zoh_correction,
            warmup_steps,
            speed_terms,
            ekf_speed,
            shape_moving_target,
            actuator,
            delay_compensation,
            lag_compensation,
            lag_inversion_share,
            train_on_delivered,
            reaching_rot,
            reaching_climb,
            rate_observer_gain,
            v_rate_max,
            repeat,
            actuator_id,
            imu_disturbance,
            imu_disturbance_blend_s,
            incremental_moments,
            incremental_filter_hz,
            correction_filter_hz,
        } = c;
        NqNeuralSmcConfig {
            structure: match structure {
                Structure::Literal => NqStructure::Literal,
                Structure::RateCarry => NqStructure::RateCarry,
            } as u32,
            angle_law: match angle_law {
                AngleLaw::HeldOneStep => NqAngleLaw::HeldOneStep,
                AngleLaw::LookAhead => NqAngleLaw::LookAhead,
            } as u32,
            gains: NqBlockGains { k1, k2, k3 },
            ekf: ekf.into(),
            ekf_velocity: ekf_velocity.into(),
            disturbance_tau_s,
            beta,
            tilt_max_rad,
            tilt_accel_share,
            tau_max_nm,
            initial_weights,
            ekf_speed: ekf_speed.into(),
            actuator: actuator.into(),
            lag_inversion_share,
            reaching_rot,
            reaching_climb,
            rate_observer_gain,
            v_rate_max,
            repeat: repeat.into(),
            warmup_steps,
            tilt_cone: tilt_cone as u8,
            learning: learning as u8,
            zoh_correction: zoh_correction as u8,
            speed_terms: speed_terms as u8,
            shape_moving_target: shape_moving_target as u8,
            delay_compensation: delay_compensation as u8,
            lag_compensation: lag_compensation as u8,
            train_on_delivered: train_on_delivered as u8,
            actuator_id: actuator_id.enabled as u8,
            actuator_id_tau_ratio: actuator_id.tau_ratio,
            actuator_id_window_s: actuator_id.window_s,
            imu_disturbance: imu_disturbance as u8,
            imu_disturbance_blend_s,
            incremental_moments: incremental_moments as u8,
            incremental_filter_hz,
            correction_filter_hz,
        }
    }
}

impl NqNeuralSmcConfig {
    /// The core's configuration; `None` for an unknown enumeration value or a flag other than
    /// 0/1 ([`validate_neural`] names the field).
    pub fn to_core(&self) -> Option<NeuralSmcConfig> {
        let c = self;
        Some(NeuralSmcConfig {
            structure: match c.structure {
                s if s == NqStructure::Literal as u32 => Structure::Literal,
                s if s == NqStructure::RateCarry as u32 => Structure::RateCarry,
                _ => return None,
            },
            gains: BlockGains {
                k1: c.gains.k1,
                k2: c.gains.k2,
                k3: c.gains.k3,
            },
            ekf: c.ekf.into(),
            ekf_velocity: c.ekf_velocity.into(),
            disturbance_tau_s: c.disturbance_tau_s,
            beta: c.beta,
            tilt_max_rad: c.tilt_max_rad,
            tilt_cone: flag(c.tilt_cone)?,
            tilt_accel_share: c.tilt_accel_share,
            tau_max_nm: c.tau_max_nm,
            initial_weights: c.initial_weights,
            learning: flag(c.learning)?,
            angle_law: match c.angle_law {
                a if a == NqAngleLaw::HeldOneStep as u32 => AngleLaw::HeldOneStep,
                a if a == NqAngleLaw::LookAhead as u32 => AngleLaw::LookAhead,
                _ => return None,
            },
            zoh_correction: flag(c.zoh_correction)?,
            warmup_steps: c.warmup_steps,
            speed_terms: flag(c.speed_terms)?,
            ekf_speed: c.ekf_speed.into(),
            shape_moving_target: flag(c.shape_moving_target)?,
            actuator: c.actuator.into(),
            delay_compensation: flag(c.delay_compensation)?,
            lag_compensation: flag(c.lag_compensation)?,
            lag_inversion_share: c.lag_inversion_share,
            train_on_delivered: flag(c.train_on_delivered)?,
            reaching_rot: c.reaching_rot,
            reaching_climb: c.reaching_climb,
            rate_observer_gain: c.rate_observer_gain,
            v_rate_max: c.v_rate_max,
            repeat: c.repeat.into(),
            actuator_id: ActuatorIdConfig {
                enabled: flag(c.actuator_id)?,
                tau_ratio: c.actuator_id_tau_ratio,
                window_s: c.actuator_id_window_s,
            },
            imu_disturbance: flag(c.imu_disturbance)?,
            imu_disturbance_blend_s: c.imu_disturbance_blend_s,
            incremental_moments: flag(c.incremental_moments)?,
            incremental_filter_hz: c.incremental_filter_hz,
            correction_filter_hz: c.correction_filter_hz,
        })
    }
}

/// `v` strictly inside (0, 1): a Schur contraction per step.
fn schur(v: f64, field: &'static CStr) -> Result<(), Invalid> {
    if v > 0.0 && v < 1.0 {
        Ok(())
    } else {
        Err(bad(field))
    }
}

/// `v` in [0, 1): a reaching law's contraction per step (0: the one-step reach).
fn reaching(v: f64, field: &'static CStr) -> Result<(), Invalid> {
    if (0.0..1.0).contains(&v) {
        Ok(())
    } else {
        Err(bad(field))
    }
}

fn validate_ekf(c: &NqEkfConfig, names: &[&'static CStr; 6]) -> Result<(), Invalid> {
    positive(c.eta, names[0])?;
    positive(c.p_min, names[4])?;
    positive(c.p_max, names[5])?;
    if c.p_max < c.p_min {
        return Err(bad(names[5]));
    }
    if !(c.p0.is_finite() && c.p0 >= c.p_min && c.p0 <= c.p_max) {
        return Err(bad(names[1]));
    }
    non_negative(c.q, names[2])?;
    positive(c.r, names[3])
}

/// Check the `neural_smc` section: the ranges of the simulator's `[controller.neural_smc]` and
/// `[controller.model]` tables (their sanity caps aside: a finite `beta` of 1e3 or a lag of
/// 20 s is the caller's business), finiteness of every number a C caller sets, enumerations
/// and flags. Every field is checked whichever options are on, as the simulator checks every
/// key it is given.
pub(crate) fn validate_neural(c: &NqNeuralSmcConfig) -> Result<(), Invalid> {
    if c.structure > NqStructure::RateCarry as u32 {
        return Err(bad(c"config.neural_smc.structure"));
    }
    if c.angle_law > NqAngleLaw::LookAhead as u32 {
        return Err(bad(c"config.neural_smc.angle_law"));
    }
    const K1: [&CStr; 3] = [
        c"config.neural_smc.gains.k1[0]",
        c"config.neural_smc.gains.k1[1]",
        c"config.neural_smc.gains.k1[2]",
    ];
    const K2: [&CStr; 3] = [
        c"config.neural_smc.gains.k2[0]",
        c"config.neural_smc.gains.k2[1]",
        c"config.neural_smc.gains.k2[2]",
    ];
    for i in 0..3 {
        schur(c.gains.k1[i], K1[i])?;
        schur(c.gains.k2[i], K2[i])?;
    }
    schur(c.gains.k3, c"config.neural_smc.gains.k3")?;
    validate_ekf(
        &c.ekf,
        &[
            c"config.neural_smc.ekf.eta",
            c"config.neural_smc.ekf.p0",
            c"config.neural_smc.ekf.q",
            c"config.neural_smc.ekf.r",
            c"config.neural_smc.ekf.p_min",
            c"config.neural_smc.ekf.p_max",
        ],
    )?;
    validate_ekf(
        &c.ekf_velocity,
        &[
            c"config.neural_smc.ekf_velocity.eta",
            c"config.neural_smc.ekf_velocity.p0",
            c"config.neural_smc.ekf_velocity.q",
            c"config.neural_smc.ekf_velocity.r",
            c"config.neural_smc.ekf_velocity.p_min",
            c"config.neural_smc.ekf_velocity.p_max",
        ],
    )?;
    non_negative(c.disturbance_tau_s, c"config.neural_smc.disturbance_tau_s")?;
    positive(c.beta, c"config.neural_smc.beta")?;
    super::tilt(c.tilt_max_rad, c"config.neural_smc.tilt_max_rad")?;
    // +infinity is allowed: it turns the reference shaping off.
    if c.tilt_accel_share.is_nan() || c.tilt_accel_share <= 0.0 {
        return Err(bad(c"config.neural_smc.tilt_accel_share"));
    }
    positive(c.tau_max_nm, c"config.neural_smc.tau_max_nm")?;
    if !crate::types::all_finite(&c.initial_weights) {
        return Err(bad(c"config.neural_smc.initial_weights"));
    }
    positive(c.ekf_speed.p0, c"config.neural_smc.ekf_speed.p0")?;
    non_negative(c.ekf_speed.q, c"config.neural_smc.ekf_speed.q")?;
    non_negative(
        c.actuator.time_constant_s,
        c"config.neural_smc.actuator.time_constant_s",
    )?;
    if c.actuator.delay_steps > NQ_NEURAL_SMC_MAX_DELAY_STEPS {
        return Err(bad(c"config.neural_smc.actuator.delay_steps"));
    }
    if !(0.0..=1.0).contains(&c.lag_inversion_share) {
        return Err(bad(c"config.neural_smc.lag_inversion_share"));
    }
    const ROT: [&CStr; 3] = [
        c"config.neural_smc.reaching_rot[0]",
        c"config.neural_smc.reaching_rot[1]",
        c"config.neural_smc.reaching_rot[2]",
    ];
    for (v, name) in c.reaching_rot.iter().zip(ROT) {
        reaching(*v, name)?;
    }
    reaching(c.reaching_climb, c"config.neural_smc.reaching_climb")?;
    if !(c.rate_observer_gain > 0.0 && c.rate_observer_gain <= 1.0) {
        return Err(bad(c"config.neural_smc.rate_observer_gain"));
    }
    const RATE: [&CStr; 2] = [
        c"config.neural_smc.v_rate_max[0]",
        c"config.neural_smc.v_rate_max[1]",
    ];
    for (v, name) in c.v_rate_max.iter().zip(RATE) {
        // +infinity is allowed: no bound.
        if v.is_nan() || *v <= 0.0 {
            return Err(bad(name));
        }
    }
    super::repetitive::validate(&c.repeat, &repeat_fields!("config.neural_smc.repeat."))?;
    for (v, name) in [
        (c.tilt_cone, c"config.neural_smc.tilt_cone"),
        (c.learning, c"config.neural_smc.learning"),
        (c.zoh_correction, c"config.neural_smc.zoh_correction"),
        (c.speed_terms, c"config.neural_smc.speed_terms"),
        (
            c.shape_moving_target,
            c"config.neural_smc.shape_moving_target",
        ),
        (
            c.delay_compensation,
            c"config.neural_smc.delay_compensation",
        ),
        (c.lag_compensation, c"config.neural_smc.lag_compensation"),
        (
            c.train_on_delivered,
            c"config.neural_smc.train_on_delivered",
        ),
        (c.actuator_id, c"config.neural_smc.actuator_id"),
        (c.imu_disturbance, c"config.neural_smc.imu_disturbance"),
        (
            c.incremental_moments,
            c"config.neural_smc.incremental_moments",
        ),
    ] {
        if v > 1 {
            return Err(bad(name));
        }
    }
    if !(1.05..=4.0).contains(&c.actuator_id_tau_ratio) {
        return Err(bad(c"config.neural_smc.actuator_id_tau_ratio"));
    }
    if !(0.1..=100.0).contains(&c.actuator_id_window_s) {
        return Err(bad(c"config.neural_smc.actuator_id_window_s"));
    }
    if !(c.imu_disturbance_blend_s > 0.0 && c.imu_disturbance_blend_s <= 100.0) {
        return Err(bad(c"config.neural_smc.imu_disturbance_blend_s"));
    }
    if !(c.incremental_filter_hz > 0.0 && c.incremental_filter_hz <= 1000.0) {
        return Err(bad(c"config.neural_smc.incremental_filter_hz"));
    }
    if !(0.0..=1000.0).contains(&c.correction_filter_hz) {
        return Err(bad(c"config.neural_smc.correction_filter_hz"));
    }
    // Which option needs which is the core's (`missing_requirement`); the field names both.
    if let Some((option, _)) = c.to_core().and_then(|k| k.missing_requirement()) {
        return Err(bad(match option {
            "imu_disturbance" => {
                c"config.neural_smc.imu_disturbance (needs config.neural_smc.train_on_delivered = 1)"
            }
            "incremental_moments" => {
                c"config.neural_smc.incremental_moments (needs config.neural_smc.train_on_delivered = 1)"
            }
            _ => c"config.neural_smc",
        }));
    }
    Ok(())
}
