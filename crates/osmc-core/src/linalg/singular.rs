//! osmc's one σ_min: the smallest singular value of an m × n matrix A with m ≤ n — a task
//! Jacobian J (the quantity that decides whether a configuration is (near) singular, thesis
//! ch. 5.2, eq. 5.12) or the augmented J_a = [J; N] of the controllers. Every caller (the
//! controllers, the sampler, the domain check, the batch and Python calls) ends in
//! `gram_min_eigenvalue`.
//!
//! Only σ_min is needed, not U or V, so instead of a full SVD we use the m × m Gram matrix
//! G = A Aᵀ, whose eigenvalues are the squared singular values: σ_min = √λ_min(A Aᵀ). Note
//! σ_min is the m-th singular value (row rank): for n < m it is 0, as it should be.
//!
//! * m = 1: λ = G₁₁ = |J|².
//! * m = 2: λ_max = tr/2 + √((G₁₁ − G₂₂)²/4 + G₁₂²) and λ_min = det G / λ_max, which avoids
//!   the cancellation of tr/2 − √(…) when λ_min ≪ λ_max.
//! * m = 3: cyclic Jacobi rotations on the symmetric 3 × 3 matrix (Golub & Van Loan,
//!   *Matrix Computations*, §8.5), converged to round-off in a handful of sweeps, on the
//!   stack;
//! * m > 3: the same cyclic Jacobi method on the preallocated
//!   [`crate::linalg::symmetric_eigen::SymmetricEigen`].
//!
//! Accuracy: forming G squares the condition number, so the absolute error of σ_min is
//! about ε σ_max² / σ_min (ε ≈ 2.2e−16). For the thresholds used for sampling (σ_min ≳ 1e−3)
//! that is ≲ 1e−12; values far below that are only reliable as "small".

use crate::error::{OsmcError, Result};
use crate::linalg::symmetric_eigen::SymmetricEigen;
use nalgebra::DMatrix;

/// σ_min of `a` (m × n, m ≤ n) into the preallocated m × m `gram`, with `eig` (made for m)
/// used only when m > 3. Allocation-free. A non-finite entry of A Aᵀ is refused
/// (`OsmcError::NonFinite`).
pub(crate) fn sigma_min(
    a: &DMatrix<f64>,
    gram: &mut DMatrix<f64>,
    eig: &mut SymmetricEigen,
) -> Result<f64> {
    crate::linalg::dense::mul_tr(a, a, gram);
    Ok(gram_min_eigenvalue(gram, eig)?.max(0.0).sqrt())
}

/// σ_min of an m × n matrix with m ≤ n (e.g. J_a = [J; N]) as √λ_min(A Aᵀ), the same route
/// the controllers take. Allocates its m × m buffers (a logging-rate call).
pub fn matrix_sigma_min(a: &DMatrix<f64>) -> Result<f64> {
    let m = a.nrows();
    if m == 0 || m > a.ncols() {
        return Err(OsmcError::dim(
            "matrix rows for sigma_min",
            format!("1..={}", a.ncols()),
            m,
        ));
    }
    let mut gram = DMatrix::zeros(m, m);
    let mut eig = SymmetricEigen::new(m);
    sigma_min(a, &mut gram, &mut eig)
}

/// λ_min of a symmetric positive semi-definite m × m matrix: the closed forms for m ≤ 3
/// (see the module docs), the Jacobi solver `eig` beyond.
pub(crate) fn gram_min_eigenvalue(gram: &DMatrix<f64>, eig: &mut SymmetricEigen) -> Result<f64> {
    let m = gram.nrows();
    if m <= 3 {
        crate::error::check_finite("matrix for sigma_min (A Aᵀ)", gram.as_slice())?;
        let mut g = [[0.0; 3]; 3];
        for (a, row) in g.iter_mut().enumerate().take(m) {
            for (b, v) in row.iter_mut().enumerate().take(m) {
                *v = gram[(a, b)];
            }
        }
        return Ok(min_eigenvalue_gram(&g, m));
    }
    eig.compute(gram)?;
    Ok(eig.min_value())
}

/// Maximal number of Jacobi sweeps for m = 3 (convergence is quadratic; 3–5 suffice).
const MAX_JACOBI_SWEEPS: usize = 32;

/// σ_min of `j` (m × n, 1 ≤ m ≤ 3) through the eigenvalues of J Jᵀ; see the module docs.
pub fn min_singular_value(j: &DMatrix<f64>) -> Result<f64> {
    let m = j.nrows();
    if m == 0 || m > 3 {
        return Err(OsmcError::dim("task Jacobian rows", "1, 2 or 3", m));
    }
    let mut g = [[0.0; 3]; 3];
    for a in 0..m {
        for b in a..m {
            let s: f64 = (0..j.ncols()).map(|k| j[(a, k)] * j[(b, k)]).sum();
            g[a][b] = s;
            g[b][a] = s;
        }
    }
    Ok(min_eigenvalue_gram(&g, m).max(0.0).sqrt())
}

/// σ_min of the rows `task` selects from any robot's pose Jacobian (`pose_dim` × n),
/// without allocating for m ≤ 3 (`sigma_min` on a selected copy beyond).
pub fn pose_rows_min_singular_value(
    full: &DMatrix<f64>,
    task: &impl crate::robot::TaskSpace,
) -> Result<f64> {
    let m = task.dim();
    for i in 0..m {
        if task.pose_row(i) >= full.nrows() {
            return Err(OsmcError::dim(
                "task row of the pose Jacobian",
                format!("< {}", full.nrows()),
                task.pose_row(i),
            ));
        }
    }
    if m <= 3 {
        let mut rows = [0usize; 3];
        for (i, r) in rows.iter_mut().enumerate().take(m) {
            *r = task.pose_row(i);
        }
        return Ok(gram_rows_min_singular_value(full, &rows[..m]));
    }
    let j = DMatrix::from_fn(m, full.ncols(), |i, c| full[(task.pose_row(i), c)]);
    matrix_sigma_min(&j)
}

fn gram_rows_min_singular_value(full: &DMatrix<f64>, rows: &[usize]) -> f64 {
    let m = rows.len();
    let mut g = [[0.0; 3]; 3];
    for a in 0..m {
        for b in a..m {
            let (ra, rb) = (full.row(rows[a]), full.row(rows[b]));
            let s = ra.dot(&rb);
            g[a][b] = s;
            g[b][a] = s;
        }
    }
    min_eigenvalue_gram(&g, m).max(0.0).sqrt()
}

/// λ_min of the symmetric positive semi-definite m × m leading block of `g`.
pub(crate) fn min_eigenvalue_gram(g: &[[f64; 3]; 3], m: usize) -> f64 {
    match m {
        1 => g[0][0],
        2 => {
            let (a, b, d) = (g[0][0], g[0][1], g[1][1]);
            let half_diff = 0.5 * (a - d);
            let lmax = 0.5 * (a + d) + (half_diff * half_diff + b * b).sqrt();
            if lmax > 0.0 {
                (a * d - b * b) / lmax
            } else {
                0.0
            }
        }
        _ => jacobi3_min_eigenvalue(*g),
    }
}

/// Smallest eigenvalue of a symmetric 3 × 3 matrix by cyclic Jacobi rotations.
fn jacobi3_min_eigenvalue(mut a: [[f64; 3]; 3]) -> f64 {
    let scale: f64 = (0..3)
        .map(|i| a[i][i].abs())
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    for _ in 0..MAX_JACOBI_SWEEPS {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off <= f64::EPSILON * f64::EPSILON * scale {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let apq = a[p][q];
            if apq == 0.0 {
                continue;
            }
            // Rotation that zeroes a[p][q] (the smaller root t keeps it stable).
            let theta = (a[q][q] - a[p][p]) / (2.0 * apq);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
        }
    }
    a[0][0].min(a[1][1]).min(a[2][2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SVD;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Agreement with nalgebra's SVD on well-conditioned random matrices.
    const SVD_TOL: f64 = 1e-12;

    #[test]
    fn matches_svd_on_random_matrices() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for m in 1..=3 {
            for n in [1, 2, 3, 5, 8] {
                for _ in 0..50 {
                    let j = DMatrix::from_fn(m, n, |_, _| rng.random_range(-1.0..1.0));
                    let sv = SVD::new(j.clone(), false, false).singular_values;
                    // m-th singular value, 0 when n < m (row-rank deficient).
                    let want = if n < m { 0.0 } else { sv.min() };
                    let got = min_singular_value(&j).expect("m <= 3");
                    let tol = if n < m {
                        1e-7
                    } else {
                        SVD_TOL * (1.0 + sv.max() * sv.max() / want.max(1e-3))
                    };
                    assert!((got - want).abs() <= tol, "m={m} n={n}: {got} vs {want}");
                }
            }
        }
    }

    #[test]
    fn exactly_singular_and_diagonal() {
        let j = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0]);
        assert!(min_singular_value(&j).expect("2 rows") < 1e-7);
        let d = DMatrix::from_row_slice(3, 3, &[3.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 2.0]);
        assert!((min_singular_value(&d).expect("3 rows") - 0.5).abs() < 1e-15);
        let e = min_singular_value(&DMatrix::zeros(4, 2)).expect_err("4 rows");
        assert!(matches!(e, OsmcError::DimensionMismatch { .. }), "{e}");
    }
}
