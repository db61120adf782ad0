//! The stroke engine: data lines drawn as strokes that are safe to draw thick (cut at sharp
//! turns), dashes laid out in pixels along the whole line, legend swatches and the legend box
//! placed in the emptiest corner.

use super::axes::{text, LEGEND_PX};
use super::de;
use crate::Result;
use plotters::element::ComposedElement;
use plotters::prelude::*;

/// A pixel position, as plotters' backends take it.
pub(super) type BackendCoord = (i32, i32);

/// A legend swatch at `(x, y)`: a short line, broken in two for dashed series. Both shapes
/// are two segments so the legend closures of solid and dashed series have one type.
pub(super) fn swatch<DB: DrawingBackend>(
    xy: BackendCoord,
    c: RGBColor,
    dashed: bool,
) -> ComposedElement<BackendCoord, DB, PathElement<BackendCoord>, PathElement<BackendCoord>> {
    let (a, b) = if dashed { (9, 14) } else { (12, 12) };
    EmptyElement::at(xy)
        + PathElement::new(vec![(0, 0), (a, 0)], c.stroke_width(3))
        + PathElement::new(vec![(b, 0), (23, 0)], c.stroke_width(3))
}

/// Width of data lines, in pixels.
pub(super) const LINE_PX: u32 = 2;
/// Dash and gap lengths of dashed lines, in pixels.
pub(super) const DASH_PX: (f64, f64) = (12.0, 7.0);
/// A line turning more sharply than this (cosine of the angle between successive segments:
/// 0.5 is 60 degrees) is broken into separate strokes there. plotters draws thick polylines as
/// one polygon whose inner corners are unbounded miters, and at the sharp zigzags of dense,
/// min/max-decimated data those miters become long spikes far outside the data.
pub(super) const SHARP_TURN_COS: f64 = 0.5;

/// Draws a solid or dashed data line through `points` (chart coordinates), in strokes that
/// are safe to draw thick (see [`SHARP_TURN_COS`]). Dashes are laid out in pixels along the
/// whole line, so their rhythm is even however the data is sampled.
pub(super) fn draw_line<DB: DrawingBackend, CT: CoordTranslate>(
    chart: &ChartContext<'_, DB, CT>,
    points: impl Iterator<Item = CT::From>,
    c: RGBColor,
    dashed: bool,
) -> Result<()> {
    let spec = chart.as_coord_spec();
    let mut px: Vec<BackendCoord> = Vec::new();
    for p in points {
        let q = spec.translate(&p);
        // Repeated pixels carry nothing and would give plotters zero-length segments.
        if px.last() != Some(&q) {
            px.push(q);
        }
    }
    let area = chart.plotting_area().use_screen_coord();
    if let [only] = px[..] {
        // All samples in one pixel (e.g. a hover): a dot, so the series is not invisible.
        return area
            .draw(&Circle::new(only, LINE_PX + 1, c.filled()))
            .map_err(de);
    }
    let pieces = if dashed {
        dash(&px, DASH_PX.0, DASH_PX.1)
    } else {
        vec![px]
    };
    for piece in &pieces {
        for stroke in split_sharp_turns(piece) {
            area.draw(&PathElement::new(stroke, c.stroke_width(LINE_PX)))
                .map_err(de)?;
        }
    }
    Ok(())
}

/// The "on" pieces of a dashed line through pixel points `px`.
pub(super) fn dash(px: &[BackendCoord], on: f64, off: f64) -> Vec<Vec<BackendCoord>> {
    let period = on + off;
    let mut pieces = Vec::new();
    let mut cur: Vec<BackendCoord> = Vec::new();
    // Distance travelled into the current dash period.
    let mut phase = 0.0;
    for w in px.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
        let len = dx.hypot(dy);
        let at = |s: f64| {
            let f = s / len;
            (a.0 + (f * dx).round() as i32, a.1 + (f * dy).round() as i32)
        };
        let mut s = 0.0;
        while s < len {
            let drawing = phase < on;
            // Every step ends at a dash boundary or at the segment's end, and is positive:
            // phase stays in [0, period), so the loop always advances.
            let step = (if drawing { on } else { period } - phase).min(len - s);
            if drawing {
                if cur.is_empty() {
                    cur.push(at(s));
                }
                let q = at(s + step);
                if cur.last() != Some(&q) {
                    cur.push(q);
                }
            }
            s += step;
            phase += step;
            if drawing && phase >= on {
                if cur.len() >= 2 {
                    pieces.push(std::mem::take(&mut cur));
                } else {
                    cur.clear();
                }
            }
            if phase >= period {
                phase -= period;
            }
        }
    }
    if cur.len() >= 2 {
        pieces.push(cur);
    }
    pieces
}

/// Splits a pixel polyline into strokes at every sharp turn; consecutive strokes share the
/// turning point, so the line stays connected.
pub(super) fn split_sharp_turns(px: &[BackendCoord]) -> Vec<Vec<BackendCoord>> {
    let mut strokes = Vec::new();
    let mut run: Vec<BackendCoord> = Vec::new();
    for &p in px {
        if let [.., a, b] = run[..] {
            let u = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
            let v = (f64::from(p.0 - b.0), f64::from(p.1 - b.1));
            let cos = (u.0 * v.0 + u.1 * v.1) / (u.0.hypot(u.1) * v.0.hypot(v.1));
            // NaN (a zero-length segment) also counts as sharp.
            if cos.is_nan() || cos < SHARP_TURN_COS {
                strokes.push(std::mem::replace(&mut run, vec![b]));
            }
        }
        if run.last() != Some(&p) {
            run.push(p);
        }
    }
    if run.len() >= 2 {
        strokes.push(run);
    }
    strokes
}

/// Adds a legend entry (lines are drawn by [`draw_line`], outside plotters' series API).
pub(super) fn legend_entry<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    label: &str,
    c: RGBColor,
    dashed: bool,
) -> Result<()>
where
    CT::From: Clone,
{
    chart
        .draw_series(std::iter::empty::<PathElement<CT::From>>())
        .map_err(de)?
        .label(label)
        .legend(move |xy| swatch(xy, c, dashed));
    Ok(())
}

/// The corner of the plot with the fewest data points under where a legend would go, so the
/// legend hides as little as possible (ties: upper right first).
pub(super) fn emptiest_corner<'p>(
    points: impl Iterator<Item = &'p (f64, f64)>,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> SeriesLabelPosition {
    // Roughly the legend's footprint: a quarter of the width, a third of the height.
    let mut counts = [0usize; 4]; // upper right, upper left, lower right, lower left
    for &(x, y) in points {
        let fx = (x - x0) / (x1 - x0);
        let fy = (y - y0) / (y1 - y0);
        let right = fx > 0.75;
        let left = fx < 0.25;
        let top = fy > 0.67;
        let bottom = fy < 0.33;
        counts[0] += usize::from(right && top);
        counts[1] += usize::from(left && top);
        counts[2] += usize::from(right && bottom);
        counts[3] += usize::from(left && bottom);
    }
    let best = (0..4).min_by_key(|&i| (counts[i], i)).unwrap_or(0);
    [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::LowerLeft,
    ][best]
        .clone()
}

/// Draws the legend box of a chart whose series carry labels.
pub(super) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .margin(12)
        .legend_area_size(36)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.6))
        .label_font(text(LEGEND_PX))
        .draw()
        .map_err(de)
}
