//! `indi`: incremental nonlinear dynamic inversion (Smeur, Chu and de Croon, "Adaptive
//! incremental nonlinear dynamic inversion for attitude control of micro air vehicles", JGCD
//! 2016; Smeur, de Croon and Chu, "Cascaded incremental nonlinear dynamic inversion for MAV
//! disturbance rejection", CEP 2018; Tal and Karaman, "Accurate tracking of aggressive quadrotor
//! trajectories using incremental nonlinear dynamic inversion and differential flatness", IEEE
//! TCST 2021). The baseline the field's fastest tracking results use: instead of a model of the
//! disturbances, it feeds back what the IMU measures, the specific force and the angular
//! acceleration, and asks the rotors for an *increment* on what they deliver now.
//!
//! # The law, per control step
//!
//! 1. **Measurement** (from [`Measurements`]): the mean of the period's gyro samples `w_bar`
//!    and specific-force samples `f_bar` (body axes), less the on-board estimator's bias
//!    estimate when one runs (as a flight stack's bias-corrected IMU topics are). The mean over
//!    the period is the first stage of the filter: it averages the IMU noise over its samples.
//! 2. **The actuators it believes**: the delivered thrusts of the first-order lag and delay of
//!    `[controller.model]` ([`InFlight`], the model `se3-tuned`'s lag inversion uses), averaged
//!    over the same period (trapezoid of the delivered thrust at its two ends): the moment
//!    `M_bar` and the collective `T_bar` that made `w_bar` and `f_bar`.
//! 3. **The same low-pass filter on measurement and command** (a second-order, critically
//!    damped low-pass at `filter_hz`, two first-order stages stepped at `Ts`): `w_f`, `f_f` on the
//!    measurements, `M_f`, `T_f` on the believed actuator output. The difference of two period
//!    means `(w_bar_k - w_bar_{k-1}) / Ts` is the angular acceleration weighted over the two
//!    periods, so the moment it is compared with is `(M_bar_k + M_bar_{k-1}) / 2`. Filtered
//!    alike, measurement and command stay synchronous: what INDI needs for the increment to be
//!    the effect of the command and nothing else.
//! 4. **Disturbance force**: `d = m R f_f - T_f R e3` (inertial, N): what the accelerometer
//!    measures that the believed thrust does not explain (wind, drag, a payload, a lost rotor).
//! 5. **Outer loop** (on the state predicted over the believed delay, as `se3-tuned` does, with
//!    `d` acting in the prediction): `a_des = a_ref - kp sat_L(ex) - kv ev - ki int(ex)`
//!    (`kp = pos_wn^2`, `kv = 2 pos_zeta pos_wn`, `ki = pos_wi pos_wn^2`), and the force
//!    `F = m (a_des + g e3) - d`. This is INDI's increment written out: with the filtered
//!    acceleration `a_f = R f_f - g e3` and the filtered thrust vector `F_f = T_f R e3`,
//!    `F = F_f + m (a_des - a_f)`. The lift floor and tilt cone of `se3` cut it; `Rd` from
//!    `F / |F|` and the reference yaw; the collective is `F . R e3`.
//! 6. **Inner loop**, incremental on angular acceleration: the attitude error `eR` (Lee) asks
//!    for a body rate `w_cmd = w_d - ka eR` (limited to `attitude_rate_limit` in norm; `w_d`
//!    the flatness feed-forward: the rate of `Rd` along the reference jerk and yaw rate, a
//!    central difference of `Rd` at `F +- Ts m j_ref`), the rate error for an angular acceleration
//!    `alpha_des = kw (w_cmd - w)`, and the moment is `M = M_f + J (alpha_des - alpha_f)` with
//!    `alpha_f = (w_f,k - w_f,k-1) / Ts` (`ka = att_wn / (2 att_zeta)`, `kw = 2 att_zeta att_wn`:
//!    the closed loop `s^2 + 2 zeta wn s + wn^2`; yaw with its own `yaw_wn`).
//! 7. **Lag inversion** around the wrench the believed actuators deliver at `t_{k+D}` (as
//!    `se3-tuned`: `lag_inversion` is the share of the one-period inversion), then allocation
//!    under saturation by [`mixer::allocate`]; the command enters the believed actuators' ring.
//!
//! # Without IMU samples
//!
//! On the idealised loop (no simulated sensors) [`Measurements`] is empty and `indi` falls back
//! to the estimate: `w_bar` is the estimate's body rate, and the specific force is the one the
//! believed thrust makes (`f_bar = T_bar e3 / m`), so `d = 0` and the outer loop is nonlinear
//! dynamic inversion with the PID terms alone. The integrator is what rejects a disturbance
//! there; with the IMU it only removes the accelerometer's bias (which `d` takes for a force).
//!
//! # Anti-windup
//!
//! The integrator (`ki int(ex)`, m/s^2, each axis clamped to `integral_accel_limit`) does not
//! integrate an axis while the force is cut (tilt cone, lift floor, collective saturation) in
//! the direction integration would push.

use crate::real::{self, Real};

use crate::controller::{check_inputs, Command, ControlError, Controller};
use crate::incremental::{imu_means, ForceIncrement, RotationalIncrement};
use crate::math::{clamp, sat};
use crate::measurements::Measurements;
use crate::mixer;
use crate::model::rotation_body_to_inertial;
use crate::opt;
use crate::options::{Bounds, OptionDef};
use crate::params::Params;
use crate::reference::RefWindow;
use crate::se3::{desired_attitude, vee};
use crate::se3_tuned::{reference_ahead, ActuatorBelief, InFlight};
use crate::state::{State, Thrusts, Wrench};
use crate::telemetry::{self, Probe, Signal, SignalGroup as G};
use nalgebra::{Matrix3, Vector3};

/// The gains and options of [`Indi`], in physical units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IndiDesign {
    /// Natural frequency of the position loop, rad/s.
    pub pos_wn: Real,
    /// Damping ratio of the position loop.
    pub pos_zeta: Real,
    /// Integrator rate, rad/s (`ki = pos_wi pos_wn^2`; 0: none).
    pub pos_wi: Real,
    /// Largest position error the proportional term acts on, m.
    pub position_error_limit: Real,
    /// Largest acceleration the integrator holds, per axis, m/s^2.
    pub integral_accel_limit: Real,
    /// Natural frequency of the roll and pitch attitude loop, rad/s.
    pub att_wn: Real,
    /// Damping ratio of the attitude loops.
    pub att_zeta: Real,
    /// Natural frequency of the yaw loop, rad/s.
    pub yaw_wn: Real,
    /// Largest body rate the attitude error asks for, rad/s.
    pub attitude_rate_limit: Real,
    /// Cut-off of the low-pass filter on measurement and command, Hz.
    pub filter_hz: Real,
    /// Share of the one-period inversion of the believed lag, in [0, 1].
    pub lag_inversion: Real,
    /// Evaluate the outer and attitude laws on the state predicted over the believed delay.
    pub delay_predictor: bool,
    /// Largest commanded tilt, rad.
    pub max_tilt: Real,
    /// Lift floor as a fraction of `m g`.
    pub min_lift_fraction: Real,
}

impl IndiDesign {
    /// The tuned defaults (`neuroquad tune --spec tunes/indi.toml`, record
    /// `tunes/indi.record.json`; a test in `neuroquad-sim` ties the two together).
    pub const DEFAULT: IndiDesign = IndiDesign {
        pos_wn: 6.089583506219958,
        pos_zeta: 0.8144997273608827,
        pos_wi: 0.014925811097266399,
        position_error_limit: 0.18165100852872593,
        integral_accel_limit: 2.0,
        att_wn: 15.362872461193792,
        att_zeta: 0.7995159452008862,
        yaw_wn: 6.2705458893703865,
        attitude_rate_limit: 12.930054386914511,
        filter_hz: 12.417348097254374,
        lag_inversion: 0.819742202644658,
        delay_predictor: true,
        max_tilt: real::consts::FRAC_PI_4,
        min_lift_fraction: 0.05,
    };
}

impl Default for IndiDesign {
    fn default() -> Self {
        IndiDesign::DEFAULT
    }
}

pub use crate::incremental::LowPass;

/// Every option of `indi` (`[controller.indi]`), declared once.
pub const OPTIONS: [OptionDef<IndiDesign>; 14] = [
    opt!("pos_wn_rad_s", "rad/s", Real, Bounds::above(0.0, 1000.0),
        "Natural frequency of the position loop.", |c| c.pos_wn),
    opt!("pos_zeta", "", Real, Bounds::above(0.0, 10.0),
        "Damping ratio of the position loop.", |c| c.pos_zeta),
    opt!("pos_wi_rad_s", "rad/s", Real, Bounds::closed(0.0, 1000.0),
        "Integrator rate (`ki = pos_wi pos_wn^2`; 0: no integrator).", |c| c.pos_wi),
    opt!("position_error_limit_m", "m", Real, Bounds::above(0.0, 1000.0),
        "Largest position error the proportional term acts on.", |c| c.position_error_limit),
    opt!("integral_accel_limit_m_s2", "m/s^2", Real, Bounds::above(0.0, 1000.0),
        "The integrator's clamp per axis.", |c| c.integral_accel_limit),
    opt!("att_wn_rad_s", "rad/s", Real, Bounds::above(0.0, 1000.0),
        "Natural frequency of the roll and pitch attitude loop.", |c| c.att_wn),
    opt!("att_zeta", "", Real, Bounds::above(0.0, 10.0),
        "Damping ratio of the attitude loops.", |c| c.att_zeta),
    opt!("yaw_wn_rad_s", "rad/s", Real, Bounds::above(0.0, 1000.0),
        "Natural frequency of the yaw loop.", |c| c.yaw_wn),
    opt!("attitude_rate_limit_rad_s", "rad/s", Real, Bounds::above(0.0, 1000.0),
        "Largest body rate the attitude error asks for.", |c| c.attitude_rate_limit),
    opt!("filter_hz", "Hz", Real, Bounds::above(0.0, 1000.0),
        "Cut-off of the low-pass on measurement and command (below the control rate's Nyquist frequency).",
        |c| c.filter_hz),
    opt!("lag_inversion", "", Real, Bounds::closed(0.0, 1.0),
        "Share of the one-period inversion of the believed rotor lag.", |c| c.lag_inversion),
    opt!("delay_predictor", Flag, needs [],
        "Run the outer and attitude laws on the state predicted over the believed delay.",
        |c| c.delay_predictor),
    OptionDef {
        key: "max_tilt_deg",
        unit: "deg",
        kind: crate::options::Kind::Real,
        len: 1,
        axes: ["", "", ""],
        range: Bounds::above(0.0, 85.0),
        doc: "Largest commanded tilt.",
        needs: &[],
        get: |c, _| c.max_tilt.to_degrees(),
        set: |c, _, v| c.max_tilt = v.to_radians(),
    },
    opt!("min_lift_fraction", "", Real, Bounds::open(0.0, 1.0),
        "Lift floor as a fraction of `m g`.", |c| c.min_lift_fraction),
];

/// The telemetry of [`Indi`] (prefix `indi_`): `dist_x/y/z` (the measured disturbance force
/// `d`, N, inertial); `alpha_1..3` (the filtered angular acceleration, rad/s^2); `imu` (1 when
/// the period carried IMU samples); `att_err` (angle between `R` and `Rd`, rad); `force_cut` (1
/// when the request was cut).
const TABLE: [Probe<Indi>; 9] = [
    Probe::new(Signal::new("indi_dist_x", "N", G::Other), |c| c.tel.dist.x),
    Probe::new(Signal::new("indi_dist_y", "N", G::Other), |c| c.tel.dist.y),
    Probe::new(Signal::new("indi_dist_z", "N", G::Other), |c| c.tel.dist.z),
    Probe::new(Signal::new("indi_alpha_1", "rad/s^2", G::Other), |c| {
        c.tel.alpha.x
    }),
    Probe::new(Signal::new("indi_alpha_2", "rad/s^2", G::Other), |c| {
        c.tel.alpha.y
    }),
    Probe::new(Signal::new("indi_alpha_3", "rad/s^2", G::Other), |c| {
        c.tel.alpha.z
    }),
    Probe::new(Signal::new("indi_imu", "1", G::Other), |c| {
        c.tel.imu as u8 as Real
    }),
    Probe::new(Signal::new("indi_att_err", "rad", G::TrackingError), |c| {
        c.tel.att_err
    }),
    Probe::new(Signal::new("indi_force_cut", "1", G::LimitActive), |c| {
        c.tel.force_cut as u8 as Real
    }),
];

/// The signals of [`Indi`], in the order of its telemetry.
pub const SIGNALS: [Signal; 9] = telemetry::signals(&TABLE);

#[derive(Clone, Copy, Debug, PartialEq, Default)]
struct Tel {
    dist: Vector3<Real>,
    alpha: Vector3<Real>,
    imu: bool,
    att_err: Real,
    force_cut: bool,
}

/// The INDI controller (name `indi`). See the module documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Indi {
    params: Params,
    design: IndiDesign,
    actuators: InFlight,
    /// Believed delivered thrusts at the start of the period just flown.
    delivered_before: Thrusts,
    /// Gyro and believed moment, filtered alike.
    rotation: RotationalIncrement,
    /// Specific force and believed collective, filtered alike.
    force: ForceIncrement,
    /// The integrator `ki int(ex)`, m/s^2, inertial.
    xi: Vector3<Real>,
    tel: Tel,
}

impl Indi {
    /// A controller for the nominal parameters `params`, with `design`, believing `belief`
    /// about its actuators.
    pub fn new(params: Params, design: IndiDesign, belief: ActuatorBelief) -> Self {
        let hover = Thrusts::uniform(params.hover_thrust_per_rotor());
        let ts = params.ts;
        Indi {
            params,
            design,
            actuators: InFlight::new(belief, hover).with_period(ts),
            delivered_before: hover,
            rotation: RotationalIncrement::new(design.filter_hz, ts),
            force: ForceIncrement::new(design.filter_hz, ts),
            xi: Vector3::zeros(),
            tel: Tel::default(),
        }
    }

    /// The default design, ideal actuators.
    pub fn from_params(params: Params) -> Self {
        Indi::new(params, IndiDesign::DEFAULT, ActuatorBelief::IDEAL)
    }

    /// The design in use.
    pub fn design(&self) -> &IndiDesign {
        &self.design
    }

    /// The measured disturbance force `d` of the last step, N (inertial).
    pub fn disturbance(&self) -> Vector3<Real> {
        self.tel.dist
    }

    /// The integrator `ki int(ex)`, m/s^2 (inertial).
    pub fn integral(&self) -> Vector3<Real> {
        self.xi
    }

    fn cut(&self, f: Vector3<Real>) -> Vector3<Real> {
        let min_lift = self.design.min_lift_fraction * self.params.mass * self.params.gravity;
        let mut f = f;
        if f.z < min_lift || f.z.is_nan() {
            f.z = min_lift;
        }
        let horizontal = real::hypot(f.x, f.y);
        let allowed = f.z * real::tan(clamp(self.design.max_tilt, 0.0, 1.5));
        if horizontal > allowed {
            let s = allowed / horizontal;
            f.x *= s;
            f.y *= s;
        }
        f
    }

    fn law(
        &mut self,
        m_in: &Measurements,
        x: &State,
        reference: &RefWindow,
    ) -> Result<Command, ControlError> {
        check_inputs(x, reference)?;
        let p = self.params;
        let d = self.design;
        let ts = p.ts;
        let mass = p.mass;
        let j = Vector3::from(p.inertia);

        // 2. The believed actuator output over the period just flown.
        let now = *self.actuators.delivered();
        let mean = Thrusts(core::array::from_fn(|i| {
            0.5 * (self.delivered_before.0[i] + now.0[i])
        }));
        let w_mean = mixer::mix(&p, &mean);
        let m_bar = Vector3::new(w_mean.roll, w_mean.pitch, w_mean.yaw);

        // 1. The period's measurements (or the estimate's rate and the believed force).
        let measured = imu_means(m_in);
        let (w_bar, f_bar) =
            measured.unwrap_or((x.rates(), Vector3::new(0.0, 0.0, w_mean.thrust / mass)));
        self.tel.imu = measured.is_some();

        // 3. The same filter on both.
        let rot_inc = self.rotation.step(&w_bar, &m_bar, ts);
        let (alpha_f, m_f) = (rot_inc.alpha, rot_inc.moment);
        let (f_f, t_f) = self.force.step(&f_bar, w_mean.thrust);
        self.tel.alpha = alpha_f;

        // 4. The disturbance force the accelerometer measures.
        let rot_now = rotation_body_to_inertial(x.phi, x.theta, x.psi);
        let dist = if self.tel.imu {
            rot_now * (f_f * mass - Vector3::new(0.0, 0.0, t_f))
        } else {
            Vector3::zeros()
        };
        let dist = if dist.iter().all(|v| v.is_finite()) {
            dist
        } else {
            Vector3::zeros()
        };
        self.tel.dist = dist;

        // 5. Outer loop on the state predicted over the believed delay.
        let belief = *self.actuators.belief();
        let delay = if d.delay_predictor { belief.delay() } else { 0 };
        let (xe, delivered) = if delay > 0 {
            self.actuators.predict(&p, x, &dist)
        } else {
            (*x, now)
        };
        let r = reference_ahead(reference, delay, ts);
        let rot = rotation_body_to_inertial(xe.phi, xe.theta, xe.psi);
        let b1 = rot.column(0).into_owned();
        let b3 = rot.column(2).into_owned();
        let ex = xe.position() - r.pos;
        let ev = rot * xe.velocity_body() - r.vel;
        let n_ex = ex.norm();
        let ex_p = if n_ex > d.position_error_limit && n_ex.is_finite() {
            ex * (d.position_error_limit / n_ex)
        } else {
            ex
        };
        let kp = d.pos_wn * d.pos_wn;
        let kv = 2.0 * d.pos_zeta * d.pos_wn;
        let a_des = r.acc - kp * ex_p - kv * ev - self.xi;
        let mut requested = mass * a_des - dist;
        requested.z += mass * p.gravity;
        let f = self.cut(requested);
        let rd_of = |f: Vector3<Real>, yaw: Real| {
            let n = f.norm();
            let b3d = if n.is_finite() && n > 1e-9 {
                f / n
            } else {
                Vector3::z()
            };
            desired_attitude(&b3d, yaw, &b1)
        };
        let rd: Matrix3<Real> = rd_of(f, r.yaw);
        // The desired body rate from the reference jerk (the flatness feed-forward of Tal and
        // Karaman): `Rd` at `F +- h m j_ref` and `yaw +- h yaw_rate`, central difference.
        let h = ts;
        let f_dot = mass * r.jerk;
        let rd_plus = rd_of(self.cut(requested + f_dot * h), r.yaw + h * r.yaw_rate);
        let rd_minus = rd_of(self.cut(requested - f_dot * h), r.yaw - h * r.yaw_rate);
        let dr = rd.transpose() * (rd_plus - rd_minus);
        let omega_ff = vee(&((dr - dr.transpose()) * 0.5)) / (2.0 * h);

        // 6. Inner loop, incremental on angular acceleration.
        let e_r = 0.5 * vee(&(rd.transpose() * rot - rot.transpose() * rd));
        let omega_d = rot.transpose() * rd * omega_ff;
        let wn = Vector3::new(d.att_wn, d.att_wn, d.yaw_wn);
        let z = d.att_zeta.max(1e-3);
        let ka = wn / (2.0 * z);
        let kw = wn * (2.0 * z);
        let mut rate_req = -ka.component_mul(&e_r);
        let n_rate = rate_req.norm();
        if n_rate > d.attitude_rate_limit && n_rate.is_finite() {
            rate_req *= d.attitude_rate_limit / n_rate;
        }
        let omega_cmd = omega_d + rate_req;
        let alpha_des = kw.component_mul(&(omega_cmd - xe.rates()));
        let moment = m_f + j.component_mul(&(alpha_des - alpha_f));
        let mut wanted = Wrench {
            roll: moment.x,
            pitch: moment.y,
            yaw: moment.z,
            thrust: f.dot(&b3),
        };
        let finite = wanted.is_finite();
        if !finite {
            wanted = Wrench {
                thrust: mass * p.gravity,
                ..Wrench::default()
            };
        }

        // 7. Lag inversion, allocation, the believed actuators.
        let a = belief.decay(ts);
        let gain = 1.0 + clamp(d.lag_inversion, 0.0, 1.0) * (1.0 / (1.0 - a) - 1.0);
        let w0 = mixer::mix(&p, &delivered);
        let send = if a > 0.0 {
            Wrench {
                roll: w0.roll + gain * (wanted.roll - w0.roll),
                pitch: w0.pitch + gain * (wanted.pitch - w0.pitch),
                yaw: w0.yaw + gain * (wanted.yaw - w0.yaw),
                thrust: w0.thrust + gain * (wanted.thrust - w0.thrust),
            }
        } else {
            wanted
        };
        let alloc = mixer::allocate(&p, &send);
        self.delivered_before = now;
        self.actuators.push(&p, &alloc.thrusts);

        // Anti-windup: an axis holds while its force is cut the way integration pushes.
        let given = mixer::mix(&p, &alloc.thrusts).thrust;
        let collective_cut = if finite {
            (given - send.thrust) / gain
        } else {
            0.0
        };
        let cut = (f - requested) + b3 * collective_cut;
        self.tel.force_cut = cut.norm() > 1e-9 || alloc.saturated;
        let ki = d.pos_wi * kp;
        let ex_meas = x.position() - reference.now().pos;
        for i in 0..3 {
            if ki.is_nan() || ki <= 0.0 || !ki.is_finite() {
                self.xi[i] = 0.0;
                continue;
            }
            let e = sat(ex_meas[i], d.position_error_limit);
            // The request moves by -m ki e Ts; hold when the cut already points that way.
            let hold = cut[i] != 0.0 && e * cut[i] > 0.0;
            if !hold && e.is_finite() {
                self.xi[i] = sat(self.xi[i] + ts * ki * e, d.integral_accel_limit);
            }
        }

        let cos_err = clamp(0.5 * ((rd.transpose() * rot).trace() - 1.0), -1.0, 1.0);
        self.tel.att_err = real::acos(cos_err);
        Ok(Command {
            thrusts: alloc.thrusts,
            requested: wanted,
            saturated: alloc.saturated || !finite,
        })
    }
}

impl Controller for Indi {
    fn name(&self) -> &'static str {
        "indi"
    }

    /// The law with no measurements: the estimate's fallback (module documentation).
    fn step(
        &mut self,
        x: &State,
        reference: &RefWindow,
        _applied: &Thrusts,
    ) -> Result<Command, ControlError> {
        self.law(&Measurements::EMPTY, x, reference)
    }

    fn step_measured(
        &mut self,
        m: &Measurements,
        x: &State,
        reference: &RefWindow,
        _applied: &Thrusts,
    ) -> Result<Command, ControlError> {
        // `applied` is not used: the delivered thrust is not measured on a vehicle; the
        // controller runs on its own actuator model.
        self.law(m, x, reference)
    }

    fn signals(&self) -> &'static [Signal] {
        &SIGNALS
    }

    fn telemetry(&self, out: &mut [Real]) {
        telemetry::read(self, &TABLE, out)
    }

    fn visit_params(&self, visit: &mut dyn FnMut(&str, Real)) {
        crate::options::visit_values(&OPTIONS, &self.design, visit);
        let b = self.actuators.belief();
        visit("model_time_constant_s", b.time_constant_s);
        visit("model_delay_steps", b.delay_steps as Real);
    }
}
