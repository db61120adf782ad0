//! The dense output of an RK4 step: the plant state at any instant inside a step, for the
//! sensors that sample between the step's ends when `plant.rk4_substeps` is below
//! `plant.substeps` (RK4 at a coarser step, the IMU still at its rate).
//!
//! Between the step's ends `y0` (at `t0`) and `y1` (at `t0 + h`), with the slopes `f0 = f(y0)`
//! (RK4's first stage) and `f1 = f(y1)` (the next step's first stage, which the accelerometer
//! computes there anyway), the cubic Hermite interpolant at `θ = (t − t0)/h ∈ [0, 1]`
//!
//! ```text
//! y(θ) = y0 + (3θ² − 2θ³)(y1 − y0) + h (θ − 2θ² + θ³) f0 + h (θ³ − θ²) f1
//! ```
//!
//! matches both ends and both slopes; its error is `O(h⁴)` (Hairer, Nørsett and Wanner,
//! *Solving ODEs I*, II.6), the order of RK4's own local error, so the samples inside a step are
//! as accurate as its ends. The motor thrusts there come from the actuators' exact solution
//! ([`super::Actuators::state_at`]), not from the interpolant.

use super::PlantState;

/// The dense output at `theta ∈ [0, 1]` of the step of length `h` from `y0` (slope `f0`) to
/// `y1` (slope `f1`): the rigid body and the effect states (the actuators are `y0`'s: the
/// caller sets them from their exact solution).
pub fn hermite(
    y0: &PlantState,
    f0: &PlantState,
    y1: &PlantState,
    f1: &PlantState,
    theta: f64,
    h: f64,
) -> PlantState {
    let mut out = *y0;
    hermite_into(&mut out, y0, f0, y1, f1, theta, h);
    out
}

/// [`hermite`]'s rigid body and effect states written into `out` (its actuators left as they
/// are; its effect states `y0`'s count, copied only when there are any): what a loop over a
/// step's instants calls on one scratch state.
#[inline]
pub fn hermite_into(
    out: &mut PlantState,
    y0: &PlantState,
    f0: &PlantState,
    y1: &PlantState,
    f1: &PlantState,
    theta: f64,
    h: f64,
) {
    let (t2, t3) = (theta * theta, theta * theta * theta);
    let a = 3.0 * t2 - 2.0 * t3;
    let b0 = h * (theta - 2.0 * t2 + t3);
    let b1 = h * (t3 - t2);
    let at = |p: f64, q: f64, d0: f64, d1: f64| p + a * (q - p) + b0 * d0 + b1 * d1;
    // Field by field (no arrays in between: the pairs of components vectorise).
    let (p, q, d0, d1) = (&y0.body, &y1.body, &f0.body, &f1.body);
    out.body = neuroquad_core::state::State {
        phi: at(p.phi, q.phi, d0.phi, d1.phi),
        theta: at(p.theta, q.theta, d0.theta, d1.theta),
        psi: at(p.psi, q.psi, d0.psi, d1.psi),
        p: at(p.p, q.p, d0.p, d1.p),
        q: at(p.q, q.q, d0.q, d1.q),
        r: at(p.r, q.r, d0.r, d1.r),
        x: at(p.x, q.x, d0.x, d1.x),
        y: at(p.y, q.y, d0.y, d1.y),
        z: at(p.z, q.z, d0.z, d1.z),
        u: at(p.u, q.u, d0.u, d1.u),
        v: at(p.v, q.v, d0.v, d1.v),
        w: at(p.w, q.w, d0.w, d1.w),
    };
    let n = y0.effects.len();
    if n == 0 {
        if !out.effects.is_empty() {
            out.effects = y0.effects;
        }
        return;
    }
    let (e0, e1) = (y0.effects.as_slice(), y1.effects.as_slice());
    let (s0, s1) = (f0.effects.as_slice(), f1.effects.as_slice());
    out.effects = y0.effects;
    for (i, v) in out.effects.as_mut_slice().iter_mut().enumerate().take(n) {
        *v = at(
            e0[i],
            e1[i],
            s0.get(i).copied().unwrap_or(0.0),
            s1.get(i).copied().unwrap_or(0.0),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::effect::EffectStates;
    use neuroquad_core::state::State;

    /// A state whose every component differs: `base + k` for the body's k-th and the effects'.
    fn state(base: f64, effects: usize) -> PlantState {
        let mut s = PlantState {
            body: State::from_array(core::array::from_fn(|k| base + 0.37 * k as f64)),
            ..PlantState::default()
        };
        s.effects = EffectStates::zeros(effects);
        for (k, v) in s.effects.as_mut_slice().iter_mut().enumerate() {
            *v = base - 0.11 * k as f64;
        }
        s
    }

    /// The interpolant of one component written out as the module doc states it.
    fn cubic(p: f64, q: f64, d0: f64, d1: f64, th: f64, h: f64) -> f64 {
        let (t2, t3) = (th * th, th * th * th);
        p + (3.0 * t2 - 2.0 * t3) * (q - p) + h * (th - 2.0 * t2 + t3) * d0 + h * (t3 - t2) * d1
    }

    #[test]
    fn hermite_into_a_used_scratch_equals_the_interpolant_with_and_without_effects() {
        for effects in [0, 3] {
            let (y0, f0, y1, f1) = (
                state(0.5, effects),
                state(-1.25, effects),
                state(0.75, effects),
                state(2.0, effects),
            );
            let (th, h) = (0.3, 0.02);
            // A scratch left over from another step, with its own effect states: every field
            // the interpolant writes must be overwritten, the actuators left as they are.
            let mut out = state(9.0, 2);
            out.actuators.thrust = [1.0, 2.0, 3.0, 4.0];
            let actuators = out.actuators;
            hermite_into(&mut out, &y0, &f0, &y1, &f1, th, h);
            let (b, p, q, d0, d1) = (
                out.body.to_array(),
                y0.body.to_array(),
                y1.body.to_array(),
                f0.body.to_array(),
                f1.body.to_array(),
            );
            for k in 0..12 {
                assert_eq!(b[k], cubic(p[k], q[k], d0[k], d1[k], th, h), "body {k}");
            }
            assert_eq!(out.effects.len(), effects, "the effect count is y0's");
            for k in 0..effects {
                let e = |s: &PlantState| s.effects.as_slice()[k];
                let want = cubic(e(&y0), e(&y1), e(&f0), e(&f1), th, h);
                assert_eq!(out.effects.as_slice()[k], want, "effect {k}");
            }
            assert_eq!(out.actuators, actuators, "the actuators are the caller's");
            assert_eq!(
                hermite(&y0, &f0, &y1, &f1, th, h).body,
                out.body,
                "hermite equals hermite_into"
            );
        }
    }
}
