//! The rigid body: eq. (4) generalised to any forces and moments. 3-2-1 Euler angles, body
//! rates, inertial position (z up) and body-frame velocity (`x1..x12`); the full Euler equations
//! `J ω' = M − ω × Jω` with diagonal `J`, Newton's law in body axes `v' = −ω × v + F/m + g_B`,
//! and the kinematics `Θ' = W(φ, θ) ω`, `p' = R v`. With the rotor loads of eq. (5) and no drag
//! or flapping this is exactly eq. (4) (a test checks it against `neuroquad_core::model`).
//!
//! The mass properties change only through mass events (a payload at the centre of mass), which
//! the simulation applies between control steps; the rigid body itself is stateless apart from
//! its twelve states. Euler angles are singular at θ = ±90°: [`RigidBody::check`] stops the run
//! there with an error instead of returning NaN.

use super::{Loads, PlantConfig, PlantError};
use crate::error::ConfigError;
use crate::scenario::keys;
use nalgebra::{Matrix3, Vector3};
use neuroquad_core::model::Trig;
use neuroquad_core::params::Params;
use neuroquad_core::state::State;

/// Closest the plant lets pitch come to ±90 deg before it stops the run, rad.
const PITCH_MARGIN: f64 = 1e-6;

/// Whether the pitch `theta` is too near ±90 deg for the Euler angles ([`RigidBody::check`]).
#[inline(always)]
pub(super) fn pitch_singular(theta: f64) -> bool {
    theta.abs() >= core::f64::consts::FRAC_PI_2 - PITCH_MARGIN
}

/// The mass properties the plant flies with right now (mass events change them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProps {
    /// Mass, kg.
    pub mass: f64,
    /// Principal inertia `[I1, I2, I3]`, kg m².
    pub inertia: [f64; 3],
}

/// Check the rigid body's keys of `[plant]` (`inertia_scale`).
pub fn validate(c: &PlantConfig) -> Result<(), ConfigError> {
    keys::check("plant", "inertia_scale", c.inertia_scale)?;
    Ok(())
}

/// The rigid body: gravity and the true mass properties at the start of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    gravity: f64,
    inertia_scale: f64,
    nominal: MassProps,
}

impl RigidBody {
    /// The body of the vehicle `params` with the true inertia scaled by `inertia_scale`.
    pub fn new(params: &Params, c: &PlantConfig) -> Result<Self, ConfigError> {
        validate(c)?;
        Ok(RigidBody {
            gravity: params.gravity,
            inertia_scale: c.inertia_scale,
            nominal: MassProps {
                mass: params.mass,
                inertia: params.inertia.map(|i| i * c.inertia_scale),
            },
        })
    }

    /// Gravity, m/s².
    pub(super) fn gravity(&self) -> f64 {
        self.gravity
    }

    /// The mass properties at the start of a run (nominal mass, scaled true inertia).
    pub fn nominal_mass_props(&self) -> MassProps {
        self.nominal
    }

    /// `x'` from the total body-frame force (without gravity) and moment in `loads`.
    #[inline]
    pub fn derivative(
        &self,
        mp: &MassProps,
        x: &State,
        trig: &Trig,
        rot: &Matrix3<f64>,
        loads: &Loads,
    ) -> State {
        let [i1, i2, i3] = mp.inertia;
        let (p, q, r) = (x.p, x.q, x.r);
        // w × (J w) for diagonal J, and J^-1 (M − w × J w).
        let w_dot = Vector3::new(
            (loads.moment.x - (q * (i3 * r) - r * (i2 * q))) / i1,
            (loads.moment.y - (r * (i1 * p) - p * (i3 * r))) / i2,
            (loads.moment.z - (p * (i2 * q) - q * (i1 * p))) / i3,
        );
        let v = x.velocity_body();
        let w = x.rates();
        let v_dot = -w.cross(&v) + loads.force / mp.mass + trig.gravity_body(self.gravity);
        // W(phi, theta) w written out (W's first column is [1, 0, 0]).
        let inv_ct = 1.0 / trig.ct;
        let sq_cr = trig.sf * q + trig.cf * r;
        let a_dot = Vector3::new(
            p + sq_cr * (trig.st * inv_ct),
            trig.cf * q - trig.sf * r,
            sq_cr * inv_ct,
        );
        let p_dot = rot * v;
        State {
            phi: a_dot.x,
            theta: a_dot.y,
            psi: a_dot.z,
            p: w_dot.x,
            q: w_dot.y,
            r: w_dot.z,
            x: p_dot.x,
            y: p_dot.y,
            z: p_dot.z,
            u: v_dot.x,
            v: v_dot.y,
            w: v_dot.z,
        }
    }

    /// Check a freshly integrated state: finite, and pitch away from ±90 deg.
    pub fn check(x: &State, t: f64) -> Result<(), PlantError> {
        if let Some(field) = x.first_non_finite() {
            return Err(PlantError::NonFinite { t, field });
        }
        if pitch_singular(x.theta) {
            return Err(PlantError::PitchSingular {
                t,
                theta_deg: x.theta.to_degrees(),
            });
        }
        Ok(())
    }

    /// Report the rigid body's `[plant]` parameters.
    pub fn visit_params(&self, visit: &mut dyn FnMut(&str, f64)) {
        visit("inertia_scale", self.inertia_scale);
    }
}
