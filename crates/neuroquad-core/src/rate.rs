//! The inner body-rate loop: a collective thrust and a body-rate setpoint in, four rotor thrusts
//! out. It is what a flight controller runs under a pilot's sticks or a learned policy that
//! commands "collective thrust + body rates" (the action of many quadrotor RL tasks), and the
//! innermost loop of a cascaded attitude controller.
//!
//! # The law
//!
//! Rows 4-6 of eq. (4) are Euler's equations `J w' = M - w x J w` with `J = diag(I1, I2, I3)`
//! and `w = [p, q, r]`. Choosing the moment
//!
//! `M = J K (w_d - w) + w x J w`,  `K = diag(k1, k2, k3)` in 1/s,
//!
//! cancels the gyroscopic term and leaves `w' = K (w_d - w)`: each axis is a first-order lag of
//! time constant `1 / k_i` on the nominal model. The collective thrust `u4` is passed through;
//! `[M, u4]` is the input vector `u` of eq. (5), allocated by [`mixer::allocate`] (thrust kept
//! first, then roll/pitch, yaw given up first; saturation reported).
//!
//! # Discrete time
//!
//! The law is evaluated once per `Ts` on the sampled rates and held (zero-order hold). On the
//! nominal model `w' = K (w_d - w)` integrates exactly to `w_{k+1} - w_d = (1 - k Ts)(w_k - w_d)`
//! while the moment is held (the gyroscopic cancellation is only exact at the sample, so this
//! is exact for the explicit-Euler model of Table I and first-order accurate otherwise): the
//! sampled loop is stable for `0 < k Ts < 2` and free of overshoot for `k Ts <= 1`.
//! [`RateGains::pole`] is that pole; [`RateGains::validate`] refuses gains outside the stable
//! range. The default `k = 20 1/s` (roll, pitch) and `10 1/s` (yaw, whose moment arm `kS` is
//! small) gives poles 0.6 and 0.8 at `Ts = 0.02 s`.
//!
//! No heap, no panics: a non-finite setpoint is passed to the allocator, which answers with a
//! level hover split flagged as saturated; a non-finite measured rate is refused.

use crate::real::Real;

use crate::controller::{Command, ControlError};
use crate::mixer;
use crate::params::Params;
use crate::state::{State, Wrench};
use nalgebra::Vector3;

/// The gains of the rate loop, 1/s per body axis `[b1, b2, b3]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateGains {
    /// `k_i`: the inverse time constant of each axis, 1/s.
    pub k: [Real; 3],
}

impl RateGains {
    /// Roll and pitch `20 1/s`, yaw `10 1/s` (poles 0.6 and 0.8 at `Ts = 0.02 s`).
    pub const DEFAULT: RateGains = RateGains {
        k: [20.0, 20.0, 10.0],
    };

    /// The pole of the sampled loop of axis `i` at period `ts`: `1 - k_i ts`.
    pub fn pole(&self, i: usize, ts: Real) -> Real {
        1.0 - self.k[i.min(2)] * ts
    }

    /// Check every gain is finite and gives a stable sampled loop (`0 < k ts < 2`); the error
    /// names the axis (`k[1]`).
    pub fn validate(&self, ts: Real) -> Result<(), RateGainError> {
        for (axis, &k) in self.k.iter().enumerate() {
            let kt = k * ts;
            if !(kt.is_finite() && kt > 0.0 && kt < 2.0) {
                return Err(RateGainError { axis, k, ts });
            }
        }
        Ok(())
    }
}

impl Default for RateGains {
    fn default() -> Self {
        RateGains::DEFAULT
    }
}

/// A rate gain that makes the sampled loop unstable (or is not a number).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateGainError {
    /// The axis, 0..3.
    pub axis: usize,
    /// The gain, 1/s.
    pub k: Real,
    /// The control period, s.
    pub ts: Real,
}

impl core::fmt::Display for RateGainError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "k[{}]: {} 1/s gives k Ts = {} at Ts = {} s; the sampled rate loop needs 0 < k Ts < 2",
            self.axis,
            self.k,
            self.k * self.ts,
            self.ts
        )
    }
}

/// What the rate loop is asked for.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RateSetpoint {
    /// Collective thrust `u4`, N.
    pub thrust: Real,
    /// Body rates `[p, q, r]`, rad/s.
    pub rates: [Real; 3],
}

/// The rate loop (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateLoop {
    params: Params,
    gains: RateGains,
}

impl RateLoop {
    /// A rate loop for a vehicle with nominal parameters `params`. Check the gains with
    /// [`RateGains::validate`] first: unstable gains are accepted here (the loop never panics).
    pub fn new(params: Params, gains: RateGains) -> Self {
        RateLoop { params, gains }
    }

    /// The gains.
    pub fn gains(&self) -> &RateGains {
        &self.gains
    }

    /// The moment-and-thrust request for `setpoint` at the measured state `x` (before
    /// allocation).
    pub fn wrench(&self, setpoint: &RateSetpoint, x: &State) -> Wrench {
        let j = Vector3::from(self.params.inertia);
        let w = x.rates();
        let e = Vector3::from(setpoint.rates) - w;
        let k = Vector3::from(self.gains.k);
        let gyro = w.cross(&j.component_mul(&w));
        let m = j.component_mul(&k.component_mul(&e)) + gyro;
        Wrench {
            roll: m.x,
            pitch: m.y,
            yaw: m.z,
            thrust: setpoint.thrust,
        }
    }

    /// The rotor thrusts for `setpoint` at the measured state `x`, allocated within
    /// `[0, Tmax]`. Refuses a state whose rates are not finite.
    pub fn command(&self, setpoint: &RateSetpoint, x: &State) -> Result<Command, ControlError> {
        for (v, name) in [(x.p, "p"), (x.q, "q"), (x.r, "r")] {
            if !v.is_finite() {
                return Err(ControlError::NonFiniteState(name));
            }
        }
        let requested = self.wrench(setpoint, x);
        let alloc = mixer::allocate(&self.params, &requested);
        Ok(Command {
            thrusts: alloc.thrusts,
            requested,
            saturated: alloc.saturated,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mixer::mix;
    use crate::model::euler_step;
    use crate::params::QBALL_X4;

    fn spinning() -> State {
        State {
            phi: 0.1,
            theta: -0.05,
            p: 0.3,
            q: -0.4,
            r: 0.6,
            z: 1.0,
            ..State::default()
        }
    }

    #[test]
    fn each_axis_contracts_by_its_pole_on_the_nominal_model() {
        // Explicit Euler of eq. (4) is Table I's model: there the gyroscopic cancellation is
        // exact and the rate error must shrink by exactly 1 - k Ts per step.
        let p = QBALL_X4;
        let rl = RateLoop::new(p, RateGains::DEFAULT);
        let sp = RateSetpoint {
            thrust: 14.0,
            rates: [0.2, 0.5, -0.4],
        };
        let mut x = spinning();
        for _ in 0..5 {
            let cmd = rl.command(&sp, &x).unwrap();
            assert!(!cmd.saturated);
            let next = euler_step(&p, &x, &mix(&p, &cmd.thrusts));
            let (before, after) = (x.rates(), next.rates());
            for i in 0..3 {
                let ratio = (after[i] - sp.rates[i]) / (before[i] - sp.rates[i]);
                let pole = RateGains::DEFAULT.pole(i, p.ts);
                assert!(
                    (ratio - pole).abs() < crate::real::tol(1e-9),
                    "axis {i}: {ratio} vs {pole}"
                );
            }
            x = next;
        }
    }

    #[test]
    fn at_the_setpoint_only_the_gyroscopic_moment_is_asked() {
        let x = spinning();
        let rl = RateLoop::new(QBALL_X4, RateGains::DEFAULT);
        let w = rl.wrench(
            &RateSetpoint {
                thrust: 12.0,
                rates: [x.p, x.q, x.r],
            },
            &x,
        );
        let [i1, i2, i3] = QBALL_X4.inertia;
        // (w x J w)_1 = q r (I3 - I2), _2 = r p (I1 - I3), _3 = p q (I2 - I1) = 0 here.
        assert!((w.roll - x.q * x.r * (i3 - i2)).abs() < crate::real::tol(1e-15));
        assert!((w.pitch - x.r * x.p * (i1 - i3)).abs() < crate::real::tol(1e-15));
        assert_eq!((w.yaw, w.thrust), (0.0, 12.0));
    }

    #[test]
    fn requests_beyond_the_rotors_are_cut_and_flagged() {
        let rl = RateLoop::new(QBALL_X4, RateGains::DEFAULT);
        let x = State::default();
        for sp in [
            RateSetpoint {
                thrust: 100.0,
                rates: [50.0, -50.0, 50.0],
            },
            RateSetpoint {
                thrust: Real::NAN,
                rates: [0.0; 3],
            },
        ] {
            let cmd = rl.command(&sp, &x).unwrap();
            assert!(cmd.saturated);
            assert!(cmd
                .thrusts
                .0
                .iter()
                .all(|t| (0.0..=QBALL_X4.thrust_max).contains(t)));
        }
        let bad = State {
            q: Real::INFINITY,
            ..State::default()
        };
        assert_eq!(
            rl.command(&RateSetpoint::default(), &bad),
            Err(ControlError::NonFiniteState("q"))
        );
    }

    #[test]
    fn gains_outside_the_stable_range_are_named() {
        let ts = QBALL_X4.ts;
        assert!(RateGains::DEFAULT.validate(ts).is_ok());
        let e = RateGains {
            k: [20.0, 100.0, 10.0],
        }
        .validate(ts)
        .unwrap_err();
        assert_eq!(e.axis, 1);
        assert!(RateGains { k: [0.0, 1.0, 1.0] }.validate(ts).is_err());
        assert!(RateGains {
            k: [Real::NAN, 1.0, 1.0]
        }
        .validate(ts)
        .is_err());
    }
}
