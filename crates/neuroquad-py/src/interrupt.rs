//! Ctrl-C during a long call. Python runs its signal handlers (the one raising
//! `KeyboardInterrupt`) only on the main thread, between bytecodes; a call into Rust runs no
//! bytecode. So [`interruptible`] flies the work on a scoped thread with the interpreter
//! detached while the calling thread, every [`POLL`], re-attaches briefly and runs the pending
//! handlers (`Python::check_signals`). When one raises, the work's
//! [`Cancel`](neuroquad_sim::runner::Cancel) flag is raised (the library's loops poll it
//! between runs and every few dozen control steps), the work is waited for, and the handler's
//! exception is raised: Ctrl-C stops `run`, `sweep` and `compare` within about [`POLL`] plus a
//! millisecond of flight, keeping nothing unfinished. The numbers of a call that is not
//! interrupted are those of the library's uninterruptible path.

use neuroquad_sim::runner::Cancel;
use pyo3::prelude::*;
use std::sync::mpsc;
use std::time::Duration;

/// How often the calling thread runs Python's signal handlers while the work flies.
pub const POLL: Duration = Duration::from_millis(20);

/// Run `work` with a cancellation flag that Ctrl-C (any exception a signal handler raises)
/// raises; the handler's exception is returned in place of the work's result.
pub fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&Cancel) -> T + Send,
) -> PyResult<T> {
    let cancel = Cancel::new();
    let flag = &cancel;
    py.detach(|| {
        std::thread::scope(|s| {
            let (done, finished) = mpsc::channel();
            s.spawn(move || {
                // The receiver outlives the scope's threads: sending cannot fail.
                let _ = done.send(work(flag));
            });
            loop {
                match finished.recv_timeout(POLL) {
                    Ok(result) => return Ok(result),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if let Err(e) = Python::attach(|py| py.check_signals()) {
                            flag.cancel();
                            // The loops stop at their next poll; their result is dropped.
                            let _ = finished.recv();
                            return Err(e);
                        }
                    }
                    Err(mpsc::RecvTimeoutError::Disconnected) => {
                        // The work panicked: the scope re-raises the panic on join.
                        return Err(pyo3::exceptions::PyRuntimeError::new_err(
                            "the work thread stopped without a result",
                        ));
                    }
                }
            }
        })
    })
}
