//! [`PlanarChain`] as a [`RobotModel`]: the pose (x, y, φ) at rows 0, 1, 2 and the stages
//! delegated to the planar kinematics and dynamics.

use crate::coords::Coordinates;
use crate::coords::weights::RobotRecord;
use crate::error::{OsmcError, Result};
use crate::planar::analytic;
use crate::planar::chain::{PlanarChain, Workspace};
use crate::planar::{dynamics, kinematics};
use crate::robot::{RobotData, RobotModel, TaskSpace};
use crate::task::TaskAxis;
use nalgebra::{DMatrix, DVector};

fn planar_pose_row(axis: TaskAxis) -> Option<usize> {
    match axis {
        TaskAxis::X => Some(0),
        TaskAxis::Y => Some(1),
        TaskAxis::Phi => Some(2),
        _ => None,
    }
}

impl RobotModel for PlanarChain {
    type Workspace = Workspace;

    fn check_workspace(&self, ws: &Workspace) -> Result<()> {
        ws.check(self)
    }
    #[inline]
    fn stage_positions(&self, ws: &mut Workspace, q: &[f64]) {
        kinematics::update_positions(self, ws, q);
        kinematics::fill_jacobian(self, ws);
    }
    #[inline]
    fn staged_task_pose(&self, ws: &Workspace, task: &impl TaskSpace, out: &mut [f64]) {
        let pose = kinematics::tip_pose(self, ws);
        for (i, o) in out.iter_mut().enumerate().take(task.dim()) {
            *o = pose[task.pose_row(i)];
        }
    }
    #[inline]
    fn stage_velocities(&self, ws: &mut Workspace, qd: &[f64]) {
        kinematics::update_velocities(self, ws, qd);
        kinematics::fill_jacobian_dot(self, ws);
    }
    #[inline]
    fn stage_mass(&self, ws: &mut Workspace) {
        dynamics::crba::fill_mass(self, ws);
    }
    #[inline]
    fn stage_coriolis(&self, ws: &mut Workspace) {
        dynamics::coriolis::fill_coriolis(self, ws);
    }
    #[inline]
    fn stage_gravity(&self, ws: &mut Workspace) {
        dynamics::gravity::fill_gravity(self, ws);
    }

    fn dof(&self) -> usize {
        PlanarChain::dof(self)
    }
    fn pose_dim(&self) -> usize {
        3
    }
    fn pose_row(&self, axis: TaskAxis) -> Option<usize> {
        planar_pose_row(axis)
    }
    fn workspace(&self) -> Workspace {
        Workspace::new(self)
    }
    fn tip_pose(&self, ws: &mut Workspace, q: &[f64], pose: &mut [f64]) -> Result<()> {
        if pose.len() != 3 {
            return Err(OsmcError::dim("pose", 3, pose.len()));
        }
        pose.copy_from_slice(&kinematics::forward_kinematics(self, ws, q)?);
        Ok(())
    }
    fn pose_jacobian<'w>(&self, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w DMatrix<f64>> {
        kinematics::jacobian(self, ws, q)
    }
    fn pose_and_jacobian<'w>(
        &self,
        ws: &'w mut Workspace,
        q: &[f64],
        pose: &mut [f64],
    ) -> Result<&'w DMatrix<f64>> {
        ws.check(self)?;
        crate::error::check_vec("q", q, self.dof())?;
        if pose.len() != 3 {
            return Err(OsmcError::dim("pose", 3, pose.len()));
        }
        kinematics::update_positions(self, ws, q);
        kinematics::fill_jacobian(self, ws);
        pose.copy_from_slice(&kinematics::tip_pose(self, ws));
        Ok(&ws.jacobian)
    }
    fn pose_jacobian_dot_times(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        if out.len() != 3 {
            return Err(OsmcError::dim("J̇q̇ output", 3, out.len()));
        }
        out.copy_from_slice(&kinematics::jacobian_dot_times_qdot(self, ws, q, qd)?);
        Ok(())
    }
    fn mass_matrix<'w>(&self, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w DMatrix<f64>> {
        dynamics::crba(self, ws, q)
    }
    fn coriolis_matrix<'w>(
        &self,
        ws: &'w mut Workspace,
        q: &[f64],
        qd: &[f64],
    ) -> Result<&'w DMatrix<f64>> {
        dynamics::coriolis_matrix(self, ws, q, qd)
    }
    fn gravity_torques<'w>(&self, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w DVector<f64>> {
        dynamics::gravity_torques(self, ws, q)
    }
    fn inverse_dynamics<'w>(
        &self,
        ws: &'w mut Workspace,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<&'w DVector<f64>> {
        dynamics::rnea(self, ws, q, qd, qdd)
    }
    fn forward_dynamics<'w>(
        &self,
        ws: &'w mut Workspace,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<&'w DVector<f64>> {
        dynamics::forward_dynamics(self, ws, q, qd, tau)
    }
    fn kinetic_energy(&self, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> Result<f64> {
        dynamics::kinetic_energy(self, ws, q, qd)
    }
    fn potential_energy(&self, ws: &mut Workspace, q: &[f64]) -> Result<f64> {
        dynamics::potential_energy(self, ws, q)
    }
    fn skeleton(&self, ws: &mut Workspace, q: &[f64], out: &mut Vec<[f64; 3]>) -> Result<()> {
        out.clear();
        out.extend(
            kinematics::joint_positions(self, ws, q)?
                .iter()
                .map(|p| [p[0], p[1], 0.0]),
        );
        Ok(())
    }
    fn joint_limits(&self) -> &crate::limits::JointLimits {
        self.joint_limits()
    }
    fn kind(&self) -> &'static str {
        "planar"
    }
    fn check_record(&self, record: &RobotRecord) -> Result<()> {
        analytic::check_record(self, record)
    }
    fn own_analytic_coordinates(
        &self,
        name: &str,
        joints: Option<&[usize]>,
    ) -> Option<Result<Coordinates>> {
        analytic::own_analytic_coordinates(self, name, joints)
    }
    fn own_analytic_names(&self) -> &'static [&'static str] {
        analytic::OWN_ANALYTIC_NAMES
    }
}

impl RobotData for Workspace {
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
