//! `neuroquad.Controller` and `neuroquad.ControllerBatch`: the built-in controllers as objects
//! a Python user steps on states of their own (another simulator, a recorded flight), built
//! exactly as a run builds them.
//!
//! A controller is resolved by `neuroquad_sim::controllers::resolve` from its name, the
//! `[controller.*]` tables of a scenario (`config`) and the controller seed of the run seed
//! (`neuroquad_sim::runner::controller_seed`), and built for the parameters it believes (the
//! scenario's `[controller.model]`, or a `Params` given): on the states and applied thrusts of
//! a run it commands the run's thrusts, bit for bit. This module only converts.
//!
//! Array layouts: a state is `(12,)` in `STATE_NAMES` order (`x1..x12`: phi, theta, psi in
//! rad, 3-2-1 Euler angles of the body frame in the inertial frame (z up); p, q, r in rad/s in
//! the body frame; x, y, z in m, inertial; u, v, w in m/s in the body frame); a reference
//! window `(3, 11)`, rows `k, k+1, k+2`, columns `REFERENCE_FIELDS`, or `(3, 4)`: x, y, z, yaw
//! only, the derivatives zero; thrusts `(4,)`, N, rotors T1..T4.

use crate::convert;
use crate::errors;
use crate::params::PyParams;
use neuroquad_core::controller::{ControlError, MIN_COS_THETA};
use neuroquad_core::measurements::Measurements;
use neuroquad_core::params::Params;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::state::{State, Thrusts};
use neuroquad_sim::controllers::{
    self, BoxedController, ControllerConfig, ControllerModel, ControllerSpec, Precision,
};
use neuroquad_sim::plant::actuator::ActuatorConfig;
use neuroquad_sim::runner::controller_seed;
use neuroquad_sim::source::load;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArrayDyn};
use pyo3::exceptions::{PyTypeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;
use std::sync::Mutex;

/// Fewest vehicles one thread of `ControllerBatch::step` takes (a step is well under a
/// microsecond: smaller shares cost more to hand out than they save).
const PAR_MIN: usize = 64;

/// A controller resolved and built as a run builds it; `fresh` builds it again (reset).
struct Built {
    spec: ControllerSpec,
    params: Params,
    /// `[controller] precision`: the arithmetic it flies in, as a run flies it.
    precision: Precision,
    seed: u64,
}

/// The configuration a controller is resolved from: its name, the `[controller.*]` tables and
/// what it believes, and the default run seed.
struct Setup {
    name: String,
    cfg: ControllerConfig,
    model: ControllerModel,
    seed: u64,
}

impl Setup {
    /// `name` from the `[controller.*]` tables of `config` (None: the defaults), for `params`
    /// (None: the config's `[controller.model]`), seeded by default from the config's seed
    /// (else 0).
    fn new(
        name: &Bound<'_, PyAny>,
        params: Option<&Bound<'_, PyAny>>,
        config: Option<&Bound<'_, PyAny>>,
        set: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let name_py = name.py();
        let name: String = name
            .extract()
            .map_err(|_| PyTypeError::new_err("name: expected a built-in controller name (str)"))?;
        let (cfg, mut model, seed) = match config.filter(|c| !c.is_none()) {
            Some(c) => {
                let src = convert::source(c).map_err(|e| convert::named(c.py(), "config", e))?;
                let sc = load(&src, &convert::settings(set)?).map_err(errors::load)?;
                let model = sc.controller_model();
                (sc.controller, model, sc.seed)
            }
            None => {
                if set.is_some_and(|s| !s.is_none()) {
                    return Err(PyValueError::new_err(
                        "set: needs a config scenario to set keys of",
                    ));
                }
                if controllers::reads_actuator_belief(&name) {
                    let msg = std::ffi::CString::new(format!(
                        "{name} without a config believes ideal motors (no lag, no delay); \
                         give config= a scenario whose [controller.model] states your motors \
                         (actuator_time_constant_s, delay_steps), or whose [actuators] does"
                    ))
                    .map_err(|_| PyValueError::new_err("name: contains a NUL byte"))?;
                    let py = name_py;
                    PyErr::warn(py, &py.get_type::<PyUserWarning>(), &msg, 1)?;
                }
                let cfg = ControllerConfig::default();
                let model = cfg
                    .model
                    .resolve(&Params::default(), &ActuatorConfig::default());
                (cfg, model, 0)
            }
        };
        if let Some(p) = params.filter(|p| !p.is_none()) {
            let p = p.cast::<PyParams>().map_err(|_| {
                PyTypeError::new_err("params: expected a neuroquad.Params (or None)")
            })?;
            model.params = p.get().p;
        }
        Ok(Setup {
            name,
            cfg,
            model,
            seed,
        })
    }

    /// The controller of a run seeded `seed` (None: the default seed).
    fn resolve(&self, seed: Option<u64>) -> PyResult<Built> {
        let seed = seed.unwrap_or(self.seed);
        let spec = controllers::resolve(&self.name, &self.cfg, &self.model, controller_seed(seed))
            .map_err(|e| {
                if e.field == "controller.name" {
                    PyValueError::new_err(format!("name: {}", e.reason))
                } else {
                    errors::config("config", e)
                }
            })?;
        Ok(Built {
            spec,
            params: self.model.params,
            precision: self.cfg.precision,
            seed,
        })
    }
}

impl Built {
    fn fresh(&self) -> BoxedController {
        self.spec.build_in(self.params, self.precision)
    }
}

/// `obj` as float64 values in C order and their shape: a float64 array read directly,
/// anything else through NumPy (complex refused), `what` naming it in errors.
pub(crate) fn floats(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<f64>, Vec<usize>)> {
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f64>>() {
        let a = a.as_array();
        let shape = a.shape().to_vec();
        // ndarray's slice is the logical (C) order only; any other layout is read element by
        // element in that order.
        let values = match a.as_slice() {
            Some(s) => s.to_vec(),
            None => a.iter().copied().collect(),
        };
        return Ok((values, shape));
    }
    convert::real(obj, what)?;
    let a: numpy::PyArrayLikeDyn<'_, f64, numpy::AllowTypeChange> = obj
        .extract()
        .map_err(|e| convert::named(obj.py(), what, e))?;
    let a = a.as_array();
    Ok((a.iter().copied().collect(), a.shape().to_vec()))
}

/// Refuse `shape` unless it is `lead` followed by `tail` (shown as `expected` in the message).
fn check_shape(shape: &[usize], want: &[usize], what: &str, expected: &str) -> PyResult<()> {
    if shape != want {
        return Err(PyValueError::new_err(format!(
            "{what}: expected shape {expected}, got {shape:?}"
        )));
    }
    Ok(())
}

/// Row `i` of `what` in messages (`what` itself for a single vehicle).
fn row(what: &str, i: Option<usize>) -> String {
    match i {
        Some(i) => format!("{what}[{i}]"),
        None => what.to_string(),
    }
}

/// A state from its 12 values (finite, away from the Euler singularity).
pub(crate) fn state_of(v: &[f64], what: &str, i: Option<usize>) -> PyResult<State> {
    let a: [f64; 12] = v.try_into().expect("12 values");
    if let Some(j) = a.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{}: component {} (`{}`) is not finite ({})",
            row(what, i),
            j,
            neuroquad_core::state::STATE_NAMES[j],
            a[j]
        )));
    }
    if a[1].cos().abs() < MIN_COS_THETA {
        return Err(PyValueError::new_err(format!(
            "{}: {}",
            row(what, i),
            ControlError::SingularAttitude { theta: a[1] }
        )));
    }
    Ok(State::from_array(a))
}

/// A reference window from 3 rows of `cols` (11: `REFERENCE_FIELDS`; 4: x, y, z, yaw).
pub(crate) fn reference_of(
    v: &[f64],
    cols: usize,
    what: &str,
    i: Option<usize>,
) -> PyResult<RefWindow> {
    if let Some(j) = v.iter().position(|x| !x.is_finite()) {
        let field = if cols == 11 {
            convert::REFERENCE_FIELDS[j % cols]
        } else {
            ["x", "y", "z", "yaw"][j % cols]
        };
        return Err(PyValueError::new_err(format!(
            "{}: row {} `{field}` is not finite ({})",
            row(what, i),
            j / cols,
            v[j]
        )));
    }
    let points = core::array::from_fn(|k| {
        let r = &v[k * cols..(k + 1) * cols];
        if cols == 11 {
            RefPoint {
                pos: [r[0], r[1], r[2]].into(),
                vel: [r[3], r[4], r[5]].into(),
                acc: [r[6], r[7], r[8]].into(),
                yaw: r[9],
                yaw_rate: r[10],
            }
        } else {
            RefPoint::hold([r[0], r[1], r[2]].into(), r[3])
        }
    });
    Ok(RefWindow { points })
}

/// Four applied thrusts (finite).
pub(crate) fn thrusts_of(v: &[f64], what: &str, i: Option<usize>) -> PyResult<Thrusts> {
    let t: [f64; 4] = v.try_into().expect("4 values");
    if let Some(j) = t.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{}: thrust T{} is not finite ({})",
            row(what, i),
            j + 1,
            t[j]
        )));
    }
    Ok(Thrusts(t))
}

/// The columns of a reference array of shape `shape` after `lead` leading axes.
pub(crate) fn reference_cols(shape: &[usize], lead: &[usize], what: &str) -> PyResult<usize> {
    let n = lead.len();
    let ok = shape.len() == n + 2
        && shape[..n] == *lead
        && shape[n] == 3
        && (shape[n + 1] == 11 || shape[n + 1] == 4);
    if !ok {
        let lead: Vec<String> = lead.iter().map(|d| d.to_string()).collect();
        let pre = if lead.is_empty() {
            String::new()
        } else {
            format!("{}, ", lead.join(", "))
        };
        return Err(PyValueError::new_err(format!(
            "{what}: expected shape ({pre}3, 11) or ({pre}3, 4), got {shape:?}"
        )));
    }
    Ok(shape[n + 1])
}

/// A batch's `imu`: None (no measurements), or a sequence of `n` dicts or Nones (one per
/// vehicle, the layout of `Observation.imu`).
fn batch_imu(imu: Option<&Bound<'_, PyAny>>, n: usize) -> PyResult<Vec<Measurements>> {
    let Some(imu) = imu.filter(|i| !i.is_none()) else {
        return Ok(vec![Measurements::EMPTY; n]);
    };
    if imu.is_instance_of::<pyo3::types::PyDict>() {
        return Err(PyTypeError::new_err(format!(
            "imu: expected a sequence of {n} dicts (one per vehicle, as Observation.imu) or None, got one dict"
        )));
    }
    let items: Vec<Bound<'_, PyAny>> = imu
        .try_iter()
        .map_err(|_| {
            PyTypeError::new_err(format!("imu: expected a sequence of {n} dicts or None"))
        })?
        .collect::<PyResult<_>>()?;
    if items.len() != n {
        return Err(PyValueError::new_err(format!(
            "imu: expected {n} entries (one per vehicle), got {}",
            items.len()
        )));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, m)| convert::measurements(Some(m), &format!("imu[{i}]")))
        .collect()
}

/// A controller error as a `ValueError` (the inputs are checked first, so this is rare).
fn refused(e: ControlError, i: Option<usize>) -> PyErr {
    PyValueError::new_err(format!("{}: {e}", row("state", i)))
}

/// A built-in controller stepped on states you supply.
///
/// `Controller(name, params=None, config=None, seed=None, set=None)`: `name` one of
/// `CONTROLLERS`; `config` a scenario (built-in name, TOML path or text; `set` overrides its
/// keys) whose `[controller.*]` tables and `[controller.model]` configure it (None: the
/// defaults, Table II with ideal motors, about which `se3-tuned`, `indi` and
/// `neural-smc-vehicle`, which model the motors, warn with a `UserWarning`); `params` a `Params` it believes instead of `[controller.model]`'s;
/// `seed` the run seed its random initial values (neural-smc's RHONN weights) are drawn from,
/// as `neuroquad.run(seed=...)` does (None: the config's seed, else 0). Built so, on the states
/// and applied thrusts of a run it returns the run's thrusts, bit for bit.
///
/// `step(state, reference, applied, imu=None)`: `state` (12,) in `STATE_NAMES` order (x1..x12:
/// phi, theta, psi rad (3-2-1 Euler, z up); p, q, r rad/s body frame; x, y, z m inertial;
/// u, v, w m/s body frame); `reference` (3, 11), rows k, k+1, k+2, columns `REFERENCE_FIELDS`
/// (or (3, 4): x, y, z, yaw, the derivatives zero); `applied` (4,) N: for every kind the
/// command sent last period, i.e. the thrusts this controller returned at the previous step
/// (within [0, thrust_max]; before the first step the hover thrust m g / 4 each), never a
/// measured motor thrust. The learning kinds train on it (`neural-smc` learns the lag and delay
/// between it and the delivered thrust; `neural-smc-vehicle` models them from its actuator
/// belief); `se3` and `se3-tuned` do not read it. A run passes the same (`Observation.applied`),
/// so a run's states and `applied` reproduce its thrusts. Returns the four rotor thrusts (4,) N
/// in [0, thrust_max]. `imu` is the
/// period's measurements as `Observation.imu` gives them (a dict: `samples` (n, 7) with n at
/// most `MAX_IMU_SAMPLES`, `fix`, `bias`; None: none, the idealised loop): `indi` and
/// `neural-smc-vehicle` (its `imu_disturbance` option) read them, the others ignore them; to
/// reproduce a run with sensors, pass `imu=obs.imu`. `reset()` builds it again as new (same seed).
#[pyclass(module = "neuroquad", name = "Controller")]
pub struct PyBuiltinController {
    built: Built,
    // A Mutex only to be `Sync` (a pyclass must be); stepping takes `&mut self` and uses
    // `get_mut`, so it never locks.
    ctrl: Mutex<BoxedController>,
}

#[pymethods]
impl PyBuiltinController {
    #[new]
    #[pyo3(signature = (name, params = None, config = None, seed = None, set = None))]
    fn new(
        name: &Bound<'_, PyAny>,
        params: Option<&Bound<'_, PyAny>>,
        config: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = convert::seed)] seed: Option<u64>,
        set: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let built = Setup::new(name, params, config, set)?.resolve(seed)?;
        let ctrl = Mutex::new(built.fresh());
        Ok(PyBuiltinController { built, ctrl })
    }

    /// Start again as new (the same seed, so the same initial values).
    fn reset(&mut self) {
        self.ctrl = Mutex::new(self.built.fresh());
    }

    /// The thrusts (4,) N for the period starting now.
    #[pyo3(signature = (state, reference, applied, imu = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        reference: &Bound<'py, PyAny>,
        applied: &Bound<'py, PyAny>,
        imu: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (xs, shape) = floats(state, "state")?;
        check_shape(&shape, &[12], "state", "(12,)")?;
        let (rs, shape) = floats(reference, "reference")?;
        let cols = reference_cols(&shape, &[], "reference")?;
        let (ts, shape) = floats(applied, "applied")?;
        check_shape(&shape, &[4], "applied", "(4,)")?;
        let x = state_of(&xs, "state", None)?;
        let r = reference_of(&rs, cols, "reference", None)?;
        let a = thrusts_of(&ts, "applied", None)?;
        let m = convert::measurements(imu, "imu")?;
        let ctrl = self.ctrl.get_mut().unwrap_or_else(|p| p.into_inner());
        let cmd = ctrl
            .step_measured(&m, &x, &r, &a)
            .map_err(|e| refused(e, None))?;
        Ok(PyArray1::from_slice(py, &cmd.thrusts.0))
    }

    /// The controller's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.built.spec.name()
    }

    /// The parameters it believes.
    #[getter]
    fn params(&self) -> PyParams {
        PyParams {
            p: self.built.params,
        }
    }

    /// The run seed its initial values come from.
    #[getter]
    fn seed(&self) -> u64 {
        self.built.seed
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller({:?}, seed={})",
            self.built.spec.name(),
            self.built.seed
        )
    }
}

/// `num` copies of a built-in controller, stepped together on arrays: one call, the vehicles
/// stepped in Rust on rayon's threads with the interpreter released.
///
/// `ControllerBatch(name, num, params=None, config=None, seed=None, set=None)`: as
/// `Controller`, `num` vehicles; `seed` one run seed for every vehicle or a sequence of `num`.
/// `step(states, references, applied, imu=None)`: `states` (num, 12), `references`
/// (num, 3, 11) or (num, 3, 4), `applied` (num, 4), the layouts and meaning of `Controller`;
/// `imu` None or a sequence of num measurement dicts (each as `Observation.imu`, or None);
/// returns (num, 4) thrusts, N. A bad row raises a `ValueError` naming it (`states[5]: ...`)
/// before any controller steps. `reset()` builds every copy again.
#[pyclass(module = "neuroquad", name = "ControllerBatch")]
pub struct PyControllerBatch {
    built: Vec<Built>,
    // A Mutex only to be `Sync`, as `Controller`'s.
    ctrls: Mutex<Vec<BoxedController>>,
}

#[pymethods]
impl PyControllerBatch {
    #[new]
    #[pyo3(signature = (name, num, params = None, config = None, seed = None, set = None))]
    fn new(
        name: &Bound<'_, PyAny>,
        num: &Bound<'_, PyAny>,
        params: Option<&Bound<'_, PyAny>>,
        config: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        set: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let num = convert::size_of(num, "num")?;
        if num == 0 || num > neuroquad_sim::env::MAX_ENVS {
            return Err(PyValueError::new_err(format!(
                "num: must lie in [1, {}] (got {num})",
                neuroquad_sim::env::MAX_ENVS
            )));
        }
        let seeds: Vec<Option<u64>> = match seed.filter(|s| !s.is_none()) {
            None => vec![None; num],
            Some(s) if s.extract::<i128>().is_ok() || s.is_instance_of::<pyo3::types::PyBool>() => {
                vec![convert::seed_of(s, "seed")?; num]
            }
            Some(s) => {
                let items: Vec<Bound<'_, PyAny>> = s
                    .try_iter()
                    .map_err(|_| {
                        PyTypeError::new_err("seed: expected an int or a sequence of ints")
                    })?
                    .collect::<PyResult<_>>()?;
                if items.len() != num {
                    return Err(PyValueError::new_err(format!(
                        "seed: expected {num} seeds (one per vehicle), got {}",
                        items.len()
                    )));
                }
                items
                    .iter()
                    .enumerate()
                    .map(|(i, s)| convert::seed_of(s, &format!("seed[{i}]")))
                    .collect::<PyResult<_>>()?
            }
        };
        // Configured once; vehicles differ only in the seed of their initial values.
        let setup = Setup::new(name, params, config, set)?;
        let built: Vec<Built> = seeds
            .iter()
            .map(|s| setup.resolve(*s))
            .collect::<PyResult<_>>()?;
        let ctrls = Mutex::new(built.iter().map(Built::fresh).collect());
        Ok(PyControllerBatch { built, ctrls })
    }

    /// Start every copy again as new.
    fn reset(&mut self) {
        self.ctrls = Mutex::new(self.built.iter().map(Built::fresh).collect());
    }

    /// The thrusts (num, 4) N of every vehicle for the period starting now.
    #[pyo3(signature = (states, references, applied, imu = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
        references: &Bound<'py, PyAny>,
        applied: &Bound<'py, PyAny>,
        imu: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.built.len();
        let imu = batch_imu(imu, n)?;
        let (xs, shape) = floats(states, "states")?;
        check_shape(&shape, &[n, 12], "states", &format!("({n}, 12)"))?;
        let (rs, shape) = floats(references, "references")?;
        let cols = reference_cols(&shape, &[n], "references")?;
        let (ts, shape) = floats(applied, "applied")?;
        check_shape(&shape, &[n, 4], "applied", &format!("({n}, 4)"))?;
        let rw = 3 * cols;
        let inputs = (0..n)
            .map(|i| {
                Ok((
                    state_of(&xs[i * 12..(i + 1) * 12], "states", Some(i))?,
                    reference_of(&rs[i * rw..(i + 1) * rw], cols, "references", Some(i))?,
                    thrusts_of(&ts[i * 4..(i + 1) * 4], "applied", Some(i))?,
                ))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let ctrls = self.ctrls.get_mut().unwrap_or_else(|p| p.into_inner());
        // Each vehicle's controller is its own: stepping them on several threads gives the
        // same numbers as one loop. Below two chunks of `PAR_MIN` one thread does it all.
        let mut out = vec![0.0f64; n * 4];
        let first_refusal = py.detach(|| {
            out.par_chunks_mut(4)
                .zip(ctrls.par_iter_mut())
                .zip(inputs.par_iter().zip(imu.par_iter()))
                .with_min_len(PAR_MIN)
                .enumerate()
                .filter_map(
                    |(i, ((o, c), ((x, r, a), m)))| match c.step_measured(m, x, r, a) {
                        Ok(cmd) => {
                            o.copy_from_slice(&cmd.thrusts.0);
                            None
                        }
                        Err(e) => Some((i, e)),
                    },
                )
                .min_by_key(|(i, _)| *i)
        });
        if let Some((i, e)) = first_refusal {
            return Err(refused(e, Some(i)));
        }
        PyArray1::from_vec(py, out).reshape([n, 4])
    }

    /// The controllers' name.
    #[getter]
    fn name(&self) -> &'static str {
        self.built[0].spec.name()
    }

    /// The number of vehicles.
    fn __len__(&self) -> usize {
        self.built.len()
    }

    /// The run seed of each vehicle.
    #[getter]
    fn seeds(&self) -> Vec<u64> {
        self.built.iter().map(|b| b.seed).collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "ControllerBatch({:?}, num={})",
            self.built[0].spec.name(),
            self.built.len()
        )
    }
}
