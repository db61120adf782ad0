//! The data side of drawing: which samples are plottable, axis ranges, decimation (min and
//! max per bucket, so every spike and the exact envelope survive), bar labels and strip jitter.

/// Most points a line is drawn with; beyond this it is decimated (min and max per bucket, so
/// this many points is about 2000 buckets: more than the pixel columns of a panel).
pub(super) const MAX_LINE_POINTS: usize = 4000;
/// Most points of each 3-D path (per bucket: min and max of each of x, y, z).
pub(super) const MAX_PATH_POINTS: usize = 6000;
/// Values beyond this magnitude are treated like NaN: they come from diverged runs, cannot be
/// drawn meaningfully, and would overflow the axis-range arithmetic.
pub(super) const MAX_MAGNITUDE: f64 = 1e100;

pub(super) fn plottable(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_MAGNITUDE
}

/// Smallest and largest plottable value, if any.
pub(super) fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| plottable(*v))
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// An axis range from a data range: widened by `margin` (a fraction of the span) on both
/// sides; a missing range becomes 0..1 and a zero-width one is padded, since plotters needs a
/// non-empty span to place ticks.
pub(super) fn padded(range: Option<(f64, f64)>, margin: f64) -> (f64, f64) {
    let Some((lo, hi)) = range else {
        return (0.0, 1.0);
    };
    let span = hi - lo;
    // A span below ~1e-9 of the magnitude would leave ticks closer than f64 can tell apart.
    let scale = lo.abs().max(hi.abs());
    if span <= scale * 1e-9 || span <= f64::MIN_POSITIVE {
        let pad = if scale > 0.0 { scale * 0.1 } else { 1.0 };
        let mid = 0.5 * (lo + hi);
        return (mid - pad, mid + pad);
    }
    (lo - margin * span, hi + margin * span)
}

/// Widen each axis range to at least a quarter of the widest one, about its centre, so a path
/// that is flat in one axis (a circle at constant altitude) is drawn flat instead of having
/// millimetre wiggles blown up to the full height of the box.
pub(super) fn widen_to_common_scale(r: [(f64, f64); 3]) -> ((f64, f64), (f64, f64), (f64, f64)) {
    let widest = r.iter().map(|(lo, hi)| hi - lo).fold(0.0, f64::max);
    let w = |(lo, hi): (f64, f64)| {
        let min_span = 0.25 * widest;
        if hi - lo >= min_span {
            (lo, hi)
        } else {
            let mid = 0.5 * (lo + hi);
            (mid - 0.5 * min_span, mid + 0.5 * min_span)
        }
    };
    (w(r[0]), w(r[1]), w(r[2]))
}

/// Indices of the samples to draw from `n` samples.
///
/// Samples where `valid` is false are dropped. If at most `max_points` remain, all are kept.
/// Otherwise the index range is cut into buckets of equal length and, per bucket and per `key`,
/// the samples with the smallest and the largest key are kept, plus the first and last valid
/// samples; the result is in index order, so a line through it follows the original path and
/// reaches every extreme (the global min and max of each key in particular).
pub(super) fn keep_indices(
    n: usize,
    valid: impl Fn(usize) -> bool,
    keys: &[&dyn Fn(usize) -> f64],
    max_points: usize,
) -> Vec<usize> {
    let valid_idx: Vec<usize> = (0..n).filter(|&i| valid(i)).collect();
    if valid_idx.len() <= max_points || keys.is_empty() {
        return valid_idx;
    }
    let buckets = (max_points / (2 * keys.len())).max(1);
    let bucket_len = n.div_ceil(buckets).max(1);
    let mut keep = Vec::with_capacity(2 * keys.len() * buckets + 2);
    if let (Some(&first), Some(&last)) = (valid_idx.first(), valid_idx.last()) {
        keep.push(first);
        keep.push(last);
    }
    let mut start = 0;
    while start < n {
        let end = (start + bucket_len).min(n);
        for key in keys {
            let mut lo: Option<(usize, f64)> = None;
            let mut hi: Option<(usize, f64)> = None;
            for i in (start..end).filter(|&i| valid(i)) {
                let v = key(i);
                if lo.is_none_or(|(_, l)| v < l) {
                    lo = Some((i, v));
                }
                if hi.is_none_or(|(_, h)| v > h) {
                    hi = Some((i, v));
                }
            }
            keep.extend(lo.map(|(i, _)| i));
            keep.extend(hi.map(|(i, _)| i));
        }
        start = end;
    }
    keep.sort_unstable();
    keep.dedup();
    keep
}

/// The points of a line to draw: plottable `(x, y)` pairs, min/max-decimated to at most
/// `max_points` (see [`keep_indices`]). Extra samples of the longer slice are ignored.
pub(super) fn decimate_xy(x: &[f64], y: &[f64], max_points: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    let valid = |i: usize| plottable(x[i]) && plottable(y[i]);
    let key_y = |i: usize| y[i];
    keep_indices(n, valid, &[&key_y], max_points)
        .into_iter()
        .map(|i| (x[i], y[i]))
        .collect()
}

/// The points of a 3-D path to draw, decimated on the extremes of each coordinate.
pub(super) fn decimate_3d(p: &[[f64; 3]], max_points: usize) -> Vec<[f64; 3]> {
    let valid = |i: usize| p[i].iter().all(|v| plottable(*v));
    let kx = |i: usize| p[i][0];
    let ky = |i: usize| p[i][1];
    let kz = |i: usize| p[i][2];
    keep_indices(p.len(), valid, &[&kx, &ky, &kz], max_points)
        .into_iter()
        .map(|i| p[i])
        .collect()
}

/// A value for a bar label: at most four significant digits, scientific when very large or
/// small.
pub(super) fn fmt_value(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".to_string();
    }
    let a = v.abs();
    if a == 0.0 {
        "0".to_string()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.decimals$}");
        // "0.2000" reads as false precision next to "0.1234"; drop trailing zeros.
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

/// Deterministic horizontal offsets in [-0.5, 0.5) for strip points (golden-ratio sequence),
/// so overlapping samples spread out without any randomness in the output.
pub(super) fn jitter(i: usize) -> f64 {
    ((i as f64) * 0.618_033_988_749_895).fract() - 0.5
}
