//! The one home of osmc's linear algebra: small dense solvers (n ≤ 16) that work in place
//! on preallocated nalgebra buffers, so no control step allocates (nalgebra's own
//! decompositions return new matrices, and its `gemm` allocates packing buffers above
//! 5 × 5). Each file is one solver with its own tests against nalgebra's allocating
//! routines:
//!
//! * `cholesky` — A = L Lᵀ and the two triangular solves (mass matrices);
//! * `dense` — products and an LU with partial pivoting (J_a⁻¹);
//! * [`symmetric_eigen`] — cyclic Jacobi for symmetric matrices (damping design, matrix
//!   functions of Λ);
//! * [`singular`] — the one σ_min = √λ_min(A Aᵀ) of any m × n matrix with m ≤ n: closed
//!   forms for m ≤ 3, the Jacobi solver beyond. Controllers, sampler, domain checks, batch
//!   and Python calls all use it.

pub(crate) mod cholesky;
pub(crate) mod dense;
pub mod singular;
pub mod symmetric_eigen;

pub(crate) use cholesky::{cholesky_in_place, cholesky_solve_in_place};
