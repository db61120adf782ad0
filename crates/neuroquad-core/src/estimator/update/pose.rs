//! A mocap frame's position and attitude as one 6-D update in the standard form (the horizon
//! filter's, without a gate): both residuals about the same prior, one 6 x 6 Cholesky, one
//! rank-6 downdate, one reset.

use crate::real::Real;

use super::kalman::{downdate, floor_variances, reset_jacobian};
use super::{rotation_over, PendingAttitude, PendingPosition};
use crate::estimator::config::EstimatorConfig;
use crate::estimator::propagate::{Cov, ImuSample, Nominal, IP, ITH, IV, N_ERR};
use crate::estimator::EstimatorError;
use nalgebra::{Matrix6, SMatrix, Vector3, Vector6};

/// A mocap frame's position and attitude fused as one 6-D update in the standard form (both
/// residuals about the same prior, one 6 x 6 Cholesky, one rank-6 downdate, one reset): the
/// sequential updates' posterior to first order in the correction, for about half their cost.
/// Without a gate only (a gate judges each 3-D fix: the sequential path).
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
    let r_q = ((x.q * dq).inverse() * att.q).scaled_axis();
    let hth = dq.to_rotation_matrix().into_inner().transpose();
    // P Hᵀ by its six columns.
    let pc = &p.data.0;
    let mut ph = [[0.0 as Real; N_ERR]; 6];
    for k in 0..3 {
        let (cp, cv) = (&pc[IP + k], &pc[IV + k]);
        for (o, (a, b)) in ph[k].iter_mut().zip(cp.iter().zip(cv)) {
            *o = a + tau * b;
        }
        let (h0, h1, h2) = (hth[(k, 0)], hth[(k, 1)], hth[(k, 2)]);
        let (c0, c1, c2) = (&pc[ITH], &pc[ITH + 1], &pc[ITH + 2]);
        for (i, o) in ph[3 + k].iter_mut().enumerate() {
            *o = h0 * c0[i] + h1 * c1[i] + h2 * c2[i];
        }
    }
    let mut s = Matrix6::zeros();
    for (b, col) in ph.iter().enumerate() {
        for k in 0..3 {
            s[(k, b)] = col[IP + k] + tau * col[IV + k];
            s[(3 + k, b)] =
                hth[(k, 0)] * col[ITH] + hth[(k, 1)] * col[ITH + 1] + hth[(k, 2)] * col[ITH + 2];
        }
    }
    let mut s = (s + s.transpose()) * 0.5;
    for k in 0..3 {
        s[(k, k)] += pos.var[k];
        s[(3 + k, 3 + k)] += att.var;
    }
    let chol = s
        .cholesky()
        .ok_or(EstimatorError::Numerical("innovation covariance"))?;
    let r = Vector6::new(r_p.x, r_p.y, r_p.z, r_q.x, r_q.y, r_q.z);
    let s_inv_r = chol.solve(&r);
    if !r.dot(&s_inv_r).is_finite() {
        return Err(EstimatorError::Numerical("innovation"));
    }
    let mut dx = SMatrix::<Real, N_ERR, 1>::zeros();
    for (col, k) in ph.iter().zip(s_inv_r.iter()) {
        for (d, v) in dx.iter_mut().zip(col) {
            *d += v * k;
        }
    }
    // W = L⁻¹ (P Hᵀ)ᵀ (6 x 15), so P Hᵀ S⁻¹ H P = Wᵀ W.
    let l = chol.l();
    let mut w = [[0.0 as Real; N_ERR]; 6];
    for i in 0..6 {
        let mut row = ph[i];
        for (j, wj) in w.iter().enumerate().take(i) {
            let lij = l[(i, j)];
            for (v, u) in row.iter_mut().zip(wj) {
                *v -= lij * u;
            }
        }
        let d = l[(i, i)];
        for v in row.iter_mut() {
            *v /= d;
        }
        w[i] = row;
    }
    let xn = x.inject(&dx);
    if !xn.is_finite() || !crate::math::all_finite(w.as_flattened()) {
        return Err(EstimatorError::Numerical("update result"));
    }
    downdate(p, &w);
    reset_jacobian(p, &Vector3::new(dx[ITH], dx[ITH + 1], dx[ITH + 2]));
    floor_variances(p, cfg);
    *x = xn;
    Ok(())
}
