//! What the controller believes about its actuators, and the predictor built on that belief:
//! the commands still in flight, the thrust the rotors deliver now, and the state the vehicle
//! will be in when the command computed now reaches the motors.
//!
//! # The belief
//!
//! [`ActuatorBelief`] is the controller's model of the path from its output to the rotors (what
//! a scenario's `[controller.model]` tells it; the truth plant may differ): a transport delay of
//! `delay_steps` whole periods, then a per-rotor first-order lag
//! `tau T' = c - T` with `tau = time_constant_s` (0: the rotors follow at once). For a command
//! `c` held over one period from delivered thrust `T0` the lag gives, exactly,
//!
//! * `T(t) = c + (T0 - c) e^{-t/tau}`,
//! * at the end of the period `T1 = c + (T0 - c) a`, `a = e^{-Ts/tau}`.
//!
//! # The predictor
//!
//! A command computed at `t_k` reaches the motors at `t_{k+D}` (`D = delay_steps`); the `D`
//! commands issued before it are already on their way and cannot be changed. [`InFlight`] keeps
//! them (a fixed ring, no heap) with the delivered thrust its model says the rotors have now.
//! [`InFlight::predict`] rolls the nominal rigid body of eq. (4) (no drag, no wind: the integral
//! action takes care of what the model lacks) forward over those `D` periods with the thrusts the
//! lag model delivers, plus a constant inertial force `disturbance` (the controller passes its
//! integrator: what it has learnt the model lacks, see below), RK4 with [`PREDICT_SUBSTEPS`]
//! sub-steps a period, and returns the state at
//! `t_{k+D}` together with the delivered thrusts then: the law is evaluated there, and the lag
//! compensation starts from those thrusts. With `D = 0` the prediction is the measured state
//! itself (no arithmetic at all), so a controller with no delay belief flies on its measurement.
//!
//! Why the disturbance: at hover with a model mass `m_model` and a true mass `m`, the delivered
//! thrust settles at `m g` and the integrator at `xi = (m_model - m) g e3`. Without `xi` the
//! model predicts an acceleration `g (m / m_model - 1)` that is not there (1.6 m/s^2 down for a
//! model 20 % heavy), which the law then answers over the delay: with the model's mass 20 %
//! heavy (and its inertia 10 % light) `circle_wind_real` oscillates on the thrust limits. With
//! it the prediction of a hovering vehicle is hover whatever the mass error.
//!
//! Cost: `4 * PREDICT_SUBSTEPS` evaluations of eq. (4) per period of delay (`cargo bench -p
//! neuroquad-core --bench se3_tuned` times the step).

use crate::real::{self, Real};

use crate::mixer;
use crate::model::derivative_with;
use crate::params::Params;
use crate::sincos;
use crate::state::{State, Thrusts, Wrench};
use nalgebra::Vector3;

/// Largest transport delay, in control periods, a controller can be told about (the ring of
/// commands in flight is this long). The robustness sweeps go to 3 periods, plus one
/// period of mismatch.
pub const MAX_DELAY_STEPS: usize = 8;

/// RK4 sub-steps per control period of the prediction (4 ms at `Ts` = 0.02 s). Two are exact to
/// about 1e-7 m over a period; the prediction's error is dominated by what the model lacks.
pub const PREDICT_SUBSTEPS: usize = 2;

/// The controller's belief about its actuators (the scenario's `[controller.model]`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ActuatorBelief {
    /// Time constant of the first-order rotor lag, s (0: no lag).
    pub time_constant_s: Real,
    /// Whole control periods between the controller's output and the motors (at most
    /// [`MAX_DELAY_STEPS`]; larger values are treated as that).
    pub delay_steps: u32,
}

impl ActuatorBelief {
    /// Rotors that deliver the command at once, with no delay (the paper's assumption).
    pub const IDEAL: ActuatorBelief = ActuatorBelief {
        time_constant_s: 0.0,
        delay_steps: 0,
    };

    /// The delay in periods, bounded by [`MAX_DELAY_STEPS`].
    pub fn delay(&self) -> usize {
        (self.delay_steps as usize).min(MAX_DELAY_STEPS)
    }

    /// `a = e^{-Ts/tau}`: the share of the gap between delivered and commanded thrust left after
    /// one period (0 without lag or for a non-positive or non-finite time constant).
    pub fn decay(&self, ts: Real) -> Real {
        let tau = self.time_constant_s;
        if tau > 0.0 && tau.is_finite() && ts > 0.0 {
            real::exp(-ts / tau)
        } else {
            0.0
        }
    }

    /// The lag's weight `e^{-t/tau}` on the start thrust `t` seconds after a command (`None`
    /// without a lag: the rotors deliver the command).
    fn weight(&self, t: Real) -> Option<Real> {
        let tau = self.time_constant_s;
        (tau > 0.0 && tau.is_finite()).then(|| real::exp(-t / tau))
    }
}

/// The delivered thrust from `t0` under command `c` with the lag's weight `e` on the start
/// ([`ActuatorBelief::weight`]).
fn lagged(t0: Real, c: Real, e: Option<Real>) -> Real {
    match e {
        Some(e) => c + (t0 - c) * e,
        None => c,
    }
}

/// The lag's weights on the start thrust over a period `ts` ([`ActuatorBelief::weight`]): at
/// the prediction's sub-steps' three instants (start, middle, end) and at the period's end. The
/// same for every rotor, every period in flight and every control step of the same period, so
/// computed once for a period and kept (`None`: no lag, the rotors deliver the command).
#[derive(Clone, Copy, Debug, PartialEq)]
struct LagWeights {
    /// The period they are for, s.
    ts: Real,
    at_substep: [[Option<Real>; 3]; PREDICT_SUBSTEPS],
    at_period: Option<Real>,
}

impl LagWeights {
    fn of(belief: &ActuatorBelief, ts: Real) -> Self {
        let h = ts / PREDICT_SUBSTEPS as Real;
        LagWeights {
            ts,
            at_substep: core::array::from_fn(|j| {
                let t = j as Real * h;
                [0.0, 0.5 * h, h].map(|dt| belief.weight(t + dt))
            }),
            at_period: belief.weight(ts),
        }
    }
}

/// Eq. (4) at `x` under the wrench `w`, with the constant inertial force `disturbance` (N;
/// `no_force`: it is zero). Inlined into [`InFlight::predict`]'s RK4 stages: called there
/// eight times a period in flight, its frame would cost more than its arithmetic.
#[inline(always)]
fn eq4(
    params: &Params,
    x: &State,
    w: &Wrench,
    disturbance: &Vector3<Real>,
    no_force: bool,
) -> State {
    // The sines and cosines of the attitude once, for the rotation of the force into body axes
    // (as eq. (4)'s drag term takes it, per unit mass) and for eq. (4); the three angles side
    // by side (`Trig::of`'s numbers, bit for bit).
    let trig = sincos::trig_of(x);
    let body = if no_force {
        Vector3::zeros()
    } else {
        trig.rotation().transpose() * disturbance / params.mass
    };
    derivative_with(params, x, &trig, w, body)
}

/// The commands in flight and the delivered thrust, as the controller's model has them.
#[derive(Clone, Copy, Debug)]
pub struct InFlight {
    belief: ActuatorBelief,
    /// Ring of the last `D` commands, oldest at `head`.
    queue: [Thrusts; MAX_DELAY_STEPS],
    head: usize,
    /// The thrust the rotors deliver at the current instant `t_k`, per the model.
    delivered: Thrusts,
    /// The lag's weights of the last period [`InFlight::push`] was given (a cache: not part of
    /// the model's state, nor of its equality).
    weights: Option<LagWeights>,
}

impl PartialEq for InFlight {
    fn eq(&self, other: &Self) -> bool {
        (self.belief, self.queue, self.head, self.delivered)
            == (other.belief, other.queue, other.head, other.delivered)
    }
}

impl InFlight {
    /// At rest in hover: every command in flight and the delivered thrust are `hover`.
    pub fn new(belief: ActuatorBelief, hover: Thrusts) -> Self {
        InFlight {
            belief,
            queue: [hover; MAX_DELAY_STEPS],
            head: 0,
            delivered: hover,
            weights: None,
        }
    }

    /// The same, with the lag's weights for the control period `ts` computed now, so the
    /// first control step costs what every later one does (the processor's per-step budget is
    /// a maximum).
    pub fn with_period(mut self, ts: Real) -> Self {
        self.weights = Some(LagWeights::of(&self.belief, ts));
        self
    }

    /// The lag's weights for the period `ts`: the kept ones when they are for it.
    fn weights(&self, ts: Real) -> LagWeights {
        match self.weights {
            Some(w) if w.ts == ts => w,
            _ => LagWeights::of(&self.belief, ts),
        }
    }

    /// The belief this model runs on.
    pub fn belief(&self) -> &ActuatorBelief {
        &self.belief
    }

    /// The thrust the rotors deliver now, per the model.
    pub fn delivered(&self) -> &Thrusts {
        &self.delivered
    }

    /// The `i`-th command in flight (0: the one reaching the motors now), `i < delay`.
    fn pending(&self, i: usize) -> &Thrusts {
        &self.queue[(self.head + i) % MAX_DELAY_STEPS]
    }

    /// The state at `t_{k+D}` and the thrusts delivered then, from the measured state `x` at
    /// `t_k`, with a constant inertial force `disturbance` (N) on the body besides the rotors
    /// (see the module documentation).
    pub fn predict(
        &self,
        params: &Params,
        x: &State,
        disturbance: &Vector3<Real>,
    ) -> (State, Thrusts) {
        let d = self.belief.delay();
        let mut s = *x;
        let mut t0 = self.delivered;
        let h = params.ts / PREDICT_SUBSTEPS as Real;
        let LagWeights {
            at_substep,
            at_period,
            ..
        } = self.weights(params.ts);
        let no_force = disturbance.iter().all(|v| *v == 0.0);
        let f = |x: &State, w: &Wrench| eq4(params, x, w, disturbance, no_force);
        for i in 0..d {
            let c = *self.pending(i);
            for weights in &at_substep {
                let at = |e: Option<Real>| {
                    mixer::mix(
                        params,
                        &Thrusts(core::array::from_fn(|r| lagged(t0.0[r], c.0[r], e))),
                    )
                };
                let (w0, wm, w1) = (at(weights[0]), at(weights[1]), at(weights[2]));
                let k1 = f(&s, &w0);
                let k2 = f(&s.add_scaled(0.5 * h, &k1), &wm);
                let k3 = f(&s.add_scaled(0.5 * h, &k2), &wm);
                let k4 = f(&s.add_scaled(h, &k3), &w1);
                s = s.rk4_combine(h / 6.0, &k1, &k2, &k3, &k4);
            }
            t0 = Thrusts(core::array::from_fn(|r| lagged(t0.0[r], c.0[r], at_period)));
        }
        (s, t0)
    }

    /// Record the command issued now and advance the model by one period: the oldest command in
    /// flight (or, without delay, this one) drives the lag over `[t_k, t_{k+1})`.
    pub fn push(&mut self, params: &Params, command: &Thrusts) {
        let d = self.belief.delay();
        let arriving = if d == 0 {
            *command
        } else {
            let oldest = *self.pending(0);
            // The slot of the oldest command becomes the newest: the ring holds exactly D.
            let tail = (self.head + d) % MAX_DELAY_STEPS;
            self.queue[tail] = *command;
            self.head = (self.head + 1) % MAX_DELAY_STEPS;
            oldest
        };
        let t0 = self.delivered;
        // One weight for the four rotors (the same `exp` each would take), kept with the
        // prediction's for the next periods.
        let e = match &self.weights {
            Some(w) if w.ts == params.ts => w.at_period,
            _ => {
                self.weights
                    .insert(LagWeights::of(&self.belief, params.ts))
                    .at_period
            }
        };
        self.delivered = Thrusts(core::array::from_fn(|r| lagged(t0.0[r], arriving.0[r], e)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::QBALL_X4;

    #[test]
    fn the_predictors_eq4_is_the_models_bit_for_bit() {
        // Its sines and cosines side by side against `model::derivative`'s own, angles past
        // the kernels' range included.
        let p = QBALL_X4;
        let xi = Vector3::new(0.1, -0.2, 0.4);
        let w = Wrench {
            thrust: 14.0,
            roll: 0.02,
            pitch: -0.03,
            yaw: 0.01,
        };
        for (k, angles) in [
            (0.1, -0.2, 0.4),
            (0.7, -0.5, 2.9),
            (-0.01, 0.0, -3.1),
            (1e-9, 0.3, 1.0),
        ]
        .into_iter()
        .enumerate()
        {
            let mut x = State::at_rest(Vector3::new(0.3, -0.2, 1.0), angles.2);
            (x.phi, x.theta) = (angles.0, angles.1);
            x.set_rates(Vector3::new(0.2, -0.1, 0.3 * k as Real));
            x.set_velocity_body(Vector3::new(0.5, -0.4, 0.1));
            let rot = crate::model::rotation_body_to_inertial(x.phi, x.theta, x.psi);
            let want = crate::model::derivative(&p, &x, &w, rot.transpose() * xi / p.mass);
            assert_eq!(eq4(&p, &x, &w, &xi, false), want, "{angles:?}");
            let want = crate::model::derivative(&p, &x, &w, Vector3::zeros());
            assert_eq!(eq4(&p, &x, &w, &Vector3::zeros(), true), want, "{angles:?}");
        }
    }

    #[test]
    fn commands_arrive_exactly_d_periods_late() {
        let belief = ActuatorBelief {
            time_constant_s: 0.0,
            delay_steps: 3,
        };
        let mut q = InFlight::new(belief, Thrusts::uniform(3.5));
        let mut arrived = [0.0; 8];
        for (k, slot) in arrived.iter_mut().enumerate() {
            q.push(&QBALL_X4, &Thrusts::uniform(k as Real));
            *slot = q.delivered().0[0];
        }
        // Over [t_k, t_k+1) the motors get command k - 3: the delivered thrust at t_{k+1}.
        assert_eq!(arrived, [3.5, 3.5, 3.5, 0.0, 1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn the_kept_weights_predict_what_fresh_ones_do_bit_for_bit() {
        let belief = ActuatorBelief {
            time_constant_s: 0.05,
            delay_steps: 2,
        };
        let mut q = InFlight::new(belief, Thrusts::uniform(3.0));
        for k in 0..4 {
            q.push(&QBALL_X4, &Thrusts([3.0 + 0.1 * k as Real, 2.9, 3.2, 3.1]));
        }
        assert!(q.weights.is_some());
        let fresh = InFlight { weights: None, ..q };
        assert_eq!(
            InFlight::new(belief, Thrusts::uniform(3.0))
                .with_period(QBALL_X4.ts)
                .weights,
            q.weights,
            "computed at construction as by the first push"
        );
        assert_eq!(q, fresh);
        let mut x = State::at_rest(Vector3::new(0.3, -0.2, 1.0), 0.4);
        x.phi = 0.1;
        x.set_rates(Vector3::new(0.2, -0.1, 0.3));
        let xi = Vector3::new(0.1, -0.2, 0.4);
        assert_eq!(
            q.predict(&QBALL_X4, &x, &xi),
            fresh.predict(&QBALL_X4, &x, &xi)
        );
        // Weights kept for another period are not used for this one.
        let slow = Params {
            ts: 2.0 * QBALL_X4.ts,
            ..QBALL_X4
        };
        assert_eq!(q.predict(&slow, &x, &xi), fresh.predict(&slow, &x, &xi));
        assert_ne!(q.predict(&slow, &x, &xi), q.predict(&QBALL_X4, &x, &xi));
        let (mut a, mut b) = (q, fresh);
        a.push(&slow, &Thrusts::uniform(3.0));
        b.push(&slow, &Thrusts::uniform(3.0));
        assert_eq!(a.delivered(), b.delivered());
        assert_eq!(a.weights.map(|w| w.ts), Some(slow.ts));
    }

    #[test]
    fn the_lag_decays_by_exp_of_minus_ts_over_tau() {
        let belief = ActuatorBelief {
            time_constant_s: 0.05,
            delay_steps: 0,
        };
        let mut q = InFlight::new(belief, Thrusts::uniform(0.0));
        q.push(&QBALL_X4, &Thrusts::uniform(1.0));
        let a = real::exp(-0.02 / 0.05);
        assert!((q.delivered().0[2] - (1.0 - a)).abs() < 1e-15);
        assert!((belief.decay(0.02) - a).abs() < 1e-15);
    }

    #[test]
    fn prediction_without_delay_is_the_measurement_and_hover_stays_put() {
        let x = State::at_rest(Vector3::new(0.3, -0.2, 1.0), 0.4);
        let ideal = InFlight::new(ActuatorBelief::IDEAL, Thrusts::uniform(3.5));
        assert_eq!(ideal.predict(&QBALL_X4, &x, &Vector3::zeros()).0, x);
        let lagged = InFlight::new(
            ActuatorBelief {
                time_constant_s: 0.05,
                delay_steps: 2,
            },
            Thrusts::uniform(3.5),
        );
        let (p, t) = lagged.predict(&QBALL_X4, &x, &Vector3::zeros());
        assert!((p.position() - x.position()).norm() < 1e-12 && p.velocity_body().norm() < 1e-12);
        assert_eq!(t, Thrusts::uniform(3.5));
    }

    #[test]
    fn with_the_integrators_force_a_wrong_mass_still_predicts_hover() {
        // The model is 20 % heavy: hover thrust is the true weight, 0.8 of the model's; the
        // integrator holds the difference (m_model - m) g up.
        let p = QBALL_X4;
        let m_true = p.mass / 1.2;
        let hover = Thrusts::uniform(m_true * p.gravity / 4.0);
        let q = InFlight::new(
            ActuatorBelief {
                time_constant_s: 0.05,
                delay_steps: 2,
            },
            hover,
        );
        let x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.3);
        let xi = Vector3::new(0.0, 0.0, (p.mass - m_true) * p.gravity);
        let (blind, _) = q.predict(&p, &x, &Vector3::zeros());
        let (told, _) = q.predict(&p, &x, &xi);
        // Blind: it predicts a fall of g (m / m_model - 1) over 2 Ts.
        let fall = p.gravity * (1.0 / 1.2 - 1.0) * 0.04;
        // f32: 7.5e-9 (an ulp of the 0.067 m/s) measured; `told` exact.
        assert!(
            (blind.w - fall).abs() < crate::real::ulps(1e-9, 0.25),
            "{} vs {fall}",
            blind.w
        );
        assert!(
            told.w.abs() < 1e-12 && (told.z - 1.0).abs() < 1e-12,
            "{}",
            told.w
        );
    }

    #[test]
    fn prediction_integrates_the_commands_in_flight() {
        // Two periods of 1 N extra collective in flight, no lag: the vehicle climbs with
        // a = 4 N / 1.4 kg, so after 2 Ts it moved a (2 Ts)^2 / 2 up.
        let belief = ActuatorBelief {
            time_constant_s: 0.0,
            delay_steps: 2,
        };
        let mut q = InFlight::new(belief, Thrusts::uniform(3.5));
        q.push(&QBALL_X4, &Thrusts::uniform(4.5));
        q.push(&QBALL_X4, &Thrusts::uniform(4.5));
        let x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0);
        let (p, _) = q.predict(&QBALL_X4, &x, &Vector3::zeros());
        let acc = 4.0 / 1.4;
        let dz = 0.5 * acc * (2.0 * 0.02 as Real).powi(2);
        // The height is 1 m plus 2.3 mm, within half an ulp of one: f32 4.7e-9 measured; the
        // velocity 1.5e-8 (an ulp of its 0.11 m/s).
        assert!(
            (p.z - 1.0 - dz).abs() < crate::real::ulps(1e-12, 0.25),
            "dz = {}",
            p.z - 1.0
        );
        assert!((p.w - acc * 0.04).abs() < crate::real::ulps(1e-12, 0.5));
    }
}
