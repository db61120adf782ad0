//! A fixed-capacity FIFO in the struct's own memory (no heap): the horizon filter's closed
//! intervals and queued fixes.

/// A fixed-capacity FIFO (no heap).
#[derive(Clone, Copy, Debug)]
pub(super) struct Ring<T: Copy, const N: usize> {
    buf: [T; N],
    head: usize,
    len: usize,
}

impl<T: Copy, const N: usize> Ring<T, N> {
    /// An empty ring whose slots hold `fill` (never read before a push writes them).
    pub(super) const fn filled(fill: T) -> Self {
        Ring {
            buf: [fill; N],
            head: 0,
            len: 0,
        }
    }
    pub(super) fn clear(&mut self) {
        (self.head, self.len) = (0, 0);
    }
    pub(super) fn len(&self) -> usize {
        self.len
    }
    pub(super) fn is_full(&self) -> bool {
        self.len == N
    }
    pub(super) fn push(&mut self, v: T) {
        if self.len < N {
            self.buf[(self.head + self.len) % N] = v;
            self.len += 1;
        }
    }
    /// The slot a push would write, taken as the newest entry (`None`, nothing changed, when
    /// full): the caller writes the entry's fields in place, so a large entry is built in the
    /// ring's memory instead of on the stack and copied in. The slot holds what it last held
    /// (or the fill) until the caller writes it.
    pub(super) fn push_slot(&mut self) -> Option<&mut T> {
        if self.len < N {
            let i = (self.head + self.len) % N;
            self.len += 1;
            Some(&mut self.buf[i])
        } else {
            None
        }
    }
    pub(super) fn front(&self) -> Option<&T> {
        (self.len > 0).then(|| &self.buf[self.head])
    }
    pub(super) fn pop(&mut self) -> Option<T> {
        let v = self.front().copied()?;
        self.head = (self.head + 1) % N;
        self.len -= 1;
        Some(v)
    }
    /// [`Ring::pop`] without the copy: the oldest entry leaves the ring and is lent in its slot
    /// (which keeps it until a later push writes there).
    pub(super) fn pop_slot(&mut self) -> Option<&mut T> {
        if self.len == 0 {
            return None;
        }
        let i = self.head;
        self.head = (self.head + 1) % N;
        self.len -= 1;
        Some(&mut self.buf[i])
    }
    /// The entries, oldest first: the ring's two runs (from `head` to the end of the buffer,
    /// then the wrapped part from its start), so only the entries are visited, not every slot.
    pub(super) fn iter_mut(&mut self) -> impl Iterator<Item = &mut T> {
        let end = self.head + self.len;
        let (wrapped, from_head) = self.buf.split_at_mut(self.head);
        let first = end.min(N) - self.head;
        from_head[..first]
            .iter_mut()
            .chain(wrapped[..end.saturating_sub(N)].iter_mut())
    }
    pub(super) fn get(&self, k: usize) -> &T {
        &self.buf[(self.head + k) % N]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The in-place forms against `push` and `pop`, through a wrap of the ring and when full.
    #[test]
    fn slots_push_and_pop_as_values_do() {
        let mut a: Ring<u32, 3> = Ring::filled(0);
        let mut b = a;
        for k in 1..=10u32 {
            a.push(k);
            if let Some(v) = b.push_slot() {
                *v = k;
            }
            if k % 3 != 0 {
                a.push(100 + k);
                if let Some(v) = b.push_slot() {
                    *v = 100 + k;
                }
            }
            assert_eq!(a.len(), b.len());
            assert_eq!(a.is_full(), b.is_full());
            if a.is_full() {
                assert!(b.push_slot().is_none());
                assert_eq!(a.len(), b.len());
            }
            assert_eq!(a.pop(), b.pop_slot().copied());
            for i in 0..a.len() {
                assert_eq!(a.get(i), b.get(i));
            }
            // The entries, oldest first, and nothing else (the slots' order, filtered, is the
            // general form).
            let (head, len) = (b.head, b.len);
            let mut slots: [Option<u32>; 3] = [None; 3];
            for (i, v) in b.buf.iter().enumerate() {
                if (i + 3 - head) % 3 < len {
                    slots[(i + 3 - head) % 3] = Some(*v);
                }
            }
            let mut seen = 0;
            for (k, v) in b.iter_mut().enumerate() {
                assert_eq!(Some(*v), slots[k]);
                assert_eq!(*v, *a.get(k));
                seen += 1;
            }
            assert_eq!(seen, len);
        }
        while a.len() > 0 {
            assert_eq!(a.pop(), b.pop_slot().copied());
        }
        assert!(b.pop_slot().is_none());
    }
}
