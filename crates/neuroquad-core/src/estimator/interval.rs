//! One fusion interval of the horizon filter ([`crate::estimator::horizon`]): the IMU samples
//! between two filter instants accumulated into a delta angle, a delta velocity and a delta
//! position in the body frame of the interval's start (with the bias estimate of the moment),
//! the nominal step over the whole interval, and its error-state transition `F`.
//!
//! # Accumulation
//!
//! Each sample `k` (readings `ω_k`, `f_k`, interval `h`) advances, with the trapezoidal rule of
//! the per-sample filter (module doc of [`crate::estimator`], "Discretisation"):
//!
//! ```text
//! ω̄ = (ω_{k−1} + ω_k)/2 − b_g,    ΔR ← ΔR Exp(ω̄ h)
//! ā = ½ [ΔR_before (f_{k−1} − b_a) + ΔR_after (f_k − b_a)]
//! Δp ← Δp + Δv h + ½ ā h²,    Δv ← Δv + ā h,    Δt ← Δt + h
//! ```
//!
//! one small-angle exponential, one quaternion product and one rotation per sample (the
//! rotated previous reading is kept). Over the interval, from the state at its start,
//!
//! ```text
//! R₁ = R₀ ΔR,   v₁ = v₀ + R₀ Δv + g_I Δt,   p₁ = p₀ + v₀ Δt + R₀ Δp + ½ g_I Δt²
//! ```
//!
//! which is the per-sample filter's nominal step composed over the samples (exactly, for the
//! same bias).
//!
//! # Bias
//!
//! The deltas are taken with the bias estimate `b̄` of the moment they are accumulated. A later
//! estimate `b̄ + δb` changes them to first order by (the attitude error of a gyro-bias error
//! grows as `−τ δb_g` over the interval)
//!
//! ```text
//! ΔR ← ΔR Exp(−J_r Δt δb_g)
//! Δv ← Δv + (Δt/2) [Δv]× δb_g − (Δt/2)(I + ΔR) δb_a
//! Δp ← Δp + (Δt/3) [Δp]× δb_g − (Δt²/6)(2I + ΔR) δb_a
//! ```
//!
//! (`rebias`); the same Jacobians are `F`'s bias columns.
//!
//! # Jacobian
//!
//! With `R = R̂ Exp(δθ)` (local attitude error at the interval's start), `R₀ Exp(δθ) Δv ≈
//! R₀ Δv − R₀ [Δv]× δθ`:
//!
//! ```text
//! δθ₁ = ΔRᵀ δθ₀ − J_r(Δθ) Δt δb_g
//! δv₁ = δv₀ − R₀[Δv]× δθ₀ + (Δt/2) R₀[Δv]× δb_g − (Δt/2)(R₀ + R₁) δb_a
//! δp₁ = δp₀ + Δt δv₀ − R₀[Δp]× δθ₀ + (Δt/3) R₀[Δp]× δb_g − (Δt²/4)(R₀ + R₁) δb_a
//! ```
//!
//! For a single sample these are the per-sample filter's blocks to first order in `h`; the
//! attitude columns, which carry the coupling that matters (tilt into velocity), are exact to
//! first order in the error whatever the interval.

use crate::real::Real;

use super::config::EstimatorConfig;
use super::propagate::{right_jacobian, Cov, ImuSample, Nominal, IBA, IBG, IP, ITH, IV, N_ERR};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// `Exp(φ)` as a unit quaternion: a series for the small angles of one IMU sample (exact to
/// rounding below 0.05 rad: the first term dropped is `|φ|⁸/10⁷`), `from_scaled_axis` above.
#[inline]
pub fn exp_small(phi: &Vector3<Real>) -> UnitQuaternion<Real> {
    let a2 = phi.norm_squared();
    if a2 < 2.5e-3 {
        let x = 0.25 * a2; // (|φ|/2)²
        let c = 1.0 - x * (0.5 - x * (1.0 / 24.0 - x * (1.0 / 720.0)));
        let s = 0.5 * (1.0 - x * (1.0 / 6.0 - x * (1.0 / 120.0 - x * (1.0 / 5040.0))));
        UnitQuaternion::new_unchecked(Quaternion::new(c, s * phi.x, s * phi.y, s * phi.z))
    } else {
        UnitQuaternion::from_scaled_axis(*phi)
    }
}

/// `Log(q)`, the rotation vector of `q` (the inverse of [`exp_small`]): a series for the
/// rotations of one fusion interval (below 0.1 rad the first term dropped is `(|φ|/2)¹⁰/45`
/// relative), `scaled_axis` (an `atan2` and a normalisation) above.
#[inline]
pub fn log_small(q: &UnitQuaternion<Real>) -> Vector3<Real> {
    let (w, v) = (q.scalar(), q.imag());
    let n2 = v.norm_squared();
    if n2 < 2.5e-3 {
        // |v| = sin(|φ|/2): |φ| / |v| = 2 asin(s) / s, the shorter rotation for w < 0.
        let c = 2.0
            * (1.0
                + n2 * (1.0 / 6.0 + n2 * (3.0 / 40.0 + n2 * (5.0 / 112.0 + n2 * (35.0 / 1152.0)))));
        if w < 0.0 {
            v * -c
        } else {
            v * c
        }
    } else {
        q.scaled_axis()
    }
}

/// The right Jacobian of SO(3) ([`super::propagate::right_jacobian`]) by its series for the
/// rotations of one fusion interval (below 0.1 rad the first term dropped is `|φ|⁸/10⁷`), the
/// closed form above.
#[inline]
pub fn right_jacobian_small(phi: &Vector3<Real>) -> Matrix3<Real> {
    let a2 = phi.norm_squared();
    if a2 >= 1e-2 {
        return right_jacobian(phi);
    }
    let c1 = 0.5 - a2 * (1.0 / 24.0 - a2 * (1.0 / 720.0 - a2 * (1.0 / 40320.0)));
    let c2 = 1.0 / 6.0 - a2 * (1.0 / 120.0 - a2 * (1.0 / 5040.0 - a2 * (1.0 / 362880.0)));
    let k = phi.cross_matrix();
    Matrix3::identity() - k * c1 + k * k * c2
}

/// `J_r(φ) v` ([`right_jacobian_small`] times a vector) without the matrix: `v − c₁ φ × v +
/// c₂ φ × (φ × v)` with the same series coefficients (the closed form above 0.1 rad).
#[inline]
pub fn right_jacobian_times(phi: &Vector3<Real>, v: &Vector3<Real>) -> Vector3<Real> {
    let a2 = phi.norm_squared();
    if a2 >= 1e-2 {
        return right_jacobian(phi) * v;
    }
    let c1 = 0.5 - a2 * (1.0 / 24.0 - a2 * (1.0 / 720.0 - a2 * (1.0 / 40320.0)));
    let c2 = 1.0 / 6.0 - a2 * (1.0 / 120.0 - a2 * (1.0 / 5040.0 - a2 * (1.0 / 362880.0)));
    let k = phi.cross(v);
    v - k * c1 + phi.cross(&k) * c2
}

/// The IMU samples of one interval, accumulated in the frame of its start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Delta {
    /// Rotation over the interval, `ΔR`.
    pub dq: UnitQuaternion<Real>,
    /// Velocity change without gravity, start frame, m/s.
    pub dv: Vector3<Real>,
    /// Position change without gravity and initial velocity, start frame, m.
    pub dp: Vector3<Real>,
    /// Length of the interval, s.
    pub dt: Real,
    /// Gyro bias the deltas were taken with, rad/s.
    pub bg: Vector3<Real>,
    /// Accelerometer bias the deltas were taken with, m/s^2.
    pub ba: Vector3<Real>,
    /// The last sample's bias-corrected specific force, rotated into the start frame.
    pub(super) last: Vector3<Real>,
    /// Samples accumulated.
    pub samples: u32,
}

impl Default for Delta {
    fn default() -> Self {
        Delta::start(&Vector3::zeros(), &Vector3::zeros(), &Vector3::zeros())
    }
}

impl Delta {
    /// An empty interval with biases `bg`, `ba`, after a sample that read `accel`.
    pub fn start(bg: &Vector3<Real>, ba: &Vector3<Real>, accel: &Vector3<Real>) -> Self {
        Delta {
            dq: UnitQuaternion::identity(),
            dv: Vector3::zeros(),
            dp: Vector3::zeros(),
            dt: 0.0,
            bg: *bg,
            ba: *ba,
            last: accel - ba,
            samples: 0,
        }
    }

    /// `*self = Delta::start(bg, ba, accel)`, written field by field (the interval is restarted
    /// in place at every close, where a value built apart would be copied in).
    #[inline]
    pub fn restart(&mut self, bg: &Vector3<Real>, ba: &Vector3<Real>, accel: &Vector3<Real>) {
        self.dq = UnitQuaternion::identity();
        self.dv = Vector3::zeros();
        self.dp = Vector3::zeros();
        self.dt = 0.0;
        self.bg = *bg;
        self.ba = *ba;
        self.last = accel - ba;
        self.samples = 0;
    }

    /// Accumulate the sample `cur` that follows `prev` (module doc, "Accumulation"); a sample
    /// that would make the interval non-finite is dropped ([`Delta::try_add`] says so).
    #[inline]
    pub fn add(&mut self, prev: &ImuSample, cur: &ImuSample) {
        let _ = self.try_add(prev, cur);
    }

    /// [`Delta::add`], or `false` with nothing changed when the accumulated interval would not
    /// be finite (a finite but absurd sample, a gyro of 1e300 rad/s, overflows the rotation).
    /// The new values are checked before they are written, so a refusal costs no copy.
    #[inline]
    pub fn try_add(&mut self, prev: &ImuSample, cur: &ImuSample) -> bool {
        let h = cur.dt;
        let w = (prev.gyro + cur.gyro) * 0.5 - self.bg;
        let dq = self.dq * exp_small(&(w * h));
        let f = dq * (cur.accel - self.ba);
        let a = (self.last + f) * 0.5;
        let dp = self.dp + (self.dv * h + a * (0.5 * h * h));
        let dv = self.dv + a * h;
        // A finite sum has no infinite or NaN term (finite terms overflow it only near the
        // float's range, refused too): one addition a number. The position, ready last, enters
        // last: two additions after it.
        let q = &dq.coords;
        let early = (q[0] + q[1]) + (q[2] + q[3]) + (f.x + f.y + f.z) + (dv.x + dv.y + dv.z);
        let sum = (early + dp.x) + (dp.y + dp.z);
        if !sum.is_finite() {
            return false;
        }
        self.dp = dp;
        self.dv = dv;
        self.dt += h;
        self.dq = dq;
        self.last = f;
        self.samples += 1;
        true
    }

    /// Re-express the deltas for the biases `bg`, `ba` to first order (module doc, "Bias");
    /// `accel` is the last sample's reading.
    pub fn rebias(&mut self, bg: &Vector3<Real>, ba: &Vector3<Real>, accel: &Vector3<Real>) {
        if !self.rebias_deltas(bg, ba) {
            return;
        }
        self.last = if self.samples == 0 {
            // Nothing accumulated: only the next trapezoid's start, `ΔR = I`.
            accel - ba
        } else {
            self.dq * (accel - ba)
        };
    }

    /// [`Delta::rebias`] of an interval that takes no more samples (a closed one the horizon
    /// consumes): the deltas and biases only, not the next trapezoid's start, which nothing
    /// reads again: a closed interval holds at least one sample (`close` follows a sample
    /// with `dt > 0`), so [`Delta::mean_specific_force_end`] takes its deltas, never `last`,
    /// and a consumed slot is overwritten whole before it takes samples again. `false` when the biases are the ones the deltas were taken with (nothing
    /// changed).
    pub fn rebias_deltas(&mut self, bg: &Vector3<Real>, ba: &Vector3<Real>) -> bool {
        let (dbg, dba) = (bg - self.bg, ba - self.ba);
        if dbg == Vector3::zeros() && dba == Vector3::zeros() {
            return false;
        }
        self.bg = *bg;
        self.ba = *ba;
        if self.samples == 0 {
            return true;
        }
        let t = self.dt;
        // The accelerometer bias enters rotated by ΔR(τ): its mean over the interval by the
        // trapezoid of its ends.
        let turned = self.dq * dba;
        self.dv += self.dv.cross(&dbg) * (0.5 * t) - (dba + turned) * (0.5 * t);
        self.dp +=
            self.dp.cross(&dbg) * (t * (1.0 / 3.0)) - (dba * 2.0 + turned) * (t * t * (1.0 / 6.0));
        let turn = right_jacobian_times(&log_small(&self.dq), &(dbg * -t));
        self.dq = super::propagate::renormalise(self.dq * exp_small(&turn));
        true
    }

    /// `x` carried over the interval (biases held).
    pub fn apply(&self, x: &Nominal, gravity: Real) -> Nominal {
        let g = Vector3::new(0.0, 0.0, -gravity);
        let t = self.dt;
        Nominal {
            p: x.p + x.v * t + x.q * self.dp + g * (0.5 * t * t),
            v: x.v + x.q * self.dv + g * t,
            q: super::propagate::renormalise(x.q * self.dq),
            bg: x.bg,
            ba: x.ba,
        }
    }

    /// The mean body rate over the interval (bias removed), rad/s.
    pub fn mean_rate(&self) -> Vector3<Real> {
        self.mean_rate_of(&log_small(&self.dq))
    }

    /// [`Delta::mean_rate`] from the rotation vector `phi` of `dq` (computed once for this and
    /// [`Delta::transition_of`]).
    pub fn mean_rate_of(&self, phi: &Vector3<Real>) -> Vector3<Real> {
        if self.dt > 0.0 {
            phi / self.dt
        } else {
            Vector3::zeros()
        }
    }

    /// The mean specific force over the interval (bias removed) in the frame of its end, m/s^2.
    pub fn mean_specific_force_end(&self) -> Vector3<Real> {
        if self.dt > 0.0 {
            self.dq.inverse() * self.dv / self.dt
        } else {
            self.last
        }
    }

    /// The transition of the error state over the interval from the nominal `x` at its start
    /// (module doc, "Jacobian").
    pub fn transition(&self, x: &Nominal) -> Blocks {
        self.transition_of(x, &log_small(&self.dq))
    }

    /// [`Delta::transition`] from the rotation vector `phi` of `dq`.
    pub fn transition_of(&self, x: &Nominal, phi: &Vector3<Real>) -> Blocks {
        let t = self.dt;
        let r0 = x.q.to_rotation_matrix().into_inner();
        let dr = self.dq.to_rotation_matrix().into_inner();
        Blocks {
            h: t,
            p_th: -(r0 * self.dp.cross_matrix()),
            v_th: -(r0 * self.dv.cross_matrix()),
            r01: r0 + r0 * dr,
            th_th: dr.transpose(),
            th_bg: right_jacobian_small(phi) * -t,
        }
    }
}

/// The non-trivial blocks of one interval's `F` (module doc, "Jacobian"); every other block
/// is the identity or zero. The bias columns of the position and velocity rows are multiples
/// of their attitude columns and of `R₀ + R₁`, and are kept as such:
///
/// ```text
///       dp   dv    dθ     db_g            db_a
/// dp  [ I    ΔtI   P_θ    −(Δt/3) P_θ     −(Δt²/4)(R₀ + R₁) ]
/// dv  [ 0    I     V_θ    −(Δt/2) V_θ     −(Δt/2)(R₀ + R₁)  ]
/// dθ  [ 0    0     ΔRᵀ    T_g             0                 ]
/// db  [ 0    0     0      I               0                 ]   (both biases)
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Blocks {
    /// The interval `Δt`, s.
    pub h: Real,
    /// `P_θ = ∂δp₁/∂δθ₀ = −R₀[Δp]×`.
    pub p_th: Matrix3<Real>,
    /// `V_θ = ∂δv₁/∂δθ₀ = −R₀[Δv]×`.
    pub v_th: Matrix3<Real>,
    /// `R₀ + R₁`, of the accelerometer-bias columns.
    pub r01: Matrix3<Real>,
    /// `∂δθ₁/∂δθ₀ = ΔRᵀ`.
    pub th_th: Matrix3<Real>,
    /// `T_g = ∂δθ₁/∂δb_g = −J_r(Δθ) Δt`.
    pub th_bg: Matrix3<Real>,
}

/// The first nine rows of `F P` by rows (`m[r][c]`): row `r` of `M` is the column `r` of
/// `(F P)ᵀ = P Fᵀ`, which the second product reads whole.
type Top = [[Real; N_ERR]; IBG];

impl Blocks {
    /// `F` as a dense 15 x 15 matrix.
    pub fn matrix(&self) -> Cov {
        let h = self.h;
        let mut f = Cov::identity();
        let mut put = |r: usize, c: usize, m: &Matrix3<Real>| {
            f.fixed_view_mut::<3, 3>(r, c).copy_from(m);
        };
        put(IP, IV, &(Matrix3::identity() * h));
        put(IP, ITH, &self.p_th);
        put(IP, IBG, &(self.p_th * (-h / 3.0)));
        put(IP, IBA, &(self.r01 * (-0.25 * h * h)));
        put(IV, ITH, &self.v_th);
        put(IV, IBG, &(self.v_th * (-0.5 * h)));
        put(IV, IBA, &(self.r01 * (-0.5 * h)));
        put(ITH, ITH, &self.th_th);
        put(ITH, IBG, &self.th_bg);
        f
    }

    /// Rows `FROM..9` of `F x` for the column `x` (`x(r)` its row `r`), into `o` (rows below
    /// `FROM` are not written): the position rows as `P_θ (δθ − (Δt/3) δb_g)`, the velocity
    /// rows as `V_θ (δθ − (Δt/2) δb_g)`, one `(R₀ + R₁) δb_a` for both. Plain loops over
    /// scalars: what a flight controller's `-Os` build keeps in registers.
    #[inline(always)]
    fn top<const FROM: usize>(&self, x: impl Fn(usize) -> Real, o: &mut [Real; IBG]) {
        let h = self.h;
        let (pt, vt, ra) = (&self.p_th.data.0, &self.v_th.data.0, &self.r01.data.0);
        let (tt, tg) = (&self.th_th.data.0, &self.th_bg.data.0);
        let th = [x(ITH), x(ITH + 1), x(ITH + 2)];
        let bg = [x(IBG), x(IBG + 1), x(IBG + 2)];
        if FROM <= IV {
            let (half, third, quarter) = (0.5 * h, h * (1.0 / 3.0), 0.25 * h * h);
            let ba = [x(IBA), x(IBA + 1), x(IBA + 2)];
            let u = [
                th[0] - half * bg[0],
                th[1] - half * bg[1],
                th[2] - half * bg[2],
            ];
            let w = [
                th[0] - third * bg[0],
                th[1] - third * bg[1],
                th[2] - third * bg[2],
            ];
            for i in 0..3 {
                // From -0.0, the additive identity (`0.0 + -0.0` is `0.0`): the first
                // addition folds away.
                let (mut a, mut mv, mut mp) = (-0.0, -0.0, -0.0);
                for k in 0..3 {
                    a += ra[k][i] * ba[k];
                    mv += vt[k][i] * u[k];
                    mp += pt[k][i] * w[k];
                }
                o[IV + i] = x(IV + i) + (mv - half * a);
                if FROM == IP {
                    o[IP + i] = x(IP + i) + h * x(IV + i) + (mp - quarter * a);
                }
            }
        }
        for i in 0..3 {
            let mut t = -0.0;
            for k in 0..3 {
                t += tt[k][i] * th[k] + tg[k][i] * bg[k];
            }
            o[ITH + i] = t;
        }
    }

    /// The first nine rows of `F P` (`m[r][c]`), each column of `P` through [`Blocks::top`]:
    /// fifteen loads a column, kept in registers for its nine rows (what a flight controller's
    /// FPU, 32 single-precision registers, holds).
    #[allow(clippy::needless_range_loop)] // m[r][c] and o[r] together
    fn first_rows_by_columns(&self, p: &Cov) -> Top {
        let pc = &p.data.0;
        let mut m: Top = [[0.0; N_ERR]; IBG];
        for c in 0..N_ERR {
            let mut o = [0.0; IBG];
            self.top::<IP>(|r| pc[c][r], &mut o);
            for r in 0..IBG {
                m[r][c] = o[r];
            }
        }
        m
    }

    /// [`Blocks::first_rows_by_columns`] for a symmetric `P`, computed across the columns
    /// ([`Blocks::lanes`], two at a time) with `P(r, c)` read as `P(c, r)`: the operands of two
    /// neighbouring columns are neighbours in memory (a row of `P` is a column).
    fn first_rows_across_columns(&self, p: &Cov) -> Top {
        let pc = &p.data.0;
        let mut m: Top = [[0.0; N_ERR]; IBG];
        let mut c = 0;
        while c + 1 < N_ERR {
            self.lanes::<IP, 2>(
                |r| [pc[r][c], pc[r][c + 1]],
                |r, v| m[r][c..c + 2].copy_from_slice(&v),
            );
            c += 2;
        }
        self.lanes::<IP, 1>(|r| [pc[r][c]], |r, v| m[r][c] = v[0]);
        m
    }

    /// The 9 x 9 block of `M Fᵀ`, its lower triangle (`t[j][i]`, `i >= j`): column `j` is `F`
    /// through row `j` of `M` ([`Blocks::top`]), from row `j`'s block down.
    fn second_by_columns(&self, m: &Top) -> [[Real; IBG]; IBG] {
        let mut t = [[0.0; IBG]; IBG];
        for j in 0..IV {
            self.top::<IP>(|r| m[j][r], &mut t[j]);
        }
        for j in IV..ITH {
            self.top::<IV>(|r| m[j][r], &mut t[j]);
        }
        for j in ITH..IBG {
            self.top::<ITH>(|r| m[j][r], &mut t[j]);
        }
        t
    }

    /// [`Blocks::second_by_columns`] two columns at a time ([`Blocks::lanes`]; the pair `(2,
    /// 3)` from the position rows down, its column 3's position rows above the triangle).
    fn second_across_columns(&self, m: &Top) -> [[Real; IBG]; IBG] {
        let mut t = [[0.0; IBG]; IBG];
        let pair = |j: usize| move |r: usize| [m[j][r], m[j + 1][r]];
        fn put(t: &mut [[Real; IBG]; IBG], j: usize) -> impl FnMut(usize, [Real; 2]) + '_ {
            move |r, v| {
                t[j][r] = v[0];
                t[j + 1][r] = v[1];
            }
        }
        self.lanes::<IP, 2>(pair(0), put(&mut t, 0));
        self.lanes::<IP, 2>(pair(2), put(&mut t, 2));
        self.lanes::<IV, 2>(pair(4), put(&mut t, 4));
        self.lanes::<ITH, 2>(pair(6), put(&mut t, 6));
        self.lanes::<ITH, 1>(|r| [m[8][r]], |r, v| t[8][r] = v[0]);
        t
    }

    /// Rows `FROM..9` of `F x` for `L` columns at once, lane by lane (`at(r)[l]` is row `r` of
    /// column `l`; `put(r, v)` takes row `r` of the `L` results): each number by
    /// [`Blocks::top`]'s operations in its order, so the same bits, with every operation on
    /// the `L` lanes together (what a host's vector unit does in one instruction).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // the lanes of every operand together
    fn lanes<const FROM: usize, const L: usize>(
        &self,
        at: impl Fn(usize) -> [Real; L],
        mut put: impl FnMut(usize, [Real; L]),
    ) {
        let h = self.h;
        let (pt, vt, ra) = (&self.p_th.data.0, &self.v_th.data.0, &self.r01.data.0);
        let (tt, tg) = (&self.th_th.data.0, &self.th_bg.data.0);
        let th = [at(ITH), at(ITH + 1), at(ITH + 2)];
        let bg = [at(IBG), at(IBG + 1), at(IBG + 2)];
        if FROM <= IV {
            let (half, third, quarter) = (0.5 * h, h * (1.0 / 3.0), 0.25 * h * h);
            let ba = [at(IBA), at(IBA + 1), at(IBA + 2)];
            let mut u = [[0.0; L]; 3];
            let mut w = [[0.0; L]; 3];
            for k in 0..3 {
                for l in 0..L {
                    u[k][l] = th[k][l] - half * bg[k][l];
                    w[k][l] = th[k][l] - third * bg[k][l];
                }
            }
            for i in 0..3 {
                // From -0.0 as in `top`.
                let (mut a, mut mv, mut mp) = ([-0.0; L], [-0.0; L], [-0.0; L]);
                for k in 0..3 {
                    for l in 0..L {
                        a[l] += ra[k][i] * ba[k][l];
                        mv[l] += vt[k][i] * u[k][l];
                        mp[l] += pt[k][i] * w[k][l];
                    }
                }
                let pv = at(IV + i);
                put(
                    IV + i,
                    core::array::from_fn(|l| pv[l] + (mv[l] - half * a[l])),
                );
                if FROM == IP {
                    let pp = at(IP + i);
                    put(
                        IP + i,
                        core::array::from_fn(|l| pp[l] + h * pv[l] + (mp[l] - quarter * a[l])),
                    );
                }
            }
        }
        for i in 0..3 {
            let mut t = [-0.0; L];
            for k in 0..3 {
                for l in 0..L {
                    t[l] += tt[k][i] * th[k][l] + tg[k][i] * bg[k][l];
                }
            }
            put(ITH + i, t);
        }
    }

    /// `P ← F P Fᵀ + Q(Δt)` in place, exactly symmetric; `false`, with `P` unchanged, when a
    /// result would not be finite (or the results' sum would overflow: numbers near the float's
    /// range). `P` symmetric: the first nine rows of `F P` (`M`, 135
    /// numbers, each column of `P` through `F`'s blocks) are computed first; the bias columns
    /// of the result are `M`'s (`F`'s bias rows are identity rows), its bias block is `P`'s
    /// own, and its 9 x 9 block is `M Fᵀ`, the lower triangle only (column `j` is `F` through
    /// row `j` of `M`, from row `j`'s block down), mirrored.
    pub fn propagate(&self, p: &mut Cov, cfg: &EstimatorConfig) -> bool {
        // The flight controller's scalar FPU keeps a column in registers; a host's vector
        // units take two columns at once. The same bits either way (tested).
        self.propagate_by(p, cfg, !cfg!(target_arch = "arm"))
    }

    /// [`Blocks::propagate`], the products column by column or across columns (`across`).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // (i, j) and (j, i) together
    fn propagate_by(&self, p: &mut Cov, cfg: &EstimatorConfig, across: bool) -> bool {
        let (m, mut t) = if across {
            let m = self.first_rows_across_columns(p);
            let t = self.second_across_columns(&m);
            (m, t)
        } else {
            let m = self.first_rows_by_columns(p);
            let t = self.second_by_columns(&m);
            (m, t)
        };
        // Process noise (module doc of `propagate`, "Noise"), into the lower triangle.
        let h = self.h;
        let qa = cfg.accel_noise_density * cfg.accel_noise_density * h;
        let qg = cfg.gyro_noise_density * cfg.gyro_noise_density * h;
        for i in 0..3 {
            t[IP + i][IP + i] += qa * h * h * (1.0 / 3.0);
            t[IP + i][IV + i] += qa * h * 0.5;
            t[IV + i][IV + i] += qa;
            t[ITH + i][ITH + i] += qg;
        }
        // A finite sum has no infinite or NaN term (one addition a number); finite terms
        // overflow it only near the float's range, which is refused too. Four running sums,
        // added pairwise: short chains of additions, not one 99 long. Every lane is named (no
        // index computed in a loop), so a flight controller's `-Os` build keeps them in
        // registers: the bias columns of a row of `M` into lanes 0, 1, 2, 3, 0, 1, the rows of
        // the triangle into lane 2 or 3 by their parity.
        let mut acc: [Real; 4] = [-0.0; 4];
        for row in &m {
            let b = &row[IBG..];
            acc[0] += b[0];
            acc[1] += b[1];
            acc[2] += b[2];
            acc[3] += b[3];
            acc[0] += b[4];
            acc[1] += b[5];
        }
        let mut j = 0;
        while j < IBG {
            for i in j..IBG {
                acc[2] += t[j][i];
            }
            if j + 1 < IBG {
                for i in j + 1..IBG {
                    acc[3] += t[j + 1][i];
                }
            }
            j += 2;
        }
        if !((acc[0] + acc[1]) + (acc[2] + acc[3])).is_finite() {
            return false;
        }
        let d = &mut p.data.0;
        for c in IBG..N_ERR {
            for r in 0..IBG {
                d[c][r] = m[r][c];
                d[r][c] = m[r][c];
            }
        }
        for j in 0..IBG {
            for i in j..IBG {
                d[j][i] = t[j][i];
                d[i][j] = t[j][i];
            }
        }
        let qbg = cfg.gyro_bias_random_walk * cfg.gyro_bias_random_walk * h;
        let qba = cfg.accel_bias_random_walk * cfg.accel_bias_random_walk * h;
        for i in 0..3 {
            d[IBG + i][IBG + i] += qbg;
            d[IBA + i][IBA + i] += qba;
        }
        true
    }

    /// `F P Fᵀ + Q(Δt)` (a copy of `P` propagated in place, [`Blocks::propagate`]).
    pub fn propagated(&self, p: &Cov, cfg: &EstimatorConfig) -> Cov {
        let mut out = *p;
        self.propagate(&mut out, cfg);
        out
    }
}

#[cfg(test)]
mod tests;
