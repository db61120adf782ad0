//! The 3-D flight path against its reference (the paper's Figs. 6 and 9), z up.

use super::axes::{color, draw_note, text, titled, DESC_PX, SINGLE_SIZE, TICK_PX};
use super::data::{decimate_3d, finite_range, padded, widen_to_common_scale, MAX_PATH_POINTS};
use super::stroke::{draw_legend, draw_line, legend_entry};
use super::{de, Figure};
use crate::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

pub(super) struct PathFig<'a> {
    pub(super) title: &'a str,
    pub(super) actual: &'a [[f64; 3]],
    pub(super) reference: &'a [[f64; 3]],
}

impl Figure for PathFig<'_> {
    fn size(&self) -> (u32, u32) {
        SINGLE_SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let area = titled(root, self.title)?;
        let actual = decimate_3d(self.actual, MAX_PATH_POINTS);
        let reference = decimate_3d(self.reference, MAX_PATH_POINTS);
        let axis = |k: usize| {
            padded(
                finite_range(actual.iter().chain(&reference).map(|p| p[k])),
                0.05,
            )
        };
        let (x, y, z) = widen_to_common_scale([axis(0), axis(1), axis(2)]);
        // plotters' 3-D charts have their second axis vertical: feed it z, so z is up.
        let mut chart = ChartBuilder::on(&area)
            .margin(20)
            .build_cartesian_3d(x.0..x.1, z.0..z.1, y.0..y.1)
            .map_err(de)?;
        chart.with_projection(|mut pb| {
            pb.yaw = 0.6;
            pb.pitch = 0.3;
            pb.scale = 0.8;
            pb.into_matrix()
        });
        chart
            .configure_axes()
            .label_style(text(TICK_PX))
            .light_grid_style(BLACK.mix(0.08))
            .bold_grid_style(BLACK.mix(0.2))
            .max_light_lines(3)
            .x_labels(6)
            .y_labels(6)
            .z_labels(6)
            .draw()
            .map_err(de)?;

        let to_chart = |p: &[f64; 3]| (p[0], p[2], p[1]);
        let c_ref = color(1);
        let c_act = color(0);
        // The reference goes on top: its dashes leave the actual path visible between them.
        if !actual.is_empty() {
            draw_line(&chart, actual.iter().map(to_chart), c_act, false)?;
            legend_entry(&mut chart, "actual", c_act, false)?;
        }
        if !reference.is_empty() {
            draw_line(&chart, reference.iter().map(to_chart), c_ref, true)?;
            legend_entry(&mut chart, "reference", c_ref, true)?;
        }
        // Axis names: plotters' 3-D axes have no descriptions, so place them beside the middle
        // of the edges that carry the tick labels.
        let desc = text(DESC_PX).pos(Pos::new(HPos::Center, VPos::Center));
        let (dx, dy) = (x.1 - x.0, y.1 - y.0);
        chart
            .draw_series([
                Text::new(
                    "x [m]",
                    (0.5 * (x.0 + x.1), z.0, y.1 + 0.25 * dy),
                    desc.clone(),
                ),
                Text::new(
                    "y [m]",
                    (x.1 + 0.25 * dx, z.0, 0.5 * (y.0 + y.1)),
                    desc.clone(),
                ),
                Text::new(
                    "z [m]",
                    (x.0 - 0.12 * dx, 0.5 * (z.0 + z.1), y.1 + 0.12 * dy),
                    desc,
                ),
            ])
            .map_err(de)?;
        if actual.is_empty() && reference.is_empty() {
            draw_note(&area, "no data")?;
        } else {
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}
