//! The thesis's published closed-loop figures (config/thesis_reference.yaml)
//! and its notation for complex numbers, read and written.

use anyhow::Result;
use nalgebra::Complex;
use serde::Deserialize;

/// One gain region's closed-loop step as the thesis publishes it.
#[derive(Debug, Deserialize)]
pub(crate) struct ThesisStep {
    pub(crate) region: String,
    pub(crate) overshoot_percent: f64,
    pub(crate) settling_time_2pct_s: f64,
    pub(crate) poles: Vec<String>,
    pub(crate) zeros: Vec<String>,
}

/// config/thesis_reference.yaml: the thesis's closed-loop figures.
#[derive(Debug, Deserialize)]
pub(crate) struct Reference {
    pub(crate) closed_loop_step: Vec<ThesisStep>,
}

/// A complex number as `re ± im i`, the thesis's notation.
pub(crate) fn fmt_c(c: &Complex<f64>) -> String {
    if c.im.abs() < 1e-9 {
        format!("{:.4}", c.re)
    } else {
        format!("{:.4}{:+.4}i", c.re, c.im)
    }
}

/// The thesis's notation back: `-1.2173+2.6975i`, `-19.1383`.
pub(crate) fn parse_c(s: &str) -> Result<Complex<f64>> {
    let t = s.trim().replace(' ', "");
    let bad = || anyhow::anyhow!("{s:?} is not a complex number like -1.2+3.4i");
    let Some(body) = t.strip_suffix('i') else {
        return Ok(Complex::new(t.parse().map_err(|_| bad())?, 0.0));
    };
    // The sign that separates the imaginary part: the last + or − not at the start.
    let k = body
        .char_indices()
        .skip(1)
        .filter(|&(i, ch)| (ch == '+' || ch == '-') && !body[..i].ends_with(['e', 'E']))
        .map(|(i, _)| i)
        .last()
        .ok_or_else(bad)?;
    Ok(Complex::new(
        body[..k].parse().map_err(|_| bad())?,
        body[k..].parse().map_err(|_| bad())?,
    ))
}

pub(crate) fn parse_all(v: &[String]) -> Result<Vec<Complex<f64>>> {
    v.iter().map(|s| parse_c(s)).collect()
}

/// Largest distance from each of `a` to the nearest of `b`.
pub(crate) fn max_distance(a: &[Complex<f64>], b: &[Complex<f64>]) -> f64 {
    a.iter()
        .map(|x| {
            b.iter()
                .map(|y| (x - y).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn complex_numbers_in_the_thesis_notation_parse() {
        assert_eq!(parse_c("-19.1383").ok(), Some(Complex::new(-19.1383, 0.0)));
        assert_eq!(
            parse_c("-1.2173+2.6975i").ok(),
            Some(Complex::new(-1.2173, 2.6975))
        );
        assert_eq!(
            parse_c("-1.5376-3.2731i").ok(),
            Some(Complex::new(-1.5376, -3.2731))
        );
        assert_eq!(parse_c("1e-3-2E+1i").ok(), Some(Complex::new(1e-3, -20.0)));
        assert!(parse_c("-1.2+i").is_err());
        assert!(parse_c("x").is_err());
    }
}
