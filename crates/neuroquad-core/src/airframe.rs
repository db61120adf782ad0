//! Bringing a controller to an airframe: the limits and gains a controller is built with,
//! derived from the vehicle's parameters ([`Params`]) and its control period, so that a
//! controller tuned on Table II's Qball-X4 at `Ts = 20 ms` flies another vehicle at another
//! rate without hand-set numbers.
//!
//! Three rules, each the identity on the vehicle and period the presets were tuned on
//! ([`REFERENCE`], the Qball-X4 at 20 ms), so the paper's runs are unchanged bit for bit:
//!
//! * **Moment budget** ([`moment_authority`]): the largest roll or pitch moment the rotors can
//!   make, `L Tmax` for `+` (one rotor of the axis' pair at `Tmax`, the other at zero) and
//!   `sqrt 2 L Tmax` for `X` (two rotors on a side at `Tmax`, the other two at zero). A budget
//!   tuned on the reference keeps its share of that authority: `tau' = tau M(airframe) / M(ref)`
//!   ([`moment_budget`]; the 1 N m of `neural-smc` is a third of the Qball's 3 N m, and the
//!   same share of a Crazyflie's 8.7 mN m is 2.9 mN m). The authority is the geometry's and
//!   the rotors', not the mass's: a controller that believes a heavier vehicle keeps its budget.
//! * **Tilt limit** ([`tilt_limit`]): at most [`TILT_CAP`] (45 deg), and at most the tilt at
//!   which [`LIFT_SHARE`] (70 %) of the total thrust still holds the weight,
//!   `acos(m g / (0.7 * 4 Tmax))`: the other 30 % stays for the moments. The Qball
//!   (thrust-to-weight 4.3) keeps 45 deg; a Crazyflie (1.95) gets 43 deg.
//! * **Per-step gains** ([`contraction`], [`blend`]): a gain that contracts an error by `k` per
//!   step of `Ts` has the time constant `-Ts / ln k`; the same time constant at `Ts'` is
//!   `k' = k^(Ts' / Ts)`. A blend gain `L` (`x <- x + L (y - x)`) leaves `1 - L` per step, so
//!   `L' = 1 - (1 - L)^(Ts' / Ts)`. A count of steps keeps its duration ([`steps`]).
//!
//! Controllers whose gains are already physical (natural frequencies, damping ratios, time
//! constants: `se3`, `se3-tuned`, `indi`) take only the tilt limit; the block-control gains of
//! `neural-smc` and its presets are per-step contractions and take all three
//! ([`neural_smc`]). The simulator applies these where it builds a controller for a scenario,
//! under the keys the scenario writes (a key it writes wins).

use crate::real::{self, Real};

use crate::neural::NeuralSmcConfig;
use crate::params::{Layout, Params, QBALL_X4};

/// The vehicle and period the presets' gains and budgets were tuned on: Table II at 20 ms.
pub const REFERENCE: Params = QBALL_X4;

/// Largest tilt limit derived for any airframe, rad (45 deg, the paper's limit).
pub const TILT_CAP: Real = real::consts::FRAC_PI_4;

/// Share of the total rotor thrust that may go to holding the weight at the tilt limit; the
/// rest stays for the moments that hold the attitude there.
pub const LIFT_SHARE: Real = 0.7;

/// The largest roll or pitch moment the rotors can make with each in `[0, Tmax]`, N m:
/// `L Tmax` for `+`, `sqrt 2 L Tmax` for `X`.
pub fn moment_authority(p: &Params) -> Real {
    let pair = p.arm * p.thrust_max;
    match p.layout {
        Layout::Plus => pair,
        Layout::X => real::consts::SQRT_2 * pair,
    }
}

/// A moment budget `tau` tuned on [`REFERENCE`], carried to the airframe `p`: the same share
/// of its [`moment_authority`], N m.
pub fn moment_budget(tau: Real, p: &Params) -> Real {
    let ratio = moment_authority(p) / moment_authority(&REFERENCE);
    if ratio == 1.0 || !ratio.is_finite() {
        tau
    } else {
        tau * ratio
    }
}

/// The tilt limit of the airframe `p`, rad: [`TILT_CAP`], or less when the thrust-to-weight
/// ratio is too low for [`LIFT_SHARE`] of the thrust to hold the weight that far over.
pub fn tilt_limit(p: &Params) -> Real {
    let total = 4.0 * p.thrust_max * LIFT_SHARE;
    let c = p.mass * p.gravity / total;
    if !c.is_finite() || c <= real::cos(TILT_CAP) {
        TILT_CAP
    } else if c < 1.0 {
        real::acos(c)
    } else {
        // Less than the weight in the lift share: the vehicle barely hovers, and a small
        // tilt (0.1 rad) is what it can afford.
        0.1
    }
}

/// The control period over the period the gains were tuned at, `Ts' / Ts_ref` (1 at the reference period).
fn period_ratio(p: &Params) -> Real {
    p.ts / REFERENCE.ts
}

/// A per-step contraction `k` in `[0, 1)` tuned at [`REFERENCE`]'s period, with the same
/// time constant at the period of `p`: `k^(Ts / Ts_ref)`.
pub fn contraction(k: Real, p: &Params) -> Real {
    let a = period_ratio(p);
    if a == 1.0 || k.is_nan() || k <= 0.0 {
        k
    } else {
        real::pow(k, a)
    }
}

/// A per-step blend gain `l` in `(0, 1]` tuned at [`REFERENCE`]'s period, with the same time
/// constant at the period of `p`: `1 - (1 - l)^(Ts / Ts_ref)`.
pub fn blend(l: Real, p: &Params) -> Real {
    let a = period_ratio(p);
    if a == 1.0 || l.is_nan() || l >= 1.0 {
        l
    } else {
        1.0 - real::pow(1.0 - l, a)
    }
}

/// A count of steps at [`REFERENCE`]'s period, as the count that lasts as long at the period
/// of `p` (at least one when `n` is not zero).
pub fn steps(n: u32, p: &Params) -> u32 {
    let a = period_ratio(p);
    if a == 1.0 || n == 0 {
        return n;
    }
    let scaled = real::round(n as Real / a);
    if scaled >= u32::MAX as Real {
        u32::MAX
    } else {
        (scaled as u32).max(1)
    }
}

/// `neural-smc`'s configuration `c` (tuned on [`REFERENCE`]) for the airframe and period `p`:
/// the block gains `K1`, `K2`, `k3` and the reaching laws by [`contraction`], the rate
/// observer's gain and the tilt-rate feed-forward's feedback share by [`blend`] (the share
/// moves block A's feed-forward reference that part of the way from the path's rate to the
/// reference's new value each step; a share kept at its 20 ms value lets the references'
/// differentiated feedback through several times as often and drives a slow horizontal
/// oscillation on the `crazyflie` at 500 Hz), the warm-up by [`steps`], the moment budget by
/// [`moment_budget`] and the tilt limit by [`tilt_limit`] (never above the preset's). The
/// identifier's EKF settings (per-step covariances) are kept as they are.
pub fn neural_smc(c: NeuralSmcConfig, p: &Params) -> NeuralSmcConfig {
    let mut out = c;
    out.gains.k1 = c.gains.k1.map(|k| contraction(k, p));
    out.gains.k2 = c.gains.k2.map(|k| contraction(k, p));
    out.gains.k3 = contraction(c.gains.k3, p);
    out.reaching_rot = c.reaching_rot.map(|k| contraction(k, p));
    out.reaching_climb = contraction(c.reaching_climb, p);
    out.rate_observer_gain = blend(c.rate_observer_gain, p);
    out.tilt_rate_feedback_share = blend(c.tilt_rate_feedback_share, p);
    out.warmup_steps = steps(c.warmup_steps, p);
    out.tau_max_nm = moment_budget(c.tau_max_nm, p);
    out.tilt_max_rad = c.tilt_max_rad.min(tilt_limit(p));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const CRAZYFLIE: Params = Params {
        inertia: [1.43e-5, 1.43e-5, 2.89e-5],
        mass: 0.03,
        thrust_max: 0.14375,
        k_s: 0.0339,
        arm: 0.043,
        rotor_height: 0.0,
        gravity: 9.81,
        ts: 0.005,
        layout: Layout::X,
    };

    #[test]
    fn the_reference_is_left_exactly_as_it_is() {
        let c = NeuralSmcConfig::vehicle();
        assert_eq!(neural_smc(c, &REFERENCE), c);
        let c = NeuralSmcConfig::default();
        assert_eq!(neural_smc(c, &REFERENCE), c);
        assert_eq!(tilt_limit(&REFERENCE), TILT_CAP);
    }

    #[test]
    fn a_contraction_keeps_its_time_constant() {
        let mut p = REFERENCE;
        p.ts = 0.005;
        let k = 0.8;
        let tau = -0.02 / real::log(k);
        let k2 = contraction(k, &p);
        assert!((-0.005 / real::log(k2) - tau).abs() < crate::real::tol(1e-12));
        // Four steps of 5 ms leave what one step of 20 ms left.
        assert!((k2.powi(4) - k).abs() < crate::real::tol(1e-12));
        let l = blend(0.3, &p);
        assert!(((1.0 - l).powi(4) - 0.7).abs() < crate::real::tol(1e-12));
        assert_eq!(steps(5, &p), 20);
        assert_eq!(contraction(0.0, &p), 0.0);
    }

    #[test]
    fn the_tilt_rate_feedback_share_is_a_per_step_blend() {
        // 0.317 a 20 ms step is 1 - 0.683^0.1 = 0.0374 a 2 ms step: ten steps leave 0.683.
        let c = NeuralSmcConfig::vehicle();
        let p = Params {
            ts: 0.002,
            ..CRAZYFLIE
        };
        let s = neural_smc(c, &p).tilt_rate_feedback_share;
        assert!(
            ((1.0 - s).powi(10) - (1.0 - c.tilt_rate_feedback_share)).abs()
                < crate::real::tol(1e-12)
        );
        assert!((s - 0.0374).abs() < crate::real::tol(1e-4), "{s}");
    }

    #[test]
    fn the_crazyflie_gets_its_own_budget_and_tilt() {
        // sqrt 2 L Tmax = 8.74 mN m, a third of it 2.91 mN m.
        let m = moment_authority(&CRAZYFLIE);
        let want = real::consts::SQRT_2 * 0.043 * 0.14375;
        assert!((m - want).abs() < crate::real::tol(1e-15), "{m}");
        assert!((moment_authority(&REFERENCE) - 3.0).abs() < crate::real::tol(1e-12));
        let tau = moment_budget(1.0, &CRAZYFLIE);
        assert!((tau - want / 3.0).abs() < crate::real::tol(1e-12) && tau < 0.003);
        // The X allocation makes exactly that moment with rotors 1 and 3 at Tmax.
        let w = crate::mixer::mix(
            &CRAZYFLIE,
            &crate::state::Thrusts([0.14375, 0.0, 0.14375, 0.0]),
        );
        assert!((w.roll - m).abs() < crate::real::tol(1e-15));
        // The believed mass does not move the budget.
        let heavy = Params {
            mass: 0.04,
            ..CRAZYFLIE
        };
        assert_eq!(moment_budget(1.0, &heavy), tau);
        // acos(0.2943 / (0.7 * 0.575)) = 43.0 deg.
        let tilt = tilt_limit(&CRAZYFLIE).to_degrees();
        assert!((tilt - 43.0).abs() < 0.1, "{tilt}");
        // The + layout of the same vehicle has 1/sqrt 2 of the X authority.
        let plus = Params {
            layout: Layout::Plus,
            ..CRAZYFLIE
        };
        assert!(
            (moment_authority(&plus) * real::consts::SQRT_2 - m).abs() < crate::real::tol(1e-15)
        );
    }

    #[test]
    fn a_vehicle_that_barely_hovers_is_limited_to_a_small_tilt() {
        let p = Params {
            thrust_max: 4.0,
            ..REFERENCE
        };
        assert!(tilt_limit(&p) <= 0.1);
    }
}
