//! The lap learner, repetitive learning of a periodic tracking error (beyond the paper): when
//! the vehicle flies the same closed path again and again with a known period `P` (a lap), the part of its position
//! error that repeats every lap is learned as a truncated Fourier series in the lap's phase and
//! removed by shifting the reference the control law tracks.
//!
//! The paper's law (eqs. 10, 17, 21-23) with the RHONN of eq. (6) cancels what the identifier
//! learns about the *plant*; what is left on a fast circle (`circle_fast`, the same every lap:
//! `docs/src/results/laps.md`) is the lag of the closed loop itself (reaching laws, actuator
//! lag, delay), a periodic error at the lap's first and third harmonics that no model term
//! removes. This is adaptive feed-forward cancellation of a periodic signal (Bodson, Sacks and
//! Khosla, IEEE TAC 39(9), 1994; the Fourier-domain form of repetitive / iterative learning
//! control):
//!
//! * correction `c(t) = Σ_{h=1..H} a_h cos(h ω t) + b_h sin(h ω t)` per inertial axis,
//!   `ω = 2π / P`; the law tracks `r(t) + c(t)` (its reference positions, velocities and
//!   accelerations at `k`, `k+1`, `k+2` get `c`, `ċ`, `c̈`, exact for the series);
//! * learning, each step, from the position error `e_k = p_k − r_k` on the *unshifted*
//!   reference: `a_h ← a_h − γ Ts e_k cos(h ω (t_k − λ))`, `b_h` likewise with `sin`. This is the
//!   gradient of `|e|²` if the closed loop passes the correction with unit gain and a lag `λ`
//!   (`lag_s`); it converges while the loop's true phase lag at `h ω` is within 90° of
//!   `h ω λ` (the classical AFC condition), and for a constant error component the coefficient
//!   settles with time constant `2 / γ`, so `γ = 2 / (laps P)` learns in `laps` laps
//!   (`laps`).
//!
//! Harmonics at or above the Nyquist frequency of `Ts` are not learned. No DC term: a constant error is the integrators' and the identifier's (payload, wind bias),
//! and two learners of one bias fight. The phase is the controller's own step count `k Ts` (a
//! controller never reads a clock); the learner needs the period, not the phase of the path.
//! Storage: `2 · 3 ·` [`MAX_HARMONICS`] numbers (192 B), no heap.

use crate::real::{self, Real};

use crate::reference::{RefPoint, RefWindow};
use nalgebra::Vector3;

/// The most harmonics the learner carries.
pub const MAX_HARMONICS: usize = 4;

/// How the lap learner is set up (`[controller.neural_smc.lap_learner]`,
/// `[controller.se3_tuned.lap_learner]`; its rows are [`crate::lap_learner_options!`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RepetitiveConfig {
    /// Learn the lap's repeating error.
    pub enabled: bool,
    /// The lap's period `P`, s, > 0 (read when `enabled`).
    pub period_s: Real,
    /// Harmonics `H` of the lap frequency learned, 1..=[`MAX_HARMONICS`].
    pub harmonics: u32,
    /// Learning time constant in laps (`γ = 2 / (laps P)`), > 0.
    pub laps: Real,
    /// The closed loop's lag `λ` the gradient assumes, s, `≥ 0`.
    pub lag_s: Real,
}

impl Default for RepetitiveConfig {
    fn default() -> Self {
        RepetitiveConfig::OFF
    }
}

impl RepetitiveConfig {
    /// Off, with the measured defaults for when a period is set (`docs/src/design/lap-learner.md`;
    /// measured in `docs/src/results/real-vehicle.md`): three harmonics, two laps, no assumed lag.
    pub const OFF: RepetitiveConfig = RepetitiveConfig {
        enabled: false,
        period_s: 0.0,
        harmonics: 3,
        laps: 2.0,
        lag_s: 0.0,
    };

    /// True when the learner runs.
    pub fn is_on(&self) -> bool {
        self.enabled && self.period_s > 0.0
    }
}

/// The lap learner's rows of a controller's option table (`[... .lap_learner]`), for a
/// configuration type with a `repeat: RepetitiveConfig` field: an array of five
/// [`crate::options::OptionDef`]s.
#[macro_export]
macro_rules! lap_learner_options {
    () => {
        [
            $crate::opt!("lap_learner.enabled", Flag, needs [],
                "Learn the position error that repeats every lap of a periodic path (a Fourier series in the lap's phase) and shift the reference by it.",
                |c| c.repeat.enabled),
            $crate::opt!("lap_learner.period_s", "s", Real, $crate::options::Bounds::above(0.0, 1e4),
                "The lap's period: a whole number of the path's laps.",
                |c| c.repeat.period_s),
            $crate::opt!("lap_learner.harmonics", "", Count,
                $crate::options::Bounds::closed(1.0, $crate::repetitive::MAX_HARMONICS as Real),
                "Harmonics of the lap frequency learned.",
                |c| c.repeat.harmonics),
            $crate::opt!("lap_learner.laps", "laps", Real, $crate::options::Bounds::above(0.0, 1e6),
                "Learning time constant, in laps.",
                |c| c.repeat.laps),
            $crate::opt!("lap_learner.lag_s", "s", Real, $crate::options::Bounds::closed(0.0, 100.0),
                "The closed-loop lag the learning gradient assumes.",
                |c| c.repeat.lag_s),
        ]
    };
}

/// The learner's state: the Fourier coefficients and the step count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Repetitive {
    config: RepetitiveConfig,
    ts: Real,
    /// `[a_h, b_h]` per harmonic, inertial axes.
    coeffs: [[Vector3<Real>; 2]; MAX_HARMONICS],
    /// Steps learned so far (the phase is `k Ts`).
    k: u64,
}

impl Repetitive {
    /// A learner for period `ts` with every coefficient zero.
    pub fn new(config: RepetitiveConfig, ts: Real) -> Self {
        Repetitive {
            config,
            ts,
            coeffs: [[Vector3::zeros(); 2]; MAX_HARMONICS],
            k: 0,
        }
    }

    /// The harmonics learned: the configured ones below the Nyquist frequency of `Ts`
    /// (`h < P / (2 Ts)`; a lap shorter than two periods learns none).
    fn harmonics(&self) -> usize {
        let nyquist = real::ceil(self.config.period_s / (2.0 * self.ts)) as usize;
        (self.config.harmonics as usize)
            .min(MAX_HARMONICS)
            .min(nyquist.saturating_sub(1))
    }

    fn omega(&self) -> Real {
        2.0 * real::consts::PI / self.config.period_s
    }

    /// The phase `ω t` of step `k + i` (reduced to one lap so it stays exact for long flights).
    fn phase(&self, i: Real) -> Real {
        let p = self.config.period_s;
        let t = real::fmod(self.k as Real * self.ts, p) + i * self.ts;
        self.omega() * t
    }

    /// The correction and its first two time derivatives at phase `wt`.
    fn correction(&self, wt: Real) -> [Vector3<Real>; 3] {
        let w = self.omega();
        let mut out = [Vector3::zeros(); 3];
        for (h, [a, b]) in self.coeffs.iter().take(self.harmonics()).enumerate() {
            let hw = (h + 1) as Real * w;
            let (s, c) = real::sincos((h + 1) as Real * wt);
            out[0] += a * c + b * s;
            out[1] += (b * c - a * s) * hw;
            out[2] -= (a * c + b * s) * (hw * hw);
        }
        out
    }

    /// Shift the law's window, whose first sample is `offset` steps after now (the delay
    /// compensation runs the law `D` periods ahead): positions, velocities and accelerations
    /// get the correction at their own instants.
    pub fn shift(&self, window: &mut [RefPoint; 3], offset: usize) {
        if !self.config.is_on() {
            return;
        }
        let shifted: [RefPoint; 3] = core::array::from_fn(|i| {
            let [c, dc, ddc] = self.correction(self.phase((offset + i) as Real));
            let p = window[i];
            RefPoint {
                pos: p.pos + c,
                vel: p.vel + dc,
                acc: p.acc + ddc,
                ..p
            }
        });
        // A diverged learner (finite but astronomically large coefficients) must not hand the
        // law a non-finite reference: the window is then left as given.
        if (RefWindow { points: shifted }).is_finite() {
            *window = shifted;
        }
    }

    /// Learn from the position error `e_k = p_k − r_k` (measured position minus the unshifted
    /// reference) and advance the phase by one step. A non-finite error is skipped. The gain
    /// per step `γ Ts` is capped at 1 (a learner asked to converge within a step, `laps` below
    /// `2 Ts / P`, would otherwise overshoot without bound); should the coefficients still
    /// overflow, the learner starts over from zero rather than hand a non-finite reference to
    /// the law.
    pub fn learn(&mut self, err: &Vector3<Real>) {
        if self.config.is_on() && err.iter().all(|v| v.is_finite()) {
            let gamma_ts = crate::math::clamp(
                2.0 * self.ts / (self.config.laps * self.config.period_s),
                0.0,
                1.0,
            );
            let wt = self.phase(-self.config.lag_s / self.ts);
            let n = self.harmonics();
            for (h, [a, b]) in self.coeffs.iter_mut().take(n).enumerate() {
                let (s, c) = real::sincos((h + 1) as Real * wt);
                *a -= err * (gamma_ts * c);
                *b -= err * (gamma_ts * s);
            }
            let finite = self
                .coeffs
                .iter()
                .all(|[a, b]| a.iter().chain(b.iter()).all(|v| v.is_finite()));
            if !finite {
                self.coeffs = [[Vector3::zeros(); 2]; MAX_HARMONICS];
            }
        }
        self.k = self.k.wrapping_add(1);
    }

    /// The correction of the reference sample the last [`Repetitive::learn`] learned at (the
    /// step just taken: `r_k` becomes `r_k + c(t_k)`), m; zero before any step and when off.
    pub fn now(&self) -> Vector3<Real> {
        if !self.config.is_on() || self.k == 0 {
            return Vector3::zeros();
        }
        self.correction(self.phase(-1.0))[0]
    }

    /// The configuration in use.
    pub fn config(&self) -> &RepetitiveConfig {
        &self.config
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A loop that tracks its (shifted) reference with unit gain and a pure lag of `lag`
    /// steps, plus a periodic error of its own: the learner must remove the periodic error at
    /// the rate its time constant says.
    fn fly(lag_steps: usize, laps: Real, assumed_lag_s: Real) -> (Real, Real) {
        let ts = 0.02;
        let period = 3.6;
        let n = (period / ts) as usize;
        let mut rep = Repetitive::new(
            RepetitiveConfig {
                enabled: true,
                period_s: period,
                harmonics: 3,
                laps,
                lag_s: assumed_lag_s,
            },
            ts,
        );
        let w = 2.0 * real::consts::PI / period;
        let mut history = [Vector3::zeros(); 64];
        let (mut first, mut last) = (0.0, 0.0);
        for k in 0..10 * n {
            let t = k as Real * ts;
            // The loop's own error: first and third harmonics, as measured on circle_fast.
            let own = Vector3::new(
                3e-3 * real::cos(w * t + 0.4),
                2e-3 * real::sin(w * t) + 1e-3 * real::cos(3.0 * w * t),
                0.0,
            );
            let mut win = [RefPoint::default(); 3];
            rep.shift(&mut win, 0);
            history[k % 64] = win[0].pos;
            let applied = if k >= lag_steps {
                history[(k - lag_steps) % 64]
            } else {
                Vector3::zeros()
            };
            let e = own + applied;
            rep.learn(&e);
            let lap = k / n;
            if lap == 0 {
                first += e.norm_squared();
            } else if lap == 9 {
                last += e.norm_squared();
            }
        }
        ((first / n as Real).sqrt(), (last / n as Real).sqrt())
    }

    #[test]
    fn the_repeating_error_is_learned_away_lap_by_lap() {
        // With the lag known (5 steps = 0.1 s), one lap's time constant leaves about e^-9
        // (1.2e-4) of the error after nine laps (measured 1.9e-5: the first lap is itself
        // partly learned).
        let (first, last) = fly(5, 1.0, 0.1);
        assert!(first > 1.5e-3, "first lap {first}");
        assert!(last < 2e-4 * first, "first {first} last {last}");
        // Three laps' time constant: about e^-3 (0.05) after nine laps.
        let (first, last) = fly(5, 3.0, 0.1);
        assert!(
            last < 0.1 * first && last > 0.005 * first,
            "first {first} last {last}"
        );
    }

    #[test]
    fn a_wrong_lag_inside_the_phase_margin_still_converges_and_one_beyond_it_does_not() {
        // True lag 0.1 s; assumed 0: the third harmonic (5.2 rad/s) sees 30° of phase error.
        let (first, last) = fly(5, 1.0, 0.0);
        assert!(last < 1e-3 * first, "first {first} last {last}");
        // True lag 0.6 s against an assumed 0: the third harmonic is 180° off, it grows.
        let (first, last) = fly(30, 1.0, 0.0);
        assert!(last > first, "first {first} last {last}");
    }

    #[test]
    fn the_shifted_reference_is_a_consistent_trajectory() {
        let ts = 0.02;
        let mut rep = Repetitive::new(
            RepetitiveConfig {
                enabled: true,
                period_s: 2.0,
                harmonics: 2,
                ..RepetitiveConfig::default()
            },
            ts,
        );
        for k in 0..300 {
            let t = k as Real * ts;
            rep.learn(&Vector3::new(real::sin(3.0 * t), 0.2, real::cos(6.0 * t)));
        }
        let mut w = [RefPoint::default(); 3];
        rep.shift(&mut w, 0);
        // Central differences of the shifted positions against the shifted velocity and
        // acceleration at the middle sample (O(Ts²) for a smooth series).
        let v = (w[2].pos - w[0].pos) / (2.0 * ts);
        let a = (w[2].pos - w[1].pos * 2.0 + w[0].pos) / (ts * ts);
        let ev = (v - w[1].vel).norm() / w[1].vel.norm();
        let ea = (a - w[1].acc).norm() / w[1].acc.norm();
        // The differences' truncation errors at the highest harmonic (2 ω): (2 ω Ts)² / 6 for
        // the velocity, / 12 for the acceleration (measured 2.1e-3 and 1.33e-3).
        let h = (2.0 * real::consts::PI * ts) * (2.0 * real::consts::PI * ts);
        assert!(ev < 1.2 * h / 6.0 && ea < 1.2 * h / 12.0, "{ev:e} {ea:e}");
        assert_eq!(w[1].pos, rep.correction(rep.phase(1.0))[0]);
    }

    #[test]
    fn an_extreme_setting_never_hands_the_law_a_non_finite_reference() {
        // Learning within a thousandth of a lap (gamma Ts capped at 1) against an error that
        // grows with the correction (a loop with the wrong sign): the coefficients overflow,
        // the learner starts over, every window stays finite.
        let ts = 0.02;
        let mut rep = Repetitive::new(
            RepetitiveConfig {
                enabled: true,
                period_s: 3.6,
                laps: 1e-3,
                lag_s: Real::MAX / 1e8,
                ..RepetitiveConfig::default()
            },
            ts,
        );
        let mut e = Vector3::new(1e3, -1e3, 1.0);
        for _ in 0..5000 {
            let mut w = [RefPoint::default(); 3];
            rep.shift(&mut w, 2);
            assert!(w.iter().all(|p| p
                .pos
                .iter()
                .chain(p.vel.iter())
                .chain(p.acc.iter())
                .all(|v| v.is_finite())));
            e = (e + w[0].pos) * 10.0;
            if !e.iter().all(|v| v.is_finite()) {
                e = Vector3::new(1e3, -1e3, 1.0);
            }
            rep.learn(&e);
        }
    }

    #[test]
    fn off_learns_nothing_and_shifts_nothing() {
        let mut rep = Repetitive::new(RepetitiveConfig::default(), 0.02);
        for _ in 0..100 {
            rep.learn(&Vector3::new(1.0, -2.0, 0.5));
        }
        let mut w = [RefPoint::hold(Vector3::new(1.0, 2.0, 3.0), 0.5); 3];
        let before = w;
        rep.shift(&mut w, 1);
        assert_eq!(w, before);
        assert_eq!(rep.now(), Vector3::zeros());
    }
}
