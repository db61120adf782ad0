//! Scenarios: the TOML schema a user writes, its validation, and the paper's two experiments as
//! built-ins (Section IV; DESIGN.md section 6).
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
//! [vehicle]            # Table II; every key optional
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
//! [controller]          # which controller flies (default neural-smc) and its parameters
//! name = "neural-smc"
//! [controller.neural_smc]
//! k1 = 0.8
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

pub use crate::controllers::ControllerConfig;
use crate::error::{finite, non_negative, positive, ConfigError};
use crate::plant::PlantConfig;
use crate::trajectory::TrajectoryConfig;
use crate::wind::WindConfig;
use neuroquad_core::params::{ParamError, Params, QBALL_X4};
use serde::Deserialize;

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
    /// Nominal vehicle (Table II); what the controller is told.
    #[serde(default)]
    pub vehicle: VehicleConfig,
    /// Truth-plant effects.
    #[serde(default)]
    pub plant: PlantConfig,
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
    /// Measurement noise.
    #[serde(default)]
    pub sensors: SensorConfig,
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

/// Longest run accepted, in control steps (a 55-hour flight at 50 Hz): the reference table
/// is built for the whole run, so an absurd duration must be refused, not attempted.
pub const MAX_STEPS: usize = 10_000_000;

fn default_settle() -> f64 {
    10.0
}

/// The `[vehicle]` section: Table II, every key optional.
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
        }
    }
}

fn param_error(e: ParamError) -> ConfigError {
    match e {
        ParamError::NotFinite(f) => ConfigError::new(vehicle_key(f), "must be a finite number"),
        ParamError::NotPositive(f) => ConfigError::new(vehicle_key(f), "must be greater than zero"),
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

/// Map a core parameter name to its key in `[vehicle]`.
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

/// The `[sensors]` section: zero-mean Gaussian noise on the measured state (the logged state and
/// the metrics use the true state).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Standard deviation on phi, theta, psi, rad.
    pub attitude_std_rad: f64,
    /// Standard deviation on p, q, r, rad/s.
    pub rate_std_rad_s: f64,
    /// Standard deviation on x, y, z, m.
    pub position_std_m: f64,
    /// Standard deviation on u, v, w, m/s.
    pub velocity_std_m_s: f64,
}

impl SensorConfig {
    /// True when no noise is configured.
    pub fn is_noiseless(&self) -> bool {
        self.attitude_std_rad == 0.0
            && self.rate_std_rad_s == 0.0
            && self.position_std_m == 0.0
            && self.velocity_std_m_s == 0.0
    }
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
    /// Parse a scenario from TOML text. Unknown keys and wrong types are errors that name the key.
    pub fn from_toml(text: &str) -> Result<Scenario, ConfigError> {
        let s: Scenario = toml::from_str(text).map_err(|e| {
            let mut err = toml_error(&e);
            if let Some(span) = e.span() {
                err.field = locate_key(text, span.start, &err.field);
            }
            err
        })?;
        s.validate()?;
        Ok(s)
    }

    /// Parse from an already-edited TOML value (sweeps set keys on the value, then parse).
    pub fn from_value(value: toml::Value) -> Result<Scenario, ConfigError> {
        match value.clone().try_into::<Scenario>() {
            Ok(s) => {
                s.validate()?;
                Ok(s)
            }
            // The value carries no positions; re-render it so the error can name the table.
            Err(e) => match toml::to_string(&value) {
                Ok(text) => Scenario::from_toml(&text),
                Err(_) => Err(toml_error(&e)),
            },
        }
    }

    /// The nominal parameters (what the controller is told).
    pub fn params(&self) -> Params {
        self.vehicle.params()
    }

    /// Number of control steps in the run.
    pub fn steps(&self) -> usize {
        (self.duration_s / self.vehicle.ts_s).round() as usize
    }

    /// Check every value; the error names the dotted field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.name.trim().is_empty() {
            return Err(ConfigError::new("name", "must not be empty"));
        }
        if self.name.starts_with('.') {
            return Err(ConfigError::new(
                "name",
                "must not start with '.' (it names the output folder; `..` would leave it)",
            ));
        }
        if !self
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
        {
            return Err(ConfigError::new(
                "name",
                "may only contain letters, digits, '_', '-' and '.' (it names the output folder)",
            ));
        }
        positive("duration_s", self.duration_s)?;
        non_negative("settle_s", self.settle_s)?;
        if self.settle_s >= self.duration_s {
            return Err(ConfigError::new(
                "settle_s",
                format!(
                    "must be shorter than duration_s ({} s): no samples would be scored",
                    self.duration_s
                ),
            ));
        }
        let p = self.params();
        p.validate().map_err(|e| param_error(e).within("vehicle"))?;
        if self.duration_s / p.ts > MAX_STEPS as f64 {
            return Err(ConfigError::new(
                "duration_s",
                format!(
                    "{} s is more than {MAX_STEPS} control steps; split the run",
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
        self.trajectory
            .validate()
            .map_err(|e| e.within("trajectory"))?;
        let mut last = f64::NEG_INFINITY;
        for (i, ev) in self.events.iter().enumerate() {
            let f = |k: &str| format!("events[{i}].{k}");
            non_negative(&f("t_s"), ev.t_s)?;
            positive(&f("mass_scale"), ev.mass_scale)?;
            positive(&f("inertia_scale"), ev.inertia_scale)?;
            if ev.t_s < last {
                return Err(ConfigError::new(f("t_s"), "events must be in time order"));
            }
            last = ev.t_s;
            let hover = ev.mass_scale * p.mass * p.gravity / 4.0;
            if hover >= p.thrust_max {
                return Err(ConfigError::new(
                    f("mass_scale"),
                    format!(
                        "hover would need {hover:.3} N per rotor, at or above vehicle.thrust_max_n = {}",
                        p.thrust_max
                    ),
                ));
            }
        }
        for (i, v) in self.initial.offset_m.iter().enumerate() {
            finite(&format!("initial.offset_m[{i}]"), *v)?;
        }
        finite("initial.yaw_offset_deg", self.initial.yaw_offset_deg)?;
        let s = &self.sensors;
        non_negative("sensors.attitude_std_rad", s.attitude_std_rad)?;
        non_negative("sensors.rate_std_rad_s", s.rate_std_rad_s)?;
        non_negative("sensors.position_std_m", s.position_std_m)?;
        non_negative("sensors.velocity_std_m_s", s.velocity_std_m_s)?;
        positive("limits.max_tilt_deg", self.limits.max_tilt_deg)?;
        positive(
            "limits.max_position_error_m",
            self.limits.max_position_error_m,
        )?;
        self.controller
            .validate(&p)
            .map_err(|e| e.within("controller"))?;
        Ok(())
    }
}

/// Turn a TOML parse error into a [`ConfigError`] naming the key where the parser knows it.
fn toml_error(e: &toml::de::Error) -> ConfigError {
    let msg = e.message().to_string();
    // The toml crate reports unknown keys as "unknown field `x`, expected one of ...".
    let field = msg
        .split('`')
        .nth(1)
        .filter(|_| msg.starts_with("unknown field") || msg.starts_with("missing field"))
        .map(str::to_string);
    let location = e
        .span()
        .map(|s| format!(" (at byte {})", s.start))
        .unwrap_or_default();
    ConfigError::new(
        field.unwrap_or_else(|| "scenario".into()),
        format!("{msg}{location}"),
    )
}

/// The dotted path of the key at byte `offset` of `text`: the enclosing `[table]` (with an index
/// for `[[array]]` tables) plus `key`. Falls back to `key` when the text gives no table.
fn locate_key(text: &str, offset: usize, key: &str) -> String {
    let before = &text[..offset.min(text.len())];
    let mut table: Option<String> = None;
    let mut counts: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    for line in before.lines() {
        let l = line.trim();
        if let Some(inner) = l.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let name = inner.trim().to_string();
            let n = counts.entry(name.clone()).or_insert(0);
            table = Some(format!("{name}[{n}]"));
            *n += 1;
        } else if let Some(inner) = l.strip_prefix('[').and_then(|r| r.split(']').next()) {
            table = Some(inner.trim().to_string());
        }
    }
    // A key that the parser could not name (a wrong type, say) is the key on the offending line.
    let key = if key == "scenario" {
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let rest = &text[line_start..];
        let line = rest.lines().next().unwrap_or("");
        match line.split('=').next().map(str::trim) {
            Some(k) if !k.is_empty() && !k.starts_with('[') && line.contains('=') => k.to_string(),
            _ => key.to_string(),
        }
    } else {
        key.to_string()
    };
    match table {
        Some(t) if !key.starts_with(&format!("{t}.")) => format!("{t}.{key}"),
        _ => key,
    }
}

/// A built-in scenario: its name and its TOML text (the same files as under `scenarios/`).
pub struct Builtin {
    /// Name, as given to `neuroquad run`.
    pub name: &'static str,
    /// The file's text.
    pub toml: &'static str,
}

/// The built-in scenarios, compiled in so `neuroquad reproduce` needs no files: the paper's
/// experiments first, then `circle_fast` (issue 9: ten laps of a fast circle, scored per lap).
pub const BUILTINS: [Builtin; 3] = [
    Builtin {
        name: "rossler",
        toml: include_str!("../../../scenarios/rossler.toml"),
    },
    Builtin {
        name: "circle_wind",
        toml: include_str!("../../../scenarios/circle_wind.toml"),
    },
    Builtin {
        name: "circle_fast",
        toml: include_str!("../../../scenarios/circle_fast.toml"),
    },
];

/// The built-ins that are the paper's experiments (Section IV), in the order `neuroquad
/// reproduce` flies them; the other built-ins are this project's additions.
pub const PAPER_SCENARIOS: [&str; 2] = ["rossler", "circle_wind"];

/// Look up a built-in scenario by name.
pub fn builtin(name: &str) -> Option<Result<Scenario, ConfigError>> {
    BUILTINS
        .iter()
        .find(|b| b.name == name)
        .map(|b| Scenario::from_toml(b.toml))
}
