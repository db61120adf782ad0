//! On-line identification of the actuators (vehicle option `actuator_id`): which first-order
//! lag `τ` and transport delay `D` the motors really have, chosen among a few candidates
//! around the believed [`ActuatorModel`] by how well each explains the measured body rates.
//!
//! The compensation of [`super::Actuation`] (delay prediction, lag inversion, training on the
//! delivered thrust) is only as good as the model it believes. Believing a lag 40 % short and
//! no delay when the motors have one period (`τ = 0.03 s, D = 0` for `0.05 s, 1`) the law
//! under-compensates by two periods of phase and loses the vehicle; believing a lag 40 % long
//! over-inverts it and the thrusts ring at 0.5-0.9 N per step. The controller sees how the
//! motors answer: the rate neurons are affine in the moments (Table I: `ω_k = f_2(x_{k−1}) +
//! B_2 M(T̄_{k−1})`, `T̄` the thrust delivered over the period), so over one period the
//! measured change of the body rates, less the slowly varying unmodelled part `b_k` (the
//! residual of the model in use, low-passed over `BIAS_TAU_S`), is `B_2 M` of what the motors
//! delivered. Each candidate model `m` predicts that delivered thrust `T̄^m_{k−1}` from the
//! commands in flight, and
//!
//! ```text
//! J^m_k = J^m_{k−1} + α (|ω_k − ω_{k−1} − b_k − B_2 M(T̄^m_{k−1})|² − J^m_{k−1}),
//! α = Ts / window_s
//! ```
//!
//! is an exponentially forgotten mean square residual (the common part — gyro noise, the
//! drift's own change — adds the same to every candidate in the mean). Scoring the
//! identifier's one-step prediction error instead was tried and dropped: its random initial
//! rate weights swamp the difference between the candidates for seconds
//! (`docs/src/design/actuator-id.md`). After a quarter of the window (`FIRST_CHOICE`, 0.5 s at the
//! default 2 s) the model with the least `J` becomes the belief when it beats the current one by
//! [`SWITCH_MARGIN`] and by [`SWITCH_FLOOR`] in absolute terms; its delivered-thrust estimate is
//! handed to [`super::Actuation`], so the compensation continues from where that model puts the
//! motors.
//!
//! Candidates: the delays `D_b − 1, D_b, D_b + 1` (within `0..=MAX_DELAY_STEPS`) times the
//! time constants `τ_b / r, τ_b, τ_b r` (`r = tau_ratio`; a belief of no lag gives no lag
//! candidates but itself). A candidate's delivered thrust is replayed from the commands
//! already kept for the delay (the last `MAX_DELAY_STEPS + 1`), started at the oldest one held,
//! while that start is forgotten for every candidate (its weight `a^{31 − D}` at most
//! `REPLAY_FORGETS`, 5 %: at 20 ms a lag of `τ ≤ 0.2 s`, `D ≤ 1`). At a short period the
//! commands kept span too little of the lag (at 2 ms, 0.064 s of a 0.072 s lag keeps 42 % of
//! the start, and a replay from there favours the shortest candidate lag: on the `crazyflie`
//! at 500 Hz it would switch the true belief to `τ / 1.7`); each candidate then follows its own
//! delivered thrust period by period ([`Actuation::track`]), one way for all of them so that
//! their costs differ by their models only. What it does not do: identify a model outside
//! that grid, a lag that differs between rotors, or a delay that is not a whole number of periods (the nearest
//! candidate explains it best).

use crate::real::Real;

use super::vehicle::{Actuation, ActuatorModel, MAX_DELAY_STEPS};
use crate::mixer::mix;
use crate::params::Params;
use crate::state::Thrusts;

use nalgebra::Vector3;

/// Candidates: 3 delays × 3 time constants, the believed model in the middle.
pub const CANDIDATES: usize = 9;
const BELIEVED: usize = 4;

/// A candidate must explain the rates this much better (relative mean square residual) than
/// the current belief to replace it. Without excitation the costs are the common floor and
/// tie within a few per cent: at 2 % the smooth, noise-free `circle_fast` switched to a
/// period of delay it does not have twice (each time for one step, doubling its mean thrust
/// step). A wrong belief costs 10x the true model's within a second (module docs).
pub const SWITCH_MARGIN: Real = 0.2;

/// A candidate must also explain the rates better by this much in absolute terms, (rad/s)²
/// per step (1 mrad/s RMS): in a quiet, noise-free flight every cost is a few 1e-8 and their
/// ratios are noise of the identifier's own error (on the ideal `rossler` a relative test
/// alone switched to a period of delay that is not there at 194 s and at 368 s, 0.18 N
/// thrust jumps). A wrong model on the real vehicle costs about 1e-4 more (a 0.1 N thrust
/// change one period off is 0.013 rad/s per step), the gyro's noise adds 6e-5 to every
/// candidate.
pub const SWITCH_FLOOR: Real = 1e-6;

/// Share of the window after which the first choice is made: the costs of a wrong belief
/// separate within a few tenths of a second, and it can lose the vehicle in 1.5 s.
pub const FIRST_CHOICE: Real = 0.25;

/// Time constant of the unmodelled-moment estimate the residuals are taken about, s.
pub const BIAS_TAU_S: Real = 0.2;

/// The option `actuator_id` of [`super::NeuralSmcConfig`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorIdConfig {
    /// Identify the actuators on-line (needs a vehicle option on to act).
    pub enabled: bool,
    /// Ratio `r > 1` between neighbouring candidate time constants (`τ_b / r, τ_b, τ_b r`).
    pub tau_ratio: Real,
    /// Forgetting window of the candidates' costs, s; the belief is kept for a quarter of it
    /// (`FIRST_CHOICE`) before the first choice.
    pub window_s: Real,
}

impl Default for ActuatorIdConfig {
    /// Off, with the values `neural-smc-vehicle` uses when on.
    fn default() -> Self {
        ActuatorIdConfig {
            enabled: false,
            tau_ratio: 1.7,
            window_s: 2.0,
        }
    }
}

impl ActuatorIdConfig {
    /// Candidate `m`'s model around the belief `base` (index 4 is `base` itself).
    pub fn candidate(&self, base: &ActuatorModel, m: usize) -> ActuatorModel {
        let d = base.delay() as i64 + (m / 3) as i64 - 1;
        let r = if self.tau_ratio.is_finite() && self.tau_ratio >= 1.0 {
            self.tau_ratio
        } else {
            1.0
        };
        let scale = match m % 3 {
            0 => 1.0 / r,
            1 => 1.0,
            _ => r,
        };
        ActuatorModel {
            time_constant_s: base.time_constant_s * scale,
            delay_steps: d.clamp(0, MAX_DELAY_STEPS as i64) as usize,
        }
    }
}

/// The candidates' costs, their delivered thrusts and the one chosen (see the module docs):
/// the costs and the moment estimate are kept in `f32` (they are compared with each other and averaged
/// over a window; seven digits are plenty), to fit the C context's bound.
#[derive(Clone, Copy, Debug)]
pub struct ActuatorId {
    /// `J^m`, (rad/s)² per step.
    cost: [f32; CANDIDATES],
    /// The slowly varying part of `Δω − B_2 M` (unmodelled moments), rad/s per step.
    bias: [f32; 3],
    steps: u32,
    chosen: u8,
    /// Each candidate's delivered thrust at `t_k`, followed period by period
    /// ([`Actuation::track`]) where the replay does not forget its start
    /// ([`Actuation::replay_forgets`]); unused otherwise.
    delivered: [Thrusts; CANDIDATES],
}

impl Default for ActuatorId {
    fn default() -> Self {
        ActuatorId {
            cost: [0.0; CANDIDATES],
            bias: [0.0; 3],
            steps: 0,
            chosen: BELIEVED as u8,
            delivered: [Thrusts::default(); CANDIDATES],
        }
    }
}

impl ActuatorId {
    /// The index of the model in use (`4`: the belief).
    pub fn chosen(&self) -> usize {
        self.chosen as usize
    }

    /// The candidates' mean square rate residuals, (rad/s)².
    pub fn costs(&self) -> [Real; CANDIDATES] {
        self.cost.map(Real::from)
    }

    /// One step, after [`Actuation::advance`] recorded `u_{k−1}`: score every candidate on the
    /// measured rate change `rates − prev_rates` (`ω_k − ω_{k−1}`; `b2` the rate neurons'
    /// input gain, Table I), and switch `act` to the best when it is better by
    /// `SWITCH_MARGIN` (20 %) and `SWITCH_FLOOR`. Returns true when it switched.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        cfg: &ActuatorIdConfig,
        base: &ActuatorModel,
        p: &Params,
        act: &mut Actuation,
        prev_rates: &Vector3<Real>,
        rates: &Vector3<Real>,
        b2: &Vector3<Real>,
    ) -> bool {
        let bias = Vector3::from(self.bias.map(Real::from));
        let dw = rates - prev_rates - bias;
        if !dw.iter().all(|v| v.is_finite()) {
            return false;
        }
        let alpha = if cfg.window_s > 0.0 {
            crate::math::clamp(p.ts / cfg.window_s, 0.0, 1.0)
        } else {
            1.0
        };
        let chosen = self.chosen as usize;
        // One way of estimating the delivered thrust for every candidate, so that their costs
        // differ by their models only: the replay while it forgets its start for all of them,
        // each candidate's own record otherwise (started from the replay).
        // The candidates' lags depend on their time constant only (`m % 3`), their delays on
        // `m / 3`: three lags, and the replay of each delay's three candidates in one pass.
        let lags: [(Real, Real); 3] = core::array::from_fn(|k| cfg.candidate(base, k).lag(p.ts));
        let delays: [usize; 3] = core::array::from_fn(|g| cfg.candidate(base, 3 * g).delay());
        let replay = (0..CANDIDATES).all(|m| Actuation::forgets(lags[m % 3].0, delays[m / 3]));
        let mut group = [(Thrusts::default(), Thrusts::default()); 3];
        let mut r_chosen = Vector3::zeros();
        for m in 0..CANDIDATES {
            // A delay's three candidates replayed together (kept for one group at a time: a
            // flight controller's stack).
            let (g, k) = (m / 3, m % 3);
            if k == 0 && replay {
                group = act.replay_lags(delays[g], &lags);
            }
            let mean = if replay {
                group[k].0
            } else {
                let model = cfg.candidate(base, m);
                let (mean, now) = if self.steps == 0 {
                    act.replay(&model, p.ts)
                } else {
                    act.track(&model, p.ts, &self.delivered[m])
                };
                self.delivered[m] = now;
                mean
            };
            let r = dw - b2.component_mul(&mix(p, &mean).moments());
            if m == chosen {
                r_chosen = r;
            }
            let j = r.norm_squared();
            if j.is_finite() {
                let c = Real::from(self.cost[m]);
                self.cost[m] = (c + alpha * (j - c)) as f32;
            }
        }
        // The unmodelled moments, followed over BIAS_TAU_S on the residual of the model in use.
        let ab = crate::math::clamp(p.ts / BIAS_TAU_S, 0.0, 1.0);
        if r_chosen.iter().all(|v| v.is_finite()) {
            let b = bias + r_chosen * ab;
            self.bias = [b.x as f32, b.y as f32, b.z as f32];
        }
        self.steps = self.steps.saturating_add(1);
        if (self.steps as Real) * alpha < FIRST_CHOICE {
            return false;
        }
        // Ties (duplicate candidates when the delay or the lag is zero) go to the model in use,
        // then to the belief.
        let mut best = chosen;
        for m in core::iter::once(BELIEVED).chain(0..CANDIDATES) {
            if self.cost[m] < self.cost[best] {
                best = m;
            }
        }
        let (jb, jc) = (Real::from(self.cost[best]), Real::from(self.cost[chosen]));
        if best == chosen || jb >= (1.0 - SWITCH_MARGIN) * jc || jc - jb < SWITCH_FLOOR {
            return false;
        }
        self.chosen = best as u8;
        if replay {
            act.retune(&cfg.candidate(base, best), p.ts);
        } else {
            act.retune_at(&cfg.candidate(base, best), p.ts, self.delivered[best]);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::QBALL_X4;
    use crate::state::Thrusts;

    fn model(tau: Real, d: usize) -> ActuatorModel {
        ActuatorModel {
            time_constant_s: tau,
            delay_steps: d,
        }
    }

    /// Commands that change every 3 periods by up to ±0.5 N per rotor about hover
    /// (a fixed linear congruential sequence), and a small deterministic rate noise.
    struct Excitation(u64);
    impl Excitation {
        fn next(&mut self) -> Real {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as Real / (1u64 << 53) as Real - 0.5
        }
    }

    /// Fly a synthetic rate plant with actuators `truth` for `steps` periods while the
    /// identifier starts from `belief`; returns the identifier, the controller's record and
    /// the plant's.
    fn identify(
        truth: ActuatorModel,
        belief: ActuatorModel,
        steps: usize,
    ) -> (ActuatorId, Actuation, Actuation) {
        identify_at(QBALL_X4.ts, truth, belief, steps)
    }

    /// [`identify`] at the control period `ts`.
    fn identify_at(
        ts: Real,
        truth: ActuatorModel,
        belief: ActuatorModel,
        steps: usize,
    ) -> (ActuatorId, Actuation, Actuation) {
        let p = Params { ts, ..QBALL_X4 };
        let hover = Thrusts::uniform(p.hover_thrust_per_rotor());
        let cfg = ActuatorIdConfig {
            enabled: true,
            ..ActuatorIdConfig::default()
        };
        let b2 = Vector3::new(0.4, 0.4, 0.2);
        let bias = Vector3::new(0.01, -0.02, 0.005);
        let mut plant = Actuation::new(&truth, p.ts, hover);
        let mut act = Actuation::new(&belief, p.ts, hover);
        let mut id = ActuatorId::default();
        let mut ex = Excitation(7);
        let mut u = hover;
        let mut w = Vector3::zeros();
        for k in 0..steps {
            let mean = plant.advance(&u);
            let w_next = w
                + b2.component_mul(&mix(&p, &mean).moments())
                + bias
                + Vector3::new(ex.next(), ex.next(), ex.next()) * 0.01;
            act.advance(&u);
            id.update(&cfg, &belief, &p, &mut act, &w, &w_next, &b2);
            w = w_next;
            if k % 3 == 0 {
                u = Thrusts(core::array::from_fn(|i| hover.0[i] + ex.next()));
            }
        }
        (id, act, plant)
    }

    #[test]
    fn a_replay_of_the_believed_model_is_its_own_estimate() {
        let (_, act, _) = identify(model(0.05, 1), model(0.05, 1), 200);
        let (_, now) = act.replay(&model(0.05, 1), QBALL_X4.ts);
        for i in 0..4 {
            assert!(
                (now.0[i] - act.delivered().0[i]).abs() < 1e-5,
                "{now:?} vs {:?}",
                act.delivered()
            );
        }
    }

    #[test]
    fn the_true_model_replaces_a_wrong_belief_and_a_true_belief_stays() {
        // Truth (0.051 s, 1 period) = candidate 8 around the belief (0.03 s, no delay).
        let (id, act, plant) = identify(model(0.051, 1), model(0.03, 0), 150);
        assert_eq!(id.chosen(), 8, "{:?}", id.costs());
        assert_eq!(act.delay(), 1);
        for i in 0..4 {
            assert!((act.delivered().0[i] - plant.delivered().0[i]).abs() < 1e-5);
        }
        let (id, act, _) = identify(model(0.05, 1), model(0.05, 1), 500);
        assert_eq!(id.chosen(), BELIEVED, "{:?}", id.costs());
        assert_eq!(act.delay(), 1);
    }

    #[test]
    fn at_a_short_period_a_true_belief_of_a_long_lag_stays_and_a_wrong_one_is_replaced() {
        // At 2 ms the 32 commands kept span 0.064 s of a 0.072 s lag: a replay from the oldest
        // kept command keeps 42 % of its start and favours the shortest lag (τ / 1.7).
        let ts = 0.002;
        let truth = model(0.072, 0);
        assert!(!Actuation::replay_forgets(&truth, ts));
        let (id, act, plant) = identify_at(ts, truth, truth, 2500);
        assert_eq!(id.chosen(), BELIEVED, "{:?}", id.costs());
        for i in 0..4 {
            assert!((act.delivered().0[i] - plant.delivered().0[i]).abs() < 1e-9);
        }
        // Truth 0.072 s = the candidate 1.7 τ, no delay, around a belief of 0.0424 s.
        let belief = model(0.072 / 1.7, 0);
        let (id, act, plant) = identify_at(ts, truth, belief, 2500);
        let chosen = ActuatorIdConfig::default().candidate(&belief, id.chosen());
        assert!(
            (chosen.time_constant_s - 0.072).abs() < 1e-12,
            "{:?}",
            id.costs()
        );
        assert_eq!(chosen.delay_steps, 0);
        for i in 0..4 {
            assert!((act.delivered().0[i] - plant.delivered().0[i]).abs() < 1e-9);
        }
    }
}
