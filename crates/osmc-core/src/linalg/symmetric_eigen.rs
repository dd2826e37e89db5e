//! Symmetric eigendecomposition A = V diag(λ) Vᵀ by the cyclic Jacobi method (Golub &
//! Van Loan, *Matrix Computations*, 4th ed., §8.5.2–8.5.3), into preallocated buffers.
//!
//! nalgebra's `SymmetricEigen` allocates its results; the damping design (thesis eq.
//! 3.29) needs a matrix square root on every control step, so this solver works in place
//! for n ≤ 16. Each sweep applies one plane rotation per off-diagonal pair; convergence
//! is quadratic, so a handful of sweeps reach rounding for these sizes.

use crate::error::{OsmcError, Result, check_finite};
use nalgebra::DMatrix;

/// Sweeps after which the iteration stops even if the off-diagonal part has not reached
/// rounding level (never hit for finite input with n ≤ 16: quadratic convergence makes
/// 6–10 sweeps typical).
pub const JACOBI_MAX_SWEEPS: usize = 64;

/// Preallocated Jacobi eigen solver for symmetric n × n matrices.
#[derive(Debug, Clone)]
pub struct SymmetricEigen {
    a: DMatrix<f64>,
    vectors: DMatrix<f64>,
    values: Vec<f64>,
    sweeps: usize,
}

impl SymmetricEigen {
    /// Allocates a solver for n × n matrices.
    pub fn new(n: usize) -> Self {
        SymmetricEigen {
            a: DMatrix::zeros(n, n),
            vectors: DMatrix::identity(n, n),
            values: vec![0.0; n],
            sweeps: 0,
        }
    }

    /// The size n.
    pub fn dim(&self) -> usize {
        self.values.len()
    }

    /// Decomposes the symmetric part (A + Aᵀ)/2 of `m`. Errors on a wrong shape or a
    /// non-finite entry; never allocates.
    pub fn compute(&mut self, m: &DMatrix<f64>) -> Result<()> {
        let n = self.dim();
        if m.shape() != (n, n) {
            return Err(OsmcError::dim(
                "symmetric matrix",
                format!("({n}, {n})"),
                format!("{:?}", m.shape()),
            ));
        }
        check_finite("symmetric matrix", m.as_slice())?;
        for i in 0..n {
            for j in 0..n {
                self.a[(i, j)] = 0.5 * (m[(i, j)] + m[(j, i)]);
            }
        }
        self.vectors.fill_with_identity();
        let a = &mut self.a;
        let v = &mut self.vectors;
        let mut sweeps = 0;
        while sweeps < JACOBI_MAX_SWEEPS {
            let (mut off, mut total) = (0.0, 0.0);
            for i in 0..n {
                for j in 0..n {
                    let x = a[(i, j)] * a[(i, j)];
                    total += x;
                    if i != j {
                        off += x;
                    }
                }
            }
            // Relative criterion: the off-diagonal mass is at rounding level of ‖A‖_F².
            if off <= (f64::EPSILON * f64::EPSILON) * total || off == 0.0 {
                break;
            }
            sweeps += 1;
            for p in 0..n {
                for q in (p + 1)..n {
                    let apq = a[(p, q)];
                    if apq == 0.0 {
                        continue;
                    }
                    // Rotation that zeroes a_pq: cot 2θ = (a_qq − a_pp)/(2 a_pq),
                    // t = tan θ the smaller root (stable), c = cos θ, s = sin θ.
                    let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let s = t * c;
                    for k in 0..n {
                        let (akp, akq) = (a[(k, p)], a[(k, q)]);
                        a[(k, p)] = c * akp - s * akq;
                        a[(k, q)] = s * akp + c * akq;
                    }
                    for k in 0..n {
                        let (apk, aqk) = (a[(p, k)], a[(q, k)]);
                        a[(p, k)] = c * apk - s * aqk;
                        a[(q, k)] = s * apk + c * aqk;
                    }
                    a[(p, q)] = 0.0;
                    a[(q, p)] = 0.0;
                    for k in 0..n {
                        let (vkp, vkq) = (v[(k, p)], v[(k, q)]);
                        v[(k, p)] = c * vkp - s * vkq;
                        v[(k, q)] = s * vkp + c * vkq;
                    }
                }
            }
        }
        for i in 0..n {
            self.values[i] = a[(i, i)];
        }
        self.sweeps = sweeps;
        Ok(())
    }

    /// Eigenvalues λᵢ (unsorted; column i of [`Self::vectors`] belongs to λᵢ).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Orthonormal eigenvectors as columns.
    pub fn vectors(&self) -> &DMatrix<f64> {
        &self.vectors
    }

    /// Sweeps used by the last [`Self::compute`].
    pub fn sweeps(&self) -> usize {
        self.sweeps
    }

    /// The smallest eigenvalue.
    pub fn min_value(&self) -> f64 {
        self.values.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// The largest eigenvalue.
    pub fn max_value(&self) -> f64 {
        self.values
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// out = V diag(h(λ)) Vᵀ: a matrix function of the last decomposed matrix, e.g.
    /// h = √ for the square root, h(λ) = 1/λ for the inverse.
    pub fn apply_function(&self, h: impl Fn(f64) -> f64, out: &mut DMatrix<f64>) {
        let n = self.dim();
        for i in 0..n {
            for j in i..n {
                let mut s = 0.0;
                for k in 0..n {
                    s += self.vectors[(i, k)] * h(self.values[k]) * self.vectors[(j, k)];
                }
                out[(i, j)] = s;
                out[(j, i)] = s;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Reconstruction and orthogonality error allowed, relative to ‖A‖.
    const EIGEN_TOL: f64 = 1e-12;

    #[test]
    fn decomposes_random_symmetric_matrices() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for n in [1, 2, 3, 5, 9, 16] {
            let b = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
            let a = &b + b.transpose();
            let mut eig = SymmetricEigen::new(n);
            eig.compute(&a).expect("finite");
            let v = eig.vectors();
            let lam = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(eig.values()));
            let rec = v * lam * v.transpose();
            let scale = a.norm().max(1.0);
            assert!((rec - &a).amax() < EIGEN_TOL * scale, "n = {n}");
            assert!((v.transpose() * v - DMatrix::identity(n, n)).amax() < EIGEN_TOL);
            // Agrees with nalgebra's (allocating) solver.
            let mut want: Vec<f64> = a
                .clone()
                .symmetric_eigen()
                .eigenvalues
                .iter()
                .copied()
                .collect();
            let mut got = eig.values().to_vec();
            want.sort_by(f64::total_cmp);
            got.sort_by(f64::total_cmp);
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).abs() < EIGEN_TOL * scale, "n = {n}: {g} vs {w}");
            }
            assert!(eig.sweeps() < 20, "n = {n}: {} sweeps", eig.sweeps());
        }
    }

    #[test]
    fn square_root_squares_back_and_nan_is_refused() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let mut eig = SymmetricEigen::new(3);
        eig.compute(&a).expect("finite");
        let mut r = DMatrix::zeros(3, 3);
        eig.apply_function(f64::sqrt, &mut r);
        assert!((&r * &r - &a).amax() < EIGEN_TOL * 4.0);
        let mut bad = a.clone();
        bad[(1, 2)] = f64::NAN;
        assert!(matches!(
            eig.compute(&bad),
            Err(OsmcError::NonFinite { .. })
        ));
        assert!(matches!(
            eig.compute(&DMatrix::zeros(2, 2)),
            Err(OsmcError::DimensionMismatch { .. })
        ));
    }
}
