//! The truth plant: what the vehicle really does, as opposed to what the controller's model
//! (eq. 4, in `neuroquad-core`) believes.
//!
//! A rigid body in the paper's coordinates (3-2-1 Euler angles, body rates, inertial position
//! with z up, body-frame velocity) with
//!
//! - **per-rotor thrust with blade flapping** (Section II-A): rotor λ's thrust vector is
//!   `T_λ (δu sin α, δv sin α, cos α)` in body axes. `δu, δv = sat(V_rel / V_s)` are bounded by 1
//!   and proportional to the air-relative velocity seen *at that rotor* (wind minus the rotor's
//!   own velocity `v + ω × r_λ`), so the thrust tilts downwind: moving forward in still air tilts
//!   it back. The horizontal components act at the rotor hub `(±L, 0, d)` / `(0, ±L, d)`, so
//!   flapping also makes roll/pitch (through `d`) and yaw moments. With `α = 0` the moments reduce
//!   exactly to eq. (5).
//! - **quadratic drag with wind** (eq. 2): `D = Cd |V_G| V_G`, `V_G = V_wind − V` in body axes,
//!   acting at the centre of mass (no moment).
//! - **gravity**, rotor thrusts clamped to `[0, Tmax]`, instantaneous **mass events** (payload at
//!   the centre of mass, inertia optionally scaled), and the full Euler equations `J ω' = M − ω × Jω`.
//!
//! Integration is fixed-step RK4 with the thrusts and wind held over each sub-step (zero-order
//! hold, as a real ESC holds its command over the control period). The plant is stateless: the
//! runner owns the state, the clock and the mass properties; [`Plant::derivative`] is a pure
//! function, which is what makes the RK4 convergence test and the eq. (4) cross-check possible.
//!
//! `Cd` defaults to 0.05 N s²/m² (½ ρ C_D A with ρ = 1.2 kg/m³, C_D ≈ 1 and A ≈ 0.08 m² for the
//! Qball-X4's protective cage, DESIGN.md section 4; open-frame simulators such as RotorPy use
//! 0.005-0.01). `V_s` defaults to 5 m/s: the air speed at which flapping saturates.

use crate::error::{non_negative, positive, ConfigError};
use nalgebra::{Matrix3, Vector3};
use neuroquad_core::model::Trig;
use neuroquad_core::params::Params;
use neuroquad_core::state::{State, Thrusts};
use serde::Deserialize;
use thiserror::Error;

/// The `[plant]` section of a scenario: which effects the truth plant includes.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// RK4 sub-steps per control period (>= 1).
    #[serde(default = "default_substeps")]
    pub substeps: usize,
    /// Quadratic drag at the centre of mass.
    #[serde(default = "default_true")]
    pub drag: bool,
    /// Drag coefficient `Cd` of eq. (2), N s²/m².
    #[serde(default = "default_cd")]
    pub cd: f64,
    /// Blade flapping (Section II-A).
    #[serde(default)]
    pub flapping: bool,
    /// Flap angle `α`, degrees (the paper's circle experiment uses 5).
    #[serde(default = "default_flap_angle")]
    pub flap_angle_deg: f64,
    /// Air-relative speed at which the flapping disturbance `δ` saturates at 1, m/s.
    #[serde(default = "default_flap_vs")]
    pub flap_saturation_m_s: f64,
    /// The true inertia is the nominal one times this (the controller is not told).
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
            drag: true,
            cd: default_cd(),
            flapping: false,
            flap_angle_deg: default_flap_angle(),
            flap_saturation_m_s: default_flap_vs(),
            inertia_scale: 1.0,
        }
    }
}

impl PlantConfig {
    /// Check every field; errors name the field relative to `[plant]`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.substeps == 0 || self.substeps > MAX_SUBSTEPS {
            return Err(ConfigError::new(
                "substeps",
                format!(
                    "must be between 1 and {MAX_SUBSTEPS} (got {})",
                    self.substeps
                ),
            ));
        }
        non_negative("cd", self.cd)?;
        non_negative("flap_angle_deg", self.flap_angle_deg)?;
        if self.flap_angle_deg >= 90.0 {
            return Err(ConfigError::new(
                "flap_angle_deg",
                "must be below 90 degrees",
            ));
        }
        positive("flap_saturation_m_s", self.flap_saturation_m_s)?;
        positive("inertia_scale", self.inertia_scale)?;
        Ok(())
    }
}

/// Most RK4 sub-steps per control period accepted (a 20 us step at Ts = 0.02 s; five already
/// agree with forty to 1e-11).
pub const MAX_SUBSTEPS: usize = 1000;

/// The mass properties the plant flies with right now (mass events change them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProps {
    /// Mass, kg.
    pub mass: f64,
    /// Principal inertia `[I1, I2, I3]`, kg m².
    pub inertia: [f64; 3],
}

/// Forces and moments on the body at one instant, with the intermediate quantities worth
/// logging (flapping deltas, body-frame wind).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Loads {
    /// Total force in body axes (thrust + drag, without gravity), N.
    pub force: Vector3<f64>,
    /// Total moment about the centre of mass in body axes, N m.
    pub moment: Vector3<f64>,
    /// Drag force in body axes, N.
    pub drag: Vector3<f64>,
    /// `[δu, δv]` per rotor (zero when flapping is off).
    pub flap: [[f64; 2]; 4],
    /// Wind velocity in body axes, m/s.
    pub wind_body: Vector3<f64>,
}

/// Why the plant stopped a run.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum PlantError {
    /// Pitch reached ±90 deg, where the Euler-angle kinematics are singular.
    #[error("pitch reached {theta_deg:.2} deg at t = {t:.3} s: the Euler kinematics are singular at +-90 deg")]
    PitchSingular {
        /// Time, s.
        t: f64,
        /// Pitch, degrees.
        theta_deg: f64,
    },
    /// A state component became NaN or infinite.
    #[error("state component `{field}` became non-finite at t = {t:.3} s")]
    NonFinite {
        /// Time, s.
        t: f64,
        /// Name of the component.
        field: &'static str,
    },
}

/// Closest the plant lets pitch come to ±90 deg before it stops the run, rad.
const PITCH_MARGIN: f64 = 1e-6;

/// The truth plant: nominal geometry plus the effects switched on in [`PlantConfig`].
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    params: Params,
    config: PlantConfig,
    /// `sin α`, `cos α`, computed once.
    flap_sin: f64,
    flap_cos: f64,
    /// `1 / V_s`.
    inv_flap_vs: f64,
    rotors: [Vector3<f64>; 4],
}

impl Plant {
    /// A plant with the vehicle geometry of `params` and the effects of `config`.
    pub fn new(params: Params, config: PlantConfig) -> Self {
        let a = config.flap_angle_deg.to_radians();
        let (l, d) = (params.arm, params.rotor_height);
        Plant {
            params,
            flap_sin: if config.flapping { a.sin() } else { 0.0 },
            flap_cos: if config.flapping { a.cos() } else { 1.0 },
            inv_flap_vs: 1.0 / config.flap_saturation_m_s,
            config,
            rotors: [
                Vector3::new(l, 0.0, d),
                Vector3::new(-l, 0.0, d),
                Vector3::new(0.0, l, d),
                Vector3::new(0.0, -l, d),
            ],
        }
    }

    /// The vehicle parameters the plant was built with.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The effects configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }

    /// The nominal mass properties, with the configured true inertia scale.
    pub fn nominal_mass_props(&self) -> MassProps {
        MassProps {
            mass: self.params.mass,
            inertia: self.params.inertia.map(|i| i * self.config.inertia_scale),
        }
    }

    /// Rotor thrusts clamped to what the rotors can give, `[0, Tmax]`.
    pub fn limit_thrusts(&self, t: &Thrusts) -> Thrusts {
        Thrusts(t.0.map(|v| {
            if v.is_nan() {
                0.0
            } else {
                v.clamp(0.0, self.params.thrust_max)
            }
        }))
    }

    /// Forces and moments on the body for state `x`, rotor thrusts `t` (already limited) and
    /// the inertial wind.
    pub fn loads(&self, x: &State, t: &Thrusts, wind_inertial: &Vector3<f64>) -> Loads {
        self.loads_with(x, &Trig::of(x).rotation(), t, wind_inertial)
    }

    /// [`Plant::loads`] with the rotation `I R B` of `x` already computed.
    #[inline]
    fn loads_with(
        &self,
        x: &State,
        rot: &Matrix3<f64>,
        t: &Thrusts,
        wind_inertial: &Vector3<f64>,
    ) -> Loads {
        let wind_body = rot.tr_mul(wind_inertial);
        let v = x.velocity_body();
        let mut flap = [[0.0; 2]; 4];
        let (force, mut moment) = if self.config.flapping {
            // The rotors sit at (±L, 0, d) and (0, ±L, d): the cross products below are
            // `w × r` and `r × f` written out without their zero terms.
            let (l, d) = (self.params.arm, self.params.rotor_height);
            let (wx, wy, wz) = (x.p, x.q, x.r);
            let inv_vs = self.inv_flap_vs;
            let (fs, fc) = (self.flap_sin, self.flap_cos);
            // Air velocity at each hub, body x and y: wind − (v + w × r).
            let ax = wind_body.x - v.x;
            let ay = wind_body.y - v.y;
            let hub = [
                (ax - wy * d, ay - (wz * l - wx * d)),
                (ax - wy * d, ay - (-wz * l - wx * d)),
                (ax - (wy * d - wz * l), ay + wx * d),
                (ax - (wy * d + wz * l), ay + wx * d),
            ];
            let mut f = [[0.0; 3]; 4];
            for i in 0..4 {
                let du = (hub[i].0 * inv_vs).clamp(-1.0, 1.0);
                let dv = (hub[i].1 * inv_vs).clamp(-1.0, 1.0);
                flap[i] = [du, dv];
                let t = t.0[i];
                f[i] = [t * (du * fs), t * (dv * fs), t * fc];
            }
            let force = Vector3::new(
                f[0][0] + f[1][0] + f[2][0] + f[3][0],
                f[0][1] + f[1][1] + f[2][1] + f[3][1],
                f[0][2] + f[1][2] + f[2][2] + f[3][2],
            );
            // r × f for r = (L,0,d), (−L,0,d), (0,L,d), (0,−L,d).
            let moment = Vector3::new(
                -d * (f[0][1] + f[1][1] + f[2][1] + f[3][1]) + l * (f[2][2] - f[3][2]),
                d * (f[0][0] + f[1][0] + f[2][0] + f[3][0]) - l * (f[0][2] - f[1][2]),
                l * (f[0][1] - f[1][1]) - l * (f[2][0] - f[3][0]),
            );
            (force, moment)
        } else {
            let mut force = Vector3::zeros();
            let mut moment = Vector3::zeros();
            for (i, r) in self.rotors.iter().enumerate() {
                let f = Vector3::new(0.0, 0.0, t.0[i]);
                force += f;
                moment += r.cross(&f);
            }
            (force, moment)
        };
        // Reaction torque of the rotors (eq. 5's u3): 1-2 clockwise, 3-4 counter-clockwise.
        moment.z += self.params.k_s * (t.0[0] + t.0[1] - t.0[2] - t.0[3]);
        let drag = if self.config.drag {
            let vg = wind_body - v;
            self.config.cd * vg.norm() * vg
        } else {
            Vector3::zeros()
        };
        let force = force + drag;
        Loads {
            force,
            moment,
            drag,
            flap,
            wind_body,
        }
    }

    /// Time derivative of the state (a pure function: no clock, no memory).
    pub fn derivative(
        &self,
        mp: &MassProps,
        x: &State,
        t: &Thrusts,
        wind_inertial: &Vector3<f64>,
    ) -> State {
        self.derivative_with(mp, x, &Trig::of(x), t, wind_inertial)
    }

    /// [`Plant::derivative`] with the sines and cosines of `x`'s attitude already computed (one
    /// set per evaluation, shared by the rotation, the Euler-rate matrix and gravity).
    #[inline]
    pub fn derivative_with(
        &self,
        mp: &MassProps,
        x: &State,
        trig: &Trig,
        t: &Thrusts,
        wind_inertial: &Vector3<f64>,
    ) -> State {
        let rot = trig.rotation();
        let loads = self.loads_with(x, &rot, t, wind_inertial);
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
        let v_dot = -w.cross(&v) + loads.force / mp.mass + trig.gravity_body(self.params.gravity);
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

    /// One classical RK4 step of length `h` with thrusts and wind held constant.
    pub fn rk4(
        &self,
        mp: &MassProps,
        x: &State,
        t: &Thrusts,
        wind_inertial: &Vector3<f64>,
        h: f64,
    ) -> State {
        self.rk4_from(mp, x, &Trig::of(x), t, wind_inertial, h)
    }

    /// [`Plant::rk4`] with the sines and cosines of `x`'s attitude already computed (the runner
    /// has them from the previous sub-step, where it rotates the velocity for the wind).
    #[inline]
    pub fn rk4_from(
        &self,
        mp: &MassProps,
        x: &State,
        trig: &Trig,
        t: &Thrusts,
        wind_inertial: &Vector3<f64>,
        h: f64,
    ) -> State {
        let k1 = self.derivative_with(mp, x, trig, t, wind_inertial);
        let x2 = x.add_scaled(0.5 * h, &k1);
        let k2 = self.derivative(mp, &x2, t, wind_inertial);
        let x3 = x.add_scaled(0.5 * h, &k2);
        let k3 = self.derivative(mp, &x3, t, wind_inertial);
        let x4 = x.add_scaled(h, &k3);
        let k4 = self.derivative(mp, &x4, t, wind_inertial);
        x.rk4_combine(h / 6.0, &k1, &k2, &k3, &k4)
    }

    /// Check a freshly integrated state: finite, and pitch away from ±90 deg.
    pub fn check(&self, x: &State, t: f64) -> Result<(), PlantError> {
        if let Some(field) = x.first_non_finite() {
            return Err(PlantError::NonFinite { t, field });
        }
        if x.theta.abs() >= core::f64::consts::FRAC_PI_2 - PITCH_MARGIN {
            return Err(PlantError::PitchSingular {
                t,
                theta_deg: x.theta.to_degrees(),
            });
        }
        Ok(())
    }

    /// Integrate over `duration` in `n` equal RK4 sub-steps with fixed thrusts and wind
    /// (used by tests and by callers that do not need the wind advanced between sub-steps).
    pub fn integrate(
        &self,
        mp: &MassProps,
        x: &State,
        t: &Thrusts,
        wind_inertial: &Vector3<f64>,
        duration: f64,
        n: usize,
    ) -> State {
        let h = duration / n as f64;
        let mut s = *x;
        for _ in 0..n {
            s = self.rk4(mp, &s, t, wind_inertial, h);
        }
        s
    }
}
