//! The thesis's own linear plant, recovered from what survives of it.
//!
//! The thesis lost its transfer functions (3.1-3.9) when it became text, but
//! it lists, per gain region, the closed-loop poles and zeros of
//! `T = C G / (1 + C G)` with the controller of Table 4. With C in parallel
//! form, `C(s) = (b2 s² + b1 s + b0) / (s (Tf s + 1))` with
//! `b2 = Kp Tf + Kd`, `b1 = Kp + Ki Tf`, `b0 = Ki`, the closed-loop zeros
//! are C's zeros (they are: to 1e-4), so the plant has none; four poles
//! leave a two-state plant `G(s) = k / (s² + a1 s + a0)` (speed in km/h per
//! unit stroke). Its characteristic polynomial
//! `Tf s⁴ + (1 + Tf a1) s³ + (a1 + Tf a0 + k b2) s² + (a0 + k b1) s + k b0`,
//! made monic and set equal to the product of the thesis's poles, gives
//! `a1` from the s³ term, `k` from the constant term and `a0` from the s
//! term; the s² term is then a check of the whole reading
//! ([`RecoveredPlant::consistency`]). docs/control.md has the numbers.

use crate::linear::LinearPlant;
use nalgebra::{Complex, DMatrix, DVector};
use thiserror::Error;

/// A gain set in parallel form on the thesis's error unit (km/h):
/// `C(s) = kp + ki/s + kd s / (tf s + 1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuousPid {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain.
    pub ki: f64,
    /// Derivative gain.
    pub kd: f64,
    /// Derivative filter time constant.
    pub tf_s: f64,
}

impl ContinuousPid {
    /// Numerator of C(s) over `s (tf s + 1)`, descending powers.
    pub fn numerator(&self) -> [f64; 3] {
        [
            self.kp * self.tf_s + self.kd,
            self.kp + self.ki * self.tf_s,
            self.ki,
        ]
    }

    /// The two zeros of C(s).
    pub fn zeros(&self) -> Vec<Complex<f64>> {
        roots(&self.numerator())
    }

    /// `C(jω)`.
    pub fn response(&self, w_rad_s: f64) -> Complex<f64> {
        let s = Complex::new(0.0, w_rad_s);
        Complex::new(self.kp, 0.0) + self.ki / s + s * self.kd / (s * self.tf_s + 1.0)
    }
}

/// Why the thesis's poles cannot be read as a two-state plant under C.
#[derive(Debug, Error, PartialEq)]
pub enum RecoveryError {
    /// The closed loop of a PID with a filtered derivative and a two-state plant has four poles.
    #[error("{0} poles given: a PID with a filtered derivative around a two-state plant has 4")]
    PoleCount(usize),
    /// The controller has no integral action or no derivative filter.
    #[error("the controller needs Ki > 0 and Tf > 0 for the recovery")]
    Controller,
}

/// `G(s) = k / (s² + a1 s + a0)`: stroke to speed in the error's unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecoveredPlant {
    /// Numerator gain (speed unit per stroke, × rad²/s²).
    pub k: f64,
    /// Damping term, 1/s.
    pub a1: f64,
    /// Stiffness term, 1/s².
    pub a0: f64,
    /// Relative mismatch of the s² coefficient the recovered plant gives
    /// against the thesis's poles: 0 when the four poles are exactly a PID
    /// around a two-state plant.
    pub consistency: f64,
}

/// Coefficients (descending, leading 1) of the monic polynomial with `roots`.
pub fn poly_from_roots(roots: &[Complex<f64>]) -> Vec<f64> {
    let mut c = vec![Complex::new(1.0, 0.0)];
    for &r in roots {
        let mut n = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (i, &a) in c.iter().enumerate() {
            n[i] += a;
            n[i + 1] -= a * r;
        }
        c = n;
    }
    c.iter().map(|z| z.re).collect()
}

/// Roots of the polynomial with descending coefficients `c` (companion matrix).
pub fn roots(c: &[f64]) -> Vec<Complex<f64>> {
    let lead = c.iter().position(|&v| v != 0.0).unwrap_or(c.len());
    let c = &c[lead..];
    let n = c.len().saturating_sub(1);
    if n == 0 {
        return Vec::new();
    }
    let m = DMatrix::from_fn(n, n, |i, j| {
        if i == 0 {
            -c[j + 1] / c[0]
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    let mut v = crate::linear::eigenvalues(&m);
    v.sort_by(|a, b| b.re.total_cmp(&a.re).then(a.im.total_cmp(&b.im)));
    v
}

/// Recovers the plant from the closed-loop `poles` the thesis gives for `pid`.
pub fn recover(
    pid: &ContinuousPid,
    poles: &[Complex<f64>],
) -> Result<RecoveredPlant, RecoveryError> {
    if poles.len() != 4 {
        return Err(RecoveryError::PoleCount(poles.len()));
    }
    if !(pid.ki > 0.0 && pid.tf_s > 0.0) {
        return Err(RecoveryError::Controller);
    }
    let c = poly_from_roots(poles);
    let (c3, c2, c1, c0) = (c[1], c[2], c[3], c[4]);
    let [b2, b1, b0] = pid.numerator();
    let tf = pid.tf_s;
    let a1 = c3 - 1.0 / tf;
    let k = c0 * tf / b0;
    let a0 = c1 * tf - k * b1;
    let c2_model = a1 / tf + a0 + k * b2 / tf;
    Ok(RecoveredPlant {
        k,
        a1,
        a0,
        consistency: (c2_model - c2).abs() / c2.abs(),
    })
}

impl RecoveredPlant {
    /// Steady gain, speed unit per unit stroke.
    pub fn dc_gain(&self) -> f64 {
        self.k / self.a0
    }

    /// Undamped natural frequency `√a0`.
    pub fn natural_frequency_rad_s(&self) -> f64 {
        self.a0.sqrt()
    }

    /// Damping ratio `a1 / (2 √a0)` (above 1: two real poles).
    pub fn damping_ratio(&self) -> f64 {
        self.a1 / (2.0 * self.a0.sqrt())
    }

    /// The plant's own poles.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        roots(&[1.0, self.a1, self.a0])
    }

    /// `G(jω)`.
    pub fn response(&self, w_rad_s: f64) -> Complex<f64> {
        let s = Complex::new(0.0, w_rad_s);
        self.k / (s * s + s * self.a1 + self.a0)
    }

    /// The thesis's closed loop `C G / (1 + C G)` (C on the error, as its
    /// zeros show), numerator and denominator in descending powers.
    pub fn closed_loop(&self, pid: &ContinuousPid) -> (Vec<f64>, Vec<f64>) {
        let [b2, b1, b0] = pid.numerator();
        let tf = pid.tf_s;
        let num = vec![self.k * b2, self.k * b1, self.k * b0];
        // s (tf s + 1)(s² + a1 s + a0) + k (b2 s² + b1 s + b0)
        let den = vec![
            tf,
            1.0 + tf * self.a1,
            self.a1 + tf * self.a0 + self.k * b2,
            self.a0 + self.k * b1,
            self.k * b0,
        ];
        (num, den)
    }

    /// The plant sampled with a zero-order hold at `dt_s`, output scaled by
    /// `output_scale` (1/3.6 gives m/s from a plant in km/h), as the
    /// project's linearisation is, so the implemented discrete loop can be
    /// closed around it.
    pub fn sampled(&self, dt_s: f64, output_scale: f64) -> LinearPlant {
        // Augmented exponential exp([[A, B], [0, 0]] dt) = [[Φ, Γ], [0, 1]].
        let m = DMatrix::from_row_slice(
            3,
            3,
            &[0.0, 1.0, 0.0, -self.a0, -self.a1, self.k, 0.0, 0.0, 0.0],
        ) * dt_s;
        let e = m.exp();
        LinearPlant {
            a: e.view((0, 0), (2, 2)).into_owned(),
            b: DVector::from_vec(vec![e[(0, 2)], e[(1, 2)]]),
            c: DVector::from_vec(vec![output_scale, 0.0]),
            dt_s,
        }
    }
}

/// Step response of `num(s)/den(s)` (descending powers, proper) over
/// `seconds`, by classical RK4 at `dt_s` on its controllable canonical form.
pub fn continuous_step(num: &[f64], den: &[f64], seconds: f64, dt_s: f64) -> (Vec<f64>, Vec<f64>) {
    let n = den.len() - 1;
    let a: Vec<f64> = den[1..].iter().map(|v| v / den[0]).collect();
    let mut b = vec![0.0; n + 1 - num.len()];
    b.extend(num.iter().map(|v| v / den[0]));
    // y = Σ (b_{i} − b_0 a_i) x terms; with a strictly proper num b[0] = 0.
    let d = b[0];
    let cvec: Vec<f64> = (0..n).map(|i| b[n - i] - d * a[n - 1 - i]).collect();
    let f = |x: &[f64]| {
        let mut dx = vec![0.0; n];
        dx[..(n - 1)].copy_from_slice(&x[1..n]);
        dx[n - 1] = 1.0 - (0..n).map(|i| a[n - 1 - i] * x[i]).sum::<f64>();
        dx
    };
    let steps = (seconds / dt_s).round() as usize;
    let (mut t, mut y) = (Vec::with_capacity(steps + 1), Vec::with_capacity(steps + 1));
    let mut x = vec![0.0; n];
    let add = |x: &[f64], k: &[f64], h: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(a, b)| a + h * b).collect()
    };
    for k in 0..=steps {
        t.push(k as f64 * dt_s);
        y.push(d + cvec.iter().zip(&x).map(|(c, x)| c * x).sum::<f64>());
        let k1 = f(&x);
        let k2 = f(&add(&x, &k1, dt_s / 2.0));
        let k3 = f(&add(&x, &k2, dt_s / 2.0));
        let k4 = f(&add(&x, &k3, dt_s));
        for i in 0..n {
            x[i] += dt_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    (t, y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linear::step_metrics;

    #[test]
    fn a_plant_closed_by_a_pid_is_recovered_from_its_poles() {
        // Forward: a known plant and PID give four poles; back: the same plant.
        let pid = ContinuousPid {
            kp: 0.9,
            ki: 4.0,
            kd: 0.3,
            tf_s: 0.04,
        };
        let g = RecoveredPlant {
            k: 100.0,
            a1: 7.0,
            a0: 11.0,
            consistency: 0.0,
        };
        let (_, den) = g.closed_loop(&pid);
        let poles = roots(&den);
        let r = recover(&pid, &poles).expect("four poles");
        assert!((r.k - 100.0).abs() < 1e-6, "{r:?}");
        assert!(
            (r.a1 - 7.0).abs() < 1e-9 && (r.a0 - 11.0).abs() < 1e-6,
            "{r:?}"
        );
        assert!(r.consistency < 1e-9, "{r:?}");
        assert_eq!(recover(&pid, &poles[..3]), Err(RecoveryError::PoleCount(3)));
    }

    #[test]
    fn the_step_of_a_second_order_loop_has_the_textbook_overshoot() {
        // ωn² / (s² + 2ζωn s + ωn²), ζ = 0.5, ωn = 2: 16.3 %.
        let (t, y) = continuous_step(&[4.0], &[1.0, 2.0, 4.0], 10.0, 1e-3);
        let m = step_metrics(&t, &y);
        assert!((m.overshoot_percent - 16.3).abs() < 0.05, "{m:?}");
        // e^{−ζωn·10 s} = 4.5e-5 of the step is left.
        assert!((y.last().copied().unwrap_or(0.0) - 1.0).abs() < 1e-4);
    }

    #[test]
    fn sampling_keeps_the_steady_gain_and_the_poles() {
        let g = RecoveredPlant {
            k: 96.7,
            a1: 7.77,
            a0: 11.03,
            consistency: 0.0,
        };
        let s = g.sampled(0.01, 1.0 / 3.6);
        assert!((s.dc_gain() - g.dc_gain() / 3.6).abs() < 1e-6 * g.dc_gain());
        let (mut a, mut b) = (s.poles(), g.poles());
        a.sort_by(|x, y| x.re.total_cmp(&y.re));
        b.sort_by(|x, y| x.re.total_cmp(&y.re));
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).norm() < 1e-6, "{a:?} vs {b:?}");
        }
    }
}
