//! The estimator as flight stacks run it (PX4's EKF2 design, exact where EKF2 smooths): the
//! same error-state EKF as [`crate::estimator::Estimator`] (state, noise, updates), run on a
//! *delayed time horizon* at the *fusion rate*, with an *output predictor* that carries the
//! state to the present at the IMU rate. No measurement is ever replayed.
//!
//! # The two clocks
//!
//! - **Present** (every IMU sample, `t`): the sample is accumulated into the open interval
//!   ([`super::interval::Delta`]: delta angle, delta velocity, delta position in the frame of
//!   the interval's start). Every [`HorizonConfig::fusion_period_s`] of samples the interval
//!   closes: the output state at its end (`p, v, q` at the last interval end composed with the
//!   interval) is stored with it in a ring.
//! - **Delayed horizon** (`t_h ≤ t − delay_s`): a closed interval whose end is at least
//!   [`HorizonConfig::delay_s`] old is consumed by the filter: its deltas re-expressed for the
//!   filter's bias to first order, the nominal state carried over it, the covariance propagated
//!   once for the whole interval (`P ← F P Fᵀ + Q(Δt)`, module doc of
//!   [`super::interval`]), then every queued fix whose instant lies in the interval is fused at
//!   its end with its offset `τ = t_m − t_end ∈ (−Δt, 0]` (the per-sample filter's update with
//!   the interval's mean rate and acceleration; `τ = 0` when the fixes are on the interval
//!   grid, as mocap frames at a multiple of the fusion rate are).
//!
//! A fix (position or pose) is queued when it is delivered, with its instant `t_m = t −
//! latency_s`; by the time the horizon reaches `t_m` every fix of latency up to `delay_s` has
//! arrived, so each is fused at its own instant, in order, once.
//!
//! # Output predictor
//!
//! After each filter step the output states still ahead of the horizon are corrected by the
//! difference between the filter's posterior `x̂(t_h)` and the output state stored at `t_h`,
//! `(p_o, v_o, R_o)`: the predicted trajectory since `t_h` is moved rigidly, which is exact for
//! the IMU-integrated path (the body-frame deltas do not depend on where the path starts):
//!
//! ```text
//! δR = R̂ R_oᵀ,   s = t_o − t_h
//! R ← δR R,   v ← v̂ + δR (v − v_o − g_I s) + g_I s
//! p ← p̂ + v̂ s + δR (p − p_o − v_o s − ½ g_I s²) + ½ g_I s²
//! ```
//!
//! EKF2 instead feeds the difference back through a complementary filter (time constants of a
//! few tenths of a second), which smooths the output at the price of a lag; here the output
//! equals the per-sample propagation of the newest posterior, which is what the replaying
//! filter computes by re-propagating. The open interval is re-expressed for the filter's new
//! bias. The present state is the last interval end composed with the open interval: `O(1)`
//! to read.
//!
//! # Cost
//!
//! Per IMU sample: one small-angle exponential, one quaternion product, one rotation. Per
//! filter step (100 Hz by default): one block covariance propagation and the queued updates.
//! The replaying filter spends one covariance propagation per IMU sample and per sample of
//! latency replayed for each fix.
//!
//! # Covariance
//!
//! [`HorizonEstimator::covariance`] is the filter's, at the horizon `t_h`;
//! [`HorizonEstimator::present_covariance`] propagates it through the intervals since (the
//! closed ones and the open one), the uncertainty of the present state (computed on request
//! only).
//!
//! Fixes that fail at the horizon (gate, numerical failure) are skipped and counted
//! ([`HorizonEstimator::rejected`]): by then the caller has moved on.
//!
//! # Time
//!
//! The instants (the latest sample `t`, the horizon `t_h`, interval ends, fix instants) are
//! [`Time`]s, and only their differences (`s`, `τ`, the delay test) enter the filter's
//! arithmetic, as [`Real`]s ([`crate::real::span`]): a single-precision build keeps resolving
//! the IMU interval however long it flies.

use crate::real::{span, Real, Time};

use super::history;
use super::interval::{log_small, Delta};
use super::output::Output;
use super::propagate::{renormalise, Cov, ImuSample, Nominal, N_ERR};
use super::ring::Ring;
use super::update::{self, Form, PendingAttitude, PendingPosition};
use super::{
    ConfigError, EstimatorConfig, EstimatorError, Init, PoseMeasurement, PositionMeasurement,
    TIME_TOL,
};
use crate::math::{clamp, euler_321, wrap_pi, yaw_321};
use crate::state::State;
use core::mem::MaybeUninit;
use nalgebra::{UnitQuaternion, Vector3};

/// Capacity of [`HorizonEstimator`]'s default rings: 32 intervals (the horizon may lag up to
/// 31 fusion periods: 310 ms at 100 Hz) and 32 queued fixes.
pub const DEFAULT_CAPACITY: usize = 32;

/// The horizon filter's timing on top of the EKF's tuning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HorizonConfig {
    /// The error-state EKF's noise, gate and initial uncertainty.
    pub filter: EstimatorConfig,
    /// Length of a fusion interval, s (EKF2: 10 ms). Intervals close on the first IMU sample
    /// at or past it.
    pub fusion_period_s: Real,
    /// How far the horizon stays behind the latest IMU sample, s: the oldest latency a fix may
    /// have (a fix older than the horizon is refused).
    pub delay_s: Real,
}

impl Default for HorizonConfig {
    fn default() -> Self {
        HorizonConfig {
            filter: EstimatorConfig::default(),
            fusion_period_s: 0.01,
            delay_s: 0.02,
        }
    }
}

impl HorizonConfig {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.filter.validate()?;
        if !self.fusion_period_s.is_finite() {
            return Err(ConfigError::NotFinite("fusion_period_s"));
        }
        if self.fusion_period_s <= 0.0 {
            return Err(ConfigError::NotPositive("fusion_period_s"));
        }
        if !self.delay_s.is_finite() {
            return Err(ConfigError::NotFinite("delay_s"));
        }
        if self.delay_s < 0.0 {
            return Err(ConfigError::Negative("delay_s"));
        }
        Ok(())
    }
}

/// A closed interval waiting for the horizon: its deltas and the output state at its end.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Closed {
    delta: Delta,
    end: Output,
}

/// A fix waiting for the horizon.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Queued {
    t: Time,
    position: Option<(Vector3<Real>, Vector3<Real>)>,
    attitude: Option<(UnitQuaternion<Real>, Real)>,
}

/// The error-state EKF on a delayed horizon with an output predictor (module doc). `N` is the
/// capacity of its rings (closed intervals and queued fixes). Memory: about `N × 0.37 kB`
/// plus 2.4 kB (14 kB for the default 32; a little over half in single precision), all inline.
#[derive(Clone, Debug)]
pub struct HorizonEstimator<const N: usize = DEFAULT_CAPACITY> {
    cfg: HorizonConfig,
    /// The filter at the horizon.
    x: Nominal,
    p: Cov,
    /// The horizon: the end of the last consumed interval, s.
    t_h: Time,
    closed: Ring<Closed, N>,
    queue: Ring<Queued, N>,
    /// The output state at the newest interval end.
    base: Output,
    /// The open interval since `base`.
    open: Delta,
    /// The latest sample (its rates are the output's).
    last: Option<ImuSample>,
    /// Time of the latest sample, s.
    t: Time,
    yaw: Real,
    rejected: u32,
    fused: u32,
}

/// An interval of all zeros (its quaternion too: a placeholder, never read).
const ZERO_DELTA: Delta = Delta {
    dq: history::ZERO_NOMINAL.q,
    dv: history::ZERO3,
    dp: history::ZERO3,
    dt: 0.0,
    bg: history::ZERO3,
    ba: history::ZERO3,
    last: history::ZERO3,
    samples: 0,
};

/// An output instant of all zeros (a placeholder, never read).
const ZERO_OUTPUT: Output = Output {
    t: 0.0,
    p: history::ZERO3,
    v: history::ZERO3,
    q: history::ZERO_NOMINAL.q,
};

impl<const N: usize> HorizonEstimator<N> {
    /// A filter of all zeros (not usable: the configuration and a reset follow). A constant,
    /// so [`HorizonEstimator::new_in`] writes it as a fill of the caller's memory, never as a
    /// whole filter on the stack.
    const BLANK: Self = HorizonEstimator {
        cfg: HorizonConfig {
            filter: super::Estimator::<2>::BLANK.cfg,
            fusion_period_s: 0.0,
            delay_s: 0.0,
        },
        x: history::ZERO_NOMINAL,
        p: history::ZERO_COV,
        t_h: 0.0,
        closed: Ring::filled(Closed {
            delta: ZERO_DELTA,
            end: ZERO_OUTPUT,
        }),
        queue: Ring::filled(Queued {
            t: 0.0,
            position: None,
            attitude: None,
        }),
        base: ZERO_OUTPUT,
        open: ZERO_DELTA,
        last: None,
        t: 0.0,
        yaw: 0.0,
        rejected: 0,
        fused: 0,
    };

    /// [`HorizonEstimator::new`] built directly in `slot` (static or caller-provided memory):
    /// the by-value filter (about `N × 0.4 kB`) is copied through the stack several times by
    /// an optimised build, which a flight controller's task stack cannot hold. Everything is
    /// checked before `slot` is written; on an error `slot` is left as it was.
    pub fn new_in<'a>(
        slot: &'a mut MaybeUninit<Self>,
        cfg: HorizonConfig,
        init: &Init,
    ) -> Result<&'a mut Self, EstimatorError> {
        const { assert!(N >= 2, "the horizon filter's rings need at least 2 entries") };
        cfg.validate()?;
        init.std.validate()?;
        init.check_finite()?;
        let e = slot.write(Self::BLANK);
        e.cfg = cfg;
        // Cannot fail after the checks above: the initial covariance is diagonal with finite,
        // positive variances (`InitialStd::validate` checks the squares too).
        e.reset(init)?;
        Ok(e)
    }

    /// A filter started from `init` (validated, as [`crate::estimator::Estimator::new`]).
    pub fn new(cfg: HorizonConfig, init: &Init) -> Result<Self, EstimatorError> {
        const { assert!(N >= 2, "the horizon filter's rings need at least 2 entries") };
        cfg.validate()?;
        let mut e = HorizonEstimator { cfg, ..Self::BLANK };
        e.reset(init)?;
        Ok(e)
    }

    /// Forget the past and start again from `init` at time 0 (diagonal initial covariance
    /// from `init.std`).
    pub fn reset(&mut self, init: &Init) -> Result<(), EstimatorError> {
        init.std.validate()?;
        self.reset_with_covariance(init, &init.covariance())
    }

    /// Forget the past and start again from `init`'s state and biases at time 0 with the full
    /// covariance `p0` (symmetric positive definite, error-state order `[dp, dv, dtheta, dbg,
    /// dba]`; `init.std` unused), as [`crate::estimator::Estimator::reset_with_covariance`].
    pub fn reset_with_covariance(&mut self, init: &Init, p0: &Cov) -> Result<(), EstimatorError> {
        init.check_finite()?;
        if p0.iter().any(|v| !v.is_finite()) {
            return Err(EstimatorError::NonFinite("initial covariance"));
        }
        if (p0 - p0.transpose()).abs().max() > super::ASYMMETRY_OF_ROUNDING * p0.abs().max()
            || p0.cholesky().is_none()
        {
            return Err(EstimatorError::Numerical("initial covariance (not SPD)"));
        }
        let st = &init.state;
        let q = UnitQuaternion::from_euler_angles(st.phi, st.theta, st.psi);
        self.x = Nominal {
            p: st.position(),
            v: q * st.velocity_body(),
            q,
            bg: init.gyro_bias,
            ba: init.accel_bias,
        };
        // The propagation reads the upper triangle as the lower one (`interval`): a covariance
        // symmetric only to round-off is kept as its symmetric part, so every build (the host's
        // two-column form and the processor's by columns) propagates the same numbers.
        // Bits, not values, are compared: `-0.0` and `0.0` mirrored would differ in a sum's sign.
        let mirrored =
            (0..N_ERR).all(|i| (0..i).all(|j| p0[(i, j)].to_bits() == p0[(j, i)].to_bits()));
        self.p = if mirrored {
            *p0
        } else {
            Cov::from_fn(|i, j| 0.5 * p0[(i, j)] + 0.5 * p0[(j, i)])
        };
        self.t_h = 0.0;
        self.closed.clear();
        self.queue.clear();
        self.base = Output::of(0.0, &self.x);
        self.open = Delta::start(&self.x.bg, &self.x.ba, &Vector3::zeros());
        self.last = None;
        self.t = 0.0;
        self.yaw = st.psi;
        self.rejected = 0;
        self.fused = 0;
        Ok(())
    }

    /// Take one IMU sample: accumulate it, close the interval when it is full, and let the
    /// horizon consume every closed interval at least `delay_s` old. Refused (nothing changed)
    /// if a number is not finite, `dt` is not in `(0, max_imu_dt]` or the interval accumulated
    /// with the sample is not finite; an error of the filter's own propagation is
    /// [`EstimatorError::Numerical`].
    pub fn propagate(&mut self, s: &ImuSample) -> Result<(), EstimatorError> {
        // One sum for the common case (finite only if every number is, or near the float's
        // range); the reading at fault is named when it is not.
        let (g, a) = (&s.gyro, &s.accel);
        if !((g.x + g.y + g.z) + (a.x + a.y + a.z) + s.dt).is_finite() {
            if g.iter().any(|v| !v.is_finite()) {
                return Err(EstimatorError::NonFinite("gyro"));
            }
            if a.iter().any(|v| !v.is_finite()) {
                return Err(EstimatorError::NonFinite("accel"));
            }
            if !s.dt.is_finite() {
                return Err(EstimatorError::NonFinite("dt"));
            }
        }
        let max = self.cfg.filter.max_imu_dt;
        if !(s.dt > 0.0 && s.dt <= max) {
            return Err(EstimatorError::BadInterval { dt: s.dt, max });
        }
        let accumulated = match self.last {
            Some(prev) => self.open.try_add(&prev, s),
            None => {
                // The first sample: the trapezoid has only this one at both ends.
                let mut open = Delta::start(&self.x.bg, &self.x.ba, &s.accel);
                let ok = open.try_add(s, s);
                if ok {
                    self.open = open;
                }
                ok
            }
        };
        // A finite but absurd sample (a gyro of 1e300 rad/s) overflows the deltas: refused
        // here, so the output predictor and the closed intervals never hold it.
        if !accumulated {
            return Err(EstimatorError::NonFinite("accumulated interval"));
        }
        self.last = Some(*s);
        self.t += Time::from(s.dt);
        if self.open.dt >= self.cfg.fusion_period_s - TIME_TOL {
            if self.closed.is_full() {
                // The horizon may lag at most N intervals: the oldest is consumed early.
                self.consume()?;
            }
            self.close(s);
        }
        while let Some(c) = self.closed.front() {
            if span(c.end.t, self.t) < self.cfg.delay_s - TIME_TOL {
                break;
            }
            self.consume()?;
        }
        Ok(())
    }

    /// Close the open interval after the sample `s`.
    ///
    /// The entry is written field by field in its ring slot and the next interval
    /// restarted in place: built by value, each would be assembled on the stack and copied.
    fn close(&mut self, s: &ImuSample) {
        let Some(c) = self.closed.push_slot() else {
            // `propagate` consumes the oldest interval first when the ring is full.
            return;
        };
        c.end = self.base.then(&self.open, self.cfg.filter.gravity);
        c.delta = self.open;
        self.base = Output {
            q: renormalise(c.end.q),
            ..c.end
        };
        self.open.restart(&self.x.bg, &self.x.ba, &s.accel);
        self.refresh_yaw();
    }

    /// The horizon consumes the oldest closed interval: propagate, fuse the fixes of its
    /// span, correct the output ahead.
    ///
    /// The entry is read in the slot it leaves (rebiased there) and only its end state copied
    /// out, for the correction of the entries behind it.
    fn consume(&mut self) -> Result<(), EstimatorError> {
        let Some(c) = self.closed.pop_slot() else {
            return Ok(());
        };
        let g = self.cfg.filter.gravity;
        // Its next trapezoid's start is never read again: the deltas only.
        c.delta.rebias_deltas(&self.x.bg, &self.x.ba);
        // The interval's rotation vector, shared by its transition and its mean rate.
        let phi = log_small(&c.delta.dq);
        let x = c.delta.apply(&self.x, g);
        if !x.is_finite()
            || !Self::propagate_covariance(&self.x, &mut self.p, &self.cfg, &c.delta, &phi)
        {
            return Err(EstimatorError::Numerical("propagation"));
        }
        self.x = x;
        self.t_h = c.end.t;
        // The fixes of (t_h − Δt, t_h], at t_h with their offset; the interval's mean rate and
        // specific force extrapolate.
        let mean = ImuSample {
            gyro: c.delta.mean_rate_of(&phi) + self.x.bg,
            accel: c.delta.mean_specific_force_end() + self.x.ba,
            dt: c.delta.dt,
        };
        let end = c.end;
        while let Some(m) = self.queue.front().copied() {
            if m.t > self.t_h + Time::from(TIME_TOL) {
                break;
            }
            self.queue.pop();
            self.fuse_now(&m, Some(&mean));
        }
        let to = Output::of(self.t_h, &self.x);
        let dr = Output::turn(&end, &to);
        for o in self.closed.iter_mut() {
            o.end.correct(&end, &to, &dr, g);
        }
        self.base.correct(&end, &to, &dr, g);
        if let Some(s) = self.last {
            self.open.rebias(&self.x.bg, &self.x.ba, &s.accel);
        }
        Ok(())
    }

    /// `P ← F P Fᵀ + Q` over the interval `d` (rotation vector `phi`) from the filter's state
    /// at its start, in place; `false`, `P` unchanged, when the result would not be finite. Not
    /// inlined: its frame (the transition's blocks and the first rows of `F P`) and the
    /// updates' that follow do not nest. The filter's parts are passed apart, so the interval `d` may be lent from its ring slot.
    #[inline(never)]
    fn propagate_covariance(
        x: &Nominal,
        p: &mut Cov,
        cfg: &HorizonConfig,
        d: &Delta,
        phi: &Vector3<Real>,
    ) -> bool {
        d.transition_of(x, phi).propagate(p, &cfg.filter)
    }

    /// Fuse `m` into the filter at the horizon (`τ = m.t − t_h`). A mocap frame is one 6-D
    /// update; with a gate (which judges each 3-D fix) its position, then its attitude, each
    /// its own update. A failure (counted in [`HorizonEstimator::rejected`]) leaves the rest.
    #[inline(never)]
    fn fuse_now(&mut self, m: &Queued, mean: Option<&ImuSample>) {
        // A fix on the interval grid (within the instants' tolerance) is at the horizon: `τ = 0`
        // exactly, so its measurement model is a selection of the state.
        let tau = match clamp(span(self.t_h, m.t), Real::NEG_INFINITY, 0.0) {
            t if t >= -TIME_TOL => 0.0,
            t => t,
        };
        let cfg = &self.cfg.filter;
        let (x, p) = (&mut self.x, &mut self.p);
        let pos = m.position.map(|(z, var)| PendingPosition { z, var, tau });
        let att = m.attitude.map(|(q, var)| PendingAttitude { q, var, tau });
        let ok = match (pos, att) {
            (Some(pp), Some(pa)) if !cfg.innovation_gate.is_finite() => {
                update::fuse_pose_standard(x, p, &pp, &pa, mean, cfg).is_ok()
            }
            _ => {
                let mut ok = true;
                if let Some(pp) = pos {
                    ok &= update::fuse_position_in(x, p, &pp, mean, cfg, Form::Standard).is_ok();
                }
                if let Some(pa) = att {
                    ok &= update::fuse_attitude_in(x, p, &pa, mean, cfg, Form::Standard).is_ok();
                }
                ok
            }
        };
        if ok {
            self.fused += 1;
        } else {
            self.rejected += 1;
        }
    }

    /// Queue a fix of the instant `t − latency_s`.
    fn enqueue(&mut self, latency_s: Real, m: Queued) -> Result<(), EstimatorError> {
        let t_m = self.t - Time::from(latency_s);
        if t_m < self.t_h - Time::from(TIME_TOL) {
            return Err(EstimatorError::TooOld {
                latency_s,
                covered_s: span(self.t_h, self.t),
            });
        }
        let m = Queued { t: t_m, ..m };
        if span(self.t_h, t_m).abs() <= TIME_TOL {
            // The instant the filter is at: fused now, the output ahead corrected.
            let from = Output::of(self.t_h, &self.x);
            self.fuse_now(&m, None);
            let to = Output::of(self.t_h, &self.x);
            let g = self.cfg.filter.gravity;
            let dr = Output::turn(&from, &to);
            for o in self.closed.iter_mut() {
                o.end.correct(&from, &to, &dr, g);
            }
            self.base.correct(&from, &to, &dr, g);
            if let Some(s) = self.last {
                self.open.rebias(&self.x.bg, &self.x.ba, &s.accel);
            }
            return Ok(());
        }
        if self.queue.is_full() {
            return Err(EstimatorError::QueueFull);
        }
        if let Some(last) = self.queue.len().checked_sub(1).map(|k| self.queue.get(k).t) {
            if t_m < last - Time::from(TIME_TOL) {
                // Fixes are fused in the order of their instants.
                return Err(EstimatorError::TooOld {
                    latency_s,
                    covered_s: span(last, self.t),
                });
            }
        }
        self.queue.push(m);
        Ok(())
    }

    /// Queue a position fix of the state `m.latency_s` before the latest IMU sample; it is
    /// fused when the horizon reaches its instant.
    pub fn update_position(&mut self, m: &PositionMeasurement) -> Result<(), EstimatorError> {
        update::check_position(m)?;
        self.enqueue(
            m.latency_s,
            Queued {
                t: 0.0,
                position: Some((m.position, m.std.component_mul(&m.std))),
                attitude: None,
            },
        )
    }

    /// Queue a mocap frame (position then attitude, fused together at its instant).
    pub fn update_pose(&mut self, m: &PoseMeasurement) -> Result<(), EstimatorError> {
        update::check_pose(m)?;
        self.enqueue(
            m.latency_s,
            Queued {
                t: 0.0,
                position: Some((m.position, m.position_std.component_mul(&m.position_std))),
                attitude: Some((renormalise(m.attitude), m.attitude_std * m.attitude_std)),
            },
        )
    }

    /// The output predictor's state now: the last interval end composed with the open interval.
    pub fn output(&self) -> Nominal {
        let o = self.base.then(&self.open, self.cfg.filter.gravity);
        Nominal {
            p: o.p,
            v: o.v,
            q: renormalise(o.q),
            bg: self.x.bg,
            ba: self.x.ba,
        }
    }

    /// Follow the yaw of the newest interval end (continuously unwrapped; an interval turns
    /// far less than pi, and [`HorizonEstimator::state`] unwraps the open interval's turn
    /// against it).
    fn refresh_yaw(&mut self) {
        self.yaw += wrap_pi(yaw_321(&self.base.q) - self.yaw);
    }

    /// The present estimate in the paper's state convention (as
    /// [`crate::estimator::Estimator::state`]).
    pub fn state(&self) -> State {
        let x = self.output();
        let (phi, theta, psi) = euler_321(&x.q);
        let rates = self.last.map_or(Vector3::zeros(), |s| s.gyro - x.bg);
        let mut s = State {
            phi,
            theta,
            psi: self.yaw + wrap_pi(psi - self.yaw),
            ..State::default()
        };
        s.set_rates(rates);
        s.set_position(x.p);
        s.set_velocity_body(x.q.inverse() * x.v);
        s
    }

    /// The filter's nominal state at the horizon.
    pub fn nominal(&self) -> &Nominal {
        &self.x
    }

    /// The filter's covariance at the horizon, order `[dp, dv, dtheta, dbg, dba]`.
    pub fn covariance(&self) -> &Cov {
        &self.p
    }

    /// The covariance of the present output state: the horizon's propagated through the closed
    /// intervals ahead and the open one (computed on each call); all NaN if a propagation would
    /// not be finite.
    pub fn present_covariance(&self) -> Cov {
        let mut x = self.x;
        let mut p = self.p;
        let mut step = |d: &Delta| {
            if !d.transition(&x).propagate(&mut p, &self.cfg.filter) {
                p = Cov::from_element(Real::NAN);
            }
            x = d.apply(&x, self.cfg.filter.gravity);
        };
        for k in 0..self.closed.len() {
            step(&self.closed.get(k).delta);
        }
        if self.open.dt > 0.0 {
            step(&self.open);
        }
        p
    }

    /// Estimated gyro bias, rad/s.
    pub fn gyro_bias(&self) -> Vector3<Real> {
        self.x.bg
    }

    /// Estimated accelerometer bias, m/s^2.
    pub fn accel_bias(&self) -> Vector3<Real> {
        self.x.ba
    }

    /// Time of the latest IMU sample since initialisation, s.
    pub fn time(&self) -> Time {
        self.t
    }

    /// The horizon: the instant of the filter's state, s.
    pub fn horizon(&self) -> Time {
        self.t_h
    }

    /// Fixes fused so far.
    pub fn fused(&self) -> u32 {
        self.fused
    }

    /// Fixes that failed at the horizon (gate or numerical failure) and were skipped.
    pub fn rejected(&self) -> u32 {
        self.rejected
    }

    /// The configuration in use.
    pub fn config(&self) -> &HorizonConfig {
        &self.cfg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_is_inline_and_linear_in_the_capacity() {
        // What the struct doc promises: about 0.37 kB per ring entry and 2.4 kB besides, no
        // heap (in f64: 368 B and 2,432 B; in f32 alignment keeps them a little over half,
        // 200 B and 1,248 B).
        let (big, small) = (
            core::mem::size_of::<HorizonEstimator<32>>(),
            core::mem::size_of::<HorizonEstimator<8>>(),
        );
        let per = (big - small) as Real / 24.0;
        let fixed = small as Real - 8.0 * per;
        let scale = core::mem::size_of::<Real>() as Real / 8.0;
        assert!(
            (360.0 * scale..410.0 * scale).contains(&per),
            "{per} bytes per entry"
        );
        assert!(
            (2400.0 * scale..2550.0 * scale).contains(&fixed),
            "{fixed} bytes besides the rings"
        );
    }

    /// A hover's IMU sample at 500 Hz.
    fn hover_sample(gravity: Real) -> ImuSample {
        ImuSample {
            gyro: Vector3::zeros(),
            accel: Vector3::new(0.0, 0.0, gravity),
            dt: 0.002,
        }
    }

    #[test]
    fn an_absurd_finite_sample_is_refused_and_changes_nothing() {
        let init = Init::new(State::at_rest(Vector3::new(1.0, 2.0, 3.0), 0.5));
        let cfg = HorizonConfig::default();
        let ok = hover_sample(cfg.filter.gravity);
        let mut e = <HorizonEstimator>::new(cfg, &init).unwrap();
        for _ in 0..20 {
            e.propagate(&ok).unwrap();
        }
        let (before, p_before, t_before) = (e.output(), *e.covariance(), e.time());
        // Finite, but its rotation over one sample overflows the interval's deltas.
        let absurd = ImuSample {
            gyro: Vector3::new(Real::MAX / 10.0, 0.0, 0.0),
            ..ok
        };
        assert_eq!(
            e.propagate(&absurd),
            Err(EstimatorError::NonFinite("accumulated interval"))
        );
        assert_eq!(
            (e.output(), *e.covariance(), e.time()),
            (before, p_before, t_before)
        );
        // The filter goes on as if the sample had not come: every later step is finite.
        for _ in 0..100 {
            e.propagate(&ok).unwrap();
        }
        let s = e.state();
        assert!(s.position().iter().all(|v| v.is_finite()), "{s:?}");
        assert!((s.position() - Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-9);
    }

    #[test]
    fn a_covariance_symmetric_to_round_off_is_kept_symmetric() {
        let init = Init::new(State::at_rest(Vector3::new(1.0, 2.0, 3.0), 0.5));
        let cfg = HorizonConfig::default();
        let mut p0 = init.covariance();
        for i in 0..15 {
            for j in 0..i {
                p0[(i, j)] = 1e-4 / (1 + i + j) as Real;
                p0[(j, i)] = p0[(i, j)];
            }
        }
        let exact = p0;
        // Within the accepted tolerance, but not exactly symmetric.
        p0[(3, 1)] *= 1.0 + 4.0 * Real::EPSILON;
        assert_ne!(p0, p0.transpose());
        let mut e = <HorizonEstimator>::new(cfg, &init).unwrap();
        e.reset_with_covariance(&init, &p0).unwrap();
        let p = *e.covariance();
        assert_eq!(p, p.transpose());
        assert!((p - exact).abs().max() <= 4.0 * Real::EPSILON * exact.abs().max());
        let ok = hover_sample(cfg.filter.gravity);
        for _ in 0..40 {
            e.propagate(&ok).unwrap();
        }
        let p = *e.covariance();
        assert_eq!(p, p.transpose(), "propagated from a symmetric start");
        // An exactly symmetric start is taken as it is.
        e.reset_with_covariance(&init, &exact).unwrap();
        assert_eq!(*e.covariance(), exact);
    }

    #[test]
    fn built_in_place_is_built_by_value() {
        let init = Init::new(State::at_rest(Vector3::new(1.0, 2.0, 3.0), 0.5));
        let cfg = HorizonConfig::default();
        let ok = hover_sample(cfg.filter.gravity);
        let mut by_value = HorizonEstimator::<8>::new(cfg, &init).unwrap();
        let mut slot = MaybeUninit::uninit();
        let in_place = HorizonEstimator::<8>::new_in(&mut slot, cfg, &init).unwrap();
        for _ in 0..50 {
            by_value.propagate(&ok).unwrap();
            in_place.propagate(&ok).unwrap();
        }
        assert_eq!(by_value.output(), in_place.output());
        assert_eq!(by_value.covariance(), in_place.covariance());
        assert_eq!(by_value.fused(), in_place.fused());
        // A bad configuration is refused before the slot is written.
        let mut slot = MaybeUninit::<HorizonEstimator<8>>::uninit();
        let bad = HorizonConfig {
            delay_s: -1.0,
            ..cfg
        };
        assert!(HorizonEstimator::<8>::new_in(&mut slot, bad, &init).is_err());
        // A std whose square is not a finite positive variance is refused by name.
        for (std, want) in [
            (1e200, ConfigError::NotFinite("initial_std.position")),
            (1e-200, ConfigError::NotPositive("initial_std.position")),
        ] {
            let mut odd = init;
            odd.std.position = std as Real;
            let got = HorizonEstimator::<8>::new_in(&mut slot, cfg, &odd).err();
            assert_eq!(got, Some(EstimatorError::Config(want)), "{std}");
        }
    }

    #[test]
    fn a_bad_timing_is_refused_by_name() {
        let init = Init::new(State::default());
        let bad = |cfg: HorizonConfig| <HorizonEstimator>::new(cfg, &init).err();
        let d = HorizonConfig::default;
        assert_eq!(
            bad(HorizonConfig {
                fusion_period_s: 0.0,
                ..d()
            }),
            Some(EstimatorError::Config(ConfigError::NotPositive(
                "fusion_period_s"
            )))
        );
        assert_eq!(
            bad(HorizonConfig {
                delay_s: Real::NAN,
                ..d()
            }),
            Some(EstimatorError::Config(ConfigError::NotFinite("delay_s")))
        );
        assert_eq!(
            bad(HorizonConfig {
                delay_s: -0.01,
                ..d()
            }),
            Some(EstimatorError::Config(ConfigError::Negative("delay_s")))
        );
    }
}
