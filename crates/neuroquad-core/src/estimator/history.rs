//! The fixed-size ring buffer of the filter's past: for each IMU instant, the prior (the state
//! and covariance just after propagation, before any update at that instant), the IMU sample
//! that led there, and the measurements fused there. A delayed measurement restores the prior of
//! its instant and the buffer replays everything after it.

use crate::real::{span, Real, Time};

use super::propagate::{Cov, ImuSample, Nominal};
use super::update::{PendingAttitude, PendingPosition};

/// One IMU instant of the past.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    /// Time since initialisation, s.
    pub t: Time,
    /// Nominal state before the updates at `t`.
    pub prior: Nominal,
    /// Covariance before the updates at `t`.
    pub p_prior: Cov,
    /// The sample whose interval ends at `t` (`None` at initialisation).
    pub sample: Option<ImuSample>,
    /// Position measurement fused at this instant.
    pub position: Option<PendingPosition>,
    /// Attitude measurement fused at this instant.
    pub attitude: Option<PendingAttitude>,
}

impl Default for Entry {
    fn default() -> Self {
        Entry {
            t: 0.0,
            prior: Nominal::default(),
            p_prior: Cov::zeros(),
            sample: None,
            position: None,
            attitude: None,
        }
    }
}

/// The last `N` entries, oldest first by logical index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct History<const N: usize> {
    buf: [Entry; N],
    /// Physical index of the oldest entry.
    start: usize,
    len: usize,
}

impl<const N: usize> History<N> {
    /// An empty buffer (`N >= 2` is checked at compile time: one entry cannot hold a past).
    pub fn new() -> Self {
        const { assert!(N >= 2, "the estimator's history needs at least 2 entries") };
        History {
            buf: core::array::from_fn(|_| Entry::default()),
            start: 0,
            len: 0,
        }
    }

    /// Forget everything.
    pub fn clear(&mut self) {
        self.start = 0;
        self.len = 0;
    }

    /// Number of stored entries.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Append, dropping the oldest entry when full.
    pub fn push(&mut self, e: Entry) {
        if self.len < N {
            self.buf[(self.start + self.len) % N] = e;
            self.len += 1;
        } else {
            self.buf[self.start] = e;
            self.start = (self.start + 1) % N;
        }
    }

    /// Append a slot, dropping the oldest entry when full, and return it for the caller to
    /// fill (its fields are the dropped entry's or the default until written): an entry is
    /// over a kilobyte, and filling it in place needs no copy of it on the stack.
    pub fn push_slot(&mut self) -> &mut Entry {
        let k = if self.len < N {
            self.len += 1;
            (self.start + self.len - 1) % N
        } else {
            let k = self.start;
            self.start = (self.start + 1) % N;
            k
        };
        &mut self.buf[k]
    }

    /// Entry `k` (0 = oldest). `k` must be below [`History::len`]; out of range gives the
    /// oldest physical slot rather than a panic.
    pub fn get(&self, k: usize) -> &Entry {
        &self.buf[(self.start + k) % N]
    }

    /// Mutable entry `k` (0 = oldest).
    pub fn get_mut(&mut self, k: usize) -> &mut Entry {
        &mut self.buf[(self.start + k) % N]
    }

    /// The newest entry, if any.
    pub fn newest(&self) -> Option<&Entry> {
        self.len.checked_sub(1).map(|k| self.get(k))
    }

    /// Time span covered: newest minus oldest instant, s (0 when fewer than two entries).
    pub fn span(&self) -> Real {
        match self.len {
            0 | 1 => 0.0,
            n => span(self.get(0).t, self.get(n - 1).t),
        }
    }

    /// Logical index of the newest entry at or before `t` (within `tol`), if `t` is covered.
    pub fn find_at_or_before(&self, t: Time, tol: Real) -> Option<usize> {
        (0..self.len)
            .rev()
            .find(|&k| self.get(k).t <= t + Time::from(tol))
    }
}

impl<const N: usize> Default for History<N> {
    fn default() -> Self {
        History::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t: Time) -> Entry {
        Entry {
            t,
            ..Entry::default()
        }
    }

    #[test]
    fn ring_keeps_the_newest_n_in_order() {
        let mut h = History::<4>::new();
        for i in 0..7 {
            h.push(at(i as Time));
        }
        assert_eq!(h.len(), 4);
        let ts: [Time; 4] = core::array::from_fn(|k| h.get(k).t);
        assert_eq!(ts, [3.0, 4.0, 5.0, 6.0]);
        assert_eq!(h.span(), 3.0);
        assert_eq!(h.find_at_or_before(4.5, 0.0), Some(1));
        assert_eq!(h.find_at_or_before(3.0, 0.0), Some(0));
        assert_eq!(h.find_at_or_before(2.9, 0.0), None);
        assert_eq!(h.find_at_or_before(9.0, 0.0), Some(3));
        h.clear();
        assert_eq!(h.len(), 0);
        assert!(h.newest().is_none());
    }

    #[test]
    fn a_slot_filled_in_place_is_a_push() {
        let (mut pushed, mut filled) = (History::<4>::new(), History::<4>::new());
        for i in 0..7 {
            pushed.push(at(i as Time));
            filled.push_slot().t = i as Time;
            assert_eq!(filled.len(), pushed.len());
            let same = (0..pushed.len()).all(|k| pushed.get(k).t == filled.get(k).t);
            assert!(same, "after {} entries", i + 1);
        }
    }
}
