//! The safe stop's stroke profile: at the safe-stroke rate, easing out
//! onto the safe stroke at a constant deceleration.

use super::GuardParams;

/// The safe stop's stroke deceleration (1/s²): the rate falls from
/// `safe_stroke_rate_per_s` to zero over `safe_stroke_ease_s`.
fn safe_stop_decel(p: &GuardParams) -> f64 {
    if p.safe_stroke_ease_s > 0.0 {
        p.safe_stroke_rate_per_s / p.safe_stroke_ease_s
    } else {
        f64::INFINITY
    }
}

/// How far the safe stop moves the stroke in `dt` when it is `remaining`
/// from the safe stroke: at the safe-stroke rate, and within the last
/// `rate × ease / 2` at the rate that stops it exactly there at the stop's
/// deceleration (`sqrt(2 a remaining)`); the last small step lands on it.
pub fn safe_stop_step(p: &GuardParams, remaining: f64, dt: f64) -> f64 {
    // (NaN counts as nothing to move.)
    if remaining.is_nan() || dt.is_nan() || remaining <= 0.0 || dt <= 0.0 {
        return 0.0;
    }
    let a = safe_stop_decel(p);
    let ramp = p.safe_stroke_rate_per_s * dt;
    if !a.is_finite() {
        ramp.min(remaining)
    } else if remaining <= 2.0 * a * dt * dt {
        remaining
    } else {
        ramp.min((2.0 * a * remaining).sqrt() * dt).min(remaining)
    }
}

/// The stroke the safe stop has reached `elapsed_s` after it started at
/// `from` (the continuous profile [`safe_stop_step`] follows tick by tick).
pub fn safe_stop_stroke(p: &GuardParams, from: f64, elapsed_s: f64) -> f64 {
    let rem0 = (from - p.safe_stroke).abs();
    let t = elapsed_s.max(0.0);
    let a = safe_stop_decel(p);
    let rate = p.safe_stroke_rate_per_s;
    // Where the ease starts (remaining stroke) and when.
    let eased = if a.is_finite() {
        rate * rate / (2.0 * a)
    } else {
        0.0
    };
    let t1 = ((rem0 - eased) / rate).max(0.0);
    let rem = if t <= t1 {
        rem0 - rate * t
    } else if a.is_finite() {
        let root = rem0.min(eased).sqrt() - (a / 2.0).sqrt() * (t - t1);
        root.max(0.0).powi(2)
    } else {
        0.0
    };
    p.safe_stroke + (from - p.safe_stroke).signum() * rem.max(0.0)
}
