//! The EKF update arithmetic both filters share: the innovation and its gate, the gain, the
//! posterior covariance in Joseph form or as the standard form's downdate, the error-state
//! injection and the reset (module doc of [`crate::estimator`], "Updates").

use crate::real::{self, Real};

use super::Form;
use crate::estimator::config::EstimatorConfig;
use crate::estimator::propagate::{symmetrise, Cov, Nominal, ITH, N_ERR};
use crate::estimator::EstimatorError;
use nalgebra::{Matrix3, SMatrix, Vector3};

/// `P ← P − Wᵀ W` in place, the lower triangle computed (by blocks of three columns, from
/// the block's first row down) and mirrored: exactly symmetric, about 60 % of the products
/// of the whole.
pub(super) fn downdate_symmetric<const M: usize>(p: &mut Cov, w: &[[Real; N_ERR]; M]) {
    downdate_block::<0, M>(p, w);
    downdate_block::<3, M>(p, w);
    downdate_block::<6, M>(p, w);
    downdate_block::<9, M>(p, w);
    downdate_block::<12, M>(p, w);
    mirror_lower(p);
}

/// Columns `S..S + 3` of [`downdate_symmetric`], rows `S..`: two rows of `W` at a time down
/// each column (a fixed-length loop, which the host vectorises; each number loaded and stored
/// once a pair, the products subtracted in row order of `W`), in plain index loops (what a
/// flight controller's `-Os` build keeps tight).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // w[i][r] and w[i][c] together
fn downdate_block<const S: usize, const M: usize>(p: &mut Cov, w: &[[Real; N_ERR]; M]) {
    let d = &mut p.data.0;
    for c in S..S + 3 {
        let mut i = 0;
        while i + 1 < M {
            let (k0, k1) = (w[i][c], w[i + 1][c]);
            for r in S..N_ERR {
                d[c][r] = (d[c][r] - w[i][r] * k0) - w[i + 1][r] * k1;
            }
            i += 2;
        }
        if i < M {
            let k = w[i][c];
            for r in S..N_ERR {
                d[c][r] -= w[i][r] * k;
            }
        }
    }
}

/// Copy the lower triangle of `p` over its upper.
#[allow(clippy::needless_range_loop)] // (r, c) and (c, r) together
fn mirror_lower(p: &mut Cov) {
    let d = &mut p.data.0;
    for c in 0..N_ERR {
        for r in (c + 1)..N_ERR {
            d[r][c] = d[c][r];
        }
    }
}

/// The Cholesky factor `L` (lower, `l[i][j]`) of the symmetric `M x M` matrix whose lower
/// triangle is `s` (`s[i][j]`, `j <= i`; the upper is not read), with the reciprocals of its
/// diagonal (the substitutions multiply); `None` unless every pivot is positive and finite.
/// The general form of [`cholesky6`] (which the updates use), kept as its reference.
#[cfg(test)]
#[allow(clippy::needless_range_loop)] // plain index loops: what an `-Os` build keeps tight
pub(super) fn cholesky<const M: usize>(s: &[[Real; M]; M]) -> Option<([[Real; M]; M], [Real; M])> {
    let mut l = [[0.0 as Real; M]; M];
    let mut inv = [0.0 as Real; M];
    for j in 0..M {
        let mut d = s[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let ljj = real::sqrt(d);
        l[j][j] = ljj;
        inv[j] = 1.0 / ljj;
        for i in (j + 1)..M {
            let mut v = s[i][j];
            for k in 0..j {
                v -= l[i][k] * l[j][k];
            }
            l[i][j] = v * inv[j];
        }
    }
    Some((l, inv))
}

/// `a − Σ_{k<J} x[k] y[k]`, the products subtracted in order of `k` (a fixed length: unrolled).
#[inline(always)]
fn less_products<const J: usize, const M: usize>(a: Real, x: &[Real; M], y: &[Real; M]) -> Real {
    let mut v = a;
    for k in 0..J {
        v -= x[k] * y[k];
    }
    v
}

/// The Cholesky factor of a 6 x 6 matrix as the general form (`cholesky`, test-only) computes
/// it, unrolled (every loop of a fixed length: no bounds computed at run time), each number by
/// the same operations in the same order: the same bits (tested).
#[inline(always)]
#[allow(clippy::reversed_empty_ranges)] // the last column has no rows below its pivot
pub(super) fn cholesky6(s: &[[Real; 6]; 6]) -> Option<([[Real; 6]; 6], [Real; 6])> {
    let mut l = [[0.0 as Real; 6]; 6];
    let mut inv = [0.0 as Real; 6];
    macro_rules! column {
        ($j:literal) => {{
            let d = less_products::<$j, 6>(s[$j][$j], &l[$j], &l[$j]);
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let ljj = real::sqrt(d);
            l[$j][$j] = ljj;
            inv[$j] = 1.0 / ljj;
            for i in ($j + 1)..6 {
                l[i][$j] = less_products::<$j, 6>(s[i][$j], &l[i], &l[$j]) * inv[$j];
            }
        }};
    }
    column!(0);
    column!(1);
    column!(2);
    column!(3);
    column!(4);
    column!(5);
    Some((l, inv))
}

/// `z ← L⁻¹ z` (forward substitution) for a lower factor `L` and its diagonal's reciprocals
/// (as [`cholesky6`] returns them).
#[allow(clippy::needless_range_loop)] // l[i][j] and z[j] together
pub(super) fn forward<const M: usize>(l: &[[Real; M]; M], inv: &[Real; M], z: &mut [Real; M]) {
    for i in 0..M {
        let mut v = z[i];
        for j in 0..i {
            v -= l[i][j] * z[j];
        }
        z[i] = v * inv[i];
    }
}

/// `W ← L⁻¹ W` (forward substitution on the `M x 15` matrix `W`, held by its rows): each row
/// less its multiples of the rows above, then scaled (whole rows: fixed-length loops the host
/// vectorises).
pub(super) fn forward_rows<const M: usize>(
    l: &[[Real; M]; M],
    inv: &[Real; M],
    w: &mut [[Real; N_ERR]; M],
) {
    // The host keeps the row being computed in registers through its subtractions (a local);
    // the flight controller's `-Os` build works on it in place. The same bits either way
    // (tested).
    forward_rows_by(l, inv, w, !cfg!(target_arch = "arm"));
}

/// [`forward_rows`], the row computed in a local (`local`) or in place: each number by the
/// same operations in the same order.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // l[i][j] and the rows of w together
pub(super) fn forward_rows_by<const M: usize>(
    l: &[[Real; M]; M],
    inv: &[Real; M],
    w: &mut [[Real; N_ERR]; M],
    local: bool,
) {
    for i in 0..M {
        if local {
            let mut row = w[i];
            for j in 0..i {
                let (k, u) = (l[i][j], &w[j]);
                for c in 0..N_ERR {
                    row[c] -= k * u[c];
                }
            }
            let k = inv[i];
            for v in row.iter_mut() {
                *v *= k;
            }
            w[i] = row;
        } else {
            let (done, rest) = w.split_at_mut(i);
            let row = &mut rest[0];
            for j in 0..i {
                let (k, u) = (l[i][j], &done[j]);
                for c in 0..N_ERR {
                    row[c] -= k * u[c];
                }
            }
            let k = inv[i];
            for v in row.iter_mut() {
                *v *= k;
            }
        }
    }
}

/// The update of [`kalman`] with the posterior covariance in `form`.
pub(super) fn kalman_in(
    x: &mut Nominal,
    p: &mut Cov,
    r: &Vector3<Real>,
    h: &SMatrix<Real, 3, N_ERR>,
    var: &Vector3<Real>,
    cfg: &EstimatorConfig,
    form: Form,
) -> Result<Real, EstimatorError> {
    match form {
        Form::Joseph => kalman(x, p, r, h, var, cfg),
        Form::Standard => kalman_standard(x, p, r, h, var, cfg),
    }
}

/// The update of [`kalman`] with the posterior covariance in the standard form. Not inlined:
/// its frame and the Joseph form's do not add up in their caller's.
#[inline(never)]
fn kalman_standard(
    x: &mut Nominal,
    p: &mut Cov,
    r: &Vector3<Real>,
    h: &SMatrix<Real, 3, N_ERR>,
    var: &Vector3<Real>,
    cfg: &EstimatorConfig,
) -> Result<Real, EstimatorError> {
    let (ph, chol, s_inv_r, nis) = innovation(p, r, h, var, cfg)?;
    let dx = ph * s_inv_r;
    // W = L⁻¹ (P Hᵀ)ᵀ, so K S Kᵀ = P Hᵀ S⁻¹ H P = Wᵀ W (forward substitution, L 3 x 3).
    let l = chol.l();
    let mut lower = [[0.0 as Real; 3]; 3];
    let mut inv = [0.0 as Real; 3];
    for i in 0..3 {
        for j in 0..=i {
            lower[i][j] = l[(i, j)];
        }
        inv[i] = 1.0 / l[(i, i)];
    }
    let mut w: [[Real; N_ERR]; 3] = ph.data.0;
    forward_rows(&lower, &inv, &mut w);
    let xn = x.inject(&dx);
    if !xn.is_finite() || !crate::math::all_finite(w.as_flattened()) {
        return Err(EstimatorError::Numerical("update result"));
    }
    // From here on nothing can fail: `P` is written in place.
    downdate_symmetric(p, &w);
    reset_symmetric(p, &Vector3::new(dx[ITH], dx[ITH + 1], dx[ITH + 2]));
    floor_variances(p, cfg);
    *x = xn;
    Ok(nis)
}

/// The EKF update with residual `r`, Jacobian `h` and diagonal noise `var`, in Joseph form, then
/// the error-state injection and reset. Returns the NIS; on any failure `(x, p)` are unchanged.
///
/// `P` is rewritten in place (no second 15 x 15 on the stack): before the first write, a bound
/// on every number the Joseph form, the reset and the symmetrisation produce
/// ([`stays_finite`]) proves the result finite, so "unchanged on failure" holds without a copy.
pub(super) fn kalman(
    x: &mut Nominal,
    p: &mut Cov,
    r: &Vector3<Real>,
    h: &SMatrix<Real, 3, N_ERR>,
    var: &Vector3<Real>,
    cfg: &EstimatorConfig,
) -> Result<Real, EstimatorError> {
    let (ph, chol, _, nis) = innovation(p, r, h, var, cfg)?;
    // K = P Hᵀ S⁻¹ (S symmetric, so Kᵀ = S⁻¹ H P), row by row: the same solves as on the
    // 3 x 15 `H P` at once, without its two transposed copies on the stack.
    let mut k = SMatrix::<Real, N_ERR, 3>::zeros();
    for i in 0..N_ERR {
        let row = chol.solve(&Vector3::new(ph[(i, 0)], ph[(i, 1)], ph[(i, 2)]));
        (k[(i, 0)], k[(i, 1)], k[(i, 2)]) = (row[0], row[1], row[2]);
    }
    let dx = k * r;
    let dth = Vector3::new(dx[ITH], dx[ITH + 1], dx[ITH + 2]);
    let xn = x.inject(&dx);
    if !xn.is_finite() || !stays_finite(p, &ph, &k, h, var, &dth) {
        return Err(EstimatorError::Numerical("update result"));
    }
    // From here on nothing can fail.
    joseph_in_place(p, &ph, &k, h, var);
    reset_jacobian(p, &dth);
    symmetrise(p);
    floor_variances(p, cfg);
    *x = xn;
    Ok(nis)
}

/// Sum of the magnitudes (NaN or infinite if any entry is).
fn sum_abs(v: &[Real]) -> Real {
    v.iter().fold(0.0, |s, e| s + e.abs())
}

/// Whether the Joseph form of `P`, its reset by `dθ` and the symmetrisation stay finite: each
/// entry of `A = P − K PHᵀ` is at most `Σ|P| + Σ|K| Σ|PH|`, of `A Hᵀ` at most `Σ|H|` times
/// that, of the Joseph form at most `|A| + (Σ|K| Σvar + |AH|) Σ|K|`, and the reset multiplies by
/// at most `(1 + ½ Σ|dθ|)²` (the absolute row sums of `G`); averaging keeps the bound. A
/// factor 4 covers the rounding of the few dozen operations behind each number. Any
/// non-finite input makes the bound non-finite.
fn stays_finite(
    p: &Cov,
    ph: &SMatrix<Real, N_ERR, 3>,
    k: &SMatrix<Real, N_ERR, 3>,
    h: &SMatrix<Real, 3, N_ERR>,
    var: &Vector3<Real>,
    dth: &Vector3<Real>,
) -> bool {
    let ks = sum_abs(k.as_slice());
    let a = sum_abs(p.as_slice()) + ks * sum_abs(ph.as_slice());
    let ah = sum_abs(h.as_slice()) * a;
    let joseph = a + (ks * sum_abs(var.as_slice()) + ah) * ks;
    let g = 1.0 + 0.5 * sum_abs(dth.as_slice());
    (joseph * g * g * 4.0).is_finite()
}

/// The innovation of a 3-D update: `P Hᵀ`, the Cholesky factor of `S = H P Hᵀ + R`, `S⁻¹ r`
/// and the NIS `rᵀ S⁻¹ r`, refused when not finite or beyond the gate. Shared by both forms.
// Inlined (with `times_ht`): its 15 x 3 result is built in the caller's frame rather than
// returned through two more (the deepest stack of an update on a flight controller).
#[allow(clippy::type_complexity)]
#[inline(always)]
pub(super) fn innovation(
    p: &Cov,
    r: &Vector3<Real>,
    h: &SMatrix<Real, 3, N_ERR>,
    var: &Vector3<Real>,
    cfg: &EstimatorConfig,
) -> Result<
    (
        SMatrix<Real, N_ERR, 3>,
        nalgebra::Cholesky<Real, nalgebra::Const<3>>,
        Vector3<Real>,
        Real,
    ),
    EstimatorError,
> {
    let ph = times_ht(p, h); // 15 x 3
    let s = h * ph + Matrix3::from_diagonal(var);
    let chol = s
        .cholesky()
        .ok_or(EstimatorError::Numerical("innovation covariance"))?;
    let s_inv_r = chol.solve(r);
    let nis = r.dot(&s_inv_r);
    if !nis.is_finite() {
        return Err(EstimatorError::Numerical("innovation"));
    }
    if nis > cfg.innovation_gate {
        return Err(EstimatorError::Gated {
            nis,
            gate: cfg.innovation_gate,
        });
    }
    Ok((ph, chol, s_inv_r, nis))
}

/// Raise every variance of `p` below the configured floor to it.
pub(super) fn floor_variances(p: &mut Cov, cfg: &EstimatorConfig) {
    for i in 0..N_ERR {
        if p[(i, i)] < cfg.variance_floor {
            p[(i, i)] = cfg.variance_floor;
        }
    }
}

/// `P Hᵀ` (15 x 3) for a 3 x 15 `H` that is mostly zeros (its columns outside one or two
/// blocks are skipped).
#[inline(always)]
pub(super) fn times_ht(p: &Cov, h: &SMatrix<Real, 3, N_ERR>) -> SMatrix<Real, N_ERR, 3> {
    let mut out = SMatrix::<Real, N_ERR, 3>::zeros();
    let o = &mut out.data.0;
    for (col, hc) in p.data.0.iter().zip(h.data.0.iter()) {
        for i in 0..3 {
            if hc[i] != 0.0 {
                for (v, x) in o[i].iter_mut().zip(col.iter()) {
                    *v += x * hc[i];
                }
            }
        }
    }
    out
}

/// The Joseph form `(I − KH) P (I − KH)ᵀ + K R Kᵀ` for a rank-3 `H`, with `R = diag(var)`
/// and `PH = P Hᵀ`, in place: `A = (I − KH) P = P − K PHᵀ` (`P` symmetric) over `P`, then
/// `A (I − KH)ᵀ = A − (A Hᵀ) Kᵀ` over `A`: the same products as the dense form, about 2 700
/// multiplications instead of 7 400, in loops over the storage.
pub(super) fn joseph_in_place(
    p: &mut Cov,
    ph: &SMatrix<Real, N_ERR, 3>,
    k: &SMatrix<Real, N_ERR, 3>,
    h: &SMatrix<Real, 3, N_ERR>,
    var: &Vector3<Real>,
) {
    let (phd, kd) = (&ph.data.0, &k.data.0);
    // A = P − K (P Hᵀ)ᵀ: a[c][r] = p[c][r] − Σ_i k[i][r] ph[i][c]
    for (c, col) in p.data.0.iter_mut().enumerate() {
        let pc = [phd[0][c], phd[1][c], phd[2][c]];
        for (r, v) in col.iter_mut().enumerate() {
            *v -= kd[0][r] * pc[0] + kd[1][r] * pc[1] + kd[2][r] * pc[2];
        }
    }
    let ah = times_ht(p, h);
    let ahd = &ah.data.0;
    // A − (A Hᵀ) Kᵀ + K R Kᵀ: out[c][r] = a[c][r] + Σ_i (k[i][r] var_i − ah[i][r]) k[i][c]
    for (c, col) in p.data.0.iter_mut().enumerate() {
        let kc = [kd[0][c], kd[1][c], kd[2][c]];
        for (r, v) in col.iter_mut().enumerate() {
            *v += (kd[0][r] * var[0] - ahd[0][r]) * kc[0]
                + (kd[1][r] * var[1] - ahd[1][r]) * kc[1]
                + (kd[2][r] * var[2] - ahd[2][r]) * kc[2];
        }
    }
}

/// `P ← G P Gᵀ` with `G = I` except `G_θθ = I − [dθ/2]×`: the error after injecting `dθ` is
/// expressed about the new nominal attitude (Solà 2017, section 7.2).
pub(super) fn reset_jacobian(p: &mut Cov, dth: &Vector3<Real>) {
    let g = Matrix3::identity() - (dth * 0.5).cross_matrix();
    // Column-major: `gd[k][i]` is `G(i, k)`. In place, three numbers at a time, with the sums
    // in the order of the matrix products `G P_θ·` and `P_·θ Gᵀ` (the same bits).
    let gd = &g.data.0;
    let d = &mut p.data.0;
    for col in d.iter_mut() {
        let t = [col[ITH], col[ITH + 1], col[ITH + 2]];
        for i in 0..3 {
            col[ITH + i] = gd[0][i] * t[0] + gd[1][i] * t[1] + gd[2][i] * t[2];
        }
    }
    for r in 0..N_ERR {
        let t = [d[ITH][r], d[ITH + 1][r], d[ITH + 2][r]];
        for (j, col) in d[ITH..ITH + 3].iter_mut().enumerate() {
            col[r] = t[0] * gd[0][j] + t[1] * gd[1][j] + t[2] * gd[2][j];
        }
    }
}

/// [`reset_jacobian`] computing one triangle of the attitude block and mirroring every entry it
/// writes: exactly symmetric, the standard form's (a symmetric `P` stays symmetric through its
/// update).
#[allow(clippy::needless_range_loop)] // (i, j) and (j, i) together
pub(super) fn reset_symmetric(p: &mut Cov, dth: &Vector3<Real>) {
    let g = Matrix3::identity() - (dth * 0.5).cross_matrix();
    // Column-major: `gd[k][i]` is `G(i, k)`.
    let gd = &g.data.0;
    let d = &mut p.data.0;
    for c in 0..N_ERR {
        if (ITH..ITH + 3).contains(&c) {
            continue;
        }
        let t = [d[c][ITH], d[c][ITH + 1], d[c][ITH + 2]];
        // `G`'s diagonal is exactly 1: its products are the numbers themselves.
        let v = [
            t[0] + gd[1][0] * t[1] + gd[2][0] * t[2],
            gd[0][1] * t[0] + t[1] + gd[2][1] * t[2],
            gd[0][2] * t[0] + gd[1][2] * t[1] + t[2],
        ];
        for i in 0..3 {
            d[c][ITH + i] = v[i];
            d[ITH + i][c] = v[i];
        }
    }
    // G B Gᵀ of the attitude block B: the columns of G B, then its lower triangle.
    let mut gb = [[0.0 as Real; 3]; 3];
    for k in 0..3 {
        let t = [d[ITH + k][ITH], d[ITH + k][ITH + 1], d[ITH + k][ITH + 2]];
        for i in 0..3 {
            gb[k][i] = gd[0][i] * t[0] + gd[1][i] * t[1] + gd[2][i] * t[2];
        }
    }
    for j in 0..3 {
        for i in j..3 {
            let v = gb[0][i] * gd[0][j] + gb[1][i] * gd[1][j] + gb[2][i] * gd[2][j];
            d[ITH + j][ITH + i] = v;
            d[ITH + i][ITH + j] = v;
        }
    }
}
