//! What is read off a loop: step metrics, unwrapped phase, gain and phase
//! margins, and the frequency grid they are read on.

use nalgebra::Complex;
use serde::Serialize;

/// Overshoot (percent) and 2 % settling time of a step response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepMetrics {
    /// Peak above the final value, percent of it.
    pub overshoot_percent: f64,
    /// Last time outside ±2 % of the final value.
    pub settling_time_2pct_s: f64,
}

/// Metrics of `(t, y)` against its last value.
pub fn step_metrics(t: &[f64], y: &[f64]) -> StepMetrics {
    let fin = y.last().copied().unwrap_or(0.0);
    let peak = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let out = y.iter().rposition(|v| (v - fin).abs() > 0.02 * fin.abs());
    StepMetrics {
        overshoot_percent: if fin != 0.0 {
            (100.0 * (peak - fin) / fin).max(0.0)
        } else {
            0.0
        },
        settling_time_2pct_s: out.map_or(0.0, |k| t.get(k + 1).copied().unwrap_or(f64::NAN)),
    }
}

/// Gain and phase margins of a loop response sampled at ascending `w`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Margins {
    /// Gain margin, dB.
    pub gain_margin_db: Option<f64>,
    /// Phase crossover, rad/s.
    pub phase_crossover_rad_s: Option<f64>,
    /// Phase margin, degrees.
    pub phase_margin_deg: Option<f64>,
    /// Gain crossover, rad/s.
    pub gain_crossover_rad_s: Option<f64>,
}

/// Unwrapped phase in degrees.
pub fn unwrapped_phase_deg(l: &[Complex<f64>]) -> Vec<f64> {
    let mut out = Vec::with_capacity(l.len());
    let mut prev = 0.0;
    for (k, v) in l.iter().enumerate() {
        let mut ph = v.arg().to_degrees();
        if k > 0 {
            while ph - prev > 180.0 {
                ph -= 360.0;
            }
            while ph - prev < -180.0 {
                ph += 360.0;
            }
        }
        out.push(ph);
        prev = ph;
    }
    out
}

/// Margins from the first crossings (linear interpolation in log ω).
pub fn margins(w: &[f64], l: &[Complex<f64>]) -> Margins {
    let mag_db: Vec<f64> = l.iter().map(|v| 20.0 * v.norm().log10()).collect();
    let ph = unwrapped_phase_deg(l);
    let cross = |v: &[f64], level: f64| {
        v.windows(2)
            .position(|p| (p[0] - level) * (p[1] - level) <= 0.0 && p[0] != p[1])
            .map(|k| {
                let f = (level - v[k]) / (v[k + 1] - v[k]);
                (k, f, (w[k].ln() + f * (w[k + 1].ln() - w[k].ln())).exp())
            })
    };
    let interp = |v: &[f64], k: usize, f: f64| v[k] + f * (v[k + 1] - v[k]);
    let gc = cross(&mag_db, 0.0);
    let pc = cross(&ph, -180.0);
    Margins {
        gain_crossover_rad_s: gc.map(|c| c.2),
        phase_margin_deg: gc.map(|(k, f, _)| 180.0 + interp(&ph, k, f)),
        phase_crossover_rad_s: pc.map(|c| c.2),
        gain_margin_db: pc.map(|(k, f, _)| -interp(&mag_db, k, f)),
    }
}

/// `n` frequencies from `lo` to `hi`, evenly spaced in log.
pub fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| (lo.ln() + (hi.ln() - lo.ln()) * k as f64 / (n - 1).max(1) as f64).exp())
        .collect()
}
