//! The `[plant]` section of a scenario: which truth-plant effects fly and with which
//! parameters. One group of keys per effect; each effect module validates its own keys
//! ([`PlantConfig::validate`] asks every one of them), so an error names the key the user wrote.

use super::{drag, rigid_body, rotors};
use crate::error::ConfigError;
use crate::scenario::keys;
use serde::Deserialize;

/// The `[plant]` section. Every key is optional.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// Integrator: RK4 sub-steps per control period (1..=[`MAX_SUBSTEPS`]).
    #[serde(default = "default_substeps")]
    pub substeps: usize,
    /// Integrator: RK4 steps per control period when fewer than `substeps` (absent: one per
    /// sub-step). It must divide `substeps`; the sensors still sample at every sub-step end,
    /// reading the state of RK4's dense output there (see [`super::dense`]).
    #[serde(default)]
    pub rk4_substeps: Option<usize>,
    /// Drag ([`super::drag`]): quadratic drag at the centre of mass.
    #[serde(default = "default_true")]
    pub drag: bool,
    /// Drag: coefficient `Cd` of eq. (2), N s²/m².
    #[serde(default = "default_cd")]
    pub cd: f64,
    /// Rotors ([`super::rotors`]): blade flapping (Section II-A).
    #[serde(default)]
    pub flapping: bool,
    /// Rotors: flap angle `α`, degrees (the paper's circle experiment uses 5).
    #[serde(default = "default_flap_angle")]
    pub flap_angle_deg: f64,
    /// Rotors: air-relative speed at which the flapping disturbance `δ` saturates at 1, m/s.
    #[serde(default = "default_flap_vs")]
    pub flap_saturation_m_s: f64,
    /// Rigid body ([`super::rigid_body`]): the true inertia is the nominal one times this (the
    /// controller is not told).
    #[serde(default = "default_one")]
    pub inertia_scale: f64,
}

/// Five RK4 sub-steps (4 ms) per 20 ms control period. Measured against 40 sub-steps on both
/// paper scenarios, the logged states agree to 1.3e-11 (circle_wind, with flapping, drag and
/// turbulence) and 3e-12 (rossler); 10 sub-steps buy nothing visible at twice the cost.
fn default_substeps() -> usize {
    5
}
fn default_true() -> bool {
    true
}
/// ½ ρ C_D A with ρ = 1.2 kg/m³, C_D ≈ 1 and A ≈ 0.08 m² for the Qball-X4's cage
/// (`docs/src/design/plant.md`).
fn default_cd() -> f64 {
    0.05
}
fn default_flap_angle() -> f64 {
    5.0
}
fn default_flap_vs() -> f64 {
    5.0
}
fn default_one() -> f64 {
    1.0
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            substeps: default_substeps(),
            rk4_substeps: None,
            drag: default_true(),
            cd: default_cd(),
            flapping: false,
            flap_angle_deg: default_flap_angle(),
            flap_saturation_m_s: default_flap_vs(),
            inertia_scale: default_one(),
        }
    }
}

/// Most RK4 sub-steps per control period accepted (a 20 us step at Ts = 0.02 s; five already
/// agree with forty to 1e-11).
pub const MAX_SUBSTEPS: usize = 1000;

impl PlantConfig {
    /// RK4 steps per control period: `rk4_substeps`, or one per sub-step.
    pub fn rk4_steps(&self) -> usize {
        self.rk4_substeps.unwrap_or(self.substeps)
    }

    /// Check every key against its range (`scenario::KEYS`); errors name the key relative to
    /// `[plant]`. Keys of an effect that is switched off are checked too (a bad value is never
    /// silently carried along).
    pub fn validate(&self) -> Result<(), ConfigError> {
        keys::check_whole("plant", "substeps", self.substeps)?;
        if let Some(n) = self.rk4_substeps {
            // Its range is another key's divisors, so it is checked here, not by its row.
            // `u64::is_multiple_of` is newer than the workspace's rust-version.
            #[allow(clippy::manual_is_multiple_of)]
            if n == 0 || n > self.substeps || self.substeps % n != 0 {
                return Err(ConfigError::new(
                    "rk4_substeps",
                    format!(
                        "must divide plant.substeps = {} (the sensors' sub-step grid), at least 1 (got {n})",
                        self.substeps
                    ),
                ));
            }
        }
        drag::validate(self)?;
        rotors::validate(self)?;
        rigid_body::validate(self)?;
        Ok(())
    }
}
