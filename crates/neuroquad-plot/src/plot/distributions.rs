//! One box plot per group of a metric (Tukey whiskers at 1.5 IQR), the samples overlaid.

use super::axes::{category_chart, color, draw_note, titled, SINGLE_SIZE};
use super::data::{finite_range, jitter, padded, plottable};
use super::{de, Figure};
use crate::Result;
use neuroquad_sim::eval::stats::quantile;
use plotters::coord::Shift;
use plotters::prelude::*;

pub(super) struct DistFig<'a> {
    pub(super) title: &'a str,
    pub(super) y_label: &'a str,
    pub(super) groups: &'a [(&'a str, &'a [f64])],
}

impl Figure for DistFig<'_> {
    fn size(&self) -> (u32, u32) {
        SINGLE_SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let area = titled(root, self.title)?;
        let sorted: Vec<Vec<f64>> = self
            .groups
            .iter()
            .map(|(_, v)| {
                let mut s: Vec<f64> = v.iter().copied().filter(|v| plottable(*v)).collect();
                s.sort_unstable_by(f64::total_cmp);
                s
            })
            .collect();
        let names: Vec<String> = self
            .groups
            .iter()
            .zip(&sorted)
            .map(|((name, _), s)| format!("{name} (n={})", s.len()))
            .collect();
        let y = padded(finite_range(sorted.iter().flatten().copied()), 0.05);
        let chart = category_chart(&area, &names, y, self.y_label)?;
        if self.groups.is_empty() {
            return draw_note(&area, "no data");
        }

        let plot = chart.plotting_area();
        for (i, s) in sorted.iter().enumerate() {
            let Some((&lo, &hi)) = s.first().zip(s.last()) else {
                continue;
            };
            let c = color(i);
            let xi = i as f64;
            let q = |p: f64| quantile(s, p).unwrap_or(f64::NAN);
            let (q1, med, q3) = (q(0.25), q(0.5), q(0.75));
            let iqr = q3 - q1;
            // Tukey whiskers: the most extreme samples within 1.5 IQR of the box.
            let w_lo = s
                .iter()
                .copied()
                .find(|v| *v >= q1 - 1.5 * iqr)
                .unwrap_or(lo);
            let w_hi = s
                .iter()
                .rev()
                .copied()
                .find(|v| *v <= q3 + 1.5 * iqr)
                .unwrap_or(hi);
            let (hw, cap) = (0.3, 0.12);
            plot.draw(&Rectangle::new(
                [(xi - hw, q1), (xi + hw, q3)],
                c.mix(0.25).filled(),
            ))
            .map_err(de)?;
            plot.draw(&Rectangle::new(
                [(xi - hw, q1), (xi + hw, q3)],
                c.stroke_width(2),
            ))
            .map_err(de)?;
            for (a, b) in [(q3, w_hi), (q1, w_lo)] {
                plot.draw(&PathElement::new(vec![(xi, a), (xi, b)], c.stroke_width(2)))
                    .map_err(de)?;
                plot.draw(&PathElement::new(
                    vec![(xi - cap, b), (xi + cap, b)],
                    c.stroke_width(2),
                ))
                .map_err(de)?;
            }
            plot.draw(&PathElement::new(
                vec![(xi - hw, med), (xi + hw, med)],
                BLACK.stroke_width(3),
            ))
            .map_err(de)?;
            // The samples themselves, spread sideways; a few thousand at most are informative.
            let step = s.len().div_ceil(2000).max(1);
            for (k, v) in s.iter().enumerate().step_by(step) {
                let outlier = *v < w_lo || *v > w_hi;
                let pos = (xi + 0.4 * jitter(k), *v);
                if outlier {
                    plot.draw(&Circle::new(pos, 5, c.stroke_width(2)))
                        .map_err(de)?;
                } else {
                    plot.draw(&Circle::new(pos, 3, BLACK.mix(0.45).filled()))
                        .map_err(de)?;
                }
            }
        }
        Ok(())
    }
}
