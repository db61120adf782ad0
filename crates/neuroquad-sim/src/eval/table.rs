//! The one table of metrics: every number of `summary.json` that scores a run, declared once
//! with its unit, its meaning and how to read it from a [`Summary`]. `sweep.csv`'s metric
//! columns, `sweep.json`'s statistics, the comparison tables (Markdown and CSV), the comparison
//! bar charts and the sweep figures are all derived from [`METRICS`]; nothing else lists metric
//! names.
//!
//! A metric's column name is its path in `summary.json`, flattened: `pos_rmse_m`,
//! `ident_rmse.position_m`, `pos_rmse_axis_m[0]`, `mass_phases[1].thrust_mean_n`. Metrics of a
//! mass phase ([`MetricDef::per_phase`]) give one column per phase the run carried, and
//! metrics of a lap of a periodic path ([`MetricDef::per_lap`]) one per lap flown
//! (`lap_rmse_m[3]`), so the columns of a run are [`columns_with_laps`]`(phases, laps)`
//! ([`columns`]`(phases)` without laps), in the order its `summary.json` lists them.
//!
//! What `summary.json` holds that is *not* a metric, and so is in no table: the run's identity
//! (`scenario`, `controller`, `seed`), its settings (`duration_s`, `settle_s`, `params`), its
//! status (`completed`, `error`) and wall-clock measurements (`wall_s`, `steps_per_s`,
//! `cost_s`), which differ between two flights of the same run and would make sweep files
//! non-deterministic. A test walks a serialised summary and fails on any other number that
//! the table misses.
//!
//! ```
//! use neuroquad_sim::eval::table::{columns, METRICS};
//!
//! let cols = columns(2); // a run with one mass change: two phases
//! assert!(cols.iter().any(|c| c.name == "thrust_step_mean_n"));
//! assert!(cols.iter().any(|c| c.name == "mass_phases[1].thrust_mean_n"));
//! let rmse = METRICS.iter().find(|m| m.name == "pos_rmse_m").unwrap();
//! assert_eq!((rmse.unit, rmse.headline), ("m", true));
//! ```

use crate::eval::summary::Summary;

/// One metric.
#[derive(Debug, Clone, Copy)]
pub struct MetricDef {
    /// Column name: the flattened `summary.json` path. For a per-phase metric, the key inside
    /// a phase (`thrust_mean_n`); the column is `mass_phases[k].<name>`.
    pub name: &'static str,
    /// SI unit (`1` for a fraction or a count).
    pub unit: &'static str,
    /// What it measures, in one line.
    pub description: &'static str,
    /// One value per mass phase.
    pub per_phase: bool,
    /// One value per lap of a periodic path (the column is `<name>[k]`).
    pub per_lap: bool,
    /// A headline metric: a column of the comparison's main table, a bar chart per scenario,
    /// a sweep figure (distribution and one scatter per varied key), the sweep's printed
    /// overview. The others are in the files.
    pub headline: bool,
    /// Read the value from a summary (`phase` is the mass phase of a per-phase metric, the lap
    /// of a per-lap metric, 0 otherwise). `None` when the run has none: no identifier, no such phase.
    pub read: fn(&Summary, usize) -> Option<f64>,
}

/// Two definitions are the same metric when they have the same name and shape (the reader is a
/// function pointer, which cannot be compared meaningfully).
impl PartialEq for MetricDef {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
            && self.per_phase == other.per_phase
            && self.per_lap == other.per_lap
    }
}

const fn metric(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    headline: bool,
    read: fn(&Summary, usize) -> Option<f64>,
) -> MetricDef {
    MetricDef {
        name,
        unit,
        description,
        per_phase: false,
        per_lap: false,
        headline,
        read,
    }
}

const fn phase_metric(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    read: fn(&Summary, usize) -> Option<f64>,
) -> MetricDef {
    MetricDef {
        name,
        unit,
        description,
        per_phase: true,
        per_lap: false,
        headline: false,
        read,
    }
}

const fn lap_metric(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    read: fn(&Summary, usize) -> Option<f64>,
) -> MetricDef {
    MetricDef {
        name,
        unit,
        description,
        per_phase: false,
        per_lap: true,
        headline: false,
        read,
    }
}

/// Every metric, in `summary.json` order.
pub const METRICS: &[MetricDef] = &[
    metric("steps", "1", "control steps flown", false, |s, _| {
        Some(s.steps as f64)
    }),
    metric(
        "pos_rmse_m",
        "m",
        "position error RMS (Euclidean) over t >= settle_s",
        true,
        |s, _| Some(s.pos_rmse_m),
    ),
    metric(
        "pos_max_err_m",
        "m",
        "largest position error over t >= settle_s",
        true,
        |s, _| Some(s.pos_max_err_m),
    ),
    metric(
        "yaw_rmse_deg",
        "deg",
        "yaw error RMS (wrapped) over t >= settle_s",
        true,
        |s, _| Some(s.yaw_rmse_deg),
    ),
    metric(
        "max_tilt_deg",
        "deg",
        "largest tilt acos(cos phi cos theta) over t >= settle_s",
        true,
        |s, _| Some(s.max_tilt_deg),
    ),
    metric(
        "thrust_max_n",
        "N",
        "largest rotor thrust delivered over t >= settle_s",
        true,
        |s, _| Some(s.thrust_max_n),
    ),
    metric(
        "thrust_min_n",
        "N",
        "smallest rotor thrust delivered over t >= settle_s",
        true,
        |s, _| Some(s.thrust_min_n),
    ),
    metric(
        "saturated_frac",
        "1",
        "fraction of the steps over t >= settle_s whose request was cut to the thrust limits",
        true,
        |s, _| Some(s.saturated_frac),
    ),
    metric(
        "ident_rmse.attitude_rad",
        "rad",
        "identifier one-step prediction error RMS, attitude",
        true,
        |s, _| s.ident_rmse.map(|i| i.attitude_rad),
    ),
    metric(
        "ident_rmse.rates_rad_s",
        "rad/s",
        "identifier one-step prediction error RMS, body rates",
        true,
        |s, _| s.ident_rmse.map(|i| i.rates_rad_s),
    ),
    metric(
        "ident_rmse.position_m",
        "m",
        "identifier one-step prediction error RMS, position",
        true,
        |s, _| s.ident_rmse.map(|i| i.position_m),
    ),
    metric(
        "ident_rmse.velocity_m_s",
        "m/s",
        "identifier one-step prediction error RMS, body velocity",
        true,
        |s, _| s.ident_rmse.map(|i| i.velocity_m_s),
    ),
    metric(
        "est_rmse.attitude_rad",
        "rad",
        "estimation error RMS (the state the controller received against the truth), attitude",
        false,
        |s, _| s.est_rmse.map(|i| i.attitude_rad),
    ),
    metric(
        "est_rmse.rates_rad_s",
        "rad/s",
        "estimation error RMS, body rates",
        false,
        |s, _| s.est_rmse.map(|i| i.rates_rad_s),
    ),
    metric(
        "est_rmse.position_m",
        "m",
        "estimation error RMS, position",
        false,
        |s, _| s.est_rmse.map(|i| i.position_m),
    ),
    metric(
        "est_rmse.velocity_m_s",
        "m/s",
        "estimation error RMS, body velocity",
        false,
        |s, _| s.est_rmse.map(|i| i.velocity_m_s),
    ),
    metric(
        "pos_rmse_axis_m[0]",
        "m",
        "position error RMS along x",
        false,
        |s, _| Some(s.pos_rmse_axis_m[0]),
    ),
    metric(
        "pos_rmse_axis_m[1]",
        "m",
        "position error RMS along y",
        false,
        |s, _| Some(s.pos_rmse_axis_m[1]),
    ),
    metric(
        "pos_rmse_axis_m[2]",
        "m",
        "position error RMS along z",
        false,
        |s, _| Some(s.pos_rmse_axis_m[2]),
    ),
    phase_metric(
        "mass_kg",
        "kg",
        "true mass carried during the phase",
        |s, k| s.mass_phases.get(k).map(|p| p.mass_kg),
    ),
    phase_metric("t_start_s", "s", "start of the phase", |s, k| {
        s.mass_phases.get(k).map(|p| p.t_start_s)
    }),
    phase_metric(
        "t_end_s",
        "s",
        "end of the phase (the end of the flight for the last one)",
        |s, k| s.mass_phases.get(k).map(|p| p.t_end_s),
    ),
    phase_metric(
        "thrust_mean_n",
        "N",
        "mean per-rotor thrust over the phase (after settle_s, 5 s after the change)",
        |s, k| s.mass_phases.get(k).map(|p| p.thrust_mean_n),
    ),
    metric(
        "ref_peak_speed_m_s",
        "m/s",
        "peak speed of the reference",
        false,
        |s, _| Some(s.ref_peak_speed_m_s),
    ),
    metric(
        "ref_peak_accel_m_s2",
        "m/s^2",
        "peak acceleration of the reference",
        false,
        |s, _| Some(s.ref_peak_accel_m_s2),
    ),
    metric(
        "ref_peak_vertical_accel_m_s2",
        "m/s^2",
        "peak vertical acceleration of the reference",
        false,
        |s, _| Some(s.ref_peak_vertical_accel_m_s2),
    ),
    metric("sim_s", "s", "simulated time flown", false, |s, _| {
        Some(s.sim_s)
    }),
    metric(
        "thrust_step_mean_n",
        "N",
        "mean |T_k - T_k-1| over steps (t >= settle_s) and rotors: how hard the rotors work",
        false,
        |s, _| Some(s.thrust_step_mean_n),
    ),
    metric(
        "max_tilt_whole_run_deg",
        "deg",
        "largest tilt over the whole run, the join included",
        false,
        |s, _| Some(s.max_tilt_whole_run_deg),
    ),
    metric(
        "thrust_max_whole_run_n",
        "N",
        "largest rotor thrust over the whole run, the join included",
        false,
        |s, _| Some(s.thrust_max_whole_run_n),
    ),
    metric(
        "thrust_min_whole_run_n",
        "N",
        "smallest rotor thrust over the whole run, the join included",
        false,
        |s, _| Some(s.thrust_min_whole_run_n),
    ),
    metric(
        "saturated_frac_whole_run",
        "1",
        "fraction of all steps whose request was cut to the thrust limits",
        false,
        |s, _| Some(s.saturated_frac_whole_run),
    ),
    lap_metric(
        "lap_rmse_m",
        "m",
        "position error RMS over lap k of a periodic path (laps of its period from settle_s)",
        |s, k| s.lap_rmse_m.get(k).copied(),
    ),
];

/// One column of a metric table: a metric, for one mass phase or one lap if it has them.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The flattened `summary.json` path (`mass_phases[1].thrust_mean_n`, `lap_rmse_m[2]`).
    pub name: String,
    /// The metric.
    pub def: &'static MetricDef,
    /// The mass phase of a per-phase metric, the lap of a per-lap metric (0 otherwise).
    pub phase: usize,
}

impl Column {
    /// This column's value in `summary`; `None` for a missing or non-finite value (nothing
    /// scored: `null` in `summary.json`, an empty cell in CSV).
    pub fn value(&self, summary: &Summary) -> Option<f64> {
        (self.def.read)(summary, self.phase).filter(|v| v.is_finite())
    }

    /// The name with its unit, for an axis: `pos_rmse_m [m]`.
    pub fn label(&self) -> String {
        format!("{} [{}]", self.name, self.def.unit)
    }
}

/// The metric columns of runs that carry `phases` masses (1 + their mass events), in
/// `summary.json` order; each run's phases fill the `mass_phases[k]` columns with `k < phases`.
pub fn columns(phases: usize) -> Vec<Column> {
    columns_with_laps(phases, 0)
}

/// The metric columns of runs that carry `phases` masses and fly `laps` laps of a periodic
/// path, in `summary.json` order; each run fills the `lap_rmse_m[k]` columns of the laps it
/// flew to their end.
pub fn columns_with_laps(phases: usize, laps: usize) -> Vec<Column> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < METRICS.len() {
        if METRICS[i].per_phase {
            // A run of per-phase metrics: phase-major, as the phases' objects list them.
            let group: Vec<&'static MetricDef> =
                METRICS[i..].iter().take_while(|m| m.per_phase).collect();
            for k in 0..phases {
                out.extend(group.iter().map(|def| Column {
                    name: format!("mass_phases[{k}].{}", def.name),
                    def,
                    phase: k,
                }));
            }
            i += group.len();
        } else if METRICS[i].per_lap {
            out.extend((0..laps).map(|k| Column {
                name: format!("{}[{k}]", METRICS[i].name),
                def: &METRICS[i],
                phase: k,
            }));
            i += 1;
        } else {
            out.push(Column {
                name: METRICS[i].name.to_string(),
                def: &METRICS[i],
                phase: 0,
            });
            i += 1;
        }
    }
    out
}

/// The column names of runs of `phases` mass phases and `laps` laps: the names
/// [`columns_with_laps`] gives, which a sweep's definition lists.
pub fn column_names(phases: usize, laps: usize) -> Vec<String> {
    columns_with_laps(phases, laps)
        .into_iter()
        .map(|c| c.name)
        .collect()
}

/// The `(phases, laps)` whose [`column_names`] are `names`, if any: how a merge recognises
/// the columns a shard was written with (a shard of another build has none).
pub fn shape_of(names: &[String]) -> Option<(usize, usize)> {
    let count = |per: fn(&MetricDef) -> bool, matches: &dyn Fn(&str, &str) -> bool| {
        METRICS
            .iter()
            .find(|m| per(m))
            .map_or(0, |m| names.iter().filter(|n| matches(n, m.name)).count())
    };
    let phases = count(|m| m.per_phase, &|n, name| {
        n.starts_with("mass_phases[") && n.ends_with(&format!("].{name}"))
    });
    let laps = count(|m| m.per_lap, &|n, name| n.starts_with(&format!("{name}[")));
    (column_names(phases, laps) == names).then_some((phases, laps))
}

/// The values of `cols` in `summary` (see [`Column::value`]).
pub fn values(cols: &[Column], summary: &Summary) -> Vec<Option<f64>> {
    cols.iter().map(|c| c.value(summary)).collect()
}

/// The headline columns (see [`MetricDef::headline`]).
pub fn headline() -> Vec<Column> {
    columns(0).into_iter().filter(|c| c.def.headline).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shape_of_a_column_list_is_recovered_laps_included() {
        for (phases, laps) in [(1, 0), (1, 3), (2, 10), (0, 0)] {
            assert_eq!(shape_of(&column_names(phases, laps)), Some((phases, laps)));
        }
        let mut names = column_names(2, 3);
        names.retain(|n| n != "lap_rmse_m[1]");
        assert_eq!(shape_of(&names), None, "a lap missing in the middle");
        let mut names = column_names(1, 2);
        names.push("something_new".into());
        assert_eq!(shape_of(&names), None, "a column of another build");
    }
    use crate::eval::run::summarise;
    use crate::source::{load, ScenarioSource};
    use crate::Simulation;
    use serde_json::Value;

    /// Numbers of `summary.json` that are not metrics, with the reason (see the module
    /// documentation); written here independently of the table.
    fn not_a_metric(path: &str) -> bool {
        const IDENTITY_SETTINGS_WALL_CLOCK: [&str; 5] =
            ["seed", "duration_s", "settle_s", "wall_s", "steps_per_s"];
        IDENTITY_SETTINGS_WALL_CLOCK.contains(&path)
            || path.starts_with("params.")
            || path.starts_with("cost_s.")
    }

    /// Every numeric leaf of a JSON document, as flattened paths, in document order.
    fn numeric_leaves(v: &Value, path: String, out: &mut Vec<String>) {
        match v {
            Value::Number(_) => out.push(path),
            Value::Object(m) => {
                for (k, v) in m {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    numeric_leaves(v, p, out);
                }
            }
            Value::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    numeric_leaves(v, format!("{path}[{i}]"), out);
                }
            }
            _ => {}
        }
    }

    #[test]
    fn the_table_holds_every_number_of_a_summary_in_its_order() {
        // A short windy circle with a payload step, with the real vehicle's sensors, EKF and
        // model error (its motor lag and delay off): an identifier, an estimator, two mass
        // phases and, with a 5 s lap, three laps flown to their end.
        let sc = load(
            &ScenarioSource::Builtin("circle_wind_real".into()),
            &[
                "actuators.time_constant_s=0".into(),
                "actuators.delay_steps=0".into(),
                "duration_s=20".into(),
                "settle_s=2".into(),
                "events[0].t_s=8".into(),
                "events[0].mass_scale=1.2".into(),
                "trajectory.path.period_s=5".into(),
            ],
        )
        .unwrap();
        let sim = Simulation::new(sc).unwrap();
        let summary = summarise(&sim, "neural-smc").unwrap();
        let json: Value = serde_json::from_str(&crate::eval::files::json_text(&summary)).unwrap();
        let mut leaves = Vec::new();
        numeric_leaves(&json, String::new(), &mut leaves);
        let metrics: Vec<String> = leaves.into_iter().filter(|p| !not_a_metric(p)).collect();
        let cols: Vec<String> = columns_with_laps(2, 3)
            .into_iter()
            .map(|c| c.name)
            .collect();
        assert!(cols.iter().any(|c| c == "lap_rmse_m[2]"));
        assert_eq!(metrics, cols);
        // Each column reads the number its name points at.
        for c in columns_with_laps(2, 3) {
            let mut cur = &json;
            for part in c.name.split('.') {
                let mut it = part.split('[');
                cur = &cur[it.next().unwrap()];
                for idx in it {
                    cur = &cur[idx.trim_end_matches(']').parse::<usize>().unwrap()];
                }
            }
            assert_eq!(cur.as_f64(), c.value(&summary), "{}", c.name);
        }
    }

    #[test]
    fn a_run_without_identifier_or_phase_reads_none() {
        let sim = Simulation::new(
            load(
                &ScenarioSource::Builtin("circle_wind".into()),
                &["duration_s=12".into(), "settle_s=5".into()],
            )
            .unwrap(),
        )
        .unwrap();
        let s = summarise(&sim, "se3").unwrap();
        for c in columns(2) {
            // se3 has no identifier; the paper's circle gives the controller the truth.
            let missing = c.name.starts_with("ident_rmse.")
                || c.name.starts_with("est_rmse.")
                || c.name.starts_with("mass_phases[1]");
            assert_eq!(c.value(&s).is_none(), missing, "{}", c.name);
        }
    }
}
