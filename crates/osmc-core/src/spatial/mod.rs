//! Spatial serial chains: revolute and prismatic joints with arbitrary axes and origins
//! (a 7-DoF Franka Panda, an xArm7), read from URDF ([`crate::spatial::urdf`]) with fixed
//! joints merged into their parent body. The immutable [`SpatialChain`] and the
//! preallocated [`SpatialWorkspace`] follow the planar chain's Model/Data split, and
//! [`SpatialChain`] implements [`RobotModel`], so the sampler, the batch calls and the
//! controllers run on it unchanged.
//!
//! The tip pose has six rows (x, y, z, rx, ry, rz): the tip position and the rotation
//! vector; the pose Jacobian is Pinocchio's frame Jacobian in LOCAL_WORLD_ALIGNED (linear
//! velocity of the tip origin, angular velocity, world axes). Its rotation rows are the
//! angular velocity, not the rotation vector's derivative, so an orientation task needs
//! an error on SO(3); position tasks (`"xyz"` and its subsets) are exact.
//!
//! ```
//! use osmc_core::spatial::{SpatialChain, SpatialWorkspace, kinematics, dynamics};
//! let arm = osmc_core::spatial::urdf::parse_spatial_urdf(
//!     osmc_core::spatial::urdf::EXAMPLE_URDF, None)?;
//! let mut ws = SpatialWorkspace::new(&arm);
//! let q = vec![0.1; arm.dof()];
//! let t = kinematics::frame_pose(&arm, &mut ws, &q)?;
//! assert!((t[(3, 3)] - 1.0).abs() < 1e-15);
//! let m = dynamics::mass_matrix(&arm, &mut ws, &q)?;
//! assert_eq!(m.shape(), (arm.dof(), arm.dof()));
//! # Ok::<(), osmc_core::OsmcError>(())
//! ```

mod crba;
pub mod dynamics;
pub mod kinematics;
pub mod model;
mod record;
mod rnea;
mod simd;
mod sincos;
mod so3;
pub mod swivel;
pub mod urdf;
pub mod workspace;

pub use model::{BodyInertia, JointKind, MAX_SPATIAL_DOF, SpatialChain, SpatialJoint};
pub use swivel::{SwivelAngle, SwivelWorkspace};
pub use workspace::SpatialWorkspace;

use crate::error::{OsmcError, Result, check_vec};
use crate::robot::{RobotData, RobotModel, TaskRows, TaskSpace};
use crate::task::{Task, TaskAxis};
use nalgebra::{DMatrix, DVector};

impl RobotData for SpatialWorkspace {
    fn jacobian(&self) -> &DMatrix<f64> {
        &self.jacobian
    }
    fn jacobian_dot(&self) -> &DMatrix<f64> {
        &self.jacobian_dot
    }
    fn mass(&self) -> &DMatrix<f64> {
        &self.mass
    }
    fn coriolis(&self) -> &DMatrix<f64> {
        &self.coriolis
    }
    fn gravity(&self) -> &DVector<f64> {
        &self.gravity
    }
}

impl RobotModel for SpatialChain {
    type Workspace = SpatialWorkspace;

    fn dof(&self) -> usize {
        SpatialChain::dof(self)
    }
    fn pose_dim(&self) -> usize {
        6
    }
    fn pose_row(&self, axis: TaskAxis) -> Option<usize> {
        match axis {
            TaskAxis::X => Some(0),
            TaskAxis::Y => Some(1),
            TaskAxis::Z => Some(2),
            TaskAxis::Rx => Some(3),
            TaskAxis::Ry => Some(4),
            TaskAxis::Rz => Some(5),
            TaskAxis::Phi => None,
        }
    }
    fn check_task(&self, task: &Task, rows: &TaskRows) -> Result<()> {
        let orientation = rows.rows().iter().filter(|&&r| r >= 3).count();
        if orientation != 0 && orientation != 3 {
            return Err(OsmcError::InvalidTask {
                task: task.to_string(),
                reason: format!(
                    "{orientation} of the 3 orientation axes rx, ry, rz: an orientation task needs all three (an error on SO(3)); positions x, y, z may be any subset"
                ),
            });
        }
        Ok(())
    }
    fn task_error(&self, task: &TaskRows, x: &[f64], x_d: &[f64], out: &mut [f64]) {
        for (i, &r) in task.rows().iter().enumerate() {
            if r < 3 {
                out[i] = x[i] - x_d[i];
            }
        }
        if let Some(at) = orientation_rows(task) {
            let e =
                kinematics::rotation_log(&(rotation_at(x, at) * rotation_at(x_d, at).inverse()));
            for k in 0..3 {
                out[at[k]] = e[k];
            }
        }
    }
    fn task_error_jacobian(
        &self,
        task: &TaskRows,
        error: &[f64],
        jacobian: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
    ) {
        out.copy_from(jacobian);
        if let Some(at) = orientation_rows(task) {
            let e = nalgebra::Vector3::new(error[at[0]], error[at[1]], error[at[2]]);
            let inv = so3::left_jacobian_inverse(&e);
            for c in 0..jacobian.ncols() {
                let w = nalgebra::Vector3::new(
                    jacobian[(at[0], c)],
                    jacobian[(at[1], c)],
                    jacobian[(at[2], c)],
                );
                let d = inv * w;
                for k in 0..3 {
                    out[(at[k], c)] = d[k];
                }
            }
        }
    }
    fn task_offset(&self, task: &TaskRows, x0: &[f64], delta: &[f64], out: &mut [f64]) {
        for (i, &r) in task.rows().iter().enumerate() {
            if r < 3 {
                out[i] = x0[i] + delta[i];
            }
        }
        if let Some(at) = orientation_rows(task) {
            let r = kinematics::rotation_log(&(rotation_at(delta, at) * rotation_at(x0, at)));
            for k in 0..3 {
                out[at[k]] = r[k];
            }
        }
    }
    fn trajectory_chart(&self, task: &TaskRows, x0: &[f64], x: &[f64], out: &mut [f64]) {
        let at = orientation_rows(task);
        for (i, &r) in task.rows().iter().enumerate() {
            if r < 3 {
                out[i] = x[i];
            }
        }
        if let Some(at) = at {
            let s = kinematics::rotation_log(&(rotation_at(x, at) * rotation_at(x0, at).inverse()));
            for k in 0..3 {
                out[at[k]] = s[k];
            }
        }
    }
    fn trajectory_from_chart(
        &self,
        task: &TaskRows,
        x0: &[f64],
        s: &[f64],
        sd: &[f64],
        sdd: &[f64],
        out: (&mut [f64], &mut [f64], &mut [f64]),
    ) {
        let (pos, vel, acc) = out;
        for (i, &r) in task.rows().iter().enumerate() {
            if r < 3 {
                (pos[i], vel[i], acc[i]) = (s[i], sd[i], sdd[i]);
            }
        }
        if let Some(at) = orientation_rows(task) {
            let v = |x: &[f64]| nalgebra::Vector3::new(x[at[0]], x[at[1]], x[at[2]]);
            let (s3, sd3, sdd3) = (v(s), v(sd), v(sdd));
            let r = kinematics::rotation_log(
                &(nalgebra::UnitQuaternion::from_scaled_axis(s3) * rotation_at(x0, at)),
            );
            let jl = so3::left_jacobian(&s3);
            let (w, wd) = (jl * sd3, jl * sdd3 + so3::left_jacobian_rate(&s3, &sd3));
            for k in 0..3 {
                (pos[at[k]], vel[at[k]], acc[at[k]]) = (r[k], w[k], wd[k]);
            }
        }
    }
    fn workspace(&self) -> SpatialWorkspace {
        SpatialWorkspace::new(self)
    }
    fn check_workspace(&self, ws: &SpatialWorkspace) -> Result<()> {
        ws.check(self)
    }
    fn stage_positions(&self, ws: &mut SpatialWorkspace, q: &[f64]) {
        kinematics::update_positions(self, ws, q);
        kinematics::fill_jacobian(self, ws);
    }
    fn staged_task_pose(&self, ws: &SpatialWorkspace, task: &impl TaskSpace, out: &mut [f64]) {
        let mut pose = [0.0; 6];
        kinematics::pose_vector(ws, &mut pose);
        for (i, o) in out.iter_mut().enumerate().take(task.dim()) {
            *o = pose[task.pose_row(i)];
        }
    }
    fn stage_velocities(&self, ws: &mut SpatialWorkspace, qd: &[f64]) {
        kinematics::update_velocities(self, ws, qd);
    }
    fn stage_mass(&self, ws: &mut SpatialWorkspace) {
        crba::fill_mass(self, ws);
    }
    fn stage_coriolis(&self, ws: &mut SpatialWorkspace) {
        dynamics::fill_coriolis(self, ws);
    }
    fn stage_gravity(&self, ws: &mut SpatialWorkspace) {
        dynamics::fill_gravity(self, ws);
    }
    fn tip_pose(&self, ws: &mut SpatialWorkspace, q: &[f64], pose: &mut [f64]) -> Result<()> {
        if pose.len() != 6 {
            return Err(OsmcError::dim("pose", 6, pose.len()));
        }
        kinematics::frame_pose(self, ws, q)?;
        kinematics::pose_vector(ws, pose);
        Ok(())
    }
    fn pose_jacobian<'w>(
        &self,
        ws: &'w mut SpatialWorkspace,
        q: &[f64],
    ) -> Result<&'w DMatrix<f64>> {
        kinematics::jacobian(self, ws, q)
    }
    fn pose_jacobian_dot_times(
        &self,
        ws: &mut SpatialWorkspace,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        if out.len() != 6 {
            return Err(OsmcError::dim("J̇q̇ output", 6, out.len()));
        }
        out.copy_from_slice(&kinematics::jacobian_dot_times_qdot(self, ws, q, qd)?);
        Ok(())
    }
    fn mass_matrix<'w>(&self, ws: &'w mut SpatialWorkspace, q: &[f64]) -> Result<&'w DMatrix<f64>> {
        dynamics::mass_matrix(self, ws, q)
    }
    fn coriolis_matrix<'w>(
        &self,
        ws: &'w mut SpatialWorkspace,
        q: &[f64],
        qd: &[f64],
    ) -> Result<&'w DMatrix<f64>> {
        dynamics::coriolis_matrix(self, ws, q, qd)
    }
    fn gravity_torques<'w>(
        &self,
        ws: &'w mut SpatialWorkspace,
        q: &[f64],
    ) -> Result<&'w DVector<f64>> {
        dynamics::gravity_torques(self, ws, q)
    }
    fn inverse_dynamics<'w>(
        &self,
        ws: &'w mut SpatialWorkspace,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<&'w DVector<f64>> {
        check_vec("qd", qd, self.dof())?;
        dynamics::rnea(self, ws, q, qd, qdd)
    }
    fn forward_dynamics<'w>(
        &self,
        ws: &'w mut SpatialWorkspace,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<&'w DVector<f64>> {
        dynamics::forward_dynamics(self, ws, q, qd, tau)
    }
    fn kinetic_energy(&self, ws: &mut SpatialWorkspace, q: &[f64], qd: &[f64]) -> Result<f64> {
        dynamics::kinetic_energy(self, ws, q, qd)
    }
    fn potential_energy(&self, ws: &mut SpatialWorkspace, q: &[f64]) -> Result<f64> {
        dynamics::potential_energy(self, ws, q)
    }
    fn skeleton(
        &self,
        ws: &mut SpatialWorkspace,
        q: &[f64],
        out: &mut Vec<[f64; 3]>,
    ) -> Result<()> {
        kinematics::frame_pose(self, ws, q)?;
        out.clear();
        // The base (the URDF root frame), the joint origins, the tip.
        out.push([0.0; 3]);
        out.extend(ws.joint_origins().map(|p| [p.x, p.y, p.z]));
        Ok(())
    }
    fn kind(&self) -> &'static str {
        "spatial"
    }
    fn check_record(&self, record: &crate::coords::weights::RobotRecord) -> Result<()> {
        record::check_record(self, record)
    }
    fn own_analytic_coordinates(
        &self,
        name: &str,
        joints: Option<&[usize]>,
    ) -> Option<Result<crate::coords::Coordinates>> {
        record::own_analytic_coordinates(self, name, joints)
    }
    fn own_analytic_names(&self) -> &'static [&'static str] {
        record::OWN_ANALYTIC_NAMES
    }
    fn joint_limits(&self) -> &crate::limits::JointLimits {
        self.joint_limits()
    }
    fn sampling_box(&self) -> Vec<[f64; 2]> {
        use std::f64::consts::PI;
        self.limits()
            .iter()
            .map(|l| l.map_or([-PI, PI], |(a, b)| [a, b]))
            .collect()
    }
}

/// Where a task's orientation rows rx, ry, rz sit among its rows (all three or none).
fn orientation_rows(task: &TaskRows) -> Option<[usize; 3]> {
    let mut at = [usize::MAX; 3];
    for (i, &r) in task.rows().iter().enumerate() {
        if r >= 3 {
            at[r - 3] = i;
        }
    }
    (at[0] != usize::MAX).then_some(at)
}

/// The rotation a task vector's orientation rows (a rotation vector) describe.
fn rotation_at(x: &[f64], at: [usize; 3]) -> nalgebra::UnitQuaternion<f64> {
    nalgebra::UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(x[at[0]], x[at[1]], x[at[2]]))
}
