//! `scenarios`, `controllers`, `sweep` and `compare`: the CLI's commands of the same names,
//! through the evaluation library (`eval::sweep`, `eval::compare`), with Python values in and
//! out. They write files only when given `out` (the CLI's figures are not drawn: plotting lives
//! in the CLI).

use crate::controller::{is_controller, name_of, PyController};
use crate::convert;
use crate::errors;
use crate::interrupt::interruptible;
use crate::results::attach_partial;
use neuroquad_sim::controllers::NAMES;
use neuroquad_sim::eval::compare;
use neuroquad_sim::eval::folder::{Kind, Replace, Staging};
use neuroquad_sim::eval::recorded::record;
use neuroquad_sim::eval::run::RunFiles;
use neuroquad_sim::eval::summary::Summary;
use neuroquad_sim::eval::sweep::{
    self as sweeps, controller_stats, header, to_csv, write_results, write_shard, write_timing,
    Definition, Plan, Row, Shard, SweepSpec, Timing,
};
use neuroquad_sim::eval::EvalError;
use neuroquad_sim::name::check_name;
use neuroquad_sim::scenario::{Scenario, BUILTINS};
use neuroquad_sim::source::load;
use neuroquad_sim::Simulation;
use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use std::path::PathBuf;
use std::time::Instant;

/// The built-in scenarios: `{name: description}` (what `neuroquad scenarios` prints).
#[pyfunction]
pub fn scenarios(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for b in BUILTINS.iter() {
        let desc = Scenario::from_toml(b.toml)
            .map(|s| s.description)
            .unwrap_or_else(|e| format!("(invalid: {e})"));
        d.set_item(b.name, desc)?;
    }
    Ok(d)
}

/// The built-in controllers' names, in the order comparisons list them.
#[pyfunction]
pub fn controllers() -> Vec<&'static str> {
    NAMES.to_vec()
}

/// `vary=`: a list of `"KEY=LO..HI"` / `"KEY=A,B,C"` strings, or a dict whose values are such
/// a spec (`"0.01..0.1"`), a `(lo, hi)` tuple (uniform) or a list of values.
fn vary_specs(vary: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(v) = vary else {
        return Ok(Vec::new());
    };
    let Ok(d) = v.cast::<PyDict>() else {
        return convert::strings(Some(v), "vary");
    };
    d.iter()
        .map(|(k, spec)| {
            let key: String = k.extract()?;
            let text = if spec.is_instance_of::<PyString>() {
                spec.extract::<String>()?
            } else if let Ok(t) = spec.cast::<PyTuple>() {
                let (lo, hi): (f64, f64) = t.extract().map_err(|_| {
                    PyTypeError::new_err(format!("vary[{key:?}]: a tuple must be (lo, hi)"))
                })?;
                format!("{lo:?}..{hi:?}")
            } else if spec.is_instance_of::<PyList>() {
                let vals: Vec<f64> = spec.extract()?;
                vals.iter()
                    .map(|v| format!("{v:?}"))
                    .collect::<Vec<_>>()
                    .join(",")
            } else {
                return Err(PyTypeError::new_err(format!(
                    "vary[{key:?}]: expected \"LO..HI\", (lo, hi) or a list of values"
                )));
            };
            Ok(format!("{key}={text}"))
        })
        .collect()
}

/// A flown sweep: `table` (the `sweep.csv` columns), `stats` (the `results` of `sweep.json`),
/// `definition`, `csv`, `to_pandas()`, `write(dir)`.
#[pyclass(module = "neuroquad", name = "SweepResult")]
pub struct SweepResult {
    def: Definition,
    rows: Vec<Row>,
    shard: Option<Shard>,
    indices: Vec<usize>,
    wall_s: f64,
    threads: usize,
}

#[pymethods]
impl SweepResult {
    /// The `sweep.csv` text.
    #[getter]
    fn csv(&self) -> String {
        String::from_utf8_lossy(&to_csv(&self.def, &self.rows)).into_owned()
    }

    /// The `sweep.csv` columns: `index`, `seed` (int arrays), `controller`, `error` (lists),
    /// each varied key and metric (float arrays, NaN where nothing was scored), `completed`.
    #[getter]
    fn table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let names = header(&self.def);
        let nv = self.def.vary.len();
        let r = &self.rows;
        let mut it = names.iter();
        let put = |name: Option<&String>, v: Bound<'py, PyAny>| -> PyResult<()> {
            d.set_item(name.expect("header matches rows"), v)
        };
        put(
            it.next(),
            PyArray1::from_vec(py, r.iter().map(|x| x.index as u64).collect()).into_any(),
        )?;
        put(
            it.next(),
            PyArray1::from_vec(py, r.iter().map(|x| x.seed).collect()).into_any(),
        )?;
        put(
            it.next(),
            PyList::new(py, r.iter().map(|x| x.controller.as_str()))?.into_any(),
        )?;
        for j in 0..nv {
            put(
                it.next(),
                PyArray1::from_vec(py, r.iter().map(|x| x.values[j]).collect()).into_any(),
            )?;
        }
        for j in 0..self.def.metrics.len() {
            let col: Vec<f64> = r.iter().map(|x| x.metrics[j].unwrap_or(f64::NAN)).collect();
            put(it.next(), PyArray1::from_vec(py, col).into_any())?;
        }
        put(
            it.next(),
            PyArray1::from_vec(py, r.iter().map(|x| x.completed).collect()).into_any(),
        )?;
        put(
            it.next(),
            PyList::new(py, r.iter().map(|x| x.error.clone()))?.into_any(),
        )?;
        Ok(d)
    }

    /// Per controller: runs, completed, failures, failure_rate and per metric n, median, p95,
    /// max over the completed runs (the `results` of `sweep.json`).
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::json_value(py, &controller_stats(&self.def, &self.rows))
    }

    /// The sweep's definition (the `definition` of `sweep.json`).
    #[getter]
    fn definition<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::json_value(py, &self.def)
    }

    /// The table as a pandas DataFrame (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = errors::pandas(py)?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("columns", header(&self.def))?;
        pd.call_method("DataFrame", (self.table(py)?,), Some(&kwargs))
    }

    /// Write `sweep.csv`, `sweep.json`, `timing.json` (and `shard.json` for a shard) into `dir`,
    /// staged and swapped into place as a unit (as `neuroquad sweep --out DIR --no-figures`;
    /// `dir` must be new, empty or a folder neuroquad wrote, ValueError otherwise);
    /// returns `dir`.
    fn write(&mut self, py: Python<'_>, dir: PathBuf) -> PyResult<PathBuf> {
        let timing = Timing {
            wall_s: self.wall_s,
            flight_wall_s: self.wall_s,
            threads: self.threads,
            runs: self.indices.len(),
            controllers: self.def.controllers.len(),
        };
        let (def, rows, shard, indices) = (&self.def, &mut self.rows, self.shard, &self.indices);
        py.detach(|| {
            let staging = Staging::create_as(&dir, Some(Kind::Sweep), Replace::Owned)?;
            write_results(staging.dir(), def, rows)?;
            if let Some(s) = shard {
                write_shard(staging.dir(), def, s, indices, rows)?;
            }
            write_timing(staging.dir(), &timing)?;
            Ok::<_, EvalError>(staging.commit()?)
        })
        .map_err(errors::eval)?;
        Ok(dir)
    }

    fn __len__(&self) -> usize {
        self.rows.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "SweepResult(scenario={:?}, runs={}, controllers={:?}, rows={})",
            self.def.scenario,
            self.def.runs,
            self.def.controllers,
            self.rows.len()
        )
    }
}

/// A Monte-Carlo sweep, as `neuroquad sweep` flies it (same seeds, same rows, same files).
///
/// `scenario`: a built-in name or a TOML path. `runs`: how many. `vary`: keys to sample (see
/// `neuroquad sweep --vary`). `controllers`: names (default: the scenario's own). `set`: keys
/// set for every run. `seed`: the sweep seed (default: the scenario's). `shard`: `"I/N"` to fly
/// one slice. `out`: fly into that folder as the CLI does (rows journalled as they finish, the
/// folder written as a unit; a folder neuroquad did not write is refused with ValueError);
/// `resume`: continue an interrupted sweep of `out`. Runs in
/// parallel, detached from the interpreter.
#[pyfunction]
#[pyo3(signature = (scenario, runs, *, vary = None, controllers = None, set = None, seed = None,
    shard = None, out = None, resume = false))]
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    scenario: String,
    #[pyo3(from_py_with = convert::runs)] runs: usize,
    vary: Option<&Bound<'_, PyAny>>,
    controllers: Option<&Bound<'_, PyAny>>,
    set: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = convert::seed)] seed: Option<u64>,
    shard: Option<String>,
    out: Option<PathBuf>,
    resume: bool,
) -> PyResult<SweepResult> {
    let spec = SweepSpec {
        scenario: Some(scenario),
        runs: Some(runs),
        seed,
        controllers: convert::strings(controllers, "controllers")?,
        set: convert::settings(set)?,
        vary: vary_specs(vary)?,
    };
    let plan = Plan::new(&spec).map_err(errors::eval)?;
    let shard = shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(errors::eval)?;
    let runs = plan.definition().runs;
    let indices: Vec<usize> = match shard {
        Some(s) => s.indices(runs),
        None => (0..runs).collect(),
    };
    let wall = Instant::now();
    let mut plan = plan;
    let rows = interruptible(py, |cancel| {
        plan.cancel_on(cancel.clone());
        match &out {
            // Through the CLI's path: rows journalled as they finish (`resume` continues an
            // interrupted sweep, one stopped by Ctrl-C too), the folder staged and swapped in
            // as a unit.
            Some(dir) => {
                let flown = sweeps::fly(&plan, dir, shard, resume, &|| {})?;
                let rows = flown.rows.clone();
                flown.commit(wall.elapsed().as_secs_f64())?;
                Ok::<_, EvalError>(rows)
            }
            None => {
                let rows = plan.run(&indices, &|| {});
                if plan.is_cancelled() {
                    return Err(EvalError::Cancelled);
                }
                Ok(rows)
            }
        }
    })?
    .map_err(errors::eval)?;
    Ok(SweepResult {
        def: plan.definition().clone(),
        rows,
        shard,
        indices,
        wall_s: wall.elapsed().as_secs_f64(),
        threads: rayon_threads(),
    })
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Every controller on every scenario: `summaries` (one `summary.json` dict per pair, scenario
/// then controller order), `markdown` (`comparison.md`), `csv` (`comparison.csv`),
/// `to_pandas()`.
#[pyclass(module = "neuroquad", name = "CompareResult")]
pub struct CompareResult {
    results: Vec<Summary>,
    out: Option<PathBuf>,
}

#[pymethods]
impl CompareResult {
    /// One `summary.json` dict per pair.
    #[getter]
    fn summaries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::json_value(py, &self.results)
    }

    /// The `comparison.md` text: the headline table, then every metric.
    #[getter]
    fn markdown(&self) -> String {
        compare::markdown(&self.results)
    }

    /// The `comparison.csv` text: every metric of every pair at full precision.
    #[getter]
    fn csv(&self) -> String {
        String::from_utf8_lossy(&compare::csv(&self.results)).into_owned()
    }

    /// Where the run folders and tables were written, or None.
    #[getter]
    fn out(&self) -> Option<PathBuf> {
        self.out.clone()
    }

    /// `comparison.csv` as a pandas DataFrame (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let io = py.import("io")?.call_method1("StringIO", (self.csv(),))?;
        errors::pandas(py)?.call_method1("read_csv", (io,))
    }

    fn __repr__(&self) -> String {
        format!("CompareResult(pairs={})", self.results.len())
    }
}

/// What flies in a comparison: a built-in name or a Python controller.
enum Pick<'py> {
    Named(String),
    Python(Bound<'py, PyAny>, String),
}

impl Pick<'_> {
    fn name(&self) -> &str {
        match self {
            Pick::Named(n) | Pick::Python(_, n) => n,
        }
    }
}

/// Every controller on every scenario, as `neuroquad compare` flies them.
///
/// `scenarios`: names, paths or TOML texts (default: the built-ins). `controllers`: built-in
/// names and Python controllers (default: every built-in). `set`: keys set on every scenario.
/// `out`: write each pair's run folder (`OUT/<scenario>/<controller>/`) and
/// `comparison.md`/`comparison.csv` there (new, empty or a folder neuroquad wrote; ValueError
/// otherwise); without it nothing is kept on disk. A Python controller's `name` names its
/// folder: it is checked as any name that becomes a path.
/// `summaries_only`: no `timeseries.csv` per pair. Built-in controllers fly in parallel,
/// detached from the interpreter; Python controllers fly one after the other.
#[pyfunction]
#[pyo3(name = "compare", signature = (scenarios = None, controllers = None, *, set = None,
    out = None, summaries_only = false))]
pub fn compare_pairs(
    py: Python<'_>,
    scenarios: Option<&Bound<'_, PyAny>>,
    controllers: Option<&Bound<'_, PyAny>>,
    set: Option<&Bound<'_, PyAny>>,
    out: Option<PathBuf>,
    summaries_only: bool,
) -> PyResult<CompareResult> {
    let settings = convert::settings(set)?;
    // Every input is checked before anything flies.
    let scenario_list: Vec<Scenario> = match scenarios {
        None => compare::load_scenarios(&[], &settings).map_err(errors::eval)?,
        Some(s) if s.is_none() => compare::load_scenarios(&[], &settings).map_err(errors::eval)?,
        Some(s) => {
            let items: Vec<Bound<'_, PyAny>> = if s.is_instance_of::<PyString>() {
                vec![s.clone()]
            } else {
                s.try_iter()
                    .and_then(|i| i.collect::<PyResult<_>>())
                    .map_err(|e| convert::named(py, "scenarios", e))?
            };
            items
                .iter()
                .map(|x| load(&convert::source(x)?, &settings).map_err(errors::load))
                .collect::<PyResult<_>>()?
        }
    };
    let picks: Vec<Pick<'_>> = match controllers {
        Some(c) if !c.is_none() => {
            // One name or one Python controller, or a sequence of them.
            let items: Vec<Bound<'_, PyAny>> = if is_controller(c) || c.is_instance_of::<PyString>()
            {
                vec![c.clone()]
            } else {
                c.try_iter()
                    .and_then(|i| i.collect::<PyResult<_>>())
                    .map_err(|e| convert::named(py, "controllers", e))?
            };
            items
                .into_iter()
                .map(|x| {
                    if x.is_instance_of::<PyString>() {
                        Ok(Pick::Named(
                            x.extract()
                                .map_err(|e| convert::named(py, "controllers", e))?,
                        ))
                    } else if is_controller(&x) {
                        let n = name_of(&x)?;
                        check_name("controllers[].name", &n).map_err(errors::setting)?;
                        Ok(Pick::Python(x, n))
                    } else {
                        Err(PyTypeError::new_err(
                            "controllers: expected names and Python controllers",
                        ))
                    }
                })
                .collect::<PyResult<_>>()?
        }
        _ => NAMES.iter().map(|n| Pick::Named(n.to_string())).collect(),
    };
    let named: Vec<String> = picks
        .iter()
        .filter_map(|p| match p {
            Pick::Named(n) => Some(n.clone()),
            Pick::Python(..) => None,
        })
        .collect();
    compare::controllers(&named).map_err(errors::eval)?;
    let mut seen = std::collections::BTreeSet::new();
    for p in &picks {
        if !seen.insert(p.name().to_string()) {
            return Err(PyValueError::new_err(format!(
                "controllers: `{}` is given twice (a Python controller needs a name of its own: set its `name`)",
                p.name()
            )));
        }
    }

    let files = if summaries_only {
        RunFiles::SUMMARY_ONLY
    } else {
        RunFiles {
            timeseries: true,
            figure_data: false,
        }
    };
    // Without `out` the pairs fly into a scratch folder that is removed afterwards.
    let scratch = out.is_none().then(|| {
        std::env::temp_dir().join(format!(
            "neuroquad-compare-{}-{:?}",
            std::process::id(),
            Instant::now()
        ))
    });
    let dir = out.clone().or(scratch.clone()).expect("one of the two");
    let files = if scratch.is_some() {
        RunFiles::SUMMARY_ONLY
    } else {
        files
    };
    // OUT is written as a unit, as the CLI's: the pairs and the tables of this comparison.
    let staging = match (&out, &scratch) {
        (Some(o), _) => {
            Some(Staging::create_as(o, Some(Kind::Compare), Replace::Owned).map_err(errors::eval)?)
        }
        _ => None,
    };
    let fly_into = staging
        .as_ref()
        .map(|s| s.dir().to_path_buf())
        .unwrap_or(dir);
    let result = fly_all(py, &scenario_list, &picks, &named, &fly_into, files);
    if let Some(s) = &scratch {
        let _ = std::fs::remove_dir_all(s);
    }
    let results = result?;
    if let Some(staging) = staging {
        compare::write_tables(staging.dir(), &results)
            .and_then(|_| staging.commit().map(|_| ()))
            .map_err(|e| errors::eval(EvalError::File(e)))?;
    }
    Ok(CompareResult { results, out })
}

/// Fly the built-in pairs in parallel and the Python ones in turn; results in pair order.
fn fly_all(
    py: Python<'_>,
    scenarios: &[Scenario],
    picks: &[Pick<'_>],
    named: &[String],
    dir: &std::path::Path,
    files: RunFiles,
) -> PyResult<Vec<Summary>> {
    let builtin_pairs = compare::pairs(scenarios, named);
    let flown: Vec<Summary> = interruptible(py, |cancel| {
        compare::fly_pairs_cancellable(
            &builtin_pairs,
            dir,
            files,
            &|_| Ok::<_, EvalError>(()),
            cancel,
        )
    })?
    .map_err(errors::eval)?;
    let mut flown = flown.into_iter();
    let mut results = Vec::new();
    for sc in scenarios {
        for p in picks {
            match p {
                Pick::Named(_) => results.push(flown.next().expect("one per named pair")),
                Pick::Python(obj, _) => {
                    let origin = sc.name.clone();
                    let sim =
                        Simulation::new(sc.clone()).map_err(|e| errors::config(&origin, e))?;
                    let mut pc = PyController::new(obj, *sim.params())?;
                    pc.reset(py)?;
                    let run = record(&sim, &mut pc);
                    if let Some(err) = pc.take_error() {
                        attach_partial(py, &err, run)?;
                        return Err(err);
                    }
                    compare::pair_dir(dir, sc, pc_name(&run.summary))
                        .and_then(|d| run.write(&d, files))
                        .map_err(errors::eval)?;
                    results.push(run.summary);
                }
            }
        }
    }
    Ok(results)
}

fn pc_name(s: &Summary) -> &str {
    &s.controller
}
