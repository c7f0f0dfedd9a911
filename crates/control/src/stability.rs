//! Is a gain set stable on the drive? The discrete closed loop of the
//! implemented PID ([`crate::cruise::step`]: derivative on the error through
//! its filter, integrator updated after use) around a region's small linear
//! plant, tested by its characteristic polynomial (Schur-Cohn: every root
//! inside the unit circle) with the loop gain raised step by step to find
//! the gain margin. A few hundred multiplications per region, so a
//! parameter set is checked in microseconds, never blocking control.
//!
//! The plants are derived from the nonlinear model once
//! (`wl_analysis::gain_check`) and shipped in the parameter file.

use crate::cruise::ParallelGains;

/// The least gain margin a gain set must leave on each region's linear
/// plant. It is the precision of the check, not a robustness target: the
/// linearisation's steady gain agrees with the nonlinear plant's within 2 %
/// (0.17 dB), and the shipped reduced plants give the full linearisation's
/// margins within 0.01 dB; 0.5 dB is well over twice their sum, so a loop
/// inside it cannot be told stable on this model. The thesis's
/// Table 4 (the default) has 0.9 dB in the high region on the simplified model.
pub const MIN_GAIN_MARGIN_DB: f64 = 0.5;

/// Gain margins are searched up to this (a loop with more is "ample").
pub const GAIN_MARGIN_CAP_DB: f64 = 40.0;

/// One region's plant as the controller sees it: stroke command → measured
/// speed in m/s, sampled at the controller's period,
/// `G(z) = num(z) / den(z)`, coefficients highest power first.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionPlant {
    /// Numerator, of lower degree than `den` (no direct feedthrough).
    pub num: Vec<f64>,
    /// Denominator, leading coefficient nonzero.
    pub den: Vec<f64>,
}

/// `a·b` for coefficient vectors, highest power first.
fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    let mut c = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            c[i + j] += x * y;
        }
    }
    c
}

/// `a + k·b`, aligned at the constant term.
fn add_scaled(a: &[f64], k: f64, b: &[f64]) -> Vec<f64> {
    let n = a.len().max(b.len());
    let at = |v: &[f64], i: usize| {
        let off = n - v.len();
        if i >= off {
            v[i - off]
        } else {
            0.0
        }
    };
    (0..n).map(|i| at(a, i) + k * at(b, i)).collect()
}

/// The implemented discrete PID at period `ts_s` as `K(z) = num/den`:
/// `kp + γ/(z − 1) + β (z − 1)/(z − α)` with `α = Tf/(Tf + Ts)`,
/// `β = Kd/(Tf + Ts)`, `γ = Ki Ts`, as [`crate::cruise::step`] computes.
pub fn pid_polynomials(g: &ParallelGains, ts_s: f64) -> (Vec<f64>, Vec<f64>) {
    let alpha = g.tf_s / (g.tf_s + ts_s);
    let beta = g.kd_s2_per_m / (g.tf_s + ts_s);
    let gamma = g.ki_per_m * ts_s;
    let den = mul(&[1.0, -1.0], &[1.0, -alpha]);
    let num = add_scaled(
        &add_scaled(
            &den.iter().map(|c| c * g.kp_per_mps).collect::<Vec<_>>(),
            gamma,
            &[1.0, -alpha],
        ),
        beta,
        &[1.0, -2.0, 1.0],
    );
    (num, den)
}

/// The closed loop's characteristic polynomial with the loop gain scaled
/// by `k`: `den_K·den_G + k·num_K·num_G`.
pub fn characteristic(plant: &RegionPlant, g: &ParallelGains, ts_s: f64, k: f64) -> Vec<f64> {
    let (kn, kd) = pid_polynomials(g, ts_s);
    add_scaled(&mul(&kd, &plant.den), k, &mul(&kn, &plant.num))
}

/// Every root strictly inside the unit circle (Schur-Cohn: with
/// `p*(z) = zⁿ p(1/z)` and `r = p(0)/lead`, `p` is stable if and only if
/// `|r| < 1` and `(p − r p*)/z` is stable).
pub fn schur_stable(p: &[f64]) -> bool {
    let mut c: Vec<f64> = p.iter().copied().skip_while(|&x| x == 0.0).collect();
    if c.iter().any(|x| !x.is_finite()) {
        return false;
    }
    while c.len() > 1 {
        let n = c.len() - 1;
        let (lead, last) = (c[0], c[n]);
        if last.abs() >= lead.abs() {
            return false;
        }
        let r = last / lead;
        c = (0..n).map(|i| c[i] - r * c[n - i]).collect();
    }
    true
}

/// Does the loop stay stable with its gain raised by up to `min_db`
/// (tested at 0, ¼, ½, ¾ and all of it)? `Err` with the gain margin
/// ([`gain_margin_db`]: `None` if unstable as it is) if not. Five
/// characteristic polynomials: what a parameter set costs.
pub fn check(
    plant: &RegionPlant,
    g: &ParallelGains,
    ts_s: f64,
    min_db: f64,
) -> Result<(), Option<f64>> {
    let ok = (0..=4).all(|q| {
        let k = 10f64.powf(min_db * f64::from(q) / 4.0 / 20.0);
        schur_stable(&characteristic(plant, g, ts_s, k))
    });
    if ok {
        Ok(())
    } else {
        Err(gain_margin_db(plant, g, ts_s))
    }
}

/// The gain margin of the loop in dB: the largest factor on the loop gain
/// (searched up to [`GAIN_MARGIN_CAP_DB`] in 0.25 dB steps, then bisected
/// to 0.01 dB) that keeps the loop stable. `None` if it is unstable as it
/// is; [`GAIN_MARGIN_CAP_DB`] if stable throughout.
pub fn gain_margin_db(plant: &RegionPlant, g: &ParallelGains, ts_s: f64) -> Option<f64> {
    let stable_at = |db: f64| schur_stable(&characteristic(plant, g, ts_s, 10f64.powf(db / 20.0)));
    if !stable_at(0.0) {
        return None;
    }
    let step = 0.25;
    let mut lo = 0.0;
    while lo < GAIN_MARGIN_CAP_DB {
        let hi = (lo + step).min(GAIN_MARGIN_CAP_DB);
        if !stable_at(hi) {
            let (mut a, mut b) = (lo, hi);
            while b - a > 0.01 {
                let m = 0.5 * (a + b);
                if stable_at(m) {
                    a = m;
                } else {
                    b = m;
                }
            }
            return Some(a);
        }
        lo = hi;
    }
    Some(GAIN_MARGIN_CAP_DB)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains(kp: f64, ki: f64, kd: f64) -> ParallelGains {
        ParallelGains {
            kp_per_mps: kp,
            ki_per_m: ki,
            kd_s2_per_m: kd,
            tf_s: 0.04,
        }
    }

    /// `b/(z − a)`: a sampled first-order lag with DC gain `b/(1 − a)`.
    fn lag(b: f64, a: f64) -> RegionPlant {
        RegionPlant {
            num: vec![b],
            den: vec![1.0, -a],
        }
    }

    #[test]
    fn schur_cohn_tells_roots_inside_from_outside_the_unit_circle() {
        let poly = |roots: &[f64]| roots.iter().fold(vec![1.0], |p, r| mul(&p, &[1.0, -r]));
        assert!(schur_stable(&poly(&[0.5, -0.9, 0.99])));
        assert!(!schur_stable(&poly(&[0.5, 1.01])));
        assert!(!schur_stable(&poly(&[-1.0001, 0.2])));
        // z² − 2 r cos θ z + r²: a complex pair of radius r.
        let pair = |r: f64| vec![1.0, -2.0 * r * 0.3f64.cos(), r * r];
        assert!(schur_stable(&pair(0.999)));
        assert!(!schur_stable(&pair(1.001)));
        assert!(!schur_stable(&[1.0, f64::NAN]));
    }

    #[test]
    fn a_proportional_loop_around_a_lag_has_the_textbook_gain_margin() {
        // 1 + kp b/(z − a) = 0 → z = a − kp b: stable while kp b < 1 + a.
        let (a, b) = (0.9, 0.1);
        let plant = lag(b, a);
        let p_only = |kp: f64| {
            let c = add_scaled(&plant.den, kp, &plant.num);
            schur_stable(&c)
        };
        assert!(p_only(18.9));
        assert!(!p_only(19.1));
        // The PID with a tiny I and no D keeps that limit (its integrator
        // adds a slow root near 1, its filter one at α).
        let kp = 9.5;
        let gm = gain_margin_db(&plant, &gains(kp, 1e-3, 0.0), 0.01).expect("stable");
        let expect = 20.0 * (19.0 / kp).log10();
        assert!((gm - expect).abs() < 0.05, "{gm} dB vs {expect} dB");
        assert!(gain_margin_db(&plant, &gains(20.0, 1e-3, 0.0), 0.01).is_none());
        // The rule: 1 dB asked of a loop with 0.4 dB is refused with its margin.
        let kp = 19.0 / 10f64.powf(0.4 / 20.0);
        let g = gains(kp, 1e-3, 0.0);
        assert!(check(&plant, &g, 0.01, 0.3).is_ok());
        let m = check(&plant, &g, 0.01, 1.0).expect_err("refused");
        assert!(m.is_some_and(|m| (m - 0.4).abs() < 0.05), "{m:?}");
    }

    #[test]
    fn a_large_derivative_destabilises_and_the_margin_falls_with_it() {
        // Two sampled lags in series (a drive's pump and inertia).
        let plant = RegionPlant {
            num: vec![0.004],
            den: mul(&[1.0, -0.95], &[1.0, -0.9]),
        };
        let ts = 0.01;
        let modest = gain_margin_db(&plant, &gains(2.0, 1.0, 0.0), ts).expect("stable");
        let more_d = gain_margin_db(&plant, &gains(2.0, 1.0, 0.2), ts).expect("stable");
        assert!(modest > more_d, "{modest} dB, with D {more_d} dB");
        assert!(gain_margin_db(&plant, &gains(2.0, 1.0, 20.0), ts).is_none());
    }
}
