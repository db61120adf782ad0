//! Stopping a long call from outside: a flag raised by whoever started the call (the Python
//! module raises it on Ctrl-C) and polled by the loops that fly: before each run of a sweep or
//! a comparison and every [`POLL_STEPS`] control steps inside a run. A poll reads one atomic
//! flag and [`Cancel::NEVER`] none at all, so a call that is never cancelled flies the same
//! numbers at the same speed; a cancelled call returns [`Cancelled`] and keeps nothing it did
//! not finish.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use thiserror::Error;

/// Control steps between two polls inside a run (about a millisecond of flight).
pub const POLL_STEPS: usize = 64;

/// A cancellation flag shared between the caller and the loops it starts (cloning shares it).
#[derive(Debug, Clone, Default)]
pub struct Cancel(Option<Arc<AtomicBool>>);

/// A call stopped by its [`Cancel`] flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("cancelled")]
pub struct Cancelled;

impl Cancel {
    /// A flag that is never raised (what every call that cannot be cancelled passes).
    pub const NEVER: Cancel = Cancel(None);

    /// A flag, lowered, that [`Cancel::cancel`] raises.
    pub fn new() -> Cancel {
        Cancel(Some(Arc::new(AtomicBool::new(false))))
    }

    /// Raise the flag: every loop polling it stops at its next poll.
    pub fn cancel(&self) {
        if let Some(f) = &self.0 {
            f.store(true, Ordering::Relaxed);
        }
    }

    /// Whether the flag was raised.
    pub fn is_cancelled(&self) -> bool {
        self.0.as_ref().is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// `Err(Cancelled)` once the flag is raised.
    pub fn check(&self) -> Result<(), Cancelled> {
        if self.is_cancelled() {
            Err(Cancelled)
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_raised_flag_is_seen_by_every_clone_and_never_is_never_raised() {
        let c = Cancel::new();
        let seen = c.clone();
        assert_eq!(seen.check(), Ok(()));
        c.cancel();
        assert_eq!(seen.check(), Err(Cancelled));
        Cancel::NEVER.cancel();
        assert!(!Cancel::NEVER.is_cancelled());
    }
}
