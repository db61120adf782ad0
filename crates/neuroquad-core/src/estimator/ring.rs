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
    pub(super) fn front(&self) -> Option<&T> {
        (self.len > 0).then(|| &self.buf[self.head])
    }
    pub(super) fn pop(&mut self) -> Option<T> {
        let v = self.front().copied()?;
        self.head = (self.head + 1) % N;
        self.len -= 1;
        Some(v)
    }
    pub(super) fn iter_mut(&mut self) -> impl Iterator<Item = &mut T> {
        let (head, len) = (self.head, self.len);
        self.buf
            .iter_mut()
            .enumerate()
            .filter(move |(i, _)| (i + N - head) % N < len)
            .map(|(_, v)| v)
    }
    pub(super) fn get(&self, k: usize) -> &T {
        &self.buf[(self.head + k) % N]
    }
}
