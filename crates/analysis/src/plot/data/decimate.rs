//! Min/max decimation: long series reduced to what a figure's pixels can
//! show, keeping every visible peak and every gap.

use super::valid;

/// Reduces a series to about `max_points` points while keeping every local
/// extreme that would be visible at that resolution.
///
/// The samples between the first and the last are cut into `(max_points-2)/2`
/// equal index buckets; each bucket contributes its minimum and its maximum
/// (in original order), so peaks, spikes and the global min/max survive —
/// unlike plain striding, which silently drops them. The first and last
/// samples are always kept so the line spans the full time range. A bucket
/// that contains a non-finite sample also emits one `(NaN, NaN)` marker at
/// that position, so gaps in the data stay gaps. The result therefore has at
/// most `max_points` points plus one marker per bucket that holds bad data.
///
/// Series no longer than `max_points` are returned unchanged. If the slices
/// differ in length the extra tail of the longer one is ignored (the figure
/// functions report that case as an error before getting here).
pub fn decimate_min_max(x: &[f64], y: &[f64], max_points: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    let max_points = max_points.max(4);
    if n <= max_points {
        return (x[..n].to_vec(), y[..n].to_vec());
    }
    let inner = (n - 2) as u64;
    let buckets = ((max_points - 2) / 2) as u64;
    let mut ox = Vec::with_capacity(max_points + 16);
    let mut oy = Vec::with_capacity(max_points + 16);
    let mut push = |i: usize| {
        if valid(x[i], y[i]) {
            ox.push(x[i]);
            oy.push(y[i]);
        } else {
            ox.push(f64::NAN);
            oy.push(f64::NAN);
        }
    };
    push(0);
    for b in 0..buckets {
        let start = 1 + (b * inner / buckets) as usize;
        let end = 1 + ((b + 1) * inner / buckets) as usize;
        let mut imin: Option<usize> = None;
        let mut imax: Option<usize> = None;
        let mut igap: Option<usize> = None;
        for i in start..end {
            if valid(x[i], y[i]) {
                if imin.is_none_or(|m| y[i] < y[m]) {
                    imin = Some(i);
                }
                if imax.is_none_or(|m| y[i] > y[m]) {
                    imax = Some(i);
                }
            } else if igap.is_none() {
                igap = Some(i);
            }
        }
        let mut picks = [imin, imax, igap];
        picks.sort_unstable();
        let mut last = None;
        for i in picks.into_iter().flatten() {
            if last != Some(i) {
                push(i);
                last = Some(i);
            }
        }
    }
    push(n - 1);
    (ox, oy)
}

/// Min/max decimation to pixel columns, one sample at a time.
///
/// The x range `[lo, hi]` is cut into `columns` equal columns (a figure's
/// pixel width); each column keeps its lowest and its highest sample in
/// arrival order, so every peak a pixel column could show survives and the
/// polyline spans each column's full vertical extent. The first and last
/// samples of the series are kept too, so the line reaches both ends. A
/// column that saw a non-finite sample also keeps one `(NaN, NaN)` gap
/// marker where it came. Memory stays at the output's size whatever the
/// input's length, so a day-long trace can be plotted while it streams by.
/// Samples are expected in x order (a trace's time); x outside the range
/// lands in the nearest edge column.
#[derive(Debug, Clone)]
pub struct ColumnDecimator {
    lo: f64,
    per_column: f64,
    columns: usize,
    column: Option<usize>,
    seq: u64,
    first: Option<(u64, f64, f64)>,
    last: Option<(u64, f64, f64)>,
    min: Option<(u64, f64, f64)>,
    max: Option<(u64, f64, f64)>,
    gap: Option<u64>,
    out_x: Vec<f64>,
    out_y: Vec<f64>,
}

impl ColumnDecimator {
    /// A decimator over `[lo, hi]` in `columns` columns (at least 1; an
    /// empty or inverted range is one column).
    pub fn new(lo: f64, hi: f64, columns: usize) -> Self {
        let columns = columns.max(1);
        let span = hi - lo;
        let per_column = if span.is_finite() && span > 0.0 {
            span / columns as f64
        } else {
            f64::INFINITY
        };
        Self {
            lo: if lo.is_finite() { lo } else { 0.0 },
            per_column,
            columns,
            column: None,
            seq: 0,
            first: None,
            last: None,
            min: None,
            max: None,
            gap: None,
            out_x: Vec::with_capacity(2 * columns + 4),
            out_y: Vec::with_capacity(2 * columns + 4),
        }
    }

    fn column_of(&self, x: f64) -> usize {
        let c = ((x - self.lo) / self.per_column).floor();
        if c.is_nan() || c < 0.0 {
            0
        } else {
            (c as usize).min(self.columns - 1)
        }
    }

    /// Adds the next sample.
    pub fn push(&mut self, x: f64, y: f64) {
        let seq = self.seq;
        self.seq += 1;
        if !valid(x, y) {
            if x.is_finite() {
                self.enter(self.column_of(x));
            }
            self.gap.get_or_insert(seq);
            return;
        }
        self.enter(self.column_of(x));
        let p = (seq, x, y);
        if self.first.is_none() {
            self.first = Some(p);
        }
        self.last = Some(p);
        if self.min.is_none_or(|m| y < m.2) {
            self.min = Some(p);
        }
        if self.max.is_none_or(|m| y > m.2) {
            self.max = Some(p);
        }
    }

    /// Moves to column `c`, writing out the one before when it differs.
    fn enter(&mut self, c: usize) {
        if self.column != Some(c) {
            self.flush(false);
            self.column = Some(c);
        }
    }

    fn flush(&mut self, end: bool) {
        // The series' very first sample and its very last one are kept.
        let keep_first = self.out_x.is_empty();
        // At most five picks, on the stack: a column is written out once
        // per pixel per curve, so a heap list here was a malloc each time.
        let gap = self.gap.map(|g| (g, f64::NAN, f64::NAN));
        let candidates = [
            self.first.filter(|_| keep_first),
            self.min,
            self.max,
            self.last.filter(|_| end),
            gap,
        ];
        let mut picks = [(0u64, 0.0, 0.0); 5];
        let mut n = 0;
        for p in candidates.into_iter().flatten() {
            picks[n] = p;
            n += 1;
        }
        let picks = &mut picks[..n];
        // Stable, so of two picks of one sample the first listed stays.
        picks.sort_by_key(|p| p.0);
        let mut last_seq = None;
        for &(seq, x, y) in picks.iter() {
            if last_seq != Some(seq) {
                self.out_x.push(x);
                self.out_y.push(y);
                last_seq = Some(seq);
            }
        }
        self.first = None;
        self.last = None;
        self.min = None;
        self.max = None;
        self.gap = None;
    }

    /// The decimated series.
    pub fn finish(mut self) -> (Vec<f64>, Vec<f64>) {
        self.flush(true);
        (self.out_x, self.out_y)
    }
}

/// [`ColumnDecimator`] over a whole series: `columns` pixel columns over
/// the finite x range of the data (or `[lo, hi]` when given). Series of at
/// most `2 × columns` points, and series whose x is not in order (an XY
/// figure), are returned unchanged or by index buckets
/// ([`decimate_min_max`]) respectively.
pub fn decimate_to_columns(
    x: &[f64],
    y: &[f64],
    range: Option<(f64, f64)>,
    columns: usize,
) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    let columns = columns.max(2);
    if n <= 2 * columns {
        return (x[..n].to_vec(), y[..n].to_vec());
    }
    let finite = || x[..n].iter().copied().filter(|v| v.is_finite());
    if !finite().zip(finite().skip(1)).all(|(a, b)| a <= b) {
        return decimate_min_max(x, y, 2 * columns + 2);
    }
    let (lo, hi) = range.unwrap_or_else(|| {
        (
            finite().next().unwrap_or(0.0),
            finite().next_back().unwrap_or(0.0),
        )
    });
    let mut d = ColumnDecimator::new(lo, hi, columns);
    for i in 0..n {
        d.push(x[i], y[i]);
    }
    d.finish()
}

/// Replaces points that lie outside `[lo, hi]` in x by gap markers, keeping
/// the direct neighbours of in-range points so lines still reach the frame.
///
/// Done before decimation so that zooming into a window of a long run keeps
/// the full resolution inside the window.
pub(crate) fn mask_x(x: &[f64], y: &[f64], lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    let inside = |i: usize| x[i] >= lo && x[i] <= hi;
    let mut ox = Vec::with_capacity(n);
    let mut oy = Vec::with_capacity(n);
    let mut gap_open = false;
    for i in 0..n {
        let keep = inside(i) || (i > 0 && inside(i - 1)) || (i + 1 < n && inside(i + 1));
        if keep {
            ox.push(x[i]);
            oy.push(y[i]);
            gap_open = false;
        } else if !gap_open {
            ox.push(f64::NAN);
            oy.push(f64::NAN);
            gap_open = true;
        }
    }
    (ox, oy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_extremes_and_bounds_size() {
        let n = 100_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (t * 3.0).sin()).collect();
        y[12_345] = 7.5;
        y[77_777] = -9.25;
        let (dx, dy) = decimate_min_max(&x, &y, 1000);
        assert!(dx.len() <= 1000, "len {}", dx.len());
        assert_eq!(dx.len(), dy.len());
        assert!(dy.contains(&7.5));
        assert!(dy.contains(&-9.25));
        assert_eq!(dx.first(), Some(&0.0));
        assert_eq!(dx.last(), x.last());
        assert!(dx.windows(2).all(|w| w[0] <= w[1]), "order preserved");
    }

    #[test]
    fn decimation_keeps_gaps() {
        let n = 10_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut y = vec![1.0; n];
        y[5000] = f64::NAN;
        let (dx, dy) = decimate_min_max(&x, &y, 100);
        let gaps = dy.iter().filter(|v| v.is_nan()).count();
        assert_eq!(gaps, 1);
        assert_eq!(dx.len(), dy.len());
    }

    #[test]
    fn columns_keep_every_columns_extremes() {
        // A day at 1 ms would be 86.4 M samples; 200 000 show the rule.
        let n = 200_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (t * 0.7).sin()).collect();
        y[54_321] = 11.0;
        y[54_322] = -11.0;
        y[199_000] = 5.0;
        let columns = 500;
        let (dx, dy) = decimate_to_columns(&x, &y, None, columns);
        assert!(dx.len() <= 2 * columns + 2, "len {}", dx.len());
        assert_eq!(dx.first(), Some(&0.0));
        assert_eq!(dx.last(), x.last());
        assert!(dx.windows(2).all(|w| w[0] <= w[1]), "order preserved");
        for v in [11.0, -11.0, 5.0] {
            let i = dy.iter().position(|&d| d == v).expect("peak kept");
            let k = y.iter().position(|&d| d == v).expect("in input");
            assert_eq!(dx[i], x[k], "peak keeps its time");
        }
        // Every column's min and max are in the output.
        let per = (x[n - 1] - x[0]) / columns as f64;
        for c in 0..columns {
            let inside = |t: f64| ((t / per).floor() as usize).min(columns - 1) == c;
            let want = x
                .iter()
                .zip(&y)
                .filter(|(t, _)| inside(**t))
                .map(|(_, v)| *v)
                .fold(f64::NEG_INFINITY, f64::max);
            let got = dx
                .iter()
                .zip(&dy)
                .filter(|(t, _)| inside(**t))
                .map(|(_, v)| *v)
                .fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(got, want, "column {c}");
        }
    }

    #[test]
    fn columns_stream_as_they_slice_and_keep_gaps() {
        let n = 50_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (t * 1.3).cos()).collect();
        y[20_000] = f64::NAN;
        y[20_001] = f64::INFINITY;
        let (sx, sy) = decimate_to_columns(&x, &y, Some((0.0, x[n - 1])), 300);
        let mut d = ColumnDecimator::new(0.0, x[n - 1], 300);
        for (a, b) in x.iter().zip(&y) {
            d.push(*a, *b);
        }
        let (tx, ty) = d.finish();
        assert_eq!(sx.len(), tx.len());
        assert!(sx.iter().zip(&tx).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(sy.iter().zip(&ty).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(sy.iter().filter(|v| v.is_nan()).count(), 1, "one gap");
        // Unordered x (an XY figure) falls back to index buckets: at most
        // 2 × 300 + 2 points and the one gap marker.
        let rev: Vec<f64> = x.iter().rev().copied().collect();
        let (rx, _) = decimate_to_columns(&rev, &y, None, 300);
        assert!(rx.len() <= 603 && rx.len() > 300, "{}", rx.len());
    }

    #[test]
    fn short_series_untouched() {
        let (x, y) = decimate_min_max(&[1.0, 2.0], &[3.0, 4.0, 5.0], 10);
        assert_eq!(x, vec![1.0, 2.0]);
        assert_eq!(y, vec![3.0, 4.0]);
    }
}
