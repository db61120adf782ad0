//! `VecEnv`: the tracking task for N vehicles (`neuroquad_sim::env::VecEnv`). A batch step
//! takes and returns contiguous arrays and runs detached from the interpreter, on rayon's
//! threads; `step_into` writes into the caller's arrays (no allocation, no copy), `step` moves
//! freshly filled buffers into new arrays (no copy either).

use crate::convert;
use crate::env::{
    build, describe, opt_lookahead, opt_lookahead_stride, randomization, ranges, TaskArgs,
};
use crate::errors;
use neuroquad_sim::env::{Autoreset, StepBuffers, VecEnv};
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadwriteArray1, PyReadwriteArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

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

/// A row-major (n, d) array that takes ownership of `v` (no copy).
fn matrix<'py>(py: Python<'py>, v: Vec<f32>, n: usize, d: usize) -> Bound<'py, PyArray2<f32>> {
    let a = Array2::from_shape_vec((n, d), v).expect("n * d values");
    PyArray2::from_owned_array(py, a)
}
