//! The recorder: an [`Observer`] that turns each step of a run into one row of
//! `timeseries.csv`, streamed to a writer as the run flies, and, for the figures, into a
//! bounded [`Decimator`]. Neither grows with the run's length: rows go through a buffer to the
//! writer (an [`AtomicFile`](crate::eval::files::AtomicFile) for a run folder, so the file
//! appears whole or not at all), and the figure copy keeps at most a fixed number of rows.
//!
//! `timeseries.csv` (`docs/src/reference/outputs.md`): a header row, then row k with the true state
//! at
//! `t = k Ts`; the fixed [`COLUMNS`] (the documented [`BASE_COLUMNS`] first, in order, then
//! saturation, wind, flapping, the actuator chain, the estimate and the raw measurements), then
//! the controller's telemetry. Numbers are written by [`number`]: the shortest text that reads
//! back to the same f64.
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
use neuroquad_core::math::euler_321;
use neuroquad_core::telemetry::Signal;
use std::io::{self, Write};

/// One fixed column of `timeseries.csv`: its name and how its value is read from a step's
/// record. [`COLUMNS`] is the one list: the header, each row and the figure copy are derived
/// from it, so a name and its number cannot drift apart.
#[derive(Clone, Copy)]
pub struct CsvColumn {
    /// Header name.
    pub name: &'static str,
    /// The value in a step's record (`NaN` when the run has no such quantity).
    pub read: fn(&StepRecord<'_>) -> f64,
}

impl std::fmt::Debug for CsvColumn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name)
    }
}

const fn col(name: &'static str, read: fn(&StepRecord<'_>) -> f64) -> CsvColumn {
    CsvColumn { name, read }
}

fn fix_position(r: &StepRecord<'_>, i: usize) -> f64 {
    r.readings.fix.map_or(f64::NAN, |f| f.position[i])
}

fn fix_attitude(r: &StepRecord<'_>, i: usize) -> f64 {
    match r.readings.fix.and_then(|f| f.attitude) {
        Some(q) => {
            let (phi, theta, psi) = euler_321(&q);
            [phi, theta, psi][i]
        }
        None => f64::NAN,
    }
}

fn imu(r: &StepRecord<'_>, accel: bool, i: usize) -> f64 {
    r.readings
        .imu
        .map_or(f64::NAN, |s| if accel { s.accel[i] } else { s.gyro[i] })
}

/// Every fixed column of `timeseries.csv`, in order (the controller's telemetry follows):
///
/// 1. the 22 documented ones (`docs/src/reference/outputs.md`): time, the true state at `t_k`, the
///    reference, `T1..T4` = the thrust each rotor delivers at `t_k` (the actuator state), the
///    true mass;
/// 2. `saturated`, the wind (inertial, body), the flapping deltas per rotor;
/// 3. `ctrl_T1..4`: the controller's output at `k`; `cmd_T1..4`: what the motors receive over
///    `[t_k, t_k+1)`, after the transport delay and the limits (without actuator dynamics,
///    delay or faults the three thrust quadruples are equal);
/// 4. `est_*`: the state the controller received at `t_k` (the estimator's output);
/// 5. the raw measurements the flight software held at `t_k`: the latest position frame
///    (`meas_x..z`, its mocap attitude `meas_phi..psi`, yaw in (-pi, pi]), its age
///    `meas_age_s = t_k - t_valid`, the frames that arrived during the period that ended at
///    `t_k` (`meas_new`), the latest IMU sample (`imu_gx..gz` rad/s, `imu_ax..az` m/s^2).
///    `NaN` where the run has no such sensor (or before its first frame).
pub const COLUMNS: &[CsvColumn] = &[
    col("t", |r| r.t),
    col("phi", |r| r.state.phi),
    col("theta", |r| r.state.theta),
    col("psi", |r| r.state.psi),
    col("p", |r| r.state.p),
    col("q", |r| r.state.q),
    col("r", |r| r.state.r),
    col("x", |r| r.state.x),
    col("y", |r| r.state.y),
    col("z", |r| r.state.z),
    col("u", |r| r.state.u),
    col("v", |r| r.state.v),
    col("w", |r| r.state.w),
    col("x_ref", |r| r.reference.pos.x),
    col("y_ref", |r| r.reference.pos.y),
    col("z_ref", |r| r.reference.pos.z),
    col("psi_ref", |r| r.reference.yaw),
    col("T1", |r| r.thrusts.0[0]),
    col("T2", |r| r.thrusts.0[1]),
    col("T3", |r| r.thrusts.0[2]),
    col("T4", |r| r.thrusts.0[3]),
    col("mass", |r| r.mass),
    // Extra columns.
    col("saturated", |r| r.saturated as u8 as f64),
    col("wind_x", |r| r.wind_inertial.x),
    col("wind_y", |r| r.wind_inertial.y),
    col("wind_z", |r| r.wind_inertial.z),
    col("wind_u", |r| r.wind_body.x),
    col("wind_v", |r| r.wind_body.y),
    col("wind_w", |r| r.wind_body.z),
    col("flap_du1", |r| r.flap[0][0]),
    col("flap_dv1", |r| r.flap[0][1]),
    col("flap_du2", |r| r.flap[1][0]),
    col("flap_dv2", |r| r.flap[1][1]),
    col("flap_du3", |r| r.flap[2][0]),
    col("flap_dv3", |r| r.flap[2][1]),
    col("flap_du4", |r| r.flap[3][0]),
    col("flap_dv4", |r| r.flap[3][1]),
    // The actuator chain.
    col("ctrl_T1", |r| r.requested.0[0]),
    col("ctrl_T2", |r| r.requested.0[1]),
    col("ctrl_T3", |r| r.requested.0[2]),
    col("ctrl_T4", |r| r.requested.0[3]),
    col("cmd_T1", |r| r.command.0[0]),
    col("cmd_T2", |r| r.command.0[1]),
    col("cmd_T3", |r| r.command.0[2]),
    col("cmd_T4", |r| r.command.0[3]),
    // What the controller received.
    col("est_phi", |r| r.estimate.phi),
    col("est_theta", |r| r.estimate.theta),
    col("est_psi", |r| r.estimate.psi),
    col("est_p", |r| r.estimate.p),
    col("est_q", |r| r.estimate.q),
    col("est_r", |r| r.estimate.r),
    col("est_x", |r| r.estimate.x),
    col("est_y", |r| r.estimate.y),
    col("est_z", |r| r.estimate.z),
    col("est_u", |r| r.estimate.u),
    col("est_v", |r| r.estimate.v),
    col("est_w", |r| r.estimate.w),
    // Raw measurements.
    col("meas_x", |r| fix_position(r, 0)),
    col("meas_y", |r| fix_position(r, 1)),
    col("meas_z", |r| fix_position(r, 2)),
    col("meas_phi", |r| fix_attitude(r, 0)),
    col("meas_theta", |r| fix_attitude(r, 1)),
    col("meas_psi", |r| fix_attitude(r, 2)),
    col("meas_age_s", |r| {
        r.readings.fix.map_or(f64::NAN, |f| r.t - f.t_valid)
    }),
    col("meas_new", |r| {
        r.readings.arrivals.map_or(f64::NAN, f64::from)
    }),
    col("imu_gx", |r| imu(r, false, 0)),
    col("imu_gy", |r| imu(r, false, 1)),
    col("imu_gz", |r| imu(r, false, 2)),
    col("imu_ax", |r| imu(r, true, 0)),
    col("imu_ay", |r| imu(r, true, 1)),
    col("imu_az", |r| imu(r, true, 2)),
];

/// The names of `N` consecutive columns of [`COLUMNS`] from `from`.
const fn names<const N: usize>(from: usize) -> [&'static str; N] {
    let mut out = [""; N];
    let mut i = 0;
    while i < N {
        out[i] = COLUMNS[from + i].name;
        i += 1;
    }
    out
}

/// The documented leading columns of `timeseries.csv`, in order (the first of [`COLUMNS`]).
pub const BASE_COLUMNS: [&str; 22] = names(0);

/// The next columns (saturation, wind, flapping), as before the actuator and sensor columns.
pub const EXTRA_COLUMNS: [&str; 15] = names(22);

/// The columns of a run whose controller exposes the telemetry `signals`.
pub fn column_names(signals: &[Signal]) -> Vec<String> {
    COLUMNS
        .iter()
        .map(|c| c.name)
        .chain(signals.iter().map(|s| s.name))
        .map(str::to_string)
        .collect()
}

/// Fill `row` with the values of one step, in [`column_names`] order.
pub fn fill_row(row: &mut Vec<f64>, r: &StepRecord<'_>) {
    row.clear();
    row.extend(COLUMNS.iter().map(|c| (c.read)(r)));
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
                // A zero is written `0.0` whatever its sign (`eval::number`).
                assert_eq!(
                    v.to_bits(),
                    (fig.col(name).unwrap()[i] + 0.0).to_bits(),
                    "{name} row {i}"
                );
            }
        }
    }

    const DEFAULT_ROWS: usize = crate::eval::store::DEFAULT_CAPACITY;

    #[test]
    fn the_documented_columns_lead_and_names_are_unique() {
        assert_eq!(
            BASE_COLUMNS.join(","),
            "t,phi,theta,psi,p,q,r,x,y,z,u,v,w,x_ref,y_ref,z_ref,psi_ref,T1,T2,T3,T4,mass"
        );
        assert_eq!(EXTRA_COLUMNS[0], "saturated");
        let mut names: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), COLUMNS.len());
    }
}
