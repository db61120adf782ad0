//! `se3-tuned`: the geometric SE(3) law of [`crate::se3`] (Lee, Leok, McClamroch, CDC 2010)
//! made into a baseline worth beating: the reference's jerk and snap fed forward, integral
//! action with anti-windup, a predictor over the transport delay it is told about, a partial
//! inversion of the rotor lag it is told about, thrust allocated under saturation by
//! [`mixer::allocate`], and gains found by an automatic, seeded procedure (`neuroquad tune`)
//! on training scenarios that are not the ones it is reported on. `se3` stays the Table II
//! reference, untouched.
//!
//! # The law, per control step
//!
//! 1. **Prediction** ([`predictor`]): with a believed delay of `D` periods the command computed
//!    now acts from `t_{k+D}`: the law is evaluated on the state predicted there from the
//!    measured one with the commands in flight (`delay_predictor`; with `predictor_integral`
//!    the integrator's force acts in the prediction too), and on the reference at
//!    `k+D` (the window's point, extrapolated with its jerk beyond `k+2`).
//! 2. **Force**: `F = -kx sat_L(ex) - kv ev - xi + m (a_ref + g e3)` (inertial; `xi` the
//!    integrator, in N; `sat_L` shortens `ex` to at most `position_error_limit`, keeping its
//!    direction), then the lift floor and the tilt cone of `se3`.
//! 3. **Desired attitude and its motion**: `Rd = [b2d x b3d, b2d, b3d]`, `b3d = F/|F|`, heading
//!    from the reference yaw. With `jerk_feedforward`, `F' = m j_ref` (plus `-kx ev - kv ea` with
//!    `force_derivative_feedback`) and, with `snap_feedforward`, `F'' = m s_ref`; `Rd` is
//!    evaluated at `F +- h F' + h^2/2 F''` and `yaw +- h yaw_rate` (`h = Ts`, the same cuts
//!    applied) and `Omega_d = vee(skew(Rd' (Rd+ - Rd-))) / 2h`,
//!    `Omega_d' = vee(skew(Rd' (Rd+ - 2 Rd + Rd-))) / h^2` (`Rd' Rd'' = hat(Omega_d') +
//!    hat(Omega_d)^2`, whose skew part is `hat(Omega_d')`). Central differences of the exact
//!    construction: no singular closed form, and the cuts are differentiated as they act. The
//!    reference jerk and snap are differences of the window's accelerations.
//! 4. **Moment** (Lee; the yaw axis with its own natural frequency `yaw_wn`; the angle loop's
//!    rate request `(kR/kOmega) eR` limited to `attitude_rate_limit` in norm, which keeps the
//!    attitude loop first order while the moment saturates): `M = -kR eR - kOmega eOmega + Omega x J Omega
//!    - J (hat(Omega) R' Rd Omega_d - R' Rd Omega_d')`, `u4 = F . R e3`.
//! 5. **Lag inversion**: with a believed lag `a = e^{-Ts/tau}` and the delivered wrench `W0`
//!    predicted at `t_{k+D}`, the command is `W0 + g (W - W0)` with
//!    `g = 1 + lag_inversion (1/(1 - a) - 1)`: `lag_inversion = 1` makes the delivered wrench
//!    reach `W` at the end of the period, 0 sends `W` (what a lag-blind law does). The full
//!    inversion multiplies measurement noise by `1/(1 - a)` (3 at tau = 0.05 s): the share is a
//!    tuned gain.
//! 6. **Allocation** under saturation by [`mixer::allocate`] (collective, then roll/pitch, then
//!    yaw given up first); the command enters the actuator model's ring.
//!
//! # Anti-windup
//!
//! The integrator `xi = ki int(ex)` (N, inertial, each axis clamped to
//! `integral_force_fraction m g`, its input to `integral_error_limit`) uses two documented
//! measures (Astrom & Hagglund, "Advanced PID control", 2006, section 3.5):
//!
//! * **conditional integration**: an axis does not integrate while the force it asks for is cut
//!   (tilt cone, lift floor, or the allocator's collective limit) *and* integrating would push
//!   the request further past the cut;
//! * **back-calculation, unwinding only**: the cut `dF = F_delivered - F_requested` is fed
//!   back, `xi += -Ts dF / antiwindup_tracking_s`, when that moves `xi` toward zero (and never
//!   past it), so the integrator unwinds while a limit is active. Classical back-calculation
//!   also winds `xi` against a cut made by the proportional term; on a 1.2 m setpoint step that
//!   drove `xi` from clamp to clamp and the vehicle limit-cycled.
//!
//! # Cost
//!
//! Three calls of `desired_attitude` instead of one with the feed-forward on, and the predictor's
//! `8 D` model evaluations; measured by `neuroquad bench` (docs/src/results/speed.md).

use crate::real::{self, Real};

pub mod design;
pub mod predictor;

pub use design::{Se3TunedDesign, OPTIONS};
pub use predictor::{ActuatorBelief, InFlight, MAX_DELAY_STEPS};

use crate::controller::{check_inputs, Command, ControlError, Controller};
use crate::math::{clamp, sat};
use crate::mixer;
use crate::model::rotation_body_to_inertial;
use crate::params::Params;
use crate::reference::RefWindow;
use crate::repetitive::Repetitive;
use crate::se3::{desired_attitude, vee, Se3Gains};
use crate::state::{State, Thrusts, Wrench};
use crate::telemetry::{self, Probe, Signal, SignalGroup as G};
use nalgebra::{Matrix3, Vector3};

/// The reference at `k + D`: position, velocity, acceleration, jerk, snap, yaw, yaw rate.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Ahead {
    pub(crate) pos: Vector3<Real>,
    pub(crate) vel: Vector3<Real>,
    pub(crate) acc: Vector3<Real>,
    pub(crate) jerk: Vector3<Real>,
    pub(crate) snap: Vector3<Real>,
    pub(crate) yaw: Real,
    pub(crate) yaw_rate: Real,
}

/// The reference `d` periods ahead from the window `k, k+1, k+2` (differences of its
/// accelerations for jerk and snap; beyond `k+2`, a Taylor extension of the last point).
pub(crate) fn reference_ahead(w: &RefWindow, d: usize, ts: Real) -> Ahead {
    let [a0, a1, a2] = [w.at(0).acc, w.at(1).acc, w.at(2).acc];
    let snap = (a2 - 2.0 * a1 + a0) / (ts * ts);
    let jerk = match d {
        0 => (a1 - a0) / ts,
        1 => (a2 - a0) / (2.0 * ts),
        _ => (a2 - a1) / ts,
    };
    let p = w.at(d);
    let dt = d.saturating_sub(2) as Real * ts;
    Ahead {
        pos: p.pos + p.vel * dt + p.acc * (dt * dt / 2.0) + jerk * (dt * dt * dt / 6.0),
        vel: p.vel + p.acc * dt + jerk * (dt * dt / 2.0),
        acc: p.acc + jerk * dt,
        jerk,
        snap,
        yaw: p.yaw + p.yaw_rate * dt,
        yaw_rate: p.yaw_rate,
    }
}

/// The skew-symmetric part of a matrix.
fn skew(a: &Matrix3<Real>) -> Matrix3<Real> {
    (a - a.transpose()) * 0.5
}

/// The telemetry of [`Se3Tuned`] (prefix `se3t_`): `phi_d`, `theta_d` (roll and pitch of
/// `Rd`); `omega_d_1..3` (the desired body rate fed forward); `int_x/y/z` (the integrator
/// `xi`, N); `att_err` (angle between `R` and `Rd`); `pred_shift` (distance between the
/// predicted and the measured position); `force_cut` (1 when the tilt cone, the lift floor or
/// the allocator cut the request); `int_hold` (1 when an axis's integration was held);
/// `rate_limited` (1 when the attitude loop's rate request was limited).
const TABLE: [Probe<Se3Tuned>; 13] = [
    Probe::new(
        Signal::new("se3t_phi_d", "rad", G::AttitudeReference),
        |c| real::atan2(c.tel.rd_row3[1], c.tel.rd_row3[2]),
    ),
    Probe::new(
        Signal::new("se3t_theta_d", "rad", G::AttitudeReference),
        |c| real::asin(clamp(-c.tel.rd_row3[0], -1.0, 1.0)),
    ),
    Probe::new(
        Signal::new("se3t_omega_d_1", "rad/s", G::AttitudeReference),
        |c| c.tel.omega_d.x,
    ),
    Probe::new(
        Signal::new("se3t_omega_d_2", "rad/s", G::AttitudeReference),
        |c| c.tel.omega_d.y,
    ),
    Probe::new(
        Signal::new("se3t_omega_d_3", "rad/s", G::AttitudeReference),
        |c| c.tel.omega_d.z,
    ),
    Probe::new(Signal::new("se3t_int_x", "N", G::IntegratorState), |c| {
        c.xi.x
    }),
    Probe::new(Signal::new("se3t_int_y", "N", G::IntegratorState), |c| {
        c.xi.y
    }),
    Probe::new(Signal::new("se3t_int_z", "N", G::IntegratorState), |c| {
        c.xi.z
    }),
    Probe::new(Signal::new("se3t_att_err", "rad", G::TrackingError), |c| {
        real::acos(c.tel.cos_err)
    }),
    Probe::new(Signal::new("se3t_pred_shift", "m", G::Other), |c| {
        c.tel.pred_shift
    }),
    Probe::new(Signal::new("se3t_force_cut", "1", G::LimitActive), |c| {
        c.tel.force_cut as u8 as Real
    }),
    Probe::new(Signal::new("se3t_int_hold", "1", G::LimitActive), |c| {
        (c.tel.int_hold > 0) as u8 as Real
    }),
    Probe::new(Signal::new("se3t_rate_limited", "1", G::LimitActive), |c| {
        c.tel.rate_limited as u8 as Real
    }),
];

/// The signals of [`Se3Tuned`], in the order of its telemetry.
pub const SIGNALS: [Signal; 13] = telemetry::signals(&TABLE);

/// Values kept for telemetry only. The angles are taken when the telemetry is read, not in the
/// step (a flight controller that does not log saves their `atan2`, `asin` and `acos`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
struct Tel {
    /// The third row of `Rd` (its roll and pitch).
    rd_row3: [Real; 3],
    omega_d: Vector3<Real>,
    /// The cosine of the angle between `R` and `Rd`, clamped into `[-1, 1]`.
    cos_err: Real,
    pred_shift: Real,
    force_cut: bool,
    rate_limited: bool,
    int_hold: u8,
}

/// The tuned SE(3) controller (name `se3-tuned`). See the module documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3Tuned {
    params: Params,
    design: Se3TunedDesign,
    gains: Se3Gains,
    /// `tan(gains.max_tilt)`, the tilt cone's slope (taken once: the cone cuts up to three
    /// forces a step).
    tan_max_tilt: Real,
    actuators: InFlight,
    /// The integrator `ki int(ex)`, N, inertial axes.
    xi: Vector3<Real>,
    tel: Tel,
    /// The lap learner (off unless `design.repeat` is set).
    repeat: Repetitive,
}

impl Se3Tuned {
    /// A controller for nominal parameters `params` (what it believes about the vehicle), with
    /// `design`, believing `belief` about its actuators.
    pub fn new(params: Params, design: Se3TunedDesign, belief: ActuatorBelief) -> Self {
        let mut gains = Se3Gains::from_design(&params, &design.poles);
        // Yaw has its own bandwidth: kS = 0.1 m makes a yaw moment cost ten times the thrust
        // difference of a roll moment, and at the roll/pitch bandwidth yaw saturates the rotors.
        let (yw, yz) = (design.yaw_wn, design.poles.att_zeta);
        if yw.is_finite() && yw > 0.0 {
            gains.kr[2] = params.inertia[2] * yw * yw;
            gains.komega[2] = 2.0 * yz * yw * params.inertia[2];
        }
        Se3Tuned {
            gains,
            tan_max_tilt: real::tan(gains.max_tilt),
            actuators: InFlight::new(belief, Thrusts::uniform(params.hover_thrust_per_rotor()))
                .with_period(params.ts),
            params,
            design,
            xi: Vector3::zeros(),
            tel: Tel::default(),
            repeat: Repetitive::new(design.repeat, params.ts),
        }
    }

    /// The default design, ideal actuators.
    pub fn from_params(params: Params) -> Self {
        Se3Tuned::new(params, Se3TunedDesign::DEFAULT, ActuatorBelief::IDEAL)
    }

    /// The design in use.
    pub fn design(&self) -> &Se3TunedDesign {
        &self.design
    }

    /// The gains derived from the design.
    pub fn gains(&self) -> &Se3Gains {
        &self.gains
    }

    /// The integrator state `xi = ki int(ex)`, N (inertial axes).
    pub fn integral(&self) -> Vector3<Real> {
        self.xi
    }

    /// The actuator model (commands in flight, delivered thrust).
    pub fn actuators(&self) -> &InFlight {
        &self.actuators
    }

    /// Forget the integrator, the commands in flight and the telemetry (for a new run).
    pub fn reset(&mut self) {
        *self = Se3Tuned::new(self.params, self.design, *self.actuators.belief());
    }

    /// Lift floor and tilt cone applied to a requested force (as `se3` does).
    fn cut(&self, f: Vector3<Real>) -> Vector3<Real> {
        let g = &self.gains;
        let mut f = f;
        if f.z < g.min_lift || f.z.is_nan() {
            f.z = g.min_lift;
        }
        let horizontal = real::hypot(f.x, f.y);
        let allowed = f.z * self.tan_max_tilt;
        if horizontal > allowed {
            let s = allowed / horizontal;
            f.x *= s;
            f.y *= s;
        }
        f
    }

    /// `Rd` for a (cut) force and a heading.
    fn rd_of(&self, f: Vector3<Real>, yaw: Real, body_b1: &Vector3<Real>) -> Matrix3<Real> {
        // Norms as `real::sqrt` of the squared norm (the same bits in f64): in the f32 build it is
        // the FPU's instruction, where nalgebra's `norm` calls libm's software square root.
        let n = real::sqrt(f.norm_squared());
        let b3d = if n.is_finite() && n > 1e-9 {
            f / n
        } else {
            Vector3::z()
        };
        desired_attitude(&b3d, yaw, body_b1)
    }

    /// Conditional integration, back-calculation and clamping (module documentation).
    fn integrate(&mut self, ex: &Vector3<Real>, cut: &Vector3<Real>) {
        let g = self.gains;
        let ts = self.params.ts;
        let tt = self.design.antiwindup_tracking_s;
        let mut held = 0u8;
        for i in 0..3 {
            if g.ki[i] <= 0.0 || g.ki[i].is_nan() || !ex[i].is_finite() || !cut[i].is_finite() {
                if g.ki[i] <= 0.0 || g.ki[i].is_nan() {
                    self.xi[i] = 0.0;
                }
                continue;
            }
            let e = sat(ex[i], g.integral_error_limit);
            // The request moves by -ki e Ts; the cut is `dF = delivered - requested`. Hold when
            // both point the same way past the limit (ex dF > 0 grows |requested - delivered|).
            let hold = cut[i] != 0.0 && e * cut[i] > 0.0;
            let mut next = self.xi[i];
            if hold {
                held += 1;
            } else {
                next += ts * g.ki[i] * e;
            }
            if tt > 0.0 && tt.is_finite() && next != 0.0 {
                // Back-calculation only unwinds: it bleeds the integrator toward zero, never
                // past it (a cut caused by the proportional term must not wind it the other
                // way, which made a 1.2 m setpoint step limit-cycle between the clamps).
                let bleed = -ts * cut[i] / tt;
                if bleed * next < 0.0 {
                    next = if bleed.abs() >= next.abs() {
                        0.0
                    } else {
                        next + bleed
                    };
                }
            }
            self.xi[i] = sat(next, g.integral_force_limit);
        }
        self.tel.int_hold = held;
    }
}

impl Controller for Se3Tuned {
    fn name(&self) -> &'static str {
        "se3-tuned"
    }

    fn step(
        &mut self,
        x: &State,
        reference: &RefWindow,
        _applied: &Thrusts,
    ) -> Result<Command, ControlError> {
        // `applied` is not used: on a vehicle the delivered thrust is not measured, so the
        // controller runs on its own actuator model (predictor.rs).
        check_inputs(x, reference)?;
        let p = self.params;
        let d = &self.design;
        let belief = *self.actuators.belief();
        let delay = if d.delay_predictor { belief.delay() } else { 0 };
        let (xe, delivered) = if delay > 0 {
            let force = if d.predictor_integral {
                self.xi
            } else {
                Vector3::zeros()
            };
            self.actuators.predict(&p, x, &force)
        } else {
            (*x, *self.actuators.delivered())
        };
        self.tel.pred_shift = real::sqrt((xe.position() - x.position()).norm_squared());
        // The lap learner (off: the window as given) moves the reference the law tracks; it
        // learns from the error on the reference as given.
        let mut window = *reference;
        self.repeat.shift(&mut window.points, 0);
        self.repeat.learn(&(x.position() - reference.now().pos));
        let r = reference_ahead(&window, delay, p.ts);
        let rot = rotation_body_to_inertial(xe.phi, xe.theta, xe.psi);
        let omega = xe.rates();
        let b1 = rot.column(0).into_owned();
        let b3 = rot.column(2).into_owned();
        let g = self.gains;
        let m = p.mass;

        let ex = xe.position() - r.pos;
        let ev = rot * xe.velocity_body() - r.vel;
        // The proportional term sees at most `position_error_limit` (direction kept): a far
        // target is approached at about `kx L / kv` instead of with a tilt the attitude loop
        // cannot reverse in time (a 1.2 m step limit-cycled at full tilt without it).
        let lim = d.position_error_limit;
        let n_ex = real::sqrt(ex.norm_squared());
        let ex_p = if n_ex > lim && n_ex.is_finite() {
            ex * (lim / n_ex)
        } else {
            ex
        };
        let mut requested_f = -ex_p.component_mul(&Vector3::from(g.kx))
            - ev.component_mul(&Vector3::from(g.kv))
            - self.xi
            + m * r.acc;
        requested_f.z += m * p.gravity;
        let f = self.cut(requested_f);
        let rd = self.rd_of(f, r.yaw, &b1);

        // Desired body rate and angular acceleration (module documentation, point 3).
        let (omega_d, omega_d_dot) = if d.jerk_feedforward || d.force_derivative_feedback {
            let mut f_dot = Vector3::zeros();
            if d.jerk_feedforward {
                f_dot += m * r.jerk;
            }
            if d.force_derivative_feedback {
                let acc = b3 * (mixer::mix(&p, &delivered).thrust / m)
                    - Vector3::new(0.0, 0.0, p.gravity);
                let ea = acc - r.acc;
                f_dot -=
                    ev.component_mul(&Vector3::from(g.kx)) + ea.component_mul(&Vector3::from(g.kv));
            }
            let f_ddot = if d.snap_feedforward && d.jerk_feedforward {
                m * r.snap
            } else {
                Vector3::zeros()
            };
            let h = p.ts;
            let curv = f_ddot * (h * h / 2.0);
            let rd_plus = self.rd_of(
                self.cut(requested_f + f_dot * h + curv),
                r.yaw + h * r.yaw_rate,
                &b1,
            );
            let rd_minus = self.rd_of(
                self.cut(requested_f - f_dot * h + curv),
                r.yaw - h * r.yaw_rate,
                &b1,
            );
            let rt = rd.transpose();
            let w = vee(&skew(&(rt * (rd_plus - rd_minus)))) / (2.0 * h);
            let w_dot = if d.snap_feedforward {
                vee(&skew(&(rt * (rd_plus - 2.0 * rd + rd_minus)))) / (h * h)
            } else {
                Vector3::zeros()
            };
            (w, w_dot)
        } else {
            (r.yaw_rate * rd.transpose() * Vector3::z(), Vector3::zeros())
        };

        let rt_rd = rot.transpose() * rd;
        let e_r = 0.5 * vee(&(rd.transpose() * rot - rot.transpose() * rd));
        let omega_d_body = rt_rd * omega_d;
        let e_omega = omega - omega_d_body;
        let j = Vector3::from(p.inertia);
        let gyro = omega.cross(&j.component_mul(&omega));
        // Lee's `Omega_d` terms, only when `Omega_d` follows the thrust direction (with the
        // options off the law is `se3`'s exactly, which drops them).
        let ff = if d.jerk_feedforward || d.force_derivative_feedback {
            j.component_mul(&(omega.cross(&omega_d_body) - rt_rd * omega_d_dot))
        } else {
            Vector3::zeros()
        };
        let (kr, kw) = (Vector3::from(g.kr), Vector3::from(g.komega));
        // Lee's `-kR eR - kOmega eOmega` is `-kOmega (eOmega + (kR/kOmega) eR)`: a rate loop
        // around an angle loop. Limiting the angle loop's rate request keeps the attitude loop
        // first order while the moment saturates (a 5 cm setpoint step at att_wn = 25 rad/s
        // otherwise asked 7 N m of a 1.4 N m budget and the vehicle limit-cycled at full tilt).
        let rate_lim = d.attitude_rate_limit;
        let rate_req = e_r.component_div(&kw).component_mul(&kr);
        let n_rate = real::sqrt(rate_req.norm_squared());
        let feedback = if n_rate > rate_lim && n_rate.is_finite() {
            -kw.component_mul(&(e_omega + rate_req * (rate_lim / n_rate)))
        } else {
            -e_r.component_mul(&kr) - e_omega.component_mul(&kw)
        };
        self.tel.rate_limited = n_rate > rate_lim;
        let moment = feedback + gyro - ff;
        let mut wanted = Wrench {
            roll: moment.x,
            pitch: moment.y,
            yaw: moment.z,
            thrust: f.dot(&b3),
        };
        let finite = wanted.is_finite();
        if !finite {
            // Only reachable when finite inputs overflow: a level hover request, flagged.
            wanted = Wrench {
                thrust: m * p.gravity,
                ..Wrench::default()
            };
        }

        // Lag inversion (point 5) around the wrench the actuator model delivers at t_{k+D}.
        let a = belief.decay(p.ts);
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
        self.actuators.push(&p, &alloc.thrusts);

        // What the cuts took off the force, in inertial axes: the tilt cone / lift floor, and
        // the collective the allocator could not give (expressed as a delivered-thrust change).
        let given = mixer::mix(&p, &alloc.thrusts).thrust;
        let collective_cut = if finite {
            (given - send.thrust) / gain
        } else {
            0.0
        };
        let cut = (f - requested_f) + b3 * collective_cut;
        self.tel.force_cut = real::sqrt(cut.norm_squared()) > 1e-9 || alloc.saturated;
        // The integrator runs on the measured error (the prediction is only for the law).
        let ex_meas = x.position() - reference.now().pos;
        self.integrate(&ex_meas, &cut);

        self.tel.rd_row3 = [rd[(2, 0)], rd[(2, 1)], rd[(2, 2)]];
        self.tel.omega_d = omega_d_body;
        self.tel.cos_err = clamp(0.5 * ((rd.transpose() * rot).trace() - 1.0), -1.0, 1.0);

        Ok(Command {
            thrusts: alloc.thrusts,
            requested: wanted,
            saturated: alloc.saturated || !finite,
        })
    }

    fn signals(&self) -> &'static [Signal] {
        &SIGNALS
    }

    fn telemetry(&self, out: &mut [Real]) {
        telemetry::read(self, &TABLE, out)
    }

    fn visit_params(&self, visit: &mut dyn FnMut(&str, Real)) {
        // The design's rows report the integrator's input limit under the same name.
        self.gains.visit(&mut |name, v| {
            if name != "integral_error_limit_m" {
                visit(name, v)
            }
        });
        crate::options::visit_values(&OPTIONS, &self.design, visit);
        let b = self.actuators.belief();
        visit("model_time_constant_s", b.time_constant_s);
        visit("model_delay_steps", b.delay_steps as Real);
    }
}

#[cfg(test)]
mod tests;
