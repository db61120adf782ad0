//! `Env`: the library's tracking task (`neuroquad_sim::env`) for one vehicle, and the task's
//! keyword arguments it shares with the batch ([`crate::vec_env`]). `neuroquad.gym` wraps both
//! as Gymnasium environments.

use crate::convert;
use crate::errors;
use neuroquad_core::rate::RateGains;
use neuroquad_core::state::State;
use neuroquad_sim::env::{
    ActionMode, Env, Limits, ObservationMode, Randomization, Reward, TaskConfig,
};
use neuroquad_sim::source::load;
use neuroquad_sim::Simulation;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};
use std::sync::Arc;

/// The task's keyword arguments, shared by `Env` and `VecEnv`.
pub(crate) struct TaskArgs<'a, 'py> {
    pub(crate) preset: &'a str,
    pub(crate) observation: Option<&'a str>,
    pub(crate) action: Option<&'a str>,
    pub(crate) max_rates: Option<[f64; 3]>,
    pub(crate) rate_gains: Option<[f64; 3]>,
    pub(crate) collective_span: Option<f64>,
    pub(crate) lookahead: Option<usize>,
    pub(crate) lookahead_stride: Option<usize>,
    pub(crate) reward: Option<&'a Bound<'py, PyDict>>,
    pub(crate) limits: Option<&'a Bound<'py, PyAny>>,
    pub(crate) randomize: Option<&'a Bound<'py, PyAny>>,
    pub(crate) max_steps: Option<usize>,
}

/// `dict` of numbers `obj` (or `False`: `off`) applied key by key with `set`.
fn apply<T>(
    obj: &Bound<'_, PyAny>,
    what: &str,
    target: &mut T,
    set: impl Fn(&mut T, &str, f64) -> Result<(), neuroquad_sim::ConfigError>,
) -> PyResult<()> {
    let d = obj.cast::<PyDict>().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(format!(
            "{what}: expected a dict of numbers or False (got {})",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        let value: f64 = v
            .extract()
            .map_err(|e| convert::named(obj.py(), &format!("{what}.{key}"), e))?;
        set(target, &key, value).map_err(errors::setting)?;
    }
    Ok(())
}

/// `randomize=`: a dict of ranges on top of `base`, or `False` for none.
pub(crate) fn randomization(
    obj: &Bound<'_, PyAny>,
    base: Randomization,
) -> PyResult<Randomization> {
    if obj.is_instance_of::<PyBool>() && !obj.is_truthy()? {
        return Ok(Randomization::NONE);
    }
    let mut r = base;
    apply(obj, "randomize", &mut r, Randomization::set)?;
    Ok(r)
}

/// The simulation and the task from the constructor's arguments.
pub(crate) fn build(
    scenario: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyAny>>,
    a: TaskArgs<'_, '_>,
) -> PyResult<(Arc<Simulation>, TaskConfig)> {
    let src = convert::source(scenario)?;
    let sc = load(&src, &convert::settings(set)?).map_err(errors::load)?;
    let origin = sc.name.clone();
    let sim = Simulation::new(sc).map_err(|e| errors::config(&origin, e))?;
    let mut cfg = TaskConfig::preset(a.preset).map_err(errors::setting)?;
    if let Some(o) = a.observation {
        cfg.observation = ObservationMode::named(o).map_err(errors::setting)?;
    }
    if let Some(name) = a.action {
        cfg.action = ActionMode::named(name).map_err(errors::setting)?;
    }
    if let ActionMode::CollectiveRates {
        max_rates: m,
        gains,
        collective_span,
    } = &mut cfg.action
    {
        if let Some(r) = a.max_rates {
            *m = r;
        }
        if let Some(k) = a.rate_gains {
            *gains = RateGains { k };
        }
        if let Some(s) = a.collective_span {
            // 0 asks for the piecewise rotor map.
            *collective_span = (s != 0.0).then_some(s);
        }
    }
    if let Some(l) = a.lookahead {
        cfg.lookahead = l;
    }
    if let Some(l) = a.lookahead_stride {
        cfg.lookahead_stride = l;
    }
    if let Some(m) = a.max_steps {
        cfg.max_steps = Some(m);
    }
    if let Some(w) = a.reward {
        apply(w.as_any(), "reward", &mut cfg.reward, Reward::set)?;
    }
    if let Some(l) = a.limits {
        if l.is_instance_of::<PyBool>() && !l.is_truthy()? {
            cfg.limits = None;
        } else {
            let mut limits = cfg.limits.unwrap_or(Limits::LEARN);
            apply(l, "limits", &mut limits, Limits::set)?;
            cfg.limits = Some(limits);
        }
    }
    if let Some(r) = a.randomize {
        cfg.randomize = randomization(r, cfg.randomize)?;
    }
    Ok((Arc::new(sim), cfg))
}

/// The task's settings as a dict (what the environment was built with).
pub(crate) fn describe<'py>(py: Python<'py>, cfg: &TaskConfig) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("observation", cfg.observation.name())?;
    d.set_item("action", cfg.action.name())?;
    if let ActionMode::CollectiveRates {
        max_rates,
        gains,
        collective_span,
    } = &cfg.action
    {
        d.set_item("max_rates", max_rates.to_vec())?;
        d.set_item("rate_gains", gains.k.to_vec())?;
        d.set_item("collective_span", collective_span.unwrap_or(0.0))?;
    }
    d.set_item("lookahead", cfg.lookahead)?;
    d.set_item("lookahead_stride", cfg.lookahead_stride)?;
    let w = PyDict::new(py);
    for (k, v) in cfg.reward.values() {
        w.set_item(k, v)?;
    }
    d.set_item("reward", w)?;
    match &cfg.limits {
        None => d.set_item("limits", py.None())?,
        Some(l) => {
            let w = PyDict::new(py);
            for (k, v) in l.values() {
                w.set_item(k, v)?;
            }
            d.set_item("limits", w)?;
        }
    }
    d.set_item("randomize", ranges(py, &cfg.randomize)?)?;
    d.set_item("max_steps", cfg.max_steps)?;
    Ok(d)
}

pub(crate) fn ranges<'py>(py: Python<'py>, r: &Randomization) -> PyResult<Bound<'py, PyDict>> {
    let w = PyDict::new(py);
    for (k, v) in r.values() {
        w.set_item(k, v)?;
    }
    Ok(w)
}

/// `initial_state=`: 12 finite numbers in `STATE_NAMES` order.
fn initial_state(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<State>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    convert::real(obj, "initial_state")?;
    let arr: numpy::PyArrayLikeDyn<'_, f64, numpy::AllowTypeChange> = obj
        .extract()
        .map_err(|e| convert::named(obj.py(), "initial_state", e))?;
    let arr = arr.as_array();
    if arr.shape() != [12] {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "initial_state: expected shape (12,) in STATE_NAMES order, got {:?}",
            arr.shape()
        )));
    }
    let v: Vec<f64> = arr.iter().copied().collect();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "initial_state[{i}]: must be a finite number (got {})",
            v[i]
        )));
    }
    let a: [f64; 12] = core::array::from_fn(|i| v[i]);
    Ok(Some(State::from_array(a)))
}

/// One vehicle on the tracking task (observation, action, reward and termination are
/// documented in `neuroquad.gym`). `reset(seed=None) -> (obs, seed)`, `step(action) -> (obs,
/// reward, terminated, truncated)`; observations are float32 arrays of `observation_size`.
#[pyclass(module = "neuroquad", name = "Env")]
pub struct PyEnv {
    env: Env,
    position_error_m: f64,
}

#[pymethods]
impl PyEnv {
    #[new]
    #[pyo3(signature = (scenario = None, *, set = None, preset = "learn", observation = None,
        action = None, max_rates = None, rate_gains = None, collective_span = None,
        lookahead = None, lookahead_stride = None, reward = None, limits = None, randomize = None,
        max_steps = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: Option<&Bound<'_, PyAny>>,
        set: Option<&Bound<'_, PyAny>>,
        preset: &str,
        observation: Option<&str>,
        action: Option<&str>,
        max_rates: Option<[f64; 3]>,
        rate_gains: Option<[f64; 3]>,
        collective_span: Option<f64>,
        #[pyo3(from_py_with = opt_lookahead)] lookahead: Option<usize>,
        #[pyo3(from_py_with = opt_lookahead_stride)] lookahead_stride: Option<usize>,
        reward: Option<&Bound<'_, PyDict>>,
        limits: Option<&Bound<'_, PyAny>>,
        randomize: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = convert::max_steps)] max_steps: Option<usize>,
    ) -> PyResult<Self> {
        let default = "circle_wind".into_pyobject(py)?.into_any();
        let (sim, cfg) = build(
            scenario.unwrap_or(&default),
            set,
            TaskArgs {
                preset,
                observation,
                action,
                max_rates,
                rate_gains,
                collective_span,
                lookahead,
                lookahead_stride,
                reward,
                limits,
                randomize,
                max_steps,
            },
        )?;
        Ok(PyEnv {
            env: Env::new(sim, cfg).map_err(errors::setting)?,
            position_error_m: f64::NAN,
        })
    }

    /// Start an episode; returns the first observation and the seed flown. `randomize`: the
    /// ranges of this and later resets (a dict on top of the current ones, or False for none);
    /// `initial_state`: this episode's true start (12 numbers, `STATE_NAMES` order) in place of
    /// the randomised one.
    #[pyo3(signature = (seed = None, *, randomize = None, initial_state = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = convert::seed)] seed: Option<u64>,
        randomize: Option<&Bound<'py, PyAny>>,
        initial_state: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, u64)> {
        let start = self::initial_state(initial_state)?;
        if let Some(r) = randomize {
            let r = randomization(r, *self.env.randomization())?;
            self.env.set_randomization(r).map_err(errors::setting)?;
        }
        let mut obs = vec![0.0f32; self.env.observation_size()];
        let flown = self
            .env
            .reset_from(seed, start.as_ref(), &mut obs)
            .map_err(errors::env)?;
        Ok((PyArray1::from_vec(py, obs), flown))
    }

    /// The ranges of the next resets' random start and vehicle.
    #[getter]
    fn randomize<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        ranges(py, self.env.randomization())
    }

    /// A copy with the whole episode's state: stepping it flies exactly what stepping this one
    /// would (state save and restore).
    fn __copy__(&self) -> PyEnv {
        PyEnv {
            env: self.env.clone(),
            position_error_m: self.position_error_m,
        }
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyEnv {
        self.__copy__()
    }

    fn __reduce__(&self) -> PyResult<()> {
        Err(crate::sim::not_picklable("Env"))
    }

    /// One control period with `action` (four finite numbers, clipped to [-1, 1]).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool)> {
        let (a, shape) = convert::actions(action, "action")?;
        if shape.len() != 1 {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "action: expected shape (4,), got {shape:?}"
            )));
        }
        let mut obs = vec![0.0f32; self.env.observation_size()];
        let s = self.env.step(&a, &mut obs).map_err(errors::env)?;
        self.position_error_m = s.position_error_m;
        Ok((
            PyArray1::from_vec(py, obs),
            s.reward,
            s.terminated,
            s.truncated,
        ))
    }

    /// The true distance from the reference after the last step, m (NaN before the first).
    #[getter]
    fn position_error_m(&self) -> f64 {
        self.position_error_m
    }

    /// Length of the observation.
    #[getter]
    fn observation_size(&self) -> usize {
        self.env.observation_size()
    }

    /// The name of each observation entry.
    #[getter]
    fn observation_names(&self) -> Vec<String> {
        self.env.task().config().observation_names()
    }

    /// The task's settings.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        describe(py, self.env.task().config())
    }

    /// Time of the next step, s.
    #[getter]
    fn t(&self) -> f64 {
        self.env.episode().t()
    }

    /// Steps since the last reset.
    #[getter]
    fn steps(&self) -> usize {
        self.env.steps()
    }

    /// The seed of the current episode.
    #[getter]
    fn seed(&self) -> u64 {
        self.env.episode().seed()
    }

    /// Why the episode failed, or None.
    #[getter]
    fn error(&self) -> Option<String> {
        self.env.episode().error().map(str::to_string)
    }

    /// The control period Ts, s.
    #[getter]
    fn ts(&self) -> f64 {
        self.env.episode().simulation().params().ts
    }

    /// The scenario's name.
    #[getter]
    fn scenario(&self) -> String {
        self.env.episode().simulation().scenario().name.clone()
    }

    /// The true rigid-body state, shape (12,).
    #[getter]
    fn true_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::state_array(py, &self.env.episode().state().body)
    }

    /// The reference position now (at the next step's instant), m, shape (3,).
    #[getter]
    fn reference_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let o = self.env.episode().observation();
        PyArray1::from_slice(py, o.reference.now().pos.as_slice())
    }
}

/// The CLI's 3-D path figure drawn into memory: `actual` and `reference` (n, 3) positions, m;
/// returns the image, shape (height, width, 3), uint8 RGB (what `TrackEnv.render()` returns).
#[pyfunction]
#[pyo3(signature = (actual, reference, title = ""))]
pub fn render_path<'py>(
    py: Python<'py>,
    actual: &Bound<'py, PyAny>,
    reference: &Bound<'py, PyAny>,
    title: &str,
) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
    let points = |obj: &Bound<'py, PyAny>, what: &str| -> PyResult<Vec<[f64; 3]>> {
        let (v, shape) = crate::builtin::floats(obj, what)?;
        if shape.len() != 2 || shape[1] != 3 {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "{what}: expected shape (n, 3), got {shape:?}"
            )));
        }
        Ok(v.chunks(3).map(|c| [c[0], c[1], c[2]]).collect())
    };
    let (a, r) = (points(actual, "actual")?, points(reference, "reference")?);
    let (w, h, buf) = py
        .detach(|| neuroquad_plot::plot::path_3d_rgb(title, &a, &r))
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("render: {e}")))?;
    let img = numpy::ndarray::Array3::from_shape_vec((h as usize, w as usize, 3), buf)
        .expect("w x h x 3 bytes");
    Ok(numpy::PyArray3::from_owned_array(py, img))
}

/// `lookahead=` (None: the preset's).
pub(crate) fn opt_lookahead(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    if obj.is_none() {
        return Ok(None);
    }
    convert::lookahead(obj).map(Some)
}

/// `lookahead_stride=` (None: the preset's).
pub(crate) fn opt_lookahead_stride(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    if obj.is_none() {
        return Ok(None);
    }
    convert::lookahead_stride(obj).map(Some)
}
