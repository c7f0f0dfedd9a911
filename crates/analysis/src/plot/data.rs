//! Data preparation shared by all figures: validity, decimation, clipping,
//! axis ranges and tick placement. Kept free of plotters types so it can be
//! unit-tested on plain numbers.

/// A point is drawable only when both coordinates are finite.
pub(crate) fn valid(x: f64, y: f64) -> bool {
    x.is_finite() && y.is_finite()
}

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
        let mut picks: Vec<(u64, f64, f64)> = Vec::with_capacity(5);
        if keep_first {
            picks.extend(self.first);
        }
        picks.extend(self.min);
        picks.extend(self.max);
        if end {
            picks.extend(self.last);
        }
        if let Some(g) = self.gap {
            picks.push((g, f64::NAN, f64::NAN));
        }
        picks.sort_by_key(|p| p.0);
        picks.dedup_by_key(|p| p.0);
        for (_, x, y) in picks {
            self.out_x.push(x);
            self.out_y.push(y);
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

/// Axis-aligned rectangle in data space.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rect {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

impl Rect {
    fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
}

/// Liang–Barsky clipping of the segment `p`–`q` to `r`. Endpoints that need
/// no clipping are returned bit-identical so callers can test for them.
fn clip_segment(p: (f64, f64), q: (f64, f64), r: &Rect) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let mut t0 = 0.0_f64;
    let mut t1 = 1.0_f64;
    for (den, num) in [
        (-dx, p.0 - r.x0),
        (dx, r.x1 - p.0),
        (-dy, p.1 - r.y0),
        (dy, r.y1 - p.1),
    ] {
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                if t > t1 {
                    return None;
                }
                t0 = t0.max(t);
            } else {
                if t < t0 {
                    return None;
                }
                t1 = t1.min(t);
            }
        }
    }
    let a = if t0 > 0.0 {
        (p.0 + t0 * dx, p.1 + t0 * dy)
    } else {
        p
    };
    let b = if t1 < 1.0 {
        (p.0 + t1 * dx, p.1 + t1 * dy)
    } else {
        q
    };
    Some((a, b))
}

/// Splits a series at invalid points and clips it to `r`.
///
/// The SVG backend has no clip path, so anything outside the plot rectangle
/// (a fixed `y_range`, a zoomed `x_range`) must be cut here or it would be
/// drawn over the neighbouring panel. Runs of a single point are kept: they
/// are drawn as dots so isolated samples between gaps do not vanish.
pub(crate) fn clip_runs(x: &[f64], y: &[f64], r: &Rect) -> Vec<Vec<(f64, f64)>> {
    let n = x.len().min(y.len());
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut i = 0;
    while i < n {
        if !valid(x[i], y[i]) {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && valid(x[i], y[i]) {
            i += 1;
        }
        if i - start == 1 {
            let p = (x[start], y[start]);
            if r.contains(p) {
                runs.push(vec![p]);
            }
            continue;
        }
        let mut cur: Vec<(f64, f64)> = Vec::new();
        for j in start + 1..i {
            let (q, p) = ((x[j - 1], y[j - 1]), (x[j], y[j]));
            match clip_segment(q, p, r) {
                None => flush(&mut runs, &mut cur),
                Some((a, b)) => {
                    if cur.last() != Some(&a) {
                        flush(&mut runs, &mut cur);
                        cur.push(a);
                    }
                    cur.push(b);
                    if b != p {
                        flush(&mut runs, &mut cur);
                    }
                }
            }
        }
        flush(&mut runs, &mut cur);
    }
    runs
}

fn flush(runs: &mut Vec<Vec<(f64, f64)>>, cur: &mut Vec<(f64, f64)>) {
    if !cur.is_empty() {
        runs.push(std::mem::take(cur));
    }
}

/// Min and max of the finite values of an iterator, if any.
pub(crate) fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Widens a data extent so lines do not sit on the frame: by `frac` of the
/// span on each side, or — for a constant signal, whose span is zero — by
/// 5 % of its value (±1 around zero) so it is drawn mid-panel with ticks.
pub(crate) fn pad_range(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span <= scale * 1e-12 || span == 0.0 {
        let mid = 0.5 * (lo + hi);
        let pad = if mid == 0.0 { 1.0 } else { 0.05 * mid.abs() };
        (mid - pad, mid + pad)
    } else {
        (lo - frac * span, hi + frac * span)
    }
}

/// Tick positions of one axis and how to print them.
#[derive(Debug, Clone)]
pub(crate) struct Ticks {
    /// Labelled ticks, drawn with the stronger grid line.
    pub major: Vec<f64>,
    /// Unlabelled subdivisions, drawn with a faint grid line.
    pub minor: Vec<f64>,
    /// Formatter matching the tick spacing.
    pub format: TickFormat,
}

impl Ticks {
    /// Printed labels of the major ticks (used to size the label area).
    pub fn labels(&self) -> Vec<String> {
        self.major.iter().map(|v| self.format.fmt(*v)).collect()
    }
}

/// How tick values are turned into text.
#[derive(Debug, Clone, Copy)]
pub(crate) enum TickFormat {
    /// Fixed-point with this many decimals.
    Fixed(usize),
    /// Scientific (`3.5e7`) with this many mantissa decimals.
    Sci(usize),
    /// Axis holds log10 of the value; print the value itself.
    Log10,
}

impl TickFormat {
    /// Text of one tick.
    pub fn fmt(&self, v: f64) -> String {
        match *self {
            TickFormat::Fixed(d) => {
                let s = format!("{v:.d$}");
                // Avoid "-0" / "-0.0" for values that are zero up to rounding.
                if s.trim_start_matches('-')
                    .chars()
                    .all(|c| c == '0' || c == '.')
                {
                    s.trim_start_matches('-').to_string()
                } else {
                    s
                }
            }
            TickFormat::Sci(_) if v == 0.0 => "0".to_string(),
            TickFormat::Sci(d) => format!("{v:.d$e}"),
            TickFormat::Log10 => {
                let k = v.round() as i32;
                if (-3..=4).contains(&k) {
                    let d = (-k).max(0) as usize;
                    format!("{:.d$}", 10f64.powi(k))
                } else {
                    format!("1e{k}")
                }
            }
        }
    }

    /// Shortest fixed or scientific format that prints every tick distinctly.
    fn for_ticks(major: &[f64], step: f64) -> Self {
        let maxabs = major.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let tol = step.abs() * 1e-3;
        let round_trips = |f: TickFormat| {
            major.iter().all(|&v| {
                f.fmt(v)
                    .parse::<f64>()
                    .map(|p| (p - v).abs() <= tol)
                    .unwrap_or(false)
            })
        };
        let sci = maxabs >= 1e6 || (maxabs > 0.0 && maxabs < 1e-3);
        if sci {
            (0..=8)
                .map(TickFormat::Sci)
                .find(|f| round_trips(*f))
                .unwrap_or(TickFormat::Sci(3))
        } else {
            (0..=10)
                .map(TickFormat::Fixed)
                .find(|f| round_trips(*f))
                .unwrap_or(TickFormat::Fixed(4))
        }
    }
}

/// Multiples of `step` inside `[lo, hi]`, snapped so values that are zero up
/// to rounding print as zero. Bounded so absurd inputs cannot loop forever.
fn multiples(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let mut out = Vec::new();
    if !step.is_finite() || step <= 0.0 || !lo.is_finite() || !hi.is_finite() {
        return out;
    }
    let first = (lo / step - 1e-9).ceil();
    for k in 0..1000 {
        let v = (first + k as f64) * step;
        if v > hi + step * 1e-9 {
            break;
        }
        out.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
    }
    out
}

/// "Nice" ticks (1, 2, 5 × 10^k) with at most `target + 1` labels.
pub(crate) fn linear_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let target = target.max(2) as f64;
    let span = hi - lo;
    if !span.is_finite() || span <= 0.0 {
        return Ticks {
            major: vec![],
            minor: vec![],
            format: TickFormat::Fixed(0),
        };
    }
    // 1-2-5 steps only (no 2.5): time axes then read 0, 5, 10 rather than
    // 0.0, 2.5, 5.0. One label more than asked is allowed so a 0…1.1 range
    // gets 0.2 steps instead of 0.5.
    let raw = span / (target + 1.0);
    let mag = 10f64.powf(raw.log10().floor());
    let m = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .find(|m| m * mag >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0);
    let step = m * mag;
    let major = multiples(lo, hi, step);
    // One faint line between labelled ones: helps reading values off the
    // plot without turning it into graph paper.
    let minor = minor_between(lo, hi, step / 2.0, &major, step);
    let format = TickFormat::for_ticks(&major, step);
    Ticks {
        major,
        minor,
        format,
    }
}

fn minor_between(lo: f64, hi: f64, step: f64, major: &[f64], major_step: f64) -> Vec<f64> {
    multiples(lo, hi, step)
        .into_iter()
        .filter(|v| major.iter().all(|m| (m - v).abs() > major_step * 1e-6))
        .collect()
}

/// Ticks for an angle axis: multiples of 15°, 45°, 90°… so −180° is always
/// labelled when it is in range, as a phase-margin reading needs.
pub(crate) fn degree_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let span = hi - lo;
    let target = target.max(2) as f64;
    let step = [5.0, 10.0, 15.0, 30.0, 45.0, 90.0, 180.0, 360.0, 720.0]
        .into_iter()
        .find(|s| span / s <= target)
        .unwrap_or_else(|| 360.0 * (span / target / 360.0).ceil().max(1.0));
    if !span.is_finite() || span <= 0.0 {
        return linear_ticks(lo, hi, target as usize);
    }
    let major = multiples(lo, hi, step);
    let minor = if step >= 45.0 {
        minor_between(lo, hi, step / 3.0, &major, step)
    } else {
        Vec::new()
    };
    Ticks {
        format: TickFormat::for_ticks(&major, step),
        major,
        minor,
    }
}

/// Decade ticks for an axis that holds log10 of the value, with faint lines
/// at 2…9 × 10^k as on log paper.
pub(crate) fn log_ticks(lo: f64, hi: f64) -> Ticks {
    let mut major = multiples(lo, hi, 1.0);
    // Thin the labels on very wide ranges so they do not collide.
    let every = major.len().div_ceil(10).max(1);
    if every > 1 {
        major.retain(|v| (v.round() as i64).rem_euclid(every as i64) == 0);
    }
    let mut minor = Vec::new();
    if every == 1 && lo.is_finite() && hi.is_finite() {
        let (a, b) = (lo.floor() as i64, hi.ceil() as i64);
        for d in a..=b.min(a + 40) {
            for k in 2..=9 {
                let v = d as f64 + (k as f64).log10();
                if v >= lo && v <= hi {
                    minor.push(v);
                }
            }
        }
    }
    Ticks {
        major,
        minor,
        format: TickFormat::Log10,
    }
}

/// Rough rendered width of `s` in pixels at font size `px` (DejaVu/Liberation
/// Sans metrics). The SVG backend cannot measure text, and plotters' own
/// estimate is too narrow, so layout uses this to keep labels apart.
pub(crate) fn text_width(s: &str, px: f64) -> f64 {
    s.chars()
        .map(|c| match c {
            'i' | 'j' | 'l' | '.' | ',' | ':' | ';' | '\'' | '|' | '!' | ' ' => 0.32,
            '(' | ')' | '[' | ']' | 'f' | 't' | 'r' | '-' | '/' => 0.4,
            'm' | 'w' | 'M' | 'W' | '%' | '@' => 0.9,
            c if c.is_ascii_uppercase() => 0.7,
            c if c.is_ascii_digit() => 0.64,
            _ => 0.6,
        })
        .sum::<f64>()
        * px
}

/// [`text_width`] for bold text, which DejaVu/Liberation set about 12 % wider.
pub(crate) fn text_width_bold(s: &str, px: f64) -> f64 {
    text_width(s, px) * 1.12
}

/// Number with `sig` significant digits, for frequencies in the margin box.
pub(crate) fn fmt_sig(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{:.*e}", sig.saturating_sub(1), v);
    }
    let d = (sig as i32 - 1 - mag).max(0) as usize;
    format!("{v:.d$}")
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

    #[test]
    fn clipping_cuts_at_frame() {
        let r = Rect {
            x0: 0.0,
            x1: 10.0,
            y0: -1.0,
            y1: 1.0,
        };
        let x = [0.0, 5.0, 10.0];
        let y = [0.0, 3.0, 0.0];
        let runs = clip_runs(&x, &y, &r);
        assert_eq!(runs.len(), 2);
        for run in &runs {
            for &(px, py) in run {
                assert!((0.0..=10.0).contains(&px) && (-1.0..=1.0).contains(&py));
            }
        }
    }

    #[test]
    fn isolated_points_survive() {
        let r = Rect {
            x0: 0.0,
            x1: 10.0,
            y0: -1.0,
            y1: 1.0,
        };
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [0.5, f64::NAN, 0.2, f64::NAN, 0.1];
        let runs = clip_runs(&x, &y, &r);
        assert_eq!(
            runs,
            vec![vec![(1.0, 0.5)], vec![(3.0, 0.2)], vec![(5.0, 0.1)]]
        );
    }

    #[test]
    fn ticks_are_nice_and_print_cleanly() {
        let t = linear_ticks(-0.05, 1.05, 5);
        assert_eq!(t.labels(), vec!["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let t = linear_ticks(0.0, 600.0, 8);
        assert_eq!(
            t.labels(),
            vec!["0", "100", "200", "300", "400", "500", "600"]
        );
        let t = linear_ticks(0.0, 3.5e7, 4);
        assert_eq!(t.labels()[0], "0");
        assert_eq!(t.labels()[1], "1e7");
        let t = degree_ticks(-200.0, 0.0, 6);
        assert!(t.major.contains(&-180.0));
        let t = log_ticks(-1.0, 2.0);
        assert_eq!(t.labels(), vec!["0.1", "1", "10", "100"]);
    }

    #[test]
    fn constant_range_is_padded() {
        assert_eq!(pad_range(0.0, 0.0, 0.05), (-1.0, 1.0));
        let (lo, hi) = pad_range(200.0, 200.0, 0.05);
        assert!((lo - 190.0).abs() < 1e-9 && (hi - 210.0).abs() < 1e-9);
    }

    #[test]
    fn significant_digits() {
        assert_eq!(fmt_sig(4.5678, 3), "4.57");
        assert_eq!(fmt_sig(123.4, 3), "123");
        assert_eq!(fmt_sig(0.01234, 3), "0.0123");
    }
}
