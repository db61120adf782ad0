//! Frames, text and colours shared by every figure kind: the embedded font, sizes, the
//! palette, titled areas, "no data" notes and the categorical chart frame of box plots and
//! bar charts.

use super::de;
use crate::Result;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The embedded text font; the path is relative to this file.
pub(super) const FONT_BYTES: &[u8] = include_bytes!("../../../../assets/DejaVuSans.ttf");
/// The family name every text style here uses; it is also plotters' default family, so text
/// plotters styles by itself (e.g. 3-D axis ticks) finds the embedded font too.
pub(super) const FONT: &str = "sans-serif";

/// Width and height of single-chart figures, in pixels.
pub(super) const SINGLE_SIZE: (u32, u32) = (1200, 900);
/// Stacked panels: the fixed part (title, bottom axis) plus a height per panel.
pub(super) const PANELS_WIDTH: u32 = 1200;
pub(super) const PANEL_HEIGHT: u32 = 260;
pub(super) const PANELS_EXTRA: u32 = 120;

pub(super) const TITLE_PX: u32 = 30;
pub(super) const DESC_PX: u32 = 22;
pub(super) const TICK_PX: u32 = 18;
pub(super) const LEGEND_PX: u32 = 18;

/// A colour-blind-friendly, print-friendly cycle (matplotlib's "tab10").
pub(super) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

pub(super) fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

pub(super) fn text(px: u32) -> TextStyle<'static> {
    (FONT, px).into_font().color(&BLACK)
}

/// Writes `msg` in the middle of an area, for figures without any data to draw.
pub(super) fn draw_note<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    msg: &str,
) -> Result<()> {
    let (w, h) = area.dim_in_pixel();
    let style = text(DESC_PX).pos(Pos::new(HPos::Center, VPos::Center));
    area.draw(&Text::new(msg, (w as i32 / 2, h as i32 / 2), style))
        .map_err(de)
}

pub(super) fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>> {
    root.fill(&WHITE).map_err(de)?;
    // A little air above the title; plotters puts it flush with the top edge otherwise.
    root.margin(12, 0, 0, 0)
        .titled(title, text(TITLE_PX))
        .map_err(de)
}

/// A chart with one category per name along x and a linear y axis, its mesh drawn: the
/// frame shared by box plots and bar charts.
pub(super) fn category_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    names: &[String],
    y: (f64, f64),
    y_label: &str,
) -> Result<ChartContext<'a, DB, Cartesian2d<CategoryAxis, plotters::coord::types::RangedCoordf64>>>
{
    let xr = CategoryAxis { n: names.len() };
    let mut chart = ChartBuilder::on(area)
        .margin(20)
        .margin_right(40)
        .x_label_area_size(60)
        .y_label_area_size(120)
        .build_cartesian_2d(xr, y.0..y.1)
        .map_err(de)?;
    let fmt_x = |x: &f64| category_name(names, *x);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .y_desc(y_label)
        .y_labels(8)
        .x_label_formatter(&fmt_x)
        .label_style(text(TICK_PX))
        .axis_desc_style(text(DESC_PX))
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.12))
        .draw()
        .map_err(de)?;
    Ok(chart)
}

/// The x axis of categorical charts: group `i` sits at `x = i` on a continuous axis (so boxes
/// and bars are drawn with plain coordinates), and ticks sit exactly on the groups.
pub(super) struct CategoryAxis {
    pub(super) n: usize,
}

impl Ranged for CategoryAxis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let r = self.range();
        let frac = (value - r.start) / (r.end - r.start);
        limit.0 + (frac * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        // Only bold ticks, one per group; no light grid lines between groups.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            (0..self.n).map(|i| i as f64).collect()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        -0.5..self.n.max(1) as f64 - 0.5
    }
}

impl ValueFormatter<f64> for CategoryAxis {
    // Replaced by a label formatter wherever the axis is drawn; this keeps the trait's
    // default (which panics) out of reach.
    fn format(value: &f64) -> String {
        format!("{value}")
    }
}

/// The name of the category at `x` (tick positions are exact integers).
pub(super) fn category_name(names: &[String], x: f64) -> String {
    let i = x.round();
    if i >= 0.0 && (x - i).abs() < 1e-6 {
        names.get(i as usize).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}
