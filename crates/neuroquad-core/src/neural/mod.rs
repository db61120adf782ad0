//! The paper's controller (Fig. 4): RHONN identifier (eq. 6) trained by the decoupled EKF →
//! block-control transformation (eqs. 7-20) with the angular references of the red boxes →
//! saturated discrete-time sliding mode (eqs. 21-23) → mixer (eq. 5) under thrust limits.
//!
//! Two controllers share the implementation:
//! * [`NeuralSmc`] (`neural-smc`): the full scheme;
//! * [`NominalSmc`] (`nominal-smc`): the ablation, the same block control and sliding mode on
//!   the nominal model (rate-carry RHONN with all nine learned terms held at zero, no EKF); it
//!   is a [`NeuralSmc`] so configured;
//! * `neural-smc-vehicle`: a [`NeuralSmc`] with [`NeuralSmcConfig::vehicle`], the options beyond
//!   the paper that fly a real vehicle (motor lag, transport delay, estimated state): the law
//!   run at the state `D` periods ahead with the commands in flight, the believed lag inverted
//!   and the identifier trained on the delivered thrust ([`Actuation`]), reaching laws instead of
//!   the one-step reach of eqs. (21)/(23), a body-rate observer, speed terms in the velocity
//!   neurons. Each is a field of [`NeuralSmcConfig`]; all off is the paper's law.
//!
//! Order of operations at step k (`docs/src/design/paper.md`, "The control step"):
//! 1. the identifier re-predicts `x̂_k` from `x_{k-1}` with the thrusts really applied, trains on
//!    `e_k = x_k − x̂_k` with the regressor at `x_{k-1}`;
//! 2. the input-free drift `f2, f4` and Table I are evaluated at the measured `x_k` with the new
//!    weights (series-parallel: the block errors are written on the measured state; with a
//!    perfect identifier `x̂_k = x_k`);
//! 3. block C gives `x4r,k` and `x4r,k+1`; the red boxes give the angle references for `k+1`
//!    and `k+2`; block A gives `x2r,k` and `x2r,k+1`;
//! 4. the sliding modes give `u1..u3 = B2^{-1} v1` and `u4 = B̄4 v2` (row 3 only);
//! 5. the mixer allocates under saturation; `x̂_{k+1}` is predicted with the allocated thrusts.
//!
//! Choices on top of the paper, each a switch of [`NeuralSmcConfig`] (the measurements behind
//! every default are in `docs/src/results/neural-smc-variants.md`):
//! * **Rate-carry structure** ([`Structure::RateCarry`], default): the literal rate neurons of
//!   eq. (6) must re-learn `x_{4..6,k}` through sigmoids every sample; carrying it with a fixed
//!   unit weight leaves the sigmoids only the unmodelled part.
//! * **Velocity-neuron EKF tuned to the measurement noise** (`ekf_velocity`): `R` is the
//!   variance of their identification error `e_k = x_k − x̂_k` under the velocity noise, and
//!   `Q = R`, so a weight does not copy each step's error (with `Q = 10, R = 1` the gain is
//!   ≈ `1/H` and the control law, which divides the learned term by `Ts`, turns measurement noise
//!   into tilt-reference jumps). The learned terms are also low-passed (`disturbance_tau_s`)
//!   before the control law uses them; the identifier itself is not filtered.
//!
//! Deviations from the paper:
//! * **Block errors on the measured state**: `z1, z2, z3, z4` and `f1..f4` are written on the
//!   measured `x_k`, not on `x̂_k`. In the series-parallel identifier `x̂_k` is predicted from
//!   `x_{k-1}`; `x_k` is the estimate a perfect identifier would give, and it removes one step
//!   of lag (the one-step error `x_k − x̂_k` is what the EKF trains on, not a better state).
//! * **Learned disturbance filtered for the control law** (`disturbance_tau_s`, 30 ms) and a
//!   separate, noise-derived EKF tuning of the velocity neurons (`ekf_velocity`), see above.
//! * **Angle references** ([`AngleLaw::LookAhead`], default): instead of solving block D's rows
//!   10-11 once per step and holding the result ([`AngleLaw::HeldOneStep`], the simple
//!   law), the desired inertial acceleration for the intervals starting at `k+1` and `k+2`
//!   is built from the reference's acceleration (look-ahead window) plus the block C/D error
//!   dynamics (`(1 − k3)/Ts` times the velocity error of block D in inertial axes, with block C's
//!   `K2` inside the velocity reference), minus the identifier's learned disturbance; the tilt
//!   that points the full-rotation thrust axis along it gives `x1r,k+1` and `x1r,k+2`
//!   ([`crate::block::tilt_for_specific_force`]). Block A then needs no held reference.
//! * **Zero-order-hold correction** (`zoh_correction`): Table I's rows 7-9 advance position with
//!   the velocity at the start of the step, the truth plant with its average over the step.
//!   Each step the K2 loop therefore lands `Ts² a / 2` off, a bias it turns into
//!   `Ts² a / (2 (1 − K2))` (1.3 cm per m/s² at K2 = 0.985). The velocity references of block C
//!   are shifted by `−Ts a_ref / 2` to ask for the right *start-of-step* velocity.
//! * **u4 consistent with the rotation**: block D's actuated row asks for the body `w_{k+1}`
//!   that makes the *inertial* vertical velocity at `k+1` equal block C's reference, given the
//!   predicted (unactuated) `u_{k+1}, v_{k+1}` and the predicted attitude, instead of the third
//!   body component of `x4r,k+1` (which mixes horizontal errors into the climb rate when tilted).
//! * `v2` of eq. (23) is saturated on its actuated component only (`B4` has rank one).
//! * **Saturation-aware tilt references** (`tilt_cone`, `tilt_accel_share`): the 45° limit
//!   applies to the total tilt (cone, direction of the horizontal force kept) instead of to
//!   roll and pitch separately, and the roll/pitch references move no faster than the
//!   saturated rotational sliding mode can follow: their rate change per step is bounded by
//!   `share v1,0 / √2` per axis with a braking law ([`crate::block::shape_reference`],
//!   [`NeuralSmc::tilt_accel_limit`]). In unsaturated flight both are inactive. Without them a
//!   gust beyond the tilt limit (rossler robustness draw, 3 → 11.6 m/s in 3 s, Cd ≈ 0.1) made
//!   the clamped references reverse sign from one second to the next (φr +45° → −35° → +45°),
//!   the rotational sliding mode ran saturated behind them and the vehicle flipped.

use crate::real::{self, Real};

use crate::controller::{check_inputs, Command, ControlError, Controller, Measurements};
use crate::ekf::DecoupledEkf;
use crate::incremental::{imu_means, LowPass, RotationalIncrement};
use crate::mixer::{allocate, mix};
use crate::params::Params;
use crate::reference::{RefPoint, RefWindow};
use crate::repetitive::Repetitive;
use crate::rhonn::{Drift, Identifier, Rhonn, SpeedTerms, Structure, Weights};
use crate::smc::SmcBounds;
use crate::state::{State, Thrusts, Wrench};
use crate::telemetry::{self, Signal};
use nalgebra::Vector3;

mod actuator_id;
mod config;
mod law;
mod probes;
mod rate_observer;
mod smoothing;
mod vehicle;
pub use actuator_id::{ActuatorId, ActuatorIdConfig};
pub use config::{AngleLaw, NeuralSmcConfig, ANGLE_LAWS, OPTIONS, STRUCTURES};
pub use probes::{EXTENDED as SIGNALS_EXTENDED, SIGNALS};
pub use smoothing::EstimateSmoother;
pub use vehicle::{Actuation, ActuatorModel, MAX_DELAY_STEPS};

/// The window `k+d, k+d+1, k+d+2` from the window at `k`: its own samples where it has them,
/// beyond `k+2` extrapolated from the last with its velocity, acceleration and the jerk of the
/// window's last two samples (and the yaw with its rate and the rate's change). The jerk is
/// kept because the look-ahead tilt law reads the reference's motion from the difference of
/// the accelerations at `k+1` and `k+2`: extrapolated with the acceleration held, both are
/// equal, the tilt references lose their rate feed-forward and the attitude lags the path by
/// a position error that grows with the jerk (3.9 mm a horizontal axis on an 8 s, 0.8 m
/// circle at one period of delay, against 0.2 mm without the delay).
fn shifted_window(w: &RefWindow, d: usize, ts: Real) -> [RefPoint; 3] {
    let last = w.at(2);
    let jerk = (last.acc - w.at(1).acc) / ts;
    let yaw_acc = (last.yaw_rate - w.at(1).yaw_rate) / ts;
    core::array::from_fn(|i| {
        let j = i + d;
        if j <= 2 {
            return *w.at(j);
        }
        let h = (j - 2) as Real * ts;
        RefPoint {
            pos: last.pos + last.vel * h + last.acc * (0.5 * h * h) + jerk * (h * h * h / 6.0),
            vel: last.vel + last.acc * h + jerk * (0.5 * h * h),
            acc: last.acc + jerk * h,
            yaw: last.yaw + last.yaw_rate * h + yaw_acc * (0.5 * h * h),
            yaw_rate: last.yaw_rate + yaw_acc * h,
        }
    })
}

/// The neural sliding-mode controller of the paper (`neural-smc`).
#[derive(Clone, Copy, Debug)]
pub struct NeuralSmc {
    params: Params,
    config: NeuralSmcConfig,
    bounds: SmcBounds,
    ident: Identifier,
    name: &'static str,
    /// `x1r,k` as produced at `k-1` (its `x1r,(k-1)+1`).
    att_ref: Option<Vector3<Real>>,
    /// `x1r,k-1`, for the references' rate `(x1r,k − x1r,k-1) / Ts` in the shaper.
    att_ref_prev: Option<Vector3<Real>>,
    next: Option<State>,
    tel: Telemetry,
    steps: u32,
    /// The low-passed learned velocity terms (m/s per step); `None` before the first use.
    learned_lp: Option<Vector3<Real>>,
    /// `learned_lp` through the banded slow low-pass (`disturbance_band`), m/s per step;
    /// `None` before the first use.
    learned_band: Option<Vector3<Real>>,
    /// The believed actuators: commands in flight, delivered thrust (vehicle options only).
    act: Actuation,
    /// The rate observer's last state (observed rates) and the input over the period since.
    rate_obs: Option<(State, Wrench)>,
    /// The lap-periodic correction of the reference (off unless `config.repeat` is set).
    repeat: Repetitive,
    /// The on-line actuator identification (vehicle option `actuator_id`).
    act_id: ActuatorId,
    /// The period's mean measured specific force, body axes, m/s² (set by
    /// [`Controller::step_measured`] for the step it calls; `imu_disturbance` only).
    imu_force: Option<Vector3<Real>>,
    /// The low-passed difference between the learned and the measured velocity disturbance
    /// (m/s per step): the measured one's mean error, mostly the accelerometer's bias.
    imu_offset: Option<Vector3<Real>>,
    /// The measured velocity disturbance the law used at the last step (m/s per step).
    imu_dist: Option<Vector3<Real>>,
    /// The body velocity of the last step's state, m/s (`aero_split`).
    aero_prev_vel: Option<Vector3<Real>>,
    /// The split's model of the speed-dependent force over the period the IMU measured, m/s
    /// per step (`aero_split`; `None` without the option or without samples).
    aero_meas: Option<Vector3<Real>>,
    /// The period's mean bias-corrected gyro, body axes, rad/s (set by
    /// [`Controller::step_measured`]; `incremental_moments` only).
    imu_gyro: Option<Vector3<Real>>,
    /// Gyro and believed moment under the same filter (`incremental_moments`).
    rot_inc: RotationalIncrement,
    /// The measured disturbance angular acceleration `α_f − J⁻¹ M_f` of the last step, rad/s²
    /// (`incremental_moments`; `None` without the option or without samples).
    rot_dist: Option<Vector3<Real>>,
    /// The low-pass on the tilt law's translational correction (`correction_filter_hz`).
    corr_lp: LowPass<3>,
    /// The disturbance's own low-pass with `correction_filter_split`.
    corr_dist_lp: LowPass<3>,
    /// The period's mean bias-corrected specific force, body axes, m/s² (set by
    /// [`Controller::step_measured`]; `estimate_smoothing` only).
    imu_accel: Option<Vector3<Real>>,
    /// The fix corrections held back from the law (`estimate_smoothing`).
    smoother: EstimateSmoother,
    /// The roll, pitch and yaw moments the filter passed to the mixer at the last step, before
    /// allocation and saturation, N m (`moment_filter`; `None` before the first step).
    moment_lp: Option<Vector3<Real>>,
    /// The gain of the `moment_filter` low-pass ([`crate::incremental::stage_gain`]).
    moment_alpha: Real,
}

#[derive(Clone, Copy, Debug, Default)]
struct Telemetry {
    xhat: State,
    s1: Vector3<Real>,
    s2: Vector3<Real>,
    z1: Vector3<Real>,
    z3: Vector3<Real>,
    att_ref: Vector3<Real>,
    sat_v1: bool,
    sat_v2: bool,
    x2r_next: Vector3<Real>,
}

impl NeuralSmc {
    /// The controller for nominal parameters `params` with `config`.
    pub fn new(params: Params, config: NeuralSmcConfig) -> Self {
        NeuralSmc::new_named(params, config, "neural-smc")
    }

    /// [`NeuralSmc::new`] under the name `name` (as [`NeuralSmc::named`], built so: no second
    /// copy of the controller, a few kilobytes of a flight controller's stack).
    pub fn new_named(params: Params, config: NeuralSmcConfig, name: &'static str) -> Self {
        let net =
            Rhonn::new(params, config.structure, config.beta).with_speed_terms(config.speed_terms);
        let mut ekf = DecoupledEkf::split(config.ekf, config.ekf_velocity);
        if config.speed_terms {
            ekf = ekf.with_speed_terms(config.ekf_speed);
        }
        let ident = Identifier::new(
            net,
            Weights::from_array(config.initial_weights),
            ekf,
            config.learning,
        );
        NeuralSmc {
            params,
            config,
            bounds: SmcBounds::from_params(&params, config.tau_max_nm),
            ident,
            name,
            att_ref: None,
            att_ref_prev: None,
            next: None,
            tel: Telemetry::default(),
            steps: 0,
            learned_lp: None,
            learned_band: None,
            act: Actuation::new(
                &config.actuator,
                params.ts,
                Thrusts::uniform(params.hover_thrust_per_rotor()),
            ),
            rate_obs: None,
            repeat: Repetitive::new(config.repeat, params.ts),
            act_id: ActuatorId::default(),
            imu_force: None,
            imu_offset: None,
            imu_dist: None,
            aero_prev_vel: None,
            aero_meas: None,
            imu_gyro: None,
            rot_inc: RotationalIncrement::new(config.incremental_filter_hz, params.ts),
            rot_dist: None,
            corr_lp: LowPass::new(config.correction_filter_hz, params.ts),
            corr_dist_lp: LowPass::new(config.correction_filter_disturbance_hz, params.ts),
            imu_accel: None,
            smoother: EstimateSmoother::default(),
            moment_lp: None,
            moment_alpha: crate::incremental::stage_gain(config.moment_filter_hz, params.ts),
        }
    }

    /// The default (tuned) configuration with the given initial weights (the simulator draws
    /// them uniformly on [0, 1] from the run's seed).
    pub fn with_weights(params: Params, initial_weights: [Real; 9]) -> Self {
        NeuralSmc::new(
            params,
            NeuralSmcConfig {
                initial_weights,
                ..NeuralSmcConfig::default()
            },
        )
    }

    /// The default configuration.
    pub fn from_params(params: Params) -> Self {
        NeuralSmc::new(params, NeuralSmcConfig::default())
    }

    /// The configuration in use.
    pub fn config(&self) -> &NeuralSmcConfig {
        &self.config
    }

    /// The current adapted weights.
    pub fn weights(&self) -> Weights {
        self.ident.weights
    }

    /// The lap-periodic learner (see [`crate::repetitive`]).
    pub fn repetitive(&self) -> &Repetitive {
        &self.repeat
    }

    /// The identifier (network, weights, EKF).
    pub fn identifier(&self) -> &Identifier {
        &self.ident
    }

    /// `x2r,k+1`, the one-step-ahead rate reference of the last step: the rotational sliding
    /// mode aims `S1,k+1 = x2,k+1 − x2r,k+1` at zero (eq. 21).
    pub fn rate_reference_next(&self) -> Vector3<Real> {
        self.tel.x2r_next
    }

    /// The largest angular acceleration of the roll and pitch references, rad/s² per axis:
    /// `share v1,0 / (√2 Ts)` (see [`NeuralSmcConfig::tilt_accel_share`]).
    ///
    /// Derivation: eq. (22) changes the body rates by at most `v1,0 = Ts τ_max / max(I)` per
    /// step (the norm over the three axes). A reference moving with Euler-angle acceleration
    /// `a` on roll and pitch at once asks block A for a rate change of about `√2 a Ts` per
    /// step (`W^{-1}` has unit columns for `φ̇` and `θ̇`); keeping that at `share v1,0` leaves
    /// `(1 − share) v1,0` for block A's own contraction `(1 − K1) z1 / Ts`, the yaw channel and
    /// the unmodelled moments. `share = 1` (default) gives the references the whole budget:
    /// they are then feasible for the saturated sliding mode by construction, and block A's
    /// correction saturates it only briefly. With `τ_max = 1 N m`, `I_max = 0.04 kg m²`,
    /// `Ts = 0.02 s`: 17.7 rad/s², a 40° tilt change from rest to rest in 0.4 s.
    /// `share > 1` (the vehicle preset's) lets the references ask for more than the budget:
    /// block A's correction then saturates the sliding mode while they move, which a gust at
    /// the tilt cone repays (the tilt it needs arrives sooner).
    /// `share = 0.5` (8.8 rad/s², 0.6 s) was measured too slow: the braking law lags the
    /// velocity loop and the cascade settles into ±45° pitch limit cycles (rossler robustness
    /// sweep p95 position RMSE 0.37 m, circle_wind 0.17 m).
    /// Infinite with `tilt_shaping` off.
    pub fn tilt_accel_limit(&self) -> Real {
        if !self.config.tilt_shaping {
            return Real::INFINITY;
        }
        self.config.tilt_accel_share * self.bounds.v1_0 / (real::consts::SQRT_2 * self.params.ts)
    }

    /// The actuator model the vehicle options believe now: `[controller.model]`'s, or with
    /// `actuator_id` the candidate that explains the measured rates best.
    pub fn actuator_belief(&self) -> ActuatorModel {
        if self.config.actuator_id.enabled {
            self.config
                .actuator_id
                .candidate(&self.config.actuator, self.act_id.chosen())
        } else {
            self.config.actuator
        }
    }

    /// The velocity disturbance measured by the IMU that the law used at the last step, body
    /// axes, m/s per step (`imu_disturbance`; `None` without the option or without samples):
    /// `Ts (f̄ − [0, 0, ΣT̄ / m]) + o`, with `f̄` the period's mean measured specific force,
    /// `T̄` the believed mean delivered thrusts over the period, `m` the believed mass and `o`
    /// the low-passed difference `(w z + speed terms) − Ts (f̄ − [0, 0, ΣT̄ / m])` (time
    /// constant `imu_disturbance_blend_s`), which removes the accelerometer's bias and keeps
    /// the identifier's mean.
    pub fn measured_disturbance(&self) -> Option<Vector3<Real>> {
        self.imu_dist
    }

    /// The disturbance angular acceleration measured by the IMU that the rotational sliding
    /// mode used at the last step, body axes, rad/s² (`incremental_moments`; `None` without
    /// the option or without samples): `α_f − J⁻¹ M_f`, the filtered angular acceleration of
    /// the bias-corrected gyro less what the believed delivered moment, filtered alike, explains.
    pub fn measured_angular_disturbance(&self) -> Option<Vector3<Real>> {
        self.rot_dist
    }

    /// The on-line actuator identification's state (costs, choice).
    pub fn actuator_id(&self) -> &ActuatorId {
        &self.act_id
    }

    /// The same controller under another name (the simulator registers the literal-structure
    /// variant as `neural-smc-literal`).
    pub fn named(mut self, name: &'static str) -> Self {
        self.name = name;
        self
    }

    // The step is split into functions of their own (never inlined), each holding its
    // temporaries (states, drifts, reference windows) only while it runs: inlined into one
    // frame they are all live at once, several kilobytes of a flight controller's stack.
    fn control(
        &mut self,
        x: &State,
        reference: &RefWindow,
        applied: &Thrusts,
    ) -> Result<Command, ControlError> {
        check_inputs(x, reference)?;
        let vehicle = self.config.vehicle_options();

        // 0. The actuators (vehicle options): what the motors delivered over the last period,
        // and where the delivered thrust will be when this step's command reaches them.
        let delivered_last = if vehicle {
            self.act.advance(applied)
        } else {
            *applied
        };
        let input = if self.config.train_on_delivered {
            delivered_last
        } else {
            *applied
        };

        // 1. Identifier: train on e_k, then the drift at x_k with the new weights.
        let prev_rates = self.ident.last_state().map(State::rates);
        let xhat = self.ident.observe(x, &mix(&self.params, &input));
        let own = self.ident.net.drift(x, &self.ident.weights);
        if let (true, true, Some(prev)) = (vehicle, self.config.actuator_id.enabled, prev_rates) {
            self.identify_actuators(&prev, x, &own);
        }
        let warm = self.steps >= self.config.warmup_steps;
        self.steps = self.steps.saturating_add(1);
        let mean_gyro = self.measure_disturbances(x, &own, &delivered_last, vehicle);

        // 1b. Rate observer (vehicle option): the law sees the body rates predicted by the
        // identifier from the last observed rates, corrected by a fraction L of the new
        // measurement, instead of the gyro's white noise, which the one-step sliding mode
        // would pass 1:1 into the moments.
        let l = if self.config.rate_observer {
            self.config.rate_observer_gain
        } else {
            1.0
        };
        let observed = if l < 1.0 {
            self.observe_rates(x, l, warm, mean_gyro)
        } else {
            *x
        };
        // 1c. The fix corrections spread out (option): see `smoothing`.
        let seen = self.smooth_estimate(&observed);
        let x = &seen;

        // 2. Where the law runs: at x_k (the paper), or at x̂_{k+D}, predicted with the mean
        // thrusts of the commands already in flight (delay compensation).
        let (ahead, first_mean, t_start) = self.predict_ahead(x, applied, vehicle, warm);
        let predicted = self.config.delay_compensation && self.act.delay() > 0;
        let requested = self.run_law(x, &ahead, reference, &own, &xhat, predicted, warm, l)?;
        let requested = self.filter_moments(requested, vehicle);

        // 7. Mixer; with lag compensation, the command whose period mean is the law's request
        // once it reaches the motors.
        let p = &self.params;
        let alloc = allocate(p, &requested);
        let mut saturated = alloc.saturated;
        let thrusts = if self.config.lag_compensation {
            let c = self
                .act
                .invert(&alloc.thrusts, &t_start, self.config.lag_inversion_share);
            let limited = Thrusts(c.0.map(|v| crate::math::clamp(v, 0.0, p.thrust_max)));
            saturated |= limited != c;
            limited
        } else {
            alloc.thrusts
        };
        // Predict x̂_{k+1} with what the rotors will really deliver over [k, k+1).
        let over_next = if !vehicle {
            thrusts
        } else if let Some(m) = first_mean {
            m
        } else {
            self.act.mean(&self.act.delivered(), &thrusts)
        };
        let next = own.with_input(&mix(p, &over_next));
        if l < 1.0 {
            self.rate_obs = Some((*x, mix(p, &over_next)));
        }
        // Only astronomically large (finite) inputs can overflow the prediction; the command is
        // still valid then, so report no prediction rather than a NaN.
        self.next = next.is_finite().then_some(next);
        Ok(Command {
            thrusts,
            requested,
            saturated,
        })
    }

    /// Step 6b (vehicle option `moment_filter`): the law's moments through the first-order
    /// low-pass `M ← M + α (M_law − M)`, `α = 1 − e^{−2π f Ts}`, from the law's first moments
    /// (no start-up transient); the collective thrust as the law asks. A non-finite moment is
    /// held out of the filter's state.
    #[inline(never)]
    fn filter_moments(&mut self, law: Wrench, vehicle: bool) -> Wrench {
        if !(vehicle && self.config.moment_filter) {
            return law;
        }
        let asked = Vector3::new(law.roll, law.pitch, law.yaw);
        let m = match self.moment_lp {
            Some(prev) => prev + (asked - prev) * self.moment_alpha,
            None => asked,
        };
        if !m.iter().all(|v| v.is_finite()) {
            return law;
        }
        self.moment_lp = Some(m);
        Wrench {
            roll: m.x,
            pitch: m.y,
            yaw: m.z,
            ..law
        }
    }

    /// Step 1a (vehicle option `actuator_id`): the model that explains the rates from
    /// `prev_rates` to `x`'s best becomes the belief of the steps below.
    #[inline(never)]
    fn identify_actuators(&mut self, prev_rates: &Vector3<Real>, x: &State, own: &Drift) {
        let cfg = self.config.actuator_id;
        self.act_id.update(
            &cfg,
            &self.config.actuator,
            &self.params,
            &mut self.act,
            prev_rates,
            &x.rates(),
            &own.table.b2,
        );
    }

    /// Steps 1b'' and 1b' (vehicle options): the disturbances the IMU measured over the last
    /// period, into `rot_dist` and `imu_dist` (`None` without the option or the samples);
    /// returns the period's mean gyro it read (for the rate observer).
    #[inline(never)]
    fn measure_disturbances(
        &mut self,
        x: &State,
        own: &Drift,
        delivered_last: &Thrusts,
        vehicle: bool,
    ) -> Option<Vector3<Real>> {
        let p = &self.params;
        // The disturbance angular acceleration: the filtered angular acceleration less what
        // the believed delivered moment explains.
        let imu_gyro = self.imu_gyro.take();
        self.rot_dist = match imu_gyro {
            Some(w) if vehicle && self.config.incremental_moments => {
                let u = mix(p, delivered_last);
                let m_bar = Vector3::new(u.roll, u.pitch, u.yaw);
                let s = self.rot_inc.step(&w, &m_bar, p.ts);
                let j = Vector3::from(p.inertia);
                let d = s.alpha - s.moment.component_div(&j);
                d.iter().all(|v| v.is_finite()).then_some(d)
            }
            _ => None,
        };
        // The velocity disturbance: what the accelerometer saw over the last period beyond
        // the believed delivered thrust, its mean moved to the identifier's.
        let imu_force = self.imu_force.take();
        self.imu_dist = match imu_force {
            Some(f) if vehicle && self.config.imu_disturbance => {
                let w = &self.ident.weights;
                let measured = (f - Vector3::new(0.0, 0.0, delivered_last.total() / p.mass)) * p.ts;
                let learned = Vector3::from_fn(|i, _| w.velocity[i] * own.terms.velocity(i))
                    + self.ident.net.speed_part(&own.speed, w);
                let tau = self.config.imu_disturbance_blend_s;
                let alpha = if tau > 0.0 {
                    1.0 - real::exp(-p.ts / tau)
                } else {
                    1.0
                };
                let offset = match self.imu_offset {
                    Some(o) if o.iter().all(|v| v.is_finite()) => {
                        o + (learned - measured - o) * alpha
                    }
                    _ => learned - measured,
                };
                self.imu_offset = Some(offset);
                let d = measured + offset;
                d.iter().all(|v| v.is_finite()).then_some(d)
            }
            _ => None,
        };
        // The split's model over the period measured: the mean of its two ends' (the first
        // period has only its end).
        let v = x.velocity_body();
        self.aero_meas = match (self.imu_dist, self.config.aero_split) {
            (Some(_), true) => {
                let w = &self.ident.weights;
                let at = |v: &Vector3<Real>| {
                    let h = SpeedTerms::of_velocity(v, p.ts);
                    self.ident.net.speed_part(&h, w) + self.aero_drag(v)
                };
                let now = at(&v);
                let m = match self.aero_prev_vel {
                    Some(prev) => (at(&prev) + now) * 0.5,
                    None => now,
                };
                m.iter().all(|c| c.is_finite()).then_some(m)
            }
            _ => None,
        };
        if self.config.aero_split {
            self.aero_prev_vel = Some(v);
        }
        imu_gyro
    }

    /// The linear rotor-drag belief of `aero_split` at body velocity `v`, m/s per step:
    /// `−c (u, v, 0) Ts` (zero without the option).
    pub(super) fn aero_drag(&self, v: &Vector3<Real>) -> Vector3<Real> {
        if !self.config.aero_split {
            return Vector3::zeros();
        }
        let k = -self.config.aero_split_drag_per_s * self.params.ts;
        Vector3::new(k * v.x, k * v.y, 0.0)
    }

    /// Whether the law uses `aero_split`'s model at this step: the option on, warm and the
    /// period measured.
    pub(super) fn aero_split_active(&self, warm: bool) -> bool {
        warm && self.config.aero_split && self.imu_dist.is_some() && self.aero_meas.is_some()
    }

    /// Step 1c (option `estimate_smoothing`): `seen` with the estimator's fix corrections
    /// spread out ([`EstimateSmoother`]).
    #[inline(never)]
    fn smooth_estimate(&mut self, seen: &State) -> State {
        let imu_accel = self.imu_accel.take();
        if !self.config.estimate_smoothing {
            return *seen;
        }
        let p = &self.params;
        let tau = self
            .smoother
            .tau(self.config.estimate_smoothing_per_fix, p.ts);
        self.smoother
            .step(seen, imu_accel.as_ref(), p.gravity, p.ts, tau)
    }

    /// Step 2: the state the law runs at (`x`, or with delay compensation `x̂_{k+D}`), the
    /// mean delivered thrust over the first period in flight (vehicle options) and the
    /// delivered thrust when this step's command reaches the motors.
    #[inline(never)]
    fn predict_ahead(
        &self,
        x: &State,
        applied: &Thrusts,
        vehicle: bool,
        warm: bool,
    ) -> (State, Option<Thrusts>, Thrusts) {
        let mut ahead = *x;
        let mut first_mean = None;
        let t_start = if vehicle {
            let ident = &self.ident;
            let p = &self.params;
            let predict = self.config.delay_compensation;
            // The prediction uses the learned terms the law uses: the paper's velocity terms
            // low-passed (`disturbance_tau_s`) and held, so the identifier's step-to-step
            // corrections do not enter the command through the predictor either.
            let lp = self.learned_lp.filter(|_| warm);
            let split = self.aero_split_active(warm);
            self.act.in_flight_mean(|j, mean| {
                if j == 0 {
                    first_mean = Some(*mean);
                }
                if predict {
                    // The network the law predicts with: the identifier's, or the nominal
                    // model during the warm-up.
                    let mut d = ctl_drift(ident, warm, &ahead);

                    if let Some(lp) = lp {
                        // `lp` is only set once warm: the identifier's own weights.
                        let w = &ident.weights;
                        let raw = Vector3::from_fn(|i, _| w.velocity[i] * d.terms.velocity(i));
                        d.velocity += lp - raw;
                        // With `aero_split` the model's drag belief at the predicted state
                        // (the speed terms are in the drift already).
                        if split {
                            d.velocity += self.aero_drag(&ahead.velocity_body());
                        }
                    }
                    ahead = d.with_input(&mix(p, mean));
                }
            })
        } else {
            *applied
        };
        let predicted = self.config.delay_compensation && self.act.delay() > 0;
        if predicted && !ahead.is_finite() {
            // Only astronomically large inputs get here: run the law at x_k.
            ahead = *x;
        }
        (ahead, first_mean, t_start)
    }

    /// Steps 2-6 at `ahead`: the reference window shifted to where the law runs (and moved by
    /// the lap-periodic correction), then the law; its telemetry is kept with `xhat`.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn run_law(
        &mut self,
        x: &State,
        ahead: &State,
        reference: &RefWindow,
        own: &Drift,
        xhat: &State,
        predicted: bool,
        warm: bool,
        l: Real,
    ) -> Result<Wrench, ControlError> {
        let d = if predicted { self.act.delay() } else { 0 };
        let mut window = shifted_window(reference, d, self.params.ts);
        // The repeating part of the error, learned lap by lap, moves the reference the law
        // tracks (off: nothing moves); it learns from the error on the reference as given.
        self.repeat.shift(&mut window, d);
        self.repeat.learn(&(x.position() - reference.now().pos));
        // The drift at `ahead` the law runs with: the nominal model's while not warm; `own`
        // (the drift at the measured x_k) only where `ahead` is that state (no prediction, no
        // observed rates, no smoothed estimate).
        let at_ahead;
        let own_law = if !warm {
            at_ahead = ctl_drift(&self.ident, false, ahead);
            &at_ahead
        } else if predicted || l < 1.0 || self.config.estimate_smoothing {
            at_ahead = self.ident.net.drift(ahead, &self.ident.weights);
            &at_ahead
        } else {
            own
        };
        let ctl_weights = if warm {
            self.ident.weights
        } else {
            Weights::default()
        };
        let requested = self.law(ahead, predicted, own_law, warm, &ctl_weights, &window)?;
        self.tel.xhat = *xhat;
        Ok(requested)
    }
}

/// The drift the vehicle options predict with at `at`: the identifier's network and weights,
/// or the nominal model (rate-carry, learned terms zero) during the warm-up, as the law itself.
fn ctl_drift(ident: &Identifier, warm: bool, at: &State) -> Drift {
    if warm {
        ident.net.drift(at, &ident.weights)
    } else {
        Rhonn {
            structure: Structure::RateCarry,
            ..ident.net
        }
        .drift(at, &Weights::default())
    }
}

impl Controller for NeuralSmc {
    fn name(&self) -> &'static str {
        self.name
    }

    fn step(
        &mut self,
        x: &State,
        reference: &RefWindow,
        applied: &Thrusts,
    ) -> Result<Command, ControlError> {
        self.imu_force = None;
        self.imu_gyro = None;
        self.imu_accel = None;
        self.control(x, reference, applied)
    }

    fn step_measured(
        &mut self,
        m: &Measurements,
        x: &State,
        reference: &RefWindow,
        applied: &Thrusts,
    ) -> Result<Command, ControlError> {
        // The period's mean specific force (`imu_disturbance` only; finite samples only).
        self.imu_force = None;
        if self.config.imu_disturbance {
            let (mut sum, mut n) = (Vector3::zeros(), 0u32);
            for s in m.imu().iter().filter(|s| s.is_finite()) {
                sum += s.specific_force;
                n += 1;
            }
            if n > 0 {
                self.imu_force = Some(sum / n as Real);
            }
        }
        self.imu_gyro = if self.config.incremental_moments || self.config.rate_observer_mean_gyro {
            imu_means(m).map(|(w, _)| w)
        } else {
            None
        };
        self.imu_accel = if self.config.estimate_smoothing {
            self.smoother.note_fix(m.fix.is_some_and(|f| f.new));
            imu_means(m).map(|(_, f)| f)
        } else {
            None
        };
        self.control(x, reference, applied)
    }

    fn signals(&self) -> &'static [Signal] {
        if self.config.is_paper() {
            &SIGNALS
        } else {
            &SIGNALS_EXTENDED
        }
    }

    fn telemetry(&self, out: &mut [Real]) {
        if self.config.is_paper() {
            telemetry::read(self, &probes::TABLE, out)
        } else {
            telemetry::read(self, &probes::TABLE_EXTENDED, out)
        }
    }

    fn predicted_next(&self) -> Option<State> {
        self.next
    }

    fn visit_params(&self, visit: &mut dyn FnMut(&str, Real)) {
        self.report_params(visit)
    }
}

/// The ablation `nominal-smc`: [`NeuralSmc`]'s block control and sliding mode on the nominal
/// model (rate-carry structure, all learned terms zero, no training). A constructor only: it
/// builds a [`NeuralSmc`] so configured and named `nominal-smc`.
#[derive(Clone, Copy, Debug)]
pub struct NominalSmc;

impl NominalSmc {
    /// The ablation with `config`'s gains and limits; its structure, weights and learning are
    /// overridden (rate-carry, zero, off).
    #[allow(clippy::new_ret_no_self)]
    pub fn new(params: Params, config: NeuralSmcConfig) -> NeuralSmc {
        NeuralSmc::new_named(
            params,
            NeuralSmcConfig {
                structure: Structure::RateCarry,
                initial_weights: [0.0; 9],
                learning: false,
                ..config
            },
            "nominal-smc",
        )
    }

    /// The default configuration.
    pub fn from_params(params: Params) -> NeuralSmc {
        NominalSmc::new(params, NeuralSmcConfig::default())
    }
}
