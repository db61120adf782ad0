//! The state of eq. (4), the four rotor thrusts and the input vector `u` of eq. (5).
//!
//! `x = [phi, theta, psi, p, q, r, x, y, z, u, v, w]` (the paper's `x1..x12`): Euler angles of the
//! 3-2-1 sequence, body rates, inertial position (z up) and body-frame velocity.

use crate::real::Real;

use nalgebra::Vector3;

/// The twelve-dimensional state of eq. (4). Also used for its time derivative.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct State {
    /// Roll `x1`, rad.
    pub phi: Real,
    /// Pitch `x2`, rad. Singular at +-pi/2.
    pub theta: Real,
    /// Yaw `x3`, rad, unwrapped (it may wind past +-pi).
    pub psi: Real,
    /// Body roll rate `x4`, rad/s.
    pub p: Real,
    /// Body pitch rate `x5`, rad/s.
    pub q: Real,
    /// Body yaw rate `x6`, rad/s.
    pub r: Real,
    /// Inertial position `x7`, m.
    pub x: Real,
    /// Inertial position `x8`, m.
    pub y: Real,
    /// Inertial altitude `x9`, m (z up).
    pub z: Real,
    /// Body-frame velocity along `b1` (`x10`), m/s.
    pub u: Real,
    /// Body-frame velocity along `b2` (`x11`), m/s.
    pub v: Real,
    /// Body-frame velocity along `b3` (`x12`), m/s.
    pub w: Real,
}

/// Names of the twelve state components in the paper's order (used for columns and errors).
pub const STATE_NAMES: [&str; 12] = [
    "phi", "theta", "psi", "p", "q", "r", "x", "y", "z", "u", "v", "w",
];

impl State {
    /// The state at rest at a position, level, with yaw `psi`.
    pub fn at_rest(position: Vector3<Real>, psi: Real) -> Self {
        State {
            psi,
            x: position.x,
            y: position.y,
            z: position.z,
            ..State::default()
        }
    }

    /// `[x1, ..., x12]`.
    pub fn to_array(&self) -> [Real; 12] {
        [
            self.phi, self.theta, self.psi, self.p, self.q, self.r, self.x, self.y, self.z, self.u,
            self.v, self.w,
        ]
    }

    /// Inverse of [`State::to_array`].
    pub fn from_array(a: [Real; 12]) -> Self {
        State {
            phi: a[0],
            theta: a[1],
            psi: a[2],
            p: a[3],
            q: a[4],
            r: a[5],
            x: a[6],
            y: a[7],
            z: a[8],
            u: a[9],
            v: a[10],
            w: a[11],
        }
    }

    /// Euler angles `[phi, theta, psi]` (`x1..x3`).
    pub fn attitude(&self) -> Vector3<Real> {
        Vector3::new(self.phi, self.theta, self.psi)
    }

    /// Body rates `[p, q, r]` (`x4..x6`).
    pub fn rates(&self) -> Vector3<Real> {
        Vector3::new(self.p, self.q, self.r)
    }

    /// Inertial position `[x, y, z]` (`x7..x9`).
    pub fn position(&self) -> Vector3<Real> {
        Vector3::new(self.x, self.y, self.z)
    }

    /// Body-frame velocity `[u, v, w]` (`x10..x12`).
    pub fn velocity_body(&self) -> Vector3<Real> {
        Vector3::new(self.u, self.v, self.w)
    }

    /// Replace the attitude block.
    pub fn set_attitude(&mut self, a: Vector3<Real>) {
        self.phi = a.x;
        self.theta = a.y;
        self.psi = a.z;
    }

    /// Replace the body-rate block.
    pub fn set_rates(&mut self, w: Vector3<Real>) {
        self.p = w.x;
        self.q = w.y;
        self.r = w.z;
    }

    /// Replace the position block.
    pub fn set_position(&mut self, p: Vector3<Real>) {
        self.x = p.x;
        self.y = p.y;
        self.z = p.z;
    }

    /// Replace the body-velocity block.
    pub fn set_velocity_body(&mut self, v: Vector3<Real>) {
        self.u = v.x;
        self.v = v.y;
        self.w = v.z;
    }

    /// `self + h * d`, component-wise (the building block of Runge-Kutta stages).
    #[inline]
    pub fn add_scaled(&self, h: Real, d: &State) -> State {
        self.zip_with(d, |a, b| a + h * b)
    }

    /// The RK4 combination `self + h6 (k1 + 2 k2 + 2 k3 + k4)` component-wise, with `h6 = h / 6`.
    #[inline]
    pub fn rk4_combine(&self, h6: Real, k1: &State, k2: &State, k3: &State, k4: &State) -> State {
        let f = |a: Real, b1: Real, b2: Real, b3: Real, b4: Real| {
            a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        };
        State {
            phi: f(self.phi, k1.phi, k2.phi, k3.phi, k4.phi),
            theta: f(self.theta, k1.theta, k2.theta, k3.theta, k4.theta),
            psi: f(self.psi, k1.psi, k2.psi, k3.psi, k4.psi),
            p: f(self.p, k1.p, k2.p, k3.p, k4.p),
            q: f(self.q, k1.q, k2.q, k3.q, k4.q),
            r: f(self.r, k1.r, k2.r, k3.r, k4.r),
            x: f(self.x, k1.x, k2.x, k3.x, k4.x),
            y: f(self.y, k1.y, k2.y, k3.y, k4.y),
            z: f(self.z, k1.z, k2.z, k3.z, k4.z),
            u: f(self.u, k1.u, k2.u, k3.u, k4.u),
            v: f(self.v, k1.v, k2.v, k3.v, k4.v),
            w: f(self.w, k1.w, k2.w, k3.w, k4.w),
        }
    }

    /// `f(self_i, other_i)` for each component.
    #[inline]
    fn zip_with(&self, o: &State, f: impl Fn(Real, Real) -> Real) -> State {
        State {
            phi: f(self.phi, o.phi),
            theta: f(self.theta, o.theta),
            psi: f(self.psi, o.psi),
            p: f(self.p, o.p),
            q: f(self.q, o.q),
            r: f(self.r, o.r),
            x: f(self.x, o.x),
            y: f(self.y, o.y),
            z: f(self.z, o.z),
            u: f(self.u, o.u),
            v: f(self.v, o.v),
            w: f(self.w, o.w),
        }
    }

    /// The first non-finite component, by name, if any.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        let a = self.to_array();
        if crate::math::all_finite(&a) {
            return None;
        }
        a.iter()
            .zip(STATE_NAMES)
            .find(|(v, _)| !v.is_finite())
            .map(|(_, n)| n)
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.first_non_finite().is_none()
    }
}

/// Thrust of each rotor in N, `[T1, T2, T3, T4]`. Rotor 1 sits on `+b1`, 2 on `-b1`, 3 on `+b2`,
/// 4 on `-b2`; 1-2 spin clockwise, 3-4 counter-clockwise.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Thrusts(pub [Real; 4]);

impl Thrusts {
    /// All four rotors at the same thrust.
    pub fn uniform(t: Real) -> Self {
        Thrusts([t; 4])
    }

    /// Sum of the four thrusts, N.
    pub fn total(&self) -> Real {
        self.0.iter().sum()
    }

    /// Largest single thrust, N.
    pub fn max(&self) -> Real {
        self.0.iter().copied().fold(Real::NEG_INFINITY, Real::max)
    }

    /// Smallest single thrust, N.
    pub fn min(&self) -> Real {
        self.0.iter().copied().fold(Real::INFINITY, Real::min)
    }
}

/// The input vector `u = [u1, u2, u3, u4]` of eq. (5): body moments and collective thrust.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Wrench {
    /// `u1`, roll moment about `b1`, N m.
    pub roll: Real,
    /// `u2`, pitch moment about `b2`, N m.
    pub pitch: Real,
    /// `u3`, yaw moment about `b3`, N m.
    pub yaw: Real,
    /// `u4`, collective thrust along `b3`, N.
    pub thrust: Real,
}

impl Wrench {
    /// The three moments `[u1, u2, u3]`.
    pub fn moments(&self) -> Vector3<Real> {
        Vector3::new(self.roll, self.pitch, self.yaw)
    }

    /// True when all four components are finite (a law falls back to a level hover request
    /// when finite inputs overflow).
    pub fn is_finite(&self) -> bool {
        self.roll.is_finite()
            && self.pitch.is_finite()
            && self.yaw.is_finite()
            && self.thrust.is_finite()
    }
}
