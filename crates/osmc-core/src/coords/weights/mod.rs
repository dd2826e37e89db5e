//! The weight file of a learned coordinate model: safetensors with tensors
//! `layers.{i}.weight` (out × in, row-major, F32 or F64) and `layers.{i}.bias` (out), and one
//! JSON document under the metadata key `"osmc"` describing the robot, task, metric,
//! activation, input normalisation and training record. Specified in docs/weights.md.
//!
//! Loading validates everything a controller relies on and returns
//! [`OsmcError::Weights`] naming the tensor or metadata key and the shapes involved (or
//! [`OsmcError::Io`] when the file cannot be read). The network's own consistency (bias
//! lengths, chaining, finite numbers) is checked where the network is built
//! (`coords/tensors.rs`, shared with [`Mlp::new`]); here only what the file adds: tensor
//! names, dtypes and ranks, and agreement with the metadata (n inputs, r outputs). F32
//! tensors are kept as f32 for the f32 evaluation and widened (exactly) for the f64 one.

use super::domain::Domain;
use super::mlp::{Mlp, Normalisation};
use super::tensors::{RawLayer, Values, shape_str, weights_err};
use crate::chain::{Link, PlanarChain};
use crate::error::{OsmcError, Result};
use crate::task::Task;
use safetensors::{Dtype, SafeTensorError, SafeTensors, tensor::TensorView};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::{BTreeSet, HashMap};
use std::path::Path;

/// The only format version this osmc reads and writes.
pub const FORMAT_VERSION: u64 = 1;

/// The safetensors metadata key holding osmc's JSON document.
pub const METADATA_KEY: &str = "osmc";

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
    /// The parameters of an existing chain.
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

    /// The chain these parameters describe (validated by [`PlanarChain::new`]; problems are
    /// reported as [`OsmcError::Weights`] on `metadata.robot…`).
    pub fn chain(&self) -> Result<PlanarChain> {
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
        let links = (0..n)
            .map(|i| Link {
                length: self.lengths[i],
                mass: self.masses[i],
                com: self.com[i],
                inertia: self.inertia[i],
            })
            .collect();
        PlanarChain::new(links, self.gravity)
            .map_err(|e| weights_err("metadata.robot", e.to_string()))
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
    /// The URDF the model was trained on, as the trainer named it (relative to the
    /// repository root, or absolute).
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
            RobotRecord::Planar(p) => p.lengths.len(),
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
    fn from_value(value: &Value) -> Result<Self> {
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
    /// A record for the URDF `urdf` (as the caller names it) of `chain`; no reference
    /// numbers (see [`SpatialRobot::with_reference`]).
    pub fn new(urdf: impl Into<String>, chain: &crate::spatial::SpatialChain) -> Self {
        SpatialRobot {
            kind: "spatial".to_string(),
            urdf: urdf.into(),
            tip: chain.tip_name().to_string(),
            gravity: chain.gravity().norm(),
            joint_names: chain.joint_names().to_vec(),
            reference: None,
        }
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
    /// Metadata for coordinates of `chain` and `task` (version [`FORMAT_VERSION`], tanh, no
    /// normalisation; [`save_weights`] writes the network's own normalisation anyway).
    pub fn new(chain: &PlanarChain, task: &Task, metric: Metric, training: Value) -> Self {
        ModelMetadata {
            format_version: FORMAT_VERSION,
            robot: RobotRecord::Planar(RobotParams::from_chain(chain)),
            task: task.to_string(),
            metric,
            activation: "tanh".to_string(),
            normalisation: None,
            training,
            domain: None,
        }
    }

    /// Metadata for coordinates of a spatial robot (`robot` as recorded by the caller).
    pub fn new_spatial(robot: SpatialRobot, task: &Task, metric: Metric, training: Value) -> Self {
        ModelMetadata {
            format_version: FORMAT_VERSION,
            robot: RobotRecord::Spatial(robot),
            task: task.to_string(),
            metric,
            activation: "tanh".to_string(),
            normalisation: None,
            training,
            domain: None,
        }
    }

    /// The planar chain the model was trained for; a spatial model has none (its chain
    /// comes from its URDF, [`ModelMetadata::robot`]'s [`SpatialRobot`]).
    pub fn chain(&self) -> Result<PlanarChain> {
        match &self.robot {
            RobotRecord::Planar(p) => p.chain(),
            RobotRecord::Spatial(s) => Err(weights_err(
                "metadata.robot",
                format!(
                    "the model is for a spatial robot (URDF {:?}, tip {:?}, {} joints), not a planar chain; load the chain from its URDF",
                    s.urdf,
                    s.tip,
                    s.joint_names.len()
                ),
            )),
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
        let n = match &meta.robot {
            RobotRecord::Planar(_) => meta.chain()?.dof(),
            RobotRecord::Spatial(s) => s.joint_names.len(),
        };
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

/// Reads `path` with [`load_weights_from_bytes`]; a file that cannot be read is
/// [`OsmcError::Io`].
pub fn load_weights(path: impl AsRef<Path>) -> Result<(Mlp, ModelMetadata)> {
    let path = path.as_ref();
    let io = |reason: String| OsmcError::Io {
        path: path.display().to_string(),
        reason,
    };
    // Read at most one byte past the limit: /dev/zero or a huge file is refused, not read
    // for ever into memory.
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(
        &mut std::io::Read::take(
            std::fs::File::open(path).map_err(|e| io(e.to_string()))?,
            MAX_WEIGHTS_BYTES as u64 + 1,
        ),
        &mut bytes,
    )
    .map_err(|e| io(e.to_string()))?;
    if bytes.len() > MAX_WEIGHTS_BYTES {
        return Err(io(format!(
            "larger than the limit of {MAX_WEIGHTS_BYTES} bytes (osmc_core::coords::MAX_WEIGHTS_BYTES); a coordinate network is a few MB"
        )));
    }
    load_weights_from_bytes(&bytes)
}

/// Largest weight file read (bytes): 1 GiB, far above any coordinate network.
pub const MAX_WEIGHTS_BYTES: usize = 1 << 30;

/// Parses a weight file held in memory and validates it against its own metadata: the
/// layers chain, in₀ = n (the robot's joints), out_{L−1} = r = n − m, every number is
/// finite, and the metadata is complete and of a known version.
pub fn load_weights_from_bytes(bytes: &[u8]) -> Result<(Mlp, ModelMetadata)> {
    let (_, header) = SafeTensors::read_metadata(bytes).map_err(|e| file_error(bytes, e))?;
    let tensors = SafeTensors::deserialize(bytes).map_err(|e| file_error(bytes, e))?;
    let json = header
        .metadata()
        .as_ref()
        .and_then(|m| m.get(METADATA_KEY))
        .ok_or_else(|| {
            weights_err(
                "metadata",
                format!("the safetensors metadata has no \"{METADATA_KEY}\" entry"),
            )
        })?;
    let meta = ModelMetadata::from_json(json)?;
    let n = meta.dof();
    let m = meta.task_space()?.dim();
    let r = n - m;

    // Collect layer indices; everything else is refused.
    let mut indices = BTreeSet::new();
    for name in tensors.names() {
        let index = name
            .strip_prefix("layers.")
            .and_then(|rest| {
                rest.strip_suffix(".weight")
                    .or_else(|| rest.strip_suffix(".bias"))
            })
            .and_then(|i| i.parse::<usize>().ok());
        match index {
            Some(i) => {
                indices.insert(i);
            }
            None => {
                return Err(weights_err(
                    name,
                    "unexpected tensor; an osmc file holds only layers.{i}.weight and layers.{i}.bias",
                ));
            }
        }
    }
    let count = indices.len();
    if count == 0 {
        return Err(weights_err(
            "layers.0.weight",
            "missing: the file holds no layers",
        ));
    }
    if let Some(i) = (0..count).find(|i| !indices.contains(i)) {
        return Err(weights_err(
            format!("layers.{i}.weight"),
            format!(
                "missing layer: the file has layers {:?}, which must be numbered contiguously from 0",
                indices.iter().collect::<Vec<_>>()
            ),
        ));
    }

    let mut layers = Vec::with_capacity(count);
    for l in 0..count {
        let wname = format!("layers.{l}.weight");
        let bname = format!("layers.{l}.bias");
        let w = get_tensor(&tensors, &wname)?;
        let b = get_tensor(&tensors, &bname)?;
        let (ws, bs) = (w.shape().to_vec(), b.shape().to_vec());
        let [rows, cols] = ws[..] else {
            return Err(weights_err(
                &wname,
                format!("shape {} must have 2 dimensions (out, in)", shape_str(&ws)),
            ));
        };
        if bs.len() != 1 {
            return Err(weights_err(
                &bname,
                format!("shape {} must have 1 dimension (out,)", shape_str(&bs)),
            ));
        }
        if l == 0 && cols != n {
            return Err(weights_err(
                &wname,
                format!(
                    "shape {}: input size {cols} does not match the robot's n = {n} joints",
                    shape_str(&ws)
                ),
            ));
        }
        if l == count - 1 && rows != r {
            return Err(weights_err(
                &wname,
                format!(
                    "shape {}: output size {rows} does not match r = n - m = {n} - {m} = {r} (task {:?})",
                    shape_str(&ws),
                    meta.task
                ),
            ));
        }
        layers.push(RawLayer {
            weight: read_values(&wname, &w)?,
            shape: [rows, cols],
            bias: read_values(&bname, &b)?,
        });
    }
    let mlp = Mlp::from_raw(layers, meta.normalisation.clone())?;
    Ok((mlp, meta))
}

fn get_tensor<'a>(tensors: &SafeTensors<'a>, name: &str) -> Result<TensorView<'a>> {
    tensors
        .tensor(name)
        .map_err(|_| weights_err(name, "missing tensor"))
}

/// The numbers of an F32 or F64 tensor, in their own precision (finiteness is checked with
/// the network, `tensors::check_network`).
fn read_values(name: &str, t: &TensorView<'_>) -> Result<Values> {
    let data = t.data();
    Ok(match t.dtype() {
        Dtype::F64 => Values::F64(
            data.chunks_exact(8)
                .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
                .collect(),
        ),
        Dtype::F32 => Values::F32(
            data.chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect(),
        ),
        other => {
            return Err(weights_err(
                name,
                format!(
                    "dtype {other:?} of shape {} is not supported; use F32 or F64",
                    shape_str(t.shape())
                ),
            ));
        }
    })
}

/// Classifies a safetensors parse failure: a file whose header announces more bytes than
/// it has is truncated; anything else is not a safetensors file.
fn file_error(bytes: &[u8], e: SafeTensorError) -> OsmcError {
    let declared = bytes
        .get(..8)
        .map(|h| u64::from_le_bytes([h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7]]));
    let looks_like_header = bytes.get(8) == Some(&b'{');
    let reason = match (&e, declared) {
        (SafeTensorError::MetadataIncompleteBuffer, _) => {
            format!(
                "truncated or padded file ({} bytes): the header's tensor offsets do not end at the end of the file",
                bytes.len()
            )
        }
        (SafeTensorError::InvalidHeaderLength, Some(n)) if looks_like_header => format!(
            "truncated file: the header declares {n} bytes of JSON but only {} bytes follow the 8-byte length",
            bytes.len() - 8
        ),
        (SafeTensorError::HeaderTooSmall, _) => {
            format!(
                "not a safetensors file: {} bytes, shorter than the 8-byte header length",
                bytes.len()
            )
        }
        _ => format!("not a safetensors file: {e}"),
    };
    weights_err("file", reason)
}

/// Serialises a network and its metadata (tensors as F64). The JSON's `normalisation` is
/// taken from the network. The result is validated by loading it back, so this never
/// produces a file [`load_weights`] refuses.
pub fn weights_to_bytes(mlp: &Mlp, meta: &ModelMetadata) -> Result<Vec<u8>> {
    let mut meta = meta.clone();
    meta.normalisation = mlp.normalisation();
    let json = meta.to_json()?;
    let mut owned: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::with_capacity(2 * mlp.num_layers());
    for l in 0..mlp.num_layers() {
        let (Some(w), Some(b)) = (mlp.weight(l), mlp.bias(l)) else {
            continue;
        };
        let mut wb = Vec::with_capacity(w.nrows() * w.ncols() * 8);
        for i in 0..w.nrows() {
            for j in 0..w.ncols() {
                wb.extend_from_slice(&w[(i, j)].to_le_bytes());
            }
        }
        owned.push((format!("layers.{l}.weight"), vec![w.nrows(), w.ncols()], wb));
        owned.push((
            format!("layers.{l}.bias"),
            vec![b.len()],
            b.iter().flat_map(|x| x.to_le_bytes()).collect(),
        ));
    }
    let views = owned
        .iter()
        .map(|(name, shape, data)| {
            TensorView::new(Dtype::F64, shape.clone(), data)
                .map(|v| (name.clone(), v))
                .map_err(|e| weights_err(name, e.to_string()))
        })
        .collect::<Result<Vec<_>>>()?;
    let info = HashMap::from([(METADATA_KEY.to_string(), json)]);
    let bytes = safetensors::serialize(views, Some(info))
        .map_err(|e| weights_err("file", e.to_string()))?;
    load_weights_from_bytes(&bytes)?;
    Ok(bytes)
}

/// Writes [`weights_to_bytes`] to `path` ([`OsmcError::Io`] when that fails).
pub fn save_weights(path: impl AsRef<Path>, mlp: &Mlp, meta: &ModelMetadata) -> Result<()> {
    let bytes = weights_to_bytes(mlp, meta)?;
    let path = path.as_ref();
    std::fs::write(path, bytes).map_err(|e| OsmcError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}
