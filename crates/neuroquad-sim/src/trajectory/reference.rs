//! The reference of one run ([`Reference`]): the analytic paths and the Rossler recursion
//! sampled at `Ts`, joined from the start point with a quintic smoothstep (see the parent
//! module's docs for the paths and the join). Samples are generated on demand, never stored
//! for the whole run, so memory does not grow with the run's length.

use super::{PathConfig, TrajectoryConfig};
use crate::error::{positive, ConfigError};
use nalgebra::Vector3;
use neuroquad_core::reference::{RefPoint, RefWindow};
use std::f64::consts::TAU;

/// Position, velocity and acceleration of an analytic path at time `t`.
pub(super) fn analytic(path: &PathConfig, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    // Shared circle kinematics: helix = circle + climb.
    let circle = |r: f64, period: f64, alt: f64, c: &[f64; 2], climb: f64| {
        let w = TAU / period;
        let (s, co) = (w * t).sin_cos();
        (
            Vector3::new(c[0] + r * co, c[1] + r * s, alt + climb * t),
            Vector3::new(-r * w * s, r * w * co, climb),
            Vector3::new(-r * w * w * co, -r * w * w * s, 0.0),
        )
    };
    match path {
        PathConfig::Hover { position_m } => (
            Vector3::from(*position_m),
            Vector3::zeros(),
            Vector3::zeros(),
        ),
        PathConfig::Circle {
            radius_m,
            period_s,
            altitude_m,
            center_m,
        } => circle(*radius_m, *period_s, *altitude_m, center_m, 0.0),
        PathConfig::Helix {
            radius_m,
            period_s,
            altitude_m,
            climb_m_s,
            center_m,
        } => circle(*radius_m, *period_s, *altitude_m, center_m, *climb_m_s),
        PathConfig::Figure8 {
            half_width_m,
            period_s,
            altitude_m,
            center_m,
        } => {
            let a = *half_width_m;
            let w = TAU / period_s;
            let (s1, c1) = (w * t).sin_cos();
            let (s2, c2) = (2.0 * w * t).sin_cos();
            (
                Vector3::new(
                    center_m[0] + a * s1,
                    center_m[1] + 0.5 * a * s2,
                    *altitude_m,
                ),
                Vector3::new(a * w * c1, a * w * c2, 0.0),
                Vector3::new(-a * w * w * s1, -2.0 * a * w * w * s2, 0.0),
            )
        }
        // The Rossler path is a recursion, not a function of t; it never reaches here.
        PathConfig::Rossler { .. } => (Vector3::zeros(), Vector3::zeros(), Vector3::zeros()),
    }
}

/// The explicit-Euler Rossler recursion, already past its burn-in.
#[derive(Clone, Debug)]
pub(super) struct RosslerGen {
    a: f64,
    b: f64,
    c: f64,
    tau: f64,
    h: f64,
    x: Vector3<f64>,
    scale: Vector3<f64>,
    offset: Vector3<f64>,
}

impl RosslerGen {
    /// `None` if `path` is not a Rossler path.
    pub(super) fn new(path: &PathConfig, ts: f64) -> Option<Self> {
        let PathConfig::Rossler {
            a,
            b,
            c,
            tau_s,
            burn_in_steps,
            initial_state,
            scale,
            offset_m,
        } = path
        else {
            return None;
        };
        let mut g = RosslerGen {
            a: *a,
            b: *b,
            c: *c,
            tau: *tau_s,
            h: ts / tau_s,
            x: Vector3::from(*initial_state),
            scale: Vector3::from(*scale),
            offset: Vector3::from(*offset_m),
        };
        for _ in 0..*burn_in_steps {
            g.step();
            // A diverging recursion (too large an Euler step) stays non-finite: stop early,
            // the caller reports it.
            if !g.x.iter().all(|v| v.is_finite()) {
                break;
            }
        }
        Some(g)
    }

    fn f(&self) -> Vector3<f64> {
        let x = &self.x;
        Vector3::new(
            -x[1] - x[2],
            x[0] + self.a * x[1],
            self.b + x[2] * (x[0] - self.c),
        )
    }

    fn step(&mut self) {
        self.x += self.h * self.f();
    }

    pub(super) fn position(&self) -> Vector3<f64> {
        self.offset + self.scale.component_mul(&self.x)
    }

    /// Position, velocity and acceleration at the current sample (continuous-time derivatives).
    fn sample(&self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let x = &self.x;
        let f = self.f();
        // J f with J = [[0, -1, -1], [1, a, 0], [Z, 0, X - c]].
        let jf = Vector3::new(
            -f[1] - f[2],
            f[0] + self.a * f[1],
            x[2] * f[0] + (x[0] - self.c) * f[2],
        );
        (
            self.position(),
            self.scale.component_mul(&f) / self.tau,
            self.scale.component_mul(&jf) / (self.tau * self.tau),
        )
    }
}

/// Quintic smoothstep on `u = t / T`: value, first and second time derivatives.
fn smoothstep(t: f64, join: f64) -> (f64, f64, f64) {
    if join <= 0.0 || t >= join {
        return (1.0, 0.0, 0.0);
    }
    let u = (t / join).max(0.0);
    let (u2, u3) = (u * u, u * u * u);
    (
        u3 * (10.0 - 15.0 * u + 6.0 * u2),
        30.0 * u2 * (1.0 - u) * (1.0 - u) / join,
        60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (join * join),
    )
}

/// Rossler states kept for random access: one every this many steps (a [`Reference::point`]
/// re-steps at most this many Euler steps from the nearest one).
const CHECKPOINT_EVERY: usize = 256;

/// The reference of a run of `steps` control periods: samples `0..=steps + 2`, generated on
/// demand rather than stored (memory bounded for any valid duration).
///
/// Construction makes one streaming pass over every sample: it checks they are finite and
/// records the peaks ([`Reference::peak_speed`], ...) and, for the Rossler recursion, its state
/// every `CHECKPOINT_EVERY` steps (24 bytes each: under 1 MB for the longest run). An episode
/// walks the samples in order with a [`RefCursor`] (O(1) per step, three samples held);
/// [`Reference::point`] gives any sample (O(1) for the analytic paths; the Rossler path
/// re-steps from the nearest checkpoint, at most 255 Euler steps). Every way in computes a
/// sample with the same operations in the same order, so the numbers are the bits of the
/// table this replaced. Past the last sample the last position and yaw are held with zero
/// velocity, acceleration and yaw rate.
#[derive(Clone, Debug)]
pub struct Reference {
    cfg: TrajectoryConfig,
    ts: f64,
    len: usize,
    start: RefPoint,
    yaw_shift: f64,
    /// The Rossler recursion at step 0 (past its burn-in).
    rossler: Option<RosslerGen>,
    /// The Rossler state at steps `0, CHECKPOINT_EVERY, 2 CHECKPOINT_EVERY, ...`.
    checkpoints: Vec<Vector3<f64>>,
    last: RefPoint,
    peak_speed: f64,
    peak_accel: f64,
    peak_vertical_accel: f64,
}

/// Walks a [`Reference`] in step order, holding the window `k, k+1, k+2`: what an episode
/// hands its controller each step, without the reference stored.
#[derive(Clone, Debug)]
pub struct RefCursor {
    gen: Option<RosslerGen>,
    /// The next sample to generate.
    next: usize,
    window: RefWindow,
}

impl RefCursor {
    /// The window at the cursor's step `k`: samples `k`, `k+1`, `k+2`.
    pub fn window(&self) -> &RefWindow {
        &self.window
    }

    /// Move to the next step (one new sample is generated).
    pub fn advance(&mut self, reference: &Reference) {
        // Shifted in place (a whole window moved is a copy through memory).
        let p = &mut self.window.points;
        p[0] = p[1];
        p[1] = p[2];
        p[2] = reference.generate(&mut self.gen, self.next);
        self.next = self.next.saturating_add(1);
    }

    /// [`RefCursor::advance`], the new sample taken from `table` (sample `i` at index `i`, as
    /// a cursor walked from the start gives it) when the reference is analytic and the table
    /// holds it: the same numbers without generating them again. A Rossler cursor always
    /// generates (its recursion's state must follow).
    pub(crate) fn advance_from(&mut self, reference: &Reference, table: &[RefPoint]) {
        match table.get(self.next).filter(|_| self.gen.is_none()) {
            Some(q) => {
                let p = &mut self.window.points;
                p[0] = p[1];
                p[1] = p[2];
                p[2] = *q;
                self.next = self.next.saturating_add(1);
            }
            None => self.advance(reference),
        }
    }
}

impl Reference {
    /// Build the reference for a run of `steps` control periods of `ts` seconds, joining from
    /// `start` (its position and yaw; its velocity is ignored: the vehicle starts at rest).
    ///
    /// Errors: any invalid field of `cfg` (see [`TrajectoryConfig::validate`]), a non-positive
    /// `ts` (field `ts`), a non-finite start (field `start`), or a Rossler recursion that
    /// diverges because `ts / tau` is too large (field `path.tau_s`).
    pub fn new(
        cfg: &TrajectoryConfig,
        ts: f64,
        steps: usize,
        start: &RefPoint,
    ) -> Result<Reference, ConfigError> {
        cfg.validate()?;
        positive("ts", ts)?;
        if !(start.pos.iter().all(|v| v.is_finite()) && start.yaw.is_finite()) {
            return Err(ConfigError::new(
                "start",
                "start position and yaw must be finite",
            ));
        }
        let len = steps
            .checked_add(3)
            .ok_or_else(|| ConfigError::new("steps", "too many steps"))?;

        // Shift the path's yaw by whole turns so the join starts within half a turn of it.
        let yaw_shift = TAU * ((start.yaw - cfg.yaw.at(0.0).0) / TAU).round();
        let rossler = RosslerGen::new(&cfg.path, ts);
        let mut re = Reference {
            cfg: cfg.clone(),
            ts,
            len,
            start: *start,
            yaw_shift,
            rossler: rossler.clone(),
            checkpoints: Vec::new(),
            last: RefPoint::default(),
            peak_speed: 0.0,
            peak_accel: 0.0,
            peak_vertical_accel: 0.0,
        };

        // One streaming pass: finiteness, peaks, checkpoints and the last sample.
        let mut gen = rossler;
        let mut all_finite = true;
        let (mut speed, mut accel, mut vertical) = (0.0_f64, 0.0_f64, 0.0_f64);
        let mut checkpoints = Vec::new();
        let mut last = RefPoint::default();
        for k in 0..len {
            let p = re.generate(&mut gen, k);
            if k % CHECKPOINT_EVERY == 0 {
                if let Some(g) = &gen {
                    checkpoints.push(g.x);
                }
            }
            all_finite &= RefWindow::constant(p).is_finite();
            speed = speed.max(p.vel.norm());
            accel = accel.max(p.acc.norm());
            vertical = vertical.max(p.acc.z.abs());
            last = p;
        }
        if !all_finite {
            return Err(match &cfg.path {
                PathConfig::Rossler { tau_s, .. } => ConfigError::new(
                    "path.tau_s",
                    format!(
                        "the Rossler recursion diverged: the Euler step ts/tau = {} is too large",
                        ts / tau_s
                    ),
                ),
                _ => ConfigError::new("path", "the path produced non-finite values"),
            });
        }
        re.checkpoints = checkpoints;
        re.last = last;
        re.peak_speed = speed;
        re.peak_accel = accel;
        re.peak_vertical_accel = vertical;
        Ok(re)
    }

    /// Sample `k`, with `gen` the Rossler recursion at sample `k - 1` (at step 0 for `k = 0`);
    /// `gen` is stepped to sample `k`. Past the end: the last position and yaw held.
    fn generate(&self, gen: &mut Option<RosslerGen>, k: usize) -> RefPoint {
        if k >= self.len {
            return RefPoint::hold(self.last.pos, self.last.yaw);
        }
        let t = k as f64 * self.ts;
        let (p, v, a) = match gen.as_mut() {
            Some(g) => {
                if k > 0 {
                    g.step();
                }
                g.sample()
            }
            None => analytic(&self.cfg.path, t),
        };
        let (yaw_p, yaw_rate_p) = self.cfg.yaw.at(t);
        let yaw_p = yaw_p + self.yaw_shift;
        let start = &self.start;
        let (s, ds, dds) = smoothstep(t, self.cfg.join_s);
        let dp = p - start.pos;
        let dy = yaw_p - start.yaw;
        if s >= 1.0 {
            RefPoint {
                pos: p,
                vel: v,
                acc: a,
                yaw: yaw_p,
                yaw_rate: yaw_rate_p,
            }
        } else {
            RefPoint {
                pos: start.pos + s * dp,
                vel: ds * dp + s * v,
                acc: dds * dp + 2.0 * ds * v + s * a,
                yaw: start.yaw + s * dy,
                yaw_rate: ds * dy + s * yaw_rate_p,
            }
        }
    }

    /// A cursor at step 0 (see [`RefCursor`]).
    pub fn cursor(&self) -> RefCursor {
        let mut gen = self.rossler.clone();
        let points = [
            self.generate(&mut gen, 0),
            self.generate(&mut gen, 1),
            self.generate(&mut gen, 2),
        ];
        RefCursor {
            gen,
            next: 3,
            window: RefWindow { points },
        }
    }

    /// The sample at step `k`; past the end, the last position and yaw held still.
    pub fn point(&self, k: usize) -> RefPoint {
        if k >= self.len {
            return RefPoint::hold(self.last.pos, self.last.yaw);
        }
        match &self.rossler {
            None => self.generate(&mut None, k),
            Some(g0) if k == 0 => self.generate(&mut Some(g0.clone()), 0),
            Some(g0) => {
                // Restart the recursion from the checkpoint at or before k - 1 (the recursion
                // at sample `from`), then step it once per sample up to k.
                let from = (k - 1) / CHECKPOINT_EVERY * CHECKPOINT_EVERY;
                let mut g = g0.clone();
                if let Some(x) = self.checkpoints.get(from / CHECKPOINT_EVERY) {
                    g.x = *x;
                }
                let mut gen = Some(g);
                let mut p = RefPoint::default();
                for j in from + 1..=k {
                    p = self.generate(&mut gen, j);
                }
                p
            }
        }
    }

    /// The window handed to the controller at step `k`: samples `k`, `k+1`, `k+2`.
    pub fn window(&self, k: usize) -> RefWindow {
        RefWindow {
            points: [
                self.point(k),
                self.point(k.saturating_add(1)),
                self.point(k.saturating_add(2)),
            ],
        }
    }

    /// Number of samples (`steps + 3`).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a reference has at least three samples.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The control period the reference is sampled at, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// Largest speed `|vel|` over the samples, m/s.
    pub fn peak_speed(&self) -> f64 {
        self.peak_speed
    }

    /// Largest acceleration `|acc|` over the samples, m/s^2.
    pub fn peak_accel(&self) -> f64 {
        self.peak_accel
    }

    /// Largest vertical acceleration `|acc.z|` over the samples, m/s^2.
    pub fn peak_vertical_accel(&self) -> f64 {
        self.peak_vertical_accel
    }
}
