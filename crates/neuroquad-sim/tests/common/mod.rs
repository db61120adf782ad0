//! What the simulator's tests share: user effects built outside the crate.

use nalgebra::Vector3;
use neuroquad_sim::plant::{Effect, EffectInput, Loads};

/// A force along the body axis `axis` (a unit vector) that rises to `f` as `1 − e^{−t/τ}`:
/// its value is a state of its own, `F' = (f − F) / τ` from 0, integrated by the plant (and
/// interpolated by the dense output like the rigid body).
#[derive(Debug)]
pub struct RisingForce {
    pub axis: Vector3<f64>,
    pub f: f64,
    pub tau: f64,
}

impl Effect for RisingForce {
    fn name(&self) -> &str {
        "rising_force"
    }
    fn state_names(&self) -> &'static [&'static str] {
        &["rising_force_n"]
    }
    fn apply(&self, _: &EffectInput<'_>, state: &[f64], loads: &mut Loads, d: &mut [f64]) {
        loads.force += self.axis * state[0];
        d[0] = (self.f - state[0]) / self.tau;
    }
}
