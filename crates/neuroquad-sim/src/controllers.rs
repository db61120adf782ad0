//! The controllers a scenario can name, built from the nominal parameters and the run's seed.
//!
//! Construction is the only place a controller touches the heap (one `Box`); stepping does not.
//! Random initial values (the RHONN's initial weights) are drawn here, from the run's seed, so
//! `neuroquad-core` needs no random-number generator.

use crate::error::ConfigError;
use neuroquad_core::params::Params;
use neuroquad_core::se3::Se3Controller;
use neuroquad_core::Controller;

/// Names accepted by `--controller` and `[controller] name`, in the order comparisons list them.
pub const NAMES: &[&str] = &["se3"];

/// The controller used when a scenario names none.
pub const DEFAULT: &str = "se3";

/// A controller that can be sent to a worker thread.
pub type BoxedController = Box<dyn Controller + Send>;

/// Build the controller called `name` for a vehicle with nominal parameters `params`.
pub fn build(name: &str, params: Params, _seed: u64) -> Result<BoxedController, ConfigError> {
    match name {
        "se3" => Ok(Box::new(Se3Controller::from_params(params))),
        other => Err(ConfigError::new(
            "controller.name",
            format!("unknown controller `{other}` (known: {})", NAMES.join(", ")),
        )),
    }
}
