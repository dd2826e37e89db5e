//! The one home of osmc's linear algebra: small dense solvers (n ≤ 16) that work in place
//! on preallocated nalgebra buffers, so no control step allocates (nalgebra's own
//! decompositions return new matrices, and its `gemm` allocates packing buffers above
//! 5 × 5). Each file is one solver with its own tests against nalgebra's allocating
//! routines:
//!
//! * `cholesky` — A = L Lᵀ and the two triangular solves (mass matrices);
//! * `dense` — products and an LU with partial pivoting (J_a⁻¹);
//! * [`symmetric_eigen`] — cyclic Jacobi for symmetric matrices (damping design, Λ, and
//!   σ_min = √λ_min(A Aᵀ) of any m × n matrix with m ≤ n — the controllers' σ_min);
//! * [`singular`] — σ_min of task Jacobians with ≤ 3 rows in closed form (the sampler's
//!   and the Python batch calls' σ_min), falling back to the Jacobi route beyond.

pub(crate) mod cholesky;
pub(crate) mod dense;
pub mod singular;
pub mod symmetric_eigen;

pub(crate) use cholesky::{cholesky_in_place, cholesky_solve_in_place};
