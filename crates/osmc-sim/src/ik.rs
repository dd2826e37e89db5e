//! Inverse kinematics for the initial state: Newton iterations on the task (damped
//! pseudo-inverse, the minimum-norm step) or on the augmented coordinates (J_a⁻¹).

use crate::coordinates::DynCoords;
use nalgebra::{DMatrix, DVector};
use osmc_core::coords::SelfMotionCoordinates;
use osmc_core::{PlanarChain, Task, Workspace, kinematics};

/// Converged when the residual norm falls below this.
pub const IK_TOLERANCE: f64 = 1e-12;
/// Iteration budget.
pub const IK_MAX_ITER: usize = 500;
/// Damping of the pseudo-inverse step (keeps steps bounded near singularities).
const IK_DAMPING: f64 = 1e-6;
/// Largest joint step per iteration (rad).
const IK_MAX_STEP: f64 = 0.2;

/// Solves f(q) = x0 (and φ(q) = ξ0 if given) from `q_guess`. Returns q and the final
/// residual norm (the caller decides whether it is acceptable).
pub fn solve(
    chain: &PlanarChain,
    task: &Task,
    coords: Option<&DynCoords>,
    x0: &[f64],
    xi0: Option<&[f64]>,
    q_guess: &[f64],
) -> osmc_core::Result<(Vec<f64>, f64)> {
    let n = chain.dof();
    let m = task.dim();
    let mut ws = Workspace::new(chain);
    let mut q = DVector::from_column_slice(q_guess);
    let mut cws = coords.map(|c| c.workspace());
    let r = n - m;
    let mut xi = vec![0.0; r];
    let mut nj = DMatrix::zeros(r, n);
    let mut res = f64::INFINITY;
    for _ in 0..IK_MAX_ITER {
        let pose = kinematics::forward_kinematics(chain, &mut ws, q.as_slice())?;
        let jfull = kinematics::jacobian(chain, &mut ws, q.as_slice())?.clone();
        let mut j = DMatrix::zeros(m, n);
        kinematics::select_task_rows(task, &jfull, &mut j)?;
        let mut e = DVector::zeros(m);
        for (i, row) in task.rows().enumerate() {
            e[i] = x0[i] - pose[row];
        }
        let step = match (xi0, coords, cws.as_mut()) {
            (Some(xi0), Some(c), Some(cws)) => {
                c.value_and_jacobian(cws, q.as_slice(), &mut xi, &mut nj)?;
                let mut ea = DVector::zeros(n);
                ea.rows_mut(0, m).copy_from(&e);
                for i in 0..r {
                    ea[m + i] = xi0[i] - xi[i];
                }
                res = ea.norm();
                let mut ja = DMatrix::zeros(n, n);
                ja.rows_mut(0, m).copy_from(&j);
                ja.rows_mut(m, r).copy_from(&nj);
                match ja.lu().solve(&ea) {
                    Some(s) => s,
                    None => break,
                }
            }
            _ => {
                res = e.norm();
                let jjt = &j * j.transpose() + DMatrix::identity(m, m) * IK_DAMPING;
                match jjt.cholesky() {
                    Some(ch) => j.transpose() * ch.solve(&e),
                    None => break,
                }
            }
        };
        if res < IK_TOLERANCE {
            break;
        }
        let norm = step.amax();
        let scale = if norm > IK_MAX_STEP {
            IK_MAX_STEP / norm
        } else {
            1.0
        };
        q += step * scale;
    }
    Ok((q.as_slice().to_vec(), res))
}
