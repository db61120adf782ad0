//! The reference a controller sees at step k: the output `y = [x, y, z, psi]` at k, k+1 and k+2
//! (the block laws of eqs. 10 and 17 need one and two steps ahead), with the derivatives a
//! feed-forward controller uses.

use crate::real::Real;

use nalgebra::Vector3;

/// One sample of the reference trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RefPoint {
    /// Desired inertial position, m.
    pub pos: Vector3<Real>,
    /// Desired inertial velocity, m/s.
    pub vel: Vector3<Real>,
    /// Desired inertial acceleration, m/s^2.
    pub acc: Vector3<Real>,
    /// Desired yaw, rad, unwrapped (a ramp keeps growing past +-pi).
    pub yaw: Real,
    /// Desired yaw rate, rad/s.
    pub yaw_rate: Real,
}

impl RefPoint {
    /// A still point at `pos` with heading `yaw`.
    pub fn hold(pos: Vector3<Real>, yaw: Real) -> Self {
        RefPoint {
            pos,
            yaw,
            ..RefPoint::default()
        }
    }
}

/// The reference window handed to a controller at step k.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RefWindow {
    /// Samples at `k`, `k+1`, `k+2`.
    pub points: [RefPoint; 3],
}

impl RefWindow {
    /// The sample at `k + i` (`i` in 0..3; larger `i` gives the last one).
    pub fn at(&self, i: usize) -> &RefPoint {
        &self.points[i.min(2)]
    }

    /// The current sample.
    pub fn now(&self) -> &RefPoint {
        &self.points[0]
    }

    /// A window that holds one point for all three samples.
    pub fn constant(p: RefPoint) -> Self {
        RefWindow { points: [p; 3] }
    }

    /// True when every number in the window is finite.
    pub fn is_finite(&self) -> bool {
        self.points.iter().all(|p| {
            crate::math::all_finite(&[
                p.pos.x, p.pos.y, p.pos.z, p.vel.x, p.vel.y, p.vel.z, p.acc.x, p.acc.y, p.acc.z,
                p.yaw, p.yaw_rate,
            ])
        })
    }
}
