//! The rotors: thrust, blade flapping (Section II-A) and the reaction torque of eq. (5).
//!
//! Rotor λ sits at `r_λ = (±L, 0, d)` / `(0, ±L, d)` (rotor 1 on `+b1`, 2 on `−b1`, 3 on `+b2`, 4
//! on `−b2`; the `X` layout turns them 45° counter-clockwise about `b3`,
//! [`neuroquad_core::params::Layout`]) and pushes along `T_λ (δu sin α, δv sin α, cos α)` in body axes, where
//! `δu, δv = sat(V_rel / V_s)` are bounded by 1 and proportional to the air-relative velocity seen
//! *at that rotor* (wind minus the hub's own velocity `v + ω × r_λ`), so the thrust tilts
//! downwind: moving forward in still air tilts it back. The horizontal components act at the hub,
//! so flapping also makes roll/pitch (through `d`) and yaw moments. With `α = 0` (flapping off)
//! the moments are exactly eq. (5) (for `X`, the core's [`neuroquad_core::mixer::mix`] of that layout): `u1 = L(T3 − T4)`, `u2 = L(T2 − T1)`, plus the reaction
//! torque `u3 = kS (T1 + T2 − T3 − T4)` (rotors 1-2 clockwise, 3-4 counter-clockwise), which is a
//! torque about each shaft and so stays `kS T` whatever the flap angle.
//!
//! The thrusts are those the rotors deliver (after the [`super::actuator`] slot). `V_s` defaults
//! to 5 m/s, the air speed at which flapping saturates (`plant.flap_saturation_m_s`).

use super::PlantConfig;
use crate::error::ConfigError;
use crate::scenario::keys;
use nalgebra::Vector3;
use neuroquad_core::params::{Layout, Params};
use neuroquad_core::state::{State, Thrusts};

/// Check the rotors' keys of `[plant]` (`flap_angle_deg`, `flap_saturation_m_s`), whether
/// flapping is on or not.
pub fn validate(c: &PlantConfig) -> Result<(), ConfigError> {
    keys::check("plant", "flap_angle_deg", c.flap_angle_deg)?;
    keys::check("plant", "flap_saturation_m_s", c.flap_saturation_m_s)?;
    Ok(())
}

/// What the four rotors exert on the body at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorLoads {
    /// Total rotor force in body axes, N.
    pub force: Vector3<f64>,
    /// Total rotor moment about the centre of mass in body axes (reaction torque included), N m.
    pub moment: Vector3<f64>,
    /// `[δu, δv]` per rotor (zero when flapping is off).
    pub flap: [[f64; 2]; 4],
}

/// The four rotors of the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Rotors {
    arm: f64,
    rotor_height: f64,
    k_s: f64,
    flapping: bool,
    flap_angle_deg: f64,
    flap_saturation_m_s: f64,
    /// `sin α`, `cos α`, computed once.
    flap_sin: f64,
    flap_cos: f64,
    /// `1 / V_s`.
    inv_flap_vs: f64,
    /// `+` (the written-out flapping moments below) or not (the general cross products).
    plus: bool,
    hubs: [Vector3<f64>; 4],
}

impl Rotors {
    /// The rotors of the vehicle `params` (geometry `L`, `d`, `kS`) with the flapping of `c`.
    pub fn new(params: &Params, c: &PlantConfig) -> Result<Self, ConfigError> {
        validate(c)?;
        let a = c.flap_angle_deg.to_radians();
        let (l, d) = (params.arm, params.rotor_height);
        Ok(Rotors {
            arm: l,
            rotor_height: d,
            k_s: params.k_s,
            flapping: c.flapping,
            flap_angle_deg: c.flap_angle_deg,
            flap_saturation_m_s: c.flap_saturation_m_s,
            flap_sin: if c.flapping { a.sin() } else { 0.0 },
            flap_cos: if c.flapping { a.cos() } else { 1.0 },
            inv_flap_vs: 1.0 / c.flap_saturation_m_s,
            plus: params.layout == Layout::Plus,
            hubs: match params.layout {
                Layout::Plus => [
                    Vector3::new(l, 0.0, d),
                    Vector3::new(-l, 0.0, d),
                    Vector3::new(0.0, l, d),
                    Vector3::new(0.0, -l, d),
                ],
                Layout::X => core::array::from_fn(|i| {
                    let [x, y] = params.layout.hub(i);
                    Vector3::new(l * x, l * y, d)
                }),
            },
        })
    }

    /// Whether blade flapping is modelled.
    pub fn flapping(&self) -> bool {
        self.flapping
    }

    /// The rotor force and moment for body state `x`, the wind in body axes and the delivered
    /// thrusts `t`.
    #[inline(always)]
    pub fn loads(&self, x: &State, wind_body: &Vector3<f64>, t: &Thrusts) -> RotorLoads {
        let mut flap = [[0.0; 2]; 4];
        let (force, mut moment) = if self.flapping && !self.plus {
            self.flapped_loads(x, wind_body, t, &mut flap)
        } else if self.flapping {
            let v = x.velocity_body();
            // The rotors sit at (±L, 0, d) and (0, ±L, d): the cross products below are
            // `w × r` and `r × f` written out without their zero terms.
            let (l, d) = (self.arm, self.rotor_height);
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
            for (i, r) in self.hubs.iter().enumerate() {
                let f = Vector3::new(0.0, 0.0, t.0[i]);
                force += f;
                moment += r.cross(&f);
            }
            (force, moment)
        };
        // Reaction torque of the rotors (eq. 5's u3): 1-2 clockwise, 3-4 counter-clockwise.
        moment.z += self.k_s * (t.0[0] + t.0[1] - t.0[2] - t.0[3]);
        RotorLoads {
            force,
            moment,
            flap,
        }
    }

    /// Flapped force and moment at any hub positions: the air velocity at each hub
    /// `wind − (v + ω × r)`, the tilted thrust, and `r × f` (the `+` layout's branch of
    /// [`Rotors::loads`] is this with the zero terms written out).
    fn flapped_loads(
        &self,
        x: &State,
        wind_body: &Vector3<f64>,
        t: &Thrusts,
        flap: &mut [[f64; 2]; 4],
    ) -> (Vector3<f64>, Vector3<f64>) {
        let v = x.velocity_body();
        let w = Vector3::new(x.p, x.q, x.r);
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        for (i, r) in self.hubs.iter().enumerate() {
            let air = wind_body - (v + w.cross(r));
            let du = (air.x * self.inv_flap_vs).clamp(-1.0, 1.0);
            let dv = (air.y * self.inv_flap_vs).clamp(-1.0, 1.0);
            flap[i] = [du, dv];
            let f = t.0[i] * Vector3::new(du * self.flap_sin, dv * self.flap_sin, self.flap_cos);
            force += f;
            moment += r.cross(&f);
        }
        (force, moment)
    }

    /// The constants of the written-out `+` flapping branch of [`Rotors::loads`], when that is
    /// the branch this plant takes (the batch's lane path, [`super::lanes`], covers it alone).
    pub(super) fn plus_flapping(&self) -> Option<super::lanes::PlusFlapping> {
        // Every field named: one added to the rotors fails to compile here until the lanes
        // take it (the `+` branch's hubs are written out from `arm` and `rotor_height`).
        let Rotors {
            arm,
            rotor_height,
            k_s,
            flapping,
            flap_angle_deg: _,
            flap_saturation_m_s: _,
            flap_sin,
            flap_cos,
            inv_flap_vs,
            plus,
            hubs: _,
        } = self;
        (*flapping && *plus).then_some(super::lanes::PlusFlapping {
            arm: *arm,
            rotor_height: *rotor_height,
            k_s: *k_s,
            flap_sin: *flap_sin,
            flap_cos: *flap_cos,
            inv_flap_vs: *inv_flap_vs,
        })
    }

    /// Report the rotors' `[plant]` parameters.
    pub fn visit_params(&self, visit: &mut dyn FnMut(&str, f64)) {
        visit("flapping", self.flapping as u8 as f64);
        visit("flap_angle_deg", self.flap_angle_deg);
        visit("flap_saturation_m_s", self.flap_saturation_m_s);
    }
}
