//! Weighted least squares for fits whose residuals come from runs rather
//! than formulas (`wheel-loader inverse-fit`): Levenberg-Marquardt with
//! forward differences of a step per parameter, chosen by the caller to
//! be larger than the runs' resolution (a traverse time counted in control
//! periods is flat under a tiny step).

use nalgebra::{DMatrix, DVector};

/// What [`minimize`] works on.
pub struct Problem<'a> {
    /// Where it starts.
    pub start: Vec<f64>,
    /// The finite-difference step of each parameter.
    pub step: Vec<f64>,
    /// The weighted residuals (residual / tolerance) at a point; an
    /// infinite one rejects the point.
    pub residuals: &'a mut dyn FnMut(&[f64]) -> Vec<f64>,
}

/// The point of least Σ residual², from `start` (at most 30 accepted steps;
/// each costs one evaluation per parameter and one per trial).
pub fn minimize(p: Problem<'_>) -> Vec<f64> {
    let Problem {
        start,
        step,
        residuals,
    } = p;
    let mut eval = |x: &DVector<f64>| DVector::from_vec(residuals(x.as_slice()));
    let mut x = DVector::from_vec(start);
    let mut r = eval(&x);
    let mut cost = r.norm_squared();
    let n = x.len();
    let mut lambda = 1e-2;
    for _ in 0..30 {
        let mut jac = DMatrix::zeros(r.len(), n);
        for k in 0..n {
            let mut xk = x.clone();
            xk[k] += step[k];
            jac.set_column(k, &((eval(&xk) - &r) / step[k]));
        }
        if !jac.iter().all(|v| v.is_finite()) {
            break;
        }
        let jtj = jac.transpose() * &jac;
        let g = jac.transpose() * &r;
        let mut accepted = false;
        for _ in 0..8 {
            let mut a = jtj.clone();
            for k in 0..n {
                a[(k, k)] += lambda * (1.0 + jtj[(k, k)]);
            }
            let Some(dx) = a.lu().solve(&(-&g)) else {
                lambda *= 10.0;
                continue;
            };
            let xn = &x + &dx;
            let rn = eval(&xn);
            let cn = rn.norm_squared();
            if cn.is_finite() && cn < cost {
                let small = (cost - cn) < 1e-6 * (1.0 + cost);
                (x, r, cost) = (xn, rn, cn);
                lambda = (lambda * 0.3).max(1e-9);
                accepted = !small;
                break;
            }
            lambda *= 10.0;
        }
        if !accepted {
            break;
        }
    }
    x.as_slice().to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_finds_the_least_squares_point_of_a_nonlinear_problem() {
        // Rosenbrock as residuals: (1 − x, 10 (y − x²)), least at (1, 1).
        let mut f = |x: &[f64]| vec![1.0 - x[0], 10.0 * (x[1] - x[0] * x[0])];
        let x = minimize(Problem {
            start: vec![-1.2, 1.0],
            step: vec![1e-7, 1e-7],
            residuals: &mut f,
        });
        assert!(
            (x[0] - 1.0).abs() < 1e-3 && (x[1] - 1.0).abs() < 1e-3,
            "{x:?}"
        );
    }

    #[test]
    fn a_rejected_region_is_not_entered() {
        // The residual is infinite for x < 0.5: the fit ends near its edge,
        // outside.
        let mut f = |x: &[f64]| {
            if x[0] < 0.5 {
                vec![f64::INFINITY]
            } else {
                vec![x[0]]
            }
        };
        let x = minimize(Problem {
            start: vec![2.0],
            step: vec![1e-3],
            residuals: &mut f,
        });
        assert!(x[0] >= 0.5 && x[0] < 0.6, "{x:?}");
    }
}
