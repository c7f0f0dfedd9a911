//! Clipping of series to a plot rectangle (the SVG backend has no clip path).

use super::valid;

/// Axis-aligned rectangle in data space.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rect {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

impl Rect {
    pub(crate) fn contains(&self, (x, y): (f64, f64)) -> bool {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
