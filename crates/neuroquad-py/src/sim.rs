//! `neuroquad.Sim`: the steppable simulation (an `Episode` of a `Simulation`), and the
//! `Observation` it returns (also what a Python controller receives).

use crate::convert;
use crate::errors;
use neuroquad_core::measurements::Measurements;
use neuroquad_core::reference::RefWindow;
use neuroquad_core::state::{State, Thrusts};
use neuroquad_sim::runner::{Episode, Observation as Obs, Status};
use neuroquad_sim::source::load;
use neuroquad_sim::Simulation;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::sync::Arc;

/// What a controller sees at the start of a control period.
///
/// `state` is the state the controller receives, shape (12,), in `STATE_NAMES` order (rad,
/// rad/s, m, m/s): the scenario's `[estimator]` output (the truth, the truth plus noise, or the
/// on-board EKF's estimate); `reference` the reference window, shape (3, 11): rows `k, k+1,
/// k+2`, columns `REFERENCE_FIELDS` (position, velocity, acceleration, yaw, yaw rate);
/// `applied` the command sent last period, shape (4,), N (the delivered thrusts when the
/// scenario has no actuator dynamics, delay or faults); `imu` the period's raw measurements
/// (IMU samples, the latest position fix, the EKF's bias estimate; no sample and no fix
/// without simulated sensors). Each attribute read makes a new array. An observation pickles
/// and copies (it is a value: every field comes back bit for bit).
#[pyclass(frozen, module = "neuroquad", name = "Observation")]
pub struct Observation {
    k: usize,
    t: f64,
    state: State,
    reference: RefWindow,
    applied: Thrusts,
    imu: Measurements,
}

impl Observation {
    /// From the library's observation.
    pub fn of(o: &Obs, m: &Measurements) -> Self {
        Observation {
            k: o.k,
            t: o.t,
            state: o.state,
            reference: o.reference,
            applied: o.applied,
            imu: *m,
        }
    }

    /// From a controller's inputs at step `k`, time `t`.
    pub fn from_parts(
        k: usize,
        t: f64,
        x: &State,
        r: &RefWindow,
        applied: &Thrusts,
        m: &Measurements,
    ) -> Self {
        Observation {
            k,
            t,
            state: *x,
            reference: *r,
            applied: *applied,
            imu: *m,
        }
    }
}

#[pymethods]
impl Observation {
    /// Step index `k`.
    #[getter]
    fn k(&self) -> usize {
        self.k
    }

    /// Time `k Ts`, s.
    #[getter]
    fn t(&self) -> f64 {
        self.t
    }

    /// The state the controller receives (the estimator's output), shape (12,).
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::state_array(py, &self.state)
    }

    /// The reference window, shape (3, 11).
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::reference_array(py, &self.reference)
    }

    /// The command sent last period, shape (4,), N.
    #[getter]
    fn applied<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.applied.0)
    }

    /// The period's raw measurements (what `Controller.step(..., imu=)` takes): a dict with
    /// `samples` (n, 7) in `IMU_SAMPLE_FIELDS` order (t s, gyro rad/s, specific force m/s²,
    /// body axes, oldest first), `fix` (None or `position` (3,), `attitude` (4,) w, x, y, z or
    /// None, `age_s`, `new`) and `bias` (None or the EKF's `gyro` (3,), `accel` (3,)).
    #[getter]
    fn imu<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::measurements_dict(py, &self.imu)
    }

    /// Rebuild a pickled observation (what `__reduce__` returns; not for direct use).
    #[staticmethod]
    #[pyo3(name = "_from_parts")]
    fn py_from_parts(
        k: usize,
        t: f64,
        state: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
        applied: &Bound<'_, PyAny>,
        imu: &Bound<'_, PyAny>,
    ) -> PyResult<Observation> {
        let (xs, _) = crate::builtin::floats(state, "state")?;
        let (rs, shape) = crate::builtin::floats(reference, "reference")?;
        let cols = crate::builtin::reference_cols(&shape, &[], "reference")?;
        let (ts, _) = crate::builtin::floats(applied, "applied")?;
        Ok(Observation {
            k,
            t,
            state: crate::builtin::state_of(&xs, "state", None)?,
            reference: crate::builtin::reference_of(&rs, cols, "reference", None)?,
            applied: crate::builtin::thrusts_of(&ts, "applied", None)?,
            imu: convert::measurements(Some(imu), "imu")?,
        })
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let o = slf.get();
        let args = (
            o.k,
            o.t,
            convert::state_array(py, &o.state),
            convert::reference_array(py, &o.reference),
            PyArray1::from_slice(py, &o.applied.0),
            convert::measurements_dict(py, &o.imu)?,
        )
            .into_pyobject(py)?;
        Ok((slf.get_type().getattr("_from_parts")?, args))
    }

    fn __copy__(slf: Bound<'_, Self>) -> Bound<'_, Self> {
        slf
    }

    fn __deepcopy__<'py>(slf: Bound<'py, Self>, _memo: &Bound<'py, PyAny>) -> Bound<'py, Self> {
        slf
    }

    fn __repr__(&self) -> String {
        let x = &self.state;
        let r = self.reference.now();
        format!(
            "Observation(k={}, t={:.3}, position=({:.4}, {:.4}, {:.4}), reference=({:.4}, {:.4}, {:.4}))",
            self.k, self.t, x.x, x.y, x.z, r.pos.x, r.pos.y, r.pos.z
        )
    }
}

/// The status of an episode as Python sees it.
pub fn status_name(s: Status) -> &'static str {
    match s {
        Status::Running => "running",
        Status::Completed => "completed",
        Status::Failed => "failed",
    }
}

/// A scenario stepped one control period at a time.
///
/// `Sim(scenario, seed=None, set=None)`: `scenario` is a built-in name, a TOML path or TOML
/// text; `set` overrides keys as `neuroquad run --set` does; `seed` replaces the scenario's seed.
/// `reset(seed=None)` starts again (seed None: the scenario's seed) and returns the first
/// observation; `step(thrusts)` flies one period with four rotor thrusts in N (limited to
/// `[0, Tmax]` by the actuators) and returns the next observation. Stepping an ended episode
/// raises `EpisodeEnded`. A single step is a few microseconds of Rust: it keeps the
/// interpreter attached (detaching would cost about as much as the step).
#[pyclass(module = "neuroquad", name = "Sim")]
pub struct Sim {
    ep: Episode<Arc<Simulation>>,
}

#[pymethods]
impl Sim {
    #[new]
    #[pyo3(signature = (scenario, seed = None, set = None))]
    fn new(
        scenario: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = convert::seed)] seed: Option<u64>,
        set: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let src = convert::source(scenario)?;
        let mut sc = load(&src, &convert::settings(set)?).map_err(errors::load)?;
        if let Some(s) = seed {
            sc.seed = s;
        }
        let origin = sc.name.clone();
        let sim = Arc::new(Simulation::new(sc).map_err(|e| errors::config(&origin, e))?);
        let seed = sim.scenario().seed;
        Ok(Sim {
            ep: Episode::new(sim, seed),
        })
    }

    /// Start again from t = 0 with `seed` (None: the scenario's seed); the first observation.
    #[pyo3(signature = (seed = None))]
    fn reset(&mut self, #[pyo3(from_py_with = convert::seed)] seed: Option<u64>) -> Observation {
        let seed = seed.unwrap_or(self.ep.simulation().scenario().seed);
        self.ep.reset(seed);
        Observation::of(&self.ep.observation(), self.ep.measurements())
    }

    /// Fly one control period with `thrusts` (four, N); the next observation.
    fn step(&mut self, thrusts: &Bound<'_, PyAny>) -> PyResult<Observation> {
        let t = convert::thrusts(thrusts, "thrusts")?;
        self.ep.step(&t).map_err(errors::episode)?;
        Ok(Observation::of(
            &self.ep.observation(),
            self.ep.measurements(),
        ))
    }

    /// The current observation.
    fn observation(&self) -> Observation {
        Observation::of(&self.ep.observation(), self.ep.measurements())
    }

    /// The true rigid-body state now (no sensor noise), shape (12,).
    #[getter]
    fn true_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::state_array(py, &self.ep.state().body)
    }

    /// `"running"`, `"completed"` or `"failed"`.
    #[getter]
    fn status(&self) -> &'static str {
        status_name(self.ep.status())
    }

    /// True while there are steps to fly.
    #[getter]
    fn running(&self) -> bool {
        self.ep.is_running()
    }

    /// Why the episode failed, or None.
    #[getter]
    fn error(&self) -> Option<String> {
        self.ep.error().map(str::to_string)
    }

    /// The next step index.
    #[getter]
    fn k(&self) -> usize {
        self.ep.k()
    }

    /// Time of the next step, s.
    #[getter]
    fn t(&self) -> f64 {
        self.ep.t()
    }

    /// The control period Ts, s.
    #[getter]
    fn ts(&self) -> f64 {
        self.ep.simulation().params().ts
    }

    /// Control steps of the scenario.
    #[getter]
    fn steps(&self) -> usize {
        self.ep.simulation().steps()
    }

    /// The seed of this episode.
    #[getter]
    fn seed(&self) -> u64 {
        self.ep.seed()
    }

    /// The scenario's name.
    #[getter]
    fn scenario(&self) -> String {
        self.ep.simulation().scenario().name.clone()
    }

    /// The nominal hover thrust per rotor, m g / 4, N.
    #[getter]
    fn hover_thrust(&self) -> f64 {
        self.ep.simulation().params().hover_thrust_per_rotor()
    }

    /// The nominal vehicle parameters a controller designs with (Table II unless the scenario's
    /// `[airframe]` changes them): mass (kg), inertia (kg m^2, three), thrust_max (N per rotor),
    /// k_s (m), arm (m), rotor_height (m), gravity (m/s^2), ts (s).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let p = self.ep.simulation().params();
        let d = pyo3::types::PyDict::new(py);
        d.set_item("mass", p.mass)?;
        d.set_item("inertia", p.inertia.to_vec())?;
        d.set_item("thrust_max", p.thrust_max)?;
        d.set_item("k_s", p.k_s)?;
        d.set_item("arm", p.arm)?;
        d.set_item("rotor_height", p.rotor_height)?;
        d.set_item("gravity", p.gravity)?;
        d.set_item("ts", p.ts)?;
        Ok(d)
    }

    /// The metrics of the steps flown so far (the metric fields of `summary.json`).
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::json_value(py, &self.ep.outcome().metrics)
    }

    /// A copy with the whole state (plant, wind, sensors, estimator, random streams): stepping
    /// it flies exactly what stepping this one would (state save and restore).
    fn __copy__(&self) -> Sim {
        Sim {
            ep: self.ep.clone(),
        }
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Sim {
        self.__copy__()
    }

    fn __reduce__(&self) -> PyResult<()> {
        Err(not_picklable("Sim"))
    }

    fn __repr__(&self) -> String {
        format!(
            "Sim({:?}, seed={}, k={}, status={})",
            self.ep.simulation().scenario().name,
            self.ep.seed(),
            self.ep.k(),
            status_name(self.ep.status())
        )
    }
}

/// The error of pickling a stepped object whose state lives in Rust.
pub fn not_picklable(what: &str) -> PyErr {
    pyo3::exceptions::PyTypeError::new_err(format!(
        "{what} cannot be pickled (its plant, wind and sensor state live in Rust); copy.copy({what_lower}) saves the state in this process, and the scenario and seed replay it anywhere",
        what_lower = what.to_lowercase()
    ))
}
