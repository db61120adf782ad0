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
//! [controller.neural_smc.velocity_training]
//! q = 2e-4                   # the velocity neurons' weight filter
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
//! The keys of each family's table, their units, ranges and defaults are the rows its
//! controller declares in `neuroquad-core` (`neural::OPTIONS`, `se3::OPTIONS`,
//! `se3_tuned::OPTIONS`, `indi::OPTIONS`, read through [`super::options`]); the book's
//! reference page of the controller options is generated from them.
//!
//! Every key is optional: a missing key takes the controller's own default from
//! `neuroquad-core` (the one place defaults are written), so an empty table flies exactly the
//! default controller. A table is validated whichever controller flies and used whenever its
//! family flies; the presets `neural-smc-literal` and `nominal-smc` fix a few keys over it (see
//! [`super::resolve`]), and the values that really flew are in `summary.json`'s `ctrl.*` params.

use super::options::{Declared, OptionTable};
use crate::error::ConfigError;
use crate::plant::actuator::ActuatorConfig;
use crate::scenario::keys;
use neuroquad_core::options::OptionDef;
use neuroquad_core::params::Params;
use neuroquad_core::se3::{Se3Design, Se3Gains, OPTIONS as SE3_OPTIONS};
use serde::Deserialize;

pub use super::se3_tuned::Se3TunedTable;

/// The `[controller]` section.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Which controller flies (one of [`super::NAMES`]); `None` flies [`super::DEFAULT`]
    /// (`neural-smc`). `--controller NAME` overrides it.
    pub name: Option<String>,
    /// The arithmetic the controller flies in: `"f64"` (the default) or `"f32"`, the flight
    /// build's single precision (`super::precision`).
    pub precision: super::Precision,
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
    /// (`[airframe]`), the default of every model key; the controllers are designed with the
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
            .validate_table()
            .map_err(|e| e.within("neural_smc"))?;
        self.se3
            .validate_for(&params)
            .map_err(|e| e.within("se3"))?;
        self.se3_tuned
            .validate_for(&params)
            .map_err(|e| e.within("se3_tuned"))?;
        self.indi
            .validate_for(&params)
            .map_err(|e| e.within("indi"))?;
        Ok(())
    }

    /// The lap learners' periods against the path's (`path`, `None` for a path without one):
    /// on a periodic path a learner's period must be a whole number of the path's laps (one
    /// lap, or a pattern of several), or it would chase a drifting phase
    /// (`--set trajectory.path.period_s=3` on `circle_fast` would otherwise leave the learner
    /// at 3.6 s without a word).
    pub fn check_laps(&self, path: Option<f64>) -> Result<(), ConfigError> {
        let Some(path) = path else {
            return Ok(());
        };
        for (table, period) in [
            ("neural_smc", self.neural_smc.get("lap_learner.period_s")),
            ("se3_tuned", self.se3_tuned.get("lap_learner.period_s")),
        ] {
            let Some(period) = period.filter(|v| *v > 0.0) else {
                continue;
            };
            let laps = (period / path).round();
            if laps < 1.0 || (period - laps * path).abs() > 1e-9 * path.max(1.0) {
                return Err(ConfigError::new(
                    "lap_learner.period_s",
                    format!(
                        "{period} s is not a whole number of the path's laps (trajectory.path.period_s = {path} s): the learner would chase a drifting phase"
                    ),
                )
                .within(table));
            }
        }
        Ok(())
    }
}

/// `[controller.model]`: what the controllers believe about the vehicle, apart from the truth
/// (`[airframe]` and `[actuators]`). Every key is optional and defaults to the truth's value, so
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

    /// Check every key that is set against its range (`scenario::KEYS`; errors relative to
    /// the table), the pairs that exclude each other, that the model can hover, and the whole
    /// model against the core's ranges (a scale can carry the airframe's value out of them:
    /// the error then names the scale).
    pub fn validate(&self, vehicle: &Params) -> Result<(), ConfigError> {
        let check = |key: &str, v: f64| keys::check("controller.model", key, v);
        if let Some(v) = self.mass_kg {
            check("mass_kg", v)?;
        }
        if let Some(v) = self.mass_scale {
            check("mass_scale", v)?;
            if self.mass_kg.is_some() {
                return Err(ConfigError::new(
                    "mass_scale",
                    "set either mass_kg or mass_scale, not both",
                ));
            }
        }
        if let Some(a) = self.inertia_kg_m2 {
            keys::check_each("controller.model", "inertia_kg_m2", &a)?;
        }
        if let Some(v) = self.inertia_scale {
            check("inertia_scale", v)?;
            if self.inertia_kg_m2.is_some() {
                return Err(ConfigError::new(
                    "inertia_scale",
                    "set either inertia_kg_m2 or inertia_scale, not both",
                ));
            }
        }
        if let Some(v) = self.arm_m {
            check("arm_m", v)?;
        }
        if let Some(v) = self.k_s_m {
            check("k_s_m", v)?;
        }
        if let Some(v) = self.thrust_max_n {
            check("thrust_max_n", v)?;
        }
        if let Some(v) = self.actuator_time_constant_s {
            check("actuator_time_constant_s", v)?;
        }
        if let Some(v) = self.delay_steps {
            keys::check_whole("controller.model", "delay_steps", v)?;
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
        p.validate().map_err(|e| {
            let e = crate::scenario::param_error(e);
            if e.field == "mass_kg" && self.mass_kg.is_none() && self.mass_scale.is_some() {
                let reason = format!("scales the mass to {} kg, which {}", p.mass, e.reason);
                ConfigError::new("mass_scale", reason)
            } else if e.field.starts_with("inertia_kg_m2")
                && self.inertia_kg_m2.is_none()
                && self.inertia_scale.is_some()
            {
                let reason = format!(
                    "scales the inertia to {:?} kg m^2, which {}",
                    p.inertia, e.reason
                );
                ConfigError::new("inertia_scale", reason)
            } else {
                e
            }
        })
    }
}

pub use super::neural_smc::NeuralSmcTable;

impl Declared for Se3Design {
    const ROWS: &'static [OptionDef<Self>] = &SE3_OPTIONS;
    const RENAMED: &'static [(&'static str, &'static str)] = &[];
}

/// `[controller.se3]`: the design targets the SE(3) baseline's gains are derived from by pole
/// placement (see `neuroquad_core::se3::Se3Design`); the derived gains are in `summary.json`.
pub type Se3Table = OptionTable<Se3Design>;

impl OptionTable<Se3Design> {
    /// The design: [`Se3Design::DEFAULT`] with this table's keys on top.
    pub fn design(&self) -> Se3Design {
        self.apply(Se3Design::DEFAULT)
    }

    /// Check every key that is set, and that the sampled attitude loop of the resulting gains
    /// is stable at the vehicle's `Ts` and inertia.
    pub fn validate_for(&self, params: &Params) -> Result<(), ConfigError> {
        self.validate()?;
        let wn = self.get("att_wn_rad_s").is_some();
        let zeta = self.get("att_zeta").is_some();
        attitude_stable(params, &self.design(), wn, zeta)
    }
}

/// The sampled attitude loop of the gains `design` gives, checked when the user set its
/// natural frequency (`wn`) or damping (`zeta`) (the default design's stability at an unusual
/// `Ts` is the baseline's property, not an input error).
pub(crate) fn attitude_stable(
    params: &Params,
    design: &Se3Design,
    wn: bool,
    zeta: bool,
) -> Result<(), ConfigError> {
    if !(wn || zeta) {
        return Ok(());
    }
    let gains = Se3Gains::from_design(params, design);
    let rho = gains.attitude_zoh_pole_radius(params);
    if rho >= 1.0 {
        return Err(ConfigError::new(
            if wn { "att_wn_rad_s" } else { "att_zeta" },
            format!(
                "the attitude loop sampled at Ts = {} s is unstable (discrete pole radius {rho:.3} >= 1)",
                params.ts
            ),
        ));
    }
    Ok(())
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
        let t = NeuralSmcTable::from_toml("tilt_max_deg = 45.0").unwrap();
        assert_eq!(t.config(), NeuralSmcConfig::default());
    }
}
