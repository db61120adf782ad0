//! Scenarios: the TOML schema a user writes, its validation, and the paper's two experiments as
//! built-ins (Section IV; `docs/src/design/paper.md`).
//!
//! Every table denies unknown keys, so a typo (`mas_kg`) is an error naming the key rather than
//! a silently ignored setting. [`Scenario::validate`] then checks values (signs, ranges, hover
//! within the thrust limits, events inside the run); every error names the dotted field.
//!
//! ```toml
//! name = "circle_wind"
//! duration_s = 120.0
//! settle_s = 10.0
//! seed = 7
//!
//! [airframe]           # the true airframe, Table II; every key optional
//! mass_kg = 1.4
//!
//! [plant]              # truth-plant effects
//! substeps = 10
//! drag = true
//! cd = 0.05
//! flapping = true
//! flap_angle_deg = 5.0
//!
//! [wind]
//! mean_speed_m_s = 2.0
//! [wind.turbulence]
//! intensity = "light"
//!
//! [actuators]          # motor lag, transport delay, rotor faults (plant/actuator.rs)
//! time_constant_s = 0.05
//! delay_steps = 1
//!
//! [[events]]           # instantaneous mass changes (payload at the centre of mass)
//! t_s = 400.0
//! mass_scale = 1.25
//!
//! [trajectory.path]
//! kind = "circle"
//! radius_m = 1.0
//! period_s = 40.0
//! altitude_m = 1.0
//!
//! [sensors.imu]        # simulated sensors (sensors/); white-noise keys for `noisy`
//! rate_hz = 500.0
//! [sensors.position]
//! rate_hz = 100.0
//!
//! [estimator]          # what the controller receives: "truth", "noisy", "ekf" or "ekf-horizon"
//! kind = "ekf-horizon"
//! fusion_rate_hz = 100.0  # ekf-horizon only (default 100)
//!
//! [controller]          # which controller flies (default neural-smc) and its parameters
//! name = "neural-smc"
//! [controller.neural_smc]
//! k1 = 0.8
//! [controller.model]    # what the controllers believe (default: the truth)
//! mass_kg = 1.26
//! ```
//!
//! Parsing a scenario (every error names the dotted key):
//!
//! ```
//! use neuroquad_sim::Scenario;
//!
//! let text = r#"
//!     name = "hover"
//!     duration_s = 20.0
//!     [trajectory.path]
//!     kind = "hover"
//!     position_m = [0.0, 0.0, 1.0]
//!     [controller.neural_smc]
//!     k1 = [0.8, 0.8, 0.7]
//! "#;
//! let sc = Scenario::from_toml(text).unwrap();
//! assert_eq!(sc.steps(), 1000);
//! assert_eq!(sc.controller.neural_smc.config().gains.k1, [0.8, 0.8, 0.7]);
//!
//! let err = Scenario::from_toml(&text.replace("k1 = [0.8, 0.8, 0.7]", "k1 = 1.2")).unwrap_err();
//! assert_eq!(err.field, "controller.neural_smc.k1");
//! let err = Scenario::from_toml(&text.replace("k1 =", "kl =")).unwrap_err();
//! assert_eq!(err.field, "controller.neural_smc.kl");
//! ```

pub use crate::controllers::{ControllerConfig, ControllerModel};
use crate::error::{count, ConfigError};
pub use crate::plant::ActuatorConfig;
use crate::plant::PlantConfig;
pub use crate::runner::estimation::{EstimatorConfig, EstimatorKind};
pub use crate::sensors::SensorConfig;
use crate::trajectory::TrajectoryConfig;
use crate::wind::WindConfig;
use neuroquad_core::params::{Layout, ParamError, Params, QBALL_X4};
use serde::Deserialize;

pub mod keys;

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name; outputs go to `OUT/<name>/`.
    pub name: String,
    /// One line for `neuroquad scenarios`.
    #[serde(default)]
    pub description: String,
    /// Length of the run, s.
    pub duration_s: f64,
    /// Metrics skip the first `settle_s` seconds (the join onto the reference).
    #[serde(default = "default_settle")]
    pub settle_s: f64,
    /// Seed of every random source in the run (wind, sensor noise, initial weights).
    #[serde(default)]
    pub seed: u64,
    /// The true airframe (`[airframe]`, Table II); what the controllers believe is
    /// `[controller.model]`, which defaults to it.
    #[serde(default)]
    pub airframe: VehicleConfig,
    /// Truth-plant effects.
    #[serde(default)]
    pub plant: PlantConfig,
    /// Actuators: motor lag, transport delay, rotor faults (see [`crate::plant::actuator`]).
    #[serde(default)]
    pub actuators: ActuatorConfig,
    /// Wind, turbulence and gusts.
    #[serde(default)]
    pub wind: WindConfig,
    /// Mass events, in time order.
    #[serde(default)]
    pub events: Vec<MassEvent>,
    /// The reference.
    pub trajectory: TrajectoryConfig,
    /// Where the vehicle starts.
    #[serde(default)]
    pub initial: InitialConfig,
    /// Sensors: white noise on the state (the `noisy` estimator), IMU, position sensor
    /// (see [`crate::sensors`]).
    #[serde(default)]
    pub sensors: SensorConfig,
    /// What the controller receives: the truth, the noisy truth or the EKF's estimate (see
    /// [`crate::runner::estimation`]).
    #[serde(default)]
    pub estimator: EstimatorConfig,
    /// Which controller flies (overridable with `--controller`) and each controller family's
    /// parameters (see [`crate::controllers::config`]).
    #[serde(default)]
    pub controller: ControllerConfig,
    /// When a run counts as lost (stopped with an error).
    #[serde(default)]
    pub limits: LimitsConfig,
    /// What the CLI writes.
    #[serde(default)]
    pub output: OutputConfig,
}

/// The `[limits]` section: a run that crosses one of these has lost the vehicle and stops with
/// an error (a crash, not a bad score). Checked on the true state after every control step.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsConfig {
    /// Largest tilt `acos(cos phi cos theta)` before the vehicle counts as flipped, degrees.
    pub max_tilt_deg: f64,
    /// Largest distance from the reference before the vehicle counts as flown away, m.
    pub max_position_error_m: f64,
}

impl Default for LimitsConfig {
    fn default() -> Self {
        LimitsConfig {
            max_tilt_deg: 90.0,
            max_position_error_m: 20.0,
        }
    }
}

/// Longest run accepted, in control steps (a 55-hour flight at 50 Hz). Memory does not grow
/// with the length (streamed CSV, bounded figure copy, reference generated as the run goes),
/// but time does: an absurd duration is refused, not attempted.
pub const MAX_STEPS: usize = 10_000_000;

fn default_settle() -> f64 {
    10.0
}

/// The `[airframe]` section: the true airframe, Table II, every key optional.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleConfig {
    /// `[I1, I2, I3]`, kg m².
    pub inertia_kg_m2: [f64; 3],
    /// `m_G`, kg.
    pub mass_kg: f64,
    /// Per-rotor thrust limit, N.
    pub thrust_max_n: f64,
    /// `kappa_S`, m.
    pub k_s_m: f64,
    /// `L`, m.
    pub arm_m: f64,
    /// `d`, m.
    pub rotor_height_m: f64,
    /// `g`, m/s².
    pub gravity_m_s2: f64,
    /// `Ts`, s.
    pub ts_s: f64,
    /// Rotor layout, `"+"` (Table II, the default) or `"x"`
    /// ([`neuroquad_core::params::Layout`]: rotor order and spin seen from above).
    pub layout: String,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        let p = QBALL_X4;
        VehicleConfig {
            inertia_kg_m2: p.inertia,
            mass_kg: p.mass,
            thrust_max_n: p.thrust_max,
            k_s_m: p.k_s,
            arm_m: p.arm,
            rotor_height_m: p.rotor_height,
            gravity_m_s2: p.gravity,
            ts_s: p.ts,
            layout: p.layout.name().to_string(),
        }
    }
}

impl VehicleConfig {
    /// The core parameter set.
    pub fn params(&self) -> Params {
        Params {
            inertia: self.inertia_kg_m2,
            mass: self.mass_kg,
            thrust_max: self.thrust_max_n,
            k_s: self.k_s_m,
            arm: self.arm_m,
            rotor_height: self.rotor_height_m,
            gravity: self.gravity_m_s2,
            ts: self.ts_s,
            // `validate` refuses another name; unvalidated, an unknown one reads as `+`.
            layout: Layout::from_name(&self.layout).unwrap_or_default(),
        }
    }

    /// Check each key against its range ([`KEYS`], which takes the core's `params::RANGES`);
    /// the core checks hover against the thrust limit. Errors name the key relative to
    /// `[airframe]`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let check = |key: &str, v: f64| keys::check("airframe", key, v);
        keys::check_each("airframe", "inertia_kg_m2", &self.inertia_kg_m2)?;
        check("mass_kg", self.mass_kg)?;
        check("thrust_max_n", self.thrust_max_n)?;
        check("k_s_m", self.k_s_m)?;
        check("arm_m", self.arm_m)?;
        check("rotor_height_m", self.rotor_height_m)?;
        check("gravity_m_s2", self.gravity_m_s2)?;
        check("ts_s", self.ts_s)?;
        if Layout::from_name(&self.layout).is_none() {
            return Err(ConfigError::new(
                "layout",
                format!("must be \"+\" or \"x\", not {:?}", self.layout),
            ));
        }
        Ok(())
    }
}

/// A core parameter error as a [`ConfigError`] naming the key of `[airframe]` (or of
/// `[controller.model]`, whose keys are the same names) relative to its table.
pub(crate) fn param_error(e: ParamError) -> ConfigError {
    match e {
        ParamError::NotFinite(f) => ConfigError::new(vehicle_key(f), "must be a finite number"),
        ParamError::OutOfRange(f, r) => ConfigError::new(vehicle_key(f), format!("must lie in {r}")),
        ParamError::HoverAboveLimit {
            hover_per_rotor,
            thrust_max,
        } => ConfigError::new(
            "thrust_max_n",
            format!(
                "hover needs {hover_per_rotor:.3} N per rotor, at or above the limit of {thrust_max:.3} N"
            ),
        ),
    }
}

/// Map a core parameter name to its key in `[airframe]`.
fn vehicle_key(core: &str) -> String {
    match core {
        "inertia[0]" => "inertia_kg_m2[0]".into(),
        "inertia[1]" => "inertia_kg_m2[1]".into(),
        "inertia[2]" => "inertia_kg_m2[2]".into(),
        "gravity_m_s2" | "mass_kg" | "thrust_max_n" | "k_s_m" | "arm_m" | "rotor_height_m"
        | "ts_s" => core.into(),
        other => other.into(),
    }
}

/// An instantaneous change of the vehicle's true mass (a payload picked up or dropped at the
/// centre of mass). The controller is not told.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassEvent {
    /// When, s.
    pub t_s: f64,
    /// New mass as a multiple of the nominal mass (1.25 = +25 %).
    pub mass_scale: f64,
    /// New inertia as a multiple of the nominal inertia.
    #[serde(default = "one")]
    pub inertia_scale: f64,
}

fn one() -> f64 {
    1.0
}

/// The `[initial]` section: where the vehicle starts, relative to the reference's start.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialConfig {
    /// Offset of the start from the reference's first point, m.
    pub offset_m: [f64; 3],
    /// Initial yaw offset, degrees.
    pub yaw_offset_deg: f64,
}

/// The `[output]` section: what the CLI writes for this scenario.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// Write `timeseries.csv`.
    pub csv: bool,
    /// Draw the figures.
    pub figures: bool,
    /// Also write SVG copies of the figures.
    pub svg: bool,
}

impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig {
            csv: true,
            figures: true,
            svg: false,
        }
    }
}

impl Scenario {
    /// Parse a scenario from TOML text. Unknown keys and wrong types are errors that name the
    /// key by its dotted path (`trajectory.path.radius_m`, `events[1].t_s`).
    pub fn from_toml(text: &str) -> Result<Scenario, ConfigError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| {
            crate::error::toml_number_error(text, &e).unwrap_or_else(|| {
                ConfigError::new("scenario", e.to_string().trim_end().replace('\n', " "))
            })
        })?;
        Scenario::from_value(toml::Value::Table(table))
    }

    /// Parse from an already-edited TOML value (overrides and sweeps set keys on the value,
    /// then parse); errors name the dotted path the deserializer was at.
    pub fn from_value(value: toml::Value) -> Result<Scenario, ConfigError> {
        // "vehicle" names the preset `neural-smc-vehicle` too: the true airframe's table is
        // `[airframe]`, and the old name is refused naming it.
        if value.get("vehicle").is_some() {
            return Err(ConfigError::new(
                "vehicle",
                "is no longer a key: write [airframe] (the true airframe; what the controllers believe is [controller.model])",
            ));
        }
        let s: Scenario = serde_path_to_error::deserialize(value).map_err(|e| path_error(&e))?;
        s.validate()?;
        Ok(s)
    }

    /// The true vehicle's parameters (what the plant flies; the controllers' default belief).
    pub fn params(&self) -> Params {
        self.airframe.params()
    }

    /// What the controllers believe: `[controller.model]` over the truth.
    pub fn controller_model(&self) -> ControllerModel {
        self.controller
            .model
            .resolve(&self.params(), &self.actuators)
    }

    /// What the controller receives (`[estimator] kind`, resolved).
    pub fn estimator_kind(&self) -> EstimatorKind {
        self.estimator.resolve(&self.sensors)
    }

    /// Number of control steps in the run.
    pub fn steps(&self) -> usize {
        (self.duration_s / self.airframe.ts_s).round() as usize
    }

    /// Check every value against its documented range (see [`KEYS`]); the error names the
    /// dotted field. Nothing is built or flown before this passes.
    pub fn validate(&self) -> Result<(), ConfigError> {
        crate::name::check_name("name", &self.name)?;
        if self.description.len() > MAX_DESCRIPTION {
            return Err(ConfigError::new(
                "description",
                format!(
                    "is {} bytes long (at most {MAX_DESCRIPTION})",
                    self.description.len()
                ),
            ));
        }
        let p = self.params();
        self.airframe.validate().map_err(|e| e.within("airframe"))?;
        p.validate()
            .map_err(|e| param_error(e).within("airframe"))?;
        keys::check("", "duration_s", self.duration_s)?;
        if self.duration_s > MAX_STEPS as f64 * p.ts {
            return Err(ConfigError::new(
                "duration_s",
                format!(
                    "must be at most {} s ({MAX_STEPS} control steps of airframe.ts_s = {} s; got {})",
                    MAX_STEPS as f64 * p.ts,
                    p.ts,
                    crate::error::Num(self.duration_s)
                ),
            ));
        }
        keys::check("", "settle_s", self.settle_s)?;
        if self.settle_s >= self.duration_s {
            return Err(ConfigError::new(
                "settle_s",
                format!(
                    "must be shorter than duration_s ({} s): no samples would be scored",
                    self.duration_s
                ),
            ));
        }
        if self.steps() == 0 {
            return Err(ConfigError::new(
                "duration_s",
                "is shorter than one control period",
            ));
        }
        self.plant.validate().map_err(|e| e.within("plant"))?;
        self.wind.validate().map_err(|e| e.within("wind"))?;
        for (i, g) in self.wind.gusts.iter().enumerate() {
            if g.start_s >= self.duration_s {
                return Err(ConfigError::new(
                    format!("wind.gusts[{i}].start_s"),
                    format!(
                        "{} s is not before the end of the run (duration_s = {} s): the gust would never blow",
                        g.start_s, self.duration_s
                    ),
                ));
            }
        }
        self.trajectory
            .validate()
            .map_err(|e| e.within("trajectory"))?;
        count("events", self.events.len(), 0, MAX_EVENTS)?;
        let mut last = f64::NEG_INFINITY;
        for (i, ev) in self.events.iter().enumerate() {
            let f = |k: &str| format!("events[{i}].{k}");
            keys::check("", &f("t_s"), ev.t_s)?;
            if ev.t_s >= self.duration_s {
                return Err(ConfigError::new(
                    f("t_s"),
                    format!(
                        "{} s is not before the end of the run (duration_s = {} s): the event would never fire",
                        ev.t_s, self.duration_s
                    ),
                ));
            }
            keys::check("", &f("mass_scale"), ev.mass_scale)?;
            keys::check("", &f("inertia_scale"), ev.inertia_scale)?;
            if ev.t_s < last {
                return Err(ConfigError::new(f("t_s"), "events must be in time order"));
            }
            last = ev.t_s;
            let hover = ev.mass_scale * p.mass * p.gravity / 4.0;
            if hover >= p.thrust_max {
                return Err(ConfigError::new(
                    f("mass_scale"),
                    format!(
                        "hover would need {hover:.3} N per rotor, at or above airframe.thrust_max_n = {}",
                        p.thrust_max
                    ),
                ));
            }
        }
        keys::check_each("", "initial.offset_m", &self.initial.offset_m)?;
        keys::check("", "initial.yaw_offset_deg", self.initial.yaw_offset_deg)?;
        self.actuators
            .validate()
            .map_err(|e| e.within("actuators"))?;
        for (i, f) in self.actuators.faults.iter().enumerate() {
            if f.t_s >= self.duration_s {
                return Err(ConfigError::new(
                    format!("actuators.faults[{i}].t_s"),
                    format!(
                        "{} s is not before the end of the run (duration_s = {} s): the fault would never happen",
                        f.t_s, self.duration_s
                    ),
                ));
            }
        }
        let sensors = self
            .sensors
            .build(p.ts, self.plant.substeps)
            .map_err(|e| e.within("sensors"))?;
        self.estimator.validate(&self.sensors, &sensors)?;
        keys::check("", "limits.max_tilt_deg", self.limits.max_tilt_deg)?;
        keys::check(
            "",
            "limits.max_position_error_m",
            self.limits.max_position_error_m,
        )?;
        self.controller
            .validate(&p)
            .map_err(|e| e.within("controller"))?;
        self.controller
            .check_laps(self.trajectory.path.period_s())
            .map_err(|e| e.within("controller"))
    }
}

/// Longest scenario name (see [`crate::name`]).
pub const MAX_NAME: usize = crate::name::MAX_NAME;
/// Longest description, bytes.
pub const MAX_DESCRIPTION: usize = 1000;
/// Most mass events in one scenario.
pub const MAX_EVENTS: usize = 10_000;

pub use keys::{KeyDoc, Number, KEYS};

/// A deserialization error as a [`ConfigError`] naming the dotted key: the path the
/// deserializer was at, plus the field an unknown- or missing-field message names.
pub fn path_error(e: &serde_path_to_error::Error<toml::de::Error>) -> ConfigError {
    let path = e.path().to_string();
    let path = if path == "." { String::new() } else { path };
    let msg = e.inner().message().trim_end().to_string();
    let named = msg
        .split('`')
        .nth(1)
        .filter(|_| msg.starts_with("unknown field") || msg.starts_with("missing field"));
    let field = match named {
        Some(f) if path.is_empty() => f.to_string(),
        Some(f) if !path.ends_with(&format!(".{f}")) && path != f => format!("{path}.{f}"),
        _ if path.is_empty() => "scenario".to_string(),
        _ => path,
    };
    ConfigError::new(field, msg)
}

/// A built-in scenario: its name and its TOML text (the same files as under `scenarios/`).
pub struct Builtin {
    /// Name, as given to `neuroquad run`.
    pub name: &'static str,
    /// The file's text.
    pub toml: &'static str,
    /// One of the paper's experiments (what `neuroquad reproduce` flies).
    pub paper: bool,
}

/// The built-in scenarios, compiled in so `neuroquad reproduce` needs no files: the paper's
/// experiments, then the same experiments on the vehicle a lab would fly (`_real`: motor lag,
/// transport delay, mocap and IMU through the EKF, a controller model 10 % off), then
/// `circle_fast` (ten laps of a fast circle, scored per lap) and `crazyflie` (a Crazyflie-class
/// micro quadrotor, X layout, RotorPy's published numbers, on a 1 m/s circle).
pub const BUILTINS: [Builtin; 6] = [
    Builtin {
        name: "rossler",
        toml: include_str!("../../../../scenarios/rossler.toml"),
        paper: true,
    },
    Builtin {
        name: "circle_wind",
        toml: include_str!("../../../../scenarios/circle_wind.toml"),
        paper: true,
    },
    Builtin {
        name: "rossler_real",
        toml: include_str!("../../../../scenarios/rossler_real.toml"),
        paper: false,
    },
    Builtin {
        name: "circle_wind_real",
        toml: include_str!("../../../../scenarios/circle_wind_real.toml"),
        paper: false,
    },
    Builtin {
        name: "circle_fast",
        toml: include_str!("../../../../scenarios/circle_fast.toml"),
        paper: false,
    },
    Builtin {
        name: "crazyflie",
        toml: include_str!("../../../../scenarios/crazyflie.toml"),
        paper: false,
    },
];

/// The paper's experiments among [`BUILTINS`].
pub fn paper_builtins() -> impl Iterator<Item = &'static Builtin> {
    BUILTINS.iter().filter(|b| b.paper)
}

/// Look up a built-in scenario by name.
pub fn builtin(name: &str) -> Option<Result<Scenario, ConfigError>> {
    BUILTINS
        .iter()
        .find(|b| b.name == name)
        .map(|b| Scenario::from_toml(b.toml))
}

#[cfg(test)]
mod path_tests {
    use super::*;

    fn field(text: &str) -> String {
        Scenario::from_toml(text).unwrap_err().field
    }

    #[test]
    fn errors_name_the_dotted_key() {
        let base = BUILTINS[1].toml;
        let e = field(&base.replace("cd = 0.05", "cd = \"x\""));
        assert_eq!(e, "plant.cd");
        let e = field(&format!("{base}\n[[events]]\nt_s = 1.0\n"));
        assert_eq!(e, "events[0].mass_scale");
        let e = field(&base.replace("radius_m = 1.0", "radius_m = \"one\""));
        assert_eq!(e, "trajectory.path.radius_m");
        let e = field(&base.replace("radius_m = 1.0", "radius = 1.0"));
        assert_eq!(e, "trajectory.path.radius");
    }
}
