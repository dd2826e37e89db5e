//! MCAP logs: JSON messages with jsonschema schemas, so Foxglove plots every field and the
//! 3-D panel animates the arm. Topics and fields are documented in docs/logs.md.
//!
//! The file is written to an exclusive temporary beside `<out>` (`output_file.rs`) and
//! renamed to `<out>` when it is finished — also after a failed or interrupted run (the log
//! keeps what was simulated, `/status` says how it ended). Only a process that is killed
//! outright (SIGKILL, a crash, power loss) leaves the temporary `.<out>.<random>.partial`,
//! whose completed chunks `mcap recover` can read; `<out>` itself is then untouched.

use crate::error::{SimError, SimResult};
use crate::output_file::{OutputFile, error_chain};
use mcap::records::{MessageHeader, Metadata};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Topic of the per-sample state.
pub const STATE_TOPIC: &str = "/state";
/// Topic of the arm drawing.
pub const SCENE_TOPIC: &str = "/arm";
/// Topic of the static base frame.
pub const TF_TOPIC: &str = "/tf";
/// Topic of the end-of-run status and metrics.
pub const STATUS_TOPIC: &str = "/status";
/// Frame of the arm drawing.
pub const FRAME: &str = "base";

/// A time stamp as Foxglove expects it.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Stamp {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds.
    pub nsec: u32,
}

impl Stamp {
    /// From simulated seconds.
    pub fn from_secs(t: f64) -> Self {
        let ns = nanos(t);
        Stamp {
            sec: (ns / 1_000_000_000) as u32,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// Kinetic, potential and total energy (J).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Energy {
    /// T = ½ q̇ᵀ M q̇.
    pub kinetic: f64,
    /// V in the gravity field.
    pub potential: f64,
    /// T + V.
    pub total: f64,
}

/// One sample of `/state` (schema `osmc.State`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct StateMsg {
    /// Log time.
    pub timestamp: Stamp,
    /// Simulated time (s).
    pub t: f64,
    /// Joint angles (rad).
    pub q: Vec<f64>,
    /// Joint velocities (rad/s).
    pub qd: Vec<f64>,
    /// Controller output: joint torques (N·m) in the dynamic loop, commanded joint velocities
    /// (rad/s) in the kinematic loop.
    pub tau: Vec<f64>,
    /// External joint torques (N·m).
    pub tau_ext: Vec<f64>,
    /// Task coordinates x = f(q).
    pub x: Vec<f64>,
    /// Desired task coordinates fed to the controller (after the prefilter / on the path).
    pub x_d: Vec<f64>,
    /// Commanded task set point (the schedule's value, before the prefilter).
    pub x_set: Vec<f64>,
    /// Self-motion coordinates ξ = φ(q).
    pub xi: Vec<f64>,
    /// Desired self-motion coordinates fed to the controller.
    pub xi_d: Vec<f64>,
    /// Commanded self-motion set point.
    pub xi_set: Vec<f64>,
    /// ẍ_err = J M⁻¹ τ_self (eq. 6.5; τ_self = Nᵀη): task acceleration from the self-motion
    /// controller. Kinematic loop: the task velocity J u_self instead.
    pub xdd_err: Vec<f64>,
    /// ẍ_curv = J̇ q̇ (eq. 6.5).
    pub xdd_curv: Vec<f64>,
    /// ẍ_CC = J M⁻¹ C q̇ (eq. 6.5, enters ẍ with a minus sign).
    pub xdd_cc: Vec<f64>,
    /// Energies.
    pub energy: Energy,
    /// Smallest singular value of J_a = [J; N] (0 without coordinates).
    pub sigma_min: f64,
    /// False while q lies outside the coordinate model's domain (joint box, σ_min(J)
    /// threshold, task region of its training); true inside or when the model has none.
    pub in_domain: bool,
    /// Joints beyond the robot's position, velocity, effort and effort-rate limits at this
    /// step, then the joints whose torque saturation clamped (5 counts; zeros for a robot
    /// without limits).
    pub limits: [f64; 5],
}

/// `/status` (schema `osmc.Status`): written once at the end.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct StatusMsg {
    /// Log time (end of the run).
    pub timestamp: Stamp,
    /// Simulated time reached (s).
    pub t: f64,
    /// "ok", "failed" (diverged / singular; `reason` says why) or "interrupted" (a signal
    /// stopped the run; `reason` names it).
    pub status: String,
    /// Failure reason ("" when ok).
    pub reason: String,
    /// The metrics as a JSON string (see docs/logs.md).
    pub metrics_json: String,
}

const STATE_SCHEMA: &str = r#"{
  "title": "osmc.State",
  "description": "One sample of the closed loop (docs/logs.md)",
  "type": "object",
  "properties": {
    "timestamp": {"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}}, "required": ["sec", "nsec"]},
    "t": {"type": "number", "description": "simulated time (s)"},
    "q": {"type": "array", "items": {"type": "number"}, "description": "joint angles (rad)"},
    "qd": {"type": "array", "items": {"type": "number"}, "description": "joint velocities (rad/s)"},
    "tau": {"type": "array", "items": {"type": "number"}, "description": "controller output: torques (N m) or, kinematic loop, joint velocities (rad/s)"},
    "tau_ext": {"type": "array", "items": {"type": "number"}, "description": "external joint torques (N m)"},
    "x": {"type": "array", "items": {"type": "number"}, "description": "task coordinates"},
    "x_d": {"type": "array", "items": {"type": "number"}, "description": "desired task coordinates (after prefilter)"},
    "x_set": {"type": "array", "items": {"type": "number"}, "description": "commanded task set point"},
    "xi": {"type": "array", "items": {"type": "number"}, "description": "self-motion coordinates"},
    "xi_d": {"type": "array", "items": {"type": "number"}, "description": "desired self-motion coordinates (after prefilter)"},
    "xi_set": {"type": "array", "items": {"type": "number"}, "description": "commanded self-motion set point"},
    "xdd_err": {"type": "array", "items": {"type": "number"}, "description": "J M^-1 tau_self (eq. 6.5)"},
    "xdd_curv": {"type": "array", "items": {"type": "number"}, "description": "Jdot qdot (eq. 6.5)"},
    "xdd_cc": {"type": "array", "items": {"type": "number"}, "description": "J M^-1 C qdot (eq. 6.5)"},
    "energy": {"type": "object", "properties": {"kinetic": {"type": "number"}, "potential": {"type": "number"}, "total": {"type": "number"}}, "required": ["kinetic", "potential", "total"]},
    "sigma_min": {"type": "number", "description": "smallest singular value of J_a"},
    "in_domain": {"type": "boolean", "description": "q inside the coordinate model's domain"},
    "limits": {"type": "array", "items": {"type": "number"}, "minItems": 5, "maxItems": 5, "description": "joints beyond the robot's position, velocity, effort and effort-rate limits, then joints saturated"}
  },
  "required": ["timestamp", "t", "q", "qd", "tau", "tau_ext", "x", "x_d", "x_set", "xi", "xi_d", "xi_set", "xdd_err", "xdd_curv", "xdd_cc", "energy", "sigma_min"]
}"#;

const STATUS_SCHEMA: &str = r#"{
  "title": "osmc.Status",
  "type": "object",
  "properties": {
    "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
    "t": {"type": "number"},
    "status": {"type": "string", "enum": ["ok", "failed", "interrupted"]},
    "reason": {"type": "string"},
    "metrics_json": {"type": "string"}
  },
  "required": ["timestamp", "t", "status", "reason", "metrics_json"]
}"#;

/// The subset of Foxglove's `foxglove.SceneUpdate` JSON schema that the arm drawing uses
/// (https://docs.foxglove.dev/docs/visualization/message-schemas/scene-update).
const SCENE_SCHEMA: &str = r##"{
  "title": "foxglove.SceneUpdate",
  "type": "object",
  "$defs": {
    "time": {"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}},
    "vec3": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}},
    "quat": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}},
    "pose": {"type": "object", "properties": {"position": {"$ref": "#/$defs/vec3"}, "orientation": {"$ref": "#/$defs/quat"}}},
    "color": {"type": "object", "properties": {"r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}}},
    "sphere": {"type": "object", "properties": {"pose": {"$ref": "#/$defs/pose"}, "size": {"$ref": "#/$defs/vec3"}, "color": {"$ref": "#/$defs/color"}}},
    "line": {"type": "object", "properties": {
      "type": {"type": "integer", "description": "0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST"},
      "pose": {"$ref": "#/$defs/pose"}, "thickness": {"type": "number"}, "scale_invariant": {"type": "boolean"},
      "points": {"type": "array", "items": {"$ref": "#/$defs/vec3"}}, "color": {"$ref": "#/$defs/color"},
      "colors": {"type": "array", "items": {"$ref": "#/$defs/color"}}, "indices": {"type": "array", "items": {"type": "integer"}}}},
    "entity": {"type": "object", "properties": {
      "timestamp": {"$ref": "#/$defs/time"}, "frame_id": {"type": "string"}, "id": {"type": "string"},
      "lifetime": {"$ref": "#/$defs/time"}, "frame_locked": {"type": "boolean"},
      "metadata": {"type": "array", "items": {"type": "object", "properties": {"key": {"type": "string"}, "value": {"type": "string"}}}},
      "arrows": {"type": "array"}, "cubes": {"type": "array"},
      "spheres": {"type": "array", "items": {"$ref": "#/$defs/sphere"}},
      "cylinders": {"type": "array"},
      "lines": {"type": "array", "items": {"$ref": "#/$defs/line"}},
      "triangles": {"type": "array"}, "texts": {"type": "array"}, "models": {"type": "array"}}}
  },
  "properties": {
    "deletions": {"type": "array", "items": {"type": "object"}},
    "entities": {"type": "array", "items": {"$ref": "#/$defs/entity"}}
  }
}"##;

/// The subset of `foxglove.FrameTransforms` used for the static base frame.
const TF_SCHEMA: &str = r##"{
  "title": "foxglove.FrameTransforms",
  "type": "object",
  "properties": {
    "transforms": {"type": "array", "items": {"type": "object", "properties": {
      "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
      "parent_frame_id": {"type": "string"}, "child_frame_id": {"type": "string"},
      "translation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}},
      "rotation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}}}}}
  }
}"##;

/// The MCAP writer of one run.
pub struct RunLog {
    writer: Option<mcap::Writer<BufWriter<File>>>,
    file: Option<OutputFile>,
    out: PathBuf,
    state: u16,
    scene: Option<u16>,
    tf: u16,
    status: u16,
    seq: u32,
    buf: Vec<u8>,
}

impl std::fmt::Debug for RunLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunLog").field("out", &self.out).finish()
    }
}

/// The SHA-256 of a file as lowercase hex (what `sha256sum` prints): a log names the exact
/// model it ran.
pub fn sha256_of(path: &Path) -> SimResult<String> {
    use sha2::Digest;
    let bytes = osmc_core::files::read_regular(
        path,
        osmc_core::coords::MAX_WEIGHTS_BYTES as u64,
        "osmc_core::coords::MAX_WEIGHTS_BYTES",
    )
    .map_err(|e| {
        SimError::bad(
            &path.display().to_string(),
            "coordinates.model",
            e.to_string(),
        )
    })?;
    Ok(sha2::Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

fn mcap_err(path: &Path, e: mcap::McapError) -> SimError {
    SimError::output(path, format!("writing the MCAP log: {}", error_chain(&e)))
}

impl RunLog {
    /// Creates the exclusive temporary for `out` and registers the channels; `meta` goes
    /// into a metadata record.
    pub fn create(
        out: &Path,
        inputs: &[std::path::PathBuf],
        scene: bool,
        meta: &BTreeMap<String, String>,
    ) -> SimResult<Self> {
        let output = OutputFile::create(out, inputs)?;
        let file = output.writer()?;
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library(format!("osmc {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|e| mcap_err(out, e))?;
        let none = BTreeMap::new();
        let channel = |w: &mut mcap::Writer<_>, name: &str, schema: &str, topic: &str| {
            let sid = w
                .add_schema(name, "jsonschema", schema.as_bytes())
                .map_err(|e| mcap_err(out, e))?;
            w.add_channel(sid, topic, "json", &none)
                .map_err(|e| mcap_err(out, e))
        };
        let state = channel(&mut w, "osmc.State", STATE_SCHEMA, STATE_TOPIC)?;
        let scene_id = if scene {
            Some(channel(
                &mut w,
                "foxglove.SceneUpdate",
                SCENE_SCHEMA,
                SCENE_TOPIC,
            )?)
        } else {
            None
        };
        let tf = channel(&mut w, "foxglove.FrameTransforms", TF_SCHEMA, TF_TOPIC)?;
        let status = channel(&mut w, "osmc.Status", STATUS_SCHEMA, STATUS_TOPIC)?;
        w.write_metadata(&Metadata {
            name: "scenario".into(),
            metadata: meta.clone(),
        })
        .map_err(|e| mcap_err(out, e))?;
        let mut log = RunLog {
            writer: Some(w),
            file: Some(output),
            out: out.to_path_buf(),
            state,
            scene: scene_id,
            tf,
            status,
            seq: 0,
            buf: Vec::with_capacity(4096),
        };
        log.write_tf()?;
        Ok(log)
    }

    fn put(&mut self, channel: u16, t: f64) -> SimResult<()> {
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| SimError::output(&self.out, "log already finished"))?;
        let ns = nanos(t);
        w.write_to_known_channel(
            &MessageHeader {
                channel_id: channel,
                sequence: self.seq,
                log_time: ns,
                publish_time: ns,
            },
            &self.buf,
        )
        .map_err(|e| mcap_err(&self.out, e))?;
        self.seq = self.seq.wrapping_add(1);
        Ok(())
    }

    fn write_tf(&mut self) -> SimResult<()> {
        let msg = serde_json::json!({
            "transforms": [{
                "timestamp": Stamp::from_secs(0.0),
                "parent_frame_id": "world",
                "child_frame_id": FRAME,
                "translation": {"x": 0.0, "y": 0.0, "z": 0.0},
                "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
            }]
        });
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, &msg).map_err(|e| SimError::output(&self.out, e))?;
        self.put(self.tf, 0.0)
    }

    /// Registers one more topic of JSON messages with its jsonschema (a front end's own
    /// quantities beside `/state`, e.g. osmc-franka's `/franka`); returns its channel for
    /// [`RunLog::write_json`].
    pub fn add_json_channel(&mut self, name: &str, schema: &str, topic: &str) -> SimResult<u16> {
        let out = self.out.clone();
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| SimError::output(&out, "log already finished"))?;
        let sid = w
            .add_schema(name, "jsonschema", schema.as_bytes())
            .map_err(|e| mcap_err(&out, e))?;
        w.add_channel(sid, topic, "json", &BTreeMap::new())
            .map_err(|e| mcap_err(&out, e))
    }

    /// Writes one JSON message at time `t` (s) on a channel of [`RunLog::add_json_channel`].
    pub fn write_json<T: Serialize>(&mut self, channel: u16, t: f64, msg: &T) -> SimResult<()> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg).map_err(|e| SimError::output(&self.out, e))?;
        self.put(channel, t)
    }

    /// Writes one `/state` sample.
    pub fn write_state(&mut self, msg: &StateMsg) -> SimResult<()> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg).map_err(|e| SimError::output(&self.out, e))?;
        self.put(self.state, msg.t)
    }

    /// Writes one `/arm` drawing: links as a line strip through the joint positions
    /// (base … tip, 3-D; a planar chain's in z = 0), joints as spheres. Skipped when the
    /// scene is off.
    pub fn write_scene(&mut self, t: f64, points: &[[f64; 3]]) -> SimResult<()> {
        let Some(ch) = self.scene else {
            return Ok(());
        };
        let identity = serde_json::json!({
            "position": {"x": 0.0, "y": 0.0, "z": 0.0},
            "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
        });
        let pts: Vec<_> = points
            .iter()
            .map(|p| serde_json::json!({"x": p[0], "y": p[1], "z": p[2]}))
            .collect();
        let last = points.len().saturating_sub(1);
        let spheres: Vec<_> = points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let (size, color) = if i == last {
                    (
                        0.04,
                        serde_json::json!({"r": 0.9, "g": 0.3, "b": 0.1, "a": 1.0}),
                    )
                } else {
                    (
                        0.05,
                        serde_json::json!({"r": 0.2, "g": 0.2, "b": 0.2, "a": 1.0}),
                    )
                };
                serde_json::json!({
                    "pose": {"position": {"x": p[0], "y": p[1], "z": p[2]},
                             "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                    "size": {"x": size, "y": size, "z": size},
                    "color": color
                })
            })
            .collect();
        let msg = serde_json::json!({
            "deletions": [],
            "entities": [{
                "timestamp": Stamp::from_secs(t),
                "frame_id": FRAME,
                "id": "arm",
                "lifetime": {"sec": 0, "nsec": 0},
                "frame_locked": false,
                "metadata": [],
                "arrows": [], "cubes": [], "cylinders": [], "triangles": [], "texts": [], "models": [],
                "spheres": spheres,
                "lines": [{
                    "type": 0,
                    "pose": identity,
                    "thickness": 0.02,
                    "scale_invariant": false,
                    "points": pts,
                    "color": {"r": 0.1, "g": 0.4, "b": 0.8, "a": 1.0},
                    "colors": [],
                    "indices": []
                }]
            }]
        });
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, &msg).map_err(|e| SimError::output(&self.out, e))?;
        self.put(ch, t)
    }

    /// Writes `/status` and a `metrics` metadata record, finishes the file and renames it.
    pub fn finish(mut self, status: &StatusMsg) -> SimResult<PathBuf> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, status).map_err(|e| SimError::output(&self.out, e))?;
        self.put(self.status, status.t)?;
        let mut w = self
            .writer
            .take()
            .ok_or_else(|| SimError::output(&self.out, "log already finished"))?;
        let mut md = BTreeMap::new();
        md.insert("status".to_string(), status.status.clone());
        md.insert("reason".to_string(), status.reason.clone());
        md.insert("metrics".to_string(), status.metrics_json.clone());
        w.write_metadata(&Metadata {
            name: "metrics".into(),
            metadata: md,
        })
        .map_err(|e| mcap_err(&self.out, e))?;
        w.finish().map_err(|e| mcap_err(&self.out, e))?;
        let mut inner = w.into_inner();
        std::io::Write::flush(&mut inner).map_err(|e| SimError::output(&self.out, e))?;
        drop(inner);
        let file = self
            .file
            .take()
            .ok_or_else(|| SimError::output(&self.out, "log already finished"))?;
        file.commit()
    }
}

/// The first entry of `msg` that JSON cannot carry (NaN, ±inf): field name, index, value.
pub fn first_non_finite(msg: &StateMsg) -> Option<(&'static str, usize, f64)> {
    let fields: [(&'static str, &[f64]); 16] = [
        ("t", std::slice::from_ref(&msg.t)),
        ("q", &msg.q),
        ("qd", &msg.qd),
        ("tau", &msg.tau),
        ("tau_ext", &msg.tau_ext),
        ("x", &msg.x),
        ("x_d", &msg.x_d),
        ("x_set", &msg.x_set),
        ("xi", &msg.xi),
        ("xi_d", &msg.xi_d),
        ("xi_set", &msg.xi_set),
        ("xdd_err", &msg.xdd_err),
        ("xdd_curv", &msg.xdd_curv),
        ("xdd_cc", &msg.xdd_cc),
        ("sigma_min", std::slice::from_ref(&msg.sigma_min)),
        (
            "energy",
            &[msg.energy.kinetic, msg.energy.potential, msg.energy.total],
        ),
    ];
    fields.iter().find_map(|(name, v)| {
        v.iter()
            .position(|x| !x.is_finite())
            .map(|i| (*name, i, v[i]))
    })
}
