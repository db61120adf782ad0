//! `neuroquad._core`: the Python module's native part. It converts Python values to the
//! library's types and calls `neuroquad-sim` / `neuroquad-core`; it holds no simulation logic
//! (the house rule for front ends). What each piece wraps:
//!
//! | module | Python | library |
//! | --- | --- | --- |
//! | `results` | `run`, `Result` | `source::load`, `Simulation`, `eval::recorded` (run in memory, same folder as `fly`); `neuroquad_plot::figures` (`Result.figures`: the CLI's figures) |
//! | `params` | `Params` | `neuroquad_core::params::RANGES` (the vehicle's parameters, validated by the core) |
//! | `builtin` | `Controller`, `ControllerBatch` | `controllers::resolve`, `ControllerSpec::build` (a run's controller on your states) |
//! | `controller` | a Python controller | adapted to `neuroquad_core::Controller` |
//! | `sim` | `Sim`, `Observation` (with `imu`) | `Episode` (`observation`, `measurements`) |
//! | `env` | `Env`, `render_path` | `env::Env` (the tracking task); `neuroquad_plot::plot::path_3d_rgb` (the CLI's 3-D path figure, in memory) |
//! | `vec_env` | `VecEnv` | `env::VecEnv` (the tracking task for N vehicles, batched with rayon) |
//! | `evaluation` | `scenarios`, `controllers`, `sweep`, `compare` | `scenario::BUILTINS`, `controllers::NAMES`, `eval::{sweep, compare}` |
//! | `errors` | `ScenarioError`, `EpisodeEnded` | `LoadError`, `ConfigError`, `EvalError`, `EnvError` |
//! | `convert` | arguments, arrays | `ScenarioSource`, `KEY=VALUE` settings, `State`, `RefWindow`, `Measurements` (`Observation.imu`, `Controller.step(imu=)`), seeds and sizes |
//! | `interrupt` | Ctrl-C in `run`, `sweep`, `compare` | `runner::Cancel` |
//!
//! Long Rust work (a run with a built-in controller, a sweep, a batch step) runs with the
//! interpreter detached (`Python::detach`), so other Python threads go on meanwhile; `run`,
//! `sweep` and `compare` stay interruptible by Ctrl-C (`interrupt`).

mod builtin;
mod controller;
mod convert;
mod env;
mod errors;
mod evaluation;
mod interrupt;
mod params;
mod results;
mod sim;
mod vec_env;

use pyo3::prelude::*;

/// The native part of neuroquad (import `neuroquad`, not this module).
#[pymodule]
#[pyo3(name = "_core")]
fn neuroquad_py(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("EpisodeEnded", py.get_type::<errors::EpisodeEnded>())?;
    m.add("STATE_NAMES", neuroquad_core::state::STATE_NAMES.to_vec())?;
    m.add("REFERENCE_FIELDS", convert::REFERENCE_FIELDS.to_vec())?;
    m.add("IMU_SAMPLE_FIELDS", convert::IMU_SAMPLE_FIELDS.to_vec())?;
    m.add(
        "MAX_IMU_SAMPLES",
        neuroquad_core::measurements::MAX_IMU_SAMPLES,
    )?;
    m.add("CONTROLLERS", neuroquad_sim::controllers::NAMES.to_vec())?;
    m.add(
        "ACTION_MODES",
        neuroquad_sim::env::ActionMode::NAMES.to_vec(),
    )?;
    m.add("REWARD_KEYS", neuroquad_sim::env::Reward::KEYS.to_vec())?;
    m.add("MAX_ENVS", neuroquad_sim::env::MAX_ENVS)?;
    m.add("MAX_THREADS", neuroquad_sim::env::MAX_THREADS)?;
    m.add("MAX_LOOKAHEAD", neuroquad_sim::env::MAX_LOOKAHEAD)?;
    m.add("MAX_HORIZON_STEPS", neuroquad_sim::env::MAX_HORIZON_STEPS)?;
    m.add_class::<results::RunResult>()?;
    m.add_class::<params::PyParams>()?;
    m.add_class::<builtin::PyBuiltinController>()?;
    m.add_class::<builtin::PyControllerBatch>()?;
    m.add_class::<sim::Observation>()?;
    m.add_class::<sim::Sim>()?;
    m.add_class::<env::PyEnv>()?;
    m.add_class::<vec_env::PyVecEnv>()?;
    m.add_class::<evaluation::SweepResult>()?;
    m.add_class::<evaluation::CompareResult>()?;
    m.add_function(wrap_pyfunction!(results::run, m)?)?;
    m.add_function(wrap_pyfunction!(env::render_path, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation::scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation::controllers, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation::compare_pairs, m)?)?;
    Ok(())
}
