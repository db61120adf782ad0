//! The bounded in-memory copy of a run that figures are drawn from: a decimating column store.
//! `timeseries.csv` has every step; a figure is at most a couple of thousand pixels wide, so
//! keeping every step in memory (about 600 bytes a step, 3 GB for a 5 M-step run) buys nothing a plot can show, while drawing every n-th step would lose exactly what a
//! figure is for: the thrust spike at a payload step, a one-step saturation, the last moments
//! of a divergence.
//!
//! [`Decimator`] cuts the run into buckets of `stride` consecutive steps and keeps, per bucket,
//! the first and the last step and, for every column, the step where it is smallest and the one
//! where it is largest: M4 aggregation (Jugel et al., "M4: a visualization-oriented time series
//! data aggregation", VLDB 2014), which draws the same line as the full data at one bucket per
//! pixel column. Kept steps are whole rows (every column of that step, at its true time), so a
//! figure may still combine columns row by row (`x - xhat_x`, the position error norm).
//!
//! Every step is kept while the run is short (the stride starts at 1). When more than
//! `capacity` rows are kept, the stride doubles and each pair of neighbouring buckets is reduced
//! to the M4 rows of the merged bucket; the extremes of a merged bucket are among the extremes of
//! its halves, so nothing is lost but resolution. Memory is therefore fixed by `capacity` and the
//! column count (`(capacity + 4 (columns + 1)) x columns x 8` bytes at most), whatever the run's
//! length.
//!
//! What a figure can rely on: every column's minimum and maximum over each bucket (so every
//! spike), the first and the last step of the run, rows in time order. What it cannot: the
//! extremes of a quantity *derived* from several columns are drawn from the kept rows only
//! (`timeseries.csv` has every step).
//!
//! ```
//! use neuroquad_sim::eval::store::Decimator;
//!
//! let mut d = Decimator::new(vec!["t".into(), "x".into()], 64);
//! for k in 0..1000 {
//!     let spike = if k == 377 { 50.0 } else { 0.0 };
//!     d.push(&[k as f64, (k as f64 * 0.01).sin() + spike]);
//! }
//! let data = d.finish();
//! assert!(data.rows() < 1000 && data.stride() > 1);
//! assert!(data.col("x").unwrap().contains(&((3.77f64).sin() + 50.0)));
//! assert_eq!(data.col("t").unwrap().last(), Some(&999.0));
//! ```

use neuroquad_core::telemetry::Signal;

/// Rows kept by default: twice the points a line plot draws.
pub const DEFAULT_CAPACITY: usize = 8192;

/// `v` is a better minimum than `cur` (NaN is never chosen over a number).
fn lower(v: f64, cur: f64) -> bool {
    v < cur || (cur.is_nan() && !v.is_nan())
}

/// `v` is a better maximum than `cur`.
fn higher(v: f64, cur: f64) -> bool {
    v > cur || (cur.is_nan() && !v.is_nan())
}

/// The M4 rows of `m` consecutive row-major rows of `n` columns: indices of the first, the
/// last and each column's first minimum and maximum, sorted and unique.
fn m4(rows: &[f64], n: usize, m: usize) -> Vec<usize> {
    if m == 0 {
        return Vec::new();
    }
    let mut keep = vec![0, m - 1];
    for c in 0..n {
        let (mut lo, mut hi) = (0, 0);
        for i in 1..m {
            let v = rows[i * n + c];
            if lower(v, rows[lo * n + c]) {
                lo = i;
            }
            if higher(v, rows[hi * n + c]) {
                hi = i;
            }
        }
        keep.push(lo);
        keep.push(hi);
    }
    keep.sort_unstable();
    keep.dedup();
    keep
}

/// The bucket being filled: its first row, each column's extreme rows and its latest row.
#[derive(Debug, Clone)]
struct Open {
    /// First step of the bucket.
    start: usize,
    /// Candidate rows (row-major) and their steps.
    pool: Vec<f64>,
    pool_k: Vec<usize>,
    /// Pool index of the first row, and of each column's minimum and maximum.
    first: Option<usize>,
    lo: Vec<usize>,
    hi: Vec<usize>,
    /// The latest row (copied each step; into the pool only when the bucket closes).
    last: Vec<f64>,
    last_k: Option<usize>,
}

impl Open {
    fn new(n: usize, start: usize) -> Open {
        Open {
            start,
            pool: Vec::new(),
            pool_k: Vec::new(),
            first: None,
            lo: vec![0; n],
            hi: vec![0; n],
            last: vec![f64::NAN; n],
            last_k: None,
        }
    }

    fn push_pool(&mut self, k: usize, row: &[f64]) -> usize {
        self.pool.extend_from_slice(row);
        self.pool_k.push(k);
        self.pool_k.len() - 1
    }

    /// Take step `k`'s row (already `n` long) into the bucket.
    fn offer(&mut self, k: usize, row: &[f64]) {
        let n = row.len();
        if self.first.is_none() {
            let i = self.push_pool(k, row);
            self.first = Some(i);
            self.lo.fill(i);
            self.hi.fill(i);
        } else {
            let mut idx = None;
            for (c, &v) in row.iter().enumerate() {
                let (lo, hi) = (self.pool[self.lo[c] * n + c], self.pool[self.hi[c] * n + c]);
                let (new_lo, new_hi) = (lower(v, lo), higher(v, hi));
                if new_lo || new_hi {
                    let i = match idx {
                        Some(i) => i,
                        None => {
                            let i = self.push_pool(k, row);
                            idx = Some(i);
                            i
                        }
                    };
                    if new_lo {
                        self.lo[c] = i;
                    }
                    if new_hi {
                        self.hi[c] = i;
                    }
                }
            }
            // Superseded extremes pile up in a trend (a rising column sets a new maximum every
            // step): keep the pool to the rows still referenced.
            if self.pool_k.len() > 4 * (n + 1) {
                self.compact(n);
            }
        }
        self.last.copy_from_slice(row);
        self.last_k = Some(k);
    }

    fn compact(&mut self, n: usize) {
        let mut used: Vec<usize> = self.first.into_iter().collect();
        used.extend_from_slice(&self.lo);
        used.extend_from_slice(&self.hi);
        used.sort_unstable();
        used.dedup();
        let mut map = vec![usize::MAX; self.pool_k.len()];
        let (mut pool, mut pool_k) = (Vec::with_capacity(used.len() * n), Vec::new());
        for (new, &old) in used.iter().enumerate() {
            map[old] = new;
            pool.extend_from_slice(&self.pool[old * n..(old + 1) * n]);
            pool_k.push(self.pool_k[old]);
        }
        self.first = self.first.map(|i| map[i]);
        self.lo.iter_mut().for_each(|i| *i = map[*i]);
        self.hi.iter_mut().for_each(|i| *i = map[*i]);
        self.pool = pool;
        self.pool_k = pool_k;
    }

    /// The bucket's M4 rows in step order, appended to `rows`/`ks`; the bucket is emptied.
    fn close_into(&mut self, n: usize, rows: &mut Vec<f64>, ks: &mut Vec<usize>) {
        let Some(first) = self.first.take() else {
            return;
        };
        let mut picks: Vec<(usize, Option<usize>)> = vec![(self.pool_k[first], Some(first))];
        for &i in self.lo.iter().chain(&self.hi) {
            picks.push((self.pool_k[i], Some(i)));
        }
        if let Some(k) = self.last_k.take() {
            picks.push((k, None));
        }
        picks.sort_unstable_by_key(|p| p.0);
        picks.dedup_by_key(|p| p.0);
        for (k, i) in picks {
            match i {
                Some(i) => rows.extend_from_slice(&self.pool[i * n..(i + 1) * n]),
                None => rows.extend_from_slice(&self.last),
            }
            ks.push(k);
        }
        self.pool.clear();
        self.pool_k.clear();
    }
}

/// Collects rows, keeping a bounded, extreme-preserving subset (see the module documentation).
#[derive(Debug, Clone)]
pub struct Decimator {
    names: Vec<String>,
    capacity: usize,
    stride: usize,
    seen: usize,
    /// Kept rows of the closed buckets (row-major) and their steps, in step order.
    rows: Vec<f64>,
    ks: Vec<usize>,
    open: Open,
    row: Vec<f64>,
}

impl Decimator {
    /// A store for rows of `names.len()` values, keeping about `capacity` rows (at least enough
    /// for four buckets of distinct extremes).
    pub fn new(names: Vec<String>, capacity: usize) -> Decimator {
        let n = names.len();
        Decimator {
            capacity: capacity.max(4 * (2 * n + 2)),
            stride: 1,
            seen: 0,
            rows: Vec::new(),
            ks: Vec::new(),
            open: Open::new(n, 0),
            row: vec![f64::NAN; n],
            names,
        }
    }

    /// Offer the next step's row (one value per name; missing values read as NaN, extra ones
    /// are ignored).
    pub fn push(&mut self, row: &[f64]) {
        let n = self.names.len();
        let k = self.seen;
        self.seen += 1;
        if k >= self.open.start + self.stride {
            self.open.close_into(n, &mut self.rows, &mut self.ks);
            self.open.start = k;
            if self.ks.len() > self.capacity {
                self.coarsen(k);
            }
        }
        for (j, d) in self.row.iter_mut().enumerate() {
            *d = row.get(j).copied().unwrap_or(f64::NAN);
        }
        let r = std::mem::take(&mut self.row);
        self.open.offer(k, &r);
        self.row = r;
    }

    /// Double the stride until the kept rows fit, reducing each bucket to its M4 rows; `k` is
    /// the step about to be offered (the kept rows of its new bucket go back to the open one).
    fn coarsen(&mut self, k: usize) {
        let n = self.names.len();
        while self.ks.len() > self.capacity {
            self.stride *= 2;
            let (mut rows, mut ks) = (Vec::new(), Vec::new());
            let mut a = 0;
            while a < self.ks.len() {
                let bucket = self.ks[a] / self.stride;
                let b = a + self.ks[a..]
                    .iter()
                    .take_while(|&&k| k / self.stride == bucket)
                    .count();
                for i in m4(&self.rows[a * n..b * n], n, b - a) {
                    rows.extend_from_slice(&self.rows[(a + i) * n..(a + i + 1) * n]);
                    ks.push(self.ks[a + i]);
                }
                a = b;
            }
            self.rows = rows;
            self.ks = ks;
        }
        // The bucket `k` falls in may have started before `k`: its kept rows join the open
        // bucket, whose extremes they are.
        let start = k / self.stride * self.stride;
        let from = self.ks.partition_point(|&kk| kk < start);
        let moved_ks = self.ks.split_off(from);
        let moved = self.rows.split_off(from * n);
        self.open = Open::new(n, start);
        for (i, &kk) in moved_ks.iter().enumerate() {
            self.open.offer(kk, &moved[i * n..(i + 1) * n]);
        }
    }

    /// Rows offered so far.
    pub fn seen(&self) -> usize {
        self.seen
    }

    /// The rows kept, by column.
    pub fn finish(mut self) -> ColumnStore {
        let n = self.names.len();
        self.open.close_into(n, &mut self.rows, &mut self.ks);
        let m = self.ks.len();
        let columns = (0..n)
            .map(|c| (0..m).map(|i| self.rows[i * n + c]).collect())
            .collect();
        ColumnStore {
            names: self.names,
            columns,
            stride: self.stride,
            steps: self.seen,
            signals: Vec::new(),
        }
    }
}

/// The rows a [`Decimator`] kept, by column.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ColumnStore {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    stride: usize,
    steps: usize,
    /// Descriptors of the controller's telemetry columns (figures select them by group).
    signals: Vec<Signal>,
}

impl ColumnStore {
    /// The same store, with the descriptors of its telemetry columns.
    pub fn with_signals(mut self, signals: Vec<Signal>) -> Self {
        self.signals = signals;
        self
    }

    /// Descriptors of the controller's telemetry columns (name, unit, group).
    pub fn signals(&self) -> &[Signal] {
        &self.signals
    }

    /// Column names, in file order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of rows kept.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// A column by name.
    pub fn col(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// True when there is a column called `name`.
    pub fn has(&self, name: &str) -> bool {
        self.names.iter().any(|n| n == name)
    }

    /// Steps per bucket (1: every step was kept).
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Steps recorded (kept or not).
    pub fn steps(&self) -> usize {
        self.steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random sequence in [0, 1) (no test dependency on a generator).
    fn noise(k: usize, c: usize) -> f64 {
        let mut z = (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (c as u64) << 40;
        z = (z ^ (z >> 31)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Three columns: the step, a smooth wave with rare spikes, pure noise.
    fn row(k: usize) -> [f64; 3] {
        let spike = match k % 9973 {
            17 => 40.0,
            4000 => -40.0,
            _ => 0.0,
        };
        [k as f64, (k as f64 * 1e-3).sin() + spike, noise(k, 1)]
    }

    fn fill(n: usize, capacity: usize) -> (ColumnStore, Vec<[f64; 3]>) {
        let names = vec!["k".into(), "wave".into(), "noise".into()];
        let mut d = Decimator::new(names, capacity);
        let all: Vec<[f64; 3]> = (0..n).map(row).collect();
        for r in &all {
            d.push(r);
        }
        (d.finish(), all)
    }

    #[test]
    fn short_runs_are_kept_whole() {
        let (s, all) = fill(100, 128);
        assert_eq!((s.rows(), s.stride(), s.steps()), (100, 1, 100));
        assert_eq!(s.col("wave").unwrap()[99], all[99][1]);
    }

    #[test]
    fn every_bucket_keeps_each_columns_extremes_and_memory_is_bounded() {
        for n in [129, 1000, 4097, 100_003, 300_000] {
            let (s, all) = fill(n, 128);
            // Capacity 128 (above the floor of 4 buckets of 2 x 3 + 2 rows), plus the last
            // bucket's rows.
            assert!(s.rows() <= 128 + 2 * 3 + 2, "{n}: {} rows", s.rows());
            let k = s.col("k").unwrap();
            assert_eq!(k.first(), Some(&0.0), "{n}: the first step");
            assert_eq!(k.last(), Some(&((n - 1) as f64)), "{n}: the last step");
            assert!(k.windows(2).all(|w| w[0] < w[1]), "{n}: rows in step order");
            // Rows are whole: each kept row is the row of its step.
            for (i, &ki) in k.iter().enumerate() {
                let want = all[ki as usize];
                assert_eq!(s.col("wave").unwrap()[i], want[1]);
                assert_eq!(s.col("noise").unwrap()[i], want[2]);
            }
            // Per bucket of the final stride, each column's min and max are among the kept rows.
            let st = s.stride();
            for (c, name) in [(1, "wave"), (2, "noise")] {
                let col = s.col(name).unwrap();
                for b in (0..n).step_by(st) {
                    let seg = &all[b..(b + st).min(n)];
                    let (lo, hi) = seg.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, r| {
                        (a.0.min(r[c]), a.1.max(r[c]))
                    });
                    let kept: Vec<f64> = k
                        .iter()
                        .zip(col)
                        .filter(|(ki, _)| (**ki as usize) / st == b / st)
                        .map(|(_, v)| *v)
                        .collect();
                    assert!(
                        kept.contains(&lo) && kept.contains(&hi),
                        "{n} {name} bucket {b}"
                    );
                }
            }
            if n > 9973 {
                let wave = s.col("wave").unwrap();
                assert!(wave.iter().any(|v| *v > 39.0) && wave.iter().any(|v| *v < -39.0));
            }
        }
    }

    #[test]
    fn nan_and_ragged_rows_do_not_panic() {
        let mut d = Decimator::new(vec!["a".into(), "b".into()], 2);
        for k in 0..200 {
            match k % 3 {
                0 => d.push(&[f64::NAN]),
                1 => d.push(&[1.0, 2.0, 3.0]),
                _ => d.push(&[]),
            }
        }
        let s = d.finish();
        assert!(s.rows() > 0);
        assert!(s.col("a").unwrap().contains(&1.0), "a number wins over NaN");
        assert_eq!(s.col("c"), None);
    }
}
