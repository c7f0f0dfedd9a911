//! The linear analysis's tests: textbook plants and loops.

use super::*;

#[test]
fn first_order_lag_has_the_textbook_response() {
    // x' = a x + (1 − a) u, a = e^{−dt/τ}: a sampled 1/(τs+1).
    let (dt, tau) = (1e-3f64, 0.5f64);
    let a = (-dt / tau).exp();
    let p = LinearPlant {
        a: DMatrix::from_element(1, 1, a),
        b: DVector::from_element(1, 1.0 - a),
        c: DVector::from_element(1, 1.0),
        dt_s: dt,
    };
    assert!((p.dc_gain() - 1.0).abs() < 1e-6);
    // At ω = 1/τ: |G| = 1/√2 and a phase of −45° (plus half a sample).
    let g = p.response(1.0 / tau);
    assert!(
        (g.norm() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-3,
        "{g}"
    );
    let poles = p.poles();
    assert!((poles[0].re + 1.0 / tau).abs() < 1e-9);
    // Held for 10 steps it is the same lag sampled at 10 ms.
    let h = p.held(10);
    assert!((h.a[(0, 0)] - (-0.01f64 / tau).exp()).abs() < 1e-12);
    assert!((h.b[0] - (1.0 - (-0.01f64 / tau).exp())).abs() < 1e-12);
}

#[test]
fn eigenvalues_survive_badly_scaled_states() {
    // diag(−1, −2) seen through states scaled by 1 and 1e7, coupled.
    let m = DMatrix::from_row_slice(2, 2, &[-1.0, 1e-7, 0.0, -2.0]);
    let mut e = eigenvalues(&m);
    e.sort_by(|a, b| a.re.total_cmp(&b.re));
    assert!(
        (e[0].re + 2.0).abs() < 1e-12 && (e[1].re + 1.0).abs() < 1e-12,
        "{e:?}"
    );
}

#[test]
fn step_metrics_of_a_known_response() {
    let t: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
    // Second order, ζ = 0.5, ω_n = 2: overshoot e^{−πζ/√(1−ζ²)} = 16.3 %.
    let (z, wn) = (0.5f64, 2.0f64);
    let wd = wn * (1.0 - z * z).sqrt();
    let y: Vec<f64> = t
        .iter()
        .map(|&t| {
            1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())
        })
        .collect();
    let m = step_metrics(&t, &y);
    assert!((m.overshoot_percent - 16.3).abs() < 0.2, "{m:?}");
    // 2 % settling ≈ 4/(ζω_n) = 4 s (envelope estimate; the true value is a little less).
    assert!(
        m.settling_time_2pct_s > 3.0 && m.settling_time_2pct_s < 4.2,
        "{m:?}"
    );
}

#[test]
fn margins_of_an_integrator_with_delay() {
    // L = k e^{−jωT}/(jω): crossover at ω = k, phase margin 90° − kT (deg).
    let (k, delay) = (2.0, 0.1);
    let w = logspace(0.01, 100.0, 4000);
    let l: Vec<Complex<f64>> = w
        .iter()
        .map(|&w| Complex::from_polar(k / w, -std::f64::consts::FRAC_PI_2 - w * delay))
        .collect();
    let m = margins(&w, &l);
    assert!((m.gain_crossover_rad_s.unwrap() - k).abs() < 0.01, "{m:?}");
    assert!(
        (m.phase_margin_deg.unwrap() - (90.0 - (k * delay).to_degrees())).abs() < 0.2,
        "{m:?}"
    );
    // Phase crossover at ωT = π/2: ω = 15.71, GM = −20 log(k/ω) = 17.9 dB.
    assert!(
        (m.phase_crossover_rad_s.unwrap() - 15.708).abs() < 0.02,
        "{m:?}"
    );
    assert!((m.gain_margin_db.unwrap() - 17.9).abs() < 0.1, "{m:?}");
}
