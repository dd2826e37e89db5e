//! Batched evaluation over many configurations, for training data: K configurations
//! Q (K × n, row-major) in, K stacked results out, in parallel with rayon.
//!
//! The batch is cut into fixed chunks of [`BATCH_CHUNK`] rows; each chunk gets its own
//! robot workspace (one allocation per chunk, none per row). Results are written in place,
//! row-major: for K matrices of shape (a, b), entry (k, i, j) is at `k·a·b + i·b + j` —
//! exactly the layout of a C-contiguous NumPy array of shape (K, a, b).
//! Every entry of Q is checked first, so an error names the row (`Q[k]`) and column.

use crate::coords::SelfMotionCoordinates;
use crate::error::{OsmcError, Result};
use crate::linalg::singular::pose_rows_min_singular_value;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::robot::{RobotData, RobotModel, TaskSpace};
use crate::task::Task;
use nalgebra::DMatrix;
use rayon::prelude::*;

/// Rows per parallel work item (and per workspace).
pub const BATCH_CHUNK: usize = 256;

/// Checks that `qs` is K × n for the chain's n and finite; returns K.
pub fn check_configurations(chain: &impl RobotModel, what: &str, qs: &[f64]) -> Result<usize> {
    check_rows(chain.dof(), what, qs)
}

/// Checks that `qs` is K × n and finite; returns K.
pub fn check_rows(n: usize, what: &str, qs: &[f64]) -> Result<usize> {
    if !qs.len().is_multiple_of(n) {
        return Err(OsmcError::dim(
            what,
            format!("(K, {n})"),
            format!("{} numbers, not a multiple of {n}", qs.len()),
        ));
    }
    if let Some(i) = qs.iter().position(|x| !x.is_finite()) {
        return Err(OsmcError::NonFinite {
            what: format!("{what}[{}]", i / n),
            index: i % n,
            value: qs[i],
        });
    }
    Ok(qs.len() / n)
}

fn check_out(what: &str, out: &[f64], k: usize, per: usize) -> Result<()> {
    if out.len() != k * per {
        return Err(OsmcError::dim(what, k * per, out.len()));
    }
    Ok(())
}

/// Runs `f(ws, q, out_row)` for every row of `qs`, in parallel chunks with one workspace each.
fn for_each_row<R, F>(chain: &R, qs: &[f64], out: &mut [f64], per: usize, f: F) -> Result<()>
where
    R: RobotModel,
    F: Fn(&mut R::Workspace, &mut DMatrix<f64>, &[f64], &mut [f64]) -> Result<()> + Sync,
{
    let n = chain.dof();
    if qs.is_empty() {
        return Ok(());
    }
    qs.par_chunks(BATCH_CHUNK * n)
        .zip(out.par_chunks_mut(BATCH_CHUNK * per))
        .try_for_each(|(qc, oc)| {
            let mut ws = chain.workspace();
            let mut scratch = DMatrix::zeros(n, n);
            for (q, o) in qc.chunks_exact(n).zip(oc.chunks_exact_mut(per)) {
                f(&mut ws, &mut scratch, q, o)?;
            }
            Ok(())
        })
}

/// Task Jacobians J(q_k) (m × n each) of all rows of `qs` into `out` (K·m·n).
pub fn jacobians<R: RobotModel>(chain: &R, task: &Task, qs: &[f64], out: &mut [f64]) -> Result<()> {
    let (n, m) = (chain.dof(), task.dim());
    let task = &chain.task_rows(task)?;
    let k = check_configurations(chain, "Q", qs)?;
    check_out("jacobians output", out, k, m * n)?;
    for_each_row(chain, qs, out, m * n, |ws, _, q, o| {
        chain.stage_positions(ws, q);
        for r in 0..m {
            let row = task.pose_row(r);
            for j in 0..n {
                o[r * n + j] = ws.jacobian()[(row, j)];
            }
        }
        Ok(())
    })
}

/// Mass matrices M(q_k) (n × n each, CRBA) of all rows of `qs` into `out` (K·n·n).
pub fn mass_matrices<R: RobotModel>(chain: &R, qs: &[f64], out: &mut [f64]) -> Result<()> {
    let n = chain.dof();
    let k = check_configurations(chain, "Q", qs)?;
    check_out("mass matrices output", out, k, n * n)?;
    for_each_row(chain, qs, out, n * n, |ws, _, q, o| {
        chain.stage_positions(ws, q);
        chain.stage_mass(ws);
        for i in 0..n {
            for j in 0..n {
                o[i * n + j] = ws.mass()[(i, j)];
            }
        }
        Ok(())
    })
}

/// Inverse mass matrices M⁻¹(q_k) of all rows of `qs` into `out` (K·n·n), by a Cholesky
/// factorisation M = L Lᵀ and n triangular solves against the unit vectors. The result is
/// symmetrised ((A + Aᵀ)/2) so that it is exactly symmetric, as M⁻¹ is.
pub fn inverse_mass_matrices<R: RobotModel>(chain: &R, qs: &[f64], out: &mut [f64]) -> Result<()> {
    let n = chain.dof();
    let k = check_configurations(chain, "Q", qs)?;
    check_out("inverse mass matrices output", out, k, n * n)?;
    for_each_row(chain, qs, out, n * n, |ws, chol, q, o| {
        chain.stage_positions(ws, q);
        chain.stage_mass(ws);
        chol.copy_from(ws.mass());
        if !cholesky_in_place(chol) {
            return Err(OsmcError::NotPositiveDefinite {
                what: "mass matrix".into(),
            });
        }
        // Column j of M⁻¹ = L⁻ᵀ L⁻¹ e_j, solved in the output row itself (the M⁻¹ of one
        // row is symmetric, so its row-major and column-major layouts agree after the
        // symmetrisation below).
        for j in 0..n {
            let col = &mut o[j * n..(j + 1) * n];
            col.fill(0.0);
            col[j] = 1.0;
            cholesky_solve_in_place(chol, col);
        }
        for i in 0..n {
            for j in (i + 1)..n {
                let s = 0.5 * (o[i * n + j] + o[j * n + i]);
                o[i * n + j] = s;
                o[j * n + i] = s;
            }
        }
        Ok(())
    })
}

/// σ_min of the task Jacobian (the closed forms of [`pose_rows_min_singular_value`]) for all rows into `out` (K).
pub fn min_singular_values<R: RobotModel>(
    chain: &R,
    task: &Task,
    qs: &[f64],
    out: &mut [f64],
) -> Result<()> {
    let task = &chain.task_rows(task)?;
    let k = check_configurations(chain, "Q", qs)?;
    check_out("min singular values output", out, k, 1)?;
    for_each_row(chain, qs, out, 1, |ws, _, q, o| {
        chain.stage_positions(ws, q);
        o[0] = pose_rows_min_singular_value(ws.jacobian(), task)?;
        Ok(())
    })
}

/// ξ = φ(q_k) of self-motion coordinates for all rows of `qs` (K × n) into `out` (K·r),
/// in parallel chunks with one coordinate workspace each.
pub fn coordinate_values<C>(coords: &C, qs: &[f64], out: &mut [f64]) -> Result<()>
where
    C: SelfMotionCoordinates + Sync,
{
    let (n, r) = (coords.input_dim(), coords.output_dim());
    let k = check_rows(n, "Q", qs)?;
    check_out("coordinate values output", out, k, r)?;
    if k == 0 {
        return Ok(());
    }
    qs.par_chunks(BATCH_CHUNK * n)
        .zip(out.par_chunks_mut(BATCH_CHUNK * r))
        .try_for_each(|(qc, oc)| {
            let mut ws = coords.workspace();
            for (q, o) in qc.chunks_exact(n).zip(oc.chunks_exact_mut(r)) {
                coords.value(&mut ws, q, o)?;
            }
            Ok(())
        })
}

/// N(q_k) = ∂φ/∂q (r × n each) for all rows of `qs` into `out` (K·r·n, row-major).
pub fn coordinate_jacobians<C>(coords: &C, qs: &[f64], out: &mut [f64]) -> Result<()>
where
    C: SelfMotionCoordinates + Sync,
{
    let (n, r) = (coords.input_dim(), coords.output_dim());
    let k = check_rows(n, "Q", qs)?;
    check_out("coordinate jacobians output", out, k, r * n)?;
    if k == 0 {
        return Ok(());
    }
    qs.par_chunks(BATCH_CHUNK * n)
        .zip(out.par_chunks_mut(BATCH_CHUNK * r * n))
        .try_for_each(|(qc, oc)| {
            let mut ws = coords.workspace();
            let mut phi = vec![0.0; r];
            let mut jac = DMatrix::zeros(r, n);
            for (q, o) in qc.chunks_exact(n).zip(oc.chunks_exact_mut(r * n)) {
                coords.value_and_jacobian(&mut ws, q, &mut phi, &mut jac)?;
                for i in 0..r {
                    for j in 0..n {
                        o[i * n + j] = jac[(i, j)];
                    }
                }
            }
            Ok(())
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::singular::min_singular_value;
    use crate::planar::chain::{Link, PlanarChain, Workspace};
    use crate::planar::dynamics::crba;
    use crate::planar::kinematics::task_jacobian;
    use crate::task::Task;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Batched and single-call results come from the same code: equal to round-off.
    const SAME: f64 = 1e-14;
    /// M⁻¹ M = 1 for the well-conditioned mass matrices of these chains.
    const INVERSE_TOL: f64 = 1e-11;

    fn random_chain(rng: &mut ChaCha8Rng, n: usize) -> PlanarChain {
        let links = (0..n)
            .map(|_| {
                let l = rng.random_range(0.2..1.0);
                Link {
                    length: l,
                    mass: rng.random_range(0.3..2.0),
                    com: [rng.random_range(0.0..l), rng.random_range(-0.1..0.1)],
                    inertia: rng.random_range(0.01..0.2),
                }
            })
            .collect();
        PlanarChain::new(links, 9.81).expect("valid")
    }

    #[test]
    fn batched_equals_looped() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for n in [1, 3, 5] {
            let chain = random_chain(&mut rng, n);
            // More than one chunk, and a ragged last chunk.
            let k = BATCH_CHUNK * 2 + 17;
            let qs: Vec<f64> = (0..k * n).map(|_| rng.random_range(-3.0..3.0)).collect();
            let task = Task::parse("xy").expect("valid");
            let (m, mut ws) = (task.dim(), Workspace::new(&chain));
            let mut jac = vec![0.0; k * m * n];
            let mut mass = vec![0.0; k * n * n];
            let mut minv = vec![0.0; k * n * n];
            let mut sig = vec![0.0; k];
            jacobians(&chain, &task, &qs, &mut jac).expect("valid");
            mass_matrices(&chain, &qs, &mut mass).expect("valid");
            inverse_mass_matrices(&chain, &qs, &mut minv).expect("valid");
            min_singular_values(&chain, &task, &qs, &mut sig).expect("valid");
            let mut jt = DMatrix::zeros(m, n);
            for (r, q) in qs.chunks_exact(n).enumerate() {
                task_jacobian(&chain, &mut ws, q, &task, &mut jt).expect("valid");
                for i in 0..m {
                    for j in 0..n {
                        assert!((jac[r * m * n + i * n + j] - jt[(i, j)]).abs() <= SAME);
                    }
                }
                assert!((sig[r] - min_singular_value(&jt).expect("m<=3")).abs() <= SAME);
                let mm = crba(&chain, &mut ws, q).expect("valid").clone();
                let inv = DMatrix::from_row_slice(n, n, &minv[r * n * n..(r + 1) * n * n]);
                let prod = &inv * &mm;
                for i in 0..n {
                    for j in 0..n {
                        assert!((mass[r * n * n + i * n + j] - mm[(i, j)]).abs() <= SAME);
                        let want = if i == j { 1.0 } else { 0.0 };
                        assert!((prod[(i, j)] - want).abs() <= INVERSE_TOL, "n={n}");
                    }
                }
            }
        }
    }

    #[test]
    fn bad_batches_name_row_and_column() {
        let chain = PlanarChain::thesis(3).expect("valid");
        let mut qs = vec![0.1; 12];
        qs[7] = f64::NAN;
        let mut out = vec![0.0; 4 * 9];
        let e = mass_matrices(&chain, &qs, &mut out).expect_err("NaN");
        assert!(
            matches!(e, OsmcError::NonFinite { ref what, index: 1, .. } if what == "Q[2]"),
            "{e}"
        );
        let e = mass_matrices(&chain, &qs[..11], &mut out).expect_err("ragged");
        assert!(matches!(e, OsmcError::DimensionMismatch { .. }), "{e}");
        let e = mass_matrices(&chain, &[0.0; 12], &mut out[..5]).expect_err("short output");
        assert!(matches!(e, OsmcError::DimensionMismatch { .. }), "{e}");
        assert!(mass_matrices(&chain, &[], &mut []).is_ok());
    }

    #[test]
    fn batched_coordinates_equal_looped() {
        use crate::coords::Mlp;
        let mlp = Mlp::random(&[4, 16, 16, 2], 9).expect("valid sizes");
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let k = BATCH_CHUNK + 31;
        let qs: Vec<f64> = (0..k * 4).map(|_| rng.random_range(-3.0..3.0)).collect();
        let (mut val, mut jac) = (vec![0.0; k * 2], vec![0.0; k * 8]);
        coordinate_values(&mlp, &qs, &mut val).expect("valid");
        coordinate_jacobians(&mlp, &qs, &mut jac).expect("valid");
        let mut ws = mlp.workspace();
        let (mut phi, mut nj) = (vec![0.0; 2], DMatrix::zeros(2, 4));
        for (r, q) in qs.chunks_exact(4).enumerate() {
            mlp.value_and_jacobian(&mut ws, q, &mut phi, &mut nj)
                .expect("valid");
            for i in 0..2 {
                assert!((val[r * 2 + i] - phi[i]).abs() <= SAME);
                for j in 0..4 {
                    assert!((jac[r * 8 + i * 4 + j] - nj[(i, j)]).abs() <= SAME);
                }
            }
        }
        let e = coordinate_values(&mlp, &qs[..7], &mut val).expect_err("ragged");
        assert!(matches!(e, OsmcError::DimensionMismatch { .. }), "{e}");
    }
}
