//! What [`super::NeuralSmc`] is tuned with: the RHONN structure, the block-control gains, the
//! EKF settings of the rate and velocity neurons, the sliding-mode budget and the angle-reference
//! law. `Default` is the tuned set (the measurements behind it are in
//! `docs/src/results/neural-smc-variants.md`).

use crate::real::{self, Real};

use crate::block::BlockGains;
use crate::ekf::{EkfConfig, SpeedEkfConfig};
use crate::neural::actuator_id::ActuatorIdConfig;
use crate::neural::vehicle::ActuatorModel;
use crate::options::{self, Bounds, OptionDef, OptionError, Refusal};
use crate::repetitive::RepetitiveConfig;
use crate::rhonn::Structure;
use crate::{lap_learner_options, opt};

/// How the roll/pitch references (the red boxes of Fig. 4) are produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AngleLaw {
    /// Rows 10-11 of block D solved for the tilt at step k, the
    /// result used for `k+1` and `k+2` alike.
    HeldOneStep,
    /// Reference-acceleration feed-forward over the look-ahead window, full-rotation tilt solve
    /// for `k+1` and `k+2` separately.
    #[default]
    LookAhead,
}

/// Everything [`super::NeuralSmc`] and [`super::NominalSmc`] can be tuned with. `Default` is the tuned set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeuralSmcConfig {
    /// RHONN rate-neuron structure.
    pub structure: Structure,
    /// `K1`, `K2`, `k3` (per-step contraction factors, dimensionless, in (0, 1)).
    pub gains: BlockGains,
    /// EKF learning rate and covariances of the rate neurons `x4..x6`.
    pub ekf: EkfConfig,
    /// EKF learning rate and covariances of the velocity neurons `x10..x12`. Default
    /// `R = 2e-4 (m/s)²`: the variance of their identification error `e = x_k − x̂_k` when the
    /// velocity is measured with a 0.01 m/s standard deviation (`x_k` and `x_{k-1}` both carry
    /// it, so `2 σ²`), and `Q = R`, which makes the learned term settle in about 0.05 s (steady
    /// Kalman gain ≈ 0.4 per step) instead of copying each step's error (`Q = 10, R = 1`: gain
    /// ≈ 0.8, the weight absorbs the measurement noise). See the module docs.
    pub ekf_velocity: EkfConfig,
    /// Time constant of the first-order low-pass `d ← d + (1 − e^{−Ts/τ}) (w z − d)` applied to
    /// the learned velocity terms `w_{10..12,5} z_{7..9}` before the control law uses them (the
    /// tilt references, which divide them by `Ts`, and `u4`), s. `0` uses them unfiltered. The
    /// identifier itself (its training and its prediction `x̂_{k+1}`) is not filtered.
    pub disturbance_tau_s: Real,
    /// Sigmoid slope `β` of the high-order terms (1/(rad/s) or 1/(m/s)).
    pub beta: Real,
    /// Largest roll or pitch reference, rad (45° in the paper).
    pub tilt_max_rad: Real,
    /// Apply `tilt_max_rad` to the total tilt (cone, [`crate::block::tilt_in_cone`]) rather than to roll and
    /// pitch separately (the look-ahead law only; the held law solves each axis alone).
    pub tilt_cone: bool,
    /// Share of the rotational sliding mode's budget `v1,0` the roll/pitch references' own
    /// motion may use: their rate change per step is limited to `share v1,0 / √2` per axis
    /// ([`crate::block::shape_reference`]), the rest is left to block A's error correction, yaw and the
    /// drift. Read with `tilt_shaping` on. See [`super::NeuralSmc::tilt_accel_limit`].
    pub tilt_accel_share: Real,
    /// Shape the roll/pitch references' motion by `tilt_accel_share` of the budget (on in
    /// every preset); off, they move as fast as the tilt law asks.
    pub tilt_shaping: bool,
    /// Moment budget `τ_max` of the rotational sliding mode, N m (sets `v1,0`).
    pub tau_max_nm: Real,
    /// Initial adapted weights `[w41, w42, w51, w52, w61, w62, w10_5, w11_5, w12_5]`.
    pub initial_weights: [Real; 9],
    /// Train the weights on-line (false freezes them at `initial_weights`).
    pub learning: bool,
    /// Angular-reference law.
    pub angle_law: AngleLaw,
    /// Shift block C's velocity references by `−Ts a_ref / 2` (see the module docs).
    pub zoh_correction: bool,
    /// Control steps after start during which the control law uses the nominal drift (learned
    /// terms zero) while the EKF already trains: the initial weights are random, and acting on
    /// them before a single correction can ask for anything (zero thrust on all rotors, seen
    /// on `circle_wind`). The weights settle in about 5 samples.
    pub warmup_steps: u32,
    /// Beyond the paper (off in `neural-smc`): the velocity neurons also carry the speed terms
    /// `Ts |v| v_i` and `Ts v_i` with adapted weights, which can represent drag and blade
    /// flapping ([`crate::rhonn::SpeedTerms`]), trained jointly with `w_{i,5}` by the velocity
    /// neurons' EKF.
    pub speed_terms: bool,
    /// `P0` and `Q` of the speed terms' weights (`R`, `η` and the eigenvalue bounds are
    /// `ekf_velocity`'s).
    pub ekf_speed: SpeedEkfConfig,
    /// Beyond the paper: shape the roll/pitch references relative to their targets' own motion
    /// ([`crate::block::shape_moving_reference`]) instead of as if each target stopped
    /// ([`crate::block::shape_reference`]): the same bound on the references' rate change, no
    /// lag behind a tilt that turns faster than about 0.5 rad/s.
    pub shape_moving_target: bool,
    /// What the controller believes about its actuators (`[controller.model]`: the rotors'
    /// time constant and the transport delay). Only the vehicle options use it.
    pub actuator: ActuatorModel,
    /// Beyond the paper (vehicle option): run the law at the state `D` periods ahead, predicted
    /// by the identifier with the mean thrusts of the commands already in flight, so the
    /// command it produces is right when it reaches the motors.
    pub delay_compensation: bool,
    /// Beyond the paper (vehicle option): command what moves the believed first-order lag's
    /// delivered thrust towards the law's thrusts by the end of the period the command reaches
    /// the motors in ([`super::Actuation::invert`], `lag_inversion_share` of the full inverse).
    pub lag_compensation: bool,
    /// Share in [0, 1] of the inverse that makes the delivered thrust reach the law's request
    /// by the end of its period (1: the full inverse, gain `1/(1 − a)` = 3.0 at
    /// `τ = 0.05 s`; 0: the request itself).
    pub lag_inversion_share: Real,
    /// Beyond the paper (vehicle option): train the identifier on the mean thrust the believed
    /// actuators delivered over the last period instead of the command sent.
    pub train_on_delivered: bool,
    /// Beyond the paper: discrete reaching law `S_{1,k+1} = Λ S_{1,k}` (per axis: roll, pitch,
    /// yaw) for the rotational sliding mode of eq. (21), instead of reaching the manifold in
    /// one step (`Λ = 0`, the paper). Read with `reaching` on.
    pub reaching_rot: [Real; 3],
    /// Beyond the paper: the reaching laws `reaching_rot` and `reaching_climb` instead of the
    /// paper's one-step reach.
    pub reaching: bool,
    /// Beyond the paper: the same for the climb rate, the actuated row of eq. (23): its error
    /// contracts by `λ` per step (`0`: the paper's one-step reach).
    pub reaching_climb: Real,
    /// Beyond the paper: gain `L` in (0, 1] of the body-rate observer the law reads
    /// (`ω̄_k = ω̂_k + L (ω_k − ω̂_k)`, `ω̂_k` the identifier's prediction from `ω̄_{k−1}` with
    /// the input delivered since). Read with `rate_observer` on.
    pub rate_observer_gain: Real,
    /// Beyond the paper: the law reads the body-rate observer instead of the measured rates
    /// (the paper).
    pub rate_observer: bool,
    /// Beyond the paper: the body-rate observer corrects with the period's mean bias-corrected
    /// gyro (an anti-aliasing average over the period's IMU samples, as a flight stack takes
    /// before its rate loop) instead of the estimate's rates (the latest sample): a tenth of
    /// the variance at ten samples a period, for half a period of lag. Without IMU samples
    /// the estimate's rates are used as without the option. Read with `rate_observer` on.
    pub rate_observer_mean_gyro: bool,
    /// Beyond the paper: the body-rate observer's rates are kept within
    /// [`rate_observer_band_rad_s`](Self::rate_observer_band_rad_s) of the measured rates on
    /// each axis. The observer's correction by `L` averages the gyro's noise, but it also lets a
    /// model error build up: an angular acceleration the identifier mispredicts by `δ` a period
    /// biases the observed rates by about `δ (1 − L) / L` (twenty times `δ` at the preset's
    /// `L` at 100 Hz), and the sliding mode then steers the observed rates, not the vehicle's.
    /// Within the band (a few times the gyro's noise) the observer is as without the option;
    /// beyond it the measurement bounds it. Read with `rate_observer` on.
    pub rate_observer_band: bool,
    /// The band of [`rate_observer_band`](Self::rate_observer_band), rad/s, > 0.
    pub rate_observer_band_rad_s: Real,
    /// Beyond the paper: learn the position error that repeats every lap of a periodic path
    /// (period `repeat.period_s`, on with `repeat.enabled`) and shift the law's reference by it
    /// ([`crate::repetitive`]). Off in every preset: only the scenario knows its lap.
    pub repeat: RepetitiveConfig,
    /// Beyond the paper (vehicle option): identify the actuators' lag and delay on-line among
    /// candidates around `actuator` ([`super::ActuatorId`]) and compensate with the one that
    /// explains the measured body rates best.
    pub actuator_id: ActuatorIdConfig,
    /// Beyond the paper (vehicle option, needs `train_on_delivered`): the velocity disturbance
    /// the law rejects is measured by the IMU instead of learned through the differentiated
    /// state. Each period the mean measured specific force less the believed delivered
    /// thrust over the believed mass is the aerodynamic (and model-error) force of that
    /// period, per unit mass, without the identifier's filtering lag; the identifier's learned
    /// terms correct its mean (the accelerometer's bias) through a low-pass of time constant
    /// `imu_disturbance_blend_s`. Without IMU samples (the idealised loop) the learned terms
    /// are used as without the option. See [`super::NeuralSmc::measured_disturbance`].
    pub imu_disturbance: bool,
    /// Time constant of the low-pass that moves the measured disturbance's mean to the
    /// identifier's (`imu_disturbance`), s, > 0: slower than the path's disturbances so they
    /// come from the IMU, faster than the accelerometer bias drifts.
    pub imu_disturbance_blend_s: Real,
    /// Beyond the paper (vehicle option, needs `train_on_delivered`): the rotational sliding
    /// mode asks for an increment on the measured angular acceleration (INDI's inner loop,
    /// [`crate::incremental`]). The moment of block B, `J (x2r,k+1 − f2 + Λ S1) / Ts`, takes
    /// the drift's model of the non-input acceleration (gyroscopic and learned terms) from the
    /// IMU instead: `f2 = x2 + Ts (α_f − J⁻¹ M_f)`, with `α_f` the filtered angular
    /// acceleration of the bias-corrected gyro and `M_f` the believed delivered moment under
    /// the same filter, so a disturbance moment (blade flapping, a lost rotor's torque) is
    /// rejected at the IMU's rate without a model of it. Without IMU samples the drift's model
    /// is used as without the option.
    pub incremental_moments: bool,
    /// Cut-off of the filter on gyro and believed moment (`incremental_moments`), Hz, > 0.
    pub incremental_filter_hz: Real,
    /// Beyond the paper (look-ahead tilt law): cut-off, Hz, of a critically damped
    /// second-order low-pass ([`crate::incremental::LowPass`]) on the translational
    /// correction, the inertial acceleration the roll/pitch references add to the path's own
    /// (block C/D's velocity-error feedback less the disturbance, learned or measured). The
    /// path's acceleration and the speed terms' change along it stay unfiltered. The one-step
    /// block control passes a tilt reference to the moments with a gain of about
    /// `(1 − K1) (1 − Λ) J / Ts²` per radian, so step-to-step noise in the correction (the
    /// position fix and the velocity estimate through `K2` and `k3`, the accelerometer through
    /// the measured disturbance) reaches the rotors almost unattenuated; filtered, only what
    /// the attitude loop can follow does. Off, the correction is used as it is.
    pub correction_filter: bool,
    /// Cut-off of the [`correction_filter`](Self::correction_filter) low-pass, Hz.
    pub correction_filter_hz: Real,
    /// Beyond the paper (with [`correction_filter`](Self::correction_filter)): the
    /// correction's two parts pass two filters instead of one, the velocity-error feedback
    /// the [`correction_filter_hz`](Self::correction_filter_hz) low-pass and the disturbance
    /// (learned or measured, already low-passed at
    /// [`disturbance_tau_s`](super::NeuralSmcConfig::disturbance_tau_s)) its own at
    /// [`correction_filter_disturbance_hz`](Self::correction_filter_disturbance_hz). The
    /// feedback carries the position fix's and the velocity estimate's noise and wants a low
    /// cut-off; the measured disturbance is the accelerometer's period mean less the believed
    /// thrust, already filtered, and reaches the tilt through the shared filter a second lag
    /// late. Off, one filter on their difference.
    pub correction_filter_split: bool,
    /// Cut-off of the disturbance's own low-pass
    /// ([`correction_filter_split`](Self::correction_filter_split)), Hz; 0: none (the
    /// disturbance as `disturbance_tau_s` leaves it).
    pub correction_filter_disturbance_hz: Real,
    /// Beyond the paper: block C's position feedback acts on the position error saturated in
    /// norm to [`position_error_limit_m`](Self::position_error_limit_m) (the path's own
    /// velocity, `(p_r,k+1 − p_r,k) / Ts`, is kept): the velocity reference then asks for at
    /// most `(1 − K2) L / Ts` towards the path. Without it a large error (a setpoint step, a
    /// gust that blows the vehicle off) asks for a speed the tilt cone cannot brake from in
    /// time and a stiff `K2` overshoots by more each swing; with it `K2` can be tuned for
    /// the small errors it mostly acts on. Off, the error is used as it is.
    pub position_error_limit: bool,
    /// The saturation of [`position_error_limit`](Self::position_error_limit), m, > 0.
    pub position_error_limit_m: Real,
    /// Beyond the paper (look-ahead tilt law): the velocity-error feedback the roll/pitch
    /// references add to the path's acceleration, `(1 − k3) (v_r − v) / Ts`, is saturated in
    /// horizontal norm to [`feedback_limit_m_s2`](Self::feedback_limit_m_s2) (the disturbance
    /// and the path's own acceleration are not). A stiff velocity loop otherwise turns a large
    /// velocity error (a setpoint step, the start of a gust) into a request at the tilt cone,
    /// which the attitude loop follows behind the lag and the delay at its limit; saturated, the
    /// request stays where the attitude loop is linear. Off, the feedback is used as it is.
    pub feedback_limit: bool,
    /// The saturation of [`feedback_limit`](Self::feedback_limit), m/s², > 0.
    pub feedback_limit_m_s2: Real,
    /// How much [`feedback_limit`](Self::feedback_limit)'s saturation grows with the path's
    /// horizontal speed, m/s² per m/s (0: not at all). A vehicle blown off a path at rest has a
    /// large velocity error at a path speed of zero and meets the bound as it is; a vehicle
    /// that starts at rest behind a moving path has the same error at the path's speed and may
    /// catch up with `feedback_limit_m_s2 + c |v_r,xy|`.
    pub feedback_limit_per_path_speed: Real,
    /// Beyond the paper: block C's horizontal position request `(1 − K2) z3 / Ts` (after
    /// [`position_error_limit`](Self::position_error_limit)) is capped in norm at
    /// `sqrt(2 a |z3|)` along the error, `a` = [`braking_limit_m_s2`](Self::braking_limit_m_s2):
    /// the speed from which the vehicle stops within the error at that deceleration (the
    /// time-optimal braking bound). A large error then asks for a speed the tilt cone can brake
    /// from, while the path's velocity and the velocity-error feedback are left as they are.
    /// Off, the request is `(1 − K2) z3 / Ts`.
    pub braking_limit: bool,
    /// The deceleration of [`braking_limit`](Self::braking_limit), m/s², > 0.
    pub braking_limit_m_s2: Real,
    /// Beyond the paper (look-ahead tilt law): block A's roll/pitch rate feed-forward is the
    /// tilt targets' own rate, the path's (from the reference's jerk, with the feedback part
    /// common to both red boxes), plus only a share
    /// [`tilt_rate_feedback_share`](Self::tilt_rate_feedback_share) of the rest of the
    /// references' step-to-step change. The rest is the change of the velocity-error
    /// feedback between steps, a differentiated estimate; without the option it all enters
    /// the rate reference. The attitude error `K1 z1` then closes on the references as they
    /// are. Off, the rate is the references' one-step difference (eq. 10).
    pub tilt_rate_reference: bool,
    /// Share of the feedback part of the references' step-to-step change kept in the rate
    /// feed-forward ([`tilt_rate_reference`](Self::tilt_rate_reference)); 0: the path's rate
    /// only, 1: as without the option. A per-step blend: [`crate::airframe::neural_smc`]
    /// takes a share tuned at 20 ms to another period as `1 − (1 − s)^(Ts / 0.02 s)`.
    pub tilt_rate_feedback_share: Real,
    /// Beyond the paper: the law sees the estimate with the corrections it makes at each
    /// position fix spread over a first-order low-pass whose time constant is
    /// [`estimate_smoothing_per_fix`](Self::estimate_smoothing_per_fix) times the interval
    /// between the last two fixes ([`super::EstimateSmoother`]).
    /// The part of the estimate's position and velocity change that the IMU explains (the
    /// period's mean specific force, the estimate's own velocity) passes at once; the rest,
    /// the step a fix makes, is what block C/D would turn into tilt-reference steps and the
    /// rotors into work that follows the fix noise. The identifier trains on the estimate as
    /// it is. Without IMU samples or position fixes the estimate is used as it is.
    pub estimate_smoothing: bool,
    /// Time constant of the [`estimate_smoothing`](Self::estimate_smoothing) low-pass, in
    /// intervals between position fixes: a slow fix's correction is spread over about its
    /// interval, a motion-capture fix's (every period) over about a period.
    pub estimate_smoothing_per_fix: Real,
    /// Beyond the paper: the velocity disturbance the law rejects (learned or measured, after
    /// the [`disturbance_tau_s`](Self::disturbance_tau_s) low-pass) passes a second, slower
    /// first-order low-pass of time constant
    /// [`disturbance_band_tau_s`](Self::disturbance_band_tau_s) whose output is kept within
    /// [`disturbance_band_m_s2`](Self::disturbance_band_m_s2) of the fast one on each body
    /// axis. Turbulence's small, fast force changes are spread over the slow filter: through
    /// the motor lag and the delay the tilt cannot follow them, and following them is rotor
    /// work. A change larger than the band (a gust that takes the vehicle towards its tilt
    /// cone) passes less the band at once, so the rejection of a large disturbance lags by at
    /// most the band. Off, the law uses the fast filter's output.
    pub disturbance_band: bool,
    /// Time constant of [`disturbance_band`](Self::disturbance_band)'s slow low-pass, s, > 0.
    pub disturbance_band_tau_s: Real,
    /// The band of [`disturbance_band`](Self::disturbance_band): the largest difference per
    /// body axis between the slow and the fast filter's disturbance, m/s², > 0.
    pub disturbance_band_m_s2: Real,
    /// Beyond the paper (with [`imu_disturbance`](Self::imu_disturbance)): the measured
    /// velocity disturbance is split into a model of its speed-dependent part and the
    /// residual, `d_used = LPF(d_measured − f(v_measured)) + f(v_law)`. The model `f` is the
    /// speed terms with the identifier's weights plus a linear rotor drag
    /// `−c (u, v, 0) Ts` in body axes, `c` = [`aero_split_drag_per_s`](Self::aero_split_drag_per_s);
    /// it is taken out at the velocity of the period the IMU measured (the mean of its two
    /// ends' terms) and put back, unfiltered, at the state the law runs at (the delay-predicted
    /// state, and each tilt interval's velocity). The low-passes (`disturbance_tau_s`, the
    /// correction filter) then carry only what the model does not explain, and a force that
    /// follows the velocity (drag and flapping on a fast path) reaches the tilt without their
    /// lag. Off, the speed terms are taken out at the law's state and the drag belief is not
    /// used. Without IMU samples the option does nothing.
    pub aero_split: bool,
    /// The linear rotor-drag belief of [`aero_split`](Self::aero_split), 1/s, ≥ 0: the part of
    /// the horizontal speed-dependent force per unit mass and unit body velocity the speed
    /// terms do not carry (0: the speed terms alone).
    pub aero_split_drag_per_s: Real,
    /// Beyond the paper (vehicle option): the law's roll, pitch and yaw moments pass a
    /// first-order low-pass of cut-off [`moment_filter_hz`](Self::moment_filter_hz) before the
    /// mixer and the lag inverse (the collective thrust does not). The one-step rotational
    /// sliding mode turns every period's new tilt reference and disturbance into a new moment,
    /// and a differential thrust step is rotor work; turbulence's force and flapping moment
    /// change every period, and the faster a force changes the less it moves the position (the
    /// double integrator divides a force by `ω²`).
    /// The filter sits inside the loop's belief: the believed actuators record the filtered
    /// command, so the delay predictor, the identifier's training, the rate observer and the
    /// incremental moments all see the moment the rotors are asked for, and the next step's law
    /// asks again for what the filter held back. Off, the law's moments are allocated as
    /// they are.
    pub moment_filter: bool,
    /// Cut-off of [`moment_filter`](Self::moment_filter)'s low-pass, Hz, > 0.
    pub moment_filter_hz: Real,
}

impl NeuralSmcConfig {
    /// The configuration of `neural-smc-vehicle`, the paper's law made to fly a real vehicle
    /// (motor lag, transport delay, estimated state, an IMU): [`NeuralSmcConfig::default`]
    /// with every option beyond the paper on and the values below. The actuator model it
    /// believes is the scenario's (`[controller.model]`), set by the caller. The gains and
    /// filters are tuned on the training set (`tunes/neural_smc_vehicle.toml`: the training
    /// scenarios on the real-vehicle stack, each flown with its own lag, delay, noise and
    /// model error, as `se3-tuned` was); `docs/src/design/neural-smc-vehicle.md` has the design and
    /// `docs/src/results/neural-smc-vehicle.md` the measurements.
    ///
    /// * `delay_compensation`, `lag_compensation` (`lag_compensation.share = 0.998` of the
    ///   end-of-period inverse), `train_on_delivered`;
    /// * reaching laws `Λ = 0.218` (roll, pitch, yaw) and `λ = 0.615` (climb) instead of the
    ///   one-step reach, `K1 = 0.78`, `K2 = 0.948`, `k3 = 0.839`;
    /// * the body-rate observer at `L = 0.0925`, kept within 0.1 rad/s of the measured rates
    ///   (`rate_observer.band`), and the rate neurons' EKF tuned to the gyro's
    ///   noise (`R = 6e-5 (rad/s)²`: twice the variance of a BMI088's per-step rate noise;
    ///   `Q = R / 1000`, the learned moments settling in about 0.6 s);
    /// * the velocity disturbance measured by the IMU (`imu_disturbance`, its mean from the
    ///   identifier over 1.02 s), low-passed at `disturbance_tau_s = 0.0521 s`, the velocity
    ///   neurons' EKF at `Q = 8.97e-4`;
    /// * the tilt law's translational correction low-passed at `correction_filter.hz = 6.35`;
    /// * its velocity-error feedback saturated at 2.74 m/s² plus 1 m/s² per m/s of the path's
    ///   horizontal speed (`feedback_limit`, `feedback_limit.per_path_speed`);
    /// * block A's roll/pitch rate feed-forward the tilt targets' own rate plus
    ///   `tilt_rate_reference.feedback_share = 0.317` of the rest of the references' change;
    /// * block C's position feedback on the error saturated at `position_error_limit.m = 0.296`;
    /// * block B's moments an increment on the measured angular acceleration
    ///   (`incremental_moments`, gyro and believed moment filtered alike at 2.62 Hz);
    /// * the estimate's corrections at each position fix spread over `0.575` fix intervals
    ///   (`estimate_smoothing`);
    /// * the speed terms and the moving-target tilt shaper (fast repeated flight), the shaper
    ///   giving the references `tilt_shaping.share = 1.6` of the rotational budget: a gust that
    ///   needs the tilt at once gets it (the share scanned on the training set, 1 to 5 and off);
    /// * no rate bound on `v1`: bounding its change per step turns the one-step sliding mode
    ///   into a slew-limited loop that diverges; the reaching laws bound it in effect;
    /// * the on-line actuator identification (`actuator_id`, candidates `τ/1.7, τ, 1.7 τ` ×
    ///   `D − 1, D, D + 1`, a 2 s window).
    pub fn vehicle() -> Self {
        let d = NeuralSmcConfig::default();
        NeuralSmcConfig {
            gains: BlockGains {
                k1: [0.78; 3],
                k2: [0.948; 3],
                k3: 0.839,
            },
            ekf: EkfConfig {
                q: 6e-8,
                r: 6e-5,
                ..d.ekf
            },
            ekf_velocity: EkfConfig {
                q: 8.97e-4,
                ..d.ekf_velocity
            },
            disturbance_tau_s: 0.0521,
            speed_terms: true,
            shape_moving_target: true,
            tilt_accel_share: 1.6,
            delay_compensation: true,
            lag_compensation: true,
            lag_inversion_share: 0.998,
            train_on_delivered: true,
            reaching: true,
            reaching_rot: [0.218; 3],
            reaching_climb: 0.615,
            rate_observer: true,
            rate_observer_gain: 0.0925,
            rate_observer_band: true,
            rate_observer_band_rad_s: 0.1,
            actuator_id: ActuatorIdConfig {
                enabled: true,
                ..d.actuator_id
            },
            imu_disturbance: true,
            imu_disturbance_blend_s: 1.02,
            incremental_moments: true,
            incremental_filter_hz: 2.62,
            correction_filter: true,
            correction_filter_hz: 6.35,
            correction_filter_split: false,
            correction_filter_disturbance_hz: 0.0,
            position_error_limit: true,
            position_error_limit_m: 0.296,
            feedback_limit: true,
            feedback_limit_m_s2: 2.74,
            feedback_limit_per_path_speed: 1.0,
            braking_limit: false,
            braking_limit_m_s2: 3.0,
            tilt_rate_reference: true,
            tilt_rate_feedback_share: 0.317,
            estimate_smoothing: true,
            estimate_smoothing_per_fix: 0.575,
            disturbance_band: false,
            ..d
        }
    }

    /// True when no option beyond the paper's law (as this project reads it) is on: the
    /// controller then reports exactly the paper's telemetry.
    pub fn is_paper(&self) -> bool {
        !self.speed_terms
            && !self.shape_moving_target
            && !self.vehicle_options()
            && !self.reaching
            && !self.rate_observer
            && !self.repeat.is_on()
            && !self.imu_disturbance
            && !self.incremental_moments
            && !self.correction_filter
            && !self.position_error_limit
            && !self.feedback_limit
            && !self.braking_limit
            && !self.tilt_rate_reference
            && !self.estimate_smoothing
            && !self.disturbance_band
            && !self.aero_split
            && !self.moment_filter
    }

    /// Check every option that is read against its row of [`OPTIONS`] (a feature's keys only
    /// while it is on), that every feature on has what it needs, and that each identifier
    /// filter's `p_min <= p0 <= p_max`.
    pub fn check(&self) -> Result<(), OptionError> {
        options::check_all(&OPTIONS, self)?;
        for (key, e) in [
            ("rate_training.p0", &self.ekf),
            ("velocity_training.p0", &self.ekf_velocity),
        ] {
            if !(e.p_min <= e.p0 && e.p0 <= e.p_max) {
                return Err(OptionError {
                    key,
                    index: None,
                    value: e.p0,
                    refusal: Refusal::Inconsistent("must lie in [p_min, p_max]"),
                });
            }
        }
        Ok(())
    }

    /// True when an option that models the actuators is on (the controller then keeps its
    /// record of the commands in flight and the delivered thrust).
    pub fn vehicle_options(&self) -> bool {
        self.delay_compensation || self.lag_compensation || self.train_on_delivered
    }
}

impl Default for NeuralSmcConfig {
    fn default() -> Self {
        NeuralSmcConfig {
            structure: Structure::RateCarry,
            gains: BlockGains::default(),
            ekf: EkfConfig::default(),
            ekf_velocity: EkfConfig {
                q: 2e-4,
                r: 2e-4,
                ..EkfConfig::default()
            },
            disturbance_tau_s: 0.03,
            beta: 1.0,
            tilt_max_rad: real::consts::FRAC_PI_4,
            tilt_cone: true,
            tilt_accel_share: 1.0,
            tilt_shaping: true,
            tau_max_nm: 1.0,
            initial_weights: [0.5; 9],
            learning: true,
            angle_law: AngleLaw::LookAhead,
            zoh_correction: true,
            warmup_steps: 5,
            speed_terms: false,
            ekf_speed: SpeedEkfConfig::default(),
            shape_moving_target: false,
            actuator: ActuatorModel::default(),
            delay_compensation: false,
            lag_compensation: false,
            lag_inversion_share: 1.0,
            train_on_delivered: false,
            reaching: false,
            reaching_rot: [0.0; 3],
            reaching_climb: 0.0,
            rate_observer: false,
            rate_observer_gain: 1.0,
            rate_observer_mean_gyro: false,
            rate_observer_band: false,
            rate_observer_band_rad_s: 0.2,
            repeat: RepetitiveConfig::default(),
            actuator_id: ActuatorIdConfig::default(),
            imu_disturbance: false,
            imu_disturbance_blend_s: 1.0,
            incremental_moments: false,
            incremental_filter_hz: 12.0,
            correction_filter: false,
            correction_filter_hz: 6.25,
            correction_filter_split: false,
            correction_filter_disturbance_hz: 0.0,
            position_error_limit: false,
            position_error_limit_m: 0.2,
            feedback_limit: false,
            feedback_limit_m_s2: 4.0,
            feedback_limit_per_path_speed: 0.0,
            braking_limit: false,
            braking_limit_m_s2: 3.0,
            tilt_rate_reference: false,
            tilt_rate_feedback_share: 0.0,
            estimate_smoothing: false,
            estimate_smoothing_per_fix: 1.0,
            disturbance_band: false,
            disturbance_band_tau_s: 0.3,
            disturbance_band_m_s2: 1.0,
            aero_split: false,
            aero_split_drag_per_s: 0.0,
            moment_filter: false,
            moment_filter_hz: 10.0,
        }
    }
}

/// The names of [`Structure`] in a scenario, in the order of [`OPTIONS`]' `structure` index.
pub const STRUCTURES: [&str; 2] = ["literal", "rate-carry"];
/// The names of [`AngleLaw`] in a scenario, in the order of its index.
pub const ANGLE_LAWS: [&str; 2] = ["held-one-step", "look-ahead"];

/// The RHONN filter rows of one neuron group (`rate_training`, `velocity_training`).
macro_rules! training_rows {
    ($group:literal, $what:literal, |$c:ident| $($f:tt)+) => {
        [
            opt!(concat!($group, ".eta"), "", Real, Bounds::above(0.0, 10.0),
                concat!("Learning rate η of the ", $what, " neurons' decoupled EKF."), |$c| $($f)+.eta),
            opt!(concat!($group, ".p0"), "", Real, Bounds::above(0.0, 1e12),
                concat!("Initial covariance `P0 = p0 I` of the ", $what, " neurons' weights, in [p_min, p_max]."), |$c| $($f)+.p0),
            opt!(concat!($group, ".q"), "", Real, Bounds::closed(0.0, 1e12),
                concat!("Process noise `Q = q I` of the ", $what, " neurons' weights."), |$c| $($f)+.q),
            opt!(concat!($group, ".r"), "", Real, Bounds::above(0.0, 1e12),
                concat!("Measurement noise `R` of the ", $what, " neurons' identification error."), |$c| $($f)+.r),
            opt!(concat!($group, ".p_min"), "", Real, Bounds::above(0.0, 1e12),
                concat!("Floor on the eigenvalues of the ", $what, " neurons' `P`."), |$c| $($f)+.p_min),
            opt!(concat!($group, ".p_max"), "", Real, Bounds::above(0.0, 1e12),
                concat!("Ceiling on the eigenvalues of the ", $what, " neurons' `P`."), |$c| $($f)+.p_max),
        ]
    };
}

/// The core law's options and the features beyond the paper, in reference-page order.
const OWN: [OptionDef<NeuralSmcConfig>; 72] = {
    let rate: [OptionDef<NeuralSmcConfig>; 6] = training_rows!("rate_training", "rate", |c| c.ekf);
    let vel: [OptionDef<NeuralSmcConfig>; 6] =
        training_rows!("velocity_training", "velocity", |c| c.ekf_velocity);
    [
        OptionDef {
            key: "structure",
            unit: "",
            kind: options::Kind::Choice(&STRUCTURES),
            len: 1,
            axes: ["", "", ""],
            range: Bounds::closed(0.0, 1.0),
            doc: "RHONN rate-neuron structure: eq. (6) as printed, or the rate neurons also carry `x_{4..6,k}`.",
            needs: &[],
            get: |c, _| match c.structure {
                Structure::Literal => 0.0,
                Structure::RateCarry => 1.0,
            },
            set: |c, _, v| {
                c.structure = if v == 0.0 {
                    Structure::Literal
                } else {
                    Structure::RateCarry
                }
            },
        },
        OptionDef {
            key: "angle_law",
            unit: "",
            kind: options::Kind::Choice(&ANGLE_LAWS),
            len: 1,
            axes: ["", "", ""],
            range: Bounds::closed(0.0, 1.0),
            doc: "Roll/pitch reference law: block D's rows solved at step k and held, or the reference-acceleration feed-forward over the look-ahead window.",
            needs: &[],
            get: |c, _| match c.angle_law {
                AngleLaw::HeldOneStep => 0.0,
                AngleLaw::LookAhead => 1.0,
            },
            set: |c, _, v| {
                c.angle_law = if v == 0.0 {
                    AngleLaw::HeldOneStep
                } else {
                    AngleLaw::LookAhead
                }
            },
        },
        opt!("k1", "", Axes, Bounds::open(0.0, 1.0), axes ["phi", "theta", "psi"],
            "`K1`, attitude error contraction per step (block A): one number or [roll, pitch, yaw].",
            |c| c.gains.k1),
        opt!("k2", "", Axes, Bounds::open(0.0, 1.0), axes ["x", "y", "z"],
            "`K2`, position error contraction per step (block C): one number or [x, y, z].",
            |c| c.gains.k2),
        opt!("k3", "", Real, Bounds::open(0.0, 1.0),
            "`k3`, horizontal velocity error contraction per step of the tilt law.",
            |c| c.gains.k3),
        opt!("zoh_correction", Flag, needs [],
            "Shift block C's velocity references by `-Ts a_ref / 2` (the zero-order hold of Table I's position rows).",
            |c| c.zoh_correction),
        opt!("beta", "", Real, Bounds::above(0.0, 100.0),
            "Sigmoid slope `β` of the high-order terms.",
            |c| c.beta),
        OptionDef {
            key: "tilt_max_deg",
            unit: "deg",
            kind: options::Kind::Real,
            len: 1,
            axes: ["", "", ""],
            range: Bounds::open(0.0, 90.0),
            doc: "Largest roll or pitch reference (45° in the paper).",
            needs: &[],
            get: |c, _| c.tilt_max_rad.to_degrees(),
            set: |c, _, v| c.tilt_max_rad = v.to_radians(),
        },
        opt!("tilt_cone", Flag, needs [],
            "Apply the tilt limit to the total tilt (a cone) instead of roll and pitch separately (the look-ahead law).",
            |c| c.tilt_cone),
        opt!("tau_max_nm", "N m", Real, Bounds::above(0.0, 100.0),
            "Moment budget `τ_max` of the rotational sliding mode (sets `v1,0`).",
            |c| c.tau_max_nm),
        opt!("disturbance_tau_s", "s", Real, Bounds::closed(0.0, 100.0),
            "Time constant of the low-pass on the learned velocity terms the law uses (0: unfiltered).",
            |c| c.disturbance_tau_s),
        opt!("learning", Flag, needs [],
            "Train the RHONN weights on-line (off: frozen at their initial values).",
            |c| c.learning),
        opt!("warmup_steps", "steps", Count, Bounds::closed(0.0, 1e6),
            "Control steps after start during which the law uses the nominal drift while the identifier already trains.",
            |c| c.warmup_steps),
        rate[0], rate[1], rate[2], rate[3], rate[4], rate[5],
        vel[0], vel[1], vel[2], vel[3], vel[4], vel[5],
        opt!("tilt_shaping.enabled", Flag, needs [],
            "Limit the roll/pitch references' own angular acceleration to a share of the sliding mode's budget.",
            |c| c.tilt_shaping),
        opt!("tilt_shaping.share", "", Real, Bounds::above(0.0, 100.0),
            "Share of the rotational budget `v1,0` the references' motion may use.",
            |c| c.tilt_accel_share),
        opt!("tilt_shaping.moving_target", Flag, needs [],
            "Shape the references relative to their targets' own motion instead of as if each target stopped.",
            |c| c.shape_moving_target),
        opt!("speed_terms.enabled", Flag, needs [],
            "The velocity neurons also carry the speed terms `Ts |v| v_i` and `Ts v_i` (drag, blade flapping).",
            |c| c.speed_terms),
        opt!("speed_terms.p0", "", Real, Bounds::above(0.0, 1e12),
            "Initial variance of each speed-term weight.",
            |c| c.ekf_speed.p0),
        opt!("speed_terms.q", "", Real, Bounds::closed(0.0, 1e12),
            "Random-walk variance per step of each speed-term weight.",
            |c| c.ekf_speed.q),
        opt!("delay_compensation.enabled", Flag, needs [],
            "Run the law at the state the believed delay ahead, predicted with the commands in flight.",
            |c| c.delay_compensation),
        opt!("lag_compensation.enabled", Flag, needs [],
            "Command what moves the believed rotor lag's delivered thrust to the law's request by the end of its period.",
            |c| c.lag_compensation),
        opt!("lag_compensation.share", "", Real, Bounds::closed(0.0, 1.0),
            "Share of that end-of-period inverse (1: the full inverse; 0: the request itself).",
            |c| c.lag_inversion_share),
        opt!("train_on_delivered.enabled", Flag, needs [],
            "Train the identifier on the thrust the believed actuators delivered over the last period instead of the command sent.",
            |c| c.train_on_delivered),
        opt!("reaching.enabled", Flag, needs [],
            "Discrete reaching laws for the sliding modes instead of the paper's one-step reach.",
            |c| c.reaching),
        opt!("reaching.rot", "", Axes, Bounds::below(0.0, 1.0), axes ["roll", "pitch", "yaw"],
            "`Λ`: the rotational sliding variable contracts by this per step, one number or [roll, pitch, yaw].",
            |c| c.reaching_rot),
        opt!("reaching.climb", "", Real, Bounds::below(0.0, 1.0),
            "`λ`: the climb-rate error contracts by this per step.",
            |c| c.reaching_climb),
        opt!("rate_observer.enabled", Flag, needs [],
            "The law reads the identifier's body-rate prediction corrected by a share of the gyro, not the gyro itself.",
            |c| c.rate_observer),
        opt!("rate_observer.gain", "", Real, Bounds::above(0.0, 1.0),
            "`L`: the share of the measured rates in the observer's correction.",
            |c| c.rate_observer_gain),
        opt!("rate_observer.mean_gyro", Flag, needs ["rate_observer.enabled"],
            "The observer corrects with the period's mean bias-corrected gyro, not the estimate's latest rates.",
            |c| c.rate_observer_mean_gyro),
        opt!("rate_observer.band", Flag, needs ["rate_observer.enabled"],
            "The observed rates kept within `rate_observer.band_rad_s` of the measured rates on each axis, so a model error cannot bias them by more (within the band the observer is as without it).",
            |c| c.rate_observer_band),
        opt!("rate_observer.band_rad_s", "rad/s", Real, Bounds::above(0.0, 100.0),
            "The largest difference per axis between the observed and the measured body rates.",
            |c| c.rate_observer_band_rad_s),
        opt!("actuator_id.enabled", Flag,
            needs ["delay_compensation.enabled", "lag_compensation.enabled", "train_on_delivered.enabled"],
            "Identify the actuators' lag and delay on-line among candidates around `[controller.model]`'s and compensate with the best.",
            |c| c.actuator_id.enabled),
        opt!("actuator_id.tau_ratio", "", Real, Bounds::closed(1.05, 4.0),
            "Ratio between neighbouring candidate time constants (`τ/r, τ, r τ`).",
            |c| c.actuator_id.tau_ratio),
        opt!("actuator_id.window_s", "s", Real, Bounds::closed(0.1, 100.0),
            "Forgetting window of the candidates' costs.",
            |c| c.actuator_id.window_s),
        opt!("imu_disturbance.enabled", Flag, needs ["train_on_delivered.enabled"],
            "The velocity disturbance the law rejects is the IMU's specific force less the believed delivered thrust, its mean the identifier's.",
            |c| c.imu_disturbance),
        opt!("imu_disturbance.blend_s", "s", Real, Bounds::above(0.0, 100.0),
            "Time constant of the low-pass that moves the measured disturbance's mean to the identifier's.",
            |c| c.imu_disturbance_blend_s),
        opt!("incremental_moments.enabled", Flag, needs ["train_on_delivered.enabled"],
            "Block B's moments an increment on the IMU's filtered angular acceleration (INDI's inner loop).",
            |c| c.incremental_moments),
        opt!("incremental_moments.filter_hz", "Hz", Real, Bounds::above(0.0, 1000.0),
            "Cut-off of the filter on gyro and believed moment.",
            |c| c.incremental_filter_hz),
        opt!("correction_filter.enabled", Flag, needs [],
            "Low-pass the tilt law's translational correction (velocity-error feedback less the disturbance; the path's own acceleration unfiltered), so measurement noise does not reach the rotors.",
            |c| c.correction_filter),
        opt!("correction_filter.hz", "Hz", Real, Bounds::above(0.0, 1000.0),
            "Cut-off of the second-order correction low-pass.",
            |c| c.correction_filter_hz),
        opt!("correction_filter.split", Flag, needs ["correction_filter.enabled"],
            "The correction's velocity-error feedback and its disturbance pass two low-passes (`correction_filter.hz`, `correction_filter.disturbance_hz`) instead of one on their difference, so the disturbance reaches the tilt without the feedback's noise filter (`angle_law = look-ahead` only).",
            |c| c.correction_filter_split),
        opt!("correction_filter.disturbance_hz", "Hz", Real, Bounds::closed(0.0, 1000.0),
            "Cut-off of the disturbance's own second-order low-pass with `correction_filter.split` (0: none beyond `disturbance_tau_s`).",
            |c| c.correction_filter_disturbance_hz),
        opt!("position_error_limit.enabled", Flag, needs [],
            "Block C's position feedback acts on the position error saturated in norm (the path's own velocity kept), so a large error asks for a speed the tilt cone can brake from.",
            |c| c.position_error_limit),
        opt!("position_error_limit.m", "m", Real, Bounds::above(0.0, 1000.0),
            "The norm the position error is saturated to.",
            |c| c.position_error_limit_m),
        opt!("feedback_limit.enabled", Flag, needs [],
            "The tilt law's velocity-error feedback saturated in horizontal norm (the disturbance and the path's acceleration kept), so a large velocity error asks for a tilt the attitude loop follows in its linear range (`angle_law = look-ahead` only).",
            |c| c.feedback_limit),
        opt!("feedback_limit.m_s2", "m/s^2", Real, Bounds::above(0.0, 1000.0),
            "The horizontal norm the tilt law's velocity-error feedback is saturated to.",
            |c| c.feedback_limit_m_s2),
        opt!("feedback_limit.per_path_speed", "1/s", Real, Bounds::closed(0.0, 1000.0),
            "How much the feedback's saturation grows with the path's horizontal speed, m/s^2 per m/s (0: not at all), so a vehicle behind a moving path catches up faster than one blown off a path at rest is pushed back.",
            |c| c.feedback_limit_per_path_speed),
        opt!("braking_limit.enabled", Flag, needs [],
            "Block C's horizontal position request capped at sqrt(2 a |z3,xy|) along the error (z3 after `position_error_limit`), the speed from which the vehicle stops within the error at deceleration `braking_limit.m_s2`.",
            |c| c.braking_limit),
        opt!("braking_limit.m_s2", "m/s^2", Real, Bounds::above(0.0, 1000.0),
            "The deceleration of the braking bound on the position request.",
            |c| c.braking_limit_m_s2),
        opt!("tilt_rate_reference.enabled", Flag, needs [],
            "Block A's roll/pitch rate feed-forward is the tilt targets' own rate (the path's jerk) plus a share of the rest of the references' change per step, not the whole differentiated change.",
            |c| c.tilt_rate_reference),
        opt!("tilt_rate_reference.feedback_share", "", Real, Bounds::closed(0.0, 1.0),
            "Share of the references' feedback-driven change per step kept in the rate feed-forward.",
            |c| c.tilt_rate_feedback_share),
        opt!("estimate_smoothing.enabled", Flag, needs [],
            "The law sees the estimate with its corrections at each position fix spread over a low-pass (the part of its change the IMU explains passes at once), so the fix noise does not step the tilt references.",
            |c| c.estimate_smoothing),
        opt!("estimate_smoothing.per_fix", "", Real, Bounds::above(0.0, 100.0),
            "Time constant of the low-pass the fix corrections pass, in intervals between position fixes.",
            |c| c.estimate_smoothing_per_fix),
        opt!("disturbance_band.enabled", Flag, needs [],
            "The velocity disturbance the law rejects passes a slower low-pass kept within `disturbance_band.m_s2` of the `disturbance_tau_s` one on each body axis, so small fast force changes (turbulence) are spread out and a large one passes less the band at once.",
            |c| c.disturbance_band),
        opt!("disturbance_band.tau_s", "s", Real, Bounds::above(0.0, 100.0),
            "Time constant of the slow low-pass on the disturbance.",
            |c| c.disturbance_band_tau_s),
        opt!("disturbance_band.m_s2", "m/s^2", Real, Bounds::above(0.0, 1000.0),
            "The largest difference per body axis between the slow and the fast filter's disturbance.",
            |c| c.disturbance_band_m_s2),
        opt!("aero_split.enabled", Flag, needs ["imu_disturbance.enabled"],
            "The measured velocity disturbance split into a speed-dependent model (the speed terms plus `aero_split.drag_per_s`), taken out at the velocity of the period measured and put back unfiltered at the state the law runs at, and the residual, which alone passes the low-passes.",
            |c| c.aero_split),
        opt!("aero_split.drag_per_s", "1/s", Real, Bounds::closed(0.0, 100.0),
            "Linear rotor-drag belief of the split's model: horizontal force per unit mass and body velocity the speed terms do not carry (0: the speed terms alone).",
            |c| c.aero_split_drag_per_s),
        opt!("moment_filter.enabled", Flag, needs ["train_on_delivered.enabled"],
            "The law's roll, pitch and yaw moments pass a first-order low-pass before the mixer and the lag inverse (the collective does not); the believed actuators record the filtered command, so the predictor, the identifier and the next step's law see it.",
            |c| c.moment_filter),
        opt!("moment_filter.hz", "Hz", Real, Bounds::above(0.0, 1000.0),
            "Cut-off of the first-order moment low-pass.",
            |c| c.moment_filter_hz),
    ]
};

/// Every option of `neural-smc` and its presets, declared once: the keys of
/// `[controller.neural_smc]`, the C ABI's `nq_neural_smc_set`, the reference page and
/// `summary.json`'s `params` all come from these rows. A new option is a field of
/// [`NeuralSmcConfig`] (with its default) and its row here.
pub const OPTIONS: [OptionDef<NeuralSmcConfig>; 77] =
    options::concat(&OWN, &lap_learner_options!());
