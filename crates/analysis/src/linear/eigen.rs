//! Eigenvalues of badly scaled matrices (balanced, capped QR) and their
//! continuous-time equivalents.

use nalgebra::{Complex, DMatrix};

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

/// Eigenvalues of a discrete system matrix as continuous-time poles
/// `s = ln z / dt`, dropping z ≈ 0, sorted by real part (slowest first).
pub(crate) fn to_s_plane(m: &DMatrix<f64>, dt: f64) -> Vec<Complex<f64>> {
    let mut v: Vec<Complex<f64>> = eigenvalues(m)
        .iter()
        .filter(|z| z.norm() > 1e-6)
        .map(|z| z.ln() / dt)
        .collect();
    v.sort_by(|a, b| b.re.total_cmp(&a.re).then(a.im.total_cmp(&b.im)));
    v
}
