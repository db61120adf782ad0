//! The mixer of eq. (5) and its inverse, with allocation under thrust saturation.
//!
//! `u1 = L (T3 - T4)`, `u2 = L (T2 - T1)`, `u3 = kS (T1 + T2 - T3 - T4)`, `u4 = T1 + T2 + T3 + T4`.
//! Each rotor is limited to `[0, Tmax]`. When the requested wrench cannot be met, the allocator
//! keeps collective thrust first, then roll and pitch, and gives up yaw first
//! (`docs/src/design/paper.md`): losing heading for a moment is harmless, losing lift or attitude
//! is not.

use crate::math::clamp;
use crate::params::Params;
use crate::state::{Thrusts, Wrench};

/// Eq. (5): the wrench the four thrusts make.
pub fn mix(params: &Params, t: &Thrusts) -> Wrench {
    let [t1, t2, t3, t4] = t.0;
    Wrench {
        roll: params.arm * (t3 - t4),
        pitch: params.arm * (t2 - t1),
        yaw: params.k_s * (t1 + t2 - t3 - t4),
        thrust: t1 + t2 + t3 + t4,
    }
}

/// The exact inverse of eq. (5), with no limits applied.
pub fn unmix(params: &Params, w: &Wrench) -> Thrusts {
    let c = w.thrust / 4.0;
    let y = w.yaw / (4.0 * params.k_s);
    let p = w.pitch / (2.0 * params.arm);
    let r = w.roll / (2.0 * params.arm);
    Thrusts([c + y - p, c + y + p, c - y + r, c - y - r])
}

/// The thrusts actually commanded, and whether the request had to be cut to fit the limits.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Allocation {
    /// Thrusts within `[0, Tmax]`.
    pub thrusts: Thrusts,
    /// True when the request could not be met exactly.
    pub saturated: bool,
}

/// Allocate a requested wrench to four thrusts in `[0, Tmax]`.
///
/// Priorities: collective thrust (clamped to what four rotors can give), then roll and pitch
/// (scaled down together if the pairs cannot make them around that collective), then yaw (scaled
/// into what is left). Roll uses rotors 3-4 and pitch rotors 1-2, so the two pairs are independent
/// once the collective split between them is fixed by yaw. Finite input gives finite output.
pub fn allocate(params: &Params, w: &Wrench) -> Allocation {
    let tmax = params.thrust_max;
    let finite =
        w.roll.is_finite() && w.pitch.is_finite() && w.yaw.is_finite() && w.thrust.is_finite();
    if !finite {
        // Nothing sensible was asked: fall back to a level, hover-ish split of what is allowed.
        let t = clamp(params.hover_thrust_per_rotor(), 0.0, tmax);
        return Allocation {
            thrusts: Thrusts::uniform(t),
            saturated: true,
        };
    }
    let mut saturated = false;
    let c = clamp(w.thrust / 4.0, 0.0, tmax);
    if c != w.thrust / 4.0 {
        saturated = true;
    }
    // Per-rotor half-differences: pitch pair (1,2) gets -p/+p, roll pair (3,4) +r/-r.
    let mut p = w.pitch / (2.0 * params.arm);
    let mut r = w.roll / (2.0 * params.arm);
    // Room around the collective for each pair's split (and, later, for yaw).
    let room = c.min(tmax - c);
    let need = p.abs().max(r.abs());
    if need > room {
        let s = if need > 0.0 { room / need } else { 0.0 };
        p *= s;
        r *= s;
        saturated = true;
    }
    // Yaw shifts the pitch pair's mean up by y and the roll pair's down by y.
    let y_req = w.yaw / (4.0 * params.k_s);
    let y_hi = (tmax - c - p.abs()).min(c - r.abs()); // room to push pair 1-2 up, 3-4 down
    let y_lo = (c - p.abs()).min(tmax - c - r.abs()); // room to push pair 1-2 down, 3-4 up
    let y = clamp(y_req, -y_lo.max(0.0), y_hi.max(0.0));
    if y != y_req {
        saturated = true;
    }
    let t = [c + y - p, c + y + p, c - y + r, c - y - r];
    Allocation {
        // Clamp only to shave rounding; the construction above already stays in range.
        thrusts: Thrusts(t.map(|v| clamp(v, 0.0, tmax))),
        saturated,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::QBALL_X4;

    #[test]
    fn mix_and_unmix_round_trip() {
        let t = Thrusts([1.0, 2.5, 3.25, 4.0]);
        let back = unmix(&QBALL_X4, &mix(&QBALL_X4, &t));
        for i in 0..4 {
            assert!((back.0[i] - t.0[i]).abs() < 1e-12);
        }
        let w = Wrench {
            roll: 0.1,
            pitch: -0.2,
            yaw: 0.05,
            thrust: 14.0,
        };
        let w2 = mix(&QBALL_X4, &unmix(&QBALL_X4, &w));
        assert!((w2.roll - w.roll).abs() < 1e-12);
        assert!((w2.pitch - w.pitch).abs() < 1e-12);
        assert!((w2.yaw - w.yaw).abs() < 1e-12);
        assert!((w2.thrust - w.thrust).abs() < 1e-12);
    }

    #[test]
    fn feasible_requests_are_met_exactly() {
        let w = Wrench {
            roll: 0.3,
            pitch: 0.2,
            yaw: 0.1,
            thrust: 14.0,
        };
        let a = allocate(&QBALL_X4, &w);
        assert!(!a.saturated);
        let got = mix(&QBALL_X4, &a.thrusts);
        assert!((got.roll - w.roll).abs() < 1e-12 && (got.yaw - w.yaw).abs() < 1e-12);
    }

    #[test]
    fn yaw_is_given_up_before_thrust_and_attitude() {
        let w = Wrench {
            roll: 0.4,
            pitch: -0.4,
            yaw: 5.0,
            thrust: 14.0,
        };
        let a = allocate(&QBALL_X4, &w);
        assert!(a.saturated);
        let got = mix(&QBALL_X4, &a.thrusts);
        assert!((got.thrust - 14.0).abs() < 1e-9);
        assert!((got.roll - 0.4).abs() < 1e-9);
        assert!((got.pitch + 0.4).abs() < 1e-9);
        assert!(got.yaw > 0.0 && got.yaw < 5.0);
        assert!(a.thrusts.min() >= 0.0 && a.thrusts.max() <= QBALL_X4.thrust_max);
    }

    #[test]
    fn impossible_collective_is_clamped_and_flagged() {
        let w = Wrench {
            thrust: 100.0,
            ..Wrench::default()
        };
        let a = allocate(&QBALL_X4, &w);
        assert!(a.saturated);
        assert_eq!(a.thrusts, Thrusts::uniform(15.0));
        let a = allocate(
            &QBALL_X4,
            &Wrench {
                thrust: f64::NAN,
                ..Wrench::default()
            },
        );
        assert!(a.saturated && a.thrusts.0.iter().all(|t| t.is_finite()));
    }
}
