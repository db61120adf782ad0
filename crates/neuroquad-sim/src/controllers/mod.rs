//! The controllers a scenario can name, configured by its `[controller]` tables ([`config`])
//! and built from the parameters they believe (`[controller.model]`) and the run's seed.
//!
//! Controllers come in families, one table each: `[controller.neural_smc]` configures
//! `neural-smc` and its presets `neural-smc-vehicle` (the default: the paper's law with the
//! options that fly a real vehicle), `neural-smc-literal` (eq. 6 as printed) and `nominal-smc`
//! (no learning), `[controller.se3]` the SE(3) baseline, `[controller.se3_tuned]` the tuned SE(3)
//! baseline `se3-tuned` ([`se3_tuned`]), `[controller.indi]` the incremental nonlinear dynamic
//! inversion baseline `indi` ([`indi`]). Every table is validated whichever
//! controller flies, and used whenever a controller of its family flies, so `--controller NAME`
//! and `neuroquad compare` (every controller on the same scenario) read the same settings.
//!
//! Every controller is built from the parameters of `[controller.model]` (what it believes:
//! by default the true `[airframe]`), never from the truth directly, and brought to that
//! airframe and its period by `neuroquad_core::airframe` (the neural presets' moment budget,
//! tilt limit and per-step gains; every family's tilt limit) before the scenario's keys apply.
//!
//! Construction is the only place a controller touches the heap (one `Box`); stepping does not.
//! Random initial values (the RHONN's initial weights) are drawn here, from the run's seed, so
//! `neuroquad-core` needs no random-number generator.
//!
//! Adding a controller: its law in `neuroquad-core`, a name in [`NAMES`], a [`ControllerSpec`]
//! arm in [`resolve`] and [`ControllerSpec::build`], and its table in [`config`].

pub mod config;
pub mod indi;
pub mod neural_smc;
pub mod options;
pub mod precision;
pub mod se3_tuned;

pub use config::{ControllerConfig, ControllerModel, ModelTable, NeuralSmcTable, Se3Table};
pub use indi::IndiTable;
pub use precision::Precision;
pub use se3_tuned::Se3TunedTable;

use crate::error::ConfigError;
use neuroquad_core::airframe;
use neuroquad_core::indi::{Indi, IndiDesign};
use neuroquad_core::neural::{ActuatorModel, NeuralSmc, NeuralSmcConfig};
use neuroquad_core::params::Params;
use neuroquad_core::rhonn::Structure;
use neuroquad_core::se3::{Se3Controller, Se3Design};
use neuroquad_core::se3_tuned::{ActuatorBelief, Se3Tuned, Se3TunedDesign};
use neuroquad_core::Controller;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Names accepted by `--controller` and `[controller] name`, in the order comparisons list them.
/// New names go at the end: the C ABI numbers its controller kinds in this order.
pub const NAMES: &[&str] = &[
    "neural-smc",
    "neural-smc-literal",
    "nominal-smc",
    "se3",
    "se3-tuned",
    "neural-smc-vehicle",
    "indi",
];

/// The controller used when a scenario names none: the paper's law made to fly the real
/// vehicle (`neural-smc-vehicle`). The paper scenarios name `neural-smc` explicitly.
pub const DEFAULT: &str = "neural-smc-vehicle";

/// A controller that can be sent to a worker thread.
pub type BoxedController = Box<dyn Controller + Send>;

/// A controller fully resolved from its name, the scenario's tables and the run's seed: what
/// [`ControllerSpec::build`] makes, and what a front end needs to know about it (the bench
/// replays the identifier of exactly this configuration).
// Built once per run and consumed by `build`: the size difference between the variants costs
// nothing worth a box.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerSpec {
    /// A controller of the `neural_smc` family.
    NeuralSmc {
        /// The name it flies under.
        name: &'static str,
        /// Its configuration (preset applied, initial weights drawn).
        config: NeuralSmcConfig,
    },
    /// The SE(3) baseline.
    Se3 {
        /// The design its gains are derived from.
        design: Se3Design,
    },
    /// The tuned SE(3) baseline `se3-tuned`.
    Se3Tuned {
        /// Its design (`[controller.se3_tuned]` over the tuned defaults).
        design: Se3TunedDesign,
        /// What it believes about its actuators.
        belief: ActuatorBelief,
    },
    /// The incremental nonlinear dynamic inversion baseline `indi`.
    Indi {
        /// Its design (`[controller.indi]` over the tuned defaults).
        design: IndiDesign,
        /// What it believes about its actuators.
        belief: ActuatorBelief,
    },
}

impl ControllerSpec {
    /// The controller's name.
    pub fn name(&self) -> &'static str {
        match self {
            ControllerSpec::NeuralSmc { name, .. } => name,
            ControllerSpec::Se3 { .. } => "se3",
            ControllerSpec::Se3Tuned { .. } => "se3-tuned",
            ControllerSpec::Indi { .. } => "indi",
        }
    }

    /// Build the controller for a vehicle it believes has the parameters `params` (the
    /// scenario's [`ControllerModel::params`]), in `precision` (`[controller] precision`).
    pub fn build_in(&self, params: Params, precision: Precision) -> BoxedController {
        match precision {
            Precision::F64 => self.build(params),
            Precision::F32 => precision::build_f32(self, params),
        }
    }

    /// [`ControllerSpec::build_in`] in double precision (the simulator's arithmetic).
    pub fn build(&self, params: Params) -> BoxedController {
        match self {
            ControllerSpec::NeuralSmc { name, config } => {
                Box::new(NeuralSmc::new(params, *config).named(name))
            }
            ControllerSpec::Se3 { design } => Box::new(Se3Controller::from_design(params, design)),
            ControllerSpec::Se3Tuned { design, belief } => {
                Box::new(Se3Tuned::new(params, *design, *belief))
            }
            ControllerSpec::Indi { design, belief } => {
                Box::new(Indi::new(params, *design, *belief))
            }
        }
    }
}

/// Initial RHONN weights, uniform on [0, 1] (`docs/src/design/neural-smc.md`), from the run's
/// controller seed stream.
fn initial_weights(seed: u64) -> [f64; 9] {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    core::array::from_fn(|_| rng.random::<f64>())
}

/// Resolve the controller called `name` from the `[controller]` tables `cfg`, drawing its random
/// initial values from `seed` (the run's controller seed stream). The presets fix, over their
/// family's table: `neural-smc-literal` the structure (`literal`); `nominal-smc` the structure
/// (`rate-carry`), the initial weights (zero) and learning (off).
pub fn resolve(
    name: &str,
    cfg: &ControllerConfig,
    model: &ControllerModel,
    seed: u64,
) -> Result<ControllerSpec, ConfigError> {
    // Every controller of the family is told the actuators `[controller.model]` believes in;
    // only the vehicle options use them.
    let actuator = ActuatorModel {
        time_constant_s: model.actuator_time_constant_s,
        delay_steps: model.delay_steps,
    };
    // A feature on without the one it needs (the preset's value or the scenario's key) is
    // refused, naming both; so is a key the scenario wrote for a feature that is off in the
    // controller that flies (it would do nothing).
    let neural = |name: &'static str, config: NeuralSmcConfig| {
        let config = NeuralSmcConfig { actuator, ..config };
        if let Err(e) = config.check() {
            return Err(ConfigError::new(
                format!("controller.neural_smc.{}", e.key),
                options::refusal_text(&e, "controller.neural_smc."),
            ));
        }
        if let Some((key, enabled)) = cfg.neural_smc.unread(&config) {
            return Err(ConfigError::new(
                format!("controller.neural_smc.{key}"),
                format!("is read only with controller.neural_smc.{enabled} = true, and {name} has it false"),
            ));
        }
        Ok(ControllerSpec::NeuralSmc { name, config })
    };
    // Each preset brought to the airframe and period it flies (`neuroquad_core::airframe`:
    // moment budget, tilt limit, per-step gains), then the scenario's keys on top.
    let vehicle = &model.params;
    let fit = |c: NeuralSmcConfig| cfg.neural_smc.config_over(airframe::neural_smc(c, vehicle));
    let tilt = airframe::tilt_limit(vehicle);
    match name {
        // The paper's law with every option beyond it on (lag and delay compensation, reaching
        // laws, rate observer, speed terms, ...); each is a key of the table, so a scenario
        // can turn any of them off.
        "neural-smc-vehicle" => neural(
            "neural-smc-vehicle",
            NeuralSmcConfig {
                initial_weights: initial_weights(seed),
                ..fit(NeuralSmcConfig::vehicle())
            },
        ),
        "neural-smc" => neural(
            "neural-smc",
            NeuralSmcConfig {
                initial_weights: initial_weights(seed),
                ..fit(NeuralSmcConfig::default())
            },
        ),
        // Eq. (6) as printed: the rate neurons carry no x_{4..6,k} term.
        "neural-smc-literal" => neural(
            "neural-smc-literal",
            NeuralSmcConfig {
                structure: Structure::Literal,
                initial_weights: initial_weights(seed),
                ..fit(NeuralSmcConfig::default())
            },
        ),
        // The ablation: the same block control and sliding mode on the nominal model.
        "nominal-smc" => neural(
            "nominal-smc",
            NeuralSmcConfig {
                structure: Structure::RateCarry,
                initial_weights: [0.0; 9],
                learning: false,
                ..fit(NeuralSmcConfig::default())
            },
        ),
        "se3" => Ok(ControllerSpec::Se3 {
            design: cfg.se3.apply(Se3Design {
                max_tilt: Se3Design::DEFAULT.max_tilt.min(tilt),
                ..Se3Design::DEFAULT
            }),
        }),
        "se3-tuned" => {
            let mut base = Se3TunedDesign::DEFAULT;
            base.poles.max_tilt = base.poles.max_tilt.min(tilt);
            let design = cfg.se3_tuned.apply(base);
            neuroquad_core::options::check_all(&neuroquad_core::se3_tuned::OPTIONS, &design)
                .map_err(|e| {
                    ConfigError::new(
                        format!("controller.se3_tuned.{}", e.key),
                        options::refusal_text(&e, "controller.se3_tuned."),
                    )
                })?;
            if let Some((key, enabled)) = cfg.se3_tuned.unread(&design) {
                return Err(ConfigError::new(
                    format!("controller.se3_tuned.{key}"),
                    format!(
                        "is read only with controller.se3_tuned.{enabled} = true, and it is false"
                    ),
                ));
            }
            Ok(ControllerSpec::Se3Tuned {
                design,
                belief: actuator_belief(model),
            })
        }
        "indi" => Ok(ControllerSpec::Indi {
            design: cfg.indi.apply(IndiDesign {
                max_tilt: IndiDesign::DEFAULT.max_tilt.min(tilt),
                ..IndiDesign::DEFAULT
            }),
            belief: actuator_belief(model),
        }),
        other => Err(unknown(other)),
    }
}

/// Whether the controller `name` acts on the actuators `[controller.model]` believes (lag
/// inversion, the delay predictor, the delivered-thrust estimate): given no scenario, such a
/// controller believes ideal motors, which rings on a vehicle with motor lag, so a front end
/// that builds one without a scenario says so.
pub fn reads_actuator_belief(name: &str) -> bool {
    matches!(name, "se3-tuned" | "indi" | "neural-smc-vehicle")
}

/// What the controllers are told about their actuators: the rotor time constant and the delay
/// of `[controller.model]` (by default the truth's `[actuators]`).
pub fn actuator_belief(model: &ControllerModel) -> ActuatorBelief {
    ActuatorBelief {
        time_constant_s: model.actuator_time_constant_s,
        delay_steps: u32::try_from(model.delay_steps).unwrap_or(u32::MAX),
    }
}

/// The error for a name not in [`NAMES`] (field `controller.name`).
pub fn unknown(name: &str) -> ConfigError {
    ConfigError::new(
        "controller.name",
        format!("unknown controller `{name}` (known: {})", NAMES.join(", ")),
    )
}

/// Build the controller called `name` for the vehicle it believes in (`model`), with the
/// `[controller]` tables `cfg` and the controller seed `seed`.
pub fn build(
    name: &str,
    cfg: &ControllerConfig,
    model: &ControllerModel,
    seed: u64,
) -> Result<BoxedController, ConfigError> {
    Ok(resolve(name, cfg, model, seed)?.build_in(model.params, cfg.precision))
}
