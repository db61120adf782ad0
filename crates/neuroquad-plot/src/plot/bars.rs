//! One bar per group, labelled with its value.

use super::axes::{category_chart, color, draw_note, text, titled, LEGEND_PX, SINGLE_SIZE};
use super::data::{finite_range, fmt_value, padded, plottable};
use super::{de, Figure};
use crate::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

pub(super) struct BarsFig<'a> {
    pub(super) title: &'a str,
    pub(super) y_label: &'a str,
    pub(super) bars: &'a [(&'a str, f64)],
}

impl Figure for BarsFig<'_> {
    fn size(&self) -> (u32, u32) {
        SINGLE_SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let area = titled(root, self.title)?;
        let names: Vec<String> = self.bars.iter().map(|(n, _)| n.to_string()).collect();
        // Bars grow from zero, so zero is always in range; extra headroom for value labels.
        let data = finite_range(
            self.bars
                .iter()
                .map(|(_, v)| *v)
                .chain(std::iter::once(0.0)),
        );
        let y = padded(data, 0.1);
        let chart = category_chart(&area, &names, y, self.y_label)?;
        if self.bars.is_empty() {
            return draw_note(&area, "no data");
        }
        let plot = chart.plotting_area();
        let hw = 0.35;
        for (i, (_, v)) in self.bars.iter().enumerate() {
            let xi = i as f64;
            let c = color(i);
            let value_style = |v: f64| {
                let vpos = if v < 0.0 { VPos::Top } else { VPos::Bottom };
                text(LEGEND_PX).pos(Pos::new(HPos::Center, vpos))
            };
            if plottable(*v) {
                plot.draw(&Rectangle::new([(xi - hw, 0.0), (xi + hw, *v)], c.filled()))
                    .map_err(de)?;
                plot.draw(&Rectangle::new(
                    [(xi - hw, 0.0), (xi + hw, *v)],
                    BLACK.stroke_width(1),
                ))
                .map_err(de)?;
                // Label just beyond the bar's end (above it, or below a negative bar).
                let gap = 0.01 * (y.1 - y.0) * v.signum();
                plot.draw(&Text::new(fmt_value(*v), (xi, *v + gap), value_style(*v)))
                    .map_err(de)?;
            } else {
                plot.draw(&Text::new("n/a", (xi, 0.0), value_style(0.0)))
                    .map_err(de)?;
            }
        }
        // The zero line, so bars of both signs read from a common base.
        plot.draw(&PathElement::new(
            vec![(-0.5, 0.0), (self.bars.len() as f64 - 0.5, 0.0)],
            BLACK.stroke_width(1),
        ))
        .map_err(de)?;
        Ok(())
    }
}
