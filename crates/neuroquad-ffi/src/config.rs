//! Controller configuration as C structs: one section per controller family, mirroring the
//! core's configuration types field for field (`NeuralSmcConfig` with its `BlockGains` and
//! `EkfConfig`s; `Se3Design` and `Se3Gains`; `Se3TunedDesign` and `ActuatorBelief` in
//! [`se3_tuned`]), with lossless conversions both ways and the checks a C caller's numbers go
//! through before a controller is built.
//!
//! A [`NqControllerConfig`] holds every family's section; the controller kind decides which one
//! is used (the others are ignored). `nq_controller_config_default(kind, &cfg)` fills all of them
//! with the core's defaults and applies the kind's preset ([`crate::kind`]).
//!
//! Flags are `uint8_t` (0 or 1) and enumerations `uint32_t`, checked, so no bit pattern a C
//! caller writes can be an invalid Rust value.

use crate::status::NqStatus;
use core::ffi::CStr;
use neuroquad_core::block::BlockGains;
use neuroquad_core::ekf::EkfConfig;
use neuroquad_core::neural::{AngleLaw, NeuralSmcConfig};
use neuroquad_core::params::Params;
use neuroquad_core::rhonn::Structure;
use neuroquad_core::se3::{Se3Design, Se3Gains};

/// A `&'static CStr` from string literals joined at compile time (`c_path!("a.", "b")`).
macro_rules! c_path {
    ($($part:expr),+) => {{
        const PATH: &core::ffi::CStr =
            match core::ffi::CStr::from_bytes_with_nul(concat!($($part),+, "\0").as_bytes()) {
                Ok(c) => c,
                Err(_) => panic!("a C field path contains a NUL"),
            };
        PATH
    }};
}

/// The C paths of an [`NqSe3Design`]'s fields under `prefix`, in [`validate_design`]'s order.
macro_rules! design_fields {
    ($prefix:literal) => {
        [
            c_path!($prefix, "pos_wn"),
            c_path!($prefix, "pos_zeta"),
            c_path!($prefix, "pos_wi"),
            c_path!($prefix, "att_wn"),
            c_path!($prefix, "att_zeta"),
            c_path!($prefix, "max_tilt"),
            c_path!($prefix, "integral_error_limit"),
            c_path!($prefix, "integral_force_fraction"),
            c_path!($prefix, "min_lift_fraction"),
        ]
    };
}

pub mod se3_tuned;

pub use se3_tuned::{NqActuatorBelief, NqSe3TunedConfig, NqSe3TunedDesign, NQ_MAX_DELAY_STEPS};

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
    /// Block D's rows solved at step k and held one step (DESIGN.md's prototype).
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

/// The `neural_smc` family (`neural-smc`, `neural-smc-literal`, `nominal-smc`): the core's
/// `NeuralSmcConfig`, field for field (see its documentation for each meaning).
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
    /// Control steps at the start during which the law uses the nominal drift.
    pub warmup_steps: u32,
    /// 1: the tilt limit applies to the total tilt (cone); 0: per axis.
    pub tilt_cone: u8,
    /// 1: train the weights on-line; 0: frozen at `initial_weights`.
    pub learning: u8,
    /// 1: zero-order-hold correction of block C's velocity references.
    pub zoh_correction: u8,
}

/// Design targets of the SE(3) baseline (`Se3Design`); gains follow by pole placement.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqSe3Design {
    /// Position loop natural frequency, rad/s, > 0.
    pub pos_wn: f64,
    /// Position loop damping ratio, > 0.
    pub pos_zeta: f64,
    /// Integrator pole, rad/s, >= 0.
    pub pos_wi: f64,
    /// Attitude loop natural frequency, rad/s, > 0.
    pub att_wn: f64,
    /// Attitude loop damping ratio, > 0.
    pub att_zeta: f64,
    /// Largest commanded tilt, rad, in (0, pi/2).
    pub max_tilt: f64,
    /// Integrator input limit, m, >= 0.
    pub integral_error_limit: f64,
    /// Integrator output limit as a fraction of m g, >= 0.
    pub integral_force_fraction: f64,
    /// Lift floor as a fraction of m g, in (0, 1).
    pub min_lift_fraction: f64,
}

/// Explicit gains of the SE(3) law (`Se3Gains`), SI.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqSe3Gains {
    /// Position gain kx per inertial axis, N/m.
    pub kx: [f64; 3],
    /// Velocity gain kv, N s/m.
    pub kv: [f64; 3],
    /// Integral gain ki, N/(m s).
    pub ki: [f64; 3],
    /// Attitude gain kR per body axis, N m.
    pub kr: [f64; 3],
    /// Rate gain kOmega, N m s/rad.
    pub komega: [f64; 3],
    /// Largest commanded tilt, rad.
    pub max_tilt: f64,
    /// Integrator input limit per axis, m.
    pub integral_error_limit: f64,
    /// Integrator output limit per axis, N.
    pub integral_force_limit: f64,
    /// Smallest vertical component of the desired force, N.
    pub min_lift: f64,
}

/// The `se3` family: the gains are derived from `design` and the vehicle parameters at init
/// (what the simulator does) unless `explicit_gains` is 1, then `gains` are used as given.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqSe3Config {
    /// Design targets (used when `explicit_gains` is 0).
    pub design: NqSe3Design,
    /// Explicit gains (used when `explicit_gains` is 1).
    pub gains: NqSe3Gains,
    /// 0: derive the gains from `design`; 1: use `gains`.
    pub explicit_gains: u8,
}

/// The configuration of any controller kind: one section per family; the kind selects which
/// one is read.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqControllerConfig {
    /// `neural-smc`, `neural-smc-literal`, `nominal-smc`.
    pub neural_smc: NqNeuralSmcConfig,
    /// `se3`.
    pub se3: NqSe3Config,
    /// `se3-tuned`.
    pub se3_tuned: NqSe3TunedConfig,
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
            warmup_steps,
            tilt_cone: tilt_cone as u8,
            learning: learning as u8,
            zoh_correction: zoh_correction as u8,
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
        })
    }
}

pub(crate) fn flag(v: u8) -> Option<bool> {
    match v {
        0 => Some(false),
        1 => Some(true),
        _ => None,
    }
}

impl From<Se3Design> for NqSe3Design {
    fn from(d: Se3Design) -> Self {
        let Se3Design {
            pos_wn,
            pos_zeta,
            pos_wi,
            att_wn,
            att_zeta,
            max_tilt,
            integral_error_limit,
            integral_force_fraction,
            min_lift_fraction,
        } = d;
        NqSe3Design {
            pos_wn,
            pos_zeta,
            pos_wi,
            att_wn,
            att_zeta,
            max_tilt,
            integral_error_limit,
            integral_force_fraction,
            min_lift_fraction,
        }
    }
}

impl From<NqSe3Design> for Se3Design {
    fn from(d: NqSe3Design) -> Self {
        Se3Design {
            pos_wn: d.pos_wn,
            pos_zeta: d.pos_zeta,
            pos_wi: d.pos_wi,
            att_wn: d.att_wn,
            att_zeta: d.att_zeta,
            max_tilt: d.max_tilt,
            integral_error_limit: d.integral_error_limit,
            integral_force_fraction: d.integral_force_fraction,
            min_lift_fraction: d.min_lift_fraction,
        }
    }
}

impl From<Se3Gains> for NqSe3Gains {
    fn from(g: Se3Gains) -> Self {
        let Se3Gains {
            kx,
            kv,
            ki,
            kr,
            komega,
            max_tilt,
            integral_error_limit,
            integral_force_limit,
            min_lift,
        } = g;
        NqSe3Gains {
            kx,
            kv,
            ki,
            kr,
            komega,
            max_tilt,
            integral_error_limit,
            integral_force_limit,
            min_lift,
        }
    }
}

impl From<NqSe3Gains> for Se3Gains {
    fn from(g: NqSe3Gains) -> Self {
        Se3Gains {
            kx: g.kx,
            kv: g.kv,
            ki: g.ki,
            kr: g.kr,
            komega: g.komega,
            max_tilt: g.max_tilt,
            integral_error_limit: g.integral_error_limit,
            integral_force_limit: g.integral_force_limit,
            min_lift: g.min_lift,
        }
    }
}

impl NqControllerConfig {
    /// Every section at the core's defaults (no kind's preset applied; see
    /// [`crate::kind::KindDef::defaults`]). The SE(3) gains are those of the default design on
    /// Table II, for reference only: `explicit_gains` is 0.
    pub fn core_defaults() -> Self {
        NqControllerConfig {
            neural_smc: NeuralSmcConfig::default().into(),
            se3: NqSe3Config {
                design: Se3Design::DEFAULT.into(),
                gains: Se3Gains::from_params(&Params::default()).into(),
                explicit_gains: 0,
            },
            se3_tuned: NqSe3TunedConfig::core_defaults(),
        }
    }
}

/// A refused value: the status and the C path of the field (`params.mass`,
/// `config.neural_smc.gains.k1[2]`).
pub(crate) type Invalid = (NqStatus, &'static CStr);

pub(crate) fn bad(field: &'static CStr) -> Invalid {
    (NqStatus::InvalidConfig, field)
}

/// `v` finite and strictly positive.
pub(crate) fn positive(v: f64, field: &'static CStr) -> Result<(), Invalid> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(field))
    }
}

/// `v` finite and not negative.
pub(crate) fn non_negative(v: f64, field: &'static CStr) -> Result<(), Invalid> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(bad(field))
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

/// An angle limit strictly inside (0, pi/2).
fn tilt(v: f64, field: &'static CStr) -> Result<(), Invalid> {
    if v > 0.0 && v < core::f64::consts::FRAC_PI_2 {
        Ok(())
    } else {
        Err(bad(field))
    }
}

/// Check the vehicle parameters (the core's `Params::validate`, reported by C field name).
pub(crate) fn validate_params(p: &Params) -> Result<(), Invalid> {
    use neuroquad_core::params::ParamError;
    let field = |name: &str| -> &'static CStr {
        match name {
            "inertia[0]" => c"params.inertia[0]",
            "inertia[1]" => c"params.inertia[1]",
            "inertia[2]" => c"params.inertia[2]",
            "mass_kg" => c"params.mass",
            "thrust_max_n" => c"params.thrust_max",
            "k_s_m" => c"params.k_s",
            "arm_m" => c"params.arm",
            "rotor_height_m" => c"params.rotor_height",
            "gravity_m_s2" => c"params.gravity",
            "ts_s" => c"params.ts",
            _ => c"params",
        }
    };
    p.validate().map_err(|e| {
        let f = match e {
            ParamError::NotFinite(n) | ParamError::NotPositive(n) => field(n),
            ParamError::HoverAboveLimit { .. } => c"params.thrust_max",
        };
        (NqStatus::InvalidParams, f)
    })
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

/// Check the `neural_smc` section (the ranges of the simulator's `[controller.neural_smc]`
/// table, plus finiteness of every number a C caller can set).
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
    tilt(c.tilt_max_rad, c"config.neural_smc.tilt_max_rad")?;
    // +infinity is allowed: it turns the reference shaping off.
    if c.tilt_accel_share.is_nan() || c.tilt_accel_share <= 0.0 {
        return Err(bad(c"config.neural_smc.tilt_accel_share"));
    }
    positive(c.tau_max_nm, c"config.neural_smc.tau_max_nm")?;
    if !crate::types::all_finite(&c.initial_weights) {
        return Err(bad(c"config.neural_smc.initial_weights"));
    }
    if c.tilt_cone > 1 {
        return Err(bad(c"config.neural_smc.tilt_cone"));
    }
    if c.learning > 1 {
        return Err(bad(c"config.neural_smc.learning"));
    }
    if c.zoh_correction > 1 {
        return Err(bad(c"config.neural_smc.zoh_correction"));
    }
    Ok(())
}

/// Check SE(3) design targets (the ranges of the simulator's `[controller.se3]` table), naming
/// the field by `names` (`design_fields!(prefix)`).
pub(crate) fn validate_design(d: &NqSe3Design, names: &[&'static CStr; 9]) -> Result<(), Invalid> {
    positive(d.pos_wn, names[0])?;
    positive(d.pos_zeta, names[1])?;
    non_negative(d.pos_wi, names[2])?;
    positive(d.att_wn, names[3])?;
    positive(d.att_zeta, names[4])?;
    tilt(d.max_tilt, names[5])?;
    non_negative(d.integral_error_limit, names[6])?;
    non_negative(d.integral_force_fraction, names[7])?;
    if !(d.min_lift_fraction > 0.0 && d.min_lift_fraction < 1.0) {
        return Err(bad(names[8]));
    }
    Ok(())
}

/// Check the `se3` section: the design's ranges (those of the simulator's `[controller.se3]`
/// table) when the gains are derived from it, every gain finite when they are explicit.
pub(crate) fn validate_se3(c: &NqSe3Config) -> Result<(), Invalid> {
    match c.explicit_gains {
        0 => validate_design(&c.design, &design_fields!("config.se3.design.")),
        1 => {
            let g = &c.gains;
            let arrays: [(&[f64; 3], &'static CStr); 5] = [
                (&g.kx, c"config.se3.gains.kx"),
                (&g.kv, c"config.se3.gains.kv"),
                (&g.ki, c"config.se3.gains.ki"),
                (&g.kr, c"config.se3.gains.kr"),
                (&g.komega, c"config.se3.gains.komega"),
            ];
            for (a, name) in arrays {
                if !a.iter().all(|v| v.is_finite() && *v >= 0.0) {
                    return Err(bad(name));
                }
            }
            tilt(g.max_tilt, c"config.se3.gains.max_tilt")?;
            non_negative(
                g.integral_error_limit,
                c"config.se3.gains.integral_error_limit",
            )?;
            non_negative(
                g.integral_force_limit,
                c"config.se3.gains.integral_force_limit",
            )?;
            positive(g.min_lift, c"config.se3.gains.min_lift")
        }
        _ => Err(bad(c"config.se3.explicit_gains")),
    }
}
