//! What the controller knows about its own actuators, for the options that fly the paper's law
//! on a real vehicle (`neural-smc-vehicle`; the paper assumes the rotors deliver the commanded
//! thrust at once).
//!
//! The believed actuator ([`ActuatorModel`], `[controller.model]`): every rotor's thrust follows
//! its command with a first-order lag `τ`, and a command reaches the motors `D` control periods
//! after the controller sent it (transport delay). With the command `c` held over a period,
//!
//! ```text
//! T(t_k + s) = c + (T_k − c) e^{−s/τ}              (0 ≤ s ≤ Ts)
//! T_{k+1}    = c + (T_k − c) a,        a = e^{−Ts/τ}
//! T̄_k        = c + (T_k − c) β,        β = (τ/Ts)(1 − a)     (the period's mean thrust)
//! ```
//!
//! [`Actuation`] keeps the commands already sent and not yet at the motors and an open-loop
//! estimate of the delivered thrusts `T̂_k` (nothing measures them: at steady state the
//! estimate is exact whatever `τ`, and a wrong `τ` errs only in transients). From them it gives
//!
//! * the mean thrust the motors delivered over the last period ([`Actuation::advance`]): what the
//!   identifier trains on with `train_on_delivered` (the command alone is wrong by the lag);
//! * the mean thrust over each of the next `D` periods, which the commands already in flight fix
//!   ([`Actuation::in_flight_mean`]): the state `D` steps ahead is predicted with them;
//! * the command that moves the delivered thrust towards the law's request once it reaches the
//!   motors ([`Actuation::invert`]): a share of the inverse that makes it arrive by the end of
//!   the period, `c = T̂ + g (T* − T̂)`, `g = 1 + share (1/(1 − a) − 1)` (3.0 at `share = 1`,
//!   `τ = 0.05 s`, `Ts = 0.02 s`). Not the inverse that makes the period's *mean* the request,
//!   `1/(1 − β)` = 5.7: it leaves the believed thrust a mode at `−0.88` that rings, and it
//!   amplifies whatever noise the request carries.

use crate::real::{self, Real};

use crate::state::Thrusts;

/// The longest transport delay the controller can model, control periods (the simulator's
/// own limit is the same).
pub const MAX_DELAY_STEPS: usize = 32;

/// The largest weight the start of [`Actuation::replay`] may keep for the replay to be used
/// ([`Actuation::replay_forgets`]): 5 %, which every scenario flown at 20 ms meets (the
/// slowest candidate lag, 1.7 x 0.09 s, keeps 1.7 %).
pub const REPLAY_FORGETS: Real = 0.05;

/// What the controller believes about its actuators (`[controller.model]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorModel {
    /// Per-rotor first-order time constant, s (0: the thrust follows the command at once).
    pub time_constant_s: Real,
    /// Control periods between the controller's output and the motors (at most
    /// [`MAX_DELAY_STEPS`]).
    pub delay_steps: usize,
}

impl Default for ActuatorModel {
    /// The paper's ideal actuator: no lag, no delay.
    fn default() -> Self {
        ActuatorModel {
            time_constant_s: 0.0,
            delay_steps: 0,
        }
    }
}

impl ActuatorModel {
    /// `(a, β)` of the lag at period `ts`: the per-period decay and the mean's weight on the
    /// start value (both 0 without a lag).
    pub fn lag(&self, ts: Real) -> (Real, Real) {
        let tau = self.time_constant_s;
        if !(tau > 0.0 && tau.is_finite() && ts > 0.0) {
            return (0.0, 0.0);
        }
        let a = real::exp(-ts / tau);
        (a, tau / ts * (1.0 - a))
    }

    /// The modelled delay, capped at [`MAX_DELAY_STEPS`].
    pub fn delay(&self) -> usize {
        self.delay_steps.min(MAX_DELAY_STEPS)
    }
}

/// The controller's record of its actuators: the commands sent and not yet delivered, and the
/// estimated delivered thrusts (see the module docs).
#[derive(Clone, Copy, Debug)]
pub struct Actuation {
    a: Real,
    beta: Real,
    delay: usize,
    /// The last `MAX_DELAY_STEPS + 1` commands sent, a ring with the newest at `newest`:
    /// `u_{k−1−j}` at `newest − j` after [`Actuation::advance`] at step `k` (the believed
    /// delay reads `j ≤ D`; [`Actuation::replay`] reads them all).
    sent: [Thrusts; RING],
    newest: usize,
    /// `T̂_k`, the estimated delivered thrusts at the current step.
    delivered: Thrusts,
}

const RING: usize = MAX_DELAY_STEPS + 1;

impl Actuation {
    /// A record at rest: every rotor delivering and commanded `start` (the hover thrust), for a
    /// control period `ts`.
    pub fn new(model: &ActuatorModel, ts: Real, start: Thrusts) -> Self {
        let (a, beta) = model.lag(ts);
        Actuation {
            a,
            beta,
            delay: model.delay(),
            sent: [start; RING],
            newest: 0,
            delivered: start,
        }
    }

    /// The modelled delay, control periods.
    pub fn delay(&self) -> usize {
        self.delay
    }

    /// The estimated delivered thrusts at the current step, `T̂_k`.
    pub fn delivered(&self) -> Thrusts {
        self.delivered
    }

    /// `u_{k−1−j}`, `j ≤ MAX_DELAY_STEPS` (after [`Actuation::advance`] at step `k`).
    fn ago(&self, j: usize) -> Thrusts {
        self.sent[(self.newest + RING - j.min(MAX_DELAY_STEPS)) % RING]
    }

    /// Start of step `k`: record `applied`, the command sent over the last period (`u_{k−1}`),
    /// and move the delivered estimate from `t_{k−1}` to `t_k` under the command the motors had
    /// then (`u_{k−1−D}`). Returns the mean delivered thrust over `[t_{k−1}, t_k)`.
    pub fn advance(&mut self, applied: &Thrusts) -> Thrusts {
        self.newest = (self.newest + 1) % RING;
        self.sent[self.newest] = *applied;
        let c = self.ago(self.delay);
        let mean = self.mean(&self.delivered, &c);
        self.delivered = self.end(&self.delivered, &c);
        mean
    }

    /// The command the motors receive over `[t_{k+j}, t_{k+j+1})`, for `j < D` (already sent).
    fn in_flight(&self, j: usize) -> Thrusts {
        // u_{k+j−D} = u_{k−1−(D−1−j)}.
        self.ago(self.delay - 1 - j)
    }

    /// The delivered thrust at `t_{k+D}` and, through `each(j, mean_j)`, the mean delivered
    /// thrust over each period `[t_{k+j}, t_{k+j+1})`, `j < D`, under the commands in flight.
    pub fn in_flight_mean(&self, mut each: impl FnMut(usize, &Thrusts)) -> Thrusts {
        let mut t = self.delivered;
        for j in 0..self.delay {
            let c = self.in_flight(j);
            each(j, &self.mean(&t, &c));
            t = self.end(&t, &c);
        }
        t
    }

    /// The command that moves the delivered thrust from `start` (at `t_{k+D}`, when the command
    /// reaches the motors) towards `target`: `c = start + g (target − start)` with
    /// `g = 1 + share (1/(1 − a) − 1)`. `share = 1` makes the delivered thrust reach the target
    /// by the end of the period (the period's mean then covers `(1 − β)/(1 − a)` of the step:
    /// 53 % at `τ = 0.05 s`); `share = 0` commands the target itself (no inversion). Gains up
    /// to the mean-matching `1/(1 − β)` are not offered: they leave the believed thrust an
    /// internal mode `1 − (1 − a)/(1 − β)` (−0.88 at `τ = 0.05 s`) that rings.
    pub fn invert(&self, target: &Thrusts, start: &Thrusts, share: Real) -> Thrusts {
        if self.a <= 0.0 {
            return *target;
        }
        let share = crate::math::clamp(share, 0.0, 1.0);
        let gain = 1.0 + share * (1.0 / (1.0 - self.a) - 1.0);
        Thrusts(core::array::from_fn(|i| {
            start.0[i] + (target.0[i] - start.0[i]) * gain
        }))
    }

    /// Under another `model` at period `ts`, from the commands kept: the mean delivered
    /// thrust over `[t_{k−1}, t_k)` and the delivered thrust at `t_k`. The lag starts from the
    /// oldest command kept that the model has delivered, as if held before (off by
    /// `a^{MAX_DELAY_STEPS − D}` of how much the commands changed since).
    pub fn replay(&self, model: &ActuatorModel, ts: Real) -> (Thrusts, Thrusts) {
        let [r] = self.replay_lags(model.delay(), &[model.lag(ts)]);
        r
    }

    /// [`Actuation::replay`] of `K` models that share the delay `d`, given their lags
    /// `(a, β)` ([`ActuatorModel::lag`]), in one pass over the commands kept: each command is
    /// read once for all of them, and each model's arithmetic is its replay's, in the same
    /// order (the same bits).
    pub fn replay_lags<const K: usize>(
        &self,
        d: usize,
        lags: &[(Real, Real); K],
    ) -> [(Thrusts, Thrusts); K] {
        let d = d.min(MAX_DELAY_STEPS);
        // T_{k−i} = end(T_{k−i−1}, u_{k−1−D−i}), from T ≈ u_{k−1−MAX} at t_{k−MAX+D}: the
        // commands u_{k−1−j}, j = MAX − 1 down to D + 1, oldest first. In the ring they are
        // the `MAX − 1 − D` slots after the oldest (`newest + 1`, holding `j = MAX`),
        // wrapping at its end: two runs of slots, read without an index computation each.
        // (The factors are passed, not a copy of `self` with them: that would copy the ring
        // of commands, 1 kB, for every model every step.)
        let mut t = [self.ago(MAX_DELAY_STEPS); K];
        let oldest = (self.newest + 1) % RING;
        let count = (MAX_DELAY_STEPS - 1).saturating_sub(d);
        let first = &self.sent[(oldest + 1).min(RING)..];
        let first = &first[..count.min(first.len())];
        let second = &self.sent[..count - first.len()];
        for c in first.iter().chain(second) {
            for (tk, (a, _)) in t.iter_mut().zip(lags) {
                *tk = lag_step(*a, tk, c);
            }
        }
        let c = self.ago(d);
        core::array::from_fn(|k| {
            let (a, beta) = lags[k];
            (lag_step(beta, &t[k], &c), lag_step(a, &t[k], &c))
        })
    }

    /// True when [`Actuation::replay`] forgets its start under `model` at period `ts`: the
    /// start's weight `a^{MAX_DELAY_STEPS − D − 1}` is at most `REPLAY_FORGETS`. At a short
    /// period the commands kept span too little of a long lag (at 2 ms, 0.064 s of a 0.072 s
    /// lag: the start keeps 42 % of its weight) and a candidate's own record
    /// ([`Actuation::track`]) is followed instead.
    pub fn replay_forgets(model: &ActuatorModel, ts: Real) -> bool {
        Actuation::forgets(model.lag(ts).0, model.delay())
    }

    /// [`Actuation::replay_forgets`] of a model with the per-period decay `a`
    /// ([`ActuatorModel::lag`]) and the delay `d`.
    ///
    /// The decision is `pow(a, n) <= REPLAY_FORGETS`'s. `a^n` by repeated squaring (at most
    /// nine products for `n <= 31`) is within `2 n ε` of it (relative; a few 1e-6 in single
    /// precision) and `pow` within an ulp, so where the product is further than 1e-4 from the
    /// bound it decides the same and `pow` (several times the products' cost, nine times a
    /// step in [`super::ActuatorId::update`]) is called only near the bound.
    pub fn forgets(a: Real, d: usize) -> bool {
        let n = MAX_DELAY_STEPS.saturating_sub(d + 1);
        let (mut product, mut square, mut e): (Real, Real, usize) = (1.0, a, n);
        while e > 0 {
            if e & 1 == 1 {
                product *= square;
            }
            square *= square;
            e >>= 1;
        }
        if product.is_finite() {
            if product < REPLAY_FORGETS * (1.0 - 1e-4) {
                return true;
            }
            if product > REPLAY_FORGETS * (1.0 + 1e-4) {
                return false;
            }
        }
        real::pow(a, n as Real) <= REPLAY_FORGETS
    }

    /// One period of `model`'s own record of the delivered thrust: from `t` at `t_{k−1}` under
    /// the command that reached the motors over `[t_{k−1}, t_k)` (after
    /// [`Actuation::advance`] at step `k`), the mean over that period and the thrust at `t_k`
    /// (what [`Actuation::replay`] approximates from the commands kept).
    pub fn track(&self, model: &ActuatorModel, ts: Real, t: &Thrusts) -> (Thrusts, Thrusts) {
        let (a, beta) = model.lag(ts);
        let c = self.ago(model.delay());
        (lag_step(beta, t, &c), lag_step(a, t, &c))
    }

    /// Believe `model` (at period `ts`) from now on, continuing from the delivered thrust at
    /// `t_k` it gives ([`Actuation::replay`]).
    pub fn retune(&mut self, model: &ActuatorModel, ts: Real) {
        let (_, now) = self.replay(model, ts);
        self.retune_at(model, ts, now);
    }

    /// Believe `model` (at period `ts`) from now on, with the delivered thrust `now` at `t_k`.
    pub fn retune_at(&mut self, model: &ActuatorModel, ts: Real, now: Thrusts) {
        let (a, beta) = model.lag(ts);
        self.a = a;
        self.beta = beta;
        self.delay = model.delay();
        self.delivered = now;
    }

    /// The mean delivered thrust over a period that starts at `t` under command `c`.
    pub fn mean(&self, t: &Thrusts, c: &Thrusts) -> Thrusts {
        lag_step(self.beta, t, c)
    }

    /// The delivered thrust at the end of a period that starts at `t` under command `c`.
    pub fn end(&self, t: &Thrusts, c: &Thrusts) -> Thrusts {
        lag_step(self.a, t, c)
    }
}

/// `c + (t − c) f` per rotor: the first-order lag from `t` under command `c`, with `f = a`
/// (the end of the period) or `f = β` (its mean).
///
/// Written out per rotor and inlined: [`Actuation::replay`] runs it 31 times per candidate
/// model every step, and `array::from_fn`'s closure is not inlined under `-Os` (the flight
/// build's profile). The same operations in the same order.
#[inline(always)]
fn lag_step(f: Real, t: &Thrusts, c: &Thrusts) -> Thrusts {
    let (t, c) = (&t.0, &c.0);
    Thrusts([
        c[0] + (t[0] - c[0]) * f,
        c[1] + (t[1] - c[1]) * f,
        c[2] + (t[2] - c[2]) * f,
        c[3] + (t[3] - c[3]) * f,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::Wide;

    fn model(tau: Real, d: usize) -> ActuatorModel {
        ActuatorModel {
            time_constant_s: tau,
            delay_steps: d,
        }
    }

    #[test]
    // `beta as Wide` is the identity in the f64 build, a widening in the other.
    #[allow(clippy::unnecessary_cast)]
    fn the_lag_matches_its_exact_solution() {
        // a = e^{-0.4}, beta = 2.5 (1 - e^{-0.4}): the mean of c + (T0 - c) e^{-s/tau} over Ts.
        let (a, beta) = model(0.05, 0).lag(0.02);
        assert!((a - (-0.4 as Real).exp()).abs() < 1e-15);
        // The midpoint rule's mean in double precision in both builds: summed in f32, its 1e5
        // terms would carry 2.3e-5 of rounding.
        let n = 100_000;
        let mean: Wide = (0..n)
            .map(|i| (-(i as Wide + 0.5) / n as Wide * 0.02 / 0.05).exp())
            .sum::<Wide>()
            / n as Wide;
        // f32: 3.0e-8 measured (half an ulp of beta's 0.82).
        let e = (beta as Wide - mean).abs() as Real;
        assert!(e < crate::real::ulps(1e-9, 1.0), "{beta} vs {mean}");
        assert_eq!(model(0.0, 0).lag(0.02), (0.0, 0.0));
    }

    #[test]
    fn commands_reach_the_motors_after_the_delay() {
        // D = 2, no lag: the delivered estimate is the command sent two periods before.
        let mut act = Actuation::new(&model(0.0, 2), 0.02, Thrusts::uniform(3.5));
        let u = |k: usize| Thrusts::uniform(k as Real);
        for k in 1..10 {
            // Step k: the command of step k-1 was sent.
            let mean = act.advance(&u(k - 1));
            let expect = if k >= 3 { (k - 3) as Real } else { 3.5 };
            assert_eq!(mean, Thrusts::uniform(expect), "k = {k}");
            // In flight over [k, k+2): u_{k-2}, u_{k-1}.
            let mut seen = [0.0; 2];
            let end = act.in_flight_mean(|j, m| seen[j] = m.0[0]);
            let first = if k >= 2 { (k - 2) as Real } else { 3.5 };
            assert_eq!(seen, [first, (k - 1) as Real], "k = {k}");
            assert_eq!(end, u(k - 1));
        }
    }

    /// The replay as the recurrence it is, one `ago` a command: what `replay_lags` must equal.
    fn replay_by_index(act: &Actuation, a: Real, beta: Real, d: usize) -> (Thrusts, Thrusts) {
        let mut t = act.ago(MAX_DELAY_STEPS);
        for i in (1..MAX_DELAY_STEPS - d).rev() {
            t = lag_step(a, &t, &act.ago(d + i));
        }
        let c = act.ago(d);
        (lag_step(beta, &t, &c), lag_step(a, &t, &c))
    }

    #[test]
    fn a_joint_replay_is_each_models_replay_bit_for_bit_at_every_ring_position() {
        let models = [model(0.03, 0), model(0.05, 0), model(0.085, 0)];
        let lags = models.map(|m| m.lag(0.02));
        let mut act = Actuation::new(&model(0.05, 1), 0.02, Thrusts::uniform(3.5));
        let mut x: u64 = 11;
        // Two turns of the ring and a few: every start position and both runs of slots.
        for _ in 0..(2 * RING + 5) {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = Thrusts(core::array::from_fn(|i| {
                3.0 + ((x >> (8 * i + 11)) & 0xff) as Real / 256.0
            }));
            act.advance(&u);
            for d in 0..=MAX_DELAY_STEPS {
                let joint = act.replay_lags(d, &lags);
                for (k, (a, beta)) in lags.iter().enumerate() {
                    assert_eq!(
                        joint[k],
                        replay_by_index(&act, *a, *beta, d),
                        "d = {d}, k = {k}"
                    );
                }
                let m = ActuatorModel {
                    delay_steps: d,
                    ..models[1]
                };
                assert_eq!(act.replay(&m, 0.02), joint[1]);
            }
        }
    }

    #[test]
    fn forgetting_is_decided_as_pow_decides_it() {
        for d in 0..=MAX_DELAY_STEPS + 1 {
            let n = MAX_DELAY_STEPS.saturating_sub(d + 1);
            // Decays about the bound's n-th root (the products' margin) and across [0, 1].
            let root = if n > 0 {
                real::pow(REPLAY_FORGETS, 1.0 / n as Real)
            } else {
                0.5
            };
            let near = (-50..=50).map(|i| root * (1.0 + i as Real * 1e-6));
            let wide = (0..=100).map(|i| i as Real / 100.0);
            for a in near.chain(wide) {
                let exact = real::pow(a, n as Real) <= REPLAY_FORGETS;
                assert_eq!(Actuation::forgets(a, d), exact, "a = {a}, d = {d}");
            }
        }
    }

    #[test]
    fn the_inverse_brings_the_delivered_thrust_to_the_target() {
        let act = Actuation::new(&model(0.05, 0), 0.02, Thrusts::uniform(3.5));
        let start = Thrusts([3.0, 3.5, 4.0, 2.0]);
        let target = Thrusts([3.2, 3.1, 4.4, 2.0]);
        // Half the inverse: g = 1 + 0.5 (1/(1 - a) - 1), a = e^{-0.4}.
        let g = 1.0 + 0.5 * (1.0 / (1.0 - (-0.4 as Real).exp()) - 1.0);
        let c = act.invert(&target, &start, 0.5);
        for i in 0..4 {
            assert!((c.0[i] - (start.0[i] + g * (target.0[i] - start.0[i]))).abs() < 1e-12);
        }
        // No inversion at share 0; at share 1 the end value is the target.
        assert_eq!(act.invert(&target, &start, 0.0), target);
        let c = act.invert(&target, &start, 1.0);
        let end = act.end(&start, &c);
        for i in 0..4 {
            assert!((end.0[i] - target.0[i]).abs() < 1e-12);
        }
    }
}
