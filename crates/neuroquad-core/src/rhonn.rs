//! The recurrent high-order neural network (RHONN) identifier of eq. (6), with the fixed weights
//! of Table I, trained on-line by the decoupled EKF of [`crate::ekf`].
//!
//! Series-parallel form: every prediction `x̂_{k+1}` is built from the *measured* state `x_k`
//! (Table I evaluated at `x_k` with the nominal parameters), the inputs actually applied, and
//! nine adapted weights on logistic high-order terms (`S(s) = 1/(1+exp(-β s))`, β = 1):
//!
//! ```text
//! z1 = S(p), z2 = S(q)S(r);  z3 = S(q), z4 = S(p)S(r);  z5 = S(r), z6 = S(p)S(q);
//! z7 = S(u), z8 = S(v), z9 = S(w)
//! ```
//!
//! Table I corrections (`docs/src/design/paper.md`, "Typos in the paper"):
//! `Ω_{9,3} = Ts s(φ) c(θ)`, and `Ω_{7,6}` keeps the plus sign of the rotation matrix. Rows 7-9
//! are then exactly `p + Ts R v`, i.e. `B3 = Ts R`.
//!
//! Two structures for the rate neurons `x4..x6`, behind [`Structure`]:
//! * [`Structure::Literal`]: eq. (6) as printed, `x̂4 = w41 z1 + w42 z2 + Ts/I1 u1`: no
//!   `x_{4,k}` term, so the sigmoid weights must re-learn the identity at every sample.
//! * [`Structure::RateCarry`] (the default, see `neural.rs` for the measurement): the rate
//!   neurons also carry `x_{4..6,k}` with a fixed unit weight, and (deviation, so that the fixed
//!   part is the explicit-Euler step of eq. (4) like every other row of Table I) the nominal
//!   gyroscopic term `Ts (I_j − I_k)/I_i x x`. With the learned terms zero the RHONN is then
//!   exactly [`crate::model::euler_step`].
//!
//! **Speed terms** (option, off by default; [`Rhonn::speed_terms`], configuration key
//! `speed_terms`): beside Table I's terms, each velocity neuron `x_{10+i}` (body axis `i`) gets
//! two high-order terms of the body velocity `v = (u, v, w)` with their own adapted weights,
//!
//! ```text
//! x̂_{10+i,k+1} = Σ_j Ω_{10+i,j} + w_{10+i,5} z_{7+i} + a_{i,1} Ts |v_k| v_{i,k} + a_{i,2} Ts v_{i,k}
//! ```
//!
//! The first can represent the drag of eq. (2), `D_i/m = (Cd/m) |V| V_i` with the air-relative
//! velocity `V = V_w − v` (the controller does not measure the wind, so `V ≈ −v`: in still air
//! `a_{i,1} = −Cd/m`); the second the blade flapping's speed-proportional force,
//! `Σ_λ T_λ sin α δ_{u,λ} ≈ −(T sin α / V_s) u` along `b1` (and `b2`) for `|V| < V_s`, so
//! `a_{i,2} ≈ −T sin α / (m V_s)` at the thrust flown (plus anything else linear in the
//! velocity). The paper's sigmoid term stays: it is the bias that absorbs what these do not
//! (a mass change, a mean wind). Unlike that bias, which must track a force that turns with
//! the vehicle, a function of the velocity with constant weights is learned once and predicts
//! the force at the next velocity, so repeated flight at speed improves. They are trained by
//! the same EKF (one joint filter per velocity neuron, [`crate::ekf`]).

use crate::real::Real;

use crate::ekf::DecoupledEkf;
use crate::math::{logistic, sin_cos};
use crate::params::Params;
use crate::state::{State, Wrench};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};

/// How the rate neurons `x4..x6` of eq. (6) are built.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Structure {
    /// Eq. (6) as printed: the rate neurons have no `x_{4..6,k}` term.
    Literal,
    /// The rate neurons also carry `x_{4..6,k}` (unit weight) and the nominal gyroscopic term.
    #[default]
    RateCarry,
}

impl Structure {
    /// The name used in configuration and outputs (`literal`, `rate-carry`).
    pub fn name(&self) -> &'static str {
        match self {
            Structure::Literal => "literal",
            Structure::RateCarry => "rate-carry",
        }
    }
}

/// The nine logistic high-order terms `z1..z9` of eq. (6), evaluated at one state.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct HighOrderTerms {
    /// `[z1, ..., z9]`.
    pub z: [Real; 9],
}

impl HighOrderTerms {
    /// The terms at state `x` with sigmoid slope `beta`.
    pub fn at(x: &State, beta: Real) -> Self {
        let (sp, sq, sr) = (
            logistic(x.p, beta),
            logistic(x.q, beta),
            logistic(x.r, beta),
        );
        HighOrderTerms {
            z: [
                sp,
                sq * sr,
                sq,
                sp * sr,
                sr,
                sp * sq,
                logistic(x.u, beta),
                logistic(x.v, beta),
                logistic(x.w, beta),
            ],
        }
    }

    /// The regressor of rate neuron `i` (0 = `x4`, 1 = `x5`, 2 = `x6`): `[z_{2i+1}, z_{2i+2}]`.
    pub fn rate(&self, i: usize) -> Vector2<Real> {
        let i = i.min(2);
        Vector2::new(self.z[2 * i], self.z[2 * i + 1])
    }

    /// The regressor of velocity neuron `i` (0 = `x10`, 1 = `x11`, 2 = `x12`): `z_{7+i}`.
    pub fn velocity(&self, i: usize) -> Real {
        self.z[6 + i.min(2)]
    }
}

/// The speed terms of the velocity neurons at one state (see the module docs): for body axis
/// `i`, `[Ts |v| v_i, Ts v_i]` with `v` the body velocity.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SpeedTerms {
    /// `[[Ts |v| u, Ts u], [Ts |v| v, Ts v], [Ts |v| w, Ts w]]`, m²/s and m.
    pub h: [[Real; 2]; 3],
}

impl SpeedTerms {
    /// The terms at state `x` with control period `ts`.
    pub fn at(x: &State, ts: Real) -> Self {
        SpeedTerms::of_velocity(&x.velocity_body(), ts)
    }

    /// The terms at body velocity `v`.
    pub fn of_velocity(v: &Vector3<Real>, ts: Real) -> Self {
        let speed = v.norm();
        SpeedTerms {
            h: core::array::from_fn(|i| [ts * speed * v[i], ts * v[i]]),
        }
    }

    /// The regressor of velocity neuron `i` (0 = `x10`, 1 = `x11`, 2 = `x12`).
    pub fn velocity(&self, i: usize) -> Vector2<Real> {
        Vector2::from(self.h[i.min(2)])
    }
}

/// The nine adapted weights of eq. (6), and the speed terms' weights.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Weights {
    /// `[w41, w42]`, `[w51, w52]`, `[w61, w62]`: rate neurons `x4, x5, x6` (rad/s).
    pub rates: [[Real; 2]; 3],
    /// `[w10_5, w11_5, w12_5]`: velocity neurons `x10, x11, x12` (m/s).
    pub velocity: [Real; 3],
    /// `[a_{i,1}, a_{i,2}]` of velocity neuron `x_{10+i}`: the speed terms' weights (1/m, 1/s;
    /// zero and unused unless [`Rhonn::speed_terms`]). Not part of [`Weights::to_array`].
    pub speed: [[Real; 2]; 3],
}

impl Weights {
    /// `[w41, w42, w51, w52, w61, w62, w10_5, w11_5, w12_5]` (telemetry names them
    /// `crate::neural::SIGNALS[12..21]`).
    pub fn to_array(&self) -> [Real; 9] {
        let [a, b, c] = self.rates;
        let [d, e, f] = self.velocity;
        [a[0], a[1], b[0], b[1], c[0], c[1], d, e, f]
    }

    /// Inverse of [`Weights::to_array`].
    pub fn from_array(w: [Real; 9]) -> Self {
        Weights {
            rates: [[w[0], w[1]], [w[2], w[3]], [w[4], w[5]]],
            velocity: [w[6], w[7], w[8]],
            speed: [[0.0; 2]; 3],
        }
    }
}

/// Table I evaluated at one measured state: the fixed weights `Ω` of eq. (6), grouped as the
/// block-control form of eqs. (7), (8), (14), (15) uses them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableI {
    /// `[Ω_{1,1}, Ω_{2,1}, Ω_{3,1}] = [φ, θ, ψ]`.
    pub attitude: Vector3<Real>,
    /// `B1`: `[[Ω_{1,2}, Ω_{1,3}, Ω_{1,4}], [0, Ω_{2,2}, Ω_{2,3}], [0, Ω_{3,2}, Ω_{3,3}]]`.
    pub b1: Matrix3<Real>,
    /// `diag(B2) = [Ω_{4,3}, Ω_{5,3}, Ω_{6,3}] = Ts / I`.
    pub b2: Vector3<Real>,
    /// `[Ω_{7,1}, Ω_{8,1}, Ω_{9,1}] = [x, y, z]`.
    pub position: Vector3<Real>,
    /// `B3` (rows 7-9; with the corrections it is `Ts R`).
    pub b3: Matrix3<Real>,
    /// `[Σ_{j=1..4} Ω_{10,j}, Σ Ω_{11,j}, Σ Ω_{12,j}]`: velocity carry, Coriolis and gravity.
    pub velocity: Vector3<Real>,
    /// `Ω_{12,6} = Ts / m`, the only non-zero entry of `B4`.
    pub b4: Real,
}

impl TableI {
    /// Table I at the measured state `x`, with the nominal parameters.
    pub fn at(params: &Params, x: &State) -> Self {
        let ts = params.ts;
        let g = params.gravity;
        let (s1, c1) = sin_cos(x.phi);
        let (s2, c2) = sin_cos(x.theta);
        let (s3, c3) = sin_cos(x.psi);
        let tg2 = s2 / c2;
        let b1 = Matrix3::new(
            ts,
            ts * s1 * tg2, // Ω_{1,3}
            ts * c1 * tg2, // Ω_{1,4}
            0.0,
            ts * c1,  // Ω_{2,2}
            -ts * s1, // Ω_{2,3}
            0.0,
            ts * s1 / c2, // Ω_{3,2}
            ts * c1 / c2, // Ω_{3,3}
        );
        let b3 = Matrix3::new(
            ts * c2 * c3,                        // Ω_{7,2}
            ts * s1 * s2 * c3 + (-ts * c1 * s3), // Ω_{7,3} + Ω_{7,4}
            ts * c1 * s2 * c3 + ts * s1 * s3,    // Ω_{7,5} + Ω_{7,6} (plus sign)
            ts * c2 * s3,                        // Ω_{8,2}
            ts * s1 * s2 * s3 + ts * c1 * c3,    // Ω_{8,3} + Ω_{8,4}
            ts * c1 * s2 * s3 + (-ts * s1 * c3), // Ω_{8,5} + Ω_{8,6}
            -ts * s2,                            // Ω_{9,2}
            ts * s1 * c2,                        // Ω_{9,3} (corrected)
            ts * c1 * c2,                        // Ω_{9,4}
        );
        let velocity = Vector3::new(
            x.u + ts * x.r * x.v - ts * x.q * x.w + ts * g * s2,
            x.v + ts * x.p * x.w - ts * x.r * x.u - ts * g * s1 * c2,
            x.w + ts * x.q * x.u - ts * x.p * x.v - ts * g * c1 * c2,
        );
        TableI {
            attitude: x.attitude(),
            b1,
            b2: Vector3::new(
                ts / params.inertia[0],
                ts / params.inertia[1],
                ts / params.inertia[2],
            ),
            position: x.position(),
            b3,
            velocity,
            b4: ts / params.mass,
        }
    }
}

/// The RHONN of eq. (6): fixed Table I weights plus the adapted sigmoid terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rhonn {
    /// Nominal parameters used in Table I.
    pub params: Params,
    /// Rate-neuron structure.
    pub structure: Structure,
    /// Sigmoid slope `β` (1 in the paper).
    pub beta: Real,
    /// The velocity neurons carry the speed terms (see the module docs); off in the paper.
    pub speed_terms: bool,
}

/// One prediction split the way the block-control form needs it: everything except the input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drift {
    /// Table I at the state the prediction starts from.
    pub table: TableI,
    /// `f2` of eq. (8): the rate neurons without the input term, rad/s.
    pub rates: Vector3<Real>,
    /// `f4` of eq. (15): the velocity neurons without the input term, m/s.
    pub velocity: Vector3<Real>,
    /// The high-order terms used (the EKF's regressor for this prediction).
    pub terms: HighOrderTerms,
    /// The speed terms used (zero unless [`Rhonn::speed_terms`]).
    pub speed: SpeedTerms,
    /// The measured state the prediction starts from.
    pub from: State,
}

impl Drift {
    /// The complete prediction `x̂_{k+1}` once the input `u_k` is chosen.
    pub fn with_input(&self, u: &Wrench) -> State {
        let t = &self.table;
        let mut s = State::default();
        s.set_attitude(t.attitude + t.b1 * self.from.rates());
        s.set_rates(self.rates + t.b2.component_mul(&u.moments()));
        s.set_position(t.position + t.b3 * self.from.velocity_body());
        s.set_velocity_body(self.velocity + Vector3::new(0.0, 0.0, t.b4 * u.thrust));
        s
    }
}

impl Rhonn {
    /// A network with nominal parameters `params`.
    pub fn new(params: Params, structure: Structure, beta: Real) -> Self {
        Rhonn {
            params,
            structure,
            beta,
            speed_terms: false,
        }
    }

    /// The same network with the speed terms on or off.
    pub fn with_speed_terms(mut self, on: bool) -> Self {
        self.speed_terms = on;
        self
    }

    /// The speed terms' contribution to the velocity neurons at the terms `h` with weights
    /// `w`, m/s (zero when the option is off).
    pub fn speed_part(&self, h: &SpeedTerms, w: &Weights) -> Vector3<Real> {
        if !self.speed_terms {
            return Vector3::zeros();
        }
        Vector3::from_fn(|i, _| Vector2::from(w.speed[i]).dot(&h.velocity(i)))
    }

    /// The input-free part of the prediction from the measured state `x` with weights `w`.
    pub fn drift(&self, x: &State, w: &Weights) -> Drift {
        let table = TableI::at(&self.params, x);
        let terms = HighOrderTerms::at(x, self.beta);
        let ts = self.params.ts;
        let [i1, i2, i3] = self.params.inertia;
        let carry = match self.structure {
            Structure::Literal => Vector3::zeros(),
            Structure::RateCarry => Vector3::new(
                x.p - ts * (i3 - i2) / i1 * x.q * x.r,
                x.q - ts * (i1 - i3) / i2 * x.p * x.r,
                x.r - ts * (i2 - i1) / i3 * x.p * x.q,
            ),
        };
        let mut rates = carry;
        for i in 0..3 {
            rates[i] += Vector2::from(w.rates[i]).dot(&terms.rate(i));
        }
        let mut velocity = table.velocity;
        for i in 0..3 {
            velocity[i] += w.velocity[i] * terms.velocity(i);
        }
        let speed = if self.speed_terms {
            let h = SpeedTerms::at(x, ts);
            velocity += self.speed_part(&h, w);
            h
        } else {
            SpeedTerms::default()
        };
        Drift {
            table,
            rates,
            velocity,
            terms,
            speed,
            from: *x,
        }
    }

    /// `x̂_{k+1}` from the measured `x_k`, weights `w` and the applied input `u_k`.
    pub fn predict(&self, x: &State, w: &Weights, u: &Wrench) -> State {
        self.drift(x, w).with_input(u)
    }
}

/// The RHONN together with its weights, its EKF and the memory of the last step: the
/// series-parallel identifier of Fig. 4, with the order of operations of `docs/src/design/paper.md`
/// ("The control step").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Identifier {
    /// The network.
    pub net: Rhonn,
    /// Current adapted weights.
    pub weights: Weights,
    /// The decoupled EKF.
    pub ekf: DecoupledEkf,
    /// When false the weights are frozen (no training).
    pub learning: bool,
    last_state: Option<State>,
    error: State,
}

impl Identifier {
    /// An identifier with initial weights `w0`.
    pub fn new(net: Rhonn, w0: Weights, ekf: DecoupledEkf, learning: bool) -> Self {
        Identifier {
            net,
            weights: w0,
            ekf,
            learning,
            last_state: None,
            error: State::default(),
        }
    }

    /// The state the last [`Identifier::observe`] was given (`x_{k−1}` until this step's).
    pub fn last_state(&self) -> Option<&State> {
        self.last_state.as_ref()
    }

    /// Step k, first half: re-predict `x̂_k` from `x_{k-1}` with the input that was really applied
    /// over `[k-1, k)` (and the weights that made the prediction), then train each neuron on
    /// `e_k = x_k − x̂_k` with the regressor evaluated at `x_{k-1}`.
    ///
    /// Returns `x̂_k` (the measured state itself on the first call, when there is no history).
    pub fn observe(&mut self, x: &State, applied: &Wrench) -> State {
        let Some(prev) = self.last_state else {
            self.last_state = Some(*x);
            self.error = State::default();
            return *x;
        };
        let (xhat, terms, speed_terms) = self.predict_from(&prev, applied);
        let e = State::from_array({
            let (a, b) = (x.to_array(), xhat.to_array());
            core::array::from_fn(|i| a[i] - b[i])
        });
        if self.learning {
            let ea = e.to_array();
            for i in 0..3 {
                let mut w = Vector2::from(self.weights.rates[i]);
                let h = terms.rate(i);
                if self.ekf.rates[i].update(&mut w, &h, ea[3 + i], &self.ekf.config) {
                    self.weights.rates[i] = [w.x, w.y];
                }
                if let (true, Some((filters, speed))) = (self.net.speed_terms, &mut self.ekf.speed)
                {
                    // One joint filter over [w_{10+i,5}, a_{i,1}, a_{i,2}] (ekf.rs).
                    let [a1, a2] = self.weights.speed[i];
                    let mut wj = SVector::<Real, 3>::new(self.weights.velocity[i], a1, a2);
                    let hs = speed_terms.velocity(i);
                    let hj = SVector::<Real, 3>::new(terms.velocity(i), hs.x, hs.y);
                    let q = SVector::<Real, 3>::new(self.ekf.velocity_config.q, speed.q, speed.q);
                    let cfg = &self.ekf.velocity_config;
                    if filters[i].update_with_q(&mut wj, &hj, ea[9 + i], cfg, &q) {
                        self.weights.velocity[i] = wj[0];
                        self.weights.speed[i] = [wj[1], wj[2]];
                    }
                    continue;
                }
                let mut wv = SVector::<Real, 1>::new(self.weights.velocity[i]);
                let hv = SVector::<Real, 1>::new(terms.velocity(i));
                if self.ekf.velocity[i].update(&mut wv, &hv, ea[9 + i], &self.ekf.velocity_config) {
                    self.weights.velocity[i] = wv[0];
                }
            }
        }
        self.last_state = Some(*x);
        self.error = e;
        xhat
    }

    /// `x̂_k` from `prev = x_{k-1}` and the input applied since, and the regressors it used.
    /// A function of its own so that the drift is off the stack while the filters update.
    #[inline(never)]
    fn predict_from(&self, prev: &State, applied: &Wrench) -> (State, HighOrderTerms, SpeedTerms) {
        let drift = self.net.drift(prev, &self.weights);
        (drift.with_input(applied), drift.terms, drift.speed)
    }

    /// The last identification error `e_k = x_k − x̂_k`.
    pub fn error(&self) -> State {
        self.error
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ekf::EkfConfig;
    use crate::model::euler_step;
    use crate::params::QBALL_X4;

    fn sample_state() -> State {
        State::from_array([
            0.2, -0.3, 1.1, 0.4, -0.5, 0.3, 1.0, -2.0, 1.5, 0.6, -0.4, 0.2,
        ])
    }

    fn sample_input() -> Wrench {
        Wrench {
            roll: 0.05,
            pitch: -0.08,
            yaw: 0.01,
            thrust: 15.0,
        }
    }

    #[test]
    fn rate_carry_with_zero_learning_is_the_euler_step() {
        let net = Rhonn::new(QBALL_X4, Structure::RateCarry, 1.0);
        let x = sample_state();
        let u = sample_input();
        let a = net.predict(&x, &Weights::default(), &u).to_array();
        let b = euler_step(&QBALL_X4, &x, &u).to_array();
        for i in 0..12 {
            assert!(
                (a[i] - b[i]).abs() < crate::real::tol(1e-14),
                "x{}: {} vs {}",
                i + 1,
                a[i],
                b[i]
            );
        }
    }

    #[test]
    fn table_i_entries_match_the_printed_table() {
        let x = sample_state();
        let ts = QBALL_X4.ts;
        let t = TableI::at(&QBALL_X4, &x);
        let (s1, c1, s2, c2, s3, c3) = (
            x.phi.sin(),
            x.phi.cos(),
            x.theta.sin(),
            x.theta.cos(),
            x.psi.sin(),
            x.psi.cos(),
        );
        let close = |a: Real, b: Real| (a - b).abs() < crate::real::tol(1e-15);
        assert!(close(t.b1[(0, 1)], ts * s1 * s2 / c2)); // Ω_{1,3}
        assert!(close(t.b1[(2, 2)], ts * c1 / c2)); // Ω_{3,3}
        assert!(close(t.b3[(0, 2)], ts * (c1 * s2 * c3 + s1 * s3))); // Ω_{7,5}+Ω_{7,6}
        assert!(close(t.b3[(2, 1)], ts * s1 * c2)); // corrected Ω_{9,3}
        assert!(close(t.b4, ts / 1.4)); // Ω_{12,6}
                                        // Rows 7-9 are Ts R (always invertible).
        let r = crate::model::rotation_body_to_inertial(x.phi, x.theta, x.psi) * ts;
        assert!((t.b3 - r).abs().max() < crate::real::tol(1e-15));
        // det B1 = Ts^3 / cos(theta).
        assert!((t.b1.determinant() - ts * ts * ts / c2).abs() < crate::real::tol(1e-18));
    }

    #[test]
    fn literal_rate_neurons_have_no_carry_term() {
        let x = sample_state();
        let u = sample_input();
        let w = Weights::from_array([0.3, 0.2, 0.1, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]);
        let lit = Rhonn::new(QBALL_X4, Structure::Literal, 1.0).predict(&x, &w, &u);
        let car = Rhonn::new(QBALL_X4, Structure::RateCarry, 1.0).predict(&x, &w, &u);
        let z = HighOrderTerms::at(&x, 1.0);
        // x̂4 literal = w41 z1 + w42 z2 + Ts/I1 u1.
        let expect = 0.3 * z.z[0] + 0.2 * z.z[1] + QBALL_X4.ts / 0.03 * u.roll;
        assert!((lit.p - expect).abs() < crate::real::tol(1e-15));
        // The rate-carry prediction differs by exactly the carried rate and gyroscopic term.
        let gyro = -QBALL_X4.ts * (0.04 - 0.03) / 0.03 * x.q * x.r;
        assert!((car.p - lit.p - (x.p + gyro)).abs() < crate::real::tol(1e-15));
        // Every other neuron is the same in both structures.
        assert_eq!(lit.phi, car.phi);
        assert_eq!(lit.w, car.w);
        // x̂12 carries w12_5 z9 and Ts/m u4.
        let euler = euler_step(&QBALL_X4, &x, &u);
        assert!((car.w - euler.w - 0.9 * z.z[8]).abs() < crate::real::tol(1e-14));
    }

    #[test]
    fn identifier_trains_on_the_previous_prediction() {
        let net = Rhonn::new(QBALL_X4, Structure::RateCarry, 1.0);
        let w0 = Weights::from_array([0.5; 9]);
        let mut id = Identifier::new(net, w0, DecoupledEkf::new(EkfConfig::default()), true);
        let x0 = sample_state();
        let u = sample_input();
        assert_eq!(id.observe(&x0, &u), x0);
        // The "plant" is the nominal Euler model: the learned terms are pure error.
        let x1 = euler_step(&QBALL_X4, &x0, &u);
        let xhat1 = id.observe(&x1, &u);
        assert_eq!(xhat1, net.predict(&x0, &w0, &u));
        let e = id.error();
        assert!((e.p - (x1.p - xhat1.p)).abs() < crate::real::tol(1e-15));
        // Training moved the weights against the error: the new prediction error is smaller.
        let after = net.predict(&x0, &id.weights, &u);
        assert!((x1.p - after.p).abs() < (x1.p - xhat1.p).abs());
        assert!((x1.w - after.w).abs() < (x1.w - xhat1.w).abs());
    }
}
