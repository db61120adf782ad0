//! Run metrics: what `summary.json` reports. Every metric is scored over the documented window
//! `t >= settle_s` (the join onto the reference is not the controller's tracking performance):
//! tracking errors, tilt, thrust extremes, saturation, thrust steps, identification. The
//! actuator extremes of the whole run are kept as well, under names that say so
//! (`thrust_max_whole_run_n`, ...): a thrust spike during the join is still a thrust spike.
//!
//! Periodic references ([`Metrics::with_laps`]) are also scored lap by lap: lap `i` is
//! `[settle_s + i P, settle_s + (i + 1) P)` with `P` the path's period, and only laps flown to
//! their end are reported (`lap_rmse_m`), so an on-line learning controller's improvement from
//! one lap of the same path to the next is visible.
//!
//! Identification error compares the identifier's one-step prediction of `x_{k+1}` (made at `k`
//! with the inputs it commanded) with the true state at `k+1`, per state group, in the group's
//! own units (rad, rad/s, m, m/s). Estimation error compares the state the controller received
//! at `k` (the estimator's output) with the true state at `k`, in the same groups.

use nalgebra::Vector3;
use neuroquad_core::math::wrap_pi;
use neuroquad_core::reference::RefPoint;
use neuroquad_core::state::{State, Thrusts};
use serde::Serialize;

/// Root-mean-square error per state group (identification: `ident_rmse`; estimation:
/// `est_rmse`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct IdentRmse {
    /// phi, theta, psi, rad.
    pub attitude_rad: f64,
    /// p, q, r, rad/s.
    pub rates_rad_s: f64,
    /// x, y, z, m.
    pub position_m: f64,
    /// u, v, w, m/s.
    pub velocity_m_s: f64,
}

/// The mean per-rotor thrust while the vehicle carried one mass (between mass events).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MassPhase {
    /// True mass during the phase, kg.
    pub mass_kg: f64,
    /// Start of the phase, s.
    pub t_start_s: f64,
    /// End of the phase, s.
    pub t_end_s: f64,
    /// Mean of the four rotors' thrust over the phase (after `settle_s`, and skipping the first
    /// 5 s after the change, so the transient does not bias it), N.
    pub thrust_mean_n: f64,
}

/// Accumulates the metrics step by step, without allocating per step.
#[derive(Debug, Clone)]
pub struct Metrics {
    settle_s: f64,
    n_scored: usize,
    pos_sq: f64,
    pos_max: f64,
    axis_sq: Vector3<f64>,
    yaw_sq: f64,
    /// Over the window `t >= settle_s`.
    window: Extremes,
    /// Over the whole run, from `t = 0`.
    whole: Extremes,
    ident_sq: [f64; 4],
    n_ident: usize,
    est_sq: [f64; 4],
    n_est: usize,
    phases: Vec<MassPhase>,
    phase_sum: f64,
    phase_n: usize,
    last_thrusts: Option<Thrusts>,
    step_sum: f64,
    step_n: usize,
    lap_period: Option<f64>,
    /// Per lap: sum of squared position errors (the laps scored so far); becomes the report's
    /// `lap_rmse_m` in place, so finishing a run allocates no more than it did at the start.
    laps: Vec<f64>,
    /// Per lap: the samples scored.
    lap_n: Vec<usize>,
}

/// The laps of a path repeating every `period_s` flown to their end by `t_end_s` when laps
/// start at `settle_s`: lap `i` ends at `settle_s + (i + 1) period_s <= t_end_s`.
pub fn complete_laps(settle_s: f64, t_end_s: f64, period_s: f64) -> usize {
    if !(period_s.is_finite() && period_s > 0.0) {
        return 0;
    }
    // The 1e-9 guards an end that lands on a lap boundary by rounding.
    ((t_end_s - settle_s) / period_s + 1e-9).floor().max(0.0) as usize
}

/// Tilt, thrust extremes and saturation over a span of steps.
#[derive(Debug, Clone, Copy)]
struct Extremes {
    tilt_max: f64,
    thrust_max: f64,
    thrust_min: f64,
    steps: usize,
    saturated: usize,
}

impl Extremes {
    const EMPTY: Extremes = Extremes {
        tilt_max: 0.0,
        thrust_max: f64::NEG_INFINITY,
        thrust_min: f64::INFINITY,
        steps: 0,
        saturated: 0,
    };

    fn add(&mut self, tilt: f64, thrusts: &Thrusts, saturated: bool) {
        self.steps += 1;
        self.saturated += saturated as usize;
        self.thrust_max = self.thrust_max.max(thrusts.max());
        self.thrust_min = self.thrust_min.min(thrusts.min());
        self.tilt_max = self.tilt_max.max(tilt);
    }

    /// `(max tilt deg, thrust max, thrust min, saturated fraction)`; NaN for an empty span.
    fn report(&self) -> (f64, f64, f64, f64) {
        if self.steps == 0 {
            return (f64::NAN, f64::NAN, f64::NAN, f64::NAN);
        }
        (
            self.tilt_max.to_degrees(),
            self.thrust_max,
            self.thrust_min,
            self.saturated as f64 / self.steps as f64,
        )
    }
}

/// Seconds after a mass change that the per-phase mean thrust skips.
const PHASE_SKIP_S: f64 = 5.0;

impl Metrics {
    /// Start accumulating; tracking is scored from `settle_s` on. `mass_kg` is the initial mass.
    pub fn new(settle_s: f64, mass_kg: f64) -> Self {
        Metrics {
            settle_s,
            n_scored: 0,
            pos_sq: 0.0,
            pos_max: 0.0,
            axis_sq: Vector3::zeros(),
            yaw_sq: 0.0,
            window: Extremes::EMPTY,
            whole: Extremes::EMPTY,
            ident_sq: [0.0; 4],
            n_ident: 0,
            est_sq: [0.0; 4],
            n_est: 0,
            phases: vec![MassPhase {
                mass_kg,
                t_start_s: 0.0,
                t_end_s: 0.0,
                thrust_mean_n: f64::NAN,
            }],
            phase_sum: 0.0,
            phase_n: 0,
            last_thrusts: None,
            step_sum: 0.0,
            step_n: 0,
            lap_period: None,
            laps: Vec::new(),
            lap_n: Vec::new(),
        }
    }

    /// Also score the position error lap by lap, for a path that repeats every `period_s`
    /// seconds (`None` or a non-positive period: no laps), in a run that ends at `t_end_s`.
    /// The laps' accumulators are reserved here, so the loop never allocates.
    pub fn with_laps(mut self, period_s: Option<f64>, t_end_s: f64) -> Self {
        self.lap_period = period_s.filter(|p| p.is_finite() && *p > 0.0);
        if let Some(p) = self.lap_period {
            let laps = ((t_end_s - self.settle_s).max(0.0) / p).ceil();
            // A huge count (a tiny period) only loses the reservation, not correctness.
            if laps.is_finite() && laps < 1e6 {
                self.laps.reserve(laps as usize + 1);
                self.lap_n.reserve(laps as usize + 1);
            }
        }
        self
    }

    /// The true mass changed at `t`.
    pub fn mass_changed(&mut self, t: f64, mass_kg: f64) {
        self.close_phase(t);
        self.phases.push(MassPhase {
            mass_kg,
            t_start_s: t,
            t_end_s: t,
            thrust_mean_n: f64::NAN,
        });
    }

    fn close_phase(&mut self, t: f64) {
        if let Some(p) = self.phases.last_mut() {
            p.t_end_s = t;
            p.thrust_mean_n = if self.phase_n > 0 {
                self.phase_sum / self.phase_n as f64
            } else {
                f64::NAN
            };
        }
        self.phase_sum = 0.0;
        self.phase_n = 0;
    }

    /// Score step `k` at time `t`: the true state, the reference, the thrusts applied over the
    /// coming period, whether they were cut, and the prediction of this state made one step ago.
    pub fn record(
        &mut self,
        t: f64,
        x: &State,
        r: &RefPoint,
        thrusts: &Thrusts,
        saturated: bool,
        predicted: Option<&State>,
    ) {
        let tilt = (x.phi.cos() * x.theta.cos()).clamp(-1.0, 1.0).acos();
        self.whole.add(tilt, thrusts, saturated);
        let last = self.last_thrusts.replace(*thrusts);
        if t + 1e-9 < self.settle_s {
            return;
        }
        self.window.add(tilt, thrusts, saturated);
        if let Some(prev) = last {
            for (a, b) in thrusts.0.iter().zip(prev.0.iter()) {
                self.step_sum += (a - b).abs();
            }
            self.step_n += 4;
        }
        let e = x.position() - r.pos;
        let en = e.norm();
        if let Some(period) = self.lap_period {
            // The 1e-9 guards a sample that lands on a lap boundary by rounding.
            let lap = ((t - self.settle_s) / period + 1e-9).floor().max(0.0) as usize;
            if self.laps.len() <= lap {
                self.laps.resize(lap + 1, 0.0);
                self.lap_n.resize(lap + 1, 0);
            }
            self.laps[lap] += en * en;
            self.lap_n[lap] += 1;
        }
        self.n_scored += 1;
        self.pos_sq += en * en;
        self.pos_max = self.pos_max.max(en);
        self.axis_sq += e.component_mul(&e);
        let ey = wrap_pi(x.psi - r.yaw);
        self.yaw_sq += ey * ey;
        let phase_start = self.phases.last().map_or(0.0, |p| p.t_start_s);
        if t >= phase_start + PHASE_SKIP_S {
            self.phase_sum += thrusts.total() / 4.0;
            self.phase_n += 1;
        }
        if let Some(p) = predicted {
            add_group_errors(&mut self.ident_sq, x, p);
            self.n_ident += 1;
        }
    }

    /// Score the estimate `est` the controller received at `t` against the true state `x`
    /// (scored from `settle_s` on).
    pub fn record_estimate(&mut self, t: f64, x: &State, est: &State) {
        if t + 1e-9 < self.settle_s {
            return;
        }
        add_group_errors(&mut self.est_sq, x, est);
        self.n_est += 1;
    }

    /// Finish at time `t_end` and produce the numbers.
    pub fn finish(mut self, t_end: f64) -> MetricsReport {
        self.close_phase(t_end);
        let n = self.n_scored.max(1) as f64;
        let ident = group_rmse(&self.ident_sq, self.n_ident);
        let est = group_rmse(&self.est_sq, self.n_est);
        let scored = self.n_scored > 0;
        let nan_if = |v: f64| if scored { v } else { f64::NAN };
        let lap_rmse_m = match self.lap_period {
            Some(period) => {
                let complete = complete_laps(self.settle_s, t_end, period);
                let mut laps = core::mem::take(&mut self.laps);
                laps.truncate(complete);
                for (sq, n) in laps.iter_mut().zip(&self.lap_n) {
                    *sq = (*sq / (*n).max(1) as f64).sqrt();
                }
                laps
            }
            None => Vec::new(),
        };
        let (tilt, thrust_max, thrust_min, saturated) = self.window.report();
        let (tilt_all, thrust_max_all, thrust_min_all, saturated_all) = self.whole.report();
        MetricsReport {
            pos_rmse_m: nan_if((self.pos_sq / n).sqrt()),
            pos_max_err_m: nan_if(self.pos_max),
            pos_rmse_axis_m: [
                nan_if((self.axis_sq.x / n).sqrt()),
                nan_if((self.axis_sq.y / n).sqrt()),
                nan_if((self.axis_sq.z / n).sqrt()),
            ],
            yaw_rmse_deg: nan_if((self.yaw_sq / n).sqrt().to_degrees()),
            max_tilt_deg: tilt,
            thrust_max_n: thrust_max,
            thrust_min_n: thrust_min,
            thrust_step_mean_n: if self.step_n > 0 {
                self.step_sum / self.step_n as f64
            } else {
                f64::NAN
            },
            saturated_frac: saturated,
            max_tilt_whole_run_deg: tilt_all,
            thrust_max_whole_run_n: thrust_max_all,
            thrust_min_whole_run_n: thrust_min_all,
            saturated_frac_whole_run: if self.whole.steps > 0 {
                saturated_all
            } else {
                0.0
            },
            ident_rmse: ident,
            est_rmse: est,
            mass_phases: self.phases,
            scored_steps: self.n_scored,
            lap_rmse_m,
        }
    }
}

/// The finished metrics of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricsReport {
    /// Position error RMS (Euclidean) over t >= settle_s, m.
    pub pos_rmse_m: f64,
    /// Largest position error over t >= settle_s, m.
    pub pos_max_err_m: f64,
    /// Per-axis RMS `[x, y, z]`, m.
    pub pos_rmse_axis_m: [f64; 3],
    /// Yaw error RMS (wrapped), degrees.
    pub yaw_rmse_deg: f64,
    /// Largest tilt `acos(cos phi cos theta)` over t >= settle_s, degrees.
    pub max_tilt_deg: f64,
    /// Largest rotor thrust delivered over t >= settle_s, N.
    pub thrust_max_n: f64,
    /// Smallest rotor thrust delivered over t >= settle_s, N.
    pub thrust_min_n: f64,
    /// Smoothness of the command: mean over steps and rotors of `|T_k − T_{k−1}|` for the steps
    /// scored (t >= settle_s, each against the step before it), N.
    pub thrust_step_mean_n: f64,
    /// Fraction of the steps over t >= settle_s whose request had to be cut to fit the limits.
    pub saturated_frac: f64,
    /// Largest tilt over the whole run (the join included), degrees.
    pub max_tilt_whole_run_deg: f64,
    /// Largest rotor thrust over the whole run, N.
    pub thrust_max_whole_run_n: f64,
    /// Smallest rotor thrust over the whole run, N.
    pub thrust_min_whole_run_n: f64,
    /// Fraction of all steps whose request was cut.
    pub saturated_frac_whole_run: f64,
    /// Identification error, for controllers with an identifier.
    pub ident_rmse: Option<IdentRmse>,
    /// Estimation error of the state the controller received (`None` when it received the
    /// truth).
    pub est_rmse: Option<IdentRmse>,
    /// Mean thrust per mass phase.
    pub mass_phases: Vec<MassPhase>,
    /// Steps that entered the tracking scores.
    pub scored_steps: usize,
    /// Position error RMS of each lap of a periodic path flown to its end, m (empty for paths
    /// that do not repeat).
    pub lap_rmse_m: Vec<f64>,
}

/// Add the squared error of `est` against `x` per state group (attitude wrapped) to `sq`.
fn add_group_errors(sq: &mut [f64; 4], x: &State, est: &State) {
    let d = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm_squared();
    sq[0] += d(
        Vector3::new(
            wrap_pi(x.phi - est.phi),
            wrap_pi(x.theta - est.theta),
            wrap_pi(x.psi - est.psi),
        ),
        Vector3::zeros(),
    );
    sq[1] += d(x.rates(), est.rates());
    sq[2] += d(x.position(), est.position());
    sq[3] += d(x.velocity_body(), est.velocity_body());
}

/// Per group: RMS over `n` samples of the 3-vector's norm, divided by sqrt(3) so the number
/// reads as a per-component RMS (`None` without samples).
fn group_rmse(sq: &[f64; 4], n: usize) -> Option<IdentRmse> {
    (n > 0).then(|| {
        let m = (n * 3) as f64;
        IdentRmse {
            attitude_rad: (sq[0] / m).sqrt(),
            rates_rad_s: (sq[1] / m).sqrt(),
            position_m: (sq[2] / m).sqrt(),
            velocity_m_s: (sq[3] / m).sqrt(),
        }
    })
}

#[cfg(test)]
mod tests {
    //! Known signals with known scores: RMSE, maxima, the settle window, wrapping, phases.
    use super::*;

    const TS: f64 = 0.02;

    fn at(p: [f64; 3], psi: f64) -> State {
        State::at_rest(Vector3::from(p), psi)
    }

    /// 500 steps before settle_s = 10 s (huge errors, a thrust spike, saturation, a tilt) and
    /// 1000 scored steps with error norms alternating 3 and 4 m.
    fn flown() -> MetricsReport {
        let mut m = Metrics::new(10.0, 1.4);
        let r = RefPoint::hold(Vector3::zeros(), 0.0);
        for k in 0..1500 {
            let t = k as f64 * TS;
            if k < 500 {
                let mut x = at([100.0, 0.0, 0.0], 1.0);
                x.phi = 0.5; // 28.6 deg during the join
                m.record(t, &x, &r, &Thrusts([14.0, 0.5, 3.5, 3.5]), true, None);
            } else {
                let (e, thrust) = if k % 2 == 0 {
                    ([0.0, 3.0, 0.0], 3.0)
                } else {
                    ([0.0, 0.0, 4.0], 4.0)
                };
                let mut x = at(e, 0.01);
                x.theta = 0.1;
                m.record(t, &x, &r, &Thrusts::uniform(thrust), false, None);
            }
        }
        m.finish(1500.0 * TS)
    }

    #[test]
    fn tracking_errors_are_the_rms_and_max_over_the_window() {
        let r = flown();
        assert_eq!(r.scored_steps, 1000);
        // sqrt((9 + 16) / 2) and 4: the join's 100 m errors do not count.
        assert!(
            (r.pos_rmse_m - 12.5f64.sqrt()).abs() < 1e-12,
            "{}",
            r.pos_rmse_m
        );
        assert_eq!(r.pos_max_err_m, 4.0);
        let axis = r.pos_rmse_axis_m;
        assert_eq!(axis[0], 0.0);
        assert!((axis[1] - 4.5f64.sqrt()).abs() < 1e-12, "{axis:?}");
        assert!((axis[2] - 8.0f64.sqrt()).abs() < 1e-12, "{axis:?}");
        assert!((r.yaw_rmse_deg - 0.01f64.to_degrees()).abs() < 1e-12);
    }

    #[test]
    fn tilt_thrust_and_saturation_use_the_window_and_the_whole_run_says_so() {
        let r = flown();
        assert!((r.max_tilt_deg - 0.1f64.to_degrees()).abs() < 1e-12);
        assert_eq!((r.thrust_min_n, r.thrust_max_n), (3.0, 4.0));
        assert_eq!(r.saturated_frac, 0.0);
        // The join's spike, dip, tilt and saturation are kept under their own names.
        assert!((r.max_tilt_whole_run_deg - 0.5f64.to_degrees()).abs() < 1e-12);
        assert_eq!(
            (r.thrust_min_whole_run_n, r.thrust_max_whole_run_n),
            (0.5, 14.0)
        );
        assert!((r.saturated_frac_whole_run - 500.0 / 1500.0).abs() < 1e-15);
        // Thrust steps: 1 N on every rotor at every scored step after the first, which steps
        // from the join's last command (|3-14| + |3-0.5| + |3-3.5| + |3-3.5| over four rotors).
        let first = (11.0 + 2.5 + 0.5 + 0.5) / 4.0;
        let want = (first + 999.0) / 1000.0;
        assert!(
            (r.thrust_step_mean_n - want).abs() < 1e-12,
            "{}",
            r.thrust_step_mean_n
        );
    }

    #[test]
    fn yaw_errors_are_wrapped() {
        let mut m = Metrics::new(0.0, 1.4);
        let r = RefPoint::hold(Vector3::zeros(), -3.1);
        m.record(
            0.0,
            &at([0.0; 3], 3.1),
            &r,
            &Thrusts::uniform(3.5),
            false,
            None,
        );
        let e = (std::f64::consts::TAU - 6.2).to_degrees();
        assert!((m.finish(TS).yaw_rmse_deg - e).abs() < 1e-9);
    }

    #[test]
    fn identification_error_is_a_per_component_rms_per_group() {
        let mut m = Metrics::new(0.0, 1.4);
        let r = RefPoint::hold(Vector3::zeros(), 0.0);
        let x = at([1.0, 2.0, 3.0], 0.0);
        let mut p = x;
        p.x += 0.3;
        p.y -= 0.4;
        p.q += 0.6;
        for k in 0..10 {
            m.record(
                k as f64 * TS,
                &x,
                &r,
                &Thrusts::uniform(3.5),
                false,
                Some(&p),
            );
        }
        let id = m.finish(0.2).ident_rmse.unwrap();
        assert!((id.position_m - (0.25f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!((id.rates_rad_s - (0.36f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!((id.attitude_rad, id.velocity_m_s), (0.0, 0.0));
        assert!(Metrics::new(0.0, 1.4).finish(0.0).ident_rmse.is_none());
    }

    #[test]
    fn mass_phases_average_the_thrust_after_the_skip() {
        let mut m = Metrics::new(0.0, 1.4);
        let r = RefPoint::hold(Vector3::zeros(), 0.0);
        let x = at([0.0; 3], 0.0);
        for k in 0..2000 {
            let t = k as f64 * TS;
            if k == 1000 {
                m.mass_changed(t, 1.75);
            }
            // 10 N during the 5 s after each change (skipped), then 3.5 / 4.375 N.
            let since = if k < 1000 { t } else { t - 20.0 };
            let loaded = k >= 1000;
            let v = if since < PHASE_SKIP_S - 1e-9 {
                10.0
            } else if loaded {
                4.375
            } else {
                3.5
            };
            m.record(t, &x, &r, &Thrusts::uniform(v), false, None);
        }
        let ph = m.finish(40.0).mass_phases;
        assert_eq!(ph.len(), 2);
        assert_eq!(
            (ph[0].mass_kg, ph[0].t_start_s, ph[0].t_end_s),
            (1.4, 0.0, 20.0)
        );
        assert_eq!(
            (ph[1].mass_kg, ph[1].t_start_s, ph[1].t_end_s),
            (1.75, 20.0, 40.0)
        );
        assert!(
            (ph[0].thrust_mean_n - 3.5).abs() < 1e-12,
            "{}",
            ph[0].thrust_mean_n
        );
        assert!(
            (ph[1].thrust_mean_n - 4.375).abs() < 1e-12,
            "{}",
            ph[1].thrust_mean_n
        );
    }

    #[test]
    fn nothing_scored_is_nan_not_zero() {
        let mut m = Metrics::new(100.0, 1.4);
        let r = RefPoint::hold(Vector3::zeros(), 0.0);
        m.record(
            0.0,
            &at([1.0, 0.0, 0.0], 0.0),
            &r,
            &Thrusts::uniform(3.0),
            true,
            None,
        );
        let out = m.finish(TS);
        assert!(
            out.pos_rmse_m.is_nan() && out.thrust_max_n.is_nan() && out.saturated_frac.is_nan()
        );
        assert_eq!(out.thrust_max_whole_run_n, 3.0);
        assert_eq!(out.saturated_frac_whole_run, 1.0);
    }
}
