//! What the agent sees: the body observation (scaled, bounded, relative to the reference) or
//! the raw one (the paper's units), both of what the vehicle measures (the module
//! documentation of [`super`] lists every entry).

use super::{Task, TaskConfig, ACTION_SIZE};
use crate::error::ConfigError;
use crate::runner::Observation;
use nalgebra::Matrix3;
use neuroquad_core::math::{clamp, wrap_pi};
use neuroquad_core::model::rotation_body_to_inertial;
use neuroquad_core::reference::RefPoint;
use neuroquad_core::state::{State, STATE_NAMES};

/// Names of the tracking-error block of the observation.
pub const ERROR_NAMES: [&str; 7] = [
    "err_x", "err_y", "err_z", "err_vx", "err_vy", "err_vz", "err_psi",
];

/// The scale of the body observation's position error, m (the `learn` preset's position limit).
pub const POSITION_SCALE_M: f64 = 1.0;
/// The scale of the body observation's velocity error, m/s.
pub const VELOCITY_SCALE_M_S: f64 = 2.0;
/// The scale of the body observation's body rates, rad/s.
pub const RATE_SCALE_RAD_S: f64 = 5.0;
/// The scale of the body observation's reference points ahead, m.
pub const AHEAD_SCALE_M: f64 = 2.0;

/// Names of the body observation's entries before the points ahead.
pub const BODY_NAMES: [&str; 23] = [
    "ex_b", "ey_b", "ez_b", "evx_b", "evy_b", "evz_b", "r11", "r12", "r13", "r21", "r22", "r23",
    "r31", "r32", "r33", "p_s", "q_s", "r_s", "epsi", "a_prev0", "a_prev1", "a_prev2", "a_prev3",
];

/// What the observation holds (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObservationMode {
    /// Scaled, bounded, in the body frame relative to the reference (`"body"`).
    Body,
    /// The state and errors in the paper's units (`"raw"`).
    Raw,
}

impl ObservationMode {
    /// The names [`ObservationMode::named`] accepts.
    pub const NAMES: [&'static str; 2] = ["body", "raw"];

    /// The mode called `name`.
    pub fn named(name: &str) -> Result<ObservationMode, ConfigError> {
        match name {
            "body" => Ok(ObservationMode::Body),
            "raw" => Ok(ObservationMode::Raw),
            other => Err(ConfigError::new(
                "observation",
                format!(
                    "unknown observation mode `{other}` (known: {})",
                    Self::NAMES.join(", ")
                ),
            )),
        }
    }

    /// The mode's name.
    pub fn name(&self) -> &'static str {
        match self {
            ObservationMode::Body => "body",
            ObservationMode::Raw => "raw",
        }
    }
}

impl TaskConfig {
    /// Length of the observation vector: `23 + 3 lookahead` (body), `12 + 7 + 3 lookahead`
    /// (raw).
    pub fn observation_size(&self) -> usize {
        self.head_names().count() + 3 * self.lookahead
    }

    fn head_names(&self) -> impl Iterator<Item = &'static str> {
        let (a, b): (&[&'static str], &[&'static str]) = match self.observation {
            ObservationMode::Body => (&BODY_NAMES, &[]),
            ObservationMode::Raw => (&STATE_NAMES, &ERROR_NAMES),
        };
        a.iter().chain(b.iter()).copied()
    }

    /// The name of each observation entry, in order (`ref1_dx` or `ref1_dx_b` is the first
    /// point ahead).
    pub fn observation_names(&self) -> Vec<String> {
        let mut names: Vec<String> = self.head_names().map(str::to_string).collect();
        let suffix = match self.observation {
            ObservationMode::Body => "_b",
            ObservationMode::Raw => "",
        };
        for i in 1..=self.lookahead {
            for axis in ["dx", "dy", "dz"] {
                names.push(format!("ref{i}_{axis}{suffix}"));
            }
        }
        names
    }

    /// The bound of every observation entry: 1 for the body observation (every entry is
    /// clipped to `[-1, 1]`), `None` (unbounded) for the raw one.
    pub fn observation_bound(&self) -> Option<f32> {
        match self.observation {
            ObservationMode::Body => Some(1.0),
            ObservationMode::Raw => None,
        }
    }
}

impl Task {
    /// Write the observation of `obs` into `out` (length [`TaskConfig::observation_size`]);
    /// `ahead` yields the reference samples at [`Task::ahead_offsets`] past `obs.k`.
    /// `previous` is the last action (zeros before the first step).
    pub fn observe(
        &self,
        obs: &Observation,
        ahead: impl Iterator<Item = RefPoint>,
        previous: &[f64; ACTION_SIZE],
        out: &mut [f32],
    ) {
        let x = &obs.state;
        let rot = rotation_body_to_inertial(x.phi, x.theta, x.psi);
        self.observe_rotated(obs, &rot, ahead, previous, out);
    }

    /// [`Task::observe`] with `rot`, the rotation of `obs.state`'s attitude, already computed
    /// (the same numbers).
    pub fn observe_rotated(
        &self,
        obs: &Observation,
        rot: &Matrix3<f64>,
        ahead: impl Iterator<Item = RefPoint>,
        previous: &[f64; ACTION_SIZE],
        out: &mut [f32],
    ) {
        let now = obs.reference.now();
        self.observe_parts(&obs.state, now, rot, ahead, previous, out);
    }

    /// [`Task::observe_rotated`] given only what it reads of the observation: the observed
    /// state `x` and the reference `r` due at its step.
    #[inline]
    pub(crate) fn observe_parts(
        &self,
        x: &State,
        r: &RefPoint,
        rot: &Matrix3<f64>,
        ahead: impl Iterator<Item = RefPoint>,
        previous: &[f64; ACTION_SIZE],
        out: &mut [f32],
    ) {
        match self.cfg.observation {
            ObservationMode::Raw => self.observe_raw(x, r, rot, ahead, out),
            ObservationMode::Body => self.observe_body(x, r, rot, ahead, previous, out),
        }
    }

    fn observe_body(
        &self,
        x: &State,
        r: &RefPoint,
        rot: &Matrix3<f64>,
        ahead: impl Iterator<Item = RefPoint>,
        previous: &[f64; ACTION_SIZE],
        out: &mut [f32],
    ) {
        let rt = rot.transpose();
        let pos = x.position();
        let ep = rt * (pos - r.pos) / POSITION_SCALE_M;
        // R^T v = the body velocity itself.
        let ev = (x.velocity_body() - rt * r.vel) / VELOCITY_SCALE_M_S;
        let rates = x.rates() / RATE_SCALE_RAD_S;
        let head = [
            ep.x,
            ep.y,
            ep.z,
            ev.x,
            ev.y,
            ev.z,
            rot[(0, 0)],
            rot[(0, 1)],
            rot[(0, 2)],
            rot[(1, 0)],
            rot[(1, 1)],
            rot[(1, 2)],
            rot[(2, 0)],
            rot[(2, 1)],
            rot[(2, 2)],
            rates.x,
            rates.y,
            rates.z,
            wrap_pi(x.psi - r.yaw) / core::f64::consts::PI,
            previous[0],
            previous[1],
            previous[2],
            previous[3],
        ];
        // A NaN (an estimate gone bad) reads -1: the observation stays in its box.
        let bounded = |v: f64| clamp(v, -1.0, 1.0) as f32;
        let (out_head, out_ahead) = out.split_at_mut(head.len().min(out.len()));
        for (o, v) in out_head.iter_mut().zip(head) {
            *o = bounded(v);
        }
        for (o, p) in out_ahead
            .chunks_exact_mut(3)
            .zip(ahead.take(self.cfg.lookahead))
        {
            let d = rt * (p.pos - pos) / AHEAD_SCALE_M;
            o[0] = bounded(d.x);
            o[1] = bounded(d.y);
            o[2] = bounded(d.z);
        }
    }

    fn observe_raw(
        &self,
        x: &State,
        r: &RefPoint,
        rot: &Matrix3<f64>,
        ahead: impl Iterator<Item = RefPoint>,
        out: &mut [f32],
    ) {
        let v = rot * x.velocity_body();
        let mut a = x.to_array();
        a[2] = wrap_pi(x.psi);
        let pos = x.position();
        let ep = pos - r.pos;
        let ev = v - r.vel;
        let errors = [ep.x, ep.y, ep.z, ev.x, ev.y, ev.z, wrap_pi(x.psi - r.yaw)];
        let ahead = ahead.take(self.cfg.lookahead).flat_map(|p| {
            let d = p.pos - pos;
            [d.x, d.y, d.z]
        });
        let values = a.iter().chain(errors.iter()).copied().chain(ahead);
        for (o, v) in out.iter_mut().zip(values) {
            *o = v as f32;
        }
    }
}
