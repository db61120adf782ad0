//! Measurement updates: position (mocap, GNSS) and attitude (mocap orientation), each a 3-D
//! EKF update in Joseph form followed by the error-state reset (module doc of
//! [`crate::estimator`], "Updates"), and the pose of a mocap frame (both, at one instant:
//! [`PoseMeasurement`]).

use super::config::EstimatorConfig;
use super::propagate::{all_finite, symmetrise, Cov, ImuSample, Nominal, IP, ITH, IV, N_ERR};
use super::EstimatorError;
use nalgebra::{Matrix3, Matrix6, SMatrix, UnitQuaternion, Vector3, Vector6};

/// A position fix of the state at `t_now - latency_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionMeasurement {
    /// Measured inertial position, m (z up).
    pub position: Vector3<f64>,
    /// 1-sigma noise per inertial axis, m.
    pub std: Vector3<f64>,
    /// Age of the measurement at delivery: the time between the instant it describes and the
    /// latest IMU sample given to the estimator, s (>= 0).
    pub latency_s: f64,
}

/// An orientation fix of the state at `t_now - latency_s`: `q_meas = q_true ⊗ Exp(n)` with `n`
/// a body-axis rotation vector of 1-sigma `std` per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeMeasurement {
    /// Measured attitude, body to inertial.
    pub attitude: UnitQuaternion<f64>,
    /// 1-sigma noise per body axis, rad.
    pub std: f64,
    /// Age of the measurement at delivery, s (>= 0), as for [`PositionMeasurement::latency_s`].
    pub latency_s: f64,
}

impl AttitudeMeasurement {
    /// From 3-2-1 Euler angles (the [`crate::State`] convention).
    pub fn from_euler(phi: f64, theta: f64, psi: f64, std: f64, latency_s: f64) -> Self {
        AttitudeMeasurement {
            attitude: UnitQuaternion::from_euler_angles(phi, theta, psi),
            std,
            latency_s,
        }
    }
}

/// A mocap frame: a position and an attitude fix of the same instant `t_now - latency_s`,
/// fused together with one replay ([`crate::estimator::Estimator::update_pose`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseMeasurement {
    /// Measured inertial position, m (z up).
    pub position: Vector3<f64>,
    /// 1-sigma position noise per inertial axis, m.
    pub position_std: Vector3<f64>,
    /// Measured attitude, body to inertial (`q_true ⊗ Exp(n)`, `n` body axes).
    pub attitude: UnitQuaternion<f64>,
    /// 1-sigma attitude noise per body axis, rad.
    pub attitude_std: f64,
    /// Age of the frame at delivery, s (>= 0), as for [`PositionMeasurement::latency_s`].
    pub latency_s: f64,
}

impl PoseMeasurement {
    /// The position half.
    pub fn position_part(&self) -> PositionMeasurement {
        PositionMeasurement {
            position: self.position,
            std: self.position_std,
            latency_s: self.latency_s,
        }
    }

    /// The attitude half.
    pub fn attitude_part(&self) -> AttitudeMeasurement {
        AttitudeMeasurement {
            attitude: self.attitude,
            std: self.attitude_std,
            latency_s: self.latency_s,
        }
    }
}

/// What an accepted pose update did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseReport {
    /// NIS of the position fix (3 degrees of freedom).
    pub position_nis: f64,
    /// NIS of the attitude fix, taken after the position fix (3 degrees of freedom).
    pub attitude_nis: f64,
    /// IMU intervals re-propagated after the frame's instant.
    pub replayed: usize,
}

/// What an accepted update did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateReport {
    /// Normalised innovation squared `rᵀ S⁻¹ r` (chi-square with 3 degrees of freedom when the
    /// filter is consistent).
    pub nis: f64,
    /// IMU intervals re-propagated after the measurement's instant.
    pub replayed: usize,
}

/// A position measurement as stored in the history: its value, variance and the offset `tau` of
/// its instant after the entry it is attached to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PendingPosition {
    /// Measured position, m.
    pub z: Vector3<f64>,
    /// Variance per axis, m^2.
    pub var: Vector3<f64>,
    /// Measurement instant minus the entry's instant, s, in `[0, dt)`.
    pub tau: f64,
}

/// An attitude measurement as stored in the history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PendingAttitude {
    /// Measured attitude.
    pub q: UnitQuaternion<f64>,
    /// Variance per axis, rad^2.
    pub var: f64,
    /// Measurement instant minus the entry's instant, s.
    pub tau: f64,
}

pub(crate) fn check_position(m: &PositionMeasurement) -> Result<(), EstimatorError> {
    if m.position.iter().any(|v| !v.is_finite()) {
        return Err(EstimatorError::NonFinite("position"));
    }
    if m.std.iter().any(|v| !v.is_finite()) {
        return Err(EstimatorError::NonFinite("position_std"));
    }
    if m.std.iter().any(|&v| v <= 0.0) {
        return Err(EstimatorError::NotPositive("position_std"));
    }
    check_latency(m.latency_s)
}

pub(crate) fn check_attitude(m: &AttitudeMeasurement) -> Result<(), EstimatorError> {
    let c = m.attitude.coords;
    if c.iter().any(|v| !v.is_finite()) || c.norm() < 0.5 {
        return Err(EstimatorError::NonFinite("attitude"));
    }
    if !m.std.is_finite() {
        return Err(EstimatorError::NonFinite("attitude_std"));
    }
    if m.std <= 0.0 {
        return Err(EstimatorError::NotPositive("attitude_std"));
    }
    check_latency(m.latency_s)
}

pub(crate) fn check_pose(m: &PoseMeasurement) -> Result<(), EstimatorError> {
    check_position(&m.position_part())?;
    check_attitude(&m.attitude_part())
}

fn check_latency(l: f64) -> Result<(), EstimatorError> {
    if !l.is_finite() {
        return Err(EstimatorError::NonFinite("latency_s"));
    }
    if l < 0.0 {
        return Err(EstimatorError::NegativeLatency(l));
    }
    Ok(())
}

/// The rotation over `tau` after an entry, with the sample that follows it (zero rate if none).
fn rotation_over(x: &Nominal, next: Option<&ImuSample>, tau: f64) -> UnitQuaternion<f64> {
    match next {
        Some(s) if tau > 0.0 => UnitQuaternion::from_scaled_axis((s.gyro - x.bg) * tau),
        _ => UnitQuaternion::identity(),
    }
}

/// Fuse a position measurement into `(x, p)`; on error nothing changes.
pub(crate) fn fuse_position(
    x: &mut Nominal,
    p: &mut Cov,
    m: &PendingPosition,
    next: Option<&ImuSample>,
    cfg: &EstimatorConfig,
) -> Result<f64, EstimatorError> {
    // Predicted position at the measurement instant: p + v tau + a tau^2 / 2, with the
    // acceleration of the following sample (exact to O(tau^3)).
    let a = match next {
        Some(s) => x.q * (s.accel - x.ba) + Vector3::new(0.0, 0.0, -cfg.gravity),
        None => Vector3::zeros(),
    };
    let pred = x.p + x.v * m.tau + a * (0.5 * m.tau * m.tau);
    let mut h = SMatrix::<f64, 3, N_ERR>::zeros();
    h.fixed_view_mut::<3, 3>(0, IP)
        .copy_from(&Matrix3::identity());
    h.fixed_view_mut::<3, 3>(0, IV)
        .copy_from(&(Matrix3::identity() * m.tau));
    kalman(x, p, &(m.z - pred), &h, &m.var, cfg)
}

/// Fuse an attitude measurement into `(x, p)`; on error nothing changes.
pub(crate) fn fuse_attitude(
    x: &mut Nominal,
    p: &mut Cov,
    m: &PendingAttitude,
    next: Option<&ImuSample>,
    cfg: &EstimatorConfig,
) -> Result<f64, EstimatorError> {
    let dq = rotation_over(x, next, m.tau);
    let pred = x.q * dq;
    let r = (pred.inverse() * m.q).scaled_axis();
    let mut h = SMatrix::<f64, 3, N_ERR>::zeros();
    h.fixed_view_mut::<3, 3>(0, ITH)
        .copy_from(&dq.to_rotation_matrix().into_inner().transpose());
    kalman(x, p, &r, &h, &Vector3::repeat(m.var), cfg)
}

/// How an update writes the posterior covariance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Form {
    /// `(I − KH) P (I − KH)ᵀ + K R Kᵀ` (the replaying filter's).
    Joseph,
    /// `P − Wᵀ W`, `W = L⁻¹ H P` with `S = L Lᵀ`: the same posterior for the optimal gain
    /// (equal to rounding: tested), symmetric by construction, a rank-3 downdate of about 360
    /// multiplications (the horizon filter's, as EKF2's).
    Standard,
}

/// [`fuse_position`] with the covariance written in `form`.
pub(crate) fn fuse_position_in(
    x: &mut Nominal,
    p: &mut Cov,
    m: &PendingPosition,
    next: Option<&ImuSample>,
    cfg: &EstimatorConfig,
    form: Form,
) -> Result<f64, EstimatorError> {
    let a = match next {
        Some(s) => x.q * (s.accel - x.ba) + Vector3::new(0.0, 0.0, -cfg.gravity),
        None => Vector3::zeros(),
    };
    let pred = x.p + x.v * m.tau + a * (0.5 * m.tau * m.tau);
    let mut h = SMatrix::<f64, 3, N_ERR>::zeros();
    h.fixed_view_mut::<3, 3>(0, IP)
        .copy_from(&Matrix3::identity());
    h.fixed_view_mut::<3, 3>(0, IV)
        .copy_from(&(Matrix3::identity() * m.tau));
    kalman_in(x, p, &(m.z - pred), &h, &m.var, cfg, form)
}

/// [`fuse_attitude`] with the covariance written in `form`.
pub(crate) fn fuse_attitude_in(
    x: &mut Nominal,
    p: &mut Cov,
    m: &PendingAttitude,
    next: Option<&ImuSample>,
    cfg: &EstimatorConfig,
    form: Form,
) -> Result<f64, EstimatorError> {
    let dq = rotation_over(x, next, m.tau);
    let pred = x.q * dq;
    let r = (pred.inverse() * m.q).scaled_axis();
    let mut h = SMatrix::<f64, 3, N_ERR>::zeros();
    h.fixed_view_mut::<3, 3>(0, ITH)
        .copy_from(&dq.to_rotation_matrix().into_inner().transpose());
    kalman_in(x, p, &r, &h, &Vector3::repeat(m.var), cfg, form)
}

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
    let mut ph = [[0.0f64; N_ERR]; 6];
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
    let mut dx = SMatrix::<f64, N_ERR, 1>::zeros();
    for (col, k) in ph.iter().zip(s_inv_r.iter()) {
        for (d, v) in dx.iter_mut().zip(col) {
            *d += v * k;
        }
    }
    // W = L⁻¹ (P Hᵀ)ᵀ (6 x 15), so P Hᵀ S⁻¹ H P = Wᵀ W.
    let l = chol.l();
    let mut w = [[0.0f64; N_ERR]; 6];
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

/// `P ← P − Wᵀ W` in place, one row of `W` at a time down each column (an axpy the compiler
/// vectorises). Entries `(r, c)` and `(c, r)` take the same products in the same order, so a
/// symmetric `P` stays exactly symmetric; the reset's rounding asymmetry that follows is removed
/// by the next propagation's symmetrisation.
fn downdate<const M: usize>(p: &mut Cov, w: &[[f64; N_ERR]; M]) {
    for (c, col) in p.data.0.iter_mut().enumerate() {
        for row in w {
            let k = row[c];
            for (v, u) in col.iter_mut().zip(row) {
                *v -= u * k;
            }
        }
    }
}

/// The update of [`kalman`] with the posterior covariance in `form`.
fn kalman_in(
    x: &mut Nominal,
    p: &mut Cov,
    r: &Vector3<f64>,
    h: &SMatrix<f64, 3, N_ERR>,
    var: &Vector3<f64>,
    cfg: &EstimatorConfig,
    form: Form,
) -> Result<f64, EstimatorError> {
    if form == Form::Joseph {
        return kalman(x, p, r, h, var, cfg);
    }
    let (ph, chol, s_inv_r, nis) = innovation(p, r, h, var, cfg)?;
    let dx = ph * s_inv_r;
    // W = L⁻¹ (P Hᵀ)ᵀ, so K S Kᵀ = P Hᵀ S⁻¹ H P = Wᵀ W (forward substitution, L 3 x 3).
    let l = chol.l();
    let (l00, l10, l11, l20, l21, l22) = (
        l[(0, 0)],
        l[(1, 0)],
        l[(1, 1)],
        l[(2, 0)],
        l[(2, 1)],
        l[(2, 2)],
    );
    let phd = &ph.data.0;
    let mut w = [[0.0f64; N_ERR]; 3];
    for c in 0..N_ERR {
        let w0 = phd[0][c] / l00;
        let w1 = (phd[1][c] - l10 * w0) / l11;
        let w2 = (phd[2][c] - l20 * w0 - l21 * w1) / l22;
        (w[0][c], w[1][c], w[2][c]) = (w0, w1, w2);
    }
    let xn = x.inject(&dx);
    if !xn.is_finite() || !crate::math::all_finite(w.as_flattened()) {
        return Err(EstimatorError::Numerical("update result"));
    }
    // From here on nothing can fail: `P` is written in place.
    downdate(p, &w);
    reset_jacobian(p, &Vector3::new(dx[ITH], dx[ITH + 1], dx[ITH + 2]));
    floor_variances(p, cfg);
    *x = xn;
    Ok(nis)
}

/// The EKF update with residual `r`, Jacobian `h` and diagonal noise `var`, in Joseph form, then
/// the error-state injection and reset. Returns the NIS; on any failure `(x, p)` are unchanged.
fn kalman(
    x: &mut Nominal,
    p: &mut Cov,
    r: &Vector3<f64>,
    h: &SMatrix<f64, 3, N_ERR>,
    var: &Vector3<f64>,
    cfg: &EstimatorConfig,
) -> Result<f64, EstimatorError> {
    let (ph, chol, _, nis) = innovation(p, r, h, var, cfg)?;
    // K = P Hᵀ S⁻¹ (S symmetric, so Kᵀ = S⁻¹ H P).
    let k = chol.solve(&ph.transpose()).transpose();
    let dx = k * r;
    let mut pn = joseph(p, &ph, &k, h, var);
    reset_jacobian(&mut pn, &Vector3::new(dx[ITH], dx[ITH + 1], dx[ITH + 2]));
    symmetrise(&mut pn);
    floor_variances(&mut pn, cfg);
    let xn = x.inject(&dx);
    if !xn.is_finite() || !all_finite(&pn) {
        return Err(EstimatorError::Numerical("update result"));
    }
    *x = xn;
    *p = pn;
    Ok(nis)
}

/// The innovation of a 3-D update: `P Hᵀ`, the Cholesky factor of `S = H P Hᵀ + R`, `S⁻¹ r`
/// and the NIS `rᵀ S⁻¹ r`, refused when not finite or beyond the gate. Shared by both forms.
#[allow(clippy::type_complexity)]
fn innovation(
    p: &Cov,
    r: &Vector3<f64>,
    h: &SMatrix<f64, 3, N_ERR>,
    var: &Vector3<f64>,
    cfg: &EstimatorConfig,
) -> Result<
    (
        SMatrix<f64, N_ERR, 3>,
        nalgebra::Cholesky<f64, nalgebra::Const<3>>,
        Vector3<f64>,
        f64,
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
fn floor_variances(p: &mut Cov, cfg: &EstimatorConfig) {
    for i in 0..N_ERR {
        if p[(i, i)] < cfg.variance_floor {
            p[(i, i)] = cfg.variance_floor;
        }
    }
}

/// `P Hᵀ` (15 x 3) for a 3 x 15 `H` that is mostly zeros (its columns outside one or two
/// blocks are skipped).
fn times_ht(p: &Cov, h: &SMatrix<f64, 3, N_ERR>) -> SMatrix<f64, N_ERR, 3> {
    let mut out = SMatrix::<f64, N_ERR, 3>::zeros();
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
/// and `PH = P Hᵀ`, arranged as `A = (I − KH) P = P − K PHᵀ` (`P` symmetric), then
/// `A (I − KH)ᵀ = A − (A Hᵀ) Kᵀ`: the same products as the dense form, about 2 700
/// multiplications instead of 7 400, in loops over the storage.
fn joseph(
    p: &Cov,
    ph: &SMatrix<f64, N_ERR, 3>,
    k: &SMatrix<f64, N_ERR, 3>,
    h: &SMatrix<f64, 3, N_ERR>,
    var: &Vector3<f64>,
) -> Cov {
    let (phd, kd) = (&ph.data.0, &k.data.0);
    // A = P − K (P Hᵀ)ᵀ: a[c][r] = p[c][r] − Σ_i k[i][r] ph[i][c]
    let mut a = *p;
    for (c, col) in a.data.0.iter_mut().enumerate() {
        let pc = [phd[0][c], phd[1][c], phd[2][c]];
        for (r, v) in col.iter_mut().enumerate() {
            *v -= kd[0][r] * pc[0] + kd[1][r] * pc[1] + kd[2][r] * pc[2];
        }
    }
    let ah = times_ht(&a, h);
    let ahd = &ah.data.0;
    // A − (A Hᵀ) Kᵀ + K R Kᵀ: out[c][r] = a[c][r] + Σ_i (k[i][r] var_i − ah[i][r]) k[i][c]
    for (c, col) in a.data.0.iter_mut().enumerate() {
        let kc = [kd[0][c], kd[1][c], kd[2][c]];
        for (r, v) in col.iter_mut().enumerate() {
            *v += (kd[0][r] * var[0] - ahd[0][r]) * kc[0]
                + (kd[1][r] * var[1] - ahd[1][r]) * kc[1]
                + (kd[2][r] * var[2] - ahd[2][r]) * kc[2];
        }
    }
    a
}

/// `P ← G P Gᵀ` with `G = I` except `G_θθ = I − [dθ/2]×`: the error after injecting `dθ` is
/// expressed about the new nominal attitude (Solà 2017, section 7.2).
fn reset_jacobian(p: &mut Cov, dth: &Vector3<f64>) {
    let g = Matrix3::identity() - (dth * 0.5).cross_matrix();
    let rows = g * p.fixed_view::<3, N_ERR>(ITH, 0);
    p.fixed_view_mut::<3, N_ERR>(ITH, 0).copy_from(&rows);
    let cols = p.fixed_view::<N_ERR, 3>(0, ITH) * g.transpose();
    p.fixed_view_mut::<N_ERR, 3>(0, ITH).copy_from(&cols);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_like_position_update_equals_the_hand_computation() {
        // P = diag(4 m^2 on position, 1 elsewhere), R = 1 m^2, residual 1 m on x:
        // K = 4 / 5, dx = 0.8 m, P_xx = (1 - 0.8)^2 4 + 0.64 = 0.8 m^2, NIS = 1 / 5.
        let cfg = EstimatorConfig::default();
        let mut x = Nominal::default();
        let mut p = Cov::identity();
        for i in 0..3 {
            p[(IP + i, IP + i)] = 4.0;
        }
        let m = PendingPosition {
            z: Vector3::new(1.0, 0.0, 0.0),
            var: Vector3::repeat(1.0),
            tau: 0.0,
        };
        let nis = fuse_position(&mut x, &mut p, &m, None, &cfg).unwrap();
        assert!((nis - 0.2).abs() < 1e-15);
        assert!((x.p.x - 0.8).abs() < 1e-15 && x.p.y == 0.0);
        assert!((p[(IP, IP)] - 0.8).abs() < 1e-15);
        // Uncorrelated states are untouched.
        assert_eq!(p[(IV, IV)], 1.0);
    }

    #[test]
    fn the_arranged_joseph_form_equals_the_dense_one_to_rounding() {
        extern crate std;
        // A full SPD prior (every state coupled) and a position fix 3 ms after the entry.
        let cfg = EstimatorConfig::default();
        let l = Cov::from_fn(|i, j| {
            if j <= i {
                0.01 * (1.0 + ((i * 5 + j * 11) % 7) as f64 * 0.2)
            } else {
                0.0
            }
        });
        let p0 = l * l.transpose();
        let m = PendingPosition {
            z: Vector3::new(0.01, -0.02, 0.005),
            var: Vector3::new(1e-4, 2e-4, 3e-4),
            tau: 0.003,
        };
        let (mut x, mut p) = (Nominal::default(), p0);
        fuse_position(&mut x, &mut p, &m, None, &cfg).unwrap();
        // By hand: H = [I, tau I, 0], K = P Hᵀ S⁻¹, P' = (I − KH) P (I − KH)ᵀ + K R Kᵀ, reset.
        let mut h = SMatrix::<f64, 3, N_ERR>::zeros();
        for i in 0..3 {
            h[(i, IP + i)] = 1.0;
            h[(i, IV + i)] = m.tau;
        }
        let r = Matrix3::from_diagonal(&m.var);
        let s = h * p0 * h.transpose() + r;
        let k = p0 * h.transpose() * s.try_inverse().unwrap();
        let ikh = Cov::identity() - k * h;
        let mut want = ikh * p0 * ikh.transpose() + k * r * k.transpose();
        let dx = k * m.z;
        reset_jacobian(&mut want, &Vector3::new(dx[ITH], dx[ITH + 1], dx[ITH + 2]));
        let err = (p - want).abs().max() / want.abs().max();
        std::println!("relative difference {err:e}");
        assert!(err < 1e-13, "relative difference {err:e}");
        assert!((x.p - dx.fixed_view::<3, 1>(IP, 0)).norm() < 1e-15);
    }

    #[test]
    fn the_standard_form_equals_the_joseph_form_to_rounding() {
        // The same full prior and fixes (position 3 ms off the entry, then attitude) through
        // both forms: one posterior.
        let cfg = EstimatorConfig::default();
        let l = Cov::from_fn(|i, j| {
            if j <= i {
                0.01 * (1.0 + ((i * 5 + j * 11) % 7) as f64 * 0.2)
            } else {
                0.0
            }
        });
        let p0 = l * l.transpose();
        let next = ImuSample {
            gyro: Vector3::new(0.3, -0.2, 0.5),
            accel: Vector3::new(0.4, -0.1, 10.2),
            dt: 0.002,
        };
        let pos = PendingPosition {
            z: Vector3::new(0.01, -0.02, 0.005),
            var: Vector3::new(1e-4, 2e-4, 3e-4),
            tau: 0.003,
        };
        let att = PendingAttitude {
            q: UnitQuaternion::from_euler_angles(0.01, -0.02, 0.015),
            var: 1e-4,
            tau: -0.004,
        };
        let run = |form: Form| {
            let (mut x, mut p) = (Nominal::default(), p0);
            let a = fuse_position_in(&mut x, &mut p, &pos, Some(&next), &cfg, form).unwrap();
            let b = fuse_attitude_in(&mut x, &mut p, &att, Some(&next), &cfg, form).unwrap();
            (x, p, a, b)
        };
        let (xj, pj, aj, bj) = run(Form::Joseph);
        let (xs, ps, a_s, bs) = run(Form::Standard);
        let mut ps = ps;
        symmetrise(&mut ps);
        let err = (pj - ps).abs().max() / pj.abs().max();
        assert!(err < 1e-12, "relative difference {err:e}");
        assert!(xj.difference(&xs).abs().max() < 1e-15);
        assert!((aj - a_s).abs() < 1e-12 && (bj - bs).abs() < 1e-12);
    }

    #[test]
    fn the_joint_pose_update_is_the_sequential_one_to_first_order() {
        // A prior of 1 cm / 0.01 rad with correlations, a frame 1 mm and 5 mrad off: the two
        // differ by the re-linearisation of the attitude residual after the position update,
        // second order in the correction (measured 1.2e-7 of the state change, 3e-8 of the
        // covariance).
        let cfg = EstimatorConfig::default();
        let l = Cov::from_fn(|i, j| {
            if j <= i {
                1e-2 * (1.0 + ((i * 5 + j * 11) % 7) as f64 * 0.2) / (1.0 + (i - j) as f64)
            } else {
                0.0
            }
        });
        let p0 = l * l.transpose();
        let next = ImuSample {
            gyro: Vector3::new(0.3, -0.2, 0.5),
            accel: Vector3::new(0.4, -0.1, 10.2),
            dt: 0.002,
        };
        let pos = PendingPosition {
            z: Vector3::new(1e-3, -5e-4, 2e-4),
            var: Vector3::repeat(1e-6),
            tau: -0.002,
        };
        let att = PendingAttitude {
            q: UnitQuaternion::from_euler_angles(0.005, -0.003, 0.004),
            var: 1e-4,
            tau: -0.002,
        };
        let (mut xs, mut ps) = (Nominal::default(), p0);
        fuse_position_in(&mut xs, &mut ps, &pos, Some(&next), &cfg, Form::Standard).unwrap();
        fuse_attitude_in(&mut xs, &mut ps, &att, Some(&next), &cfg, Form::Standard).unwrap();
        let (mut xj, mut pj) = (Nominal::default(), p0);
        fuse_pose_standard(&mut xj, &mut pj, &pos, &att, Some(&next), &cfg).unwrap();
        let change = Nominal::default().difference(&xs).abs().max();
        let dx = xs.difference(&xj).abs().max();
        symmetrise(&mut ps);
        symmetrise(&mut pj);
        let dp = (ps - pj).abs().max() / ps.abs().max();
        extern crate std;
        std::println!(
            "joint against sequential: state {:e} of {change:e}, covariance {dp:e}",
            dx
        );
        assert!(dx < 1e-6 * change && dp < 1e-6, "{dx:e} {dp:e}");
    }

    #[test]
    fn gated_or_non_finite_updates_change_nothing() {
        let cfg = EstimatorConfig {
            innovation_gate: 9.0,
            ..EstimatorConfig::default()
        };
        let mut x = Nominal::default();
        let mut p = Cov::identity() * 1e-4;
        let (x0, p0) = (x, p);
        let m = PendingPosition {
            z: Vector3::new(1.0, 0.0, 0.0), // 100 sigma away
            var: Vector3::repeat(1e-6),
            tau: 0.0,
        };
        let e = fuse_position(&mut x, &mut p, &m, None, &cfg).unwrap_err();
        assert!(matches!(e, EstimatorError::Gated { .. }), "{e:?}");
        assert_eq!((x, p), (x0, p0));
    }

    #[test]
    fn attitude_update_pulls_toward_the_measurement() {
        let cfg = EstimatorConfig::default();
        let mut x = Nominal::default();
        let mut p = Cov::identity() * 1e-2;
        let truth = UnitQuaternion::from_euler_angles(0.05, -0.03, 0.1);
        let m = PendingAttitude {
            q: truth,
            var: 1e-2,
            tau: 0.0,
        };
        fuse_attitude(&mut x, &mut p, &m, None, &cfg).unwrap();
        // Equal prior and measurement variance: the error is halved (to first order).
        let before = truth.angle();
        let after = (x.q.inverse() * truth).angle();
        assert!((after / before - 0.5).abs() < 2e-3, "{after} / {before}");
    }
}
