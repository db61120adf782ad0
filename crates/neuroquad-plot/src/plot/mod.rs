//! Figures for runs, reproductions, sweeps and comparisons (the paper's Figs. 6-11 and more).
//!
//! Every function here takes plain slices owned by the caller (no CSV knowledge) and writes
//! `<stem>.png`, plus `<stem>.svg` when asked ([`path_3d_rgb`] draws into memory instead):
//!
//! - [`panels()`]: stacked time-series panels sharing the x axis (position vs reference, thrusts,
//!   per-rotor flapping, ...);
//! - [`path_3d`]: the 3-D flight path against its reference (Figs. 6 and 9);
//! - [`distributions()`]: one box plot per group of a metric (sweeps, seeds);
//! - [`scatter()`]: a metric against a varied parameter, one colour per group;
//! - [`bars()`]: one value per group (e.g. controllers on one scenario).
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
//!   synced and renamed over the target by the workspace's one atomic writer
//!   ([`write_atomic_with`]), so an interrupted run never leaves a truncated image that looks
//!   whole (`docs/src/design/metrics.md`). The temporary keeps the real extension because plotters
//!   picks the encoder from it.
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
//!
//! | module | concern |
//! | --- | --- |
//! | `stroke` | the stroke engine: lines cut at sharp turns, dashes in pixels, legends |
//! | `axes` | frames and text: font, sizes, palette, titled areas, the categorical chart frame |
//! | `data` | plottable samples, axis ranges, min/max decimation, labels |
//! | `panels`, `path3d`, `distributions`, `scatter`, `bars` | the figure kinds |

mod axes;
mod bars;
mod data;
mod distributions;
mod panels;
mod path3d;
mod scatter;
mod stroke;
#[cfg(test)]
mod tests;

use crate::{PlotError, Result};
use axes::{FONT, FONT_BYTES};
use bars::BarsFig;
use distributions::DistFig;
use neuroquad_sim::eval::files::write_atomic_with;
use panels::PanelsFig;
use path3d::PathFig;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use scatter::ScatterFig;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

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

/// [`path_3d`] drawn into an RGB image in memory (row-major, 3 bytes a pixel) instead of a
/// file: the picture a Gymnasium environment's `render()` returns. Returns the image's width
/// and height and its bytes.
pub fn path_3d_rgb(
    title: &str,
    actual: &[[f64; 3]],
    reference: &[[f64; 3]],
) -> Result<(u32, u32, Vec<u8>)> {
    ensure_font()?;
    let fig = PathFig {
        title,
        actual,
        reference,
    };
    let (w, h) = fig.size();
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        fig.draw(&root)?;
        root.present().map_err(de)?;
    }
    Ok((w, h, buf))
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

/// A figure that can be drawn on any plotters backend, so PNG and SVG share one drawing code.
pub(super) trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// Registers the embedded font with plotters, once per process.
pub(super) fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// Turns a plotters error into a [`PlotError::Draw`] (the backend error types are not
/// `'static` in general, so they are carried as text).
pub(super) fn de<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// A failed PNG write as the I/O error underneath (a full disk reads "No space left on
/// device"), not the backend's debug text.
fn png_error(e: DrawingAreaErrorKind<plotters_bitmap::BitMapBackendError>) -> std::io::Error {
    use plotters_backend::DrawingErrorKind;
    use plotters_bitmap::BitMapBackendError as B;
    match e {
        DrawingAreaErrorKind::BackendError(DrawingErrorKind::DrawingError(b)) => match b {
            B::IOError(io) => io,
            // The encoder's own text is the plain one ("No space left on device (os error 28)").
            B::ImageError(image) => std::io::Error::other(image.to_string()),
            other => std::io::Error::other(format!("the PNG encoder failed: {other:?}")),
        },
        other => std::io::Error::other(de(other)),
    }
}

/// `<stem>.<ext>` (a stem such as `ident_rmse.position_m` has dots of its own, so the extension
/// is appended, not set).
fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut name = stem.as_os_str().to_os_string();
    name.push(".");
    name.push(ext);
    PathBuf::from(name)
}

/// Draw `fig` into `<stem>.png` (and `<stem>.svg`), each atomically.
fn write_figure(stem: &Path, svg: bool, fig: &impl Figure) -> Result<()> {
    ensure_font()?;
    let size = fig.size();
    // The backend is dropped inside each closure, so the file is closed before the rename.
    write_atomic_with(&with_ext(stem, "png"), |tmp| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        fig.draw(&root).map_err(std::io::Error::other)?;
        root.present().map_err(png_error)
    })?;
    if svg {
        write_atomic_with(&with_ext(stem, "svg"), |tmp| {
            let root = SVGBackend::new(tmp, size).into_drawing_area();
            fig.draw(&root).map_err(std::io::Error::other)?;
            root.present().map_err(|e| std::io::Error::other(de(e)))
        })?;
    }
    Ok(())
}
