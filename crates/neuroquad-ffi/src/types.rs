//! The plain-data structs of the ABI, one per core type, and their lossless conversions: the
//! vehicle parameters (Table II), the state `x1..x12` of eq. (4), the reference window
//! (k, k+1, k+2) the block laws of eqs. (10) and (17) need, rotor thrusts and the input vector
//! of eq. (5), and a controller's command.
//!
//! Every field is an `f64` (`double`), an array of them or a fixed-width integer, so every bit
//! pattern a C caller can write is a valid value; ranges and finiteness are checked by the
//! entry points. Conversions copy numbers and do no arithmetic, so a C caller that passes the
//! numbers a Rust caller would gets the same bits back.
//!
//! The core's float is `Real` (`f64`, or `f32` in the single-precision flight build): a double
//! enters the core rounded to the nearest `Real` (`real`) and leaves it exactly (`double`).

use crate::nq_core::controller::Command;
use crate::nq_core::params::{Layout, Params};
use crate::nq_core::reference::{RefPoint, RefWindow};
use crate::nq_core::state::{State, Thrusts, Wrench};
use nalgebra::Vector3;

pub(crate) use crate::nq_core::real::Real;

/// A number or array of numbers as it crosses the ABI: C doubles on one side, the core's
/// `Real` on the other.
pub(crate) trait Cross {
    /// The core's side.
    type Core;
    /// A C double as the core's float: the identity in the f64 build, rounded to the nearest
    /// `f32` in the single-precision build (a double beyond `f32::MAX` becomes infinite, which
    /// [`all_finite`] refuses).
    fn to_core(self) -> Self::Core;
    /// The core's float as a C double (exact in both builds).
    fn from_core(c: Self::Core) -> Self;
}

impl Cross for f64 {
    type Core = Real;
    #[inline]
    fn to_core(self) -> Real {
        self as Real
    }
    // The identity in the f64 build, a widening in f32: one line for both.
    #[inline]
    #[allow(clippy::useless_conversion)]
    fn from_core(c: Real) -> f64 {
        f64::from(c)
    }
}

impl<const N: usize> Cross for [f64; N] {
    type Core = [Real; N];
    #[inline]
    fn to_core(self) -> [Real; N] {
        self.map(f64::to_core)
    }
    #[inline]
    fn from_core(c: [Real; N]) -> [f64; N] {
        c.map(f64::from_core)
    }
}

/// A double (or array of them) into the core ([`Cross::to_core`]).
#[inline]
pub(crate) fn real<T: Cross>(x: T) -> T::Core {
    x.to_core()
}

/// The core's number (or array) as doubles ([`Cross::from_core`]).
#[inline]
pub(crate) fn double<T: Cross>(x: T::Core) -> T {
    T::from_core(x)
}

/// The vehicle's nominal parameters (Table II; `nq_params_default` gives the Qball-X4), SI.
/// `ts` is the control period: the controller is stepped once per `ts` by the caller.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NqParams {
    /// Principal moments of inertia about b1, b2, b3, kg m^2.
    pub inertia: [f64; 3],
    /// Mass, kg.
    pub mass: f64,
    /// Largest thrust of one rotor, N (the smallest is 0).
    pub thrust_max: f64,
    /// Yaw moment per newton of thrust (kappa_S of eq. 5), m.
    pub k_s: f64,
    /// Distance from the centre of mass to each rotor (L), m.
    pub arm: f64,
    /// Height of the rotor plane above the centre of mass (d), m.
    pub rotor_height: f64,
    /// Gravitational acceleration, m/s^2.
    pub gravity: f64,
    /// Control period Ts, s.
    pub ts: f64,
    /// Rotor layout: 0 `+` (Table II: rotor 1 on +b1, 2 on -b1, 3 on +b2, 4 on -b2), 1 `X`
    /// (rotor 1 front-left, 2 back-right, 3 back-left, 4 front-right); in both, seen from above,
    /// rotors 1-2 turn clockwise and 3-4 counter-clockwise. Another value is refused
    /// (`NQ_STATUS_INVALID_PARAMS`, field `params.layout`).
    pub layout: u32,
}

/// `NqParams::layout` of the `+` layout.
pub const NQ_LAYOUT_PLUS: u32 = 0;
/// `NqParams::layout` of the `X` layout.
pub const NQ_LAYOUT_X: u32 = 1;

impl NqParams {
    /// The core's parameters, refusing a `layout` that names no layout (the other fields are
    /// checked by `validate_params` on the result).
    pub(crate) fn to_core(
        self,
    ) -> Result<Params, (crate::status::NqStatus, &'static core::ffi::CStr)> {
        if self.layout > NQ_LAYOUT_X {
            return Err((crate::status::NqStatus::InvalidParams, c"params.layout"));
        }
        Ok(self.into())
    }
}

impl From<Params> for NqParams {
    fn from(p: Params) -> Self {
        let Params {
            inertia,
            mass,
            thrust_max,
            k_s,
            arm,
            rotor_height,
            gravity,
            ts,
            layout,
        } = p;
        NqParams {
            inertia: double(inertia),
            mass: double(mass),
            thrust_max: double(thrust_max),
            k_s: double(k_s),
            arm: double(arm),
            rotor_height: double(rotor_height),
            gravity: double(gravity),
            ts: double(ts),
            layout: match layout {
                Layout::Plus => NQ_LAYOUT_PLUS,
                Layout::X => NQ_LAYOUT_X,
            },
        }
    }
}

impl From<NqParams> for Params {
    fn from(p: NqParams) -> Self {
        Params {
            inertia: real(p.inertia),
            mass: real(p.mass),
            thrust_max: real(p.thrust_max),
            k_s: real(p.k_s),
            arm: real(p.arm),
            rotor_height: real(p.rotor_height),
            gravity: real(p.gravity),
            ts: real(p.ts),
            // The entry points refuse another value (`validate_params`) before using it.
            layout: if p.layout == NQ_LAYOUT_X {
                Layout::X
            } else {
                Layout::Plus
            },
        }
    }
}

/// The state x1..x12 of eq. (4): Euler angles (3-2-1: roll about b1, pitch about b2, yaw about
/// b3; rad, yaw unwrapped), body rates (rad/s), inertial position (m, z up), body-frame
/// velocity (m/s). The body frame is right-handed with b3 along the thrust: b1 forward, b2 left.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqState {
    /// Roll x1, rad.
    pub phi: f64,
    /// Pitch x2, rad.
    pub theta: f64,
    /// Yaw x3, rad, unwrapped.
    pub psi: f64,
    /// Body roll rate x4, rad/s.
    pub p: f64,
    /// Body pitch rate x5, rad/s.
    pub q: f64,
    /// Body yaw rate x6, rad/s.
    pub r: f64,
    /// Inertial x7, m.
    pub x: f64,
    /// Inertial y8, m.
    pub y: f64,
    /// Inertial altitude x9, m (z up).
    pub z: f64,
    /// Body velocity along b1 (x10), m/s.
    pub u: f64,
    /// Body velocity along b2 (x11), m/s.
    pub v: f64,
    /// Body velocity along b3 (x12), m/s.
    pub w: f64,
}

impl From<State> for NqState {
    fn from(s: State) -> Self {
        let State {
            phi,
            theta,
            psi,
            p,
            q,
            r,
            x,
            y,
            z,
            u,
            v,
            w,
        } = s;
        NqState {
            phi: double(phi),
            theta: double(theta),
            psi: double(psi),
            p: double(p),
            q: double(q),
            r: double(r),
            x: double(x),
            y: double(y),
            z: double(z),
            u: double(u),
            v: double(v),
            w: double(w),
        }
    }
}

impl From<NqState> for State {
    fn from(s: NqState) -> Self {
        State {
            phi: real(s.phi),
            theta: real(s.theta),
            psi: real(s.psi),
            p: real(s.p),
            q: real(s.q),
            r: real(s.r),
            x: real(s.x),
            y: real(s.y),
            z: real(s.z),
            u: real(s.u),
            v: real(s.v),
            w: real(s.w),
        }
    }
}

/// One sample of the reference: inertial position, velocity and acceleration (z up) and yaw.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqRefPoint {
    /// Desired position, m.
    pub pos: [f64; 3],
    /// Desired velocity, m/s.
    pub vel: [f64; 3],
    /// Desired acceleration, m/s^2.
    pub acc: [f64; 3],
    /// Desired yaw, rad, unwrapped.
    pub yaw: f64,
    /// Desired yaw rate, rad/s.
    pub yaw_rate: f64,
}

impl From<RefPoint> for NqRefPoint {
    fn from(r: RefPoint) -> Self {
        NqRefPoint {
            pos: double(r.pos.into()),
            vel: double(r.vel.into()),
            acc: double(r.acc.into()),
            yaw: double(r.yaw),
            yaw_rate: double(r.yaw_rate),
        }
    }
}

impl From<NqRefPoint> for RefPoint {
    fn from(r: NqRefPoint) -> Self {
        RefPoint {
            pos: Vector3::from(real(r.pos)),
            vel: Vector3::from(real(r.vel)),
            acc: Vector3::from(real(r.acc)),
            yaw: real(r.yaw),
            yaw_rate: real(r.yaw_rate),
        }
    }
}

/// The reference window at step k: samples at k, k+1 and k+2 (one control period apart).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqRefWindow {
    /// `points[i]` is the sample at `k + i`.
    pub points: [NqRefPoint; 3],
}

impl From<RefWindow> for NqRefWindow {
    fn from(w: RefWindow) -> Self {
        NqRefWindow {
            points: w.points.map(NqRefPoint::from),
        }
    }
}

impl From<NqRefWindow> for RefWindow {
    fn from(w: NqRefWindow) -> Self {
        RefWindow {
            points: w.points.map(RefPoint::from),
        }
    }
}

/// Thrust of each rotor, N. Rotor 1 on +b1, 2 on -b1, 3 on +b2, 4 on -b2 (a "+" frame);
/// 1-2 spin clockwise, 3-4 counter-clockwise (eq. 5).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqThrusts {
    /// `[T1, T2, T3, T4]`, N.
    pub thrust: [f64; 4],
}

impl From<Thrusts> for NqThrusts {
    fn from(t: Thrusts) -> Self {
        NqThrusts {
            thrust: double(t.0),
        }
    }
}

impl From<NqThrusts> for Thrusts {
    fn from(t: NqThrusts) -> Self {
        Thrusts(real(t.thrust))
    }
}

/// The input vector u of eq. (5): body moments (N m) and collective thrust along b3 (N).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqWrench {
    /// u1, moment about b1, N m.
    pub roll: f64,
    /// u2, moment about b2, N m.
    pub pitch: f64,
    /// u3, moment about b3, N m.
    pub yaw: f64,
    /// u4, collective thrust, N.
    pub thrust: f64,
}

impl From<Wrench> for NqWrench {
    fn from(w: Wrench) -> Self {
        NqWrench {
            roll: double(w.roll),
            pitch: double(w.pitch),
            yaw: double(w.yaw),
            thrust: double(w.thrust),
        }
    }
}

/// What a controller asks of the rotors for the coming period.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct NqCommand {
    /// Rotor thrusts, inside `[0, thrust_max]`, N.
    pub thrusts: NqThrusts,
    /// The wrench the control law asked for before allocation.
    pub requested: NqWrench,
    /// The wrench the allocated thrusts produce (eq. 5 applied to `thrusts`): what a flight
    /// stack with its own mixer (force-torque mode) should apply.
    pub allocated: NqWrench,
    /// 1 when allocation had to cut the request to fit the thrust limits, else 0.
    pub saturated: u8,
}

impl NqCommand {
    /// The ABI form of a core command for a vehicle with parameters `params`.
    pub fn new(params: &Params, c: &Command) -> Self {
        NqCommand {
            thrusts: c.thrusts.into(),
            requested: c.requested.into(),
            allocated: crate::nq_core::mixer::mix(params, &c.thrusts).into(),
            saturated: c.saturated as u8,
        }
    }
}

/// True when every number of `a` is finite, and finite as the core's float (in the
/// single-precision build a double beyond `f32::MAX` is refused like an infinity).
pub(crate) fn all_finite(a: &[f64]) -> bool {
    a.iter().all(|&v| real(v).is_finite())
}
