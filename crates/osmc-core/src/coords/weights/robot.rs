//! The robot a model belongs to, as its weight file records it: the orthogonality metric,
//! a planar chain by its parameters or a spatial chain by its URDF record.

use crate::coords::tensors::weights_err;
use crate::error::Result;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The metric A(q) under which the coordinates were trained to be orthogonal to the task
/// (thesis eq. 4.14): J A Nᵀ = 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// A = I: kinematic decoupling.
    Identity,
    /// A = M⁻¹(q): dynamic decoupling.
    InverseMass,
}

impl Metric {
    /// The name used in the file.
    pub fn name(self) -> &'static str {
        match self {
            Metric::Identity => "identity",
            Metric::InverseMass => "inverse_mass",
        }
    }
}

/// Chain parameters as stored in the file (one entry per link, base to tip).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotParams {
    /// Link lengths (m).
    pub lengths: Vec<f64>,
    /// Link masses (kg).
    pub masses: Vec<f64>,
    /// Centres of mass in the link frames (m).
    pub com: Vec<[f64; 2]>,
    /// Inertias about the centres of mass (kg·m²).
    pub inertia: Vec<f64>,
    /// Gravity along −y (m/s²).
    pub gravity: f64,
}

impl RobotParams {
    /// n, the number of links the record describes.
    pub fn dof(&self) -> usize {
        self.lengths.len()
    }

    /// Checks the record on its own, without building a chain: one entry per link in every
    /// list. (The physics — positive lengths and masses, finite numbers — is checked by the
    /// planar chain built from it, [`RobotParams::chain`].)
    pub fn validate(&self) -> Result<()> {
        let n = self.lengths.len();
        for (key, len) in [
            ("masses", self.masses.len()),
            ("com", self.com.len()),
            ("inertia", self.inertia.len()),
        ] {
            if len != n {
                return Err(weights_err(
                    format!("metadata.robot.{key}"),
                    format!("has {len} entries but robot.lengths has {n}"),
                ));
            }
        }
        Ok(())
    }
}

/// A spatial robot as stored in the file: where its URDF is, which tip link, gravity and the
/// joints in order. The URDF itself is not in the file; whoever runs the model loads its own
/// URDF and compares it with this record ([`SpatialRobot::reference`] pins the kinematics and
/// masses by numbers, so a changed URDF under the same name is caught).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpatialRobot {
    /// Always `"spatial"` (the tag that tells a spatial record from a planar one).
    pub kind: String,
    /// The URDF the model was trained on: relative to the directory of the model file (or
    /// absolute; [`SpatialRobot::urdf_path`]).
    pub urdf: String,
    /// The tip link of the chain.
    pub tip: String,
    /// Gravity magnitude along −z of the base (m/s²).
    pub gravity: f64,
    /// The actuated joints, base to tip (n = their number).
    pub joint_names: Vec<String>,
    /// Numbers that pin the robot: the tip position and diag M at one configuration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<RobotReference>,
}

/// The tip position and the mass matrix diagonal of a spatial robot at one configuration,
/// recorded by the trainer so that a runtime can check it holds the same robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotReference {
    /// The configuration (rad / m), n entries.
    pub q: Vec<f64>,
    /// Tip position (m) in the base frame at `q`.
    pub tip_position: [f64; 3],
    /// diag M(q) (kg·m² / kg), n entries.
    pub mass_diagonal: Vec<f64>,
}

/// The robot a model belongs to: a planar chain by its parameters (format version 1 as
/// shipped) or a spatial chain by its URDF ([`SpatialRobot`], tagged `"kind": "spatial"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RobotRecord {
    /// A planar chain (no `kind` key, or `"kind": "planar"` on reading).
    Planar(RobotParams),
    /// A spatial chain from a URDF.
    Spatial(SpatialRobot),
}

impl RobotRecord {
    /// Number of joints n.
    pub fn dof(&self) -> usize {
        match self {
            RobotRecord::Planar(p) => p.dof(),
            RobotRecord::Spatial(s) => s.joint_names.len(),
        }
    }

    /// Gravity (m/s²) the model was trained with.
    pub fn gravity(&self) -> f64 {
        match self {
            RobotRecord::Planar(p) => p.gravity,
            RobotRecord::Spatial(s) => s.gravity,
        }
    }

    /// The planar parameters, if this is a planar robot.
    pub fn planar(&self) -> Option<&RobotParams> {
        match self {
            RobotRecord::Planar(p) => Some(p),
            RobotRecord::Spatial(_) => None,
        }
    }

    /// The spatial record, if this is a spatial robot.
    pub fn spatial(&self) -> Option<&SpatialRobot> {
        match self {
            RobotRecord::Spatial(s) => Some(s),
            RobotRecord::Planar(_) => None,
        }
    }

    /// `"planar"` or `"spatial"`.
    pub fn kind(&self) -> &'static str {
        match self {
            RobotRecord::Planar(_) => "planar",
            RobotRecord::Spatial(_) => "spatial",
        }
    }

    /// Parses `metadata.robot`: `"kind": "spatial"` selects [`SpatialRobot`], no kind or
    /// `"planar"` the planar parameters; anything else is refused naming the key.
    pub(super) fn from_value(value: &Value) -> Result<Self> {
        let Value::Object(robot) = value else {
            return Err(weights_err(
                "metadata.robot",
                format!("must be a JSON object (got {value})"),
            ));
        };
        match robot.get("kind").map(|k| k.as_str()) {
            Some(Some("spatial")) => {
                for key in ["urdf", "tip", "gravity", "joint_names"] {
                    if !robot.contains_key(key) {
                        return Err(weights_err(format!("metadata.robot.{key}"), "missing key"));
                    }
                }
                let s: SpatialRobot = serde_json::from_value(value.clone())
                    .map_err(|e| weights_err("metadata.robot", e.to_string()))?;
                s.validate()?;
                Ok(RobotRecord::Spatial(s))
            }
            None | Some(Some("planar")) => {
                for key in ["lengths", "masses", "com", "inertia", "gravity"] {
                    if !robot.contains_key(key) {
                        return Err(weights_err(format!("metadata.robot.{key}"), "missing key"));
                    }
                }
                let mut planar = robot.clone();
                planar.remove("kind");
                let p: RobotParams = serde_json::from_value(Value::Object(planar))
                    .map_err(|e| weights_err("metadata.robot", e.to_string()))?;
                p.validate()?;
                Ok(RobotRecord::Planar(p))
            }
            Some(_) => Err(weights_err(
                "metadata.robot.kind",
                format!(
                    "unknown robot kind {}; expected \"planar\" or \"spatial\"",
                    robot["kind"]
                ),
            )),
        }
    }
}

impl SpatialRobot {
    /// The recorded URDF as a path: relative to the directory of the model file `model` (a
    /// weight file, or the model directory holding it), the rule for every path written in a
    /// file (docs/logs.md, "Paths").
    pub fn urdf_path(&self, model: &std::path::Path) -> std::path::PathBuf {
        let file = crate::coords::model_file(model);
        file.parent()
            .unwrap_or(std::path::Path::new(""))
            .join(&self.urdf)
    }

    /// Checks the record on its own: kind, at least one joint, finite gravity ≥ 0, a
    /// reference of n entries with finite numbers.
    pub fn validate(&self) -> Result<()> {
        if self.kind != "spatial" {
            return Err(weights_err(
                "metadata.robot.kind",
                format!("expected \"spatial\", got {:?}", self.kind),
            ));
        }
        let n = self.joint_names.len();
        if n == 0 {
            return Err(weights_err(
                "metadata.robot.joint_names",
                "is empty: a robot needs at least one joint",
            ));
        }
        if !(self.gravity.is_finite() && self.gravity >= 0.0) {
            return Err(weights_err(
                "metadata.robot.gravity",
                format!("must be finite and >= 0 (got {})", self.gravity),
            ));
        }
        if let Some(r) = &self.reference {
            for (key, len) in [("q", r.q.len()), ("mass_diagonal", r.mass_diagonal.len())] {
                if len != n {
                    return Err(weights_err(
                        format!("metadata.robot.reference.{key}"),
                        format!("has {len} entries but robot.joint_names has {n}"),
                    ));
                }
            }
            let all = r.q.iter().chain(&r.tip_position).chain(&r.mass_diagonal);
            if let Some(v) = all.copied().find(|v| !v.is_finite()) {
                return Err(weights_err(
                    "metadata.robot.reference",
                    format!("holds a non-finite number ({v})"),
                ));
            }
        }
        Ok(())
    }
}
