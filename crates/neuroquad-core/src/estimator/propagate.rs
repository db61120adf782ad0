//! One IMU interval: the nominal state's mid-point step, its exact first-order error Jacobian
//! `F`, and the discrete process noise `Q` from the data sheet densities (equations in the
//! module doc of [`crate::estimator`]).

use crate::real::{self, Real};

use super::config::EstimatorConfig;
use nalgebra::{Matrix3, SMatrix, UnitQuaternion, Vector3};

/// Number of error states: `[dp, dv, dtheta, dbg, dba]`, three each.
pub const N_ERR: usize = 15;
/// The error-state covariance.
pub type Cov = SMatrix<Real, N_ERR, N_ERR>;
/// Offset of the position error `dp` (inertial, m).
pub const IP: usize = 0;
/// Offset of the velocity error `dv` (inertial, m/s).
pub const IV: usize = 3;
/// Offset of the attitude error `dtheta` (local rotation vector, rad).
pub const ITH: usize = 6;
/// Offset of the gyro-bias error (rad/s).
pub const IBG: usize = 9;
/// Offset of the accelerometer-bias error (m/s^2).
pub const IBA: usize = 12;

/// The nominal (full) state the filter carries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nominal {
    /// Inertial position, m (z up).
    pub p: Vector3<Real>,
    /// Inertial velocity, m/s.
    pub v: Vector3<Real>,
    /// Attitude, body to inertial (`v_I = q v_B`); equals the 3-2-1 Euler rotation of
    /// [`crate::model::rotation_body_to_inertial`].
    pub q: UnitQuaternion<Real>,
    /// Gyro bias, rad/s.
    pub bg: Vector3<Real>,
    /// Accelerometer bias, m/s^2.
    pub ba: Vector3<Real>,
}

impl Default for Nominal {
    fn default() -> Self {
        Nominal {
            p: Vector3::zeros(),
            v: Vector3::zeros(),
            q: UnitQuaternion::identity(),
            bg: Vector3::zeros(),
            ba: Vector3::zeros(),
        }
    }
}

impl Nominal {
    /// True when every number is finite: the sixteen numbers' `v × 0` (0 for a finite `v`,
    /// NaN otherwise, as [`crate::math::all_finite`] tests) summed in four lanes, with no
    /// branch per vector (the horizon checks a state at every consumed interval and fix).
    pub fn is_finite(&self) -> bool {
        let (p, v, q, bg, ba) = (&self.p, &self.v, &self.q.coords, &self.bg, &self.ba);
        let n: [Real; 16] = [
            p.x, p.y, p.z, v.x, v.y, v.z, q.x, q.y, q.z, q.w, bg.x, bg.y, bg.z, ba.x, ba.y, ba.z,
        ];
        let mut s = [0.0 as Real; 4];
        for c in n.chunks_exact(4) {
            for k in 0..4 {
                s[k] += c[k] * 0.0;
            }
        }
        (s[0] + s[1]) + (s[2] + s[3]) == 0.0
    }

    /// `self ⊞ dx`: add an error-state vector (`q ← q ⊗ Exp(dtheta)`).
    pub fn inject(&self, dx: &SMatrix<Real, N_ERR, 1>) -> Nominal {
        let d = |i: usize| Vector3::new(dx[i], dx[i + 1], dx[i + 2]);
        Nominal {
            p: self.p + d(IP),
            v: self.v + d(IV),
            q: renormalise(self.q * UnitQuaternion::from_scaled_axis(d(ITH))),
            bg: self.bg + d(IBG),
            ba: self.ba + d(IBA),
        }
    }

    /// [`Nominal::inject`] with the rotation by its series
    /// ([`super::interval::exp_small`]: the same to rounding below 0.05 rad, the closed form
    /// above), for the horizon filter's corrections (a fraction of a degree).
    pub fn inject_small(&self, dx: &SMatrix<Real, N_ERR, 1>) -> Nominal {
        let d = |i: usize| Vector3::new(dx[i], dx[i + 1], dx[i + 2]);
        Nominal {
            p: self.p + d(IP),
            v: self.v + d(IV),
            q: renormalise(self.q * super::interval::exp_small(&d(ITH))),
            bg: self.bg + d(IBG),
            ba: self.ba + d(IBA),
        }
    }

    /// `other ⊟ self`: the error-state vector that takes `self` to `other`.
    pub fn difference(&self, other: &Nominal) -> SMatrix<Real, N_ERR, 1> {
        let mut dx = SMatrix::<Real, N_ERR, 1>::zeros();
        let dth = (self.q.inverse() * other.q).scaled_axis();
        for (off, d) in [
            (IP, other.p - self.p),
            (IV, other.v - self.v),
            (ITH, dth),
            (IBG, other.bg - self.bg),
            (IBA, other.ba - self.ba),
        ] {
            dx.fixed_view_mut::<3, 1>(off, 0).copy_from(&d);
        }
        dx
    }
}

/// One IMU sample: the instantaneous gyro and accelerometer readings at the sample's instant and
/// the time since the previous sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample {
    /// Angular rate in body axes, rad/s (true rate + bias + noise).
    pub gyro: Vector3<Real>,
    /// Specific force in body axes, m/s^2 (`R^T (a - g_I)`; level at rest: `[0, 0, +g]`).
    pub accel: Vector3<Real>,
    /// Time since the previous sample, s.
    pub dt: Real,
}

/// Renormalise a quaternion that drifted from unit length by rounding.
#[inline]
pub fn renormalise(q: UnitQuaternion<Real>) -> UnitQuaternion<Real> {
    UnitQuaternion::new_normalize(q.into_inner())
}

/// The right Jacobian of SO(3): `Exp(phi + d) ≈ Exp(phi) Exp(Jr(phi) d)`.
pub fn right_jacobian(phi: &Vector3<Real>) -> Matrix3<Real> {
    let a2 = phi.norm_squared();
    // In f32 the closed form's `1 - cos a` and `a - sin a` cancel to nothing below about 0.1
    // rad (`c1` wholly lost at 2.5e-4 rad, 1e-3 of itself at 0.01 rad): the longer series of
    // one fusion interval takes the angles of an IMU sample there.
    #[cfg(feature = "f32")]
    if a2 < 1e-2 {
        return super::interval::right_jacobian_small(phi);
    }
    let k = phi.cross_matrix();
    let (c1, c2) = if a2 < 1e-8 {
        // Series to O(a^2): the closed form loses all digits near zero (reached in f64 only:
        // f32 returns the longer series above for a^2 < 1e-2).
        (0.5 - a2 / 24.0, 1.0 / 6.0 - a2 / 120.0)
    } else {
        let a = real::sqrt(a2);
        let (s, c) = crate::math::sin_cos(a);
        ((1.0 - c) / a2, (a - s) / (a2 * a))
    };
    Matrix3::identity() - k * c1 + k * k * c2
}

/// The non-trivial blocks of the error-state transition `F` of one interval (module doc of
/// [`crate::estimator`], "Jacobian"): every other block is the identity or zero.
///
/// ```text
///       dp   dv   dθ        db_g        db_a
/// dp  [ I    hI   h²/2 A_θ  h²/2 A_g    h²/2 A_a ]
/// dv  [ 0    I    h A_θ     h A_g       h A_a    ]
/// dθ  [ 0    0    ΔRᵀ       −J_r h      0        ]
/// db  [ 0    0    0         I           0        ]   (both biases)
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// The interval `h`, s.
    pub h: Real,
    /// `A_θ = ∂δā/∂δθ₀`.
    pub a_th: Matrix3<Real>,
    /// `A_g = ∂δā/∂δb_g`.
    pub a_bg: Matrix3<Real>,
    /// `A_a = ∂δā/∂δb_a`.
    pub a_ba: Matrix3<Real>,
    /// `ΔRᵀ = ∂δθ₁/∂δθ₀`.
    pub th_th: Matrix3<Real>,
    /// `−J_r(ω̄h) h = ∂δθ₁/∂δb_g`.
    pub th_bg: Matrix3<Real>,
}

impl Transition {
    /// `F` as a dense 15 x 15 matrix.
    pub fn matrix(&self) -> Cov {
        let h = self.h;
        let hh = 0.5 * h * h;
        let mut f = Cov::identity();
        let i3 = Matrix3::identity();
        let mut put = |r: usize, c: usize, m: &Matrix3<Real>| {
            f.fixed_view_mut::<3, 3>(r, c).copy_from(m);
        };
        put(IP, IV, &(i3 * h));
        put(IP, ITH, &(self.a_th * hh));
        put(IP, IBG, &(self.a_bg * hh));
        put(IP, IBA, &(self.a_ba * hh));
        put(IV, ITH, &(self.a_th * h));
        put(IV, IBG, &(self.a_bg * h));
        put(IV, IBA, &(self.a_ba * h));
        put(ITH, ITH, &self.th_th);
        put(ITH, IBG, &self.th_bg);
        f
    }

    /// One column of `F X`, from the column `x` of `X` (`x(r)` its row `r`): the blocks' rows
    /// applied to its `dθ`, `db_g`, `db_a` entries.
    #[inline(always)]
    fn column(&self, x: impl Fn(usize) -> Real) -> [Real; N_ERR] {
        let (h, hh) = (self.h, 0.5 * self.h * self.h);
        // Column-major 3 x 3 blocks: `at[k][i]` is `A_θ(i, k)`.
        let (at, ag, aa) = (&self.a_th.data.0, &self.a_bg.data.0, &self.a_ba.data.0);
        let (tt, tg) = (&self.th_th.data.0, &self.th_bg.data.0);
        let th = [x(ITH), x(ITH + 1), x(ITH + 2)];
        let bg = [x(IBG), x(IBG + 1), x(IBG + 2)];
        let ba = [x(IBA), x(IBA + 1), x(IBA + 2)];
        // Row i of the position, velocity and attitude blocks; the column is built whole at
        // the end (a zeroed column first costs a call to clear it).
        let row = |i: usize| {
            let mut m = 0.0;
            let mut t = 0.0;
            for k in 0..3 {
                m += at[k][i] * th[k] + ag[k][i] * bg[k] + aa[k][i] * ba[k];
                t += tt[k][i] * th[k] + tg[k][i] * bg[k];
            }
            (x(IP + i) + h * x(IV + i) + hh * m, x(IV + i) + h * m, t)
        };
        let ((p0, v0, t0), (p1, v1, t1), (p2, v2, t2)) = (row(0), row(1), row(2));
        [
            p0, p1, p2, v0, v1, v2, t0, t1, t2, bg[0], bg[1], bg[2], ba[0], ba[1], ba[2],
        ]
    }

    /// `F P Fᵀ` from the blocks, as `F (F P)ᵀ` (`P` symmetric): about 1 300 multiplications
    /// instead of the 6 750 of two dense 15 x 15 products. The covariance propagation is most
    /// of the filter's cost (one per IMU interval and per interval replayed).
    pub fn sandwich(&self, p: &Cov) -> Cov {
        let mut out = Cov::zeros();
        self.sandwich_into(p, &mut out);
        out
    }

    /// [`Transition::sandwich`] written into `out` (every entry): no 15 x 15 matrix returned
    /// by value, whose copies are most of the stack a propagation needs on a flight
    /// controller. The bias columns of `F P Fᵀ` are those of `F P` (`F`'s bias rows are
    /// identity rows): they are written to `out` directly, and only the first nine columns of
    /// `F P` are kept aside (540 B in single precision) for the second product.
    pub fn sandwich_into(&self, p: &Cov, out: &mut Cov) {
        let pc = &p.data.0;
        let fp: [[Real; N_ERR]; IBG] = core::array::from_fn(|c| self.column(|r| pc[c][r]));
        let (front, back) = out.data.0.split_at_mut(IBG);
        for (o, col) in back.iter_mut().zip(&pc[IBG..]) {
            *o = self.column(|r| col[r]);
        }
        // Column c of (F P)ᵀ is row c of F P: its entries r < 9 kept aside, the others in
        // `back`.
        for (c, o) in front.iter_mut().enumerate() {
            *o = self.column(|r| if r < IBG { fp[r][c] } else { back[r - IBG][c] });
        }
    }
}

/// Advance `x` over one IMU interval from the previous sample `prev` to the current `cur`
/// (interval `cur.dt`) with the mid-point rule, and return the new nominal state with the
/// error-state transition `F = d(dx_1)/d(dx_0)` (dense; [`step_blocks`] gives its blocks).
pub fn step(x: &Nominal, prev: &ImuSample, cur: &ImuSample, gravity: Real) -> (Nominal, Cov) {
    let (next, t) = step_blocks(x, prev, cur, gravity);
    (next, t.matrix())
}

/// [`step`] with the transition as its blocks.
pub fn step_blocks(
    x: &Nominal,
    prev: &ImuSample,
    cur: &ImuSample,
    gravity: Real,
) -> (Nominal, Transition) {
    let h = cur.dt;
    let w = (prev.gyro + cur.gyro) * 0.5 - x.bg;
    let phi = w * h;
    let dq = UnitQuaternion::from_scaled_axis(phi);
    let r0 = x.q.to_rotation_matrix().into_inner();
    let dr = dq.to_rotation_matrix().into_inner();
    let r1 = r0 * dr;
    let f0 = prev.accel - x.ba;
    let f1 = cur.accel - x.ba;
    let g = Vector3::new(0.0, 0.0, -gravity);
    let a = (r0 * f0 + r1 * f1) * 0.5 + g;
    let next = Nominal {
        p: x.p + x.v * h + a * (0.5 * h * h),
        v: x.v + a * h,
        q: renormalise(x.q * dq),
        bg: x.bg,
        ba: x.ba,
    };

    // Jacobian blocks (module doc, "Jacobian").
    let jr_h = right_jacobian(&phi) * h;
    let th_th = dr.transpose();
    let r1f1 = r1 * f1.cross_matrix();
    let t = Transition {
        h,
        a_th: -(r0 * f0.cross_matrix() + r1f1 * th_th) * 0.5,
        a_bg: r1f1 * jr_h * 0.5,
        a_ba: -(r0 + r1) * 0.5,
        th_th,
        th_bg: -jr_h,
    };
    (next, t)
}

/// Add the discrete process noise of an interval `h` to `p` (module doc, "Noise").
pub fn add_process_noise(p: &mut Cov, h: Real, cfg: &EstimatorConfig) {
    let qa = cfg.accel_noise_density * cfg.accel_noise_density;
    let qg = cfg.gyro_noise_density * cfg.gyro_noise_density;
    let qbg = cfg.gyro_bias_random_walk * cfg.gyro_bias_random_walk;
    let qba = cfg.accel_bias_random_walk * cfg.accel_bias_random_walk;
    for i in 0..3 {
        p[(IP + i, IP + i)] += qa * h * h * h / 3.0;
        p[(IP + i, IV + i)] += qa * h * h / 2.0;
        p[(IV + i, IP + i)] += qa * h * h / 2.0;
        p[(IV + i, IV + i)] += qa * h;
        p[(ITH + i, ITH + i)] += qg * h;
        p[(IBG + i, IBG + i)] += qbg * h;
        p[(IBA + i, IBA + i)] += qba * h;
    }
}

/// `(P + Pᵀ) / 2`, in place.
pub fn symmetrise(p: &mut Cov) {
    symmetrise_finite(p);
}

/// [`symmetrise`], and whether every entry is then finite (one pass over `P` for both: `v * 0`
/// is 0 for a finite `v` and NaN otherwise, so their sum is 0 exactly when all are finite).
#[allow(clippy::needless_range_loop)] // (i, j) and (j, i) together
pub fn symmetrise_finite(p: &mut Cov) -> bool {
    let d = &mut p.data.0;
    let mut acc: Real = 0.0;
    for i in 0..N_ERR {
        acc += d[i][i] * 0.0;
        for j in (i + 1)..N_ERR {
            // (i, j) is column j, row i.
            let m = 0.5 * (d[j][i] + d[i][j]);
            d[j][i] = m;
            d[i][j] = m;
            acc += m * 0.0;
        }
    }
    acc == 0.0
}

/// Whether `F P Fᵀ + Q(h)` is finite for sure, before computing it: every entry is at most
/// `r² Σ|P| + Σ Q`, `r` a bound on the absolute row sums of `F` (the identity, `h I`, and the
/// blocks with their factors), the symmetrisation keeps the bound, and a factor 4 covers the
/// rounding. Any non-finite input makes the bound non-finite. For writing the result over a
/// covariance that must survive a failure.
pub fn propagation_stays_finite(p: &Cov, f: &Transition, cfg: &EstimatorConfig) -> bool {
    let s = |m: &[Real]| m.iter().fold(0.0, |a: Real, v| a + v.abs());
    let h = f.h.abs();
    let a = s(f.a_th.as_slice()) + s(f.a_bg.as_slice()) + s(f.a_ba.as_slice());
    let r = 1.0 + h + (0.5 * h * h + h) * a + s(f.th_th.as_slice()) + s(f.th_bg.as_slice());
    let q = cfg.accel_noise_density * cfg.accel_noise_density * (h + h * h + h * h * h)
        + (cfg.gyro_noise_density * cfg.gyro_noise_density
            + cfg.gyro_bias_random_walk * cfg.gyro_bias_random_walk
            + cfg.accel_bias_random_walk * cfg.accel_bias_random_walk)
            * h;
    ((r * r * s(p.as_slice()) + q) * 4.0).is_finite()
}

/// `P ← F P Fᵀ + Q(h)`, symmetrised (`F` from its blocks, [`Transition::sandwich`]), written
/// into `out` (every entry): no 15 x 15 matrix returned by value, whose copies are most of the
/// stack a propagation needs on a flight controller. Returns whether every entry of `out` is
/// finite.
pub fn propagate_covariance_into(
    p: &Cov,
    f: &Transition,
    cfg: &EstimatorConfig,
    out: &mut Cov,
) -> bool {
    f.sandwich_into(p, out);
    add_process_noise(out, f.h, cfg);
    symmetrise_finite(out)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    /// The lanes' test against the general form, each number of the state made infinite or NaN
    /// in turn.
    #[test]
    fn is_finite_is_every_part_finite() {
        let x = Nominal {
            p: Vector3::new(1.0, -2.0, 3.0),
            v: Vector3::new(-0.5, 0.25, 4.0),
            q: UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3),
            bg: Vector3::new(1e-3, -2e-3, 3e-3),
            ba: Vector3::new(-0.1, 0.2, -0.3),
        };
        let general = |x: &Nominal| {
            crate::math::all_finite(x.p.as_slice())
                && crate::math::all_finite(x.v.as_slice())
                && crate::math::all_finite(x.q.coords.as_slice())
                && crate::math::all_finite(x.bg.as_slice())
                && crate::math::all_finite(x.ba.as_slice())
        };
        assert!(x.is_finite() && general(&x));
        for i in 0..16 {
            for bad in [Real::INFINITY, Real::NEG_INFINITY, Real::NAN, Real::MAX] {
                let mut y = x;
                let mut q = y.q.into_inner();
                match i {
                    0..=2 => y.p[i] = bad,
                    3..=5 => y.v[i - 3] = bad,
                    6..=9 => q.coords[i - 6] = bad,
                    10..=12 => y.bg[i - 10] = bad,
                    _ => y.ba[i - 13] = bad,
                }
                y.q = UnitQuaternion::new_unchecked(q);
                assert_eq!(y.is_finite(), general(&y), "number {i} = {bad}");
                assert_eq!(y.is_finite(), bad.is_finite(), "number {i} = {bad}");
            }
        }
    }

    fn sample(g: [Real; 3], a: [Real; 3], dt: Real) -> ImuSample {
        ImuSample {
            gyro: Vector3::from(g),
            accel: Vector3::from(a),
            dt,
        }
    }

    fn state() -> Nominal {
        Nominal {
            p: Vector3::new(0.3, -0.2, 1.1),
            v: Vector3::new(0.7, -0.4, 0.2),
            q: UnitQuaternion::from_euler_angles(0.3, -0.2, 1.4),
            bg: Vector3::new(0.01, -0.02, 0.03),
            ba: Vector3::new(0.1, 0.05, -0.2),
        }
    }

    #[test]
    fn jacobian_matches_central_finite_differences() {
        // A large interval and fast rotation so that every block is far from identity.
        let prev = sample([0.9, -1.3, 2.0], [1.5, -2.0, 10.3], 0.05);
        let cur = sample([1.4, -0.6, 2.6], [0.5, 1.2, 9.1], 0.05);
        let x = state();
        let (x1, f) = step(&x, &prev, &cur, 10.0);
        // In f32 the step is near the cube root of its epsilon (truncation and rounding balanced).
        let eps = if cfg!(feature = "f32") { 4e-3 } else { 1e-6 };
        let mut worst: Real = 0.0;
        for j in 0..N_ERR {
            let mut d = SMatrix::<Real, N_ERR, 1>::zeros();
            d[j] = eps;
            let (xp, _) = step(&x.inject(&d), &prev, &cur, 10.0);
            let (xm, _) = step(&x.inject(&(-d)), &prev, &cur, 10.0);
            let col = (x1.difference(&xp) - x1.difference(&xm)) / (2.0 * eps);
            let err = (col - f.column(j)).abs().max();
            worst = worst.max(err);
        }
        // Central differences are accurate to O(eps^2) plus rounding / eps: 1.0e-10 measured,
        // against entries of order 0.1-1 (dropping J_r alone would leave 4e-3).
        std::println!("largest Jacobian error {worst:e}");
        // f32: 1.6e-5 measured, the differences' rounding (ulp / eps = 3e-5, 250 ulps).
        assert!(
            worst < crate::real::ulps(1e-9, 400.0),
            "largest Jacobian error {worst:e}"
        );
    }

    #[test]
    fn the_block_sandwich_equals_the_dense_product_to_rounding() {
        let prev = sample([0.9, -1.3, 2.0], [1.5, -2.0, 10.3], 0.05);
        let cur = sample([1.4, -0.6, 2.6], [0.5, 1.2, 9.1], 0.05);
        let (_, t) = step_blocks(&state(), &prev, &cur, 10.0);
        // A full SPD covariance with every block coupled: L Lᵀ of a dense lower triangle.
        let l = Cov::from_fn(|i, j| {
            if j <= i {
                1.0 + ((i * 7 + j * 3) % 5) as Real * 0.3
            } else {
                0.0
            }
        });
        let p = l * l.transpose();
        let f = t.matrix();
        let dense = f * p * f.transpose();
        let blocks = t.sandwich(&p);
        let err = (dense - blocks).abs().max() / dense.abs().max();
        std::println!("relative difference {err:e}");
        // Two products of 15-term sums, ordered differently: f32 1.4e-7 (1.2 ulps) measured.
        assert!(
            err < crate::real::ulps(1e-14, 6.0),
            "relative difference {err:e}"
        );
    }

    #[test]
    fn right_jacobian_series_and_closed_form_agree_at_the_switch() {
        let a = Vector3::new(6e-5, -5e-5, 4e-5); // |a|^2 = 7.7e-9, below the switch
        let b = a * 1.2; // above it
        let ja = right_jacobian(&a);
        let jb = right_jacobian(&b);
        // The two are evaluated at nearby points: their difference is the derivative's size.
        assert!((ja - jb).abs().max() < 1e-4);
        // And the defining property, Exp(phi + d) = Exp(phi) Exp(Jr d), to second order in d:
        // in f64 with `d` of 1e-6 (3.3e-13 measured). In f32 that `d` is 17-130 ulps of `phi`'s
        // entries, its second-order residue far below the rounding of `phi + d`: there `d` is
        // about 1e-3 and the bound |d|² (1.5e-6; f32 6.1e-8 measured, at its rounding), which
        // dropping J_r fails (about |phi||d|/2: 4.0e-4 measured).
        let phi = Vector3::new(0.4, -0.7, 0.2);
        let (d, bound) = if cfg!(feature = "f32") {
            let d = Vector3::new(0.5e-3, 1e-3, -0.5e-3);
            (d, d.norm_squared())
        } else {
            (Vector3::new(1e-6, 2e-6, -1e-6), 1e-11)
        };
        let lhs = UnitQuaternion::from_scaled_axis(phi + d);
        let rhs = UnitQuaternion::from_scaled_axis(phi)
            * UnitQuaternion::from_scaled_axis(right_jacobian(&phi) * d);
        let residue = (lhs.inverse() * rhs).angle();
        assert!(residue < bound, "{residue:e}");
    }

    #[test]
    fn the_small_angle_injection_is_the_injection() {
        let x = state();
        for scale in [1e-6, 1e-3, 0.04, 0.3] {
            let dx = SMatrix::<Real, N_ERR, 1>::from_fn(|i, _| scale * (0.3 - 0.07 * i as Real));
            let (a, b) = (x.inject(&dx), x.inject_small(&dx));
            // f32: 1.5e-8 measured (an ulp of the 0.2 rad attitude, at 1e-6), 0 above.
            let e = a.difference(&b).abs().max();
            assert!(e < crate::real::ulps(1e-15, 0.5), "{scale}: {e:e}");
        }
    }

    #[test]
    fn level_vehicle_at_rest_stays_at_rest() {
        // An accelerometer at rest reads +g on b3 in this z-up convention.
        let s = sample([0.0; 3], [0.0, 0.0, 10.0], 0.002);
        let x = Nominal::default();
        let (x1, _) = step(&x, &s, &s, 10.0);
        assert!(x1.p.norm() < 1e-15 && x1.v.norm() < 1e-15);
        assert!(x1.q.angle() < 1e-15);
    }

    #[test]
    fn process_noise_has_the_integrated_white_noise_blocks() {
        let cfg = EstimatorConfig::default();
        let mut p = Cov::zeros();
        let h = 0.004;
        add_process_noise(&mut p, h, &cfg);
        let qa = cfg.accel_noise_density.powi(2);
        assert!((p[(IV, IV)] - qa * h).abs() < 1e-24);
        assert!((p[(IP, IV)] - qa * h * h / 2.0).abs() < 1e-26);
        assert!((p[(ITH + 2, ITH + 2)] - cfg.gyro_noise_density.powi(2) * h).abs() < 1e-24);
        // The (p, v) block is a covariance: determinant qa^2 h^4 / 12 > 0.
        let det = p[(IP, IP)] * p[(IV, IV)] - p[(IP, IV)] * p[(IV, IP)];
        assert!(det > 0.0);
    }
}
