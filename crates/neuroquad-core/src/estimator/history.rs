//! The fixed-size ring buffer of the filter's past: for each IMU instant, the prior (the state
//! and covariance just after propagation, before any update at that instant), the IMU sample
//! that led there, and the measurements fused there. A delayed measurement restores the prior of
//! its instant and the buffer replays everything after it.
//!
//! The covariances live in a pool of `N + 1` matrices, each entry naming its own: the one no
//! entry holds is free, so a propagation computes the next prior there, from the newest, with no
//! 15 x 15 copied, and the free slot also holds the posterior when updates at the newest instant
//! made it differ from that instant's prior.

use crate::real::{span, Real, Time};

use super::propagate::{Cov, ImuSample, Nominal, N_ERR};
use super::update::{PendingAttitude, PendingPosition};
use nalgebra::{ArrayStorage, Quaternion, UnitQuaternion, Vector3, Vector4};

/// One IMU instant of the past.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    /// Time since initialisation, s.
    pub t: Time,
    /// Nominal state before the updates at `t`.
    pub prior: Nominal,
    /// Where the covariance before the updates at `t` is: pool slot `(i + cov) mod (N + 1)`
    /// for the entry at physical index `i` (so that a blank history is all zeros).
    cov: usize,
    /// The sample whose interval ends at `t` (`None` at initialisation).
    pub sample: Option<ImuSample>,
    /// Position measurement fused at this instant.
    pub position: Option<PendingPosition>,
    /// Attitude measurement fused at this instant.
    pub attitude: Option<PendingAttitude>,
}

pub(super) const ZERO3: Vector3<Real> = Vector3::from_array_storage(ArrayStorage([[0.0; 3]; 1]));
pub(super) const ZERO_COV: Cov = Cov::from_array_storage(ArrayStorage([[0.0; N_ERR]; N_ERR]));

/// A nominal state of all zeros (its quaternion too: a placeholder, never read).
pub(super) const ZERO_NOMINAL: Nominal = Nominal {
    p: ZERO3,
    v: ZERO3,
    q: UnitQuaternion::new_unchecked(Quaternion::from_vector(Vector4::from_array_storage(
        ArrayStorage([[0.0; 4]; 1]),
    ))),
    bg: ZERO3,
    ba: ZERO3,
};

/// An entry never written: all zeros.
const BLANK_ENTRY: Entry = Entry {
    t: 0.0,
    prior: ZERO_NOMINAL,
    cov: 0,
    sample: None,
    position: None,
    attitude: None,
};

/// The last `N` entries, oldest first by logical index, and their covariances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct History<const N: usize> {
    buf: [Entry; N],
    /// The pool: slots `0..N` here, slot `N` in `last`. The entries' slots (used or not) and
    /// the free one are always `0..=N`, each once.
    covs: [Cov; N],
    last: Cov,
    /// The slot no entry holds is `(N + free) mod (N + 1)`.
    free: usize,
    /// Physical index of the oldest entry.
    start: usize,
    len: usize,
}

impl<const N: usize> History<N> {
    /// An empty buffer, all zeros: a filter built on it in place is cleared memory, with no
    /// buffer built on the stack and copied. Every buffer starts from it, so `N >= 2` is
    /// checked here, at compile time: one entry cannot hold a past.
    pub const BLANK: Self = {
        assert!(N >= 2, "the estimator's history needs at least 2 entries");
        History {
            buf: [BLANK_ENTRY; N],
            covs: [ZERO_COV; N],
            last: ZERO_COV,
            free: 0,
            start: 0,
            len: 0,
        }
    };

    /// An empty buffer ([`History::BLANK`]).
    pub fn new() -> Self {
        Self::BLANK
    }

    /// The pool slot of the prior covariance of entry `k` (0 = oldest).
    pub fn slot(&self, k: usize) -> usize {
        let i = (self.start + k) % N;
        (i + self.buf[i].cov) % (N + 1)
    }

    /// The pool's slot `i` (`0..=N`).
    pub fn cov(&self, i: usize) -> &Cov {
        if i < N {
            &self.covs[i]
        } else {
            &self.last
        }
    }

    /// The pool's slot `i`, writable.
    pub fn cov_mut(&mut self, i: usize) -> &mut Cov {
        if i < N {
            &mut self.covs[i]
        } else {
            &mut self.last
        }
    }

    /// The slot no entry holds: scratch, or a covariance the caller keeps there (it stays
    /// until the next [`History::push_slot`] or [`History::clear`] hands it to an entry).
    pub fn free(&self) -> usize {
        (N + self.free) % (N + 1)
    }

    /// Slot `read` to read and the free slot to write at once (`read` is an entry's, so never
    /// the free one).
    pub fn cov_and_free(&mut self, read: usize) -> (&Cov, &mut Cov) {
        self.cov_pair(read, self.free())
    }

    /// Slot `read` to read and slot `write` to write at once.
    ///
    /// Precondition (the callers' invariant, checked in debug builds): two different slots of
    /// the pool, both in `0..=N`. A release build given slots outside it still returns two
    /// disjoint references (`write` clamped to `N`, `read` to the last entry or to `last`)
    /// rather than panic: the core does not panic on any input.
    pub fn cov_pair(&mut self, read: usize, write: usize) -> (&Cov, &mut Cov) {
        debug_assert!(
            read <= N && write <= N && read != write,
            "cov_pair needs two different slots of 0..={N} (read {read}, write {write})"
        );
        let w = write.min(N);
        if w == N {
            (&self.covs[read.min(N - 1)], &mut self.last)
        } else if read >= N || read == w {
            (&self.last, &mut self.covs[w])
        } else if read < w {
            let (a, b) = self.covs.split_at_mut(w);
            (&a[read], &mut b[0])
        } else {
            let (a, b) = self.covs.split_at_mut(read);
            (&b[0], &mut a[w])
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

    /// Physical index of the entry the next push fills.
    fn next_physical(&self) -> usize {
        if self.len < N {
            (self.start + self.len) % N
        } else {
            self.start
        }
    }

    /// Make the next entry live (dropping the oldest when full); its physical index.
    fn advance(&mut self) -> usize {
        let k = self.next_physical();
        if self.len < N {
            self.len += 1;
        } else {
            self.start = (self.start + 1) % N;
        }
        k
    }

    /// Whether the history holds `N` entries (a push drops the oldest).
    pub fn is_full(&self) -> bool {
        self.len == N
    }

    /// The slot of the entry the next push fills: no live entry's unless the history is full
    /// (then the oldest's).
    pub fn next_slot(&self) -> usize {
        let k = self.next_physical();
        (k + self.buf[k].cov) % (N + 1)
    }

    /// Append a slot, dropping the oldest entry when full, and return it for the caller to
    /// fill (its fields are the dropped entry's or the default until written). Its covariance
    /// is the one in the free slot (computed there beforehand); the dropped entry's slot is
    /// free after.
    pub fn push_slot(&mut self) -> &mut Entry {
        let k = self.advance();
        let m = N + 1;
        let (was, free) = ((k + self.buf[k].cov) % m, self.free());
        self.buf[k].cov = (free + m - k) % m;
        self.free = (was + 1) % m;
        &mut self.buf[k]
    }

    /// [`History::push_slot`] for a covariance computed in [`History::next_slot`]: the entry
    /// keeps its slot, and the free slot stays free.
    pub fn push_slot_in_next(&mut self) -> &mut Entry {
        let k = self.advance();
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

    #[test]
    fn ring_keeps_the_newest_n_in_order() {
        let mut h = History::<4>::new();
        for i in 0..7 {
            h.push_slot().t = i as Time;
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
    fn each_entry_keeps_its_covariance_and_one_slot_stays_free() {
        let mut h = History::<4>::new();
        for i in 0..11 {
            // The next prior is computed in the free slot, then handed to the new entry.
            let f = h.free();
            h.cov_mut(f)[(0, 0)] = i as Real;
            h.push_slot().t = i as Time;
            let s = |i: usize| (i + h.buf[i].cov) % 5;
            let mut slots = [s(0), s(1), s(2), s(3), h.free()];
            slots.sort();
            assert_eq!(slots, [0, 1, 2, 3, 4], "after {} entries", i + 1);
            for k in 0..h.len() {
                assert_eq!(h.cov(h.slot(k))[(0, 0)], h.get(k).t as Real);
            }
            let newest = h.slot(h.len() - 1);
            let (read, _) = h.cov_and_free(newest);
            assert_eq!(read[(0, 0)], i as Real);
        }
    }
}
