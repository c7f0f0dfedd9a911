//! The implemented PID as a discrete loop, closed around a held plant:
//! its poles and step response.

use super::{to_s_plane, LinearPlant};
use nalgebra::{Complex, DMatrix, DVector};
use wl_control::ParallelGains;

/// The implemented PID as a discrete loop (period `ts_s`): derivative on the
/// error (as `wl_control::cruise::step`), integrator updated after use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscretePid {
    /// Gains (SI, parallel form: [`wl_control::CruiseParams::gains`]).
    pub gains: ParallelGains,
    /// Controller period.
    pub ts_s: f64,
}

/// The discrete PID's difference equation: with the error `e`,
/// `D' = alpha·D + beta·(e − e_prev)`, `u = kp·e + I + D'`, `I' = I + gamma·e`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PidCoefficients {
    /// Proportional gain, stroke per m/s.
    kp: f64,
    /// The derivative filter's pole.
    alpha: f64,
    /// The derivative's gain on the error's change, stroke per m/s.
    beta: f64,
    /// The integrator's gain per period, stroke per m/s.
    gamma: f64,
}

impl DiscretePid {
    fn coefficients(&self) -> PidCoefficients {
        let g = self.gains;
        PidCoefficients {
            kp: g.kp_per_mps,
            alpha: g.tf_s / (g.tf_s + self.ts_s),
            beta: g.kd_s2_per_m / (g.tf_s + self.ts_s),
            gamma: g.ki_per_m * self.ts_s,
        }
    }

    /// Feedback from the measurement: `u = −K_y(z)·y` (loop broken at y).
    pub fn feedback(&self, w_rad_s: f64) -> Complex<f64> {
        let PidCoefficients {
            kp,
            alpha,
            beta,
            gamma,
        } = self.coefficients();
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
        let PidCoefficients {
            kp,
            alpha,
            beta,
            gamma,
        } = pid.coefficients();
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
