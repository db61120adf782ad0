//! Controller configuration as C structs: one section per controller family (the
//! `neural_smc` family's options by name over the core's table of them, [`neural_smc`];
//! `Se3Design` and `Se3Gains` here; `Se3TunedDesign` and `ActuatorBelief` in [`se3_tuned`],
//! field for field), with lossless conversions both ways and the checks a C caller's numbers
//! go through before a controller is built: the core's declared option rows.
//!
//! A [`NqControllerConfig`] holds every family's section; the controller kind decides which one
//! is used (the others are ignored). `nq_controller_config_default(kind, &cfg)` fills all of them
//! with the core's defaults and applies the kind's preset ([`crate::kind`]).
//!
//! Flags are `uint8_t` (0 or 1) and enumerations `uint32_t`, checked, so no bit pattern a C
//! caller writes can be an invalid Rust value.

use crate::nq_core::neural::NeuralSmcConfig;
use crate::nq_core::params::Params;
use crate::nq_core::se3::{Se3Design, Se3Gains};
use crate::status::NqStatus;
use crate::types::{double, real};
use core::ffi::CStr;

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

pub mod neural_smc;
pub mod repetitive;
pub mod se3_tuned;

pub(crate) use neural_smc::validate_neural;
pub use neural_smc::{NqNeuralSmcConfig, NQ_NEURAL_SMC_MAX_DELAY_STEPS, NQ_NEURAL_SMC_VALUES};
pub use repetitive::{NqRepetitiveConfig, NQ_REPEAT_MAX_HARMONICS};
pub use se3_tuned::{NqActuatorBelief, NqSe3TunedConfig, NqSe3TunedDesign, NQ_MAX_DELAY_STEPS};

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
    /// `neural-smc`, `neural-smc-literal`, `nominal-smc`, `neural-smc-vehicle`.
    pub neural_smc: NqNeuralSmcConfig,
    /// `se3`.
    pub se3: NqSe3Config,
    /// `se3-tuned`.
    pub se3_tuned: NqSe3TunedConfig,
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
            pos_wn: double(pos_wn),
            pos_zeta: double(pos_zeta),
            pos_wi: double(pos_wi),
            att_wn: double(att_wn),
            att_zeta: double(att_zeta),
            max_tilt: double(max_tilt),
            integral_error_limit: double(integral_error_limit),
            integral_force_fraction: double(integral_force_fraction),
            min_lift_fraction: double(min_lift_fraction),
        }
    }
}

impl From<NqSe3Design> for Se3Design {
    fn from(d: NqSe3Design) -> Self {
        Se3Design {
            pos_wn: real(d.pos_wn),
            pos_zeta: real(d.pos_zeta),
            pos_wi: real(d.pos_wi),
            att_wn: real(d.att_wn),
            att_zeta: real(d.att_zeta),
            max_tilt: real(d.max_tilt),
            integral_error_limit: real(d.integral_error_limit),
            integral_force_fraction: real(d.integral_force_fraction),
            min_lift_fraction: real(d.min_lift_fraction),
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
            kx: double(kx),
            kv: double(kv),
            ki: double(ki),
            kr: double(kr),
            komega: double(komega),
            max_tilt: double(max_tilt),
            integral_error_limit: double(integral_error_limit),
            integral_force_limit: double(integral_force_limit),
            min_lift: double(min_lift),
        }
    }
}

impl From<NqSe3Gains> for Se3Gains {
    fn from(g: NqSe3Gains) -> Self {
        Se3Gains {
            kx: real(g.kx),
            kv: real(g.kv),
            ki: real(g.ki),
            kr: real(g.kr),
            komega: real(g.komega),
            max_tilt: real(g.max_tilt),
            integral_error_limit: real(g.integral_error_limit),
            integral_force_limit: real(g.integral_force_limit),
            min_lift: real(g.min_lift),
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
/// `config.neural_smc.k1[2]`).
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

/// An angle limit strictly inside (0, pi/2).
pub(crate) fn tilt(v: f64, field: &'static CStr) -> Result<(), Invalid> {
    if v > 0.0 && v < core::f64::consts::FRAC_PI_2 {
        Ok(())
    } else {
        Err(bad(field))
    }
}

/// Check the vehicle parameters (the core's `Params::validate`, reported by C field name).
pub(crate) fn validate_params(p: &Params) -> Result<(), Invalid> {
    use crate::nq_core::params::ParamError;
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
            ParamError::NotFinite(n) | ParamError::OutOfRange(n, _) => field(n),
            ParamError::HoverAboveLimit { .. } => c"params.thrust_max",
        };
        (NqStatus::InvalidParams, f)
    })
}

/// Check SE(3) design targets against the core's rows of `se3`'s options (the ranges of the
/// simulator's `[controller.se3]` table), naming the field by `names`
/// (`design_fields!(prefix)`, in the rows' order).
pub(crate) fn validate_design(d: &NqSe3Design, names: &[&'static CStr; 9]) -> Result<(), Invalid> {
    let rows = &crate::nq_core::se3::OPTIONS;
    crate::nq_core::options::check_all(rows, &Se3Design::from(*d)).map_err(|e| {
        let i = rows.iter().position(|r| r.key == e.key).unwrap_or(0);
        bad(names[i])
    })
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
