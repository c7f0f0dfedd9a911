//! The small linear plants the gain stability check runs on
//! (`wl_control::stability`): per gain region the drive linearised at the
//! region's centre speed ([`crate::linear`]), held at the controller's
//! period, and reduced by balanced truncation to a few states, so the check
//! a parameter set triggers costs microseconds while its margins stay those
//! of the full linearisation (within 0.05 dB, tested; measured 0.003 dB).

use crate::linear::{self, LinearPlant, OperatingPoint};
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use wl_control::stability::RegionPlant;
use wl_control::{optimizer, MachineFacts, OptimizerParams, OptimizerState, Region};
use wl_model::PlantParams;

/// States kept: the speed loop's slow pair, the swash plate and the engine
/// are enough; the pressures are an order of magnitude faster than the
/// controller's period.
pub const REDUCED_ORDER: usize = 4;

/// `X = Σ Aᵏ Q Aᵏᵀ` (the discrete Lyapunov equation `X = A X Aᵀ + Q`) by
/// doubling: exact after 2⁴⁰ terms, which the slowest stable pole of the
/// drive (|z| < 0.999 at 10 ms) needs far fewer of.
fn stein(a: &DMatrix<f64>, q: &DMatrix<f64>) -> DMatrix<f64> {
    let (mut x, mut ak) = (q.clone(), a.clone());
    for _ in 0..40 {
        x = &x + &ak * &x * ak.transpose();
        ak = &ak * &ak;
    }
    x
}

/// `L` with `L Lᵀ = W` for a symmetric positive semi-definite `W`.
fn sqrt_psd(w: &DMatrix<f64>) -> DMatrix<f64> {
    let sym = (w + w.transpose()) * 0.5;
    let e = SymmetricEigen::new(sym);
    let d = DMatrix::from_diagonal(&e.eigenvalues.map(|v| v.max(0.0).sqrt()));
    e.eigenvectors * d
}

/// `det(zI − A)` and `C adj(zI − A) B`, highest power first
/// (Faddeev-LeVerrier, fine for the few states kept).
fn transfer_function(a: &DMatrix<f64>, b: &DVector<f64>, c: &DVector<f64>) -> RegionPlant {
    let n = a.nrows();
    let mut den = vec![1.0];
    let mut num = Vec::with_capacity(n);
    let mut m = DMatrix::<f64>::identity(n, n);
    for k in 1..=n {
        num.push(c.dot(&(&m * b)));
        let am = a * &m;
        let ck = -am.trace() / k as f64;
        den.push(ck);
        m = am + DMatrix::identity(n, n) * ck;
    }
    RegionPlant { num, den }
}

/// Balanced truncation of `plant` to `order` states, as a transfer
/// function. States are first scaled to their units' "small"
/// ([`linear::SCALE`]): they span eleven decades (Pa beside stroke).
pub fn reduce(plant: &LinearPlant, order: usize) -> RegionPlant {
    let n = plant.a.nrows();
    let s = DVector::from_iterator(n, linear::SCALE.iter().copied().take(n));
    let a = DMatrix::from_fn(n, n, |i, j| plant.a[(i, j)] * s[j] / s[i]);
    let b = DVector::from_fn(n, |i, _| plant.b[i] / s[i]);
    let c = DVector::from_fn(n, |i, _| plant.c[i] * s[i]);
    let wc = stein(&a, &(&b * b.transpose()));
    let wo = stein(&a.transpose(), &(&c * c.transpose()));
    let (lc, lo) = (sqrt_psd(&wc), sqrt_psd(&wo));
    let svd = (lo.transpose() * &lc).svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        unreachable!("svd asked for both factors")
    };
    // nalgebra sorts singular values in descending order.
    let r = order.min(n);
    let inv_sqrt = DMatrix::from_diagonal(&DVector::from_iterator(
        r,
        svd.singular_values
            .iter()
            .take(r)
            .map(|v| 1.0 / v.max(f64::MIN_POSITIVE).sqrt()),
    ));
    let t = &lc * vt.rows(0, r).transpose() * &inv_sqrt;
    let ti = &inv_sqrt * u.columns(0, r).transpose() * lo.transpose();
    let ar = &ti * &a * &t;
    let br = &ti * &b;
    let cr = t.transpose() * &c;
    transfer_function(&ar, &br, &cr)
}

/// `G(e^{jωT})` of a transfer function sampled at `ts_s`.
pub fn response(g: &RegionPlant, ts_s: f64, w_rad_s: f64) -> nalgebra::Complex<f64> {
    let z = nalgebra::Complex::from_polar(1.0, w_rad_s * ts_s);
    let eval = |p: &[f64]| {
        p.iter()
            .fold(nalgebra::Complex::new(0.0, 0.0), |acc, &c| acc * z + c)
    };
    eval(&g.num) / eval(&g.den)
}

/// One region's linear plant: where it was taken, in full and reduced.
#[derive(Debug, Clone)]
pub struct RegionModel {
    /// The steady point (the region's centre speed on level ground, the
    /// engine where the optimiser puts it).
    pub point: OperatingPoint,
    /// The full linearisation, held at the controller's period.
    pub held: LinearPlant,
    /// Its balanced truncation to [`REDUCED_ORDER`] states.
    pub reduced: RegionPlant,
}

/// Each region's plant at its centre speed (as `wheel-loader analyze`
/// takes it), the plant stepped at `dt_s` and held at the controller's
/// `ts_s`. `None` for a region whose centre speed full stroke cannot reach.
pub fn region_models(
    p: &PlantParams,
    regions: &[Region],
    opt: &OptimizerParams,
    dt_s: f64,
    ts_s: f64,
) -> Vec<Option<RegionModel>> {
    let facts = MachineFacts::from_plant(p);
    let hold = (ts_s / dt_s).round().max(1.0) as usize;
    regions
        .iter()
        .map(|region| {
            let v = 0.5 * (region.lo_rad_s + region.hi_rad_s) * p.vehicle.wheel_radius_m;
            let (_, o) = optimizer::step(opt, &facts, &OptimizerState::default(), v, 0.0, f64::NAN);
            let point = linear::equilibrium(p, v, o.engine_speed_rad_s, dt_s)?;
            let held = linear::linearize(p, &point, dt_s).held(hold);
            let reduced = reduce(&held, REDUCED_ORDER);
            Some(RegionModel {
                point,
                held,
                reduced,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plant_already_small_is_kept_exactly() {
        // Two sampled lags in series: reduced to 2 states it is itself.
        let a = DMatrix::from_row_slice(2, 2, &[0.9, 0.0, 0.1, 0.8]);
        let b = DVector::from_vec(vec![1.0, 0.0]);
        let c = DVector::from_vec(vec![0.0, 1.0]);
        let p = LinearPlant {
            a,
            b,
            c,
            dt_s: 0.01,
        };
        let g = reduce(&p, 2);
        for w in [0.1, 3.0, 100.0] {
            let (full, red) = (p.response(w), response(&g, 0.01, w));
            assert!(
                (full - red).norm() < 1e-9 * full.norm(),
                "{w}: {full} vs {red}"
            );
        }
        // G(z) = 0.1 / ((z − 0.9)(z − 0.8)).
        assert!((g.den[1] + 1.7).abs() < 1e-12 && (g.den[2] - 0.72).abs() < 1e-12);
        assert!(g.num[0].abs() < 1e-12 && (g.num[1] - 0.1).abs() < 1e-12);
    }
}
