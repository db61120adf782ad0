//! The state estimator that flies on the vehicle: an error-state (multiplicative) extended
//! Kalman filter fusing IMU samples with delayed position and attitude fixes into the
//! [`State`] the controllers consume (plant -> sensors -> estimator -> controller,
//! `docs/src/design/estimator.md`; the state convention is `docs/src/design/paper.md`'s).
//!
//! # Model
//!
//! Nominal state: inertial position `p` (m, z up), inertial velocity `v` (m/s), attitude as a
//! unit quaternion `q` (body to inertial, `R(q)` equal to the 3-2-1 Euler rotation of
//! [`crate::model::rotation_body_to_inertial`]), gyro bias `b_g` (rad/s), accelerometer bias
//! `b_a` (m/s²). The IMU measures, in body axes,
//!
//! ```text
//! ω_m = ω + b_g + n_g          f_m = Rᵀ (a − g_I) + b_a + n_a,     g_I = [0, 0, −g]
//! ```
//!
//! so a level vehicle at rest reads `f_m = [0, 0, +g]` (equivalently, gravity in body axes is
//! `Rᵀ g_I = [g s(θ), −g s(φ) c(θ), −g c(φ) c(θ)]`, the term of eq. (4)'s body-velocity rows).
//! Kinematics: `ṗ = v`, `v̇ = R (f_m − b_a − n_a) + g_I`, `q̇ = ½ q ⊗ (ω_m − b_g − n_g)`,
//! `ḃ_g = w_g`, `ḃ_a = w_a`. No vehicle model (mass, thrust, drag) enters: the filter is
//! driven by the IMU alone, so model mismatch in the controller cannot bias it.
//!
//! Error state (15): `δx = [δp, δv, δθ, δb_g, δb_a]` with `p = p̂ + δp`, `v = v̂ + δv`,
//! `q = q̂ ⊗ Exp(δθ)` (δθ a *local*, body-axis rotation vector: no Euler singularity inside the
//! filter), `b = b̂ + δb`. The Euler angles exist only at the output.
//!
//! # Discretisation
//!
//! Each [`ImuSample`] holds the readings at its instant `t_k` and `dt_k = t_k − t_{k−1}`. The
//! interval `[t_{k−1}, t_k]` is integrated with the mid-point (trapezoidal) rule on the
//! previous and current sample, `h = dt_k`:
//!
//! ```text
//! ω̄ = (ω_{k−1} + ω_k)/2 − b_g,   ΔR = Exp(ω̄ h),   R₁ = R₀ ΔR
//! ā = ½ [R₀ (f_{k−1} − b_a) + R₁ (f_k − b_a)] + g_I
//! p₁ = p₀ + v₀ h + ½ ā h²,   v₁ = v₀ + ā h,   biases held
//! ```
//!
//! Second order: with exact samples the error after a fixed time falls as `h²` (the tests
//! measure the order). The first interval after initialisation has no previous sample and uses
//! the current one at both ends.
//!
//! # Jacobian
//!
//! `F = ∂δx₁/∂δx₀` is the exact first-order Jacobian of that step (checked against central
//! finite differences). With `f̃ = f − b_a`, `J_r` the right Jacobian of SO(3):
//!
//! ```text
//! δθ₁ = ΔRᵀ δθ₀ − J_r(ω̄h) h δb_g
//! δā  = A_θ δθ₀ + A_g δb_g + A_a δb_a,
//!       A_θ = −½ (R₀[f̃_{k−1}]× + R₁[f̃_k]× ΔRᵀ),  A_g = ½ R₁[f̃_k]× J_r h,  A_a = −½ (R₀ + R₁)
//! δv₁ = δv₀ + h δā,   δp₁ = δp₀ + h δv₀ + ½ h² δā,   δb₁ = δb₀
//! ```
//!
//! and `P ← F P Fᵀ + Q`, symmetrised.
//!
//! # Noise
//!
//! The data sheet gives densities: gyro `σ_g` (rad/s/√Hz), accelerometer `σ_a` (m/s²/√Hz),
//! bias random walks `σ_bg` (rad/s²/√Hz) and `σ_ba` (m/s³/√Hz). A white noise of density `σ`
//! sampled every `h` has per-sample standard deviation `σ/√h` (what a simulator must draw), and
//! integrated over `h` it adds variance `σ² h`. Per interval, per axis:
//!
//! ```text
//! Q_θθ = σ_g² h          Q_vv = σ_a² h,   Q_pv = σ_a² h²/2,   Q_pp = σ_a² h³/3
//! Q_bg = σ_bg² h         Q_ba = σ_ba² h
//! ```
//!
//! (`R n_a` is isotropic, so the velocity blocks need no rotation.) Neglected: the bias
//! random walk's own integration into `δθ`, `δv` (relative size `(σ_b/σ) h` ≈ 1e-4 or less for
//! `h ≤ 10 ms`), and the gyro noise's cross term into `δv` through `[f]×` (relative size
//! `|f| σ_g h / σ_a` ≈ 3e-3 at 250 Hz).
//!
//! # Updates
//!
//! Position: `z = p(t_m) + n`, `n ~ N(0, diag(σ²))`, predicted as `p + v τ + ½ a τ²` from the
//! stored entry at or before `t_m` (`τ` the offset, under one IMU interval), `H = [I, τ I, 0,
//! 0, 0]`. Attitude: `z = q(t_m) ⊗ Exp(n)`, residual `r = Log(q̂(t_m)⁻¹ ⊗ z)` with
//! `q̂(t_m) = q̂ ⊗ Exp((ω − b_g) τ)`, `H_θ = Exp((ω − b_g) τ)ᵀ`. Both use the Joseph form
//! `P = (I − KH) P (I − KH)ᵀ + K R Kᵀ`, then the injection `x̂ ← x̂ ⊞ δx̂` and the reset
//! `P ← G P Gᵀ`, `G_θθ = I − [½ δθ̂]×`; the diagonal is floored at
//! [`EstimatorConfig::variance_floor`]. An optional chi-square gate on the NIS refuses outliers.
//!
//! # Latency
//!
//! A measurement describes the state at `t_m = t_now − latency`, `t_now` the instant of the
//! latest IMU sample. The filter keeps the last `N` IMU instants in a ring buffer (prior state
//! and covariance, the sample, and the measurements fused there). A delayed measurement is
//! attached to the newest instant at or before `t_m`; the filter restores that instant's prior,
//! applies its measurements, and re-propagates every later sample, re-applying the
//! measurements stored on the way. That is the same estimate as if every measurement had arrived
//! on time (out-of-order arrivals included). The span covered is `(N − 1)` IMU intervals
//! ([`Estimator::max_latency`]); an older measurement is refused with
//! [`EstimatorError::TooOld`]. Dropouts are simply measurements that never arrive.
//! Cost: one re-propagation per IMU interval of latency. A mocap frame's position and
//! attitude are one [`Estimator::update_pose`] (one replay for both, bit-equal to the two
//! updates in turn: `fusion.rs`). The covariance propagation `F P Fᵀ` is computed from `F`'s
//! non-trivial blocks ([`Transition::sandwich`]) and the Joseph form from the sparse `H`
//! (`update/kalman.rs`), both equal to the dense products to rounding (tested).
//!
//! # Output
//!
//! [`Estimator::state`]: Euler 3-2-1 angles from `q̂` (yaw unwrapped continuously, as the
//! [`State`] convention wants), body rates `ω_m − b̂_g` of the latest sample, inertial position,
//! body-frame velocity `R̂ᵀ v̂`.

use crate::real::{self, Real, Time};

mod config;
mod fusion;
mod history;
pub mod horizon;
mod in_place;
pub mod interval;
mod output;
mod propagate;
mod ring;
mod update;

pub use config::{ConfigError, EstimatorConfig, InitialStd};
pub use horizon::{HorizonConfig, HorizonEstimator};
pub use propagate::{
    right_jacobian, step, step_blocks, Cov, ImuSample, Nominal, Transition, IBA, IBG, IP, ITH, IV,
    N_ERR,
};
pub use update::{
    align, AtRest, AttitudeMeasurement, PoseMeasurement, PoseReport, PositionMeasurement,
    UpdateReport,
};

use crate::math::{clamp, euler_321, wrap_pi, yaw_321};
use crate::state::State;
use history::History;
use nalgebra::{UnitQuaternion, Vector3};

/// History length of [`Estimator`]'s default: 64 IMU instants, 63 intervals of latency
/// (126 ms at 500 Hz, 63 ms at 1 kHz, 252 ms at 250 Hz).
pub const DEFAULT_HISTORY: usize = 64;

/// The largest asymmetry of an initial covariance taken as round-off, relative to its largest
/// entry: 1e-12 in f64, 64 ulps of one in f32 (a covariance computed in single precision is
/// asymmetric by a few ulps; 1e-12 is below f32's rounding and would refuse it).
#[cfg(not(feature = "f32"))]
pub(crate) const ASYMMETRY_OF_ROUNDING: Real = 1e-12;
/// The largest asymmetry of an initial covariance taken as round-off, relative to its largest
/// entry: 1e-12 in f64, 64 ulps of one in f32 (a covariance computed in single precision is
/// asymmetric by a few ulps; 1e-12 is below f32's rounding and would refuse it).
#[cfg(feature = "f32")]
pub(crate) const ASYMMETRY_OF_ROUNDING: Real = 64.0 * Real::EPSILON;

/// Times closer than this are the same instant (sums of `dt` round differently).
const TIME_TOL: Real = 1e-9;

/// Why the estimator refused an input or an operation. The filter's state is unchanged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EstimatorError {
    /// The configuration is invalid.
    Config(ConfigError),
    /// A number of the input is NaN or infinite (the input's name).
    NonFinite(&'static str),
    /// A standard deviation is zero or negative (the input's name).
    NotPositive(&'static str),
    /// The IMU interval is not in `(0, max_imu_dt]`.
    BadInterval {
        /// The sample's `dt`, s.
        dt: Real,
        /// The configured maximum, s.
        max: Real,
    },
    /// A measurement's latency is negative.
    NegativeLatency(Real),
    /// The measurement is older than the history covers.
    TooOld {
        /// The measurement's latency, s.
        latency_s: Real,
        /// The span the history covers now, s.
        covered_s: Real,
    },
    /// A measurement of the same kind is already attached to that IMU instant.
    SlotTaken(&'static str),
    /// The innovation failed the chi-square gate.
    Gated {
        /// The normalised innovation squared.
        nis: Real,
        /// The gate.
        gate: Real,
    },
    /// A computation did not give a finite, positive-definite result (what failed).
    Numerical(&'static str),
    /// The horizon filter's queue of fixes is full (more fixes within its delay than its
    /// capacity).
    QueueFull,
}

impl core::fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EstimatorError::Config(e) => write!(f, "estimator configuration: {e}"),
            EstimatorError::NonFinite(k) => write!(f, "{k}: not a finite number"),
            EstimatorError::NotPositive(k) => write!(f, "{k}: must be greater than zero"),
            EstimatorError::BadInterval { dt, max } => {
                write!(f, "IMU interval {dt} s is not in (0, {max}] s")
            }
            EstimatorError::NegativeLatency(l) => write!(f, "latency {l} s is negative"),
            EstimatorError::TooOld {
                latency_s,
                covered_s,
            } => write!(
                f,
                "measurement latency {latency_s} s exceeds the {covered_s} s the history covers"
            ),
            EstimatorError::SlotTaken(k) => {
                write!(f, "a {k} measurement is already fused at that instant")
            }
            EstimatorError::Gated { nis, gate } => {
                write!(
                    f,
                    "innovation rejected: NIS {nis:.2} above the gate {gate:.2}"
                )
            }
            EstimatorError::Numerical(what) => write!(f, "numerical failure in the {what}"),
            EstimatorError::QueueFull => {
                write!(f, "more fixes waiting for the horizon than its queue holds")
            }
        }
    }
}

impl From<ConfigError> for EstimatorError {
    fn from(e: ConfigError) -> Self {
        EstimatorError::Config(e)
    }
}

/// Where the filter starts: a [`State`] (its body rates are ignored: they come from the gyro),
/// bias estimates and their uncertainty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Init {
    /// Attitude, position and body velocity to start from.
    pub state: State,
    /// Initial gyro-bias estimate, rad/s.
    pub gyro_bias: Vector3<Real>,
    /// Initial accelerometer-bias estimate, m/s^2.
    pub accel_bias: Vector3<Real>,
    /// 1-sigma uncertainty of each group.
    pub std: InitialStd,
}

impl Init {
    /// Start from `state` with zero bias estimates and the default uncertainty.
    pub fn new(state: State) -> Self {
        Init {
            state,
            gyro_bias: Vector3::zeros(),
            accel_bias: Vector3::zeros(),
            std: InitialStd::default(),
        }
    }

    /// The diagonal initial covariance of `std` (error-state order `[dp, dv, dtheta, dbg,
    /// dba]`).
    pub fn covariance(&self) -> Cov {
        let mut p0 = Cov::zeros();
        let s = self.std;
        for (off, sd) in [
            (IP, s.position),
            (IV, s.velocity),
            (ITH, s.attitude),
            (IBG, s.gyro_bias),
            (IBA, s.accel_bias),
        ] {
            for i in 0..3 {
                p0[(off + i, off + i)] = sd * sd;
            }
        }
        p0
    }

    /// Refuse a non-finite state or bias estimate (named).
    fn check_finite(&self) -> Result<(), EstimatorError> {
        if let Some(name) = self.state.first_non_finite() {
            return Err(EstimatorError::NonFinite(name));
        }
        if self
            .gyro_bias
            .iter()
            .chain(self.accel_bias.iter())
            .any(|v| !v.is_finite())
        {
            return Err(EstimatorError::NonFinite("initial bias"));
        }
        Ok(())
    }
}

/// 1-sigma uncertainty per axis of each error-state group (square roots of `P`'s diagonal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupStd {
    /// Position, inertial axes, m.
    pub position: Vector3<Real>,
    /// Velocity, inertial axes, m/s.
    pub velocity: Vector3<Real>,
    /// Attitude, local body-axis rotation vector, rad.
    pub attitude: Vector3<Real>,
    /// Gyro bias, rad/s.
    pub gyro_bias: Vector3<Real>,
    /// Accelerometer bias, m/s^2.
    pub accel_bias: Vector3<Real>,
}

/// The error-state EKF with a history of `N` IMU instants for delayed measurements.
///
/// Memory: about `N × 2.1 kB` (`core::mem::size_of::<Estimator<N>>()`, under 140 kB for the
/// default 64, 35 kB for 16); all of it inline, no heap. Name the type with its default as
/// `<Estimator>::new(..)` or `let e: Estimator = ..` (a default const parameter is not inferred
/// from `Estimator::new` alone).
#[derive(Clone, Debug)]
pub struct Estimator<const N: usize = DEFAULT_HISTORY> {
    cfg: EstimatorConfig,
    history: History<N>,
    /// Posterior at the newest instant.
    x: Nominal,
    /// Whether the posterior covariance at the newest instant is the history's free slot
    /// (updates at that instant made it differ from its prior) rather than the newest
    /// entry's prior.
    p_free: bool,
    /// Time of the newest instant since initialisation, s.
    t: Time,
    /// Continuously unwrapped yaw of `x.q`, rad.
    yaw: Real,
}

impl<const N: usize> Estimator<N> {
    /// A filter started from `init` with configuration `cfg` (both validated).
    pub fn new(cfg: EstimatorConfig, init: &Init) -> Result<Self, EstimatorError> {
        let mut e = Estimator::blank(cfg)?;
        e.reset(init)?;
        Ok(e)
    }

    /// A filter started from `init`'s state and biases with a full covariance `p0` (symmetric
    /// positive definite, error-state order `[dp, dv, dtheta, dbg, dba]`; `init.std` unused).
    pub fn with_covariance(
        cfg: EstimatorConfig,
        init: &Init,
        p0: &Cov,
    ) -> Result<Self, EstimatorError> {
        let mut e = Estimator::blank(cfg)?;
        e.reset_with_covariance(init, p0)?;
        Ok(e)
    }

    /// A filter of all zeros, configuration included (not usable until configured and reset):
    /// all zeros, so that writing it into memory is clearing that memory.
    pub(crate) const BLANK: Self = Estimator {
        cfg: EstimatorConfig {
            gravity: 0.0,
            gyro_noise_density: 0.0,
            accel_noise_density: 0.0,
            gyro_bias_random_walk: 0.0,
            accel_bias_random_walk: 0.0,
            max_imu_dt: 0.0,
            innovation_gate: 0.0,
            variance_floor: 0.0,
            initial_std: InitialStd {
                position: 0.0,
                velocity: 0.0,
                attitude: 0.0,
                gyro_bias: 0.0,
                accel_bias: 0.0,
            },
        },
        history: History::BLANK,
        x: history::ZERO_NOMINAL,
        p_free: false,
        t: 0.0,
        yaw: 0.0,
    };

    /// A validated configuration and an empty past (not yet usable: a reset follows).
    fn blank(cfg: EstimatorConfig) -> Result<Self, EstimatorError> {
        cfg.validate()?;
        Ok(Estimator { cfg, ..Self::BLANK })
    }

    /// Forget the past and start again from `init` at time 0.
    pub fn reset(&mut self, init: &Init) -> Result<(), EstimatorError> {
        init.std.validate()?;
        self.reset_with_covariance(init, &init.covariance())
    }

    /// Forget the past and start again from `init` with covariance `p0`.
    pub fn reset_with_covariance(&mut self, init: &Init, p0: &Cov) -> Result<(), EstimatorError> {
        init.check_finite()?;
        if p0.iter().any(|v| !v.is_finite()) {
            return Err(EstimatorError::NonFinite("initial covariance"));
        }
        if (p0 - p0.transpose()).abs().max() > ASYMMETRY_OF_ROUNDING * p0.abs().max()
            || p0.cholesky().is_none()
        {
            return Err(EstimatorError::Numerical("initial covariance (not SPD)"));
        }
        let s = &init.state;
        let q = UnitQuaternion::from_euler_angles(s.phi, s.theta, s.psi);
        self.x = Nominal {
            p: s.position(),
            v: q * s.velocity_body(),
            q,
            bg: init.gyro_bias,
            ba: init.accel_bias,
        };
        self.t = 0.0;
        self.yaw = s.psi;
        self.history.clear();
        let f = self.history.free();
        *self.history.cov_mut(f) = *p0;
        let e = self.history.push_slot();
        (e.t, e.prior) = (0.0, self.x);
        (e.sample, e.position, e.attitude) = (None, None, None);
        self.p_free = false;
        Ok(())
    }

    /// Propagate over one IMU sample. Refused (state unchanged) if a number is not finite or
    /// `dt` is not in `(0, max_imu_dt]`.
    pub fn propagate(&mut self, s: &ImuSample) -> Result<(), EstimatorError> {
        if s.gyro.iter().any(|v| !v.is_finite()) {
            return Err(EstimatorError::NonFinite("gyro"));
        }
        if s.accel.iter().any(|v| !v.is_finite()) {
            return Err(EstimatorError::NonFinite("accel"));
        }
        if !s.dt.is_finite() {
            return Err(EstimatorError::NonFinite("dt"));
        }
        if !(s.dt > 0.0 && s.dt <= self.cfg.max_imu_dt) {
            return Err(EstimatorError::BadInterval {
                dt: s.dt,
                max: self.cfg.max_imu_dt,
            });
        }
        let prev = self.last_sample().unwrap_or(*s);
        let (x, f) = propagate::step_blocks(&self.x, &prev, s, self.cfg.gravity);
        // The new prior is computed in the history's free slot, from the newest entry's (no
        // 15 x 15 copied; a failure leaves only the free slot written). After updates at the
        // newest instant the posterior is in the free slot itself: the new prior goes to the
        // slot of the entry the push fills, which holds no live entry's unless the history is
        // full; then it is the oldest's, written only once a bound proves the result finite.
        let in_next = self.p_free;
        let finite = x.is_finite()
            && if in_next {
                let (src, dst) = (self.history.free(), self.history.next_slot());
                (!self.history.is_full()
                    || propagate::propagation_stays_finite(self.covariance(), &f, &self.cfg))
                    && {
                        let (p, out) = self.history.cov_pair(src, dst);
                        propagate::propagate_covariance_into(p, &f, &self.cfg, out)
                    }
            } else {
                let newest = self.newest_cov();
                let (p, out) = self.history.cov_and_free(newest);
                propagate::propagate_covariance_into(p, &f, &self.cfg, out)
            };
        if !finite {
            return Err(EstimatorError::Numerical("propagation"));
        }
        self.x = x;
        self.p_free = false;
        self.t += Time::from(s.dt);
        let e = if in_next {
            self.history.push_slot_in_next()
        } else {
            self.history.push_slot()
        };
        e.t = self.t;
        e.prior = x;
        e.sample = Some(*s);
        e.position = None;
        e.attitude = None;
        self.refresh_yaw();
        Ok(())
    }

    /// The pool slot of the newest entry's prior (the history is never empty after a reset).
    fn newest_cov(&self) -> usize {
        self.history.slot(self.history.len().saturating_sub(1))
    }

    fn last_sample(&self) -> Option<ImuSample> {
        self.history.newest().and_then(|e| e.sample)
    }

    fn refresh_yaw(&mut self) {
        let psi = yaw_321(&self.x.q);
        self.yaw += wrap_pi(psi - self.yaw);
    }

    /// The estimate in the paper's state convention: Euler 3-2-1 angles (yaw unwrapped), body
    /// rates of the latest sample minus the estimated gyro bias, inertial position, body-frame
    /// velocity.
    pub fn state(&self) -> State {
        let (phi, theta, _) = euler_321(&self.x.q);
        let rates = self
            .last_sample()
            .map_or(Vector3::zeros(), |s| s.gyro - self.x.bg);
        let mut s = State {
            phi,
            theta,
            psi: self.yaw,
            ..State::default()
        };
        s.set_rates(rates);
        s.set_position(self.x.p);
        s.set_velocity_body(self.x.q.inverse() * self.x.v);
        s
    }

    /// The nominal state (quaternion attitude, inertial velocity, biases).
    pub fn nominal(&self) -> &Nominal {
        &self.x
    }

    /// The error-state covariance, order `[dp, dv, dtheta, dbg, dba]`.
    pub fn covariance(&self) -> &Cov {
        if self.p_free {
            self.history.cov(self.history.free())
        } else {
            self.history.cov(self.newest_cov())
        }
    }

    /// 1-sigma per axis of each group.
    pub fn std(&self) -> GroupStd {
        let p = self.covariance();
        let sd = |off: usize| {
            Vector3::from_fn(|i, _| real::sqrt(clamp(p[(off + i, off + i)], 0.0, Real::MAX)))
        };
        GroupStd {
            position: sd(IP),
            velocity: sd(IV),
            attitude: sd(ITH),
            gyro_bias: sd(IBG),
            accel_bias: sd(IBA),
        }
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

    /// The oldest latency a measurement may have now, s: the span of the history
    /// (`(N − 1)` IMU intervals once it is full, less right after initialisation).
    pub fn max_latency(&self) -> Real {
        self.history.span()
    }

    /// The configuration in use.
    pub fn config(&self) -> &EstimatorConfig {
        &self.cfg
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::rotation_body_to_inertial;

    #[test]
    fn quaternion_and_euler_conventions_match_the_model() {
        let (phi, theta, psi) = (0.3, -0.5, 2.4);
        let q = UnitQuaternion::from_euler_angles(phi, theta, psi);
        let r = rotation_body_to_inertial(phi, theta, psi);
        // f32: 6.0e-8 (half an ulp of one) measured, for both.
        let e = (q.to_rotation_matrix().into_inner() - r).abs().max();
        assert!(e < crate::real::ulps(1e-15, 2.0), "{e:e}");
        let (a, b, c) = euler_321(&q);
        let e = (a - phi).abs().max((b - theta).abs()).max((c - psi).abs());
        assert!(e < crate::real::ulps(1e-14, 2.0), "{e:e}");
    }

    #[test]
    fn initial_state_comes_back_out() {
        let s = State {
            phi: 0.1,
            theta: -0.2,
            psi: 7.0, // unwrapped past 2 pi
            x: 1.0,
            y: 2.0,
            z: 3.0,
            u: 0.4,
            v: -0.3,
            w: 0.2,
            ..State::default()
        };
        let e = Estimator::<8>::new(EstimatorConfig::default(), &Init::new(s)).unwrap();
        let o = e.state();
        for (a, b) in o.to_array().iter().zip(s.to_array()) {
            // f32: 3.0e-8 measured (an ulp of the 0.4 m/s velocity through the rotation).
            assert!((a - b).abs() < crate::real::ulps(1e-13, 1.0), "{o:?}");
        }
        assert_eq!(e.max_latency(), 0.0);
    }

    #[test]
    fn a_full_initial_covariance_is_checked_and_kept() {
        let cfg = EstimatorConfig::default();
        let init = Init::new(State::default());
        let mut p0 = Cov::identity() * 1e-4;
        p0[(IP, IV)] = 5e-5;
        p0[(IV, IP)] = 5e-5;
        let e = Estimator::<4>::with_covariance(cfg, &init, &p0).unwrap();
        assert_eq!(e.covariance(), &p0);
        let refused = Some(EstimatorError::Numerical("initial covariance (not SPD)"));
        let mut indefinite = p0;
        indefinite[(IBA, IBA)] = -1e-6;
        assert_eq!(
            Estimator::<4>::with_covariance(cfg, &init, &indefinite).err(),
            refused
        );
        let mut asymmetric = p0;
        asymmetric[(IP, IV)] = 0.0;
        assert_eq!(
            Estimator::<4>::with_covariance(cfg, &init, &asymmetric).err(),
            refused
        );
        // An asymmetry at the build's rounding (the entry times 1 + 4 eps) is round-off: taken,
        // and kept as given (1e-12 relative is below f32's rounding and would refuse it).
        let mut rounded = p0;
        rounded[(IV, IP)] *= 1.0 + 4.0 * Real::EPSILON;
        assert_ne!(rounded, rounded.transpose());
        let e = Estimator::<4>::with_covariance(cfg, &init, &rounded).unwrap();
        assert_eq!(e.covariance(), &rounded);
        // Four times the bound, relative to the largest entry, is not round-off.
        let mut beyond = p0;
        beyond[(IV, IP)] += 4.0 * ASYMMETRY_OF_ROUNDING * p0.abs().max();
        assert_eq!(
            Estimator::<4>::with_covariance(cfg, &init, &beyond).err(),
            refused
        );
    }

    #[test]
    fn memory_is_inline_and_linear_in_the_history() {
        // What the struct doc promises: about 2.1 kB per instant, no heap.
        let per = (core::mem::size_of::<Estimator<64>>() - core::mem::size_of::<Estimator<16>>())
            as Real
            / 48.0;
        let total = core::mem::size_of::<Estimator<64>>();
        let scale = core::mem::size_of::<Real>() as Real / 8.0;
        assert!(
            (2000.0 * scale..2200.0 * scale).contains(&per),
            "{per} bytes per instant"
        );
        assert!((total as Real) < 140_000.0 * scale, "{total} bytes");
    }

    /// Every live entry's prior covariance, oldest first.
    fn priors<const N: usize>(e: &Estimator<N>) -> [Option<Cov>; N] {
        core::array::from_fn(|k| (k < e.history.len()).then(|| *e.history.cov(e.history.slot(k))))
    }

    #[test]
    fn a_step_after_an_update_at_the_newest_instant_propagates_the_posterior() {
        // A fix of latency 0 leaves the posterior apart from the newest prior (in the free
        // slot); the next sample must start from it and leave every stored prior as it was,
        // whether the history has room (2 samples) or is full (9 samples, 4 entries).
        let cfg = EstimatorConfig::default();
        let s = ImuSample {
            gyro: Vector3::new(0.3, -0.2, 0.5),
            accel: Vector3::new(0.4, 0.1, 9.7),
            dt: 0.004,
        };
        let fix = PositionMeasurement {
            position: Vector3::new(0.01, -0.02, 0.03),
            std: Vector3::repeat(0.01),
            latency_s: 0.0,
        };
        for samples in [2, 9] {
            let mut e = Estimator::<4>::new(cfg, &Init::new(State::default())).unwrap();
            for _ in 0..samples {
                e.propagate(&s).unwrap();
            }
            e.update_position(&fix).unwrap();
            assert!(e.p_free);
            let (x, post, before) = (*e.nominal(), *e.covariance(), priors(&e));
            let prev = e.last_sample().unwrap();
            e.propagate(&s).unwrap();
            let (_, f) = propagate::step_blocks(&x, &prev, &s, cfg.gravity);
            let mut want = Cov::zeros();
            assert!(propagate::propagate_covariance_into(
                &post, &f, &cfg, &mut want
            ));
            assert_eq!(e.covariance(), &want, "after {samples} samples");
            let after = priors(&e);
            let kept = e.history.len() - 1;
            let dropped = usize::from(samples + 1 >= 4);
            for k in 0..kept {
                assert_eq!(
                    after[k],
                    before[k + dropped],
                    "prior {k} after {samples} samples"
                );
            }
            assert_eq!(after[kept], Some(want));
        }
    }

    #[test]
    fn a_propagation_that_could_overflow_is_known_before_it_is_computed() {
        let cfg = EstimatorConfig::default();
        let s = ImuSample {
            gyro: Vector3::new(0.3, -0.2, 0.5),
            accel: Vector3::new(0.4, 0.1, 9.7),
            dt: 0.004,
        };
        let (_, f) = propagate::step_blocks(&Nominal::default(), &s, &s, cfg.gravity);
        assert!(propagate::propagation_stays_finite(
            &Cov::identity(),
            &f,
            &cfg
        ));
        let huge = Cov::identity() * (Real::MAX / 8.0);
        assert!(!propagate::propagation_stays_finite(&huge, &f, &cfg));
        let mut nan = Cov::identity();
        nan[(3, 4)] = Real::NAN;
        assert!(!propagate::propagation_stays_finite(&nan, &f, &cfg));
    }

    #[test]
    fn yaw_unwraps_through_pi() {
        let cfg = EstimatorConfig::default();
        let mut e =
            Estimator::<4>::new(cfg, &Init::new(State::at_rest(Vector3::zeros(), 3.0))).unwrap();
        // 2 rad/s yaw for 2 s: 3 + 4 = 7 rad, past pi.
        let s = ImuSample {
            gyro: Vector3::new(0.0, 0.0, 2.0),
            accel: Vector3::new(0.0, 0.0, 10.0),
            dt: 0.01,
        };
        for _ in 0..200 {
            e.propagate(&s).unwrap();
        }
        // The yaw is the attitude's, unwrapped by whole turns: it does not sum its own rounding.
        // The attitude's rounding is systematic (the same 0.02 rad step rounded the same way at
        // each sample: at most 4 rad times half an ulp of one, 2 ulps of one) and the yaw's
        // extraction and unwrapping add an ulp or two of 7 rad (4 ulps of one each): f32
        // 4.8e-7 (4 ulps of one) measured at the end, not growing (9.5e-7 the largest of the
        // yaws at every 20th sample).
        assert!(
            (e.state().psi - 7.0).abs() < crate::real::ulps(1e-9, 16.0),
            "{}",
            e.state().psi
        );
        assert!((e.state().r - 2.0).abs() < 1e-15);
    }
}
