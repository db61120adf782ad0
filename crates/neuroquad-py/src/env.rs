//! `Env` and `VecEnv`: the library's tracking task (`neuroquad_sim::env`) for one vehicle or a
//! batch. `neuroquad.gym` wraps them as Gymnasium environments. A batch step takes and returns
//! contiguous arrays and runs detached from the interpreter, on rayon's threads.

use crate::convert;
use crate::errors;
use neuroquad_core::rate::RateGains;
use neuroquad_core::state::State;
use neuroquad_sim::env::{
    ActionMode, Autoreset, Env, Limits, ObservationMode, Randomization, Reward, StepBuffers,
    TaskConfig, VecEnv,
};
use neuroquad_sim::source::load;
use neuroquad_sim::Simulation;
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadwriteArray1, PyReadwriteArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyTuple};
use std::sync::Arc;

/// The task's keyword arguments, shared by `Env` and `VecEnv`.
pub struct TaskArgs<'a, 'py> {
    preset: &'a str,
    observation: Option<&'a str>,
    action: Option<&'a str>,
    max_rates: Option<[f64; 3]>,
    rate_gains: Option<[f64; 3]>,
    collective_span: Option<f64>,
    lookahead: Option<usize>,
    lookahead_stride: Option<usize>,
    reward: Option<&'a Bound<'py, PyDict>>,
    limits: Option<&'a Bound<'py, PyAny>>,
    randomize: Option<&'a Bound<'py, PyAny>>,
    max_steps: Option<usize>,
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
fn randomization(obj: &Bound<'_, PyAny>, base: Randomization) -> PyResult<Randomization> {
    if obj.is_instance_of::<PyBool>() && !obj.is_truthy()? {
        return Ok(Randomization::NONE);
    }
    let mut r = base;
    apply(obj, "randomize", &mut r, Randomization::set)?;
    Ok(r)
}

/// The simulation and the task from the constructor's arguments.
fn build(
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
fn describe<'py>(py: Python<'py>, cfg: &TaskConfig) -> PyResult<Bound<'py, PyDict>> {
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

fn ranges<'py>(py: Python<'py>, r: &Randomization) -> PyResult<Bound<'py, PyDict>> {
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

/// N vehicles on the tracking task, stepped in parallel in Rust. `reset(seed=None) -> obs`
/// (environment i seeded `seed + i`), `step(actions) -> (obs, rewards, terminated, truncated,
/// final_obs, final_mask)` with `actions` of shape (N, 4); `final_obs`/`final_mask` are None
/// unless `autoreset_mode="same_step"`. The step runs with the interpreter detached.
#[pyclass(module = "neuroquad", name = "VecEnv")]
pub struct PyVecEnv {
    v: VecEnv,
}

type StepOut<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Option<Bound<'py, PyArray2<f32>>>,
    Option<Bound<'py, PyArray1<bool>>>,
);

#[pymethods]
impl PyVecEnv {
    #[new]
    #[pyo3(signature = (scenario = None, num_envs = 1, *, set = None, preset = "learn",
        observation = None, action = None, max_rates = None, rate_gains = None,
        collective_span = None, lookahead = None, lookahead_stride = None, reward = None,
        limits = None, randomize = None, max_steps = None, autoreset_mode = "next_step",
        threads = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = convert::num_envs)] num_envs: usize,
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
        autoreset_mode: &str,
        #[pyo3(from_py_with = convert::threads)] threads: Option<usize>,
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
        let mode = Autoreset::named(autoreset_mode).map_err(errors::setting)?;
        Ok(PyVecEnv {
            v: VecEnv::new(sim, cfg, num_envs, mode, threads).map_err(errors::setting)?,
        })
    }

    /// Reset every environment; the first observations, shape (N, observation_size). `seed`:
    /// None, an int (environment i gets `seed + i`) or a list of N ints/None. `randomize`: the
    /// ranges of this and later resets (a dict on top of the current ones, or False for none).
    #[pyo3(signature = (seed = None, *, randomize = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        randomize: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        if let Some(r) = randomize {
            let r = randomization(r, *self.v.randomization())?;
            self.v.set_randomization(r).map_err(errors::setting)?;
        }
        let (n, d) = (self.v.len(), self.v.observation_size());
        let seeds: Vec<Option<u64>> = match seed {
            None => vec![None; n],
            Some(s) if s.is_none() => vec![None; n],
            Some(s) if s.is_instance_of::<PyList>() || s.is_instance_of::<PyTuple>() => s
                .try_iter()?
                .enumerate()
                .map(|(i, x)| convert::seed_of(&x?, &format!("seed[{i}]")))
                .collect::<PyResult<Vec<_>>>()
                .and_then(|seeds| {
                    if seeds.len() == n {
                        Ok(seeds)
                    } else {
                        Err(pyo3::exceptions::PyValueError::new_err(format!(
                            "seed: expected {n} seeds (one per environment), got {}",
                            seeds.len()
                        )))
                    }
                })?,
            Some(s) => self
                .v
                .seeds_from(convert::seed_of(s, "seed")?)
                .map_err(errors::env)?,
        };
        let mut obs = vec![0.0f32; n * d];
        let v = &mut self.v;
        py.detach(|| v.reset_seeds(&seeds, &mut obs))
            .map_err(errors::env)?;
        Ok(matrix(py, obs, n, d))
    }

    /// Step every environment with its row of `actions`, shape (N, 4), finite numbers.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<StepOut<'py>> {
        let (n, d) = (self.v.len(), self.v.observation_size());
        let flat = batch_actions(actions, n)?;
        let a: &[f32] = &flat;
        let same = self.v.mode() == Autoreset::SameStep;
        let mut obs = vec![0.0f32; n * d];
        let mut rewards = vec![0.0f64; n];
        let mut terminated = vec![false; n];
        let mut truncated = vec![false; n];
        let mut final_obs = vec![0.0f32; if same { n * d } else { 0 }];
        let mut final_mask = vec![false; if same { n } else { 0 }];
        let v = &mut self.v;
        py.detach(|| {
            v.step(
                a,
                StepBuffers {
                    obs: &mut obs,
                    rewards: &mut rewards,
                    terminated: &mut terminated,
                    truncated: &mut truncated,
                    final_obs: &mut final_obs,
                    final_mask: &mut final_mask,
                },
            )
        })
        .map_err(errors::env)?;
        Ok((
            matrix(py, obs, n, d),
            PyArray1::from_vec(py, rewards),
            PyArray1::from_vec(py, terminated),
            PyArray1::from_vec(py, truncated),
            same.then(|| matrix(py, final_obs, n, d)),
            same.then(|| PyArray1::from_vec(py, final_mask)),
        ))
    }

    /// `step` writing into the caller's arrays instead of new ones (no allocation, no copy):
    /// `obs` float32 (N, observation_size), `rewards` float64 (N,), `terminated` and
    /// `truncated` bool (N,), and in same_step mode `final_obs` and `final_mask` too; each
    /// C-contiguous. The arrays are overwritten every call.
    #[pyo3(signature = (actions, obs, rewards, terminated, truncated, final_obs = None, final_mask = None))]
    #[allow(clippy::too_many_arguments)]
    fn step_into<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        mut obs: PyReadwriteArray2<'py, f32>,
        mut rewards: PyReadwriteArray1<'py, f64>,
        mut terminated: PyReadwriteArray1<'py, bool>,
        mut truncated: PyReadwriteArray1<'py, bool>,
        final_obs: Option<PyReadwriteArray2<'py, f32>>,
        final_mask: Option<PyReadwriteArray1<'py, bool>>,
    ) -> PyResult<()> {
        let a = batch_actions(actions, self.v.len())?;
        let same = self.v.mode() == Autoreset::SameStep;
        let (mut fo, mut fm) = match (same, final_obs, final_mask) {
            (false, None, None) => (None, None),
            (true, Some(o), Some(m)) => (Some(o), Some(m)),
            (true, _, _) => {
                return Err(pyo3::exceptions::PyValueError::new_err(
                    "final_obs, final_mask: same_step mode needs both arrays",
                ))
            }
            (false, _, _) => {
                return Err(pyo3::exceptions::PyValueError::new_err(
                    "final_obs, final_mask: only for autoreset_mode=\"same_step\"",
                ))
            }
        };
        let obs = contiguous(obs.as_slice_mut(), "obs")?;
        let rewards = contiguous(rewards.as_slice_mut(), "rewards")?;
        let terminated = contiguous(terminated.as_slice_mut(), "terminated")?;
        let truncated = contiguous(truncated.as_slice_mut(), "truncated")?;
        let final_obs = match fo.as_mut() {
            Some(o) => contiguous(o.as_slice_mut(), "final_obs")?,
            None => &mut [],
        };
        let final_mask = match fm.as_mut() {
            Some(m) => contiguous(m.as_slice_mut(), "final_mask")?,
            None => &mut [],
        };
        let v = &mut self.v;
        py.detach(|| {
            v.step(
                &a,
                StepBuffers {
                    obs,
                    rewards,
                    terminated,
                    truncated,
                    final_obs,
                    final_mask,
                },
            )
        })
        .map_err(errors::env)
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.v.len()
    }

    /// Length of one observation.
    #[getter]
    fn observation_size(&self) -> usize {
        self.v.observation_size()
    }

    /// The name of each observation entry.
    #[getter]
    fn observation_names(&self) -> Vec<String> {
        self.v.envs()[0].task().config().observation_names()
    }

    /// `"next_step"` or `"same_step"`.
    #[getter]
    fn autoreset_mode(&self) -> &'static str {
        match self.v.mode() {
            Autoreset::NextStep => "next_step",
            Autoreset::SameStep => "same_step",
        }
    }

    /// The task's settings.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        describe(py, self.v.envs()[0].task().config())
    }

    /// The control period Ts, s.
    #[getter]
    fn ts(&self) -> f64 {
        self.v.envs()[0].episode().simulation().params().ts
    }

    /// The ranges of the next resets' random start and vehicle.
    #[getter]
    fn randomize<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        ranges(py, self.v.randomization())
    }

    /// The seed of each environment's current episode.
    #[getter]
    fn seeds(&self) -> Vec<u64> {
        self.v.envs().iter().map(|e| e.episode().seed()).collect()
    }
}

/// A batch's actions, shape (n, 4).
fn batch_actions(actions: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f32>> {
    let (flat, shape) = convert::actions(actions, "actions")?;
    if shape != [n, 4] {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "actions: expected shape ({n}, 4), got {shape:?}"
        )));
    }
    Ok(flat)
}

/// A writable array's memory, refusing a non-contiguous one by name (its size is checked by
/// the library, naming it too).
fn contiguous<'a, T>(
    s: Result<&'a mut [T], numpy::AsSliceError>,
    what: &str,
) -> PyResult<&'a mut [T]> {
    s.map_err(|_| {
        pyo3::exceptions::PyValueError::new_err(format!("{what}: must be a C-contiguous array"))
    })
}

/// `lookahead=` (None: the preset's).
fn opt_lookahead(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    if obj.is_none() {
        return Ok(None);
    }
    convert::lookahead(obj).map(Some)
}

/// `lookahead_stride=` (None: the preset's).
fn opt_lookahead_stride(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    if obj.is_none() {
        return Ok(None);
    }
    convert::lookahead_stride(obj).map(Some)
}

/// A row-major (n, d) array that takes ownership of `v` (no copy).
fn matrix<'py>(py: Python<'py>, v: Vec<f32>, n: usize, d: usize) -> Bound<'py, PyArray2<f32>> {
    let a = Array2::from_shape_vec((n, d), v).expect("n * d values");
    PyArray2::from_owned_array(py, a)
}
