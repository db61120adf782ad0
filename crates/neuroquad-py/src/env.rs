//! `Env` and `VecEnv`: the library's tracking task (`neuroquad_sim::env`) for one vehicle or a
//! batch. `neuroquad.gym` wraps them as Gymnasium environments. A batch step takes and returns
//! contiguous arrays and runs detached from the interpreter, on rayon's threads.

use crate::convert;
use crate::errors;
use neuroquad_core::rate::RateGains;
use neuroquad_sim::env::{ActionMode, Autoreset, Env, StepBuffers, TaskConfig, VecEnv};
use neuroquad_sim::source::load;
use neuroquad_sim::Simulation;
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use std::sync::Arc;

/// The simulation and the task from the constructor's arguments.
#[allow(clippy::too_many_arguments)]
fn build(
    scenario: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyAny>>,
    action: &str,
    max_rates: Option<[f64; 3]>,
    rate_gains: Option<[f64; 3]>,
    lookahead: usize,
    lookahead_stride: usize,
    reward: Option<&Bound<'_, PyDict>>,
    max_steps: Option<usize>,
) -> PyResult<(Arc<Simulation>, TaskConfig)> {
    let src = convert::source(scenario)?;
    let sc = load(&src, &convert::settings(set)?).map_err(errors::load)?;
    let origin = sc.name.clone();
    let sim = Simulation::new(sc).map_err(|e| errors::config(&origin, e))?;
    let mut mode = ActionMode::named(action).map_err(errors::setting)?;
    if let ActionMode::CollectiveRates {
        max_rates: m,
        gains,
    } = &mut mode
    {
        if let Some(r) = max_rates {
            *m = r;
        }
        if let Some(k) = rate_gains {
            *gains = RateGains { k };
        }
    }
    let mut cfg = TaskConfig {
        action: mode,
        lookahead,
        lookahead_stride,
        max_steps,
        ..TaskConfig::default()
    };
    if let Some(w) = reward {
        for (k, v) in w.iter() {
            let key: String = k.extract()?;
            cfg.reward
                .set(&key, v.extract()?)
                .map_err(errors::setting)?;
        }
    }
    Ok((Arc::new(sim), cfg))
}

/// The task's settings as a dict (what the environment was built with).
fn describe<'py>(py: Python<'py>, cfg: &TaskConfig) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("action", cfg.action.name())?;
    if let ActionMode::CollectiveRates { max_rates, gains } = &cfg.action {
        d.set_item("max_rates", max_rates.to_vec())?;
        d.set_item("rate_gains", gains.k.to_vec())?;
    }
    d.set_item("lookahead", cfg.lookahead)?;
    d.set_item("lookahead_stride", cfg.lookahead_stride)?;
    let w = PyDict::new(py);
    for (k, v) in cfg.reward.values() {
        w.set_item(k, v)?;
    }
    d.set_item("reward", w)?;
    d.set_item("max_steps", cfg.max_steps)?;
    Ok(d)
}

/// One vehicle on the tracking task (observation, action, reward and termination are
/// documented in `neuroquad.gym`). `reset(seed=None) -> (obs, seed)`, `step(action) -> (obs,
/// reward, terminated, truncated)`; observations are float32 arrays of `observation_size`.
#[pyclass(module = "neuroquad", name = "Env")]
pub struct PyEnv {
    env: Env,
}

#[pymethods]
impl PyEnv {
    #[new]
    #[pyo3(signature = (scenario = None, *, set = None, action = "thrusts", max_rates = None,
        rate_gains = None, lookahead = 3, lookahead_stride = 10, reward = None, max_steps = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: Option<&Bound<'_, PyAny>>,
        set: Option<&Bound<'_, PyAny>>,
        action: &str,
        max_rates: Option<[f64; 3]>,
        rate_gains: Option<[f64; 3]>,
        #[pyo3(from_py_with = convert::lookahead)] lookahead: usize,
        #[pyo3(from_py_with = convert::lookahead_stride)] lookahead_stride: usize,
        reward: Option<&Bound<'_, PyDict>>,
        #[pyo3(from_py_with = convert::max_steps)] max_steps: Option<usize>,
    ) -> PyResult<Self> {
        let default = "circle_wind".into_pyobject(py)?.into_any();
        let (sim, cfg) = build(
            scenario.unwrap_or(&default),
            set,
            action,
            max_rates,
            rate_gains,
            lookahead,
            lookahead_stride,
            reward,
            max_steps,
        )?;
        Ok(PyEnv {
            env: Env::new(sim, cfg).map_err(errors::setting)?,
        })
    }

    /// Start an episode; returns the first observation and the seed flown.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = convert::seed)] seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, u64)> {
        let mut obs = vec![0.0f32; self.env.observation_size()];
        let flown = self.env.try_reset(seed, &mut obs).map_err(errors::env)?;
        Ok((PyArray1::from_vec(py, obs), flown))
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
        Ok((
            PyArray1::from_vec(py, obs),
            s.reward,
            s.terminated,
            s.truncated,
        ))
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
    #[pyo3(signature = (scenario = None, num_envs = 1, *, set = None, action = "thrusts",
        max_rates = None, rate_gains = None, lookahead = 3, lookahead_stride = 10, reward = None,
        max_steps = None, autoreset_mode = "next_step", threads = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = convert::num_envs)] num_envs: usize,
        set: Option<&Bound<'_, PyAny>>,
        action: &str,
        max_rates: Option<[f64; 3]>,
        rate_gains: Option<[f64; 3]>,
        #[pyo3(from_py_with = convert::lookahead)] lookahead: usize,
        #[pyo3(from_py_with = convert::lookahead_stride)] lookahead_stride: usize,
        reward: Option<&Bound<'_, PyDict>>,
        #[pyo3(from_py_with = convert::max_steps)] max_steps: Option<usize>,
        autoreset_mode: &str,
        #[pyo3(from_py_with = convert::threads)] threads: Option<usize>,
    ) -> PyResult<Self> {
        let default = "circle_wind".into_pyobject(py)?.into_any();
        let (sim, cfg) = build(
            scenario.unwrap_or(&default),
            set,
            action,
            max_rates,
            rate_gains,
            lookahead,
            lookahead_stride,
            reward,
            max_steps,
        )?;
        let mode = Autoreset::named(autoreset_mode).map_err(errors::setting)?;
        Ok(PyVecEnv {
            v: VecEnv::new(sim, cfg, num_envs, mode, threads).map_err(errors::setting)?,
        })
    }

    /// Reset every environment; the first observations, shape (N, observation_size). `seed`:
    /// None, an int (environment i gets `seed + i`) or a list of N ints/None.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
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
        let (flat, shape) = convert::actions(actions, "actions")?;
        let (n, d) = (self.v.len(), self.v.observation_size());
        if shape != [n, 4] {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "actions: expected shape ({n}, 4), got {shape:?}"
            )));
        }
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

    /// The seed of each environment's current episode.
    #[getter]
    fn seeds(&self) -> Vec<u64> {
        self.v.envs().iter().map(|e| e.episode().seed()).collect()
    }
}

/// A row-major (n, d) array that takes ownership of `v` (no copy).
fn matrix<'py>(py: Python<'py>, v: Vec<f32>, n: usize, d: usize) -> Bound<'py, PyArray2<f32>> {
    let a = Array2::from_shape_vec((n, d), v).expect("n * d values");
    PyArray2::from_owned_array(py, a)
}
