//! Figures for runs, reproductions, sweeps and comparisons (the paper's Figs. 6-11 and more).
//!
//! Every function here takes plain slices owned by the caller (no CSV knowledge) and writes
//! `<stem>.png`, plus `<stem>.svg` when asked:
//!
//! - [`panels`]: stacked time-series panels sharing the x axis (position vs reference, thrusts,
//!   per-rotor flapping, ...);
//! - [`path_3d`]: the 3-D flight path against its reference (Figs. 6 and 9);
//! - [`distributions`]: one box plot per group of a metric (sweeps, seeds);
//! - [`scatter`]: a metric against a varied parameter, one colour per group;
//! - [`bars`]: one value per group (e.g. controllers on one scenario).
//!
//! Three properties matter more than looks:
//!
//! - **Decimation.** A 1600 s mission at 50 Hz is 80 000 samples per series, far more than the
//!   ~1100 pixel columns of a panel. Lines are reduced to at most a few thousand points by keeping,
//!   per bucket of consecutive samples, the sample with the smallest and the one with the largest
//!   value (plus the first and last sample). Unlike plain striding this keeps every spike and
//!   the exact envelope visible, so a saturation or a divergence is never drawn away, and it
//!   keeps a figure's drawing time well under 100 ms.
//! - **Atomic writes.** Each file is drawn to a hidden temporary in the same directory and then
//!   renamed over the target, so an interrupted run never leaves a truncated image that looks
//!   whole (DESIGN.md section 7). The temporary keeps the real extension because plotters picks
//!   the encoder from it.
//! - **Strokes.** Lines are drawn by this module, not plotters' line series: plotters fills a
//!   thick polyline as one polygon with unbounded inner miters, which at the sharp zigzags of
//!   decimated data shoot spikes across the figure. Lines are cut into separate strokes at
//!   sharp turns, and dashes are laid out in pixels along the whole line.
//! - **Robustness.** Non-finite samples (NaN, ±inf, and absurd magnitudes from a diverged run)
//!   are skipped rather than drawn; empty or constant data gets a padded axis range. Nothing
//!   here panics; failures come back as errors.
//!
//! The text font (DejaVu Sans, `assets/DejaVuSans.ttf`) is embedded in the binary and registered
//! with plotters once, because plotters is built without system-font loading: figures render
//! identically on any machine, byte for byte for the same data.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use crate::stats::quantile;
use anyhow::{anyhow, Context, Result};

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::element::ComposedElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;

/// A pixel position, as plotters' backends take it.
type BackendCoord = (i32, i32);

/// One line in a panel.
pub struct Series<'a> {
    /// Legend text; an empty label puts no legend entry.
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
    /// Dashed lines are meant for references, so they read apart from the actual signal.
    pub dashed: bool,
}

/// One panel of a stacked figure: its y-axis label (with unit) and its lines.
pub struct Panel<'a> {
    pub y_label: &'a str,
    pub series: Vec<Series<'a>>,
}

/// The embedded text font; the path is relative to this file.
const FONT_BYTES: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");
/// The family name every text style here uses; it is also plotters' default family, so text
/// plotters styles by itself (e.g. 3-D axis ticks) finds the embedded font too.
const FONT: &str = "sans-serif";

/// Width and height of single-chart figures, in pixels.
const SINGLE_SIZE: (u32, u32) = (1200, 900);
/// Stacked panels: the fixed part (title, bottom axis) plus a height per panel.
const PANELS_WIDTH: u32 = 1200;
const PANEL_HEIGHT: u32 = 260;
const PANELS_EXTRA: u32 = 120;

const TITLE_PX: u32 = 30;
const DESC_PX: u32 = 22;
const TICK_PX: u32 = 18;
const LEGEND_PX: u32 = 18;

/// Most points a line is drawn with; beyond this it is decimated (min and max per bucket, so
/// this many points is about 2000 buckets: more than the pixel columns of a panel).
const MAX_LINE_POINTS: usize = 4000;
/// Most points of each 3-D path (per bucket: min and max of each of x, y, z).
const MAX_PATH_POINTS: usize = 6000;
/// Values beyond this magnitude are treated like NaN: they come from diverged runs, cannot be
/// drawn meaningfully, and would overflow the axis-range arithmetic.
const MAX_MAGNITUDE: f64 = 1e100;

/// A colour-blind-friendly, print-friendly cycle (matplotlib's "tab10").
const PALETTE: [RGBColor; 10] = [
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

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Stacked panels sharing the x axis (e.g. x/y/z/psi vs reference; four thrusts; per-rotor
/// flapping). Writes `path_stem.png` (and `.svg` when `svg`).
pub fn panels(
    path_stem: &Path,
    title: &str,
    x_label: &str,
    panels: &[Panel],
    svg: bool,
) -> Result<()> {
    write_figure(
        path_stem,
        svg,
        &PanelsFig {
            title,
            x_label,
            panels,
        },
    )
}

/// 3-D path: actual vs reference (Figs. 6 and 9 of the paper), z up, axes in m, with a legend.
pub fn path_3d(
    path_stem: &Path,
    title: &str,
    actual: &[[f64; 3]],
    reference: &[[f64; 3]],
    svg: bool,
) -> Result<()> {
    write_figure(
        path_stem,
        svg,
        &PathFig {
            title,
            actual,
            reference,
        },
    )
}

/// Distribution of one metric per group, as box plots (Tukey whiskers at 1.5 IQR) with the
/// individual samples overlaid; the group's sample count is in its axis label.
pub fn distributions(
    path_stem: &Path,
    title: &str,
    y_label: &str,
    groups: &[(&str, &[f64])],
    svg: bool,
) -> Result<()> {
    write_figure(
        path_stem,
        svg,
        &DistFig {
            title,
            y_label,
            groups,
        },
    )
}

/// Scatter of a metric (y) against a varied parameter (x), one colour per group.
pub fn scatter(
    path_stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    groups: &[(&str, &[f64], &[f64])],
    svg: bool,
) -> Result<()> {
    write_figure(
        path_stem,
        svg,
        &ScatterFig {
            title,
            x_label,
            y_label,
            groups,
        },
    )
}

/// Bar chart of one value per group (e.g. controllers on a scenario), each bar labelled with
/// its value; a non-finite value gets no bar and the label "n/a".
pub fn bars(
    path_stem: &Path,
    title: &str,
    y_label: &str,
    bars: &[(&str, f64)],
    svg: bool,
) -> Result<()> {
    write_figure(
        path_stem,
        svg,
        &BarsFig {
            title,
            y_label,
            bars,
        },
    )
}

// ---------------------------------------------------------------------------------------------
// Output: font registration, backends, atomic writes.

/// A figure that can be drawn on any plotters backend, so PNG and SVG share one drawing code.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// Registers the embedded font with plotters, once per process.
fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow!(
            "the embedded font DejaVuSans.ttf could not be parsed"
        ))
    }
}

/// Turns a plotters error into an `anyhow` one (the backend error types are not `'static`
/// in general, so they are carried as text).
fn de<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    anyhow!("drawing failed: {e}")
}

fn write_figure(stem: &Path, svg: bool, fig: &impl Figure) -> Result<()> {
    ensure_font()?;
    let size = fig.size();
    write_atomic(stem, "png", |tmp| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        fig.draw(&root)?;
        root.present().map_err(de)
    })?;
    if svg {
        write_atomic(stem, "svg", |tmp| {
            let root = SVGBackend::new(tmp, size).into_drawing_area();
            fig.draw(&root)?;
            root.present().map_err(de)
        })?;
    }
    Ok(())
}

/// Renders into a temporary `.<name>.<pid>-<n>.partial.<ext>` next to `<stem>.<ext>`, then
/// renames it over the target. The pid and counter keep concurrent writers (threads of a sweep,
/// or two processes) from sharing a temporary; the rename is atomic on one file system.
fn write_atomic(stem: &Path, ext: &str, render: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    static SEQ: AtomicU64 = AtomicU64::new(0);
    let name = stem
        .file_name()
        .ok_or_else(|| anyhow!("figure path {} has no file name", stem.display()))?;
    let dir = match stem.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut target = name.to_os_string();
    target.push(format!(".{ext}"));
    let target = dir.join(target);
    let mut tmp = OsString::from(".");
    tmp.push(name);
    tmp.push(format!(
        ".{}-{}.partial.{ext}",
        std::process::id(),
        SEQ.fetch_add(1, Ordering::Relaxed)
    ));
    let tmp = dir.join(tmp);

    // The backend is dropped inside `render`, so the file is closed before the rename.
    let result = render(&tmp).and_then(|()| {
        std::fs::rename(&tmp, &target)
            .with_context(|| format!("renaming {} to {}", tmp.display(), target.display()))
    });
    if result.is_err() {
        // Best effort: leave no partial file behind; the original error is what matters.
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing figure {}", target.display()))
}

// ---------------------------------------------------------------------------------------------
// Data helpers: validity, ranges, decimation, statistics.

fn plottable(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_MAGNITUDE
}

/// Smallest and largest plottable value, if any.
fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| plottable(*v))
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// An axis range from a data range: widened by `margin` (a fraction of the span) on both
/// sides; a missing range becomes 0..1 and a zero-width one is padded, since plotters needs a
/// non-empty span to place ticks.
fn padded(range: Option<(f64, f64)>, margin: f64) -> (f64, f64) {
    let Some((lo, hi)) = range else {
        return (0.0, 1.0);
    };
    let span = hi - lo;
    // A span below ~1e-9 of the magnitude would leave ticks closer than f64 can tell apart.
    let scale = lo.abs().max(hi.abs());
    if span <= scale * 1e-9 || span <= f64::MIN_POSITIVE {
        let pad = if scale > 0.0 { scale * 0.1 } else { 1.0 };
        let mid = 0.5 * (lo + hi);
        return (mid - pad, mid + pad);
    }
    (lo - margin * span, hi + margin * span)
}

/// Widen each axis range to at least a quarter of the widest one, about its centre, so a path
/// that is flat in one axis (a circle at constant altitude) is drawn flat instead of having
/// millimetre wiggles blown up to the full height of the box.
fn widen_to_common_scale(r: [(f64, f64); 3]) -> ((f64, f64), (f64, f64), (f64, f64)) {
    let widest = r.iter().map(|(lo, hi)| hi - lo).fold(0.0, f64::max);
    let w = |(lo, hi): (f64, f64)| {
        let min_span = 0.25 * widest;
        if hi - lo >= min_span {
            (lo, hi)
        } else {
            let mid = 0.5 * (lo + hi);
            (mid - 0.5 * min_span, mid + 0.5 * min_span)
        }
    };
    (w(r[0]), w(r[1]), w(r[2]))
}

/// Indices of the samples to draw from `n` samples.
///
/// Samples where `valid` is false are dropped. If at most `max_points` remain, all are kept.
/// Otherwise the index range is cut into buckets of equal length and, per bucket and per `key`,
/// the samples with the smallest and the largest key are kept, plus the first and last valid
/// samples; the result is in index order, so a line through it follows the original path and
/// reaches every extreme (the global min and max of each key in particular).
fn keep_indices(
    n: usize,
    valid: impl Fn(usize) -> bool,
    keys: &[&dyn Fn(usize) -> f64],
    max_points: usize,
) -> Vec<usize> {
    let valid_idx: Vec<usize> = (0..n).filter(|&i| valid(i)).collect();
    if valid_idx.len() <= max_points || keys.is_empty() {
        return valid_idx;
    }
    let buckets = (max_points / (2 * keys.len())).max(1);
    let bucket_len = n.div_ceil(buckets).max(1);
    let mut keep = Vec::with_capacity(2 * keys.len() * buckets + 2);
    if let (Some(&first), Some(&last)) = (valid_idx.first(), valid_idx.last()) {
        keep.push(first);
        keep.push(last);
    }
    let mut start = 0;
    while start < n {
        let end = (start + bucket_len).min(n);
        for key in keys {
            let mut lo: Option<(usize, f64)> = None;
            let mut hi: Option<(usize, f64)> = None;
            for i in (start..end).filter(|&i| valid(i)) {
                let v = key(i);
                if lo.is_none_or(|(_, l)| v < l) {
                    lo = Some((i, v));
                }
                if hi.is_none_or(|(_, h)| v > h) {
                    hi = Some((i, v));
                }
            }
            keep.extend(lo.map(|(i, _)| i));
            keep.extend(hi.map(|(i, _)| i));
        }
        start = end;
    }
    keep.sort_unstable();
    keep.dedup();
    keep
}

/// The points of a line to draw: plottable `(x, y)` pairs, min/max-decimated to at most
/// `max_points` (see [`keep_indices`]). Extra samples of the longer slice are ignored.
fn decimate_xy(x: &[f64], y: &[f64], max_points: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    let valid = |i: usize| plottable(x[i]) && plottable(y[i]);
    let key_y = |i: usize| y[i];
    keep_indices(n, valid, &[&key_y], max_points)
        .into_iter()
        .map(|i| (x[i], y[i]))
        .collect()
}

/// The points of a 3-D path to draw, decimated on the extremes of each coordinate.
fn decimate_3d(p: &[[f64; 3]], max_points: usize) -> Vec<[f64; 3]> {
    let valid = |i: usize| p[i].iter().all(|v| plottable(*v));
    let kx = |i: usize| p[i][0];
    let ky = |i: usize| p[i][1];
    let kz = |i: usize| p[i][2];
    keep_indices(p.len(), valid, &[&kx, &ky, &kz], max_points)
        .into_iter()
        .map(|i| p[i])
        .collect()
}

/// A value for a bar label: at most four significant digits, scientific when very large or
/// small.
fn fmt_value(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".to_string();
    }
    let a = v.abs();
    if a == 0.0 {
        "0".to_string()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.decimals$}");
        // "0.2000" reads as false precision next to "0.1234"; drop trailing zeros.
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

/// Deterministic horizontal offsets in [-0.5, 0.5) for strip points (golden-ratio sequence),
/// so overlapping samples spread out without any randomness in the output.
fn jitter(i: usize) -> f64 {
    ((i as f64) * 0.618_033_988_749_895).fract() - 0.5
}

// ---------------------------------------------------------------------------------------------
// Shared styling.

fn text(px: u32) -> TextStyle<'static> {
    (FONT, px).into_font().color(&BLACK)
}

/// A legend swatch at `(x, y)`: a short line, broken in two for dashed series. Both shapes
/// are two segments so the legend closures of solid and dashed series have one type.
fn swatch<DB: DrawingBackend>(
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
const LINE_PX: u32 = 2;
/// Dash and gap lengths of dashed lines, in pixels.
const DASH_PX: (f64, f64) = (12.0, 7.0);
/// A line turning more sharply than this (cosine of the angle between successive segments:
/// 0.5 is 60 degrees) is broken into separate strokes there. plotters draws thick polylines as
/// one polygon whose inner corners are unbounded miters, and at the sharp zigzags of dense,
/// min/max-decimated data those miters become long spikes far outside the data.
const SHARP_TURN_COS: f64 = 0.5;

/// Draws a solid or dashed data line through `points` (chart coordinates), in strokes that
/// are safe to draw thick (see [`SHARP_TURN_COS`]). Dashes are laid out in pixels along the
/// whole line, so their rhythm is even however the data is sampled.
fn draw_line<DB: DrawingBackend, CT: CoordTranslate>(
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
fn dash(px: &[BackendCoord], on: f64, off: f64) -> Vec<Vec<BackendCoord>> {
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
fn split_sharp_turns(px: &[BackendCoord]) -> Vec<Vec<BackendCoord>> {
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
fn legend_entry<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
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
fn emptiest_corner<'p>(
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
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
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

/// Writes `msg` in the middle of an area, for figures without any data to draw.
fn draw_note<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, msg: &str) -> Result<()> {
    let (w, h) = area.dim_in_pixel();
    let style = text(DESC_PX).pos(Pos::new(HPos::Center, VPos::Center));
    area.draw(&Text::new(msg, (w as i32 / 2, h as i32 / 2), style))
        .map_err(de)
}

fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>> {
    root.fill(&WHITE).map_err(de)?;
    // A little air above the title; plotters puts it flush with the top edge otherwise.
    root.margin(12, 0, 0, 0)
        .titled(title, text(TITLE_PX))
        .map_err(de)
}

// ---------------------------------------------------------------------------------------------
// The figures.

struct PanelsFig<'a> {
    title: &'a str,
    x_label: &'a str,
    panels: &'a [Panel<'a>],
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

struct PathFig<'a> {
    title: &'a str,
    actual: &'a [[f64; 3]],
    reference: &'a [[f64; 3]],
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

/// A chart with one category per name along x and a linear y axis, its mesh drawn: the
/// frame shared by box plots and bar charts.
fn category_chart<'a, DB: DrawingBackend>(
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
struct CategoryAxis {
    n: usize,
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
fn category_name(names: &[String], x: f64) -> String {
    let i = x.round();
    if i >= 0.0 && (x - i).abs() < 1e-6 {
        names.get(i as usize).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}

struct DistFig<'a> {
    title: &'a str,
    y_label: &'a str,
    groups: &'a [(&'a str, &'a [f64])],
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

struct ScatterFig<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    groups: &'a [(&'a str, &'a [f64], &'a [f64])],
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

struct BarsFig<'a> {
    title: &'a str,
    y_label: &'a str,
    bars: &'a [(&'a str, f64)],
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

    /// A fresh directory per test (so parallel tests never see each other's files), removed
    /// again when the test ends.
    struct TempDir(PathBuf);

    impl std::ops::Deref for TempDir {
        type Target = Path;
        fn deref(&self) -> &Path {
            &self.0
        }
    }

    impl AsRef<Path> for TempDir {
        fn as_ref(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn temp_dir(name: &str) -> TempDir {
        let dir =
            std::env::temp_dir().join(format!("neuroquad-plot-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create temp dir");
        TempDir(dir)
    }

    fn assert_png(path: &Path) {
        let bytes = std::fs::read(path).expect("read png");
        assert!(bytes.len() > 1000, "{} is too small", path.display());
        assert_eq!(bytes[..8], PNG_SIGNATURE, "{} is not a PNG", path.display());
    }

    /// No temporary may survive a write, successful or not.
    fn assert_no_partial(dir: &Path) {
        for entry in std::fs::read_dir(dir).expect("read dir") {
            let name = entry.expect("dir entry").file_name();
            assert!(
                !name.to_string_lossy().contains(".partial"),
                "left behind: {name:?}"
            );
        }
    }

    fn wave(n: usize, f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.02).collect();
        let y = t.iter().map(|&t| f(t)).collect();
        (t, y)
    }

    #[test]
    fn embedded_font_renders_text() {
        ensure_font().expect("font registers");
        let (w, h) = (200u32, 60u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.draw(&Text::new("Thrust", (10, 10), text(30)))
                .expect("draw text");
            root.present().expect("present");
        }
        let dark = buf.chunks(3).filter(|p| p.iter().all(|&c| c < 128)).count();
        assert!(dark > 100, "text left only {dark} dark pixels");
    }

    #[test]
    fn panels_write_png_and_svg() {
        let dir = temp_dir("panels");
        let (t, x) = wave(500, |t| t.sin());
        let (_, xr) = wave(500, |t| (t - 0.1).sin());
        let p = [
            Panel {
                y_label: "x [m]",
                series: vec![
                    Series {
                        label: "x",
                        x: &t,
                        y: &x,
                        dashed: false,
                    },
                    Series {
                        label: "x_ref",
                        x: &t,
                        y: &xr,
                        dashed: true,
                    },
                ],
            },
            Panel {
                y_label: "z [m]",
                series: vec![Series {
                    label: "z",
                    x: &t,
                    y: &xr,
                    dashed: false,
                }],
            },
        ];
        let stem = dir.join("position");
        panels(&stem, "Position & <tracking>", "t [s]", &p, true).expect("panels");
        assert_png(&stem.with_extension("png"));
        let svg = std::fs::read_to_string(stem.with_extension("svg")).expect("svg");
        assert!(svg.contains("Position &amp; &lt;tracking&gt;"));
        assert!(svg.contains("x_ref"));
        assert_no_partial(&dir);
    }

    #[test]
    fn path_3d_writes_png_and_svg() {
        let dir = temp_dir("path3d");
        let reference: Vec<[f64; 3]> = (0..2000)
            .map(|k| {
                let a = k as f64 * 0.01;
                [a.cos(), a.sin(), 1.0 + 0.1 * a]
            })
            .collect();
        let actual: Vec<[f64; 3]> = reference
            .iter()
            .map(|p| [p[0] * 1.05, p[1] * 0.95, p[2]])
            .collect();
        let stem = dir.join("path");
        path_3d(&stem, "3D view", &actual, &reference, true).expect("path_3d");
        assert_png(&stem.with_extension("png"));
        let svg = std::fs::read_to_string(stem.with_extension("svg")).expect("svg");
        assert!(svg.contains("3D view"));
        assert_no_partial(&dir);
    }

    #[test]
    fn distributions_scatter_bars_write_png_and_svg() {
        let dir = temp_dir("stats");
        let a: Vec<f64> = (0..50).map(|i| (i as f64 * 0.37).sin()).collect();
        let b: Vec<f64> = (0..7).map(|i| i as f64).collect();
        let stem = dir.join("dist");
        distributions(
            &stem,
            "RMSE by controller",
            "RMSE [m]",
            &[("a", &a), ("b", &b)],
            true,
        )
        .expect("distributions");
        assert_png(&stem.with_extension("png"));
        assert!(std::fs::read_to_string(stem.with_extension("svg"))
            .expect("svg")
            .contains("RMSE by controller"));

        let stem = dir.join("scatter");
        scatter(
            &stem,
            "RMSE vs drag",
            "cd [-]",
            "RMSE [m]",
            &[("a", &b, &b), ("b", &b, &a[..7])],
            true,
        )
        .expect("scatter");
        assert_png(&stem.with_extension("png"));
        assert!(std::fs::read_to_string(stem.with_extension("svg"))
            .expect("svg")
            .contains("RMSE vs drag"));

        let stem = dir.join("bars");
        bars(
            &stem,
            "Max error",
            "error [m]",
            &[("paper", 0.12), ("pid", -0.3), ("nan", f64::NAN)],
            true,
        )
        .expect("bars");
        assert_png(&stem.with_extension("png"));
        assert!(std::fs::read_to_string(stem.with_extension("svg"))
            .expect("svg")
            .contains("Max error"));
        assert_no_partial(&dir);
    }

    #[test]
    fn png_only_unless_svg_asked() {
        let dir = temp_dir("pngonly");
        let stem = dir.join("bars");
        bars(&stem, "t", "v [1]", &[("a", 1.0)], false).expect("bars");
        assert_png(&stem.with_extension("png"));
        assert!(!stem.with_extension("svg").exists());
        assert_no_partial(&dir);
    }

    #[test]
    fn same_data_same_bytes() {
        let dir = temp_dir("determinism");
        let (t, y) = wave(3000, |t| (3.0 * t).sin() + 0.1 * t);
        let draw = |stem: &Path| {
            let p = [Panel {
                y_label: "y [m]",
                series: vec![Series {
                    label: "y",
                    x: &t,
                    y: &y,
                    dashed: false,
                }],
            }];
            panels(stem, "det", "t [s]", &p, true).expect("panels");
        };
        draw(&dir.join("a"));
        draw(&dir.join("b"));
        for ext in ["png", "svg"] {
            let a = std::fs::read(dir.join(format!("a.{ext}"))).expect("a");
            let b = std::fs::read(dir.join(format!("b.{ext}"))).expect("b");
            assert!(a == b, "{ext} output differs between identical runs");
        }
    }

    #[test]
    fn decimation_keeps_spikes_and_bounds_size() {
        let n = 80_000;
        let (t, mut y) = wave(n, |t| (0.1 * t).sin());
        y[12_345] = 50.0;
        y[54_321] = -70.0;
        y[100] = f64::NAN;
        let pts = decimate_xy(&t, &y, MAX_LINE_POINTS);
        assert!(pts.len() <= MAX_LINE_POINTS + 2, "{} points", pts.len());
        assert!(pts.len() > MAX_LINE_POINTS / 2);
        assert!(pts.iter().any(|p| p.1 == 50.0 && p.0 == t[12_345]));
        assert!(pts.iter().any(|p| p.1 == -70.0 && p.0 == t[54_321]));
        assert!(pts.iter().all(|p| p.0.is_finite() && p.1.is_finite()));
        // In order, and the ends are kept, so the line spans the whole run.
        assert!(pts.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(pts.first().map(|p| p.0), Some(t[0]));
        assert_eq!(pts.last().map(|p| p.0), t.last().copied());

        // Short series are drawn as they are (minus invalid samples).
        let short = decimate_xy(&t[..10], &y[..10], MAX_LINE_POINTS);
        assert_eq!(short.len(), 10);

        let path: Vec<[f64; 3]> = (0..n).map(|k| [t[k], y[k], -y[k]]).collect();
        let kept = decimate_3d(&path, MAX_PATH_POINTS);
        assert!(kept.len() <= MAX_PATH_POINTS + 2);
        assert!(kept.iter().any(|p| p[1] == 50.0) && kept.iter().any(|p| p[2] == 70.0));
    }

    #[test]
    fn degenerate_input_does_not_panic() {
        let dir = temp_dir("degenerate");
        let empty: [f64; 0] = [];
        let nan = [f64::NAN; 20];
        let constant = [3.0; 20];
        let zeros = [0.0; 20];
        let t: Vec<f64> = (0..20).map(f64::from).collect();
        let huge = [1e300, -1e300, f64::INFINITY, 2.0];
        let mismatched = [1.0, 2.0];
        let p = [
            Panel {
                y_label: "empty",
                series: vec![Series {
                    label: "e",
                    x: &empty,
                    y: &empty,
                    dashed: true,
                }],
            },
            Panel {
                y_label: "nan",
                series: vec![Series {
                    label: "",
                    x: &t,
                    y: &nan,
                    dashed: false,
                }],
            },
            Panel {
                y_label: "constant",
                series: vec![
                    Series {
                        label: "c",
                        x: &t,
                        y: &constant,
                        dashed: false,
                    },
                    Series {
                        label: "zeros",
                        x: &constant,
                        y: &zeros,
                        dashed: true,
                    },
                ],
            },
            Panel {
                y_label: "huge",
                series: vec![Series {
                    label: "h",
                    x: &mismatched,
                    y: &huge,
                    dashed: false,
                }],
            },
            Panel {
                y_label: "no series",
                series: vec![],
            },
        ];
        panels(&dir.join("panels"), "degenerate", "t [s]", &p, true).expect("panels");
        panels(&dir.join("none"), "none", "t [s]", &[], true).expect("no panels");

        let nan3 = [[f64::NAN; 3]; 5];
        let point = [[1.0, 1.0, 1.0]; 5];
        path_3d(&dir.join("p_empty"), "empty", &[], &[], true).expect("empty path");
        path_3d(&dir.join("p_nan"), "nan", &nan3, &point, true).expect("nan path");
        path_3d(&dir.join("p_point"), "point", &point, &point, false).expect("point path");

        distributions(&dir.join("d_empty"), "e", "v", &[], true).expect("no groups");
        distributions(
            &dir.join("d_bad"),
            "bad",
            "v",
            &[("empty", &empty), ("nan", &nan), ("const", &constant)],
            true,
        )
        .expect("bad groups");

        scatter(&dir.join("s_empty"), "e", "x", "y", &[], true).expect("no groups");
        scatter(
            &dir.join("s_bad"),
            "bad",
            "x",
            "y",
            &[
                ("e", &empty, &empty),
                ("n", &nan, &t),
                ("c", &constant, &constant),
            ],
            true,
        )
        .expect("bad groups");

        bars(&dir.join("b_empty"), "e", "v", &[], true).expect("no bars");
        bars(
            &dir.join("b_bad"),
            "bad",
            "v",
            &[("nan", f64::NAN), ("inf", f64::INFINITY), ("zero", 0.0)],
            true,
        )
        .expect("bad bars");
        bars(&dir.join("b_zero"), "zero", "v", &[("z", 0.0)], false).expect("zero bar");

        for entry in std::fs::read_dir(&dir).expect("read dir") {
            let path = entry.expect("entry").path();
            if path.extension().is_some_and(|e| e == "png") {
                assert_png(&path);
            }
        }
        assert_no_partial(&dir);
    }

    #[test]
    fn long_runs_draw() {
        // Four panels of 80 000 samples each, like a 1600 s mission at 50 Hz.
        let dir = temp_dir("long");
        let n = 80_000;
        let (t, y) = wave(n, |t| (0.05 * t).sin() + 0.01 * (7.0 * t).sin());
        let (_, r) = wave(n, |t| (0.05 * t).sin());
        let p: Vec<Panel> = ["x [m]", "y [m]", "z [m]", "psi [rad]"]
            .into_iter()
            .map(|y_label| Panel {
                y_label,
                series: vec![
                    Series {
                        label: "actual",
                        x: &t,
                        y: &y,
                        dashed: false,
                    },
                    Series {
                        label: "reference",
                        x: &t,
                        y: &r,
                        dashed: true,
                    },
                ],
            })
            .collect();
        let stem = dir.join("long");
        panels(&stem, "Long run", "t [s]", &p, true).expect("panels");
        assert_png(&stem.with_extension("png"));
        assert_no_partial(&dir);
    }

    #[test]
    fn failed_write_leaves_nothing() {
        let dir = temp_dir("fail");
        // A directory where the file should go makes the final rename fail.
        std::fs::create_dir_all(dir.join("taken.png").join("x")).expect("mkdir");
        let err = bars(&dir.join("taken"), "t", "v", &[("a", 1.0)], false);
        assert!(err.is_err());
        assert_no_partial(&dir);
        assert!(path_3d(Path::new("/"), "t", &[], &[], false).is_err());
    }

    #[test]
    fn helpers() {
        assert_eq!(padded(None, 0.1), (0.0, 1.0));
        assert_eq!(padded(Some((2.0, 2.0)), 0.1), (1.8, 2.2));
        assert_eq!(padded(Some((0.0, 0.0)), 0.1), (-1.0, 1.0));
        assert_eq!(padded(Some((0.0, 10.0)), 0.1), (-1.0, 11.0));
        assert_eq!(fmt_value(0.12345), "0.1235");
        assert_eq!(fmt_value(123.456), "123.5");
        assert_eq!(fmt_value(-2.0), "-2");
        assert_eq!(fmt_value(0.05), "0.05");
        assert_eq!(fmt_value(1234.0), "1234");
        assert_eq!(fmt_value(2e-5), "2.000e-5");
        assert_eq!(fmt_value(f64::NAN), "n/a");
        assert_eq!(category_name(&["a".into(), "b".into()], 1.0), "b");
        assert_eq!(category_name(&["a".into()], 0.5), "");
        assert_eq!(category_name(&["a".into()], 3.0), "");
    }

    #[test]
    fn strokes_break_at_sharp_turns_and_dashes_are_even() {
        // A zigzag: every turn is sharp, so every segment is its own stroke.
        let zig = [(0, 0), (10, 100), (20, 0), (30, 100)];
        let strokes = split_sharp_turns(&zig);
        assert_eq!(strokes.len(), 3);
        assert!(strokes.iter().all(|s| s.len() == 2));
        // A gentle polyline stays one stroke.
        let gentle = [(0, 0), (10, 1), (20, 3), (30, 6)];
        assert_eq!(split_sharp_turns(&gentle).len(), 1);

        // 100 px straight: dashes of 12 on / 7 off -> 6 pieces (the last one partial).
        let pieces = dash(&[(0, 0), (100, 0)], 12.0, 7.0);
        assert_eq!(pieces.len(), 6);
        assert_eq!(pieces[0], vec![(0, 0), (12, 0)]);
        assert_eq!(pieces[1], vec![(19, 0), (31, 0)]);
        // Dashes carry on across vertices.
        let bent = dash(&[(0, 0), (6, 0), (6, 50)], 12.0, 7.0);
        assert_eq!(bent[0], vec![(0, 0), (6, 0), (6, 6)]);
    }

    #[test]
    fn dense_zigzag_stays_inside_the_plot() {
        // Min/max-decimated noise is one sharp zigzag; plotters' thick-line miters used to
        // draw spikes from it across the title. Render to memory and look for stray pixels.
        ensure_font().expect("font");
        let (t, y) = wave(80_000, |t| 3.4 + 0.05 * (7.0 * t).sin());
        let p = [Panel {
            y_label: "thrust [N]",
            series: vec![Series {
                label: "",
                x: &t,
                y: &y,
                dashed: false,
            }],
        }];
        let fig = PanelsFig {
            title: "zigzag",
            x_label: "t [s]",
            panels: &p,
        };
        let (w, h) = fig.size();
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            fig.draw(&root).expect("draw");
            root.present().expect("present");
        }
        let line = color(0);
        let stray = buf
            .chunks(3)
            .enumerate()
            .filter(|(i, px)| {
                let y = *i as u32 / w;
                (y < 55 || y > h - 40) && px[..] == [line.0, line.1, line.2]
            })
            .count();
        assert_eq!(stray, 0, "line pixels outside the plot area");
        // ...while the line itself is there.
        assert!(buf.chunks(3).any(|px| px[..] == [line.0, line.1, line.2]));
    }
}
