//! Stacked time-series panels sharing the x axis (position against the reference, thrusts,
//! per-rotor flapping, ...).

use super::axes::{
    color, draw_note, text, titled, DESC_PX, PANELS_EXTRA, PANELS_WIDTH, PANEL_HEIGHT, SINGLE_SIZE,
    TICK_PX,
};
use super::data::{decimate_xy, finite_range, padded, MAX_LINE_POINTS};
use super::stroke::{draw_legend, draw_line, emptiest_corner, legend_entry};
use super::Panel;
use super::{de, Figure};
use crate::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

pub(super) struct PanelsFig<'a> {
    pub(super) title: &'a str,
    pub(super) x_label: &'a str,
    pub(super) panels: &'a [Panel<'a>],
}

impl Figure for PanelsFig<'_> {
    fn size(&self) -> (u32, u32) {
        let n = self.panels.len().max(1) as u32;
        (
            PANELS_WIDTH,
            (PANELS_EXTRA + PANEL_HEIGHT * n).max(SINGLE_SIZE.1),
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let area = titled(root, self.title)?;
        if self.panels.is_empty() {
            return draw_note(&area, "no data");
        }
        // One x range for all panels, so they line up sample for sample.
        let x_range = padded(
            finite_range(
                self.panels
                    .iter()
                    .flat_map(|p| p.series.iter().flat_map(|s| s.x.iter().copied())),
            ),
            0.0,
        );
        let areas = area.split_evenly((self.panels.len(), 1));
        let last = self.panels.len() - 1;
        for (i, (area, panel)) in areas.iter().zip(self.panels).enumerate() {
            let lines: Vec<Vec<(f64, f64)>> = panel
                .series
                .iter()
                .map(|s| decimate_xy(s.x, s.y, MAX_LINE_POINTS))
                .collect();
            let y_range = padded(finite_range(lines.iter().flatten().map(|&(_, y)| y)), 0.05);
            let mut chart = ChartBuilder::on(area)
                .margin_left(10)
                .margin_right(30)
                .margin_top(8)
                .margin_bottom(4)
                // Same label-area widths on every panel keep the plot areas aligned.
                .y_label_area_size(120)
                .x_label_area_size(if i == last { 70 } else { 34 })
                .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
                .map_err(de)?;
            let mut mesh = chart.configure_mesh();
            mesh.y_desc(panel.y_label)
                .x_labels(12)
                .y_labels(6)
                .label_style(text(TICK_PX))
                .axis_desc_style(text(DESC_PX))
                .light_line_style(BLACK.mix(0.04))
                .bold_line_style(BLACK.mix(0.12));
            if i == last {
                mesh.x_desc(self.x_label);
            }
            mesh.draw().map_err(de)?;

            let mut labelled = false;
            for (j, (s, pts)) in panel.series.iter().zip(&lines).enumerate() {
                let c = color(j);
                let dashed = s.dashed;
                draw_line(&chart, pts.iter().copied(), c, dashed)?;
                if !s.label.is_empty() {
                    labelled = true;
                    legend_entry(&mut chart, s.label, c, dashed)?;
                }
            }
            if labelled {
                let corner = emptiest_corner(lines.iter().flatten(), x_range, y_range);
                draw_legend(&mut chart, corner)?;
            }
        }
        Ok(())
    }
}
