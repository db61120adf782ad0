//! The `[controller]` section of a scenario: which controller flies, and the parameters of each
//! controller family, validated like every other table (unknown keys are errors naming the
//! dotted key, ranges are checked) and sweepable by dotted path
//! (`--vary controller.neural_smc.k1=0.7..0.9`).
//!
//! ```toml
//! [controller]
//! name = "neural-smc"        # overridden by --controller; default neural-smc-vehicle
//!
//! [controller.neural_smc]    # neural-smc, neural-smc-vehicle, neural-smc-literal, nominal-smc
//! k1 = 0.8                   # one number for every axis, or [roll, pitch, yaw]
//! k2 = [0.95, 0.95, 0.95]
//! k3 = 0.9
//! structure = "rate-carry"   # or "literal"
//! angle_law = "look-ahead"   # or "held-one-step"
//! [controller.neural_smc.ekf_velocity]
//! q = 2e-4
//! r = 2e-4
//!
//! [controller.se3]
//! pos_wn_rad_s = 2.0
//! att_wn_rad_s = 15.0
//!
//! [controller.se3_tuned]     # se3-tuned: the se3 keys plus its additions
//! pos_wn_rad_s = 8.0
//! lag_inversion = 0.5
//! [controller.indi]          # indi: its gains and filter (controllers/indi.rs)
//! filter_hz = 8.0
//! [controller.model]         # what every controller believes; default: the truth
//! mass_scale = 0.9           # 10 % light (or mass_kg = 1.26)
//! inertia_scale = 0.9        # (or inertia_kg_m2 = [0.027, 0.027, 0.036])
//! actuator_time_constant_s = 0.05
//! delay_steps = 1
//! ```
//!
//! Ranges: `k1`, `k2`, `k3` in (0, 1); `beta` (0, 100]; `tilt_max_deg` (0, 90);
//! `tilt_accel_share` (0, inf]; `tau_max_nm` (0, 100]; `disturbance_tau_s` [0, 100];
//! `warmup_steps` [0, 1 000 000]; EKF `eta` (0, 10], `p0`, `r`, `p_min`, `p_max` (0, 1e12], `q`
//! [0, 1e12]; SE(3) `pos_wn_rad_s` (0, 100], `pos_zeta`, `att_zeta` (0, 10], `pos_wi_rad_s`
//! [0, 100], `att_wn_rad_s` (0, 1000], `max_tilt_deg` (0, 90), `integral_error_limit_m`
//! [0, 100], `integral_force_fraction` [0, 10], `min_lift_fraction` (0, 1); speed terms'
//! `ekf_speed.p0` (0, 1e12], `ekf_speed.q` [0, 1e12]; the options beyond the paper: see
//! [`super::neural_smc`].
//!
//! Every key is optional: a missing key takes the controller's own default from
//! `neuroquad-core` (the one place defaults are written), so an empty table flies exactly the
//! default controller. A table is validated whichever controller flies and used whenever its
//! family flies; the presets `neural-smc-literal` and `nominal-smc` fix a few keys over it (see
//! [`super::resolve`]), and the values that really flew are in `summary.json`'s `ctrl.*` params.

use crate::error::{above, count, in_range, positive, ConfigError};
use crate::plant::actuator::{ActuatorConfig, MAX_DELAY_STEPS};
use neuroquad_core::ekf::EkfConfig;
use neuroquad_core::params::Params;
use neuroquad_core::repetitive::{RepetitiveConfig, MAX_HARMONICS};
use neuroquad_core::se3::{Se3Design, Se3Gains};
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use std::fmt;

pub use super::se3_tuned::Se3TunedTable;

/// The `[controller]` section.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Which controller flies (one of [`super::NAMES`]); `None` flies [`super::DEFAULT`]
    /// (`neural-smc`). `--controller NAME` overrides it.
    pub name: Option<String>,
    /// `[controller.neural_smc]`: `neural-smc` and its presets.
    pub neural_smc: NeuralSmcTable,
    /// `[controller.se3]`: the SE(3) baseline.
    pub se3: Se3Table,
    /// `[controller.se3_tuned]`: the tuned SE(3) baseline `se3-tuned`.
    pub se3_tuned: Se3TunedTable,
    /// `[controller.indi]`: the INDI baseline `indi`.
    pub indi: super::indi::IndiTable,
    /// `[controller.model]`: what the controllers believe about the vehicle.
    pub model: ModelTable,
}

impl ControllerConfig {
    /// Check the name, the model and every family's table; errors name the key relative to
    /// `[controller]` (`neural_smc.k1[2]`, `model.mass_kg`). `vehicle` is the true vehicle
    /// (`[vehicle]`), the default of every model key; the controllers are designed with the
    /// model's parameters (the SE(3) attitude loop is checked against their `Ts` and inertia).
    pub fn validate(&self, vehicle: &Params) -> Result<(), ConfigError> {
        if let Some(name) = &self.name {
            if !super::NAMES.contains(&name.as_str()) {
                let e = super::unknown(name);
                return Err(ConfigError::new("name", e.reason));
            }
        }
        self.model
            .validate(vehicle)
            .map_err(|e| e.within("model"))?;
        let params = self.model.params(vehicle);
        self.neural_smc
            .validate()
            .map_err(|e| e.within("neural_smc"))?;
        self.se3.validate(&params).map_err(|e| e.within("se3"))?;
        self.se3_tuned
            .validate(&params)
            .map_err(|e| e.within("se3_tuned"))?;
        self.indi.validate(&params).map_err(|e| e.within("indi"))?;
        Ok(())
    }

    /// The lap learners' periods against the path's (`path`, `None` for a path without one):
    /// see [`RepeatTable::check_path`].
    pub fn check_laps(&self, path: Option<f64>) -> Result<(), ConfigError> {
        let Some(path) = path else {
            return Ok(());
        };
        self.neural_smc
            .repeat
            .check_path(path)
            .map_err(|e| e.within("repeat").within("neural_smc"))?;
        self.se3_tuned
            .repeat
            .check_path(path)
            .map_err(|e| e.within("repeat").within("se3_tuned"))
    }
}

/// `[controller.model]`: what the controllers believe about the vehicle, apart from the truth
/// (`[vehicle]` and `[actuators]`). Every key is optional and defaults to the truth's value, so
/// without this table the controllers know the vehicle exactly, as in the paper. The
/// controllers are built from [`ModelTable::params`]; the assumed actuator time constant and
/// delay are recorded for controllers that compensate them (`summary.json`'s `model.*`).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelTable {
    /// Mass, kg.
    pub mass_kg: Option<f64>,
    /// Mass as a multiple of the vehicle's (instead of `mass_kg`; one number to sweep).
    pub mass_scale: Option<f64>,
    /// Principal inertia `[I1, I2, I3]`, kg m².
    pub inertia_kg_m2: Option<[f64; 3]>,
    /// Inertia as a multiple of the vehicle's (instead of `inertia_kg_m2`).
    pub inertia_scale: Option<f64>,
    /// Arm length `L`, m.
    pub arm_m: Option<f64>,
    /// `kappa_S`, m.
    pub k_s_m: Option<f64>,
    /// Per-rotor thrust limit, N (the flight software clamps its commands to it).
    pub thrust_max_n: Option<f64>,
    /// The rotors' first-order time constant the controllers assume, s.
    pub actuator_time_constant_s: Option<f64>,
    /// The transport delay the controllers assume, control periods.
    pub delay_steps: Option<usize>,
}

/// What the controllers believe, resolved against the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerModel {
    /// The parameters the controllers are built with (`rotor_height`, `gravity` and `ts` are
    /// the vehicle's).
    pub params: Params,
    /// The rotors' time constant they assume, s.
    pub actuator_time_constant_s: f64,
    /// The transport delay they assume, control periods.
    pub delay_steps: usize,
}

impl ControllerModel {
    /// Report the model as `model.<name>` (`mass`, `inertia_1..3`, `arm`, `k_s`, `thrust_max`,
    /// `actuator_time_constant_s`, `delay_steps`).
    pub fn visit_params(&self, visit: &mut dyn FnMut(&str, f64)) {
        let p = &self.params;
        visit("model.mass", p.mass);
        visit("model.inertia_1", p.inertia[0]);
        visit("model.inertia_2", p.inertia[1]);
        visit("model.inertia_3", p.inertia[2]);
        visit("model.arm", p.arm);
        visit("model.k_s", p.k_s);
        visit("model.thrust_max", p.thrust_max);
        visit(
            "model.actuator_time_constant_s",
            self.actuator_time_constant_s,
        );
        visit("model.delay_steps", self.delay_steps as f64);
    }
}

impl ModelTable {
    /// The parameters the controllers are built with: `vehicle`'s, with this table's on top.
    pub fn params(&self, vehicle: &Params) -> Params {
        let mass = self
            .mass_kg
            .unwrap_or(vehicle.mass * self.mass_scale.unwrap_or(1.0));
        let scale = self.inertia_scale.unwrap_or(1.0);
        Params {
            inertia: self
                .inertia_kg_m2
                .unwrap_or(vehicle.inertia.map(|i| i * scale)),
            mass,
            thrust_max: self.thrust_max_n.unwrap_or(vehicle.thrust_max),
            k_s: self.k_s_m.unwrap_or(vehicle.k_s),
            arm: self.arm_m.unwrap_or(vehicle.arm),
            ..*vehicle
        }
    }

    /// The whole model: [`ModelTable::params`] and the actuators it assumes, defaulting to the
    /// truth's `time_constant_s` and `delay_steps` of `[actuators]`.
    pub fn resolve(&self, vehicle: &Params, actuators: &ActuatorConfig) -> ControllerModel {
        ControllerModel {
            params: self.params(vehicle),
            actuator_time_constant_s: self
                .actuator_time_constant_s
                .unwrap_or(actuators.time_constant_s),
            delay_steps: self.delay_steps.unwrap_or(actuators.delay_steps),
        }
    }

    /// Check every key that is set (relative to the table), and that the model can hover.
    /// Ranges: `mass_kg` (0, 1e4], `mass_scale`, `inertia_scale` (0, 100], `inertia_kg_m2[i]`
    /// (0, 1e4], `arm_m`, `k_s_m` (0, 100], `thrust_max_n` (0, 1e5], `actuator_time_constant_s`
    /// [0, 10], `delay_steps` [0, 32].
    pub fn validate(&self, vehicle: &Params) -> Result<(), ConfigError> {
        if let Some(v) = self.mass_kg {
            above("mass_kg", v, 0.0, 1e4)?;
        }
        if let Some(v) = self.mass_scale {
            above("mass_scale", v, 0.0, 100.0)?;
            if self.mass_kg.is_some() {
                return Err(ConfigError::new(
                    "mass_scale",
                    "set either mass_kg or mass_scale, not both",
                ));
            }
        }
        if let Some(a) = self.inertia_kg_m2 {
            for (i, v) in a.iter().enumerate() {
                above(&format!("inertia_kg_m2[{i}]"), *v, 0.0, 1e4)?;
            }
        }
        if let Some(v) = self.inertia_scale {
            above("inertia_scale", v, 0.0, 100.0)?;
            if self.inertia_kg_m2.is_some() {
                return Err(ConfigError::new(
                    "inertia_scale",
                    "set either inertia_kg_m2 or inertia_scale, not both",
                ));
            }
        }
        if let Some(v) = self.arm_m {
            above("arm_m", v, 0.0, 100.0)?;
        }
        if let Some(v) = self.k_s_m {
            above("k_s_m", v, 0.0, 100.0)?;
        }
        if let Some(v) = self.thrust_max_n {
            above("thrust_max_n", v, 0.0, 1e5)?;
        }
        if let Some(v) = self.actuator_time_constant_s {
            in_range("actuator_time_constant_s", v, 0.0, 10.0)?;
        }
        if let Some(v) = self.delay_steps.filter(|v| *v > MAX_DELAY_STEPS) {
            return Err(ConfigError::new(
                "delay_steps",
                format!("must be at most {MAX_DELAY_STEPS} control periods (got {v})"),
            ));
        }
        let p = self.params(vehicle);
        let hover = p.hover_thrust_per_rotor();
        if hover >= p.thrust_max {
            return Err(ConfigError::new(
                if self.thrust_max_n.is_some() {
                    "thrust_max_n"
                } else if self.mass_scale.is_some() {
                    "mass_scale"
                } else {
                    "mass_kg"
                },
                format!(
                    "the model hovers at {hover:.3} N per rotor, at or above its thrust limit of {:.3} N",
                    p.thrust_max
                ),
            ));
        }
        Ok(())
    }
}

/// A per-axis gain: one number for all three axes, or one per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gain3 {
    /// The same value on every axis (`k1 = 0.8`).
    All(f64),
    /// One value per axis (`k1 = [0.8, 0.8, 0.7]`).
    Each([f64; 3]),
}

impl Gain3 {
    /// The three values.
    pub fn values(&self) -> [f64; 3] {
        match *self {
            Gain3::All(v) => [v; 3],
            Gain3::Each(a) => a,
        }
    }

    /// Check each value with `check`, naming `key` (scalar) or `key[i]` (array) as written.
    pub(crate) fn check(
        &self,
        key: &str,
        check: impl Fn(&str, f64) -> Result<(), ConfigError>,
    ) -> Result<(), ConfigError> {
        match *self {
            Gain3::All(v) => check(key, v),
            Gain3::Each(a) => a
                .iter()
                .enumerate()
                .try_for_each(|(i, v)| check(&format!("{key}[{i}]"), *v)),
        }
    }
}

impl<'de> Deserialize<'de> for Gain3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Gain3;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of three numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Gain3, E> {
                Ok(Gain3::All(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Gain3, E> {
                Ok(Gain3::All(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Gain3, E> {
                Ok(Gain3::All(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Gain3, A::Error> {
                let mut a = [0.0; 3];
                for (i, slot) in a.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                if seq.next_element::<f64>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &self));
                }
                Ok(Gain3::Each(a))
            }
        }
        d.deserialize_any(V)
    }
}

/// The RHONN structure, as written in a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StructureKey {
    /// Eq. (6) as printed ([`Structure::Literal`]).
    Literal,
    /// Rate neurons carry `x_{4..6,k}` ([`Structure::RateCarry`]).
    RateCarry,
}

/// The angle-reference law, as written in a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AngleLawKey {
    /// [`AngleLaw::LookAhead`].
    LookAhead,
    /// [`AngleLaw::HeldOneStep`].
    HeldOneStep,
}

/// The lap learner's table (`[controller.neural_smc.repeat]`, `[controller.se3_tuned.repeat]`,
/// [`neuroquad_core::repetitive`]); a missing key keeps the core's default (off):
///
/// ```toml
/// [controller.neural_smc.repeat]
/// period_s = 3.6   # the lap's period, s, [0, 10 000] (0: off)
/// harmonics = 3    # harmonics of the lap frequency learned, 1..=4
/// laps = 2.0       # learning time constant in laps, (0, 1 000 000]
/// lag_s = 0.0      # closed-loop lag the learning gradient assumes, s, [0, 100]
/// ```
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RepeatTable {
    /// The lap's period, s (0: off).
    pub period_s: Option<f64>,
    /// Harmonics learned.
    pub harmonics: Option<u32>,
    /// Learning time constant in laps.
    pub laps: Option<f64>,
    /// The closed-loop lag the gradient assumes, s.
    pub lag_s: Option<f64>,
}

impl RepeatTable {
    /// `base` with this table's keys on top.
    pub fn config(&self, base: RepetitiveConfig) -> RepetitiveConfig {
        RepetitiveConfig {
            period_s: self.period_s.unwrap_or(base.period_s),
            harmonics: self.harmonics.unwrap_or(base.harmonics),
            laps: self.laps.unwrap_or(base.laps),
            lag_s: self.lag_s.unwrap_or(base.lag_s),
        }
    }

    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        if let Some(v) = self.period_s {
            in_range("period_s", v, 0.0, 1e4)?;
        }
        if let Some(v) = self.harmonics {
            count("harmonics", v as usize, 1, MAX_HARMONICS)?;
        }
        if let Some(v) = self.laps {
            above("laps", v, 0.0, 1e6)?;
        }
        if let Some(v) = self.lag_s {
            in_range("lag_s", v, 0.0, 100.0)?;
        }
        Ok(())
    }

    /// On a periodic path (period `path`, s) the learner's period must be a whole number of
    /// the path's laps (one lap, or a pattern of several), or it would chase a drifting phase
    /// (`--set trajectory.path.period_s=3` on `circle_fast` would otherwise leave the learner
    /// at 3.6 s without a word).
    pub(crate) fn check_path(&self, path: f64) -> Result<(), ConfigError> {
        let Some(period) = self.period_s.filter(|v| *v > 0.0) else {
            return Ok(());
        };
        let laps = (period / path).round();
        if laps < 1.0 || (period - laps * path).abs() > 1e-9 * path.max(1.0) {
            return Err(ConfigError::new(
                "period_s",
                format!(
                    "{period} s is not a whole number of the path's laps (trajectory.path.period_s = {path} s): the learner would chase a drifting phase"
                ),
            ));
        }
        Ok(())
    }
}

/// An EKF table (`[controller.neural_smc.ekf]`, `[controller.neural_smc.ekf_velocity]`); a
/// missing key keeps that filter's default.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EkfTable {
    /// Learning rate `η`.
    pub eta: Option<f64>,
    /// Initial covariance `P0 = p0 I`.
    pub p0: Option<f64>,
    /// Process noise `Q = q I`.
    pub q: Option<f64>,
    /// Measurement noise `R`.
    pub r: Option<f64>,
    /// Floor on the eigenvalues of `P`.
    pub p_min: Option<f64>,
    /// Ceiling on the eigenvalues of `P`.
    pub p_max: Option<f64>,
}

impl EkfTable {
    /// `base` with this table's keys on top.
    pub fn config(&self, base: EkfConfig) -> EkfConfig {
        EkfConfig {
            eta: self.eta.unwrap_or(base.eta),
            p0: self.p0.unwrap_or(base.p0),
            q: self.q.unwrap_or(base.q),
            r: self.r.unwrap_or(base.r),
            p_min: self.p_min.unwrap_or(base.p_min),
            p_max: self.p_max.unwrap_or(base.p_max),
        }
    }

    pub(crate) fn validate(&self, base: EkfConfig) -> Result<(), ConfigError> {
        let c = self.config(base);
        above("eta", c.eta, 0.0, 10.0)?;
        above("p0", c.p0, 0.0, 1e12)?;
        in_range("q", c.q, 0.0, 1e12)?;
        above("r", c.r, 0.0, 1e12)?;
        above("p_min", c.p_min, 0.0, 1e12)?;
        above("p_max", c.p_max, 0.0, 1e12)?;
        if c.p_max < c.p_min {
            return Err(ConfigError::new(
                "p_max",
                format!("must not be below p_min = {}", c.p_min),
            ));
        }
        if !(c.p_min..=c.p_max).contains(&c.p0) {
            return Err(ConfigError::new(
                "p0",
                format!(
                    "must lie in [p_min, p_max] = [{}, {}] (got {})",
                    c.p_min, c.p_max, c.p0
                ),
            ));
        }
        Ok(())
    }
}

pub use super::neural_smc::{NeuralSmcTable, SpeedEkfTable};

/// `[controller.se3]`: the design targets the SE(3) baseline's gains are derived from by pole
/// placement (see `neuroquad_core::se3::Se3Design`); the derived gains are in `summary.json`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Se3Table {
    /// Natural frequency of the position loop, rad/s, > 0.
    pub pos_wn_rad_s: Option<f64>,
    /// Damping ratio of the position loop, > 0.
    pub pos_zeta: Option<f64>,
    /// Real pole of the position integrator, rad/s, >= 0 (0: no integrator).
    pub pos_wi_rad_s: Option<f64>,
    /// Natural frequency of the attitude loop, rad/s, > 0 (the sampled loop must stay stable).
    pub att_wn_rad_s: Option<f64>,
    /// Damping ratio of the attitude loop, > 0.
    pub att_zeta: Option<f64>,
    /// Largest commanded tilt, degrees, in (0, 90).
    pub max_tilt_deg: Option<f64>,
    /// Integrator input limit, m, >= 0.
    pub integral_error_limit_m: Option<f64>,
    /// Integrator output limit as a fraction of `m g`, >= 0.
    pub integral_force_fraction: Option<f64>,
    /// Lift floor as a fraction of `m g`, in (0, 1).
    pub min_lift_fraction: Option<f64>,
}

impl Se3Table {
    /// The design: [`Se3Design::DEFAULT`] with this table's keys on top.
    pub fn design(&self) -> Se3Design {
        self.design_over(Se3Design::DEFAULT)
    }

    /// `base` with this table's keys on top (`se3-tuned` starts from its own tuned poles).
    pub fn design_over(&self, base: Se3Design) -> Se3Design {
        let d = base;
        Se3Design {
            pos_wn: self.pos_wn_rad_s.unwrap_or(d.pos_wn),
            pos_zeta: self.pos_zeta.unwrap_or(d.pos_zeta),
            pos_wi: self.pos_wi_rad_s.unwrap_or(d.pos_wi),
            att_wn: self.att_wn_rad_s.unwrap_or(d.att_wn),
            att_zeta: self.att_zeta.unwrap_or(d.att_zeta),
            max_tilt: self.max_tilt_deg.map_or(d.max_tilt, f64::to_radians),
            integral_error_limit: self
                .integral_error_limit_m
                .unwrap_or(d.integral_error_limit),
            integral_force_fraction: self
                .integral_force_fraction
                .unwrap_or(d.integral_force_fraction),
            min_lift_fraction: self.min_lift_fraction.unwrap_or(d.min_lift_fraction),
        }
    }

    /// Check every key that is set, and that the sampled attitude loop of the resulting gains
    /// is stable at the vehicle's `Ts` and inertia.
    pub fn validate(&self, params: &Params) -> Result<(), ConfigError> {
        self.validate_over(params, Se3Design::DEFAULT)
    }

    /// [`Se3Table::validate`] for the design [`Se3Table::design_over`] `base` gives.
    pub fn validate_over(&self, params: &Params, base: Se3Design) -> Result<(), ConfigError> {
        let opt = |key: &str, v: Option<f64>, f: &dyn Fn(&str, f64) -> Result<f64, ConfigError>| {
            v.map_or(Ok(()), |v| f(key, v).map(|_| ()))
        };
        opt("pos_wn_rad_s", self.pos_wn_rad_s, &|k, v| {
            above(k, v, 0.0, 100.0)
        })?;
        opt("pos_zeta", self.pos_zeta, &|k, v| above(k, v, 0.0, 10.0))?;
        opt("pos_wi_rad_s", self.pos_wi_rad_s, &|k, v| {
            in_range(k, v, 0.0, 100.0)
        })?;
        opt("att_wn_rad_s", self.att_wn_rad_s, &|k, v| {
            above(k, v, 0.0, 1000.0)
        })?;
        opt("att_zeta", self.att_zeta, &|k, v| above(k, v, 0.0, 10.0))?;
        opt("max_tilt_deg", self.max_tilt_deg, &positive)?;
        if let Some(v) = self.max_tilt_deg.filter(|v| *v >= 90.0) {
            return Err(ConfigError::new(
                "max_tilt_deg",
                format!("must be below 90 degrees (got {v})"),
            ));
        }
        opt(
            "integral_error_limit_m",
            self.integral_error_limit_m,
            &|k, v| in_range(k, v, 0.0, 100.0),
        )?;
        opt(
            "integral_force_fraction",
            self.integral_force_fraction,
            &|k, v| in_range(k, v, 0.0, 10.0),
        )?;
        opt("min_lift_fraction", self.min_lift_fraction, &positive)?;
        if let Some(v) = self.min_lift_fraction.filter(|v| *v >= 1.0) {
            return Err(ConfigError::new(
                "min_lift_fraction",
                format!("must be below 1 (got {v})"),
            ));
        }
        // The sampled attitude loop of the gains the user's targets give (skipped when they set
        // neither: the default design's stability at an unusual `Ts` is the baseline's
        // property, not an input error).
        if self.att_wn_rad_s.is_some() || self.att_zeta.is_some() {
            let gains = Se3Gains::from_design(params, &self.design_over(base));
            let rho = gains.attitude_zoh_pole_radius(params);
            if rho >= 1.0 {
                return Err(ConfigError::new(
                    if self.att_wn_rad_s.is_some() {
                        "att_wn_rad_s"
                    } else {
                        "att_zeta"
                    },
                    format!(
                        "the attitude loop sampled at Ts = {} s is unstable (discrete pole radius {rho:.3} >= 1)",
                        params.ts
                    ),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use neuroquad_core::neural::NeuralSmcConfig;

    #[test]
    fn empty_tables_are_the_core_defaults() {
        let t = NeuralSmcTable::default();
        assert_eq!(t.config(), NeuralSmcConfig::default());
        assert_eq!(Se3Table::default().design(), Se3Design::DEFAULT);
        // Degrees are converted exactly: 45 deg is the core's FRAC_PI_4.
        let t = NeuralSmcTable {
            tilt_max_deg: Some(45.0),
            ..Default::default()
        };
        assert_eq!(t.config(), NeuralSmcConfig::default());
    }
}
