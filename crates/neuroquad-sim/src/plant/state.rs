//! The plant state: what the integrator advances. The rigid body's twelve states of eq. (4),
//! the actuators' states ([`super::actuator`]: advanced by their exact solution, not by RK4) and
//! the states of the registered effects ([`super::effect`]), all in fixed-size storage so a step
//! never touches the heap. The same type holds a time derivative.

use super::actuator::ActuatorState;
use super::effect::EffectStates;
use neuroquad_core::state::State;

/// The whole state of the truth plant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantState {
    /// The rigid body, `x1..x12` of eq. (4).
    pub body: State,
    /// The actuators' own states.
    pub actuators: ActuatorState,
    /// The registered effects' states.
    pub effects: EffectStates,
}

impl PlantState {
    /// `self = *other`, part by part: each part is small enough to be copied in registers,
    /// the whole state is not (a call to `memcpy`).
    #[inline(always)]
    pub fn copy_from(&mut self, other: &PlantState) {
        // Destructured, so a part added to the state does not compile until it is copied here.
        let PlantState {
            body,
            actuators,
            effects,
        } = other;
        self.body = *body;
        self.actuators = *actuators;
        self.effects = *effects;
    }

    /// `self + h d`, component-wise (an RK4 stage).
    #[inline]
    pub fn add_scaled(&self, h: f64, d: &PlantState) -> PlantState {
        PlantState {
            body: self.body.add_scaled(h, &d.body),
            actuators: self.actuators.add_scaled(h, &d.actuators),
            effects: self.effects.add_scaled(h, &d.effects),
        }
    }

    /// The RK4 combination `self + h6 (k1 + 2 k2 + 2 k3 + k4)`, with `h6 = h / 6`.
    #[inline]
    pub fn rk4_combine(&self, h6: f64, k: [&PlantState; 4]) -> PlantState {
        PlantState {
            body: self
                .body
                .rk4_combine(h6, &k[0].body, &k[1].body, &k[2].body, &k[3].body),
            actuators: self.actuators.rk4_combine(
                h6,
                [
                    &k[0].actuators,
                    &k[1].actuators,
                    &k[2].actuators,
                    &k[3].actuators,
                ],
            ),
            effects: self.effects.rk4_combine(
                h6,
                [&k[0].effects, &k[1].effects, &k[2].effects, &k[3].effects],
            ),
        }
    }
}

/// A state RK4 can advance.
pub(crate) trait Integrable: Copy {
    /// `self + h d`.
    fn add_scaled(&self, h: f64, d: &Self) -> Self;
    /// `self + h6 (k1 + 2 k2 + 2 k3 + k4)`.
    fn rk4_combine(&self, h6: f64, k: [&Self; 4]) -> Self;
}

impl Integrable for PlantState {
    #[inline]
    fn add_scaled(&self, h: f64, d: &Self) -> Self {
        PlantState::add_scaled(self, h, d)
    }
    #[inline]
    fn rk4_combine(&self, h6: f64, k: [&Self; 4]) -> Self {
        PlantState::rk4_combine(self, h6, k)
    }
}

/// The rigid body alone: what the hot path integrates when no registered effect carries a
/// state (it is what RK4 copies at every stage).
impl Integrable for State {
    #[inline]
    fn add_scaled(&self, h: f64, d: &Self) -> Self {
        State::add_scaled(self, h, d)
    }
    #[inline]
    fn rk4_combine(&self, h6: f64, k: [&Self; 4]) -> Self {
        State::rk4_combine(self, h6, k[0], k[1], k[2], k[3])
    }
}

/// One classical RK4 step of length `h` of `x' = f(dt, x, stage)`, where `dt` is the stage's
/// offset into the step and `stage` its index (0: the start, 1 and 2: the middle, 3: the end;
/// the caller gives the first stage's sines and cosines and the stage's delivered thrusts).
#[inline(always)]
pub(crate) fn rk4<X: Integrable>(x: &X, h: f64, mut f: impl FnMut(f64, &X, usize) -> X) -> X {
    let half = 0.5 * h;
    let k1 = f(0.0, x, 0);
    let x2 = x.add_scaled(half, &k1);
    let k2 = f(half, &x2, 1);
    let x3 = x.add_scaled(half, &k2);
    let k3 = f(half, &x3, 2);
    let x4 = x.add_scaled(h, &k3);
    let k4 = f(h, &x4, 3);
    x.rk4_combine(h / 6.0, [&k1, &k2, &k3, &k4])
}
