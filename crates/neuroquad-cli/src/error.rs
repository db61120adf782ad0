//! The one place that tells bad input (exit code 2, the message names the key, nothing is
//! written) from a failed run or I/O error (exit code 1). Library errors carry the distinction
//! themselves ([`EvalError::is_input`]); the CLI adds [`InputError`] for its own flags.

use neuroquad_sim::eval::files::FileError;
use neuroquad_sim::eval::EvalError;
use neuroquad_sim::source::LoadError;
use neuroquad_sim::ConfigError;
use std::process::ExitCode;

/// Bad input found by the CLI itself: reported with exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// True when `e` is bad input, whatever layer found it.
pub fn is_input(e: &anyhow::Error) -> bool {
    if let Some(e) = e.downcast_ref::<EvalError>() {
        return e.is_input();
    }
    if e.downcast_ref::<FileError>().is_some() {
        return false;
    }
    e.downcast_ref::<InputError>().is_some()
        || e.downcast_ref::<LoadError>().is_some()
        || e.downcast_ref::<ConfigError>().is_some()
}

/// The process exit code for an error: 2 for bad input, 1 otherwise.
pub fn exit_code(e: &anyhow::Error) -> ExitCode {
    if is_input(e) {
        ExitCode::from(2)
    } else {
        ExitCode::from(1)
    }
}

/// `r` with a bad-input error's key prefixed by the command-line `flag` that gave it
/// (`--out out/sweep: is a sweep's folder...`): the message names what the user wrote.
pub fn flag<T>(flag: &str, r: Result<T, EvalError>) -> Result<T, EvalError> {
    r.map_err(|e| match e {
        EvalError::Input { key, reason } => EvalError::Input {
            key: format!("{flag} {key}"),
            reason,
        },
        e => e,
    })
}
