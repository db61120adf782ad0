//! `[controller.neural_smc]`: the paper's controller and its presets (`neural-smc`,
//! `neural-smc-vehicle`, `neural-smc-literal`, `nominal-smc`). Its keys are the rows of
//! `neuroquad_core::neural::OPTIONS` (unit, range, default and what each does are in the book's
//! reference page of the controller options, generated from them): the core law's keys at the
//! top, each feature beyond the paper a sub-table with its own `enabled`, off in `neural-smc`
//! and on in `neural-smc-vehicle` unless said (`docs/src/design/neural-smc-vehicle.md` has
//! what each buys and costs):
//!
//! ```toml
//! [controller.neural_smc]
//! k1 = 0.8                       # one number, or [roll, pitch, yaw]
//! [controller.neural_smc.velocity_training]
//! q = 2e-4                       # the velocity neurons' weight filter
//! [controller.neural_smc.lag_compensation]
//! enabled = true                 # invert the believed rotor lag ...
//! share = 0.5                    # ... by this share of the end-of-period inverse
//! [controller.neural_smc.reaching]
//! enabled = true
//! rot = 0.6                      # S1 contracts by this per step
//! [controller.neural_smc.imu_disturbance]
//! enabled = true                 # needs train_on_delivered.enabled = true
//! ```
//!
//! A feature that needs another (`imu_disturbance`, `incremental_moments` need
//! `train_on_delivered`; `actuator_id` one of `delay_compensation`, `lag_compensation`,
//! `train_on_delivered`) is refused without it, naming both; a feature's other keys are refused
//! while it is off in the controller that flies and the scenario does not say so (they would do
//! nothing; `enabled = false` beside them turns a written feature off, as an ablation does). The lap learner
//! (`[controller.neural_smc.lap_learner]`, `neuroquad_core::repetitive`) is off in every
//! preset: only the scenario knows its lap (`circle_fast` sets its `period_s`).
//!
//! A key the scenario writes wins over the preset, so each option can be turned off alone
//! (`--set controller.neural_smc.lag_compensation.enabled=false`): the ablations.

use super::options::{Declared, OptionTable};
use crate::error::ConfigError;
use neuroquad_core::neural::{NeuralSmcConfig, OPTIONS};
use neuroquad_core::options::OptionDef;

impl Declared for NeuralSmcConfig {
    const ROWS: &'static [OptionDef<Self>] = &OPTIONS;
    const RENAMED: &'static [(&'static str, &'static str)] = &[
        ("ekf", "write rate_training (the rate neurons' weight filter)"),
        (
            "ekf_velocity",
            "write velocity_training (the velocity neurons' weight filter)",
        ),
        ("ekf_speed", "write speed_terms.p0 and speed_terms.q"),
        (
            "tilt_accel_share",
            "write tilt_shaping.share (tilt_shaping.enabled = false turns the shaping off)",
        ),
        ("shape_moving_target", "write tilt_shaping.moving_target"),
        ("lag_inversion_share", "write lag_compensation.share"),
        ("reaching_rot", "write reaching.rot (with reaching.enabled)"),
        ("reaching_climb", "write reaching.climb (with reaching.enabled)"),
        (
            "rate_observer_gain",
            "write rate_observer.gain (with rate_observer.enabled)",
        ),
        ("actuator_id_tau_ratio", "write actuator_id.tau_ratio"),
        ("actuator_id_window_s", "write actuator_id.window_s"),
        ("imu_disturbance_blend_s", "write imu_disturbance.blend_s"),
        ("incremental_filter_hz", "write incremental_moments.filter_hz"),
        (
            "repeat",
            "write lap_learner (with lap_learner.enabled = true)",
        ),
        (
            "v1_rate_max",
            "the rate bound of v1 and v2 is removed (it destabilises the one-step sliding mode; the reaching laws bound the controls)",
        ),
        (
            "v2_rate_max",
            "the rate bound of v1 and v2 is removed (it destabilises the one-step sliding mode; the reaching laws bound the controls)",
        ),
    ];
}

/// `[controller.neural_smc]`.
pub type NeuralSmcTable = OptionTable<NeuralSmcConfig>;

impl OptionTable<NeuralSmcConfig> {
    /// The configuration: `neuroquad-core`'s defaults with this table's keys on top (initial
    /// weights are the default's; the simulator draws them from the run's seed).
    pub fn config(&self) -> NeuralSmcConfig {
        self.config_over(NeuralSmcConfig::default())
    }

    /// The configuration `d` (a preset's, e.g. [`NeuralSmcConfig::vehicle`]) with this
    /// table's keys on top: a key the scenario sets wins over the preset's value, so each
    /// option of a preset can be turned off in turn (the ablations).
    pub fn config_over(&self, d: NeuralSmcConfig) -> NeuralSmcConfig {
        self.apply(d)
    }

    /// Check every key that is set, and each weight filter's `p_min <= p0 <= p_max` over the
    /// defaults; errors name the key relative to the table.
    pub fn validate_table(&self) -> Result<(), ConfigError> {
        self.validate()?;
        let c = self.config();
        for (group, e) in [
            ("rate_training", c.ekf),
            ("velocity_training", c.ekf_velocity),
        ] {
            if e.p_max < e.p_min {
                return Err(ConfigError::new(
                    format!("{group}.p_max"),
                    format!("must not be below p_min = {}", e.p_min),
                ));
            }
            if !(e.p_min..=e.p_max).contains(&e.p0) {
                return Err(ConfigError::new(
                    format!("{group}.p0"),
                    format!(
                        "must lie in [p_min, p_max] = [{}, {}] (got {})",
                        e.p_min, e.p_max, e.p0
                    ),
                ));
            }
        }
        Ok(())
    }
}
