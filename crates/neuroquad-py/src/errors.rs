//! Library errors as Python exceptions. Bad scenario input (a load error, an invalid key, an
//! unknown controller) is `neuroquad.ScenarioError`, a `ValueError` whose message is the text
//! the CLI prints and whose `key` attribute is the dotted key it names (or `None`); other bad
//! input is `ValueError`; a failed write is `OSError`; stepping an ended episode is
//! `neuroquad.EpisodeEnded`, a `RuntimeError`.

use neuroquad_sim::env::EnvError;
use neuroquad_sim::eval::EvalError;
use neuroquad_sim::runner::EpisodeError;
use neuroquad_sim::source::LoadError;
use neuroquad_sim::ConfigError;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    neuroquad,
    ScenarioError,
    PyValueError,
    "A scenario (or a setting of it) that cannot be used. The message names the dotted key, as \
     the CLI does; `key` holds that key (None when the problem is not one key)."
);
pyo3::create_exception!(
    neuroquad,
    EpisodeEnded,
    PyRuntimeError,
    "Stepping an episode that has ended (completed, failed, or truncated): reset it first."
);

/// A `ScenarioError` with `message` and the attribute `key`.
pub fn scenario_error(message: String, key: Option<&str>) -> PyErr {
    Python::attach(|py| {
        let err = ScenarioError::new_err(message);
        // Setting an attribute on a fresh exception instance cannot fail in practice; if it
        // did, the message still names the key.
        let _ = err.value(py).setattr("key", key);
        err
    })
}

/// A load error: the message names the file, the key or the built-ins.
pub fn load(e: LoadError) -> PyErr {
    scenario_error(e.to_string(), e.key())
}

/// A configuration error of `origin` (a scenario name), worded as `EvalError::Config`.
pub fn config(origin: &str, e: ConfigError) -> PyErr {
    let key = e.field.clone();
    scenario_error(format!("{origin}: {e}"), Some(&key))
}

/// A task or batch setting (no scenario involved): `ValueError` naming the setting.
pub fn setting(e: ConfigError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An evaluation error.
pub fn eval(e: EvalError) -> PyErr {
    match e {
        EvalError::Load(e) => load(e),
        EvalError::Config { origin, error } => config(&origin, error),
        e @ EvalError::Input { .. } => PyValueError::new_err(e.to_string()),
        e @ EvalError::File(_) => PyOSError::new_err(e.to_string()),
        // A cancelled call: only Ctrl-C cancels, and its own exception is raised in its place.
        EvalError::Cancelled => PyKeyboardInterrupt::new_err("cancelled"),
    }
}

/// An environment refusing a call.
pub fn env(e: EnvError) -> PyErr {
    match e {
        EnvError::NeedsReset(_) => EpisodeEnded::new_err(e.to_string()),
        EnvError::Size { .. } | EnvError::NotFinite { .. } | EnvError::SeedTooLarge { .. } => {
            PyValueError::new_err(e.to_string())
        }
    }
}

/// Stepping an ended episode.
pub fn episode(e: EpisodeError) -> PyErr {
    EpisodeEnded::new_err(e.to_string())
}

/// `import pandas`, or an `ImportError` naming the extra that brings it.
pub fn pandas(py: Python<'_>) -> PyResult<Bound<'_, PyModule>> {
    py.import("pandas").map_err(|e| {
        if e.is_instance_of::<pyo3::exceptions::PyImportError>(py) {
            pyo3::exceptions::PyImportError::new_err(
                "to_pandas needs pandas: pip install \"neuroquad[pandas]\" (or pip install pandas)",
            )
        } else {
            e
        }
    })
}
