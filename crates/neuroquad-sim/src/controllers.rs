//! The controllers a scenario can name, built from the nominal parameters and the run's seed.
//!
//! Construction is the only place a controller touches the heap (one `Box`); stepping does not.
//! Random initial values (the RHONN's initial weights) are drawn here, from the run's seed, so
//! `neuroquad-core` needs no random-number generator.

use crate::error::ConfigError;
use neuroquad_core::neural::{NeuralSmc, NeuralSmcConfig, NominalSmc};
use neuroquad_core::params::Params;
use neuroquad_core::rhonn::Structure;
use neuroquad_core::se3::Se3Controller;
use neuroquad_core::Controller;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Names accepted by `--controller` and `[controller] name`, in the order comparisons list them.
pub const NAMES: &[&str] = &["neural-smc", "neural-smc-literal", "nominal-smc", "se3"];

/// The controller used when a scenario names none.
pub const DEFAULT: &str = "neural-smc";

/// A controller that can be sent to a worker thread.
pub type BoxedController = Box<dyn Controller + Send>;

/// Initial RHONN weights, uniform on [0, 1] (DESIGN.md section 5), from the run's controller
/// seed stream.
fn initial_weights(seed: u64) -> [f64; 9] {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    core::array::from_fn(|_| rng.random::<f64>())
}

/// Build the controller called `name` for a vehicle with nominal parameters `params`.
pub fn build(name: &str, params: Params, seed: u64) -> Result<BoxedController, ConfigError> {
    match name {
        "se3" => Ok(Box::new(Se3Controller::from_params(params))),
        "neural-smc" => Ok(Box::new(NeuralSmc::with_weights(
            params,
            initial_weights(seed),
        ))),
        // Eq. (6) as printed: the rate neurons carry no x_{4..6,k} term.
        "neural-smc-literal" => Ok(Box::new(
            NeuralSmc::new(
                params,
                NeuralSmcConfig {
                    structure: Structure::Literal,
                    initial_weights: initial_weights(seed),
                    ..NeuralSmcConfig::default()
                },
            )
            .named("neural-smc-literal"),
        )),
        "nominal-smc" => Ok(Box::new(NominalSmc::from_params(params))),
        other => Err(ConfigError::new(
            "controller.name",
            format!("unknown controller `{other}` (known: {})", NAMES.join(", ")),
        )),
    }
}
