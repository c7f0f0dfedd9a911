//! Numerical linearisation of the drive about steady operating points, and
//! the linear closed loop with the cruise controller as it is implemented
//! (discrete PID, derivative on the error): loop frequency response,
//! gain and phase margins, closed-loop poles and the step response — the
//! quantities the thesis reports per gain region (section 3.3).
//!
//! The plant is the nonlinear `wl_model::step` itself: its Jacobian is taken
//! by central differences at an equilibrium found by bisection on the stroke,
//! so the linear model is of the same code the simulator runs.

mod closed_loop;
mod eigen;
mod margins;
#[cfg(test)]
mod tests;

pub use closed_loop::{ClosedLoop, DiscretePid};
pub use eigen::eigenvalues;
use eigen::to_s_plane;
pub use margins::{logspace, margins, step_metrics, unwrapped_phase_deg, Margins, StepMetrics};

use nalgebra::{Complex, DMatrix, DVector};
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
