//! The recorder: an [`Observer`] that turns each step of a run into one row of
//! `timeseries.csv`, streamed to a writer as the run flies, and, for the figures, into a
//! bounded [`Decimator`]. Neither grows with the run's length: rows go through a buffer to the
//! writer (an [`AtomicFile`](crate::eval::files::AtomicFile) for a run folder, so the file
//! appears whole or not at all), and the figure copy keeps at most a fixed number of rows.
//!
//! `timeseries.csv` (DESIGN.md section 7): a header row, then row k with the true state at
//! `t = k Ts` and the thrusts applied over `[t_k, t_k+1)`; the documented [`BASE_COLUMNS`] come
//! first, in order, then [`EXTRA_COLUMNS`] (saturation, wind, flapping), then the controller's
//! telemetry. Numbers are written by [`number`]: the shortest text that
//! reads back to the same f64.
//!
//! ```
//! use neuroquad_sim::eval::record::Recorder;
//! use neuroquad_sim::source::{load, ScenarioSource};
//! use neuroquad_sim::Simulation;
//!
//! let sc = load(&ScenarioSource::Builtin("circle_wind".into()), &["duration_s=60".into()])?;
//! let sim = Simulation::new(sc)?;
//! let mut ctrl = sim.controller(None)?;
//! // The CSV into memory (a file in a run folder), about 1000 rows for figures.
//! let mut rec = Recorder::new(Some(Vec::new()), Some(1000));
//! sim.run(ctrl.as_mut(), &mut rec);
//! let done = rec.finish()?;
//! let csv = String::from_utf8(done.csv.unwrap()).unwrap();
//! assert_eq!(csv.lines().count(), 1 + 3000);
//! assert!(csv.starts_with("t,phi,theta,psi,"));
//! let figure = done.figure_data.unwrap();
//! assert!(figure.rows() < 1200 && figure.col("T1").is_some());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::eval::number;
use crate::eval::store::{ColumnStore, Decimator};
use crate::runner::{Observer, StepRecord};
use neuroquad_core::telemetry::Signal;
use std::io::{self, Write};

/// The documented leading columns of `timeseries.csv`, in order.
pub const BASE_COLUMNS: [&str; 22] = [
    "t", "phi", "theta", "psi", "p", "q", "r", "x", "y", "z", "u", "v", "w", "x_ref", "y_ref",
    "z_ref", "psi_ref", "T1", "T2", "T3", "T4", "mass",
];

/// Columns after the documented ones and before the controller's telemetry.
pub const EXTRA_COLUMNS: [&str; 15] = [
    "saturated",
    "wind_x",
    "wind_y",
    "wind_z",
    "wind_u",
    "wind_v",
    "wind_w",
    "flap_du1",
    "flap_dv1",
    "flap_du2",
    "flap_dv2",
    "flap_du3",
    "flap_dv3",
    "flap_du4",
    "flap_dv4",
];

/// The columns of a run whose controller exposes the telemetry `signals`.
pub fn column_names(signals: &[Signal]) -> Vec<String> {
    BASE_COLUMNS
        .iter()
        .chain(EXTRA_COLUMNS.iter())
        .copied()
        .chain(signals.iter().map(|s| s.name))
        .map(str::to_string)
        .collect()
}

/// Fill `row` with the values of one step, in [`column_names`] order.
fn fill_row(row: &mut Vec<f64>, r: &StepRecord<'_>) {
    let x = r.state;
    let re = r.reference;
    let th = r.thrusts.0;
    let f = r.flap;
    let (wi, wb) = (r.wind_inertial, r.wind_body);
    row.clear();
    row.extend_from_slice(&[
        r.t, x.phi, x.theta, x.psi, x.p, x.q, x.r, x.x, x.y, x.z, x.u, x.v, x.w, re.pos.x,
        re.pos.y, re.pos.z, re.yaw, th[0], th[1], th[2], th[3], r.mass,
    ]);
    row.extend_from_slice(&[
        r.saturated as u8 as f64,
        wi.x,
        wi.y,
        wi.z,
        wb.x,
        wb.y,
        wb.z,
        f[0][0],
        f[0][1],
        f[1][0],
        f[1][1],
        f[2][0],
        f[2][1],
        f[3][0],
        f[3][1],
    ]);
    row.extend_from_slice(r.telemetry);
}

/// Writes `timeseries.csv`'s bytes: the header, then one row per call.
pub struct TimeseriesWriter<W: Write> {
    out: W,
    line: Vec<u8>,
    buf: ryu::Buffer,
    rows: usize,
}

impl<W: Write> TimeseriesWriter<W> {
    /// Write the header row of `names` to `out`.
    pub fn new(mut out: W, names: &[String]) -> io::Result<Self> {
        let mut line = names.join(",").into_bytes();
        line.push(b'\n');
        out.write_all(&line)?;
        Ok(TimeseriesWriter {
            out,
            line,
            buf: ryu::Buffer::new(),
            rows: 0,
        })
    }

    /// Write one row.
    pub fn write_row(&mut self, values: &[f64]) -> io::Result<()> {
        self.line.clear();
        for (c, &v) in values.iter().enumerate() {
            if c > 0 {
                self.line.push(b',');
            }
            number::push(&mut self.line, &mut self.buf, v);
        }
        self.line.push(b'\n');
        self.rows += 1;
        self.out.write_all(&self.line)
    }

    /// Rows written.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The writer back (flushed).
    pub fn into_inner(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

impl<W: Write> std::fmt::Debug for TimeseriesWriter<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TimeseriesWriter")
            .field("rows", &self.rows)
            .finish_non_exhaustive()
    }
}

/// Records a run: CSV rows to `W`, a bounded copy for figures, or both.
#[derive(Debug)]
pub struct Recorder<W: Write> {
    /// The writer until [`Observer::on_start`] writes the header through it.
    pending: Option<W>,
    csv: Option<TimeseriesWriter<W>>,
    figure_rows: Option<usize>,
    figures: Option<Decimator>,
    names: Vec<String>,
    signals: Vec<Signal>,
    row: Vec<f64>,
    steps: usize,
    /// The first write error; later rows are dropped, [`finish`](Self::finish) reports it.
    error: Option<io::Error>,
}

/// What a finished [`Recorder`] hands back.
#[derive(Debug)]
pub struct Recording<W> {
    /// The CSV writer, flushed (commit it if it is an `AtomicFile`).
    pub csv: Option<W>,
    /// The figure copy.
    pub figure_data: Option<ColumnStore>,
    /// Steps recorded.
    pub steps: usize,
    /// The column names.
    pub names: Vec<String>,
}

impl<W: Write> Recorder<W> {
    /// A recorder that streams CSV rows to `csv` (if given) and keeps at most `figure_rows`
    /// rows for figures (if given; see [`store`](crate::eval::store)).
    pub fn new(csv: Option<W>, figure_rows: Option<usize>) -> Self {
        Recorder {
            pending: csv,
            csv: None,
            figure_rows,
            figures: None,
            names: Vec::new(),
            signals: Vec::new(),
            row: Vec::new(),
            steps: 0,
            error: None,
        }
    }

    /// Column names (known once the run has started).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Flush the CSV and hand back what was recorded, or the first write error.
    pub fn finish(mut self) -> io::Result<Recording<W>> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        // A run that never started still gets a header-only file.
        if self.csv.is_none() && self.pending.is_some() {
            self.start(&[])?;
        }
        let csv = self.csv.map(TimeseriesWriter::into_inner).transpose()?;
        Ok(Recording {
            csv,
            figure_data: self.figures.map(|f| f.finish().with_signals(self.signals)),
            steps: self.steps,
            names: self.names,
        })
    }

    fn start(&mut self, signals: &[Signal]) -> io::Result<()> {
        self.names = column_names(signals);
        self.signals = signals.to_vec();
        self.row = Vec::with_capacity(self.names.len());
        if let Some(cap) = self.figure_rows {
            self.figures = Some(Decimator::new(self.names.clone(), cap));
        }
        if let Some(out) = self.pending.take() {
            self.csv = Some(TimeseriesWriter::new(out, &self.names)?);
        }
        Ok(())
    }
}

impl<W: Write> Observer for Recorder<W> {
    fn on_start(&mut self, signals: &[Signal]) {
        if let Err(e) = self.start(signals) {
            self.error.get_or_insert(e);
        }
    }

    fn on_step(&mut self, r: &StepRecord<'_>) {
        self.steps += 1;
        fill_row(&mut self.row, r);
        if let Some(f) = &mut self.figures {
            f.push(&self.row);
        }
        if self.error.is_none() {
            if let Some(w) = &mut self.csv {
                if let Err(e) = w.write_row(&self.row) {
                    self.error = Some(e);
                }
            }
        }
    }

    fn wants_steps(&self) -> bool {
        self.pending.is_some() || self.csv.is_some() || self.figure_rows.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::{load, ScenarioSource};
    use crate::Simulation;

    /// A writer that accepts `room` bytes, then fails (a full disk).
    #[derive(Debug)]
    struct Full {
        room: usize,
    }

    impl Write for Full {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            if buf.len() > self.room {
                return Err(io::Error::other("no space left"));
            }
            self.room -= buf.len();
            Ok(buf.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    fn fly<W: Write>(rec: &mut Recorder<W>) {
        let sc = load(
            &ScenarioSource::Builtin("circle_wind".into()),
            &["duration_s=12".into()],
        )
        .unwrap();
        let sim = Simulation::new(sc).unwrap();
        let mut ctrl = sim.controller(None).unwrap();
        sim.run(ctrl.as_mut(), rec);
    }

    #[test]
    fn a_failed_write_is_reported_not_swallowed() {
        let mut rec = Recorder::new(Some(Full { room: 50_000 }), None);
        fly(&mut rec);
        let e = rec.finish().unwrap_err();
        assert!(e.to_string().contains("no space"), "{e}");
    }

    #[test]
    fn rows_read_back_to_the_recorded_numbers() {
        let mut rec = Recorder::new(Some(Vec::new()), Some(DEFAULT_ROWS));
        fly(&mut rec);
        let done = rec.finish().unwrap();
        let text = String::from_utf8(done.csv.unwrap()).unwrap();
        let fig = done.figure_data.unwrap();
        // 600 steps fit the figure copy whole: it must hold exactly the file's numbers.
        assert_eq!((done.steps, fig.rows()), (600, 600));
        let names: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        assert_eq!(names, done.names);
        for (i, line) in text.lines().skip(1).enumerate().step_by(97) {
            for (name, cell) in names.iter().zip(line.split(',')) {
                let v: f64 = cell.parse().unwrap();
                assert_eq!(
                    v.to_bits(),
                    fig.col(name).unwrap()[i].to_bits(),
                    "{name} row {i}"
                );
            }
        }
    }

    const DEFAULT_ROWS: usize = crate::eval::store::DEFAULT_CAPACITY;
}
