//! A mocap frame's position and attitude as one 6-D update in the standard form (the horizon
//! filter's, without a gate): both residuals about the same prior, one 6 x 6 Cholesky, one
//! rank-6 downdate, one reset.

use crate::real::Real;

use super::kalman::{
    cholesky6, downdate_symmetric, floor_variances, forward, forward_rows, reset_symmetric,
};
use super::{rotation_over, PendingAttitude, PendingPosition};
use crate::estimator::config::EstimatorConfig;
use crate::estimator::interval::log_small;
use crate::estimator::propagate::{Cov, ImuSample, Nominal, IP, ITH, IV, N_ERR};
use crate::estimator::EstimatorError;
use nalgebra::{SMatrix, UnitQuaternion, Vector3};

/// A mocap frame's position and attitude fused as one 6-D update in the standard form (both
/// residuals about the same prior, one 6 x 6 Cholesky, one rank-6 downdate, one reset): the
/// sequential updates' posterior to first order in the correction, for about half their cost.
/// Without a gate only (a gate judges each 3-D fix: the sequential path).
///
/// `H` selects: its position rows are `[I, τI, 0, 0, 0]` and its attitude rows `[0, 0, ΔRᵀ, 0,
/// 0]`, so `P Hᵀ` is six columns of `P` (the position ones plus `τ` times the velocity ones;
/// the attitude ones turned only when `ΔR` is not the identity) and `H P Hᵀ` the rows of those
/// columns at the same indices; `W = L⁻¹ (P Hᵀ)ᵀ` is written over `P Hᵀ`, and the downdate
/// `P − Wᵀ W` computes one triangle.
#[allow(clippy::needless_range_loop)] // rows and columns of W, S and L together
pub(crate) fn fuse_pose_standard(
    x: &mut Nominal,
    p: &mut Cov,
    pos: &PendingPosition,
    att: &PendingAttitude,
    next: Option<&ImuSample>,
    cfg: &EstimatorConfig,
) -> Result<(), EstimatorError> {
    let a = match next {
        Some(s) => x.q * (s.accel - x.ba) + Vector3::new(0.0, 0.0, -cfg.gravity),
        None => Vector3::zeros(),
    };
    let tau = pos.tau;
    let r_p = pos.z - (x.p + x.v * tau + a * (0.5 * tau * tau));
    let dq = rotation_over(x, next, att.tau);
    // The residual rotation by its series (a fix is mrad from the prior; the closed form above
    // 0.1 rad).
    let r_q = log_small(&((x.q * dq).inverse() * att.q));
    let turned = dq != UnitQuaternion::identity();
    let hth = dq.to_rotation_matrix().into_inner().transpose();
    // `hd[c][k]` is `ΔRᵀ(k, c)`.
    let hd = &hth.data.0;
    // P Hᵀ by its six columns (the rows of H P: P symmetric).
    let pc = &p.data.0;
    let mut w = [[0.0 as Real; N_ERR]; 6];
    let mut s = [[0.0 as Real; 6]; 6];
    if tau == 0.0 && !turned {
        // A fix on the interval grid (the mocap's): `H` selects, `P Hᵀ` is six columns of `P`
        // and `H P Hᵀ` their rows at the same indices (copies, no products).
        const SEL: [usize; 6] = [IP, IP + 1, IP + 2, ITH, ITH + 1, ITH + 2];
        for (k, &c) in SEL.iter().enumerate() {
            w[k] = pc[c];
        }
        for j in 0..6 {
            for (k, &r) in SEL.iter().enumerate() {
                s[k][j] = w[j][r];
            }
        }
    } else {
        for k in 0..3 {
            for i in 0..N_ERR {
                w[k][i] = pc[IP + k][i] + tau * pc[IV + k][i];
                w[3 + k][i] = if turned {
                    hd[0][k] * pc[ITH][i] + hd[1][k] * pc[ITH + 1][i] + hd[2][k] * pc[ITH + 2][i]
                } else {
                    pc[ITH + k][i]
                };
            }
        }
        // S = H P Hᵀ + R, its lower triangle (`s[i][j]`, j <= i): row i of H through column j
        // of P Hᵀ.
        for j in 0..6 {
            let col = &w[j];
            for k in 0..3 {
                s[k][j] = col[IP + k] + tau * col[IV + k];
                s[3 + k][j] = if turned {
                    hd[0][k] * col[ITH] + hd[1][k] * col[ITH + 1] + hd[2][k] * col[ITH + 2]
                } else {
                    col[ITH + k]
                };
            }
        }
    }
    for k in 0..3 {
        s[k][k] += pos.var[k];
        s[3 + k][3 + k] += att.var;
    }
    let (l, inv) = cholesky6(&s).ok_or(EstimatorError::Numerical("innovation covariance"))?;
    // z = L⁻¹ r: rᵀ S⁻¹ r = zᵀ z, and P Hᵀ S⁻¹ r = Wᵀ z.
    let mut z = [r_p.x, r_p.y, r_p.z, r_q.x, r_q.y, r_q.z];
    forward(&l, &inv, &mut z);
    if !(z[0] * z[0] + z[1] * z[1] + z[2] * z[2] + z[3] * z[3] + z[4] * z[4] + z[5] * z[5])
        .is_finite()
    {
        return Err(EstimatorError::Numerical("innovation"));
    }
    forward_rows(&l, &inv, &mut w);
    // `dx = Wᵀ z`, each number `w₀ z₀ + w₁ z₁ + …` in row order of `W`, two numbers at a time
    // (what the host's vector unit does in one instruction; the processor keeps both sums in
    // registers).
    let mut dx = SMatrix::<Real, N_ERR, 1>::zeros();
    let out = &mut dx.data.0[0];
    // The pairs leave one number for the tail: the error state's dimension is odd.
    const _: () = assert!(N_ERR % 2 == 1);
    // The sums start from -0.0, the additive identity (`0.0 + -0.0` is `0.0`): their first
    // addition folds away.
    let mut r = 0;
    while r + 1 < N_ERR {
        let mut v = [-0.0 as Real; 2];
        for i in 0..6 {
            for c in 0..2 {
                v[c] += w[i][r + c] * z[i];
            }
        }
        out[r] = v[0];
        out[r + 1] = v[1];
        r += 2;
    }
    let mut v: Real = -0.0;
    for i in 0..6 {
        v += w[i][r] * z[i];
    }
    out[r] = v;
    let xn = x.inject_small(&dx);
    // A finite sum has no infinite or NaN term (finite terms overflow it only near the float's
    // range, refused too): one addition a number, in four independent chains.
    let sum = crate::math::finite_sum(w.as_flattened());
    if !xn.is_finite() || !sum.is_finite() {
        return Err(EstimatorError::Numerical("update result"));
    }
    downdate_symmetric(p, &w);
    reset_symmetric(p, &Vector3::new(dx[ITH], dx[ITH + 1], dx[ITH + 2]));
    floor_variances(p, cfg);
    *x = xn;
    Ok(())
}
