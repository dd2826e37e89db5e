//! The robots a scenario can simulate: what the loop needs beyond osmc-core's
//! [`RobotModel`](osmc_core::RobotModel) (forward dynamics, energies, the points the 3-D scene draws, analytic
//! coordinates and trained models), delegated to osmc-core for [`PlanarChain`] and
//! [`SpatialChain`]. The loop ([`crate::closed_loop::ClosedLoop`]) and the build step are
//! written once against [`SimRobot`]; `run.rs` picks the type once, from `robot.kind`.

use crate::error::{SimError, SimResult};
use nalgebra::DVector;
use osmc_core::control::registry::RegistryRobot;
use osmc_core::coords::{Coordinates, Domain};
use osmc_core::coords::{JointDifferences, JointSubset};
use osmc_core::spatial::{self, SpatialChain, SpatialWorkspace};
use osmc_core::{OsmcError, PlanarChain, Result, Task, Workspace, dynamics, kinematics};
use std::path::Path;

/// A robot model the simulator runs: osmc-core's model seam plus the few calls a closed
/// loop, its log and its set-up need. Every method delegates to osmc-core.
pub trait SimRobot: RegistryRobot {
    /// `"planar"` or `"spatial"` (the scenario's `robot.kind`).
    const KIND: &'static str;

    /// q̈ = M⁻¹ (τ − C q̇ − g) (checked; leaves the result in the workspace).
    fn forward_dynamics<'w>(
        &self,
        ws: &'w mut Self::Workspace,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<&'w DVector<f64>>;
    /// Kinetic energy T(q, q̇) (J).
    fn kinetic_energy(&self, ws: &mut Self::Workspace, q: &[f64], qd: &[f64]) -> Result<f64>;
    /// Potential energy V(q) (J).
    fn potential_energy(&self, ws: &mut Self::Workspace, q: &[f64]) -> Result<f64>;
    /// The points the `/arm` scene draws, base → joints → tip, in the base frame (m); a
    /// planar chain's lie in z = 0. Cleared and refilled (allocates only to grow).
    fn scene_points(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        out: &mut Vec<[f64; 3]>,
    ) -> Result<()>;
    /// The analytic coordinates `name` (0-based `joints` for `"joint_subset"`).
    fn analytic_coordinates(&self, name: &str, joints: Option<&[usize]>) -> Result<Coordinates>;
    /// A trained model for this robot and task: the coordinates and the domain it records.
    fn load_model(&self, path: &Path, task: &Task) -> SimResult<(Coordinates, Option<Domain>)>;
    /// The planar chain, when this is one (a model's domain is watched on planar chains).
    fn as_planar(&self) -> Option<&PlanarChain> {
        None
    }
    /// The spatial chain, when this is one (its model's domain is watched through the core's
    /// `DomainProbe`).
    fn as_spatial(&self) -> Option<&SpatialChain> {
        None
    }
}

impl SimRobot for PlanarChain {
    const KIND: &'static str = "planar";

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
    fn scene_points(&self, ws: &mut Workspace, q: &[f64], out: &mut Vec<[f64; 3]>) -> Result<()> {
        out.clear();
        out.extend(
            kinematics::joint_positions(self, ws, q)?
                .iter()
                .map(|p| [p[0], p[1], 0.0]),
        );
        Ok(())
    }
    fn analytic_coordinates(&self, name: &str, joints: Option<&[usize]>) -> Result<Coordinates> {
        Coordinates::analytic(name, self, joints)
    }
    fn load_model(&self, path: &Path, task: &Task) -> SimResult<(Coordinates, Option<Domain>)> {
        crate::model_support::load(path, self, task)
    }
    fn as_planar(&self) -> Option<&PlanarChain> {
        Some(self)
    }
}

impl SimRobot for SpatialChain {
    const KIND: &'static str = "spatial";

    fn forward_dynamics<'w>(
        &self,
        ws: &'w mut SpatialWorkspace,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<&'w DVector<f64>> {
        spatial::dynamics::forward_dynamics(self, ws, q, qd, tau)
    }
    fn kinetic_energy(&self, ws: &mut SpatialWorkspace, q: &[f64], qd: &[f64]) -> Result<f64> {
        spatial::dynamics::kinetic_energy(self, ws, q, qd)
    }
    fn potential_energy(&self, ws: &mut SpatialWorkspace, q: &[f64]) -> Result<f64> {
        spatial::dynamics::potential_energy(self, ws, q)
    }
    fn scene_points(
        &self,
        ws: &mut SpatialWorkspace,
        q: &[f64],
        out: &mut Vec<[f64; 3]>,
    ) -> Result<()> {
        spatial::kinematics::frame_pose(self, ws, q)?;
        out.clear();
        // The base (the URDF root frame), the joint origins, the tip.
        out.push([0.0; 3]);
        out.extend(ws.joint_origins().map(|p| [p.x, p.y, p.z]));
        Ok(())
    }
    fn analytic_coordinates(&self, name: &str, joints: Option<&[usize]>) -> Result<Coordinates> {
        let n = self.dof();
        match (name, joints) {
            ("joint_subset", Some(j)) => Ok(JointSubset::new(n, j)?.into()),
            ("joint_subset", None) => Err(OsmcError::DimensionMismatch {
                what: "joint_subset joints".into(),
                expected: "a list of joints".into(),
                got: "none".into(),
            }),
            ("joint_differences", None) => Ok(JointDifferences::new(n)?.into()),
            ("joint_differences", Some(_)) => Err(OsmcError::Missing {
                what: "joints of the joint_differences coordinates".into(),
                reason: "only joint_subset takes joints".into(),
            }),
            ("swivel", joints) => {
                let joints = match joints {
                    None => osmc_core::spatial::swivel::DEFAULT_SWIVEL_JOINTS,
                    Some(&[s, e, w]) => [s, e, w],
                    Some(j) => {
                        return Err(OsmcError::DimensionMismatch {
                            what: "swivel joints (shoulder, elbow, wrist)".into(),
                            expected: "3".into(),
                            got: j.len().to_string(),
                        });
                    }
                };
                Ok(osmc_core::spatial::SwivelAngle::new(self, joints, [0.0, 0.0, 1.0])?.into())
            }
            (other, _) => Err(OsmcError::UnknownName {
                what: "analytic coordinate for a spatial chain".into(),
                got: other.to_string(),
                known:
                    "joint_subset, joint_differences, swivel (two_link_inverse_mass_phi is planar)"
                        .into(),
            }),
        }
    }
    fn load_model(&self, path: &Path, task: &Task) -> SimResult<(Coordinates, Option<Domain>)> {
        crate::model_support::load_for_spatial(path, self, task)
    }
    fn as_spatial(&self) -> Option<&SpatialChain> {
        Some(self)
    }
}

/// The error of a URDF that the planar reader refuses: with a hint at `robot.kind`.
pub(crate) fn planar_urdf_error(file: &str, e: String) -> SimError {
    let hint = if e.contains("planar") || e.contains("axis") {
        " (a spatial arm needs robot.kind = \"spatial\")"
    } else {
        ""
    };
    SimError::bad(file, "robot.urdf", format!("{e}{hint}"))
}
