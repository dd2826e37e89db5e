//! The task-space quantities the controllers work with, as checked calls on any
//! [`RobotModel`]: the task vector x(q) (the pose rows a [`Task`] selects — planar (x, y, φ),
//! spatial the tip position and the rotation vector log(R)), the task error x(q) ⊖ x_d
//! ([`RobotModel::task_error`]: the difference, and log(R R_dᵀ) on SO(3) for orientation) and
//! its Jacobian ∂(x(q) ⊖ x_d)/∂q ([`RobotModel::task_error_jacobian`]). Each allocates its
//! result: a set-up or analysis call, not a control step (the controllers run the same stages
//! on their preallocated workspaces).

use crate::error::{OsmcError, Result, check_vec};
use crate::robot::{RobotData, RobotModel, TaskRows};
use crate::task::Task;
use nalgebra::DMatrix;

/// The resolved task after checking q (n, finite) and the workspace, with stage 1 run at q.
fn staged<R: RobotModel>(
    robot: &R,
    ws: &mut R::Workspace,
    q: &[f64],
    task: &Task,
) -> Result<TaskRows> {
    let rows = robot.task_rows(task)?;
    check_vec("q", q, robot.dof())?;
    robot.check_workspace(ws)?;
    robot.stage_positions(ws, q);
    Ok(rows)
}

/// x(q) in the rows of `task` (m): what the controllers compare with their set points.
pub fn task_vector<R: RobotModel>(
    robot: &R,
    ws: &mut R::Workspace,
    q: &[f64],
    task: &Task,
) -> Result<Vec<f64>> {
    let rows = staged(robot, ws, q, task)?;
    let mut x = vec![0.0; task.dim()];
    robot.staged_task_pose(ws, &rows, &mut x);
    Ok(x)
}

fn error_at<R: RobotModel>(
    robot: &R,
    ws: &mut R::Workspace,
    q: &[f64],
    x_d: &[f64],
    task: &Task,
) -> Result<(TaskRows, Vec<f64>)> {
    let rows = staged(robot, ws, q, task)?;
    check_vec("x_d", x_d, task.dim())?;
    let mut x = vec![0.0; task.dim()];
    robot.staged_task_pose(ws, &rows, &mut x);
    let mut e = vec![0.0; task.dim()];
    robot.task_error(&rows, &x, x_d, &mut e);
    if let Some(i) = e.iter().position(|v| !v.is_finite()) {
        return Err(OsmcError::NonFinite {
            what: "task error x(q) ⊖ x_d (x_d too large)".into(),
            index: i,
            value: e[i],
        });
    }
    Ok((rows, e))
}

/// x(q) ⊖ x_d (m): x − x_d in position rows (and a planar φ), log(R(q) R_dᵀ) in the
/// orientation rows of a spatial task (R_d = exp of x_d's rotation vector): the error every
/// controller feeds back, continuous where R and R_d are close even when their rotation
/// vectors are far apart (rotations near a half turn).
pub fn task_error<R: RobotModel>(
    robot: &R,
    ws: &mut R::Workspace,
    q: &[f64],
    x_d: &[f64],
    task: &Task,
) -> Result<Vec<f64>> {
    Ok(error_at(robot, ws, q, x_d, task)?.1)
}

/// ∂(x(q) ⊖ x_d)/∂q (m × n): the task rows of the pose Jacobian, the orientation rows
/// mapped through the inverse left Jacobian of SO(3) at the error (exact; the controllers
/// use the pose Jacobian itself, the limit as the error vanishes).
pub fn task_error_jacobian<R: RobotModel>(
    robot: &R,
    ws: &mut R::Workspace,
    q: &[f64],
    x_d: &[f64],
    task: &Task,
) -> Result<DMatrix<f64>> {
    let (rows, e) = error_at(robot, ws, q, x_d, task)?;
    let mut j = DMatrix::zeros(task.dim(), robot.dof());
    crate::planar::kinematics::select_task_rows(&rows, ws.jacobian(), &mut j)?;
    let mut out = DMatrix::zeros(task.dim(), robot.dof());
    robot.task_error_jacobian(&rows, &e, &j, &mut out);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PlanarChain;
    use crate::spatial::urdf::{EXAMPLE_URDF, parse_spatial_urdf};

    /// Central differences of the error against its Jacobian.
    const FD_TOL: f64 = 1e-6;

    fn fd_check<R: RobotModel>(robot: &R, q: &[f64], x_d: &[f64], task: &Task) {
        let mut ws = robot.workspace();
        let j = task_error_jacobian(robot, &mut ws, q, x_d, task).expect("jacobian");
        let h = 1e-6;
        for c in 0..robot.dof() {
            let mut qp = q.to_vec();
            let mut qm = q.to_vec();
            qp[c] += h;
            qm[c] -= h;
            let ep = task_error(robot, &mut ws, &qp, x_d, task).expect("e+");
            let em = task_error(robot, &mut ws, &qm, x_d, task).expect("e-");
            for r in 0..task.dim() {
                let fd = (ep[r] - em[r]) / (2.0 * h);
                assert!(
                    (fd - j[(r, c)]).abs() < FD_TOL * (1.0 + fd.abs()),
                    "{task}: row {r} column {c}: {fd} vs {}",
                    j[(r, c)]
                );
            }
        }
    }

    #[test]
    fn the_error_jacobian_is_the_derivative_of_the_error() {
        let planar = PlanarChain::thesis(3).expect("chain");
        let q = [0.3, -0.4, 0.9];
        fd_check(
            &planar,
            &q,
            &[0.2, 0.5, -2.0],
            &Task::parse("xyphi").expect("task"),
        );
        let arm = parse_spatial_urdf(EXAMPLE_URDF, None).expect("urdf");
        let q: Vec<f64> = (0..arm.dof()).map(|i| 0.3 - 0.2 * i as f64).collect();
        let mut ws = arm.workspace();
        let pose = Task::parse("pose").expect("task");
        let x = task_vector(&arm, &mut ws, &q, &pose).expect("x");
        assert!(
            task_error(&arm, &mut ws, &q, &x, &pose)
                .expect("e")
                .iter()
                .all(|v| v.abs() < 1e-12)
        );
        let mut x_d = x.clone();
        x_d[0] += 0.1;
        x_d[3] += 0.5;
        x_d[5] -= 0.7;
        fd_check(&arm, &q, &x_d, &pose);
        fd_check(&arm, &q, &x_d[..3], &Task::parse("xyz").expect("task"));
    }
}
