//! Discrete filters with their state held by the caller.

use serde::{Deserialize, Serialize};

/// `G(z) = num / (z − pole)`: the thesis's Appendix C pressure filters.
/// One sample of delay, DC gain `num / (1 − pole)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FirstOrderZ {
    /// Numerator.
    pub num: f64,
    /// Pole, inside the unit circle.
    pub pole: f64,
}

impl FirstOrderZ {
    /// `y[k+1] = pole·y[k] + num·u[k]`; returns the new output.
    #[inline]
    pub fn step(&self, y: f64, u: f64) -> f64 {
        self.pole * y + self.num * u
    }
    /// The output that holds when the input has been `u` for ever.
    pub fn steady(&self, u: f64) -> f64 {
        self.num * u / (1.0 - self.pole)
    }
}

/// Continuous first-order low-pass `1/(τs + 1)`, discretised exactly for step `dt_s`.
#[inline]
pub fn low_pass(y: f64, u: f64, tau_s: f64, dt_s: f64) -> f64 {
    if tau_s <= 0.0 {
        return u;
    }
    let a = (-dt_s / tau_s).exp();
    a * y + (1.0 - a) * u
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_filters_have_unity_dc_gain() {
        let g1 = FirstOrderZ {
            num: 0.00554,
            pole: 0.9945,
        };
        let g2 = FirstOrderZ {
            num: 0.2212,
            pole: 0.7788,
        };
        // 0.00554 / 0.0055 = 1.00727; 0.2212 / 0.2212 = 1
        assert!((g1.steady(1.0) - 1.007_27).abs() < 1e-4);
        assert!((g2.steady(1.0) - 1.0).abs() < 1e-12);
        let mut y = 0.0;
        for _ in 0..20_000 {
            y = g1.step(y, 100.0);
        }
        assert!((y - g1.steady(100.0)).abs() < 1e-9);
    }

    #[test]
    fn low_pass_reaches_63_percent_in_one_time_constant() {
        let mut y = 0.0;
        for _ in 0..100 {
            y = low_pass(y, 1.0, 0.5, 0.005);
        }
        assert!((y - (1.0 - (-1.0f64).exp())).abs() < 1e-9);
    }
}
