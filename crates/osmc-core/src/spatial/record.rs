//! A spatial chain in a weight file: its record ([`SpatialRobot::new`]), the check that a
//! record describes a given chain, and the analytic coordinates only a spatial arm has.

use crate::coords::weights::{RobotRecord, SpatialRobot};
use crate::coords::{Coordinates, SWIVEL_NAME};
use crate::error::{OsmcError, Result};
use crate::robot::{RECORD_MATCH_ATOL_M, RobotModel, close};
use crate::spatial::SpatialChain;
use crate::spatial::swivel::{DEFAULT_SWIVEL_JOINTS, SwivelAngle};

impl SpatialRobot {
    /// A record for the URDF `urdf` (as the caller names it) of `chain`; no reference
    /// numbers (fill in [`SpatialRobot::reference`] for those).
    pub fn new(urdf: impl Into<String>, chain: &SpatialChain) -> Self {
        SpatialRobot {
            kind: "spatial".to_string(),
            urdf: urdf.into(),
            tip: chain.tip_name().to_string(),
            gravity: chain.gravity().norm(),
            joint_names: chain.joint_names().to_vec(),
            reference: None,
        }
    }
}

/// The check behind [`RobotModel::check_record`] for a spatial chain: a spatial record
/// with this chain's tip, gravity and joints in order, and — when the record pins its robot
/// by numbers — the same tip position and diag M at the recorded configuration (so an
/// edited URDF under the same name is caught).
pub(crate) fn check_record(chain: &SpatialChain, record: &RobotRecord) -> Result<()> {
    let mismatch = |reason: String| Err(OsmcError::ModelMismatch { reason });
    let Some(robot) = record.spatial() else {
        return mismatch(format!(
            "model is for a planar {}-joint chain, this robot is spatial ({} joints, tip {:?})",
            record.dof(),
            chain.dof(),
            chain.tip_name()
        ));
    };
    let n = chain.dof();
    if robot.joint_names.len() != n {
        return mismatch(format!(
            "model is for a {}-joint robot (URDF {:?}), this robot has {n}",
            robot.joint_names.len(),
            robot.urdf
        ));
    }
    // The joint names first: they tell robots apart (a tip alone may be renamed).
    if let Some((i, (a, b))) = robot
        .joint_names
        .iter()
        .zip(chain.joint_names())
        .enumerate()
        .find(|(_, (a, b))| a != b)
    {
        return mismatch(format!(
            "model is for another robot: it was trained for URDF {:?} (joints {}; tip {:?}), this robot's joints are {} (tip {:?}): joint {} is {a:?} in the model but {b:?} in this robot",
            robot.urdf,
            robot.joint_names.join(", "),
            robot.tip,
            chain.joint_names().join(", "),
            chain.tip_name(),
            i + 1,
        ));
    }
    if robot.tip != chain.tip_name() {
        return mismatch(format!(
            "model was trained with tip link {:?} (URDF {:?}), this robot's tip is {:?}",
            robot.tip,
            robot.urdf,
            chain.tip_name()
        ));
    }
    let g = chain.gravity().norm();
    if !close(robot.gravity, g) {
        return mismatch(format!(
            "model was trained with gravity {} but this robot has {g}",
            robot.gravity
        ));
    }
    if let Some(r) = &robot.reference {
        let mut ws = chain.workspace();
        let mut pose = vec![0.0; chain.pose_dim()];
        chain.tip_pose(&mut ws, &r.q, &mut pose)?;
        for (k, (&a, &b)) in r.tip_position.iter().zip(&pose[..3]).enumerate() {
            if (a - b).abs() > RECORD_MATCH_ATOL_M {
                return mismatch(format!(
                    "model is for another robot (URDF {:?}): tip {} at the reference q is {a} m in the model, {b} m in this robot",
                    robot.urdf,
                    ["x", "y", "z"][k]
                ));
            }
        }
        let mass = chain.mass_matrix(&mut ws, &r.q)?;
        for (i, &a) in r.mass_diagonal.iter().enumerate() {
            let b = mass[(i, i)];
            if !close(a, b) {
                return mismatch(format!(
                    "model is for another robot (URDF {:?}): M[{i},{i}] at the reference q is {a} in the model, {b} in this robot",
                    robot.urdf
                ));
            }
        }
    }
    Ok(())
}

/// The names of [`own_analytic_coordinates`].
pub(crate) const OWN_ANALYTIC_NAMES: &[&str] = &[SWIVEL_NAME];

/// The analytic coordinates only a spatial arm has: the elbow swivel angle, with 0-based
/// (shoulder, elbow, wrist) joints or [`DEFAULT_SWIVEL_JOINTS`].
pub(crate) fn own_analytic_coordinates(
    chain: &SpatialChain,
    name: &str,
    joints: Option<&[usize]>,
) -> Option<Result<Coordinates>> {
    if name != SWIVEL_NAME {
        return None;
    }
    let joints = match joints {
        None => DEFAULT_SWIVEL_JOINTS,
        Some(&[s, e, w]) => [s, e, w],
        Some(j) => {
            return Some(Err(OsmcError::DimensionMismatch {
                what: "swivel joints (shoulder, elbow, wrist)".into(),
                expected: "3".into(),
                got: j.len().to_string(),
            }));
        }
    };
    Some(SwivelAngle::new(chain, joints, [0.0, 0.0, 1.0]).map(Coordinates::from))
}
