//! The mixer of eq. (5) and its inverse, with allocation under thrust saturation, for both
//! rotor layouts ([`Layout`]: rotor positions and spin directions).
//!
//! `+` (eq. 5): `u1 = L (T3 - T4)`, `u2 = L (T2 - T1)`, `u3 = kS (T1 + T2 - T3 - T4)`,
//! `u4 = T1 + T2 + T3 + T4`.
//!
//! `X` (`h = L / sqrt 2`): `u1 = h (T1 - T2 + T3 - T4)`, `u2 = h (-T1 + T2 + T3 - T4)`, `u3` and
//! `u4` as for `+`. Every rotor takes part in roll and pitch, so the same rotor limits give
//! `+` roll or pitch moments up to `L Tmax` and `X` moments up to `2 h Tmax = sqrt 2 L Tmax`.
//!
//! Each rotor is limited to `[0, Tmax]`. When the requested wrench cannot be met, the allocator
//! keeps collective thrust first, then roll and pitch, and gives up yaw first
//! (`docs/src/design/paper.md`): losing heading for a moment is harmless, losing lift or attitude
//! is not.

use crate::real::{self, Real};

use crate::math::clamp;
use crate::params::{Layout, Params};
use crate::state::{Thrusts, Wrench};

/// Eq. (5): the wrench the four thrusts make.
pub fn mix(params: &Params, t: &Thrusts) -> Wrench {
    let [t1, t2, t3, t4] = t.0;
    if params.layout == Layout::X {
        let h = params.arm * real::consts::FRAC_1_SQRT_2;
        return Wrench {
            roll: h * ((t1 - t2) + (t3 - t4)),
            pitch: h * ((t2 - t1) + (t3 - t4)),
            yaw: params.k_s * (t1 + t2 - t3 - t4),
            thrust: t1 + t2 + t3 + t4,
        };
    }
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
    if params.layout == Layout::X {
        let (r, p) = x_halves(params, w);
        return Thrusts(x_rotors(c, r, p, y));
    }
    let p = w.pitch / (2.0 * params.arm);
    let r = w.roll / (2.0 * params.arm);
    Thrusts([c + y - p, c + y + p, c - y + r, c - y - r])
}

/// `X`: each rotor's share `(r, p)` of roll and pitch, `u / (4 h)`.
fn x_halves(params: &Params, w: &Wrench) -> (Real, Real) {
    let q = 4.0 * params.arm * real::consts::FRAC_1_SQRT_2;
    (w.roll / q, w.pitch / q)
}

/// `X`: the thrusts of collective share `c`, roll and pitch shares `r`, `p` and yaw share `y`.
fn x_rotors(c: Real, r: Real, p: Real, y: Real) -> [Real; 4] {
    [
        c + y + (r - p),
        c + y - (r - p),
        c - y + (r + p),
        c - y - (r + p),
    ]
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
/// (scaled down together, keeping their direction, if the rotors cannot make them around that
/// collective), then yaw (clamped into what is left). For `+`, roll uses rotors 3-4 and pitch
/// rotors 1-2, so the two pairs are independent once the collective split between them is
/// fixed by yaw; for `X` every rotor carries `+-r +-p` and the largest, `|r| + |p|`, must fit.
/// The result is exact: the thrusts make the collective, the scaled roll and pitch and the
/// clamped yaw, each rotor in `[0, Tmax]`. Finite input gives finite output.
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
    if params.layout == Layout::X {
        return allocate_x(params, w, c, saturated);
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

/// [`allocate`] for the `X` layout around the collective share `c`.
fn allocate_x(params: &Params, w: &Wrench, c: Real, mut saturated: bool) -> Allocation {
    let tmax = params.thrust_max;
    let (mut r, mut p) = x_halves(params, w);
    // Each rotor moves by one of +-(r - p), +-(r + p): the largest is |r| + |p|.
    let room = c.min(tmax - c);
    let need = r.abs() + p.abs();
    if need > room {
        let s = if need > 0.0 { room / need } else { 0.0 };
        r *= s;
        p *= s;
        saturated = true;
    }
    // Rotors 1-2 move up with y, 3-4 down; each must stay in [0, Tmax].
    let d = [r - p, -(r - p), r + p, -(r + p)];
    let y_hi = (tmax - c - d[0])
        .min(tmax - c - d[1])
        .min(c + d[2])
        .min(c + d[3]);
    let y_lo = (c + d[0])
        .min(c + d[1])
        .min(tmax - c - d[2])
        .min(tmax - c - d[3]);
    let y_req = w.yaw / (4.0 * params.k_s);
    let y = clamp(y_req, -y_lo.max(0.0), y_hi.max(0.0));
    if y != y_req {
        saturated = true;
    }
    let t = x_rotors(c, r, p, y);
    Allocation {
        thrusts: Thrusts(t.map(|v| clamp(v, 0.0, params.thrust_max))),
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
            assert!((back.0[i] - t.0[i]).abs() < crate::real::tol(1e-12));
        }
        let w = Wrench {
            roll: 0.1,
            pitch: -0.2,
            yaw: 0.05,
            thrust: 14.0,
        };
        let w2 = mix(&QBALL_X4, &unmix(&QBALL_X4, &w));
        assert!((w2.roll - w.roll).abs() < crate::real::tol(1e-12));
        assert!((w2.pitch - w.pitch).abs() < crate::real::tol(1e-12));
        assert!((w2.yaw - w.yaw).abs() < crate::real::tol(1e-12));
        assert!((w2.thrust - w.thrust).abs() < crate::real::tol(1e-12));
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
        assert!(
            (got.roll - w.roll).abs() < crate::real::tol(1e-12)
                && (got.yaw - w.yaw).abs() < crate::real::tol(1e-12)
        );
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
        assert!((got.thrust - 14.0).abs() < crate::real::tol(1e-9));
        assert!((got.roll - 0.4).abs() < crate::real::tol(1e-9));
        assert!((got.pitch + 0.4).abs() < crate::real::tol(1e-9));
        assert!(got.yaw > 0.0 && got.yaw < 5.0);
        assert!(a.thrusts.min() >= 0.0 && a.thrusts.max() <= QBALL_X4.thrust_max);
    }

    const X: Params = Params {
        layout: Layout::X,
        ..QBALL_X4
    };

    #[test]
    fn x_mix_is_the_moment_of_each_hub() {
        // r x (0, 0, T) = (y T, -x T, 0) at each hub of the layout, plus the reaction torque.
        let t = Thrusts([1.0, 2.5, 3.25, 4.0]);
        let w = mix(&X, &t);
        let (mut roll, mut pitch) = (0.0, 0.0);
        for i in 0..4 {
            let [x, y] = Layout::X.hub(i);
            roll += X.arm * y * t.0[i];
            pitch -= X.arm * x * t.0[i];
        }
        assert!(
            (w.roll - roll).abs() < crate::real::tol(1e-12)
                && (w.pitch - pitch).abs() < crate::real::tol(1e-12)
        );
        assert!((w.yaw - 0.1 * (1.0 + 2.5 - 3.25 - 4.0)).abs() < crate::real::tol(1e-12));
        let back = unmix(&X, &w);
        for i in 0..4 {
            assert!((back.0[i] - t.0[i]).abs() < crate::real::tol(1e-12));
        }
    }

    #[test]
    fn x_feasible_requests_are_met_and_moments_reach_sqrt_2_l_tmax() {
        let w = Wrench {
            roll: 0.3,
            pitch: -0.2,
            yaw: 0.1,
            thrust: 14.0,
        };
        let a = allocate(&X, &w);
        assert!(!a.saturated);
        let got = mix(&X, &a.thrusts);
        assert!(
            (got.roll - 0.3).abs() < crate::real::tol(1e-12)
                && (got.pitch + 0.2).abs() < crate::real::tol(1e-12)
        );
        assert!(
            (got.yaw - 0.1).abs() < crate::real::tol(1e-12)
                && (got.thrust - 14.0).abs() < crate::real::tol(1e-12)
        );
        // At half of the total thrust, pure roll up to 2 h Tmax (rotors 1 and 3 at Tmax, 2 and
        // 4 at zero) is feasible in X; the + layout's pair stops at L Tmax.
        let full = 0.999 * real::consts::SQRT_2 * 0.2 * 15.0;
        let roll = Wrench {
            roll: full,
            thrust: 30.0,
            ..Wrench::default()
        };
        let a = allocate(&X, &roll);
        assert!(!a.saturated, "{a:?}");
        assert!((mix(&X, &a.thrusts).roll - full).abs() < crate::real::tol(1e-9));
        assert!(allocate(&QBALL_X4, &roll).saturated);
    }

    #[test]
    fn x_saturation_keeps_thrust_then_the_tilt_direction_then_yaw() {
        let w = Wrench {
            roll: 2.0,
            pitch: -1.0,
            yaw: 3.0,
            thrust: 14.0,
        };
        let a = allocate(&X, &w);
        assert!(a.saturated);
        let got = mix(&X, &a.thrusts);
        assert!((got.thrust - 14.0).abs() < crate::real::tol(1e-9));
        // Roll and pitch scaled together: the moment keeps its direction.
        assert!(
            (got.roll / got.pitch + 2.0).abs() < crate::real::tol(1e-9),
            "{got:?}"
        );
        // Yaw gets what the scaled tilt leaves: some, not all.
        assert!(got.yaw > 0.5 && got.yaw < 3.0, "{got:?}");
        assert!(a.thrusts.min().abs() < crate::real::tol(1e-12) && a.thrusts.max() <= X.thrust_max);
        // Yaw alone is clamped into what the rotors have left, with roll and pitch exact.
        let w = Wrench {
            roll: 0.2,
            pitch: 0.1,
            yaw: 5.0,
            thrust: 14.0,
        };
        let a = allocate(&X, &w);
        let got = mix(&X, &a.thrusts);
        assert!(a.saturated && got.yaw > 0.0 && got.yaw < 5.0);
        assert!(
            (got.roll - 0.2).abs() < crate::real::tol(1e-9)
                && (got.pitch - 0.1).abs() < crate::real::tol(1e-9)
        );
        assert!(
            a.thrusts.min().abs() < crate::real::tol(1e-12),
            "one rotor at its limit: {a:?}"
        );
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
                thrust: Real::NAN,
                ..Wrench::default()
            },
        );
        assert!(a.saturated && a.thrusts.0.iter().all(|t| t.is_finite()));
    }
}
