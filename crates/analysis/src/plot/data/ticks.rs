//! Tick placement and tick label formatting.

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
    fn significant_digits() {
        assert_eq!(fmt_sig(4.5678, 3), "4.57");
        assert_eq!(fmt_sig(123.4, 3), "123");
        assert_eq!(fmt_sig(0.01234, 3), "0.0123");
    }
}
