//! A metric against a varied parameter, one colour per group.

use super::axes::{color, draw_note, text, titled, DESC_PX, SINGLE_SIZE, TICK_PX};
use super::data::{finite_range, padded, plottable};
use super::stroke::{draw_legend, emptiest_corner};
use super::{de, Figure};
use crate::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

pub(super) struct ScatterFig<'a> {
    pub(super) title: &'a str,
    pub(super) x_label: &'a str,
    pub(super) y_label: &'a str,
    pub(super) groups: &'a [(&'a str, &'a [f64], &'a [f64])],
}

impl Figure for ScatterFig<'_> {
    fn size(&self) -> (u32, u32) {
        SINGLE_SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let area = titled(root, self.title)?;
        let pts: Vec<Vec<(f64, f64)>> = self
            .groups
            .iter()
            .map(|(_, x, y)| {
                x.iter()
                    .zip(y.iter())
                    .map(|(&x, &y)| (x, y))
                    .filter(|(x, y)| plottable(*x) && plottable(*y))
                    .collect()
            })
            .collect();
        let xr = padded(finite_range(pts.iter().flatten().map(|p| p.0)), 0.05);
        let yr = padded(finite_range(pts.iter().flatten().map(|p| p.1)), 0.05);
        let mut chart = ChartBuilder::on(&area)
            .margin(20)
            .margin_right(40)
            .x_label_area_size(80)
            .y_label_area_size(120)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(de)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .x_labels(10)
            .y_labels(8)
            .label_style(text(TICK_PX))
            .axis_desc_style(text(DESC_PX))
            .light_line_style(BLACK.mix(0.04))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(de)?;
        let mut labelled = false;
        for (i, ((name, _, _), p)) in self.groups.iter().zip(&pts).enumerate() {
            let c = color(i);
            let anno = chart
                .draw_series(p.iter().map(|&p| Circle::new(p, 5, c.filled())))
                .map_err(de)?;
            if !name.is_empty() {
                labelled = true;
                anno.label(*name)
                    .legend(move |(x, y)| Circle::new((x + 11, y), 6, c.filled()));
            }
        }
        if labelled {
            let corner = emptiest_corner(pts.iter().flatten(), xr, yr);
            draw_legend(&mut chart, corner)?;
        }
        if self.groups.iter().all(|(_, x, _)| x.is_empty()) {
            draw_note(&area, "no data")?;
        }
        Ok(())
    }
}
