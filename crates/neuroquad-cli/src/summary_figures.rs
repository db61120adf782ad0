//! Figures over many runs' summaries, for the headline metrics of the metric table
//! ([`neuroquad_sim::eval::table`]):
//!
//! - a sweep's `figures/dist_<metric>.png` (one box plot per controller over the completed
//!   runs) and `figures/<metric>_vs_<key>.png` (the metric against each varied key, one colour
//!   per controller);
//! - a comparison's `figures/<scenario>/<metric>.png` (one bar per controller);
//! - a frontier's `figures/frontier_<axis>.png` (failure rate and p95 position RMSE against
//!   the axis, a line per controller).
//!
//! Figures are drawn in parallel; their bytes depend only on the rows, so a merged sweep draws
//! the same figures as the sweep flown on one machine.

use anyhow::{Context, Result};
use neuroquad_plot::plot;
use neuroquad_sim::eval::compare;
use neuroquad_sim::eval::frontier::Frontier;
use neuroquad_sim::eval::sweep::{Definition, Row};
use neuroquad_sim::eval::table::{self, Column};
use neuroquad_sim::summary::Summary;
use neuroquad_sim::Scenario;
use rayon::prelude::*;
use std::path::Path;

/// Make a key usable in a file name (`events[0].mass_scale` -> `events_0_.mass_scale`).
fn file_key(key: &str) -> String {
    key.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The sweep's figures into `out/figures/`.
pub fn sweep(out: &Path, def: &Definition, rows: &[Row]) -> Result<()> {
    let dir = out.join("figures");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let svg = Scenario::from_toml(&def.base_toml)
        .map(|s| s.output.svg)
        .unwrap_or(false);
    let headline = table::headline();
    let mut jobs: Vec<(usize, &Column, Option<usize>)> = Vec::new();
    for (j, m) in def.metrics.iter().enumerate() {
        if let Some(col) = headline.iter().find(|c| &c.name == m) {
            jobs.push((j, col, None));
            jobs.extend((0..def.vary.len()).map(|k| (j, col, Some(k))));
        }
    }
    jobs.par_iter()
        .try_for_each(|&(j, col, key)| -> Result<()> {
            let metric = &col.name;
            // Per controller: (x = varied value, y = metric) of the completed runs.
            let series: Vec<(String, Vec<f64>, Vec<f64>)> = def
                .controllers
                .iter()
                .map(|c| {
                    let pts: Vec<(f64, f64)> = rows
                        .iter()
                        .filter(|r| &r.controller == c && r.completed)
                        .filter_map(|r| {
                            r.metrics[j].map(|y| (key.map(|k| r.values[k]).unwrap_or(0.0), y))
                        })
                        .collect();
                    (
                        c.clone(),
                        pts.iter().map(|p| p.0).collect(),
                        pts.iter().map(|p| p.1).collect(),
                    )
                })
                .collect();
            let title = format!("{}: {metric}, {} runs", def.scenario, def.runs);
            match key {
                None => {
                    let groups: Vec<(&str, &[f64])> = series
                        .iter()
                        .map(|(c, _, y)| (c.as_str(), y.as_slice()))
                        .collect();
                    plot::distributions(
                        &dir.join(format!("dist_{metric}")),
                        &title,
                        &col.label(),
                        &groups,
                        svg,
                    )
                    .map_err(anyhow::Error::from)
                }
                Some(k) => {
                    let groups: Vec<(&str, &[f64], &[f64])> = series
                        .iter()
                        .map(|(c, x, y)| (c.as_str(), x.as_slice(), y.as_slice()))
                        .collect();
                    let vkey = def.vary[k].key();
                    plot::scatter(
                        &dir.join(format!("{metric}_vs_{}", file_key(vkey))),
                        &title,
                        vkey,
                        &col.label(),
                        &groups,
                        svg,
                    )
                    .map_err(anyhow::Error::from)
                }
            }
        })
}

/// The comparison's bar charts into `out/figures/<scenario>/`: one chart per scenario and
/// headline metric, bars labelled by controller (all pairs on one axis would crowd the
/// `scenario/controller` labels into each other).
pub fn compare(out: &Path, scenarios: &[Scenario], results: &[Summary]) -> Result<()> {
    let headline = table::headline();
    let jobs: Vec<(&Scenario, &Column)> = scenarios
        .iter()
        .flat_map(|sc| headline.iter().map(move |c| (sc, c)))
        .collect();
    jobs.par_iter().try_for_each(|(sc, col)| {
        let dir = out.join("figures").join(&sc.name);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        plot::bars(
            &dir.join(&col.name),
            &format!("{}: {}", sc.name, col.name),
            &col.label(),
            &compare::bars(results, &sc.name, col),
            false,
        )
        .map_err(anyhow::Error::from)
    })
}

/// One controller's line of a frontier figure: name, axis values, failure rates, log10 p95s.
type Line<'a> = (&'a String, Vec<f64>, Vec<f64>, Vec<f64>);

/// The frontier's figures into `out/figures/`: per axis, two panels (failure rate; `log10` of
/// the p95 of `pos_rmse_m` over the completed runs, absent where none completed: the
/// controllers span two decades, -3 is 1 mm) against the axis value, a line per controller.
pub fn frontier(out: &Path, f: &Frontier) -> Result<()> {
    let dir = out.join("figures");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let controllers = f.spec.controllers();
    f.spec.axes.par_iter().try_for_each(|axis| {
        // Per controller: the axis values, failure rates and p95s, in axis order.
        let lines: Vec<Line> = controllers
            .iter()
            .map(|c| {
                let pts: Vec<_> = f
                    .points
                    .iter()
                    .filter(|p| p.axis == axis.name && &p.controller == c)
                    .collect();
                (
                    c,
                    pts.iter().map(|p| p.value).collect(),
                    pts.iter().map(|p| p.failure_rate).collect(),
                    pts.iter()
                        .map(|p| p.p95.map_or(f64::NAN, f64::log10))
                        .collect(),
                )
            })
            .collect();
        // Panel 0: failure rate; panel 1: p95.
        let series = |panel: usize| {
            lines
                .iter()
                .map(|l| plot::Series {
                    label: l.0.as_str(),
                    x: &l.1,
                    y: if panel == 0 { &l.2 } else { &l.3 },
                    dashed: false,
                })
                .collect::<Vec<_>>()
        };
        plot::panels(
            &dir.join(format!("frontier_{}", axis.name)),
            &format!(
                "{}: {} ({} runs per point)",
                f.spec.scenario, axis.name, f.spec.seeds
            ),
            &axis.label(),
            &[
                plot::Panel {
                    y_label: "failure rate",
                    series: series(0),
                },
                plot::Panel {
                    y_label: "log10 p95 pos_rmse_m (m)",
                    series: series(1),
                },
            ],
            false,
        )
        .map_err(anyhow::Error::from)
    })
}

#[cfg(test)]
mod tests {
    use super::file_key;

    #[test]
    fn keys_become_file_names() {
        assert_eq!(file_key("events[0].mass_scale"), "events_0_.mass_scale");
        assert_eq!(file_key("plant.cd"), "plant.cd");
    }
}
