//! Allocation-free dense products and an LU solver for the ≤ 16-dimensional matrices of
//! the controllers. nalgebra's `gemm` hands matrices larger than 5 × 5 to
//! `matrixmultiply`, whose packing buffers are heap-allocated, so the control step uses
//! these plain loops instead. Shapes are the caller's responsibility (all buffers are
//! preallocated by the workspaces with the right shapes); they are debug-asserted.

use nalgebra::DMatrix;

/// out = a b.
pub(crate) fn mul(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    debug_assert_eq!(a.ncols(), b.nrows());
    debug_assert_eq!(out.shape(), (a.nrows(), b.ncols()));
    for i in 0..a.nrows() {
        for j in 0..b.ncols() {
            let mut s = 0.0;
            for k in 0..a.ncols() {
                s += a[(i, k)] * b[(k, j)];
            }
            out[(i, j)] = s;
        }
    }
}

/// out = a bᵀ.
pub(crate) fn mul_tr(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    debug_assert_eq!(a.ncols(), b.ncols());
    debug_assert_eq!(out.shape(), (a.nrows(), b.nrows()));
    for i in 0..a.nrows() {
        for j in 0..b.nrows() {
            let mut s = 0.0;
            for k in 0..a.ncols() {
                s += a[(i, k)] * b[(j, k)];
            }
            out[(i, j)] = s;
        }
    }
}

/// y = a x.
pub(crate) fn mat_vec(a: &DMatrix<f64>, x: &[f64], y: &mut [f64]) {
    debug_assert_eq!(a.ncols(), x.len());
    debug_assert_eq!(a.nrows(), y.len());
    for (i, yi) in y.iter_mut().enumerate() {
        let mut s = 0.0;
        for (k, xk) in x.iter().enumerate() {
            s += a[(i, k)] * xk;
        }
        *yi = s;
    }
}

/// y = aᵀ x.
pub(crate) fn tr_mat_vec(a: &DMatrix<f64>, x: &[f64], y: &mut [f64]) {
    debug_assert_eq!(a.nrows(), x.len());
    debug_assert_eq!(a.ncols(), y.len());
    for (j, yj) in y.iter_mut().enumerate() {
        let mut s = 0.0;
        for (k, xk) in x.iter().enumerate() {
            s += a[(k, j)] * xk;
        }
        *yj = s;
    }
}

/// Makes a square matrix exactly symmetric, (A + Aᵀ)/2, removing rounding asymmetry of
/// products such as J M⁻¹ Jᵀ before an eigendecomposition.
pub(crate) fn symmetrize(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    for i in 0..n {
        for j in (i + 1)..n {
            let v = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = v;
            a[(j, i)] = v;
        }
    }
}

/// LU factorisation with partial pivoting, P A = L U, in preallocated storage (n ≤ 16).
/// Used for J_a⁻¹ (feed-forward, resolvers); singularity is decided by the caller from
/// the smallest singular value *before* factorising, so `factor` only guards against
/// an exactly zero pivot.
#[derive(Debug, Clone)]
pub(crate) struct Lu {
    lu: DMatrix<f64>,
    perm: Vec<usize>,
}

impl Lu {
    pub(crate) fn new(n: usize) -> Self {
        Lu {
            lu: DMatrix::zeros(n, n),
            perm: vec![0; n],
        }
    }

    /// Factorises `a`; false when a pivot is exactly zero or not finite.
    pub(crate) fn factor(&mut self, a: &DMatrix<f64>) -> bool {
        let n = a.nrows();
        self.lu.copy_from(a);
        for (i, p) in self.perm.iter_mut().enumerate() {
            *p = i;
        }
        for k in 0..n {
            let mut piv = k;
            let mut best = self.lu[(k, k)].abs();
            for i in (k + 1)..n {
                let v = self.lu[(i, k)].abs();
                if v > best {
                    best = v;
                    piv = i;
                }
            }
            if best == 0.0 || !best.is_finite() {
                return false;
            }
            if piv != k {
                self.lu.swap_rows(piv, k);
                self.perm.swap(piv, k);
            }
            let d = self.lu[(k, k)];
            for i in (k + 1)..n {
                let l = self.lu[(i, k)] / d;
                self.lu[(i, k)] = l;
                for j in (k + 1)..n {
                    let u = self.lu[(k, j)];
                    self.lu[(i, j)] -= l * u;
                }
            }
        }
        true
    }

    /// x = A⁻¹ b, with `scratch` of length n.
    pub(crate) fn solve(&self, b: &[f64], x: &mut [f64]) {
        let n = self.lu.nrows();
        for i in 0..n {
            let mut s = b[self.perm[i]];
            for k in 0..i {
                s -= self.lu[(i, k)] * x[k];
            }
            x[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in (i + 1)..n {
                s -= self.lu[(i, k)] * x[k];
            }
            x[i] = s / self.lu[(i, i)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const TOL: f64 = 1e-12;

    fn random(rng: &mut ChaCha8Rng, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| rng.random_range(-1.0..1.0))
    }

    #[test]
    fn products_match_nalgebra() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let (a, b, c) = (
            random(&mut rng, 4, 7),
            random(&mut rng, 7, 3),
            random(&mut rng, 5, 7),
        );
        let mut out = DMatrix::zeros(4, 3);
        mul(&a, &b, &mut out);
        assert!((&out - &a * &b).amax() < TOL);
        let mut out = DMatrix::zeros(4, 5);
        mul_tr(&a, &c, &mut out);
        assert!((&out - &a * c.transpose()).amax() < TOL);
        let x: Vec<f64> = (0..7).map(|i| i as f64 - 3.0).collect();
        let mut y = vec![0.0; 4];
        mat_vec(&a, &x, &mut y);
        let want = &a * nalgebra::DVector::from_column_slice(&x);
        assert!(y.iter().zip(want.iter()).all(|(u, v)| (u - v).abs() < TOL));
        let z = [1.0, -2.0, 0.5, 3.0];
        let mut w = vec![0.0; 7];
        tr_mat_vec(&a, &z, &mut w);
        let want = a.transpose() * nalgebra::DVector::from_column_slice(&z);
        assert!(w.iter().zip(want.iter()).all(|(u, v)| (u - v).abs() < TOL));
    }

    #[test]
    fn lu_solves_and_refuses_zero_pivot() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for n in [1, 3, 8, 16] {
            let a = random(&mut rng, n, n);
            let xs: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut b = vec![0.0; n];
            mat_vec(&a, &xs, &mut b);
            let mut lu = Lu::new(n);
            assert!(lu.factor(&a));
            let mut x = vec![0.0; n];
            lu.solve(&b, &mut x);
            let err = x
                .iter()
                .zip(&xs)
                .map(|(u, v)| (u - v).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-9, "n = {n}: {err}");
        }
        let mut lu = Lu::new(2);
        assert!(!lu.factor(&DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 0.0, 0.0])));
    }
}
