//! Numerical linearisation of the drive about steady operating points, and
//! the linear closed loop with the cruise controller as it is implemented
//! (discrete PID, derivative on the error): loop frequency response,
//! gain and phase margins, closed-loop poles and the step response — the
//! quantities the thesis reports per gain region (section 3.3).
//!
//! The plant is the nonlinear `wl_model::step` itself: its Jacobian is taken
//! by central differences at an equilibrium found by bisection on the stroke,
//! so the linear model is of the same code the simulator runs.

use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;
use wl_control::ParallelGains;
use wl_model::{step, PlantInput, PlantParams, PlantState};

/// States perturbed: engine, swash, both lines, four wheels, body speed and
/// the acceleration the load transfer remembers.
pub const STATES: [&str; 10] = [
    "engine_speed",
    "stroke",
    "p_a",
    "p_b",
    "wheel_fl",
    "wheel_fr",
    "wheel_rl",
    "wheel_rr",
    "speed",
    "accel",
];

fn pack(x: &PlantState) -> [f64; 10] {
    let w = x.wheel_speed_rad_s;
    [
        x.engine_speed_rad_s,
        x.stroke,
        x.p_a_pa,
        x.p_b_pa,
        w[0],
        w[1],
        w[2],
        w[3],
        x.speed_mps,
        x.accel_mps2,
    ]
}

fn unpack(base: &PlantState, v: &[f64; 10]) -> PlantState {
    let mut x = base.clone();
    x.engine_speed_rad_s = v[0];
    x.stroke = v[1];
    x.p_a_pa = v[2];
    x.p_b_pa = v[3];
    x.wheel_speed_rad_s = [v[4], v[5], v[6], v[7]];
    x.speed_mps = v[8];
    x.accel_mps2 = v[9];
    x
}

/// Perturbation scale per state (its unit's "small").
pub const SCALE: [f64; 10] = [1.0, 1e-3, 1e4, 1e4, 1e-2, 1e-2, 1e-2, 1e-2, 1e-2, 1e-2];

/// A steady operating point on level ground.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatingPoint {
    /// Settled plant state.
    pub state: PlantState,
    /// Constant input that holds it.
    pub input: PlantInput,
}

impl OperatingPoint {
    /// Speed the controller measures: wheel radius × mean motor speed.
    pub fn measured_speed_mps(&self, p: &PlantParams) -> f64 {
        p.vehicle.wheel_radius_m * self.state.wheel_speed_rad_s.iter().sum::<f64>() / 4.0
    }
}

fn settle(p: &PlantParams, input: &PlantInput, dt: f64, seconds: f64) -> PlantState {
    let mut x = PlantState::at_rest(p);
    // Start with the governor already at its setpoint: the point is the
    // drive's steady state, not the engine's run-up.
    x.engine_speed_rad_s = input.engine_speed_cmd_rad_s;
    x.governor_ref_rad_s = input.engine_speed_cmd_rad_s;
    x.governor_lagged_rad_s = input.engine_speed_cmd_rad_s;
    // Stroke ramped in over the first 10 s, as a driver would: a step to
    // full stroke from standstill would open the relief and stall the engine.
    let mut u = input.clone();
    for k in 0..(seconds / dt) as usize {
        u.stroke_cmd = input.stroke_cmd * (k as f64 * dt / 10.0).min(1.0);
        x = step(p, &x, &u, dt).0;
    }
    x
}

/// The steady state at `speed_mps` with the engine at `engine_rad_s`, found
/// on the stroke (speed rises monotonically with it, almost linearly: thesis
/// fig. 36) by regula falsi (Illinois), which needs 4-8 settled runs where
/// bisection to the same 1e-6 m/s needed 30. `None` if even full stroke
/// cannot reach the speed.
pub fn equilibrium(
    p: &PlantParams,
    speed_mps: f64,
    engine_rad_s: f64,
    dt: f64,
) -> Option<OperatingPoint> {
    let measure = |stroke: f64| {
        let input = PlantInput::new(engine_rad_s, stroke);
        let x = settle(p, &input, dt, 40.0);
        (
            p.vehicle.wheel_radius_m * x.wheel_speed_rad_s.iter().sum::<f64>() / 4.0 - speed_mps,
            x,
            input,
        )
    };
    let hi_run = measure(1.0);
    if hi_run.0 < 0.0 {
        return None;
    }
    let (mut lo, mut f_lo) = (0.0, -speed_mps);
    let (mut hi, mut f_hi) = (1.0, hi_run.0);
    let mut best = (f64::INFINITY, hi_run.1, hi_run.2);
    let mut side = 0i8;
    for _ in 0..40 {
        let mut s = if f_hi > f_lo {
            hi - f_hi * (hi - lo) / (f_hi - f_lo)
        } else {
            0.5 * (lo + hi)
        };
        if !(s > lo && s < hi) {
            s = 0.5 * (lo + hi);
        }
        let (f, x, input) = measure(s);
        if f.abs() < best.0 {
            best = (f.abs(), x, input);
        }
        if f.abs() < 1e-6 || hi - lo < 1e-9 {
            break;
        }
        // Illinois: halve the stale end's weight when the same end moves twice.
        if f < 0.0 {
            (lo, f_lo) = (s, f);
            if side == -1 {
                f_hi *= 0.5;
            }
            side = -1;
        } else {
            (hi, f_hi) = (s, f);
            if side == 1 {
                f_lo *= 0.5;
            }
            side = 1;
        }
    }
    let (_, state, input) = best;
    Some(OperatingPoint { state, input })
}

/// `x[k+1] = A x[k] + B u[k]`, `y = C x` with `u` the stroke command and `y`
/// the measured speed, at step `dt_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearPlant {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input column.
    pub b: DVector<f64>,
    /// Output row.
    pub c: DVector<f64>,
    /// Sample time.
    pub dt_s: f64,
}

/// Central-difference Jacobian of one plant step about `op`.
pub fn linearize(p: &PlantParams, op: &OperatingPoint, dt: f64) -> LinearPlant {
    let x0 = pack(&op.state);
    let f = |x: &[f64; 10], u: f64| {
        let mut input = op.input.clone();
        input.stroke_cmd = u;
        pack(&step(p, &unpack(&op.state, x), &input, dt).0)
    };
    let n = x0.len();
    let mut a = DMatrix::zeros(n, n);
    for j in 0..n {
        let h = SCALE[j] * 1e-3;
        let (mut xp, mut xm) = (x0, x0);
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (f(&xp, op.input.stroke_cmd), f(&xm, op.input.stroke_cmd));
        for i in 0..n {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let h = 1e-4;
    let (fp, fm) = (
        f(&x0, op.input.stroke_cmd + h),
        f(&x0, op.input.stroke_cmd - h),
    );
    let b = DVector::from_iterator(n, (0..n).map(|i| (fp[i] - fm[i]) / (2.0 * h)));
    let r4 = p.vehicle.wheel_radius_m / 4.0;
    let c = DVector::from_iterator(
        n,
        (0..n).map(|i| if (4..8).contains(&i) { r4 } else { 0.0 }),
    );
    LinearPlant { a, b, c, dt_s: dt }
}

impl LinearPlant {
    /// The same plant seen by a controller that holds its command for
    /// `k` steps (zero-order hold at `k·dt`).
    pub fn held(&self, k: usize) -> LinearPlant {
        let n = self.a.nrows();
        let mut ak = DMatrix::identity(n, n);
        let mut bk = DVector::zeros(n);
        for _ in 0..k {
            bk = &self.a * bk + &self.b;
            ak = &self.a * ak;
        }
        LinearPlant {
            a: ak,
            b: bk,
            c: self.c.clone(),
            dt_s: self.dt_s * k as f64,
        }
    }

    /// `G(z) = C (zI − A)⁻¹ B` at `z = e^{jωT}`.
    pub fn response(&self, w_rad_s: f64) -> Complex<f64> {
        let n = self.a.nrows();
        let z = Complex::from_polar(1.0, w_rad_s * self.dt_s);
        let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
            let d = if i == j { z } else { Complex::new(0.0, 0.0) };
            d - Complex::new(self.a[(i, j)], 0.0)
        });
        let bc =
            DVector::<Complex<f64>>::from_iterator(n, self.b.iter().map(|&v| Complex::new(v, 0.0)));
        match m.lu().solve(&bc) {
            Some(x) => self.c.iter().zip(x.iter()).map(|(&c, &v)| v * c).sum(),
            None => Complex::new(f64::NAN, f64::NAN),
        }
    }

    /// Steady gain from stroke to speed (m/s per unit stroke).
    pub fn dc_gain(&self) -> f64 {
        self.response(1e-6).re
    }

    /// Poles as continuous-time equivalents `s = ln z / T`, dropping the
    /// structurally absent ones (z ≈ 0, e.g. the three copied wheels of the
    /// simplified model).
    pub fn poles(&self) -> Vec<Complex<f64>> {
        to_s_plane(&self.a, self.dt_s)
    }
}

/// Eigenvalues through the real Schur form, balanced and with its
/// iteration capped. The plant's states span eleven decades (pressure in Pa
/// beside stroke), and on such a matrix nalgebra's uncapped
/// `complex_eigenvalues` could iterate for minutes (the tuned gains on the
/// elaborated plant: 2 min; what made `analyze` take 74 s and more with
/// some gain sets). Balancing (a diagonal similarity, Parlett-Reinsch) keeps
/// the eigenvalues and makes the QR iteration converge; should the cap still
/// be hit, the balanced matrix is perturbed by 1e-12 of its norm and tried again.
pub fn eigenvalues(m: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let n = m.nrows();
    let mut b = m.clone();
    for _ in 0..100 {
        let mut done = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in (0..n).filter(|&j| j != i) {
                c += b[(j, i)].abs();
                r += b[(i, j)].abs();
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (sum, mut f) = (c + r, 1.0);
            while c < r / 2.0 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= 2.0 * r {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if c + r < 0.95 * sum {
                done = false;
                for j in 0..n {
                    b[(i, j)] /= f;
                    b[(j, i)] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
    let norm = b.norm().max(f64::MIN_POSITIVE);
    for k in 0..4i32 {
        let mut a = b.clone();
        if k > 0 {
            let h = norm * 1e-12 * 10f64.powi(k - 1);
            for i in 0..n {
                a[(i, (i + k as usize) % n)] += h * (i + 1) as f64 / n as f64;
            }
        }
        if let Some(s) = nalgebra::linalg::Schur::try_new(a, f64::EPSILON, 2_000) {
            return s.complex_eigenvalues().iter().copied().collect();
        }
    }
    Vec::new()
}

fn to_s_plane(m: &DMatrix<f64>, dt: f64) -> Vec<Complex<f64>> {
    let mut v: Vec<Complex<f64>> = eigenvalues(m)
        .iter()
        .filter(|z| z.norm() > 1e-6)
        .map(|z| z.ln() / dt)
        .collect();
    v.sort_by(|a, b| b.re.total_cmp(&a.re).then(a.im.total_cmp(&b.im)));
    v
}

/// The implemented PID as a discrete loop (period `ts_s`): derivative on the
/// error (as `wl_control::cruise::step`), integrator updated after use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscretePid {
    /// Gains (SI, parallel form: [`wl_control::CruiseParams::gains`]).
    pub gains: ParallelGains,
    /// Controller period.
    pub ts_s: f64,
}

impl DiscretePid {
    fn coefficients(&self) -> (f64, f64, f64, f64) {
        let g = self.gains;
        let alpha = g.tf_s / (g.tf_s + self.ts_s);
        let beta = g.kd_s2_per_m / (g.tf_s + self.ts_s);
        let gamma = g.ki_per_m * self.ts_s;
        (g.kp_per_mps, alpha, beta, gamma)
    }

    /// Feedback from the measurement: `u = −K_y(z)·y` (loop broken at y).
    pub fn feedback(&self, w_rad_s: f64) -> Complex<f64> {
        let (kp, alpha, beta, gamma) = self.coefficients();
        let z = Complex::from_polar(1.0, w_rad_s * self.ts_s);
        let one = Complex::new(1.0, 0.0);
        let zi = one / z;
        Complex::new(kp, 0.0) + gamma / (z - one) + (one - zi) * beta / (one - zi * alpha)
    }
}

/// Closed loop of a held plant (period = the controller's) and the PID.
pub struct ClosedLoop {
    m: DMatrix<f64>,
    n_r: DVector<f64>,
    c: DVector<f64>,
    ts: f64,
}

impl ClosedLoop {
    /// Builds the loop; `plant` must already be held at the PID period.
    pub fn new(plant: &LinearPlant, pid: &DiscretePid) -> Self {
        let (kp, alpha, beta, gamma) = pid.coefficients();
        let n = plant.a.nrows();
        // State: plant x (n), integrator I, derivative D, last error ep.
        // With e = r − C x: D' = α D + β (e − ep), u = kp e + I + D'.
        let (ii, di, ei) = (n, n + 1, n + 2);
        let mut m = DMatrix::zeros(n + 3, n + 3);
        let mut n_r = DVector::zeros(n + 3);
        let c = &plant.c;
        // u = (kp + β) (r − C x) + I + α D − β ep
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = plant.a[(i, j)] - plant.b[i] * (kp + beta) * c[j];
            }
            m[(i, ii)] = plant.b[i];
            m[(i, di)] = plant.b[i] * alpha;
            m[(i, ei)] = -plant.b[i] * beta;
            n_r[i] = plant.b[i] * (kp + beta);
        }
        for j in 0..n {
            m[(ii, j)] = -gamma * c[j];
            m[(di, j)] = -beta * c[j];
            m[(ei, j)] = -c[j];
        }
        m[(ii, ii)] = 1.0;
        n_r[ii] = gamma;
        m[(di, di)] = alpha;
        m[(di, ei)] = -beta;
        n_r[di] = beta;
        n_r[ei] = 1.0;
        let mut cc = DVector::zeros(n + 3);
        for j in 0..n {
            cc[j] = c[j];
        }
        Self {
            m,
            n_r,
            c: cc,
            ts: pid.ts_s,
        }
    }

    /// Closed-loop poles, continuous-time equivalents.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        to_s_plane(&self.m, self.ts)
    }

    /// Response of the measured speed to a unit step of the reference.
    pub fn step_response(&self, seconds: f64) -> (Vec<f64>, Vec<f64>) {
        let n = (seconds / self.ts) as usize;
        let mut z = DVector::zeros(self.m.nrows());
        let (mut t, mut y) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for k in 0..n {
            t.push(k as f64 * self.ts);
            y.push(self.c.dot(&z));
            z = &self.m * z + &self.n_r;
        }
        (t, y)
    }
}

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

#[cfg(test)]
mod tests {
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
                1.0 - (-z * wn * t).exp()
                    * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())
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
}
