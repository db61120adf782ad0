//! `neuroquad.run` and its `Result`: a scenario flown into memory (`eval::recorded`), handed to
//! Python as the `summary.json` dict and the `timeseries.csv` columns, and written on request as
//! the same run folder the CLI writes.

use crate::controller::{is_controller, PyController};
use crate::convert;
use crate::errors;
use crate::interrupt::interruptible;
use neuroquad_sim::eval::recorded::{record, record_cancellable, RecordedRun};
use neuroquad_sim::eval::run::RunFiles;
use neuroquad_sim::eval::EvalError;
use neuroquad_sim::source::load;
use neuroquad_sim::Simulation;
use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// The outcome of `neuroquad.run`: `summary` (the `summary.json` dict), `timeseries` (the
/// `timeseries.csv` columns as float64 arrays, every step), `to_pandas()`, `write(dir)`.
#[pyclass(frozen, module = "neuroquad", name = "Result")]
pub struct RunResult {
    run: RecordedRun,
    summary: PyOnceLock<Py<PyAny>>,
    timeseries: PyOnceLock<Py<PyDict>>,
}

impl RunResult {
    pub fn new(run: RecordedRun) -> Self {
        RunResult {
            run,
            summary: PyOnceLock::new(),
            timeseries: PyOnceLock::new(),
        }
    }
}

#[pymethods]
impl RunResult {
    /// The `summary.json` record: the same keys and values the CLI writes (parsed from the
    /// library's JSON text).
    #[getter]
    fn summary(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.summary
            .get_or_try_init(py, || {
                Ok::<_, PyErr>(convert::json_value(py, &self.run.summary)?.unbind())
            })
            .map(|v| v.clone_ref(py))
    }

    /// Every column of `timeseries.csv`, in file order, as float64 arrays (one value per step).
    #[getter]
    fn timeseries(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        self.timeseries
            .get_or_try_init(py, || {
                let d = PyDict::new(py);
                let t = &self.run.table;
                for name in t.names() {
                    let col = t.column(name).unwrap_or_default();
                    d.set_item(name, PyArray1::from_vec(py, col))?;
                }
                Ok::<_, PyErr>(d.unbind())
            })
            .map(|v| v.clone_ref(py))
    }

    /// The column names of `timeseries.csv`, in order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.run.table.names().to_vec()
    }

    /// True when the whole duration was flown.
    #[getter]
    fn completed(&self) -> bool {
        self.run.summary.completed
    }

    /// Why the run stopped early, or None.
    #[getter]
    fn error(&self) -> Option<String> {
        self.run.summary.error.clone()
    }

    /// The scenario's name.
    #[getter]
    fn scenario(&self) -> String {
        self.run.summary.scenario.clone()
    }

    /// The controller's name.
    #[getter]
    fn controller(&self) -> String {
        self.run.summary.controller.clone()
    }

    /// The time series as a pandas DataFrame (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = errors::pandas(py)?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("columns", self.columns())?;
        pd.call_method("DataFrame", (self.timeseries(py)?,), Some(&kwargs))
    }

    /// Write `dir/timeseries.csv` and `dir/summary.json` (the files `neuroquad run` writes
    /// into `OUT/<scenario>/`, byte for byte but for the wall-clock fields); returns `dir`.
    /// `dir` must be new, empty or a folder neuroquad wrote (ValueError otherwise).
    #[pyo3(signature = (dir, timeseries = true))]
    fn write(&self, py: Python<'_>, dir: PathBuf, timeseries: bool) -> PyResult<PathBuf> {
        let files = RunFiles {
            timeseries,
            figure_data: false,
        };
        py.detach(|| self.run.write(&dir, files))
            .map_err(errors::eval)?;
        Ok(dir)
    }

    /// Draw the CLI's figures of this run (`path_3d.png`, `position_yaw.png`, `thrusts.png`
    /// and the others that apply, as `neuroquad run` draws them, with `.svg` copies when
    /// `svg`) into the folder `dir`, which must be new, empty or neuroquad's (e.g. the one
    /// `write(dir)` wrote: the figures go beside its files). Returns `dir`.
    #[pyo3(signature = (dir, svg = false))]
    fn figures(&self, py: Python<'_>, dir: PathBuf, svg: bool) -> PyResult<PathBuf> {
        let run = &self.run;
        py.detach(|| {
            // The figures are a run's: a new folder gets a run's marker, so `write(dir)` after
            // them is the same kind, and a sweep's or a comparison's folder is refused.
            neuroquad_sim::eval::folder::claim_as(
                &dir,
                Some(neuroquad_sim::eval::folder::Kind::Run),
                neuroquad_sim::eval::folder::Replace::Owned,
            )
            .map_err(Figures::Folder)?;
            neuroquad_plot::figures::draw(&dir, &run.scenario, &run.figure_data(), svg)
                .map_err(Figures::Draw)
        })
        .map_err(|e| match e {
            Figures::Folder(e) => errors::eval(e),
            Figures::Draw(e) => {
                pyo3::exceptions::PyOSError::new_err(format!("figures: {}: {e}", dir.display()))
            }
        })?;
        Ok(dir)
    }

    /// A result is a value that never changes: a copy is the result itself.
    fn __copy__(slf: Bound<'_, Self>) -> Bound<'_, Self> {
        slf
    }

    fn __deepcopy__<'py>(slf: Bound<'py, Self>, _memo: &Bound<'py, PyAny>) -> Bound<'py, Self> {
        slf
    }

    fn __reduce__(&self) -> PyResult<()> {
        Err(pyo3::exceptions::PyTypeError::new_err(
            "Result cannot be pickled; Result.write(dir) keeps it as the CLI's run folder (summary.json, timeseries.csv), and the scenario, controller and seed fly it again",
        ))
    }

    fn __repr__(&self) -> String {
        let s = &self.run.summary;
        format!(
            "Result(scenario={:?}, controller={:?}, steps={}, completed={}, pos_rmse_m={:.4})",
            s.scenario, s.controller, s.steps, s.completed, s.pos_rmse_m
        )
    }
}

/// Fly `sim` with the controller argument: None (the scenario's own), a built-in name, or a
/// Python controller. A Python exception is re-raised with the partial `Result` attached as its
/// `result` attribute.
/// Why `Result.figures` failed.
enum Figures {
    Folder(EvalError),
    Draw(neuroquad_plot::PlotError),
}

pub fn fly(
    py: Python<'_>,
    sim: &Simulation,
    controller: Option<&Bound<'_, PyAny>>,
) -> PyResult<RecordedRun> {
    let origin = sim.scenario().name.clone();
    match controller {
        Some(obj) if !obj.is_none() && is_controller(obj) => {
            let mut pc = PyController::new(obj, *sim.params())?;
            pc.reset(py)?;
            // The controller needs the interpreter every step: the run stays attached.
            let run = record(sim, &mut pc);
            if let Some(err) = pc.take_error() {
                attach_partial(py, &err, run)?;
                return Err(err);
            }
            Ok(run)
        }
        other => {
            let name: Option<String> = match other {
                Some(o) if !o.is_none() => Some(o.extract::<String>().map_err(|_| {
                    PyTypeError::new_err(
                        "controller: expected a built-in name, a callable or an object with step()",
                    )
                })?),
                _ => None,
            };
            let mut ctrl = sim
                .controller(name.as_deref())
                .map_err(|e| errors::config(&origin, e))?;
            interruptible(py, |cancel| record_cancellable(sim, ctrl.as_mut(), cancel))?
                .map_err(|_| errors::eval(EvalError::Cancelled))
        }
    }
}

/// Attach the partial record of a run stopped by `err` to the exception (`err.result`), and a
/// note saying so where Python has notes (3.11+).
pub fn attach_partial(py: Python<'_>, err: &PyErr, run: RecordedRun) -> PyResult<()> {
    let steps = run.summary.steps;
    let value = err.value(py);
    value.setattr("result", Py::new(py, RunResult::new(run))?)?;
    if value.hasattr("add_note")? {
        value.call_method1(
            "add_note",
            (format!(
                "neuroquad: the run stopped after {steps} steps; its partial Result is this exception's `result`"
            ),),
        )?;
    }
    Ok(())
}

/// Fly a scenario and keep the run in memory.
///
/// `scenario`: a built-in name, a path to a TOML file, or TOML text. `controller`: None (the
/// scenario's `[controller] name`, else neural-smc-vehicle), a built-in name (`neuroquad.CONTROLLERS`), or
/// a Python controller (a callable `f(obs) -> thrusts` or an object with `step(obs)` and
/// optionally `reset()`). `seed` replaces the scenario's seed; `set` sets keys as
/// `neuroquad run --set` does (a dict `{"plant.cd": 0.08}` or a list of `"KEY=VALUE"`).
#[pyfunction]
#[pyo3(signature = (scenario, controller = None, seed = None, set = None))]
pub fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    controller: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = convert::seed)] seed: Option<u64>,
    set: Option<&Bound<'_, PyAny>>,
) -> PyResult<RunResult> {
    let src = convert::source(scenario)?;
    let mut sc = load(&src, &convert::settings(set)?).map_err(errors::load)?;
    if let Some(s) = seed {
        sc.seed = s;
    }
    let origin = sc.name.clone();
    let sim = Simulation::new(sc).map_err(|e| errors::config(&origin, e))?;
    Ok(RunResult::new(fly(py, &sim, controller)?))
}
