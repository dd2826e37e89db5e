//! The immutable spatial serial chain (Pinocchio's `Model`): per moving joint its kind,
//! the placement of its frame in the previous body's frame, its axis and the rigid body it
//! moves (with every fixed-joint child merged into it), plus the tip frame and gravity.

use crate::error::{OsmcError, Result};
use crate::limits::JointLimits;
use nalgebra::{Isometry3, Matrix3, Vector3};

/// Largest number of moving joints of a spatial chain.
pub const MAX_SPATIAL_DOF: usize = 16;

/// Relative tolerance on |axis| = 1 and on the symmetry of an inertia tensor.
pub const AXIS_TOLERANCE: f64 = 1e-9;

/// How a joint moves its child body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// A rotation by q (rad) about the axis (URDF `revolute` and `continuous`).
    Revolute,
    /// A translation by q (m) along the axis (URDF `prismatic`).
    Prismatic,
}

/// The inertia of a rigid body in some frame: mass, centre of mass and the rotational
/// inertia about the centre of mass, both in that frame's axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyInertia {
    /// m (kg), ≥ 0.
    pub mass: f64,
    /// The centre of mass c (m).
    pub com: Vector3<f64>,
    /// I_c (kg·m²), symmetric positive semi-definite.
    pub inertia: Matrix3<f64>,
}

impl BodyInertia {
    /// No mass.
    pub fn zero() -> Self {
        BodyInertia {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }

    /// The same body seen from a frame in which this body's frame sits at `pose`:
    /// c' = R c + p, I' = R I Rᵀ.
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        let r = pose.rotation.to_rotation_matrix().into_inner();
        BodyInertia {
            mass: self.mass,
            com: (pose * nalgebra::Point3::from(self.com)).coords,
            inertia: r * self.inertia * r.transpose(),
        }
    }

    /// Two bodies in the same frame as one (parallel-axis theorem):
    /// m = m₁ + m₂, c = (m₁c₁ + m₂c₂)/m, I = Σ Iₖ + mₖ (|dₖ|² 1 − dₖdₖᵀ) with dₖ = cₖ − c.
    pub fn merged(&self, other: &Self) -> Self {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return BodyInertia {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia: self.inertia + other.inertia,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |b: &BodyInertia| {
            let d = b.com - com;
            b.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass
        };
        BodyInertia {
            mass,
            com,
            inertia: shift(self) + shift(other),
        }
    }
}

/// One moving joint and the body it carries.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialJoint {
    /// The joint's name (the URDF's).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The joint frame at q = 0 in the previous body's frame (the world for the first
    /// joint), fixed joints before it included.
    pub origin: Isometry3<f64>,
    /// The unit axis in the joint frame.
    pub axis: Vector3<f64>,
    /// The body the joint moves, in the joint frame.
    pub body: BodyInertia,
    /// Joint limits (lower, upper), when the description gives them.
    pub limits: Option<(f64, f64)>,
}

/// A spatial serial chain of revolute and prismatic joints (Pinocchio's `Model`).
#[derive(Debug, Clone)]
pub struct SpatialChain {
    pub(crate) joints: Vec<SpatialJoint>,
    /// Per joint: R and p of `origin`, [a]× and [a]×² of the axis (precomputed so that the
    /// kinematics pass does no quaternion conversion).
    pub(crate) origin_rot: Vec<Matrix3<f64>>,
    pub(crate) origin_pos: Vec<Vector3<f64>>,
    pub(crate) axis_cross: Vec<Matrix3<f64>>,
    pub(crate) axis_cross2: Vec<Matrix3<f64>>,
    pub(crate) tip: Isometry3<f64>,
    pub(crate) tip_rot: Matrix3<f64>,
    pub(crate) tip_name: String,
    pub(crate) gravity: Vector3<f64>,
    pub(crate) names: Vec<String>,
    pub(crate) joint_limits: JointLimits,
}

fn finite(what: &str, v: &[f64]) -> Result<()> {
    crate::error::check_finite(what, v)
}

fn cross_matrix(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

impl SpatialChain {
    /// A chain from its joints (base to tip), the tip frame in the last body's frame and the
    /// gravity vector in the world frame (m/s², e.g. (0, 0, −9.81)). Errors name the joint:
    /// 0 or more than [`MAX_SPATIAL_DOF`] joints, a non-finite number, an axis that is not
    /// of unit length, a negative mass, an inertia that is not symmetric.
    pub fn new(
        joints: Vec<SpatialJoint>,
        tip: Isometry3<f64>,
        tip_name: impl Into<String>,
        gravity: Vector3<f64>,
    ) -> Result<Self> {
        if joints.is_empty() || joints.len() > MAX_SPATIAL_DOF {
            return Err(OsmcError::DofOutOfRange {
                got: joints.len(),
                max: MAX_SPATIAL_DOF,
            });
        }
        finite("gravity", gravity.as_slice())?;
        finite("tip origin", tip.translation.vector.as_slice())?;
        finite("tip rotation", tip.rotation.coords.as_slice())?;
        for j in &joints {
            let what = |w: &str| format!("joint '{}' {w}", j.name);
            finite(&what("origin"), j.origin.translation.vector.as_slice())?;
            finite(
                &what("origin rotation"),
                j.origin.rotation.coords.as_slice(),
            )?;
            finite(&what("axis"), j.axis.as_slice())?;
            finite(&what("centre of mass"), j.body.com.as_slice())?;
            finite(&what("inertia"), j.body.inertia.as_slice())?;
            if (j.axis.norm() - 1.0).abs() > AXIS_TOLERANCE {
                return Err(OsmcError::InvalidParameter {
                    what: what("axis length"),
                    index: 0,
                    value: j.axis.norm(),
                    reason: "must be a unit vector".into(),
                });
            }
            finite(&what("mass"), &[j.body.mass])?;
            if j.body.mass < 0.0 {
                return Err(OsmcError::InvalidParameter {
                    what: what("mass"),
                    index: 0,
                    value: j.body.mass,
                    reason: "must be >= 0".into(),
                });
            }
            let asym = (j.body.inertia - j.body.inertia.transpose()).amax();
            if asym > AXIS_TOLERANCE * j.body.inertia.amax().max(1.0) {
                return Err(OsmcError::InvalidParameter {
                    what: what("inertia symmetry"),
                    index: 0,
                    value: asym,
                    reason: "the inertia tensor must be symmetric".into(),
                });
            }
            if let Some((lo, hi)) = j.limits {
                finite(&what("limits"), &[lo, hi])?;
            }
            if let Some((lo, hi)) = j.limits
                && lo > hi
            {
                return Err(OsmcError::InvalidParameter {
                    what: what("limits"),
                    index: 0,
                    value: lo,
                    reason: format!("lower limit must be <= upper limit {hi}"),
                });
            }
        }
        Ok(SpatialChain {
            origin_rot: joints
                .iter()
                .map(|j| j.origin.rotation.to_rotation_matrix().into_inner())
                .collect(),
            origin_pos: joints.iter().map(|j| j.origin.translation.vector).collect(),
            axis_cross: joints.iter().map(|j| cross_matrix(&j.axis)).collect(),
            axis_cross2: joints
                .iter()
                .map(|j| cross_matrix(&j.axis) * cross_matrix(&j.axis))
                .collect(),
            names: joints.iter().map(|j| j.name.clone()).collect(),
            joint_limits: JointLimits::positions(joints.iter().map(|j| j.limits).collect()),
            joints,
            tip_rot: tip.rotation.to_rotation_matrix().into_inner(),
            tip,
            tip_name: tip_name.into(),
            gravity,
        })
    }

    /// n, the number of moving joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The joints, base to tip.
    pub fn joints(&self) -> &[SpatialJoint] {
        &self.joints
    }

    /// The joint names, base to tip.
    pub fn joint_names(&self) -> &[String] {
        &self.names
    }

    /// The joint position limits, where given.
    pub fn limits(&self) -> &[Option<(f64, f64)>] {
        self.joint_limits.position_limits()
    }

    /// The velocity, effort and effort-rate limits of every joint (one entry per joint,
    /// each absent where not given; a URDF's `velocity` and `effort`), beside the position
    /// limits the joints carry. The error names the joint.
    pub fn with_rate_limits(
        mut self,
        velocity: Vec<Option<f64>>,
        effort: Vec<Option<f64>>,
        effort_rate: Vec<Option<f64>>,
    ) -> Result<Self> {
        self.joint_limits = self
            .joint_limits
            .with_rates(velocity, effort, effort_rate)?;
        Ok(self)
    }

    /// Every limit of every joint.
    pub fn joint_limits(&self) -> &JointLimits {
        &self.joint_limits
    }

    /// The tip frame in the last body's frame.
    pub fn tip_offset(&self) -> &Isometry3<f64> {
        &self.tip
    }

    /// The tip link's name.
    pub fn tip_name(&self) -> &str {
        &self.tip_name
    }

    /// The gravity vector in the world frame (m/s²).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The same chain under another gravity vector.
    pub fn with_gravity(mut self, gravity: Vector3<f64>) -> Result<Self> {
        finite("gravity", gravity.as_slice())?;
        self.gravity = gravity;
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Merging and re-expressing inertias follow the parallel-axis theorem.
    #[test]
    fn inertias_merge_by_the_parallel_axis_theorem() {
        let a = BodyInertia {
            mass: 2.0,
            com: Vector3::new(1.0, 0.0, 0.0),
            inertia: Matrix3::identity() * 0.1,
        };
        let b = BodyInertia {
            com: Vector3::new(-1.0, 0.0, 0.0),
            ..a
        };
        let ab = a.merged(&b);
        assert_eq!(ab.mass, 4.0);
        assert!(ab.com.norm() < 1e-15);
        // About the z axis through the common centre: 2·0.1 + 4·1².
        assert!((ab.inertia[(2, 2)] - 4.2).abs() < 1e-12);
        assert!((ab.inertia[(0, 0)] - 0.2).abs() < 1e-12);
        let pose = Isometry3::new(Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.0, 0.0, 0.5));
        let t = a.transformed(&pose);
        let r = pose.rotation.to_rotation_matrix();
        assert!((t.com - (r * a.com + Vector3::z())).norm() < 1e-15);
        assert!((t.inertia - Matrix3::identity() * 0.1).amax() < 1e-15);
    }
}
