//! The JSON document under the metadata key `"osmc"`: parsing and validating it (known
//! version, activation and metric; a valid robot and task with m < n).

use super::robot::{Metric, RobotRecord};
use super::{FORMAT_VERSION, METADATA_KEY};
use crate::coords::domain::Domain;
use crate::coords::mlp::Normalisation;
use crate::coords::tensors::weights_err;
use crate::error::{OsmcError, Result};
use crate::robot::RobotModel;
use crate::task::Task;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The JSON document stored under the metadata key `"osmc"` (see docs/weights.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelMetadata {
    /// Format version; only [`FORMAT_VERSION`] is known.
    pub format_version: u64,
    /// The robot the coordinates belong to (planar parameters or a spatial URDF record).
    pub robot: RobotRecord,
    /// The task string (`"x"`, `"xy"`, …); m = its size, r = n − m.
    pub task: String,
    /// The orthogonality metric.
    pub metric: Metric,
    /// Hidden-layer activation; only `"tanh"`.
    pub activation: String,
    /// Input normalisation q̃ = (q − offset) ⊙ scale, or `None`.
    pub normalisation: Option<Normalisation>,
    /// Free-form training record (config, final losses, angle statistics, …).
    pub training: Value,
    /// Where the coordinates were fitted (joint box, σ_min threshold, task region); optional,
    /// files written before it existed have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub domain: Option<Domain>,
}

impl ModelMetadata {
    /// Metadata for coordinates of the robot `robot` records (version [`FORMAT_VERSION`],
    /// tanh, no normalisation; [`save_weights`](super::save_weights) writes the network's own
    /// normalisation anyway).
    pub fn for_record(robot: RobotRecord, task: &Task, metric: Metric, training: Value) -> Self {
        ModelMetadata {
            format_version: FORMAT_VERSION,
            robot,
            task: task.to_string(),
            metric,
            activation: "tanh".to_string(),
            normalisation: None,
            training,
            domain: None,
        }
    }

    /// Number of joints n of the model's robot.
    pub fn dof(&self) -> usize {
        self.robot.dof()
    }

    /// The task space the coordinates complete.
    pub fn task_space(&self) -> Result<Task> {
        Task::parse(&self.task).map_err(|e| weights_err("metadata.task", e.to_string()))
    }

    /// Checks that these coordinates may run on `robot` for `task`: the task they complete
    /// (`task`'s axes in order) and the robot they were trained for
    /// ([`RobotModel::check_record`]: joints, links, tip, gravity). The simulator's model
    /// loading and Python's controllers refuse with this message.
    pub fn check_use<R: RobotModel>(&self, robot: &R, task: &Task) -> Result<()> {
        let own = self.task_space()?;
        if own != *task {
            return Err(OsmcError::ModelMismatch {
                reason: format!(
                    "model is for task {:?}, the controller's task is {:?}",
                    own.to_string(),
                    task.to_string()
                ),
            });
        }
        robot.check_record(&self.robot)
    }

    /// Parses and validates the JSON document (every key present, known version,
    /// activation and metric; a valid chain and task with m < n).
    pub fn from_json(json: &str) -> Result<Self> {
        let value: Value = serde_json::from_str(json).map_err(|e| {
            weights_err(
                "metadata",
                format!("the \"{METADATA_KEY}\" entry is not valid JSON: {e}"),
            )
        })?;
        let Value::Object(map) = &value else {
            return Err(weights_err(
                "metadata",
                "the \"osmc\" entry must be a JSON object",
            ));
        };
        // Version first: a newer file may have other keys.
        let version = map
            .get("format_version")
            .ok_or_else(|| weights_err("metadata.format_version", "missing key"))?;
        match version.as_u64() {
            Some(FORMAT_VERSION) => {}
            _ => {
                return Err(weights_err(
                    "metadata.format_version",
                    format!(
                        "unknown format version {version}; this osmc reads version {FORMAT_VERSION}"
                    ),
                ));
            }
        }
        for key in [
            "robot",
            "task",
            "metric",
            "activation",
            "normalisation",
            "training",
        ] {
            if !map.contains_key(key) {
                return Err(weights_err(format!("metadata.{key}"), "missing key"));
            }
        }
        if map["activation"] != "tanh" {
            return Err(weights_err(
                "metadata.activation",
                format!(
                    "unknown activation {}; only \"tanh\" is supported",
                    map["activation"]
                ),
            ));
        }
        match map["metric"].as_str() {
            Some("identity" | "inverse_mass") => {}
            _ => {
                return Err(weights_err(
                    "metadata.metric",
                    format!(
                        "unknown metric {}; expected \"identity\" or \"inverse_mass\"",
                        map["metric"]
                    ),
                ));
            }
        }
        let field = |key: &str| -> String { format!("metadata.{key}") };
        let meta = ModelMetadata {
            format_version: FORMAT_VERSION,
            robot: RobotRecord::from_value(&map["robot"])?,
            task: serde_json::from_value(map["task"].clone())
                .map_err(|e| weights_err(field("task"), e.to_string()))?,
            metric: serde_json::from_value(map["metric"].clone())
                .map_err(|e| weights_err(field("metric"), e.to_string()))?,
            activation: "tanh".to_string(),
            normalisation: serde_json::from_value(map["normalisation"].clone())
                .map_err(|e| weights_err(field("normalisation"), e.to_string()))?,
            training: map["training"].clone(),
            domain: match map.get("domain") {
                None | Some(Value::Null) => None,
                Some(d) => Some(
                    serde_json::from_value(d.clone())
                        .map_err(|e| weights_err(field("domain"), e.to_string()))?,
                ),
            },
        };
        let n = meta.robot.dof();
        let task = meta.task_space()?;
        let m = task.dim();
        if m >= n {
            return Err(weights_err(
                "metadata.task",
                format!(
                    "task {:?} has m = {m} coordinates but the robot only n = {n} joints: no redundancy",
                    meta.task
                ),
            ));
        }
        if let Some(d) = &meta.domain {
            d.validate(n, m)?;
        }
        Ok(meta)
    }

    /// The JSON document as written into the file.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string(self).map_err(|e| weights_err("metadata", e.to_string()))
    }
}
