//! What the coordinate and weight-file types need from a planar chain's parameters: the
//! closed-form inverse-mass coordinate of a 2-link chain, the joint differences with the
//! chain's axis signs, and the chain's record in a weight file (both directions).

use crate::coords::weights::{Metric, ModelMetadata, RobotParams, RobotRecord};
use crate::coords::{Coordinates, JointDifferences, TwoLinkInverseMassPhi};
use crate::error::{OsmcError, Result};
use crate::planar::chain::{Link, PlanarChain};
use crate::robot::close;
use crate::task::Task;
use serde_json::Value;

impl TwoLinkInverseMassPhi {
    /// The coordinate of `chain` (two links; see the type for the derivation): with link-2
    /// centre of mass r₂, α = I₁ + m₁|r₁|² + m₂ l₁², β = m₂ l₁ |r₂|, δ = atan2(r₂y, r₂x).
    pub fn new(chain: &PlanarChain) -> Result<Self> {
        if chain.dof() != 2 {
            return Err(OsmcError::InvalidParameter {
                what: "two-link inverse-mass coordinate: chain dof".into(),
                index: 0,
                value: chain.dof() as f64,
                reason: "the closed form exists for 2-link chains with the task \"phi\" only"
                    .into(),
            });
        }
        let [l1, l2] = [chain.links()[0], chain.links()[1]];
        let r1sq = l1.com[0] * l1.com[0] + l1.com[1] * l1.com[1];
        let r2 = (l2.com[0] * l2.com[0] + l2.com[1] * l2.com[1]).sqrt();
        let alpha = l1.inertia + l1.mass * r1sq + l2.mass * l1.length * l1.length;
        let beta = l2.mass * l1.length * r2;
        let delta = l2.com[1].atan2(l2.com[0]);
        let pl = chain.placement();
        TwoLinkInverseMassPhi::from_parameters(
            alpha,
            beta,
            delta,
            [pl.signs[0], pl.signs[1]],
            [pl.offsets[0], pl.offsets[1]],
        )
    }
}

impl JointDifferences {
    /// The joint differences of `chain`, with its axis signs (URDF placement).
    pub fn for_chain(chain: &PlanarChain) -> Result<Self> {
        JointDifferences::with_signs(&chain.placement().signs)
    }
}

impl RobotParams {
    /// The record of `chain` in a weight file.
    pub fn from_chain(chain: &PlanarChain) -> Self {
        let links = chain.links();
        RobotParams {
            lengths: links.iter().map(|l| l.length).collect(),
            masses: links.iter().map(|l| l.mass).collect(),
            com: links.iter().map(|l| l.com).collect(),
            inertia: links.iter().map(|l| l.inertia).collect(),
            gravity: chain.gravity(),
        }
    }

    /// The chain this record describes (validated by [`PlanarChain::new`]; problems are
    /// reported as [`OsmcError::Weights`] on `metadata.robot…`).
    pub fn chain(&self) -> Result<PlanarChain> {
        self.validate()?;
        let links = (0..self.dof())
            .map(|i| Link {
                length: self.lengths[i],
                mass: self.masses[i],
                com: self.com[i],
                inertia: self.inertia[i],
            })
            .collect();
        PlanarChain::new(links, self.gravity).map_err(|e| OsmcError::Weights {
            tensor: "metadata.robot".into(),
            reason: e.to_string(),
        })
    }
}

impl ModelMetadata {
    /// Metadata for coordinates of `chain` and `task` ([`ModelMetadata::for_record`] with
    /// the chain's record).
    pub fn new(chain: &PlanarChain, task: &Task, metric: Metric, training: Value) -> Self {
        ModelMetadata::for_record(
            RobotRecord::Planar(RobotParams::from_chain(chain)),
            task,
            metric,
            training,
        )
    }

    /// The planar chain the model was trained for; a spatial model has none (its chain
    /// comes from its URDF, [`ModelMetadata::robot`]'s
    /// [`SpatialRobot`](crate::coords::weights::SpatialRobot)).
    pub fn chain(&self) -> Result<PlanarChain> {
        match &self.robot {
            RobotRecord::Planar(p) => p.chain(),
            RobotRecord::Spatial(s) => Err(OsmcError::Weights {
                tensor: "metadata.robot".into(),
                reason: format!(
                    "the model is for a spatial robot (URDF {:?}, tip {:?}, {} joints), not a planar chain; load the chain from its URDF",
                    s.urdf,
                    s.tip,
                    s.joint_names.len()
                ),
            }),
        }
    }
}

/// The check behind [`RobotModel::check_record`](crate::RobotModel::check_record) for a
/// planar chain: a planar record with the same links (length, mass, centre of mass,
/// inertia) and gravity, to [`RECORD_MATCH_RTOL`](crate::robot::RECORD_MATCH_RTOL).
pub(crate) fn check_record(chain: &PlanarChain, record: &RobotRecord) -> Result<()> {
    let mismatch = |reason: String| Err(OsmcError::ModelMismatch { reason });
    let Some(params) = record.planar() else {
        return mismatch(format!(
            "model is for a spatial {}-joint robot, this robot is a planar chain of {} links",
            record.dof(),
            chain.dof()
        ));
    };
    let model = params.chain()?;
    if model.dof() != chain.dof() {
        return mismatch(format!(
            "model is for a {}-joint robot, this robot has {}",
            model.dof(),
            chain.dof()
        ));
    }
    for (i, (a, b)) in model.links().iter().zip(chain.links()).enumerate() {
        let pairs = [
            ("length", a.length, b.length),
            ("mass", a.mass, b.mass),
            ("com x", a.com[0], b.com[0]),
            ("com y", a.com[1], b.com[1]),
            ("inertia", a.inertia, b.inertia),
        ];
        for (what, x, y) in pairs {
            if !close(x, y) {
                return mismatch(format!(
                    "model is for another robot: link {} {what} {x} in the model vs {y} in this robot",
                    i + 1
                ));
            }
        }
    }
    if !close(model.gravity(), chain.gravity()) {
        return mismatch(format!(
            "model was trained with gravity {} but this robot has {}",
            model.gravity(),
            chain.gravity()
        ));
    }
    Ok(())
}

/// The name of [`TwoLinkInverseMassPhi`] as scenario files and Python spell it.
const TWO_LINK_INVERSE_MASS_PHI: &str = crate::coords::ANALYTIC_NAMES[2];

/// The names of [`own_analytic_coordinates`].
pub(crate) const OWN_ANALYTIC_NAMES: &[&str] = &[TWO_LINK_INVERSE_MASS_PHI];

/// The analytic coordinates only a planar chain has: the closed-form inverse-mass
/// coordinate of a 2-link chain (takes no joints).
pub(crate) fn own_analytic_coordinates(
    chain: &PlanarChain,
    name: &str,
    joints: Option<&[usize]>,
) -> Option<Result<Coordinates>> {
    if name != TWO_LINK_INVERSE_MASS_PHI {
        return None;
    }
    if joints.is_some() {
        return Some(Err(OsmcError::Missing {
            what: format!("joints of the {name} coordinates"),
            reason: "only joint_subset and swivel take joints".into(),
        }));
    }
    Some(TwoLinkInverseMassPhi::new(chain).map(Coordinates::from))
}
