//! neuroquad's figures as a library, below the front ends: the CLI draws a run's figures with
//! it, and the Python module draws the same ones (`Result.figures`) and the Gymnasium
//! environments' `render()` image with the same code. It knows files and pixels; the simulator
//! below it knows neither.
//!
//! - [`plot`]: the plot engine (stacked panels, the 3-D path, box plots, scatter, bars), each
//!   written atomically as PNG (and SVG), or the 3-D path drawn into an RGB buffer
//!   ([`plot::path_3d_rgb`]);
//! - [`figures`]: which figures a run draws, from its bounded figure copy
//!   (`neuroquad_sim::eval::store::ColumnStore`).

pub mod figures;
pub mod plot;

use thiserror::Error;

/// Why a figure could not be drawn or written.
#[derive(Debug, Error)]
pub enum PlotError {
    /// plotters refused to draw (carried as text: its error types borrow the backend).
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The embedded font could not be registered.
    #[error("the embedded font DejaVuSans.ttf could not be parsed")]
    Font,
    /// Writing a figure file failed (the file and what was being done).
    #[error(transparent)]
    File(#[from] neuroquad_sim::eval::files::FileError),
}

/// What the figure functions return.
pub type Result<T> = std::result::Result<T, PlotError>;
