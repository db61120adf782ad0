//! Decoupled extended-Kalman-filter training of the RHONN's adapted weights (Section III-A; the
//! update is in `docs/src/design/paper.md`, "The neural identifier").
//!
//! One filter per adapted neuron: the rate neurons `x4, x5, x6` have two adapted weights each,
//! the velocity neurons `x10, x11, x12` one each. Each neuron's output is linear in its own
//! weights, so the "extended" filter's measurement Jacobian is simply the high-order vector `H`
//! that was used for the prediction being corrected:
//!
//! ```text
//! K = P H / (R + Hᵀ P H),   w ← w + η K e,   P ← P − K Hᵀ P + Q
//! ```
//!
//! Deviation (numerical hygiene, not method): `P − K Hᵀ P` is computed in the algebraically
//! equal Joseph form `(I − K Hᵀ) P (I − K Hᵀ)ᵀ + K R Kᵀ`, then symmetrised, then its eigenvalues
//! are clamped into `[p_min, p_max]`. With `Q = 10 I` the covariance of a weakly excited
//! direction would otherwise grow by `Q` every step for the whole flight; the ceiling keeps the
//! gain bounded and the floor keeps `P` positive definite whatever rounding does.
//!
//! With the speed terms of the identifier on ([`crate::rhonn::SpeedTerms`], option
//! `speed_terms`), each velocity neuron has three adapted weights, its paper weight `w_{i,5}` on
//! the sigmoid and two aerodynamic weights, trained *jointly* by one three-weight filter of the
//! same form: the paper weight keeps its own `P0` and `Q` (a random walk that tracks whatever
//! the other terms do not explain), the aerodynamic weights have theirs ([`SpeedEkfConfig`]: a
//! slowly varying property of the airframe), and `R` is the neuron's. A joint filter rather
//! than a separate one per group: the cross-covariance is what lets the filter tell a
//! velocity-dependent force from a change of the bias (two filters on the same error each
//! explain it alone and, with a fast bias, the aerodynamic one learns only from the
//! step-to-step changes, which are nearly orthogonal to its regressor on a periodic path).

use crate::real::{self, Real};

use nalgebra::{SMatrix, SVector};

/// Tuning of the decoupled EKF. The defaults are the rate neurons' starting values
/// (`docs/src/design/neural-smc.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EkfConfig {
    /// Learning rate `eta` (dimensionless) scaling the weight correction.
    pub eta: Real,
    /// Initial covariance `P0 = p0 I` (weight units squared).
    pub p0: Real,
    /// Process noise `Q = q I` added each update; keeps the filter alert to parameter changes.
    pub q: Real,
    /// Measurement noise `R` (state units squared).
    pub r: Real,
    /// Floor on the eigenvalues of `P`.
    pub p_min: Real,
    /// Ceiling on the eigenvalues of `P`.
    pub p_max: Real,
}

impl Default for EkfConfig {
    fn default() -> Self {
        EkfConfig {
            eta: 1.0,
            p0: 1e3,
            q: 10.0,
            r: 1.0,
            p_min: 1e-6,
            p_max: 1e4,
        }
    }
}

/// How the aerodynamic weights of the speed terms are trained (their block of the velocity
/// neurons' joint filters; `R`, `η` and the eigenvalue bounds are the velocity neurons'
/// [`EkfConfig`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedEkfConfig {
    /// Initial variance of each aerodynamic weight (its prior: `Cd/m` is about 0.04-0.07 1/m
    /// for a 1.4 kg caged frame, the flapping coefficient about 0.1-0.2 1/s).
    pub p0: Real,
    /// Random-walk variance per step of each aerodynamic weight: how fast the airframe's
    /// aerodynamics may change (0 = a constant).
    pub q: Real,
}

impl Default for SpeedEkfConfig {
    fn default() -> Self {
        SpeedEkfConfig { p0: 1.0, q: 1e-9 }
    }
}

/// The covariance of one neuron's filter over its `N` adapted weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeuronFilter<const N: usize> {
    /// The covariance `P` (symmetric positive definite, eigenvalues in `[p_min, p_max]`).
    pub p: SMatrix<Real, N, N>,
}

impl<const N: usize> NeuronFilter<N> {
    /// A filter at `P = p0 I`. `N` must be 1, 2 or 3 (checked at compile time).
    pub fn new(cfg: &EkfConfig) -> Self {
        const { assert!(N >= 1 && N <= 3, "NeuronFilter supports 1 to 3 weights") };
        NeuronFilter {
            p: SMatrix::<Real, N, N>::identity() * cfg.p0,
        }
    }

    /// A filter at `P = diag(p0)`.
    pub fn with_diagonal(p0: &SVector<Real, N>) -> Self {
        const { assert!(N >= 1 && N <= 3, "NeuronFilter supports 1 to 3 weights") };
        NeuronFilter {
            p: SMatrix::<Real, N, N>::from_diagonal(p0),
        }
    }

    /// One EKF correction of `w` from the scalar prediction error `e` with regressor `h`.
    ///
    /// Returns `false` (and changes nothing) when the inputs or the result are not finite or the
    /// innovation variance is not positive, so a bad sample can never poison the weights.
    pub fn update(
        &mut self,
        w: &mut SVector<Real, N>,
        h: &SVector<Real, N>,
        e: Real,
        cfg: &EkfConfig,
    ) -> bool {
        self.update_with_q(w, h, e, cfg, &SVector::<Real, N>::repeat(cfg.q))
    }

    /// [`NeuronFilter::update`] with one process-noise variance per weight, `Q = diag(q)`
    /// (`cfg.q` is not used).
    pub fn update_with_q(
        &mut self,
        w: &mut SVector<Real, N>,
        h: &SVector<Real, N>,
        e: Real,
        cfg: &EkfConfig,
        q: &SVector<Real, N>,
    ) -> bool {
        if !e.is_finite() || h.iter().any(|v| !v.is_finite()) {
            return false;
        }
        let ph = self.p * h;
        let s = cfg.r + h.dot(&ph);
        if !(s.is_finite() && s > 0.0) {
            return false;
        }
        let k = ph / s;
        let w_new = *w + k * (cfg.eta * e);
        let a = SMatrix::<Real, N, N>::identity() - k * h.transpose();
        let mut p = a * self.p * a.transpose() + k * k.transpose() * cfg.r;
        for i in 0..N {
            p[(i, i)] += q[i];
        }
        let p = clamp_eigenvalues(&symmetrise(&p), cfg.p_min, cfg.p_max);
        if w_new.iter().any(|v| !v.is_finite()) || p.iter().any(|v| !v.is_finite()) {
            return false;
        }
        *w = w_new;
        self.p = p;
        true
    }
}

/// `(P + Pᵀ) / 2`.
fn symmetrise<const N: usize>(p: &SMatrix<Real, N, N>) -> SMatrix<Real, N, N> {
    (p + p.transpose()) * 0.5
}

/// Clamp the eigenvalues of a symmetric matrix into `[lo, hi]`.
///
/// Sizes 1 and 2 (the paper's neurons) are done in closed form; size 3 (a velocity neuron with
/// the speed terms) by a symmetric eigen-decomposition with a bounded number of iterations,
/// only when Gershgorin's discs do not already place every eigenvalue inside the bounds (if it
/// does not converge, the diagonal is clamped instead). [`NeuronFilter::new`] refuses other
/// sizes at compile time.
///
/// In single precision (`Real = f32`) a size-3 `P` whose eigenvalues all lie inside the bounds
/// is returned as it is, not recomposed from its eigen-decomposition: the recomposition
/// `V Λ Vᵀ` rounds every entry by about `ε λ_max`, and with the speed terms' nearly collinear
/// regressors at a steady speed (`Ts |v| v_i` and `Ts v_i`) the directions the data determine
/// have variances small enough beside the undetermined one's for that rounding to move them at
/// every step (`docs/src/design/precision.md`; `crates/neuroquad-core-f32/tests/collinear.rs`). The
/// double-precision build always recomposes (its bytes are the paper scenarios' and the
/// results pages').
fn clamp_eigenvalues<const N: usize>(
    p: &SMatrix<Real, N, N>,
    lo: Real,
    hi: Real,
) -> SMatrix<Real, N, N> {
    let cl = |v: Real| crate::math::clamp(v, lo, hi);
    let mut out = *p;
    match N {
        1 => out[(0, 0)] = cl(p[(0, 0)]),
        2 => {
            let (a, b, d) = (p[(0, 0)], p[(0, 1)], p[(1, 1)]);
            let mean = 0.5 * (a + d);
            let rad = real::hypot(0.5 * (a - d), b);
            let (l1, l2) = (mean + rad, mean - rad);
            if l1 <= hi && l2 >= lo {
                return out;
            }
            // Unit eigenvector of l1; the other is its perpendicular.
            let (vx, vy) = if rad > 0.0 {
                let (x, y) = if (a - d) >= 0.0 {
                    (l1 - d, b)
                } else {
                    (b, l1 - a)
                };
                let n = real::hypot(x, y);
                if n > 0.0 {
                    (x / n, y / n)
                } else {
                    (1.0, 0.0)
                }
            } else {
                (1.0, 0.0)
            };
            let (c1, c2) = (cl(l1), cl(l2));
            out[(0, 0)] = c1 * vx * vx + c2 * vy * vy;
            out[(1, 1)] = c1 * vy * vy + c2 * vx * vx;
            let off = (c1 - c2) * vx * vy;
            out[(0, 1)] = off;
            out[(1, 0)] = off;
        }
        _ => {
            let inside = (0..N).all(|i| {
                let r: Real = (0..N).filter(|j| *j != i).map(|j| p[(i, j)].abs()).sum();
                p[(i, i)] - r >= lo && p[(i, i)] + r <= hi
            });
            if inside {
                return out;
            }
            // N = 3 here (the only other size `new` accepts).
            let m = nalgebra::Matrix3::from_fn(|i, j| p[(i, j)]);
            match nalgebra::linalg::SymmetricEigen::try_new(m, Real::EPSILON, 64) {
                // Every eigenvalue inside the bounds: the clamp is the identity. In single
                // precision `P` is then kept as it is, not recomposed (see above).
                Some(eig)
                    if cfg!(feature = "f32")
                        && eig.eigenvalues.iter().all(|l| (lo..=hi).contains(l)) => {}
                Some(mut eig) => {
                    eig.eigenvalues.iter_mut().for_each(|l| *l = cl(*l));
                    let c = eig.recompose();
                    for i in 0..3 {
                        for j in 0..3 {
                            out[(i, j)] = 0.5 * (c[(i, j)] + c[(j, i)]);
                        }
                    }
                }
                None => (0..N).for_each(|i| out[(i, i)] = cl(p[(i, i)])),
            }
        }
    }
    out
}

/// The six decoupled filters of the RHONN: rate neurons `x4..x6` (two weights each) and
/// velocity neurons `x10..x12` (one weight each; three with the speed terms, see the module
/// docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecoupledEkf {
    /// Filters of the neurons `x4, x5, x6`.
    pub rates: [NeuronFilter<2>; 3],
    /// Filters of the neurons `x10, x11, x12` (unused when `speed` is set).
    pub velocity: [NeuronFilter<1>; 3],
    /// With the speed terms: the joint filters of `x10, x11, x12` over
    /// `[w_{i,5}, w_drag, w_lin]`, and the aerodynamic weights' tuning.
    pub speed: Option<([NeuronFilter<3>; 3], SpeedEkfConfig)>,
    /// The tuning of the rate neurons' filters.
    pub config: EkfConfig,
    /// The tuning of the velocity neurons' filters.
    pub velocity_config: EkfConfig,
}

impl DecoupledEkf {
    /// Six filters at `P0`, all with the same tuning.
    pub fn new(config: EkfConfig) -> Self {
        DecoupledEkf::split(config, config)
    }

    /// Six filters at `P0`: the rate neurons tuned by `rates`, the velocity neurons by
    /// `velocity`.
    pub fn split(rates: EkfConfig, velocity: EkfConfig) -> Self {
        DecoupledEkf {
            rates: [NeuronFilter::new(&rates); 3],
            velocity: [NeuronFilter::new(&velocity); 3],
            speed: None,
            config: rates,
            velocity_config: velocity,
        }
    }

    /// The same filters with the velocity neurons' joint three-weight filters of the speed
    /// terms, at `P0 = diag(velocity.p0, speed.p0, speed.p0)`.
    pub fn with_speed_terms(mut self, speed: SpeedEkfConfig) -> Self {
        let p0 = SVector::<Real, 3>::new(self.velocity_config.p0, speed.p0, speed.p0);
        self.speed = Some(([NeuronFilter::with_diagonal(&p0); 3], speed));
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector2};

    #[test]
    fn one_step_equals_the_hand_computation() {
        // P = 1000 I, H = [0.5, 0.25], R = 1, Q = 10 I, eta = 1, e = 0.1, w = 0.
        // H'PH = 1000 (0.25 + 0.0625) = 312.5, so R + H'PH = 313.5 and PH = [500, 250].
        // K = [500, 250] / 313.5 = [1.594896331738437, 0.7974481658692185].
        // w = 0.1 K = [0.1594896331738437, 0.07974481658692185].
        // K H'P = [[250000, 125000], [125000, 62500]] / 313.5
        //       = [[797.4481658692185, 398.72408293460926], [.., 199.36204146730463]].
        // P = 1000 I - K H'P + 10 I
        //   = [[212.5518341307815, -398.72408293460926], [.., 810.6379585326954]].
        let cfg = EkfConfig::default();
        let mut f = NeuronFilter::<2>::new(&cfg);
        let mut w = Vector2::zeros();
        assert!(f.update(&mut w, &Vector2::new(0.5, 0.25), 0.1, &cfg));
        let w_hand = Vector2::new(0.1594896331738437, 0.07974481658692185);
        let p_hand = Matrix2::new(
            212.5518341307815,
            -398.72408293460926,
            -398.72408293460926,
            810.6379585326954,
        );
        assert!(
            (w - w_hand).abs().max() < crate::real::tol(1e-12),
            "w = {w}"
        );
        assert!(
            (f.p - p_hand).abs().max() < crate::real::tol(1e-9),
            "P = {}",
            f.p
        );
    }

    #[test]
    fn scalar_step_equals_the_hand_computation() {
        // P = 1000, H = 0.5, R = 1: K = 500 / 251, w = 2 K, P = 1000 - 250000/251 + 10.
        let cfg = EkfConfig::default();
        let mut f = NeuronFilter::<1>::new(&cfg);
        let mut w = SVector::<Real, 1>::new(0.0);
        assert!(f.update(&mut w, &SVector::<Real, 1>::new(0.5), 2.0, &cfg));
        assert!((w[0] - 1000.0 / 251.0).abs() < crate::real::tol(1e-12));
        assert!((f.p[(0, 0)] - (1010.0 - 250000.0 / 251.0)).abs() < crate::real::tol(1e-9));
    }

    #[test]
    fn eigenvalue_clamp_respects_both_bounds() {
        let p = Matrix2::new(5e4, 1e2, 1e2, 1e-9);
        let c = clamp_eigenvalues(&p, 1e-6, 1e4);
        let eig = nalgebra::linalg::SymmetricEigen::new(c);
        for l in eig.eigenvalues.iter() {
            assert!(*l >= 1e-6 * 0.999 && *l <= 1e4 * 1.000001, "{l}");
        }
        assert_eq!(c[(0, 1)], c[(1, 0)]);
    }

    #[test]
    fn non_finite_inputs_change_nothing() {
        let cfg = EkfConfig::default();
        let mut f = NeuronFilter::<2>::new(&cfg);
        let before = f;
        let mut w = Vector2::new(0.3, 0.4);
        assert!(!f.update(&mut w, &Vector2::new(Real::NAN, 0.1), 0.1, &cfg));
        assert!(!f.update(&mut w, &Vector2::new(0.1, 0.1), Real::INFINITY, &cfg));
        assert_eq!(f, before);
        assert_eq!(w, Vector2::new(0.3, 0.4));
    }
}
