//! The record of one run that `summary.json` holds (`docs/src/reference/outputs.md`). Keys appear
//! in the documented order; extra keys follow the documented ones. NaN (nothing scored) serialises
//! as
//! `null`. Which of its numbers are metrics (their units, meanings, and every file and figure
//! they appear in) is declared once, in [`table`](crate::eval::table); a new field here needs a
//! row there, or the table's test fails.

use crate::eval::metrics::{IdentRmse, MassPhase};
use crate::runner::{CostSplit, EstimatorKind, RunOutcome, Simulation};
use neuroquad_core::Controller;
use serde::Serialize;
use std::collections::BTreeMap;

/// One run's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Controller name.
    pub controller: String,
    /// The run's seed.
    pub seed: u64,
    /// Scenario duration, s.
    pub duration_s: f64,
    /// Control steps flown.
    pub steps: usize,
    /// Position RMSE over t >= settle_s, m.
    pub pos_rmse_m: f64,
    /// Largest position error over t >= settle_s, m.
    pub pos_max_err_m: f64,
    /// Start of scoring, s.
    pub settle_s: f64,
    /// Yaw RMSE over t >= settle_s, degrees.
    pub yaw_rmse_deg: f64,
    /// Largest tilt over t >= settle_s, degrees.
    pub max_tilt_deg: f64,
    /// Largest rotor thrust over t >= settle_s, N.
    pub thrust_max_n: f64,
    /// Smallest rotor thrust over t >= settle_s, N.
    pub thrust_min_n: f64,
    /// Fraction of the steps over t >= settle_s with a saturated allocation.
    pub saturated_frac: f64,
    /// Identification RMSE per state group (`null` for controllers without an identifier).
    pub ident_rmse: Option<IdentRmse>,
    /// Estimation RMSE per state group: the state the controller received against the truth,
    /// over t >= settle_s. Absent when the controller received the true state (`[estimator]
    /// kind = "truth"`: nothing to score), so the paper scenarios' files keep their keys.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub est_rmse: Option<IdentRmse>,
    /// Wall-clock time of the closed loop, s.
    pub wall_s: f64,
    /// True when the whole duration was flown.
    pub completed: bool,
    /// Why the run stopped early.
    pub error: Option<String>,
    /// Every plant and controller parameter the run used.
    pub params: BTreeMap<String, f64>,
    /// Per-axis position RMSE `[x, y, z]`, m.
    pub pos_rmse_axis_m: [f64; 3],
    /// Mean per-rotor thrust for each mass the vehicle carried.
    pub mass_phases: Vec<MassPhase>,
    /// Peak speed of the reference, m/s.
    pub ref_peak_speed_m_s: f64,
    /// Peak acceleration of the reference, m/s².
    pub ref_peak_accel_m_s2: f64,
    /// Peak vertical acceleration of the reference, m/s².
    pub ref_peak_vertical_accel_m_s2: f64,
    /// Simulated time flown, s.
    pub sim_s: f64,
    /// Control steps per wall-clock second.
    pub steps_per_s: f64,
    /// Where the wall time went.
    pub cost_s: CostSplit,
    /// Mean over steps (t >= settle_s) and rotors of `|T_k − T_{k−1}|`, N.
    pub thrust_step_mean_n: f64,
    /// Largest tilt over the whole run (the join included), degrees.
    pub max_tilt_whole_run_deg: f64,
    /// Largest rotor thrust over the whole run, N.
    pub thrust_max_whole_run_n: f64,
    /// Smallest rotor thrust over the whole run, N.
    pub thrust_min_whole_run_n: f64,
    /// Fraction of all steps with a saturated allocation.
    pub saturated_frac_whole_run: f64,
    /// Position RMSE of each lap of a periodic path (laps of the path's period from
    /// `settle_s`, each flown to its end), m; empty when the path does not repeat.
    pub lap_rmse_m: Vec<f64>,
}

impl Summary {
    /// Assemble the summary of `outcome`, flown in `sim` by `controller`.
    pub fn new(sim: &Simulation, controller: &dyn Controller, outcome: &RunOutcome) -> Self {
        let sc = sim.scenario();
        let p = sim.params();
        let mut params = BTreeMap::new();
        let mut put = |k: &str, v: f64| {
            params.insert(k.to_string(), v);
        };
        put("mass_nominal", p.mass);
        put("inertia_1", p.inertia[0]);
        put("inertia_2", p.inertia[1]);
        put("inertia_3", p.inertia[2]);
        put("thrust_max", p.thrust_max);
        put("k_s", p.k_s);
        put("arm", p.arm);
        put("rotor_height", p.rotor_height);
        put("gravity", p.gravity);
        put("ts", p.ts);
        // Every effect reports its own parameters (a new effect is recorded without edits here).
        sim.plant().visit_params(&mut put);
        put("wind_mean_speed_m_s", sc.wind.mean_speed_m_s);
        put("wind_mean_dir_deg", sc.wind.mean_dir_deg);
        // Each sensor reports its own; the estimator kind; what the controllers believe.
        sim.sensors().visit_params(&mut put);
        let kind = sim.estimator_kind();
        put(
            "estimator.kind_noisy",
            (kind == EstimatorKind::Noisy) as u8 as f64,
        );
        put(
            "estimator.kind_ekf",
            (kind == EstimatorKind::Ekf) as u8 as f64,
        );
        // Only where it flies: the summaries of the other kinds keep their keys.
        if kind == EstimatorKind::EkfHorizon {
            put("estimator.kind_ekf_horizon", 1.0);
            if let Some(imu) = &sim.sensors().imu {
                put(
                    "estimator.fusion_rate_hz",
                    1.0 / sim.scenario().estimator.fusion_period(imu.dt),
                );
            }
        }
        sim.controller_model().visit_params(&mut put);
        controller.visit_params(&mut |k, v| {
            params.insert(format!("ctrl.{k}"), v);
        });
        let m = &outcome.metrics;
        let r = sim.reference();
        Summary {
            scenario: sc.name.clone(),
            controller: controller.name().to_string(),
            seed: sc.seed,
            duration_s: sc.duration_s,
            steps: outcome.steps,
            pos_rmse_m: m.pos_rmse_m,
            pos_max_err_m: m.pos_max_err_m,
            settle_s: sc.settle_s,
            yaw_rmse_deg: m.yaw_rmse_deg,
            max_tilt_deg: m.max_tilt_deg,
            thrust_max_n: m.thrust_max_n,
            thrust_min_n: m.thrust_min_n,
            saturated_frac: m.saturated_frac,
            ident_rmse: m.ident_rmse,
            est_rmse: m.est_rmse,
            wall_s: outcome.wall_s,
            completed: outcome.completed,
            error: outcome.error.clone(),
            params,
            pos_rmse_axis_m: m.pos_rmse_axis_m,
            mass_phases: m.mass_phases.clone(),
            ref_peak_speed_m_s: r.peak_speed(),
            ref_peak_accel_m_s2: r.peak_accel(),
            ref_peak_vertical_accel_m_s2: r.peak_vertical_accel(),
            sim_s: outcome.sim_s,
            steps_per_s: if outcome.wall_s > 0.0 {
                outcome.steps as f64 / outcome.wall_s
            } else {
                0.0
            },
            cost_s: outcome.cost,
            thrust_step_mean_n: m.thrust_step_mean_n,
            max_tilt_whole_run_deg: m.max_tilt_whole_run_deg,
            thrust_max_whole_run_n: m.thrust_max_whole_run_n,
            thrust_min_whole_run_n: m.thrust_min_whole_run_n,
            saturated_frac_whole_run: m.saturated_frac_whole_run,
            lap_rmse_m: m.lap_rmse_m.clone(),
        }
    }
}
