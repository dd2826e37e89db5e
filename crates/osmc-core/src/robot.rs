//! The robot-model seam: what the algorithms need from a robot, as a trait that
//! [`PlanarChain`](crate::PlanarChain) and [`SpatialChain`](crate::spatial::SpatialChain)
//! implement (Pinocchio's
//! `ModelTpl`/`DataTpl` split, Featherstone's algorithms per file). A model has a pose of
//! `pose_dim` coordinates (planar: x, y, φ; spatial: position and orientation), and a
//! [`TaskSpace`] selects the rows of that pose that a task controls, so task spaces are
//! not tied to (x, y, φ).
//!
//! Everything is Model/Data: the model is immutable, results land in its workspace and no
//! call allocates once the workspace exists.

use crate::coords::Coordinates;
use crate::coords::weights::RobotRecord;
use crate::error::{OsmcError, Result};
use crate::task::{MAX_TASK_DIM, Task, TaskAxis};
use nalgebra::{DMatrix, DVector};

/// The largest number of joints a robot model may have (the in-place linear algebra is
/// sized for it).
pub const MAX_DOF: usize = 16;

/// Standard gravity (m/s²), the default of every constructor.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// Relative tolerance when a model file's robot record is compared with a robot
/// ([`RobotModel::check_record`]): the record's numbers went through JSON and f64.
pub const RECORD_MATCH_RTOL: f64 = 1e-6;

/// Absolute tolerance (m) on a recorded tip position ([`RobotModel::check_record`]).
pub const RECORD_MATCH_ATOL_M: f64 = 1e-6;

/// `a` and `b` agree to [`RECORD_MATCH_RTOL`] (relative, floored at 1e-12).
pub(crate) fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= RECORD_MATCH_RTOL * a.abs().max(b.abs()).max(1e-12)
}

/// A task space: an ordered selection of the rows of a robot's pose.
pub trait TaskSpace: Send + Sync {
    /// m, the number of task coordinates.
    fn dim(&self) -> usize;
    /// The pose row of task coordinate i (0-based), for i < m.
    fn pose_row(&self, i: usize) -> usize;
}

/// A [`Task`] resolved against one robot: the pose row of each task coordinate (what
/// [`RobotModel::task_rows`] returns and the algorithms select with).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TaskRows {
    rows: [usize; MAX_TASK_DIM],
    len: usize,
}

impl TaskRows {
    /// The rows in task order.
    pub fn rows(&self) -> &[usize] {
        &self.rows[..self.len]
    }
}

impl TaskSpace for TaskRows {
    fn dim(&self) -> usize {
        self.len
    }
    fn pose_row(&self, i: usize) -> usize {
        self.rows[i]
    }
}

/// What a robot model's staged evaluation leaves in its workspace (Pinocchio's `Data`
/// fields), each valid after the [`RobotModel`] stage that fills it.
pub trait RobotData {
    /// The pose Jacobian (`pose_dim` × n), after [`RobotModel::stage_positions`].
    fn jacobian(&self) -> &DMatrix<f64>;
    /// J̇(q, q̇) of the pose (`pose_dim` × n), after [`RobotModel::stage_velocities`].
    fn jacobian_dot(&self) -> &DMatrix<f64>;
    /// M(q) (n × n), after [`RobotModel::stage_mass`].
    fn mass(&self) -> &DMatrix<f64>;
    /// C(q, q̇) with Ṁ = C + Cᵀ (n × n), after [`RobotModel::stage_coriolis`].
    fn coriolis(&self) -> &DMatrix<f64>;
    /// g(q) (n), after [`RobotModel::stage_gravity`].
    fn gravity(&self) -> &DVector<f64>;
}

/// A serial robot as the algorithms see it.
///
/// Two levels, as in Pinocchio: checked calls (`tip_pose`, `mass_matrix`, …) that
/// validate their inputs, and the unchecked *stages* the controllers chain inside one
/// step (`stage_positions`, then `stage_velocities`, `stage_mass`, `stage_coriolis`,
/// `stage_gravity`), whose results are read through [`RobotData`]. A caller of the stages
/// has validated q and q̇ (length n, finite) and the workspace
/// ([`RobotModel::check_workspace`]); the stages never fail and never allocate.
pub trait RobotModel: Clone + Send + Sync + std::fmt::Debug + 'static {
    /// The preallocated data of one evaluation.
    type Workspace: RobotData + Clone + Send + std::fmt::Debug;

    /// n, the number of joints.
    fn dof(&self) -> usize;
    /// The size of the tip pose (planar 3, spatial 6).
    fn pose_dim(&self) -> usize;
    /// Allocates a workspace.
    fn workspace(&self) -> Self::Workspace;

    /// The row of `axis` in this model's pose, or `None` when the model has no such axis
    /// (a planar chain has x, y, φ at rows 0, 1, 2).
    fn pose_row(&self, axis: TaskAxis) -> Option<usize>;

    /// Refuses a task (already resolved to rows) this model cannot control, e.g. a partial
    /// orientation; every axis the model has is accepted by default.
    fn check_task(&self, _task: &Task, _rows: &TaskRows) -> Result<()> {
        Ok(())
    }

    /// The task error e = x ⊖ x_d of two task vectors (m each) into `out`: x − x_d by
    /// default; a model with orientation rows returns the rotation error there (for a
    /// spatial chain log(R R_dᵀ), the world-frame rotation vector taking R_d to R), so that
    /// ė = J q̇ − ẋ_d with the pose Jacobian's angular-velocity rows. Allocation-free.
    fn task_error(&self, task: &TaskRows, x: &[f64], x_d: &[f64], out: &mut [f64]) {
        for i in 0..task.dim() {
            out[i] = x[i] - x_d[i];
        }
    }

    /// ∂(x(q) ⊖ x_d)/∂q, the Jacobian of [`RobotModel::task_error`] (m × n) into `out`,
    /// from the error `error` = x(q) ⊖ x_d and the task rows `jacobian` of the pose Jacobian
    /// (m × n): `jacobian` itself by default (e = x − x_d); a model with orientation rows
    /// maps their angular velocity through the inverse left Jacobian of SO(3) there,
    /// ė = J_l⁻¹(e) ω (the controllers take ė ≈ J q̇, exact as e → 0). Allocation-free.
    fn task_error_jacobian(
        &self,
        _task: &TaskRows,
        _error: &[f64],
        jacobian: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
    ) {
        out.copy_from(jacobian);
    }

    /// The task vector x₀ ⊕ δ displaced by an offset δ (m each) into `out`, the inverse of
    /// [`RobotModel::task_error`] (`task_error(x₀ ⊕ δ, x₀) = δ`): x₀ + δ by default; a model
    /// with orientation rows rotates there, R = exp(δ_rot) R₀ (δ_rot a world-frame rotation
    /// vector), and writes log(R). What a scenario's set-point offset `dx` means.
    fn task_offset(&self, task: &TaskRows, x0: &[f64], delta: &[f64], out: &mut [f64]) {
        for i in 0..task.dim() {
            out[i] = x0[i] + delta[i];
        }
    }

    /// A task set point x in the coordinates the prefilter (eq. 6.13) shapes it in, around
    /// the initial set point x₀ (m each, into `out`): x itself by default and on position
    /// rows; a model with orientation rows writes s = log(R R₀ᵀ) there, the rotation from R₀ —
    /// continuous across the half turn where rotation vectors jump, and a vector space in
    /// which a second-order filter means something. [`Self::trajectory_from_chart`] inverts it.
    fn trajectory_chart(&self, task: &TaskRows, x0: &[f64], x: &[f64], out: &mut [f64]) {
        let _ = x0;
        out[..task.dim()].copy_from_slice(&x[..task.dim()]);
    }

    /// The desired pose, velocity and acceleration (`out`: x_d, ẋ_d, ẍ_d, m each) of a
    /// filtered chart trajectory s, ṡ, s̈ ([`Self::trajectory_chart`]): copies by default and
    /// on position rows; orientation rows R_d = exp(s) R₀ written as log(R_d), the angular
    /// velocity ω_d = J_l(s) ṡ and acceleration ω̇_d = J_l(s) s̈ + (d/dt J_l(s)) ṡ — what the
    /// controllers compare with J q̇ and use as J q̈.
    fn trajectory_from_chart(
        &self,
        task: &TaskRows,
        x0: &[f64],
        s: &[f64],
        sd: &[f64],
        sdd: &[f64],
        out: (&mut [f64], &mut [f64], &mut [f64]),
    ) {
        let (m, _) = (task.dim(), x0);
        out.0[..m].copy_from_slice(&s[..m]);
        out.1[..m].copy_from_slice(&sd[..m]);
        out.2[..m].copy_from_slice(&sdd[..m]);
    }

    /// Resolves `task` against this model's pose; `InvalidTask` names an axis it lacks.
    fn task_rows(&self, task: &Task) -> Result<TaskRows> {
        let mut rows = [0; MAX_TASK_DIM];
        for (i, &axis) in task.axes().iter().enumerate() {
            rows[i] = self.pose_row(axis).ok_or_else(|| OsmcError::InvalidTask {
                task: task.to_string(),
                reason: format!(
                    "this robot model has no {:?} axis in its tip pose ({} coordinates: {})",
                    axis.name(),
                    self.pose_dim(),
                    self.pose_axis_names()
                ),
            })?;
        }
        let resolved = TaskRows {
            rows,
            len: task.dim(),
        };
        self.check_task(task, &resolved)?;
        Ok(resolved)
    }

    /// The names of the pose axes in row order, for messages ("x, y, phi").
    fn pose_axis_names(&self) -> String {
        let mut names = vec![""; self.pose_dim()];
        for axis in [
            TaskAxis::X,
            TaskAxis::Y,
            TaskAxis::Z,
            TaskAxis::Phi,
            TaskAxis::Rx,
            TaskAxis::Ry,
            TaskAxis::Rz,
        ] {
            if let Some(r) = self.pose_row(axis).filter(|&r| r < names.len()) {
                names[r] = axis.name();
            }
        }
        names.join(", ")
    }

    /// Refuses a workspace made for another model (a different number of joints).
    fn check_workspace(&self, ws: &Self::Workspace) -> Result<()>;

    /// Stage 1: the frames and the pose Jacobian at q.
    fn stage_positions(&self, ws: &mut Self::Workspace, q: &[f64]);
    /// The task rows of the tip pose after stage 1, into `out` (m entries).
    fn staged_task_pose(&self, ws: &Self::Workspace, task: &impl TaskSpace, out: &mut [f64]);
    /// Stage 2: the frame velocities and J̇ at q̇, after stage 1.
    fn stage_velocities(&self, ws: &mut Self::Workspace, qd: &[f64]);
    /// M(q), after stage 1.
    fn stage_mass(&self, ws: &mut Self::Workspace);
    /// C(q, q̇), after stage 2.
    fn stage_coriolis(&self, ws: &mut Self::Workspace);
    /// g(q), after stage 1.
    fn stage_gravity(&self, ws: &mut Self::Workspace);

    /// The tip pose f(q) into `pose` (`pose_dim` entries).
    fn tip_pose(&self, ws: &mut Self::Workspace, q: &[f64], pose: &mut [f64]) -> Result<()>;
    /// The pose Jacobian (`pose_dim` × n) at q.
    fn pose_jacobian<'w>(&self, ws: &'w mut Self::Workspace, q: &[f64])
    -> Result<&'w DMatrix<f64>>;
    /// J̇(q, q̇) q̇ of the pose into `out` (`pose_dim` entries).
    fn pose_jacobian_dot_times(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<()>;
    /// The joint-space mass matrix M(q) (n × n).
    fn mass_matrix<'w>(&self, ws: &'w mut Self::Workspace, q: &[f64]) -> Result<&'w DMatrix<f64>>;
    /// C(q, q̇) with Ṁ = C + Cᵀ (n × n).
    fn coriolis_matrix<'w>(
        &self,
        ws: &'w mut Self::Workspace,
        q: &[f64],
        qd: &[f64],
    ) -> Result<&'w DMatrix<f64>>;
    /// g(q) (n).
    fn gravity_torques<'w>(
        &self,
        ws: &'w mut Self::Workspace,
        q: &[f64],
    ) -> Result<&'w DVector<f64>>;
    /// τ = M q̈ + C q̇ + g (RNEA).
    fn inverse_dynamics<'w>(
        &self,
        ws: &'w mut Self::Workspace,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<&'w DVector<f64>>;
    /// q̈ = M⁻¹ (τ − C q̇ − g) (checked; the result in the workspace).
    fn forward_dynamics<'w>(
        &self,
        ws: &'w mut Self::Workspace,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<&'w DVector<f64>>;
    /// Kinetic energy T = ½ q̇ᵀ M(q) q̇ (J).
    fn kinetic_energy(&self, ws: &mut Self::Workspace, q: &[f64], qd: &[f64]) -> Result<f64>;
    /// Potential energy V(q) in the model's gravity (J).
    fn potential_energy(&self, ws: &mut Self::Workspace, q: &[f64]) -> Result<f64>;
    /// The points a 3-D view draws, base → joint origins → tip, in the base frame (m; a
    /// planar chain's lie in z = 0). `out` is cleared and refilled (allocates only to grow).
    fn skeleton(&self, ws: &mut Self::Workspace, q: &[f64], out: &mut Vec<[f64; 3]>) -> Result<()>;

    /// `"planar"`, `"spatial"`, …: the model's kind as scenario files, logs and errors
    /// spell it.
    fn kind(&self) -> &'static str;
    /// Checks that a weight file's robot record describes this robot (joints, kinematics,
    /// inertia, gravity), so that coordinates trained for one robot are not run on
    /// another; the error says what differs.
    fn check_record(&self, record: &RobotRecord) -> Result<()>;
    /// The analytic self-motion coordinates only this model has, by name (see
    /// [`Coordinates::analytic`], which adds the joint-space ones every model has); `None`
    /// when `name` is not one of [`RobotModel::own_analytic_names`].
    fn own_analytic_coordinates(
        &self,
        _name: &str,
        _joints: Option<&[usize]>,
    ) -> Option<Result<Coordinates>> {
        None
    }
    /// Every joint's position, velocity, effort and effort-rate limits (none by default).
    fn joint_limits(&self) -> &crate::limits::JointLimits {
        static NO_LIMITS: crate::limits::JointLimits = crate::limits::JointLimits::NONE;
        &NO_LIMITS
    }
    /// The joint box a survey draws from when none is given: the model's position limits,
    /// [−π, π] for a joint without (the default for every joint).
    fn sampling_box(&self) -> Vec<[f64; 2]> {
        vec![[-std::f64::consts::PI, std::f64::consts::PI]; self.dof()]
    }
    /// The names [`RobotModel::own_analytic_coordinates`] knows.
    fn own_analytic_names(&self) -> &'static [&'static str] {
        &[]
    }

    /// The tip pose into `pose` and the pose Jacobian, in one pass where the model can
    /// (the sampler's inner loop).
    fn pose_and_jacobian<'w>(
        &self,
        ws: &'w mut Self::Workspace,
        q: &[f64],
        pose: &mut [f64],
    ) -> Result<&'w DMatrix<f64>> {
        self.tip_pose(ws, q, pose)?;
        self.pose_jacobian(ws, q)
    }

    /// The task rows of the pose Jacobian into `out` (m × n).
    fn task_jacobian(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        task: &impl TaskSpace,
        out: &mut DMatrix<f64>,
    ) -> Result<()> {
        let n = self.dof();
        if out.shape() != (task.dim(), n) {
            return Err(OsmcError::dim(
                "task Jacobian",
                format!("({}, {n})", task.dim()),
                format!("{:?}", out.shape()),
            ));
        }
        let full = self.pose_jacobian(ws, q)?;
        for i in 0..task.dim() {
            let r = task.pose_row(i);
            for j in 0..n {
                out[(i, j)] = full[(r, j)];
            }
        }
        Ok(())
    }
}

/// σ_min of the task Jacobian of any robot model at q (allocates its buffers: a set-up or
/// logging-rate call), by the route the controllers use.
pub fn task_sigma_min<R: RobotModel>(
    robot: &R,
    ws: &mut R::Workspace,
    q: &[f64],
    task: &Task,
) -> Result<f64> {
    let rows = robot.task_rows(task)?;
    let mut j = DMatrix::zeros(task.dim(), robot.dof());
    robot.task_jacobian(ws, q, &rows, &mut j)?;
    crate::linalg::singular::matrix_sigma_min(&j)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planar::kinematics;
    use crate::{PlanarChain, Workspace};

    /// The trait routes are the planar algorithms themselves.
    #[test]
    fn planar_chain_implements_the_model_trait() {
        let chain = PlanarChain::thesis(3).expect("chain");
        let mut ws = RobotModel::workspace(&chain);
        let q = [0.3, -0.2, 0.5];
        let mut pose = [0.0; 3];
        chain.tip_pose(&mut ws, &q, &mut pose).expect("pose");
        assert!((pose[2] - 0.6).abs() < 1e-12);
        let task = Task::parse("xy").expect("task");
        let mut j = DMatrix::zeros(2, 3);
        let rows = chain.task_rows(&task).expect("rows");
        assert_eq!(rows.rows(), &[0, 1]);
        chain.task_jacobian(&mut ws, &q, &rows, &mut j).expect("J");
        let e = chain
            .task_rows(&Task::parse("xyz").expect("task"))
            .expect_err("no z");
        assert!(
            e.to_string().contains("\"z\"") && e.to_string().contains("x, y, phi"),
            "{e}"
        );
        let mut ws2 = Workspace::new(&chain);
        let full = kinematics::jacobian(&chain, &mut ws2, &q)
            .expect("J")
            .clone();
        assert_eq!(j.row(1), full.row(1));
        let s = task_sigma_min(&chain, &mut ws, &q, &task).expect("sigma");
        let want = crate::linalg::singular::min_singular_value(&j).expect("sigma");
        assert!((s - want).abs() < 1e-12);
        let m = chain.mass_matrix(&mut ws, &q).expect("M").clone();
        let tau = chain
            .inverse_dynamics(&mut ws, &q, &[0.0; 3], &[1.0, 0.0, 0.0])
            .expect("rnea")
            .clone();
        let g = chain.gravity_torques(&mut ws, &q).expect("g").clone();
        for i in 0..3 {
            assert!((tau[i] - g[i] - m[(i, 0)]).abs() < 1e-12);
        }
        assert!(chain.tip_pose(&mut ws, &q, &mut [0.0; 2]).is_err());
    }
}
