//! Quadratic drag with wind (eq. 2): `D = Cd |V_G| V_G` with `V_G = V_wind − V` in body axes,
//! acting at the centre of mass (no moment).
//!
//! `Cd` defaults to 0.05 N s²/m² (½ ρ C_D A with ρ = 1.2 kg/m³, C_D ≈ 1 and A ≈ 0.08 m² for the
//! Qball-X4's protective cage, `docs/src/design/plant.md`; open-frame simulators such as RotorPy
//! use 0.005-0.01). The force grows with the square of the air-relative speed, so a vehicle falling
//! with its rotors off reaches `sqrt(m g / Cd)` (a test checks it).

use super::PlantConfig;
use crate::error::ConfigError;
use crate::scenario::keys;
use nalgebra::Vector3;
use neuroquad_core::state::State;

/// Check the drag's keys of `[plant]` (`cd`), whether drag is on or not.
pub fn validate(c: &PlantConfig) -> Result<(), ConfigError> {
    keys::check("plant", "cd", c.cd)?;
    Ok(())
}

/// Quadratic drag at the centre of mass.
#[derive(Debug, Clone, PartialEq)]
pub struct Drag {
    enabled: bool,
    cd: f64,
}

impl Drag {
    /// The drag of `[plant]` (`drag`, `cd`).
    pub fn new(c: &PlantConfig) -> Result<Self, ConfigError> {
        validate(c)?;
        Ok(Drag {
            enabled: c.drag,
            cd: c.cd,
        })
    }

    /// The drag force in body axes for body state `x` and the wind in body axes, N (zero when
    /// drag is off).
    #[inline]
    pub fn force(&self, x: &State, wind_body: &Vector3<f64>) -> Vector3<f64> {
        if self.enabled {
            let vg = wind_body - x.velocity_body();
            self.cd * vg.norm() * vg
        } else {
            Vector3::zeros()
        }
    }

    /// `Some(Cd)` when drag is on, `None` when [`Drag::force`] is zero.
    pub(super) fn coefficient(&self) -> Option<f64> {
        self.enabled.then_some(self.cd)
    }

    /// Report the drag's `[plant]` parameters.
    pub fn visit_params(&self, visit: &mut dyn FnMut(&str, f64)) {
        visit("drag", self.enabled as u8 as f64);
        visit("cd", self.cd);
    }
}
