//! Diagnostics of a closed-loop state that a controller does not report itself: the
//! task-acceleration decomposition of eq. 6.5 from the chain quantities, and σ_min of an
//! augmented Jacobian. Used by the simulator's log and reachable from Python.
//!
//! For a command u with self-motion part u_self:
//!
//! * dynamic loop (u = τ): ẍ_err = J M⁻¹ τ_self, ẍ_curv = J̇ q̇, ẍ_CC = J M⁻¹ C q̇;
//! * first-order loop (u = q̇): ẍ_err = J q̇_self (the task velocity the self-motion
//!   command causes), ẍ_curv = ẍ_CC = 0.

use crate::control::controller::TaskAccelerations;
use crate::error::{OsmcError, Result, check_vec};
use crate::linalg::dense::mat_vec;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::planar::chain::PlanarChain;
use crate::robot::{RobotModel, TaskRows, TaskSpace};
use nalgebra::DMatrix;

/// Preallocated evaluation of the eq. 6.5 decomposition for one robot and task; written
/// against [`RobotModel`], so any robot model gets it.
#[derive(Debug)]
pub struct AccelerationDecomposition<R: RobotModel = PlanarChain, T: TaskSpace = TaskRows> {
    ws: R::Workspace,
    task: T,
    j: DMatrix<f64>,
    chol: DMatrix<f64>,
    col: Vec<f64>,
    pose: Vec<f64>,
    xdd_err: Vec<f64>,
    xdd_curv: Vec<f64>,
    xdd_cc: Vec<f64>,
}

impl<R: RobotModel, T: TaskSpace> AccelerationDecomposition<R, T> {
    /// Allocates the buffers.
    pub fn new(robot: &R, task: T) -> Self {
        let (n, m) = (robot.dof(), task.dim());
        AccelerationDecomposition {
            ws: robot.workspace(),
            task,
            j: DMatrix::zeros(m, n),
            chol: DMatrix::zeros(n, n),
            col: vec![0.0; n],
            pose: vec![0.0; robot.pose_dim()],
            xdd_err: vec![0.0; m],
            xdd_curv: vec![0.0; m],
            xdd_cc: vec![0.0; m],
        }
    }

    fn check(&self, robot: &R, q: &[f64], qd: &[f64], u_self: &[f64]) -> Result<()> {
        let n = robot.dof();
        if self.col.len() != n || self.pose.len() != robot.pose_dim() {
            return Err(OsmcError::dim("decomposition workspace", n, self.col.len()));
        }
        check_vec("q", q, n)?;
        check_vec("qd", qd, n)?;
        check_vec("self-motion command", u_self, n)
    }

    /// The dynamic loop's decomposition at (q, q̇) for the self-motion torque τ_self (n).
    /// Allocation-free.
    pub fn dynamic(
        &mut self,
        robot: &R,
        q: &[f64],
        qd: &[f64],
        tau_self: &[f64],
    ) -> Result<TaskAccelerations<'_>> {
        self.check(robot, q, qd, tau_self)?;
        robot.task_jacobian(&mut self.ws, q, &self.task, &mut self.j)?;
        self.chol.copy_from(robot.mass_matrix(&mut self.ws, q)?);
        if !cholesky_in_place(&mut self.chol) {
            return Err(OsmcError::NotPositiveDefinite {
                what: "mass matrix".into(),
            });
        }
        // ẍ_err = J M⁻¹ τ_self
        self.col.copy_from_slice(tau_self);
        cholesky_solve_in_place(&self.chol, &mut self.col);
        mat_vec(&self.j, &self.col, &mut self.xdd_err);
        // ẍ_curv = J̇ q̇ (task rows)
        robot.pose_jacobian_dot_times(&mut self.ws, q, qd, &mut self.pose)?;
        for (i, o) in self.xdd_curv.iter_mut().enumerate() {
            *o = self.pose[self.task.pose_row(i)];
        }
        // ẍ_CC = J M⁻¹ C q̇
        let c = robot.coriolis_matrix(&mut self.ws, q, qd)?;
        mat_vec(c, qd, &mut self.col);
        cholesky_solve_in_place(&self.chol, &mut self.col);
        mat_vec(&self.j, &self.col, &mut self.xdd_cc);
        Ok(self.view())
    }

    /// The first-order loop's decomposition at q for the self-motion velocity q̇_self (n).
    /// Allocation-free.
    pub fn kinematic(
        &mut self,
        robot: &R,
        q: &[f64],
        qd_self: &[f64],
    ) -> Result<TaskAccelerations<'_>> {
        self.check(robot, q, qd_self, qd_self)?;
        robot.task_jacobian(&mut self.ws, q, &self.task, &mut self.j)?;
        mat_vec(&self.j, qd_self, &mut self.xdd_err);
        self.xdd_curv.fill(0.0);
        self.xdd_cc.fill(0.0);
        Ok(self.view())
    }

    fn view(&self) -> TaskAccelerations<'_> {
        TaskAccelerations {
            xdd_err: &self.xdd_err,
            xdd_curv: &self.xdd_curv,
            xdd_cc: &self.xdd_cc,
        }
    }
}

/// σ_min of an m × n matrix with m ≤ n (e.g. J_a = [J; N]) as √λ_min(A Aᵀ): the linear
/// algebra's [`crate::linalg::singular::matrix_sigma_min`], under the name the logs use.
pub fn augmented_sigma_min(a: &DMatrix<f64>) -> Result<f64> {
    crate::linalg::singular::matrix_sigma_min(a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planar::chain::Workspace;
    use crate::planar::dynamics;

    /// Agreement with the dense route through the public algorithms.
    const TOL: f64 = 1e-12;

    #[test]
    fn dynamic_decomposition_matches_dense_formulas() {
        let chain = PlanarChain::thesis(3).expect("chain");
        let task = crate::task::Task::parse("xy").expect("task");
        let (q, qd, tau) = ([0.3, -0.4, 0.9], [0.2, 0.5, -0.7], [0.1, -0.3, 0.2]);
        let mut d = AccelerationDecomposition::new(&chain, chain.task_rows(&task).expect("rows"));
        let got = d.dynamic(&chain, &q, &qd, &tau).expect("decomposition");
        let (err, curv, cc) = (
            got.xdd_err.to_vec(),
            got.xdd_curv.to_vec(),
            got.xdd_cc.to_vec(),
        );
        let mut ws = Workspace::new(&chain);
        let m = dynamics::crba(&chain, &mut ws, &q).expect("M").clone();
        let minv = m.try_inverse().expect("invertible");
        let c = dynamics::coriolis_matrix(&chain, &mut ws, &q, &qd)
            .expect("C")
            .clone();
        let mut j = DMatrix::zeros(2, 3);
        crate::planar::kinematics::task_jacobian(&chain, &mut ws, &q, &task, &mut j).expect("J");
        let jdq = crate::planar::kinematics::jacobian_dot_times_qdot(&chain, &mut ws, &q, &qd)
            .expect("J̇q̇");
        let qdv = nalgebra::DVector::from_column_slice(&qd);
        let want_err = &j * &minv * nalgebra::DVector::from_column_slice(&tau);
        let want_cc = &j * &minv * (&c * &qdv);
        for i in 0..2 {
            assert!((err[i] - want_err[i]).abs() < TOL);
            assert!((cc[i] - want_cc[i]).abs() < TOL);
            assert!((curv[i] - jdq[i]).abs() < TOL);
        }
        let k = d.kinematic(&chain, &q, &tau).expect("kinematic");
        let want = &j * nalgebra::DVector::from_column_slice(&tau);
        assert!((k.xdd_err[0] - want[0]).abs() < TOL && k.xdd_cc == [0.0, 0.0]);
    }

    #[test]
    fn sigma_min_agrees_with_the_svd() {
        let a = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 0.5, -0.3, 0.8, 1.1]);
        let want = a
            .clone()
            .svd(false, false)
            .singular_values
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        assert!((augmented_sigma_min(&a).expect("sigma") - want).abs() < TOL);
        assert!(augmented_sigma_min(&DMatrix::zeros(4, 3)).is_err());
    }
}
