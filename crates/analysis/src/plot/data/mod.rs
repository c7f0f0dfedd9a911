//! Data preparation shared by all figures: validity, decimation, clipping,
//! axis ranges and tick placement. Kept free of plotters types so it can be
//! unit-tested on plain numbers.

mod clip;
mod decimate;
mod ticks;

pub(crate) use clip::{clip_runs, Rect};
pub(crate) use decimate::mask_x;
pub use decimate::{decimate_min_max, decimate_to_columns, ColumnDecimator};
pub(crate) use ticks::{degree_ticks, fmt_sig, linear_ticks, log_ticks, Ticks};

/// A point is drawable only when both coordinates are finite.
pub(crate) fn valid(x: f64, y: f64) -> bool {
    x.is_finite() && y.is_finite()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_range_is_padded() {
        assert_eq!(pad_range(0.0, 0.0, 0.05), (-1.0, 1.0));
        let (lo, hi) = pad_range(200.0, 200.0, 0.05);
        assert!((lo - 190.0).abs() < 1e-9 && (hi - 210.0).abs() < 1e-9);
    }
}
