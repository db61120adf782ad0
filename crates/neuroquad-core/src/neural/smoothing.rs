//! The estimate the law sees with its fix corrections spread out (`estimate_smoothing`, a
//! vehicle option beyond the paper).
//!
//! An on-board estimator propagates position and velocity with the IMU between position fixes
//! and corrects them when a fix arrives: at 4 Hz GNSS the estimate steps by a share of each
//! fix's innovation (a few centimetres and centimetres per second at a 4 cm fix). Block C/D
//! turn those steps into tilt-reference steps (`(1 − K2)/Ts` on position, `(1 − k3)/Ts` on
//! velocity) and the one-step block control into roll/pitch moment steps: rotor work that
//! tracks the fix noise, not the vehicle.
//!
//! The part of each step's change that the IMU explains is kept; the rest (the correction) is
//! let in through a first-order low-pass of time constant `τ`, a multiple `s` of the interval
//! between the last two new fixes (`τ = s Δt_fix`): a 4 Hz fix's correction is spread over
//! about a quarter of a second at `s = 1`, a motion-capture fix's (every period or faster)
//! over about a period, where it is small and the loop needs it.
//!
//! ```text
//! J_v,k = v_k − v_{k−1} − Ts (R_k f̄_k − g e3)          (velocity, inertial axes)
//! J_p,k = p_k − p_{k−1} − Ts (v_{k−1} + v_k) / 2        (position)
//! c_k   = a (c_{k−1} + J_k),   a = e^{−Ts/τ}
//! seen  = estimate − c_k
//! ```
//!
//! with `f̄_k` the period's mean bias-corrected specific force (body axes) and `R_k` the
//! estimated attitude. Between fixes `J` is only the discretisation's remainder; at a fix it
//! is the correction, which then reaches the law over `τ` instead of in one period. A
//! correction that persists (a real drift the fix reveals) is let in whole after a few `τ`:
//! the smoothed estimate has no bias of its own. Without IMU samples (the idealised loop)
//! nothing separates a correction from the motion, and the estimate is passed as it is.

use crate::model::rotation_body_to_inertial;
use crate::real::{self, Real};
use crate::state::State;
use nalgebra::Vector3;

/// The corrections held back from the law, the last estimate they were measured against and
/// the interval between the position fixes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EstimateSmoother {
    /// Control periods since the last new fix.
    since_fix: u32,
    /// Control periods between the last two new fixes (0: not yet two).
    fix_gap: u32,
    /// A new fix has arrived.
    seen_fix: bool,
    /// The last estimate's inertial position and velocity.
    last: Option<(Vector3<Real>, Vector3<Real>)>,
    /// The corrections not yet let in: position (m), velocity (m/s, inertial axes).
    held_p: Vector3<Real>,
    held_v: Vector3<Real>,
}

impl EstimateSmoother {
    /// Count this period's fix (`new`: a fix arrived since the last period; called once a
    /// period before [`EstimateSmoother::step`]).
    pub fn note_fix(&mut self, new: bool) {
        self.since_fix = self.since_fix.saturating_add(1);
        if new {
            if self.seen_fix {
                self.fix_gap = self.since_fix;
            }
            self.seen_fix = true;
            self.since_fix = 0;
        }
    }

    /// The time constant the corrections are let in with: `share` times the interval between
    /// the last two fixes at period `ts`, s (0 before two fixes have arrived).
    pub fn tau(&self, share: Real, ts: Real) -> Real {
        share * self.fix_gap as Real * ts
    }

    /// The state the law sees at this step: `x` less the corrections held back. `force` is
    /// the period's mean bias-corrected specific force (body axes, m/s²); without it (no IMU
    /// sample this period) `x` is returned and the held corrections are dropped. `tau` is
    /// the low-pass time constant, s (non-positive: nothing is held back).
    pub fn step(
        &mut self,
        x: &State,
        force: Option<&Vector3<Real>>,
        gravity: Real,
        ts: Real,
        tau: Real,
    ) -> State {
        let rot = rotation_body_to_inertial(x.phi, x.theta, x.psi);
        let (p, v) = (x.position(), rot * x.velocity_body());
        let last = self.last.replace((p, v));
        let (Some(f), Some((p0, v0)), true) = (force, last, tau > 0.0 && ts > 0.0) else {
            self.held_p = Vector3::zeros();
            self.held_v = Vector3::zeros();
            return *x;
        };
        let jump_v = v - v0 - (rot * f - Vector3::new(0.0, 0.0, gravity)) * ts;
        let jump_p = p - p0 - (v0 + v) * (0.5 * ts);
        let a = real::exp(-ts / tau);
        let held_p = (self.held_p + jump_p) * a;
        let held_v = (self.held_v + jump_v) * a;
        if !(held_p.iter().chain(held_v.iter()).all(|c| c.is_finite())) {
            // Only astronomically large inputs get here: pass the estimate.
            self.held_p = Vector3::zeros();
            self.held_v = Vector3::zeros();
            return *x;
        }
        self.held_p = held_p;
        self.held_v = held_v;
        let mut seen = *x;
        seen.set_position(p - held_p);
        seen.set_velocity_body(rot.transpose() * (v - held_v));
        seen
    }

    /// The corrections held back now: position (m) and inertial velocity (m/s).
    pub fn held(&self) -> (Vector3<Real>, Vector3<Real>) {
        (self.held_p, self.held_v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: Real = 9.81;
    const TS: Real = 0.02;

    /// A level vehicle accelerating at `acc` (inertial), its estimate stepped by `fix` at
    /// step 10: the smoothed state follows the motion exactly, and the fix step comes in as
    /// `1 − a^n`.
    #[test]
    fn motion_passes_and_a_fix_step_is_spread() {
        let mut s = EstimateSmoother::default();
        let acc = Vector3::new(0.5, -0.2, 0.1);
        let force = acc + Vector3::new(0.0, 0.0, G);
        let tau = 0.2;
        let a = (-TS / tau).exp();
        let fix = Vector3::new(0.03, 0.0, 0.0);
        for k in 0..40 {
            let t = k as Real * TS;
            let mut x = State::default();
            let mut p = acc * (0.5 * t * t);
            if k >= 10 {
                p += fix;
            }
            x.set_position(p);
            x.set_velocity_body(acc * t);
            let seen = s.step(&x, Some(&force), G, TS, tau);
            let let_in = if k >= 10 {
                fix * (1.0 - a.powi(k - 9))
            } else {
                Vector3::zeros()
            };
            let expect = acc * (0.5 * t * t) + let_in;
            // f32: 1.7e-8 on the position (an ulp of its 0.2 m), 7.6e-8 on the velocity (its
            // 0.4 m/s through the attitude), the largest over the 40 steps.
            assert!(
                (seen.position() - expect).norm() < crate::real::ulps(1e-12, 0.5),
                "k = {k}: {} vs {}",
                seen.position(),
                expect
            );
            let v = (seen.velocity_body() - acc * t).norm();
            assert!(v < crate::real::ulps(1e-12, 2.0), "k = {k}: {v:e}");
        }
    }

    #[test]
    fn the_time_constant_is_a_share_of_the_fix_interval() {
        let mut s = EstimateSmoother::default();
        assert_eq!(s.tau(1.0, TS), 0.0);
        // A fix every 12 periods (4 Hz at 50 Hz), the first after 5.
        for k in 0..40 {
            s.note_fix(k % 12 == 5);
        }
        assert!((s.tau(0.5, TS) - 0.5 * 12.0 * TS).abs() < 1e-12);
        // A fix every period (motion capture at the control rate or faster).
        for _ in 0..3 {
            s.note_fix(true);
        }
        assert!((s.tau(1.0, TS) - TS).abs() < 1e-12);
    }

    #[test]
    fn without_imu_samples_the_estimate_passes() {
        let mut s = EstimateSmoother::default();
        let mut x = State::default();
        x.set_velocity_body(Vector3::new(1.0, 0.0, 0.0));
        let f = Vector3::new(0.0, 0.0, G);
        s.step(&x, Some(&f), G, TS, 0.2);
        x.set_velocity_body(Vector3::new(1.5, 0.0, 0.0));
        assert_ne!(s.step(&x, Some(&f), G, TS, 0.2), x);
        assert_eq!(s.step(&x, None, G, TS, 0.2), x);
        assert_eq!(s.held(), (Vector3::zeros(), Vector3::zeros()));
    }
}
