//! The baseline: a geometric tracking controller on SE(3) in the style of T. Lee, M. Leok and
//! N. H. McClamroch, "Geometric tracking control of a quadrotor UAV on SE(3)", IEEE CDC 2010.
//!
//! Every other controller in neuroquad is measured against this one, on the same plant. It uses
//! the paper's nominal model only through its parameters (mass, inertia, gravity, `Ts`) and
//! the mixer of eq. (5); it has no identifier.
//!
//! # How Lee's law maps onto this state
//!
//! Lee et al. use `z` down and thrust along `-b3`; here `z` is up (eq. 4) and thrust acts along
//! `+b3`, so the gravity term changes sign and the force is `+F`:
//!
//! * attitude `R = rotation_body_to_inertial(phi, theta, psi)` (the 3-2-1 matrix of the paper),
//!   body rates `Omega = [p, q, r]` (`x4..x6`), position `[x, y, z]` (`x7..x9`), and inertial
//!   velocity `R [u, v, w]` (`x10..x12` are body-frame velocities);
//! * position loop, inertial frame, with an integrator (Lee's law has none; PX4's cascade does):
//!   `F = -kx ex - kv ev - ki int(ex) + m (g e3 + a_ref)`, then the tilt of `F` is limited
//!   (vertical component kept, horizontal shrunk) and its vertical component kept positive;
//! * desired attitude `Rd = [b2d x b3d, b2d, b3d]` with `b3d = F / |F|`,
//!   `b2d = b3d x b1c / |b3d x b1c|` and `b1c = [cos psi_ref, sin psi_ref, 0]`;
//! * attitude loop on SO(3): `eR = 1/2 vee(Rd' R - R' Rd)`, `eOmega = Omega - R' Rd Omega_d`,
//!   `M = -kR eR - kOmega eOmega + Omega x J Omega`;
//! * collective thrust `u4 = F . (R e3)`; `[M, u4] = [u1, u2, u3, u4]` of eq. (5) goes to
//!   [`mixer::allocate`], which keeps thrust, then roll/pitch, and gives up yaw first.
//!
//! The rigid-body model the law is designed for is rows 4-6 of eq. (4) (Euler's equations with
//! `J = diag(I1, I2, I3)`) and rows 7-12 (Newton's law with thrust `u4` along `b3`); the moments
//! and thrust are the input vector `u` of eq. (5).
//!
//! # Feed-forward kept, and what is dropped
//!
//! The reference acceleration enters `F` (so a circle is flown without a lag-induced radius
//! error). `Omega_d = psi_ref_dot Rd' e3` is the rotation rate of `Rd` when only the heading turns;
//! the part of `Omega_d` that comes from a turning `b3d` (it needs the reference jerk) and Lee's
//! `Omega_d`-derivative terms `-J (Omega^ R' Rd Omega_d - R' Rd Omega_d_dot)` are dropped: for the
//! paper's references (under 1 m/s^2, 5 deg/s of yaw) they are below the loop's noise floor,
//! and they would need the look-ahead window to be differentiated twice.
//!
//! # Yaw
//!
//! The reference yaw is used unwrapped (as the reference carries it) only through
//! `cos`/`sin` in `b1c`, and the error is measured on SO(3), so it is naturally wrap-free: a
//! reference that has wound past 360 deg is the same heading as one that has not, and the
//! vehicle never spins back (`docs/src/design/paper.md`, "The control step").
//!
//! # Discrete time
//!
//! The law is evaluated once per `Ts` on the sampled state and its thrusts are held (zero-order
//! hold) over the period. The attitude gains are checked against that hold:
//! [`Se3Gains::attitude_zoh_pole_radius`] gives the exact discrete-time poles of one linearised
//! attitude axis under ZOH.

use crate::real::{self, Real};

use crate::controller::{check_inputs, Command, ControlError, Controller};
use crate::math::{clamp, sat, sin_cos};
use crate::mixer;
use crate::model::rotation_body_to_inertial;
use crate::options::OptionDef;
use crate::params::Params;
use crate::reference::RefWindow;
use crate::state::{State, Thrusts, Wrench};
use crate::telemetry::{self, Probe, Signal, SignalGroup as G};
use nalgebra::{Matrix3, Vector3};

/// The design targets the gains are derived from: natural frequencies, damping ratios and
/// limits. Use [`Se3Design::DEFAULT`] unless you are studying the baseline itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3Design {
    /// Natural frequency of the position loop's oscillatory pole pair, rad/s.
    pub pos_wn: Real,
    /// Damping ratio of the position loop's pole pair (dimensionless).
    pub pos_zeta: Real,
    /// Real pole added by the integrator, rad/s. Kept about four times slower than `pos_wn` so
    /// the integrator trims biases without dominating the transient.
    pub pos_wi: Real,
    /// Natural frequency of the attitude loop (each axis), rad/s.
    pub att_wn: Real,
    /// Damping ratio of the attitude loop (dimensionless).
    pub att_zeta: Real,
    /// Largest commanded tilt of the thrust vector from vertical, rad.
    pub max_tilt: Real,
    /// Integrator input limit as a distance, m: a large transient error (a setpoint step) feeds the
    /// integrator at most this much, which limits windup and so the step overshoot.
    pub integral_error_limit: Real,
    /// Integrator output limit as a fraction of the nominal weight `m g` per axis. The default
    /// 0.5 covers a 25 % payload (0.25) with margin.
    pub integral_force_fraction: Real,
    /// Smallest vertical component of the desired force as a fraction of `m g`: keeps `b3d`
    /// pointing up and `|F|` away from zero when the law asks to fall faster than gravity.
    pub min_lift_fraction: Real,
}

impl Se3Design {
    /// Position `wn = 2 rad/s`, `zeta = 1`, integrator pole at 0.5 rad/s; attitude `wn = 15 rad/s`,
    /// `zeta = 0.9` (7.5 times faster than position); tilt limited to 45 deg.
    ///
    /// At `Ts = 0.02 s`, `wn Ts = 0.3`: the ZOH costs about `wc Ts / 2 = 16 deg` of the PD loop's
    /// 73 deg phase margin at its 28 rad/s crossover, and the exact discrete poles have radius
    /// 0.71 (continuous equivalent `exp(-zeta wn Ts) = 0.76`).
    pub const DEFAULT: Se3Design = Se3Design {
        pos_wn: 2.0,
        pos_zeta: 1.0,
        pos_wi: 0.5,
        att_wn: 15.0,
        att_zeta: 0.9,
        max_tilt: real::consts::FRAC_PI_4,
        integral_error_limit: 0.2,
        integral_force_fraction: 0.5,
        min_lift_fraction: 0.05,
    };
}

impl Default for Se3Design {
    fn default() -> Self {
        Se3Design::DEFAULT
    }
}

/// The gains of the SE(3) law, in SI units. Per-axis arrays are `[x, y, z]` (inertial) for the
/// position loop and `[b1, b2, b3]` (body) for the attitude loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3Gains {
    /// Position gain `kx`, N/m.
    pub kx: [Real; 3],
    /// Velocity gain `kv`, N s/m.
    pub kv: [Real; 3],
    /// Integral gain `ki` on `int(ex) dt`, N/(m s).
    pub ki: [Real; 3],
    /// Attitude gain `kR` on `eR`, N m (per unit of `eR`, which is `sin` of the error angle).
    pub kr: [Real; 3],
    /// Rate gain `kOmega`, N m s/rad.
    pub komega: [Real; 3],
    /// Largest commanded tilt of `F` from vertical, rad.
    pub max_tilt: Real,
    /// Integrator input limit per axis, m.
    pub integral_error_limit: Real,
    /// Integrator output limit per axis, `|ki int(ex)|`, N.
    pub integral_force_limit: Real,
    /// Smallest vertical component of `F`, N.
    pub min_lift: Real,
}

impl Se3Gains {
    /// Report every gain by its `summary.json` name (`kx_x`, ..., `min_lift_n`): the one list
    /// both SE(3) controllers' `visit_params` use.
    pub fn visit(&self, visit: &mut dyn FnMut(&str, Real)) {
        const KX: [&str; 3] = ["kx_x", "kx_y", "kx_z"];
        const KV: [&str; 3] = ["kv_x", "kv_y", "kv_z"];
        const KI: [&str; 3] = ["ki_x", "ki_y", "ki_z"];
        const KR: [&str; 3] = ["kr_1", "kr_2", "kr_3"];
        const KW: [&str; 3] = ["komega_1", "komega_2", "komega_3"];
        for i in 0..3 {
            visit(KX[i], self.kx[i]);
            visit(KV[i], self.kv[i]);
            visit(KI[i], self.ki[i]);
            visit(KR[i], self.kr[i]);
            visit(KW[i], self.komega[i]);
        }
        visit("max_tilt_rad", self.max_tilt);
        visit("integral_error_limit_m", self.integral_error_limit);
        visit("integral_force_limit_n", self.integral_force_limit);
        visit("min_lift_n", self.min_lift);
    }

    /// The gains derived from the vehicle parameters with [`Se3Design::DEFAULT`].
    ///
    /// For Table II (m = 1.4 kg, J = diag(0.03, 0.03, 0.04)): kx = 8.4 N/m, kv = 6.3 N s/m,
    /// ki = 2.8 N/(m s); kR = (6.75, 6.75, 9.0) N m, kOmega = (0.81, 0.81, 1.08) N m s/rad.
    pub fn from_params(params: &Params) -> Self {
        Se3Gains::from_design(params, &Se3Design::DEFAULT)
    }

    /// Derive the gains from a design by pole placement on the linearised loops.
    ///
    /// Position, each axis, `m e'' = -kx e - kv e' - ki int(e)`: the characteristic polynomial is
    /// placed at `(s^2 + 2 zeta wn s + wn^2)(s + wi)`, so `kv = m (2 zeta wn + wi)`,
    /// `kx = m (wn^2 + 2 zeta wn wi)`, `ki = m wn^2 wi` (with `wi = 0` this is the plain PD
    /// `kx = m wn^2`, `kv = 2 zeta wn m`). Attitude, each axis, `J e'' = -kR e - kOmega e'`:
    /// `kR = J wn^2`, `kOmega = 2 zeta wn J`.
    pub fn from_design(params: &Params, d: &Se3Design) -> Self {
        let m = params.mass;
        let (wn, z, wi) = (d.pos_wn, d.pos_zeta, d.pos_wi);
        let kx = m * (wn * wn + 2.0 * z * wn * wi);
        let kv = m * (2.0 * z * wn + wi);
        let ki = m * wn * wn * wi;
        let j = params.inertia;
        let (aw, az) = (d.att_wn, d.att_zeta);
        let weight = m * params.gravity;
        Se3Gains {
            kx: [kx; 3],
            kv: [kv; 3],
            ki: [ki; 3],
            kr: j.map(|ji| ji * aw * aw),
            komega: j.map(|ji| 2.0 * az * aw * ji),
            max_tilt: d.max_tilt,
            integral_error_limit: d.integral_error_limit,
            integral_force_limit: d.integral_force_fraction * weight,
            min_lift: d.min_lift_fraction * weight,
        }
    }

    /// Largest pole radius of the linearised attitude loop, over the three axes, when the
    /// moment is computed from the sampled state and held for `Ts` (exact ZOH discretisation
    /// of `J e'' = M`). Below 1 the sampled loop is stable; the default gives about 0.71.
    pub fn attitude_zoh_pole_radius(&self, params: &Params) -> Real {
        let ts = params.ts;
        let mut worst = 0.0 as Real;
        for i in 0..3 {
            let j = params.inertia[i];
            // x_{k+1} = (A - B K) x_k with A = [1 Ts; 0 1], B = [Ts^2 / 2J; Ts / J].
            let a11 = 1.0 - self.kr[i] * ts * ts / (2.0 * j);
            let a12 = ts - self.komega[i] * ts * ts / (2.0 * j);
            let a21 = -self.kr[i] * ts / j;
            let a22 = 1.0 - self.komega[i] * ts / j;
            let tr = a11 + a22;
            let det = a11 * a22 - a12 * a21;
            let disc = tr * tr - 4.0 * det;
            let radius = if disc < 0.0 {
                real::sqrt(det.max(0.0))
            } else {
                let s = real::sqrt(disc);
                real::fabs(0.5 * (tr + s)).max(real::fabs(0.5 * (tr - s)))
            };
            worst = worst.max(radius);
        }
        worst
    }
}

/// The telemetry of [`Se3Controller`], one row per signal (see [`crate::telemetry`]).
///
/// `se3_phi_d`, `se3_theta_d`: roll and pitch of `Rd` (3-2-1); `se3_int_x/y/z`: the integrator
/// state `int(ex) dt`; `se3_att_err`: angle between `R` and `Rd`; `se3_tilt_limited`: 1 when the
/// 45 deg tilt limit (or the lift floor) cut `F`, else 0.
const TABLE: [Probe<Se3Controller>; 7] = [
    Probe::new(Signal::new("se3_phi_d", "rad", G::AttitudeReference), |c| {
        c.phi_d
    }),
    Probe::new(
        Signal::new("se3_theta_d", "rad", G::AttitudeReference),
        |c| c.theta_d,
    ),
    Probe::new(Signal::new("se3_int_x", "m s", G::IntegratorState), |c| {
        c.integral.x
    }),
    Probe::new(Signal::new("se3_int_y", "m s", G::IntegratorState), |c| {
        c.integral.y
    }),
    Probe::new(Signal::new("se3_int_z", "m s", G::IntegratorState), |c| {
        c.integral.z
    }),
    Probe::new(Signal::new("se3_att_err", "rad", G::TrackingError), |c| {
        c.att_err
    }),
    Probe::new(Signal::new("se3_tilt_limited", "1", G::LimitActive), |c| {
        c.tilt_limited as u8 as Real
    }),
];

/// The signals of [`Se3Controller`], in the order of its telemetry.
pub const SIGNALS: [Signal; 7] = telemetry::signals(&TABLE);

/// The geometric SE(3) tracking controller (name `se3`). See the module documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3Controller {
    params: Params,
    gains: Se3Gains,
    /// The design the gains were derived from, when they were (reported with the gains).
    design: Option<Se3Design>,
    /// `int(ex) dt` per inertial axis, m s.
    integral: Vector3<Real>,
    /// The rounding error of `integral`'s running sum, carried into the next addition
    /// ([`accumulate`]): zero in the `f64` build.
    integral_lo: Vector3<Real>,
    phi_d: Real,
    theta_d: Real,
    att_err: Real,
    tilt_limited: bool,
}

impl Se3Controller {
    /// A controller with explicit gains, designed for the (nominal) parameters `params`.
    pub fn new(params: Params, gains: Se3Gains) -> Self {
        Se3Controller {
            params,
            gains,
            design: None,
            integral: Vector3::zeros(),
            integral_lo: Vector3::zeros(),
            phi_d: 0.0,
            theta_d: 0.0,
            att_err: 0.0,
            tilt_limited: false,
        }
    }

    /// A controller with the gains derived from `params` by [`Se3Gains::from_params`].
    pub fn from_params(params: Params) -> Self {
        Se3Controller::from_design(params, &Se3Design::DEFAULT)
    }

    /// A controller with the gains derived from `design` by [`Se3Gains::from_design`].
    pub fn from_design(params: Params, design: &Se3Design) -> Self {
        Se3Controller {
            design: Some(*design),
            ..Se3Controller::new(params, Se3Gains::from_design(&params, design))
        }
    }

    /// The design targets the gains were derived from (`None` for explicit gains).
    pub fn design(&self) -> Option<&Se3Design> {
        self.design.as_ref()
    }

    /// The gains in use.
    pub fn gains(&self) -> &Se3Gains {
        &self.gains
    }

    /// The nominal parameters the controller designs with.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The integrator state `int(ex) dt`, m s (inertial axes).
    pub fn integral(&self) -> Vector3<Real> {
        self.integral
    }

    /// Forget the integrator and telemetry (for a new run).
    pub fn reset(&mut self) {
        *self = Se3Controller {
            design: self.design,
            ..Se3Controller::new(self.params, self.gains)
        };
    }

    /// Desired force with the lift floor and tilt limit applied, and which of them cut it.
    fn desired_force(
        &self,
        ex: &Vector3<Real>,
        ev: &Vector3<Real>,
        acc: &Vector3<Real>,
    ) -> (Vector3<Real>, Cuts) {
        let g = &self.gains;
        let m = self.params.mass;
        let mut f = Vector3::zeros();
        for i in 0..3 {
            f[i] = -g.kx[i] * ex[i] - g.kv[i] * ev[i] - g.ki[i] * self.integral[i] + m * acc[i];
        }
        f.z += m * self.params.gravity;
        let mut cuts = Cuts::default();
        if f.z < g.min_lift || f.z.is_nan() {
            // Rotors cannot pull down: never let b3d point below the horizon (or be undefined).
            f.z = g.min_lift;
            cuts.lift = true;
        }
        let horizontal = real::hypot(f.x, f.y);
        let allowed = f.z * real::tan(g.max_tilt);
        if horizontal > allowed {
            let s = allowed / horizontal;
            f.x *= s;
            f.y *= s;
            cuts.tilt = true;
        }
        (f, cuts)
    }

    /// Integrate the position error, with three anti-windup measures: the input is limited,
    /// the output is clamped, and an axis whose force is being cut (tilt limit for x/y, lift
    /// floor for z) holds its integrator, since more integral could not act anyway and would
    /// only come out later as overshoot (on a 14 m diagonal step the hold takes the overshoot
    /// from 0.66 m to 0.51 m; the rest belongs to the tilt-limited PD itself).
    fn integrate(&mut self, ex: &Vector3<Real>, cuts: Cuts) {
        let g = &self.gains;
        for i in 0..3 {
            if g.ki[i] <= 0.0 || g.ki[i].is_nan() {
                self.integral[i] = 0.0;
                self.integral_lo[i] = 0.0;
                continue;
            }
            let frozen = if i < 2 { cuts.tilt } else { cuts.lift };
            if frozen {
                continue;
            }
            let lim = g.integral_force_limit / g.ki[i];
            let (next, lo) = accumulate(
                self.integral[i],
                self.integral_lo[i],
                self.params.ts * sat(ex[i], g.integral_error_limit),
            );
            // `sat` maps NaN to a bound; a non-finite error must not move the integrator at all.
            if ex[i].is_finite() {
                self.integral[i] = sat(next, lim);
                // A clamped sum is the bound itself: nothing of it is left to carry.
                self.integral_lo[i] = if self.integral[i] == next { lo } else { 0.0 };
            }
        }
    }
}

/// The running sum `hi + lo` plus `inc`, as the new `(hi, lo)`: `hi` the sum rounded, `lo` what
/// the rounding lost, carried into the next addition.
///
/// The integrator adds a small increment (`Ts` times an error of at most
/// `integral_error_limit`: millimetres) to a sum that grows to metres (up to its clamp), every
/// step: in single precision each addition rounds at the sum's spacing (1.2e-7 at 1 m s), many
/// times the increment's own rounding, and over a flight of thousands of steps the rounding
/// errors add up to a thrust difference several times what rounding the controller's input to
/// `f32` makes (`neuroquad-core-f32`'s integrator test). The `f32` build therefore keeps the exact error of each
/// addition (Knuth's two-sum, four more additions) and folds it into the next, so its sum is as
/// exact as the increments; the `f64` build adds plainly, the one addition it always made.
#[inline]
fn accumulate(hi: Real, lo: Real, inc: Real) -> (Real, Real) {
    if cfg!(feature = "f32") {
        let y = inc + lo;
        let s = hi + y;
        let b = s - hi;
        (s, (hi - (s - b)) + (y - b))
    } else {
        (hi + inc, lo)
    }
}

/// Which limits cut the desired force this step.
#[derive(Clone, Copy, Debug, Default)]
struct Cuts {
    /// The horizontal part was shrunk to respect the tilt limit.
    tilt: bool,
    /// The vertical part was raised to the lift floor.
    lift: bool,
}

/// `vee` of a skew-symmetric matrix: the vector `a` with `hat(a) = S`.
pub(crate) fn vee(s: &Matrix3<Real>) -> Vector3<Real> {
    Vector3::new(s[(2, 1)], s[(0, 2)], s[(1, 0)])
}

/// Desired attitude from the thrust direction and the reference heading.
///
/// `b3d` must be a unit vector. Lee's construction `b2d = b3d x b1c` is degenerate when `b3d`
/// is parallel to `b1c`; with the tilt limit below 90 deg that cannot happen, but the fallbacks
/// (the current body `b1`, then `e1`, then `e2`) keep `Rd` orthonormal whatever `b3d` is.
pub(crate) fn desired_attitude(
    b3d: &Vector3<Real>,
    yaw: Real,
    body_b1: &Vector3<Real>,
) -> Matrix3<Real> {
    let (s, c) = sin_cos(yaw);
    let candidates = [
        Vector3::new(c, s, 0.0),
        *body_b1,
        Vector3::x(),
        Vector3::y(),
    ];
    let mut b2d = Vector3::y();
    for b1c in candidates {
        let v = b3d.cross(&b1c);
        let n = v.norm();
        if n > 1e-6 {
            b2d = v / n;
            break;
        }
    }
    let b1d = b2d.cross(b3d);
    Matrix3::from_columns(&[b1d, b2d, *b3d])
}

impl Controller for Se3Controller {
    fn name(&self) -> &'static str {
        "se3"
    }

    fn step(
        &mut self,
        x: &State,
        reference: &RefWindow,
        _applied: &Thrusts,
    ) -> Result<Command, ControlError> {
        // `applied` is not needed: nothing here learns from the input, and the integrator's
        // anti-windup keys on the force limits computed below.
        check_inputs(x, reference)?;
        let p = self.params;
        let r = reference.now();
        let rot = rotation_body_to_inertial(x.phi, x.theta, x.psi);
        let omega = x.rates();

        let ex = x.position() - r.pos;
        let ev = rot * x.velocity_body() - r.vel;
        let (f, cuts) = self.desired_force(&ex, &ev, &r.acc);
        self.tilt_limited = cuts.tilt || cuts.lift;

        let n = f.norm();
        // |F| >= min_lift > 0 by construction; the guard is for overflowed (infinite) inputs.
        let b3d = if n.is_finite() && n > 1e-9 {
            f / n
        } else {
            Vector3::z()
        };
        let rd = desired_attitude(&b3d, r.yaw, &rot.column(0).into_owned());

        let e_r = 0.5 * vee(&(rd.transpose() * rot - rot.transpose() * rd));
        let omega_d = r.yaw_rate * rd.transpose() * Vector3::z();
        let e_omega = omega - rot.transpose() * rd * omega_d;
        let j = Vector3::from(p.inertia);
        let j_omega = j.component_mul(&omega);
        let gyro = omega.cross(&j_omega);
        let g = &self.gains;
        let moment = Vector3::new(
            -g.kr[0] * e_r.x - g.komega[0] * e_omega.x + gyro.x,
            -g.kr[1] * e_r.y - g.komega[1] * e_omega.y + gyro.y,
            -g.kr[2] * e_r.z - g.komega[2] * e_omega.z + gyro.z,
        );
        let thrust = f.dot(&rot.column(2));

        let mut requested = Wrench {
            roll: moment.x,
            pitch: moment.y,
            yaw: moment.z,
            thrust,
        };
        let finite = requested.is_finite();
        if !finite {
            // Only reachable when finite inputs overflow (errors near f64::MAX): report a level
            // hover request rather than NaN, and let the allocator flag it.
            requested = Wrench {
                thrust: p.mass * p.gravity,
                ..Wrench::default()
            };
        }
        let alloc = mixer::allocate(&p, &requested);

        self.phi_d = real::atan2(rd[(2, 1)], rd[(2, 2)]);
        self.theta_d = real::asin(clamp(-rd[(2, 0)], -1.0, 1.0));
        let cos_err = clamp(0.5 * ((rd.transpose() * rot).trace() - 1.0), -1.0, 1.0);
        self.att_err = real::acos(cos_err);
        self.integrate(&ex, cuts);

        Ok(Command {
            thrusts: alloc.thrusts,
            requested,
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
        match &self.design {
            // The design's rows report the integrator's input limit under the same name.
            Some(d) => {
                self.gains.visit(&mut |name, v| {
                    if name != "integral_error_limit_m" {
                        visit(name, v)
                    }
                });
                crate::options::visit_values(&OPTIONS, d, visit);
            }
            None => self.gains.visit(visit),
        }
    }
}

/// The pole-target rows of an [`Se3Design`] reached by `|c| path` (`c` for `se3`, `c.poles`
/// for `se3-tuned`): the keys `pos_wn_rad_s` ... `min_lift_fraction`.
#[macro_export]
macro_rules! se3_pole_options {
    (|$c:ident| $($f:tt)+) => {
        [
            $crate::opt!("pos_wn_rad_s", "rad/s", Real, $crate::options::Bounds::above(0.0, 100.0),
                "Natural frequency of the position loop.", |$c| $($f)+.pos_wn),
            $crate::opt!("pos_zeta", "", Real, $crate::options::Bounds::above(0.0, 10.0),
                "Damping ratio of the position loop.", |$c| $($f)+.pos_zeta),
            $crate::opt!("pos_wi_rad_s", "rad/s", Real, $crate::options::Bounds::closed(0.0, 100.0),
                "Real pole of the position integrator (0: no integrator).", |$c| $($f)+.pos_wi),
            $crate::opt!("att_wn_rad_s", "rad/s", Real, $crate::options::Bounds::above(0.0, 1000.0),
                "Natural frequency of the attitude loop (the loop sampled at Ts must stay stable).", |$c| $($f)+.att_wn),
            $crate::opt!("att_zeta", "", Real, $crate::options::Bounds::above(0.0, 10.0),
                "Damping ratio of the attitude loop.", |$c| $($f)+.att_zeta),
            $crate::options::OptionDef {
                key: "max_tilt_deg", unit: "deg", kind: $crate::options::Kind::Real, len: 1,
                axes: ["", "", ""], range: $crate::options::Bounds::open(0.0, 90.0),
                doc: "Largest commanded tilt of the thrust vector.", needs: &[],
                get: |$c, _| $($f)+.max_tilt.to_degrees(),
                set: |$c, _, v| $($f)+.max_tilt = v.to_radians(),
            },
            $crate::opt!("integral_error_limit_m", "m", Real, $crate::options::Bounds::closed(0.0, 100.0),
                "Integrator input limit.", |$c| $($f)+.integral_error_limit),
            $crate::opt!("integral_force_fraction", "", Real, $crate::options::Bounds::closed(0.0, 10.0),
                "Integrator output limit as a fraction of `m g`.", |$c| $($f)+.integral_force_fraction),
            $crate::opt!("min_lift_fraction", "", Real, $crate::options::Bounds::open(0.0, 1.0),
                "Lift floor as a fraction of `m g`.", |$c| $($f)+.min_lift_fraction),
        ]
    };
}

/// The options of `se3` (`[controller.se3]`): its design targets, declared once.
pub const OPTIONS: [OptionDef<Se3Design>; 9] = se3_pole_options!(|c| c);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::QBALL_X4;
    use crate::real::consts::PI;
    use crate::reference::RefPoint;

    fn hover_ref(yaw: Real) -> RefWindow {
        RefWindow::constant(RefPoint::hold(Vector3::new(0.0, 0.0, 1.0), yaw))
    }

    #[test]
    fn gains_follow_from_table_ii() {
        let g = Se3Gains::from_params(&QBALL_X4);
        let close = |a: Real, b: Real| (a - b).abs() < crate::real::tol(1e-12);
        assert!(close(g.kx[0], 8.4) && close(g.kv[1], 6.3) && close(g.ki[2], 2.8));
        assert!(close(g.kr[0], 6.75) && close(g.kr[2], 9.0));
        assert!(close(g.komega[1], 0.81) && close(g.komega[2], 1.08));
        assert!(close(g.integral_force_limit, 7.0) && close(g.min_lift, 0.7));
    }

    #[test]
    fn attitude_bandwidth_is_safe_under_zoh() {
        let g = Se3Gains::from_params(&QBALL_X4);
        let rho = g.attitude_zoh_pole_radius(&QBALL_X4);
        // Well inside the unit circle and close to the continuous design's exp(-zeta wn Ts).
        assert!(rho < 0.75, "rho = {rho}");
        assert!((rho - real::exp(-0.9 * 15.0 * 0.02)).abs() < 0.08);
        // A far too aggressive design is flagged by the same number.
        let hot = Se3Design {
            att_wn: 80.0,
            ..Se3Design::DEFAULT
        };
        assert!(Se3Gains::from_design(&QBALL_X4, &hot).attitude_zoh_pole_radius(&QBALL_X4) > 1.0);
    }

    #[test]
    fn hover_is_exact_and_quiet() {
        let mut c = Se3Controller::from_params(QBALL_X4);
        let x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.4);
        let cmd = c.step(&x, &hover_ref(0.4), &Thrusts::default()).unwrap();
        for t in cmd.thrusts.0 {
            assert!((t - 3.5).abs() < crate::real::tol(1e-12));
        }
        assert!(!cmd.saturated);
        let mut tel = [Real::NAN; 7];
        c.telemetry(&mut tel);
        assert!(tel.iter().all(|v| v.abs() < crate::real::tol(1e-12)));
        assert_eq!(c.signals().len(), tel.len());
        assert_eq!(c.name(), "se3");
    }

    #[test]
    fn yaw_error_is_wrap_free() {
        // The same heading, written with extra turns, asks for no yaw moment at all.
        for k in [-3.0, -1.0, 1.0, 5.0] {
            let mut c = Se3Controller::from_params(QBALL_X4);
            let x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.3);
            let cmd = c
                .step(&x, &hover_ref(0.3 + 2.0 * PI * k), &Thrusts::default())
                .unwrap();
            assert!(cmd.requested.yaw.abs() < crate::real::tol(1e-9), "k = {k}");
        }
        // A reference just past +pi from a vehicle just below it is a small positive turn.
        let mut c = Se3Controller::from_params(QBALL_X4);
        let x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), PI - 0.05);
        let cmd = c
            .step(&x, &hover_ref(-PI + 0.05), &Thrusts::default())
            .unwrap();
        assert!(cmd.requested.yaw > 0.0);
    }

    #[test]
    fn positive_x_error_pitches_forward_and_is_tilt_limited() {
        let mut c = Se3Controller::from_params(QBALL_X4);
        let x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0);
        let far = RefWindow::constant(RefPoint::hold(Vector3::new(100.0, 0.0, 1.0), 0.0));
        let cmd = c.step(&x, &far, &Thrusts::default()).unwrap();
        let mut tel = [0.0; 7];
        c.telemetry(&mut tel);
        assert!(
            (tel[1] - PI / 4.0).abs() < crate::real::tol(1e-9),
            "theta_d = {}",
            tel[1]
        );
        assert_eq!(tel[6], 1.0);
        // Positive pitch moment: T2 > T1 (eq. 5).
        assert!(cmd.requested.pitch > 0.0 && cmd.thrusts.0[1] > cmd.thrusts.0[0]);
    }

    #[test]
    fn free_fall_request_keeps_a_lift_floor() {
        // Reference acceleration -g e3 makes F = 0 exactly: b3d must still be defined.
        let mut c = Se3Controller::from_params(QBALL_X4);
        let x = State::at_rest(Vector3::new(0.0, 0.0, 1.0), 0.0);
        let mut p = RefPoint::hold(Vector3::new(0.0, 0.0, 1.0), 0.0);
        p.acc = Vector3::new(0.0, 0.0, -10.0);
        let cmd = c
            .step(&x, &RefWindow::constant(p), &Thrusts::default())
            .unwrap();
        assert!((cmd.requested.thrust - 0.7).abs() < crate::real::tol(1e-9));
        assert!(cmd.thrusts.0.iter().all(|t| t.is_finite() && *t >= 0.0));
    }

    #[test]
    fn overflowing_inputs_give_a_finite_command() {
        let mut c = Se3Controller::from_params(QBALL_X4);
        let x = State {
            x: Real::MAX * 0.95,
            u: Real::MAX * 0.95,
            p: real::sqrt(Real::MAX) * 0.75,
            ..State::default()
        };
        let far = RefWindow::constant(RefPoint::hold(
            Vector3::new(-Real::MAX * 0.95, 0.0, 0.0),
            Real::MAX * 1e-8,
        ));
        let cmd = c.step(&x, &far, &Thrusts::default()).unwrap();
        assert!(cmd.thrusts.0.iter().all(|t| t.is_finite()));
        assert!(cmd.requested.thrust.is_finite() && cmd.requested.roll.is_finite());
        assert!(c.integral().iter().all(|v| v.is_finite()));
    }

    #[test]
    fn integrator_is_clamped() {
        let mut c = Se3Controller::from_params(QBALL_X4);
        let x = State::at_rest(Vector3::new(0.0, 0.0, -50.0), 0.0);
        for _ in 0..100_000 {
            c.step(&x, &hover_ref(0.0), &Thrusts::default()).unwrap();
        }
        let g = *c.gains();
        let force = g.ki[2] * c.integral().z;
        assert!(
            (force + g.integral_force_limit).abs() < crate::real::tol(1e-9),
            "force = {force}"
        );
    }
}
