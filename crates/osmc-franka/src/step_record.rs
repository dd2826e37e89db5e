//! What the torque loop keeps of each callback, in a buffer sized for the run before it
//! starts (no allocation and no I/O inside the 1 kHz callback), and the MCAP log written from
//! it after the loop: osmc-sim's `/state` samples (osmc_sim::log, the simulator's writer) and
//! a `/franka` topic with what only a robot has — the callback time, the robot's own hand
//! position (`O_T_EE`), the command success rate, the torques before and after the limits.

use crate::error::{FrankaLoopError, Result};
use crate::robot_model::FRANKA_DOF;
use osmc_sim::log::{Energy, RunLog, Stamp, StateMsg, StatusMsg};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The largest task (a pose) and self-motion dimension a record holds.
const MAX_TASK: usize = 6;

/// One callback.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepRecord {
    /// Robot time from the loop's start (s).
    pub t: f64,
    /// Measured joint angles (rad).
    pub q: [f64; FRANKA_DOF],
    /// Measured joint velocities (rad/s).
    pub qd: [f64; FRANKA_DOF],
    /// The controller's torques (N·m, gravity left to the robot).
    pub tau_controller: [f64; FRANKA_DOF],
    /// The torques sent, after the effort and rate limits (N·m).
    pub tau: [f64; FRANKA_DOF],
    /// The robot's estimate of external torques (`tau_ext_hat_filtered`, N·m).
    pub tau_ext: [f64; FRANKA_DOF],
    /// Task coordinates x (first `m`).
    pub x: [f64; MAX_TASK],
    /// Desired task coordinates fed to the controller.
    pub x_d: [f64; MAX_TASK],
    /// The schedule's task set point.
    pub x_set: [f64; MAX_TASK],
    /// Self-motion coordinates ξ (first `r`).
    pub xi: [f64; MAX_TASK],
    /// Desired ξ fed to the controller.
    pub xi_d: [f64; MAX_TASK],
    /// The schedule's ξ set point.
    pub xi_set: [f64; MAX_TASK],
    /// σ_min(J_a) when the controller reports it, else 0.
    pub sigma_min: f64,
    /// The robot's own hand position (`O_T_EE` translation, m).
    pub hand: [f64; 3],
    /// The robot's `control_command_success_rate`.
    pub success_rate: f64,
    /// The callback's duration (s).
    pub callback_s: f64,
    /// Joints cut to their effort limit / rate-limited in this command.
    pub clipped_effort: u8,
    /// See `clipped_effort`.
    pub clipped_rate: u8,
}

/// The records of one run.
#[derive(Debug, Clone)]
pub struct StepRecords {
    /// m (task) and r (self-motion) dimensions.
    pub dims: (usize, usize),
    steps: Vec<StepRecord>,
}

impl StepRecords {
    /// Room for `capacity` callbacks; later ones are not kept.
    pub fn with_capacity(m: usize, r: usize, capacity: usize) -> Result<Self> {
        if m > MAX_TASK || r > MAX_TASK {
            return Err(FrankaLoopError::bad(
                "robot.task",
                format!("m = {m}, r = {r}: a record holds at most {MAX_TASK} of each"),
            ));
        }
        Ok(StepRecords {
            dims: (m, r),
            steps: Vec::with_capacity(capacity),
        })
    }

    /// Keeps one record (no allocation while there is room).
    pub fn push(&mut self, rec: &StepRecord) {
        if self.steps.len() < self.steps.capacity() {
            self.steps.push(*rec);
        }
    }

    /// The records, in callback order.
    pub fn steps(&self) -> &[StepRecord] {
        &self.steps
    }

    /// The largest distance of the robot's hand from its position at the first callback, over
    /// the records with `t` in `[from, to]` (m).
    pub fn hand_deviation(&self, from: f64, to: f64) -> f64 {
        let Some(first) = self.steps.first() else {
            return 0.0;
        };
        self.steps
            .iter()
            .filter(|s| s.t >= from && s.t <= to)
            .map(|s| {
                (0..3)
                    .map(|k| (s.hand[k] - first.hand[k]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max)
    }

    /// Writes the log: metadata, `/state` per record (osmc-sim's schema) and `/franka`.
    pub fn write_mcap(
        &self,
        out: &Path,
        inputs: &[PathBuf],
        meta: &BTreeMap<String, String>,
        status: &StatusMsg,
    ) -> Result<PathBuf> {
        let (m, r) = self.dims;
        let mut log = RunLog::create(out, inputs, false, meta)?;
        let channel = log.add_json_channel("osmc.FrankaStep", FRANKA_SCHEMA, FRANKA_TOPIC)?;
        for s in &self.steps {
            let msg = StateMsg {
                timestamp: Stamp::from_secs(s.t),
                t: s.t,
                q: s.q.to_vec(),
                qd: s.qd.to_vec(),
                tau: s.tau.to_vec(),
                tau_ext: s.tau_ext.to_vec(),
                x: s.x[..m].to_vec(),
                x_d: s.x_d[..m].to_vec(),
                x_set: s.x_set[..m].to_vec(),
                xi: s.xi[..r].to_vec(),
                xi_d: s.xi_d[..r].to_vec(),
                xi_set: s.xi_set[..r].to_vec(),
                // Not computed in the loop (the robot's model, not osmc's, is the plant).
                xdd_err: vec![0.0; m],
                xdd_curv: vec![0.0; m],
                xdd_cc: vec![0.0; m],
                energy: Energy {
                    kinetic: 0.0,
                    potential: 0.0,
                    total: 0.0,
                },
                sigma_min: s.sigma_min,
                in_domain: true,
                // Position and velocity are the robot's to keep; the command was limited to
                // the efforts and the torque rate before it was sent (the joints it clipped).
                limits: [
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    s.clipped_effort.max(s.clipped_rate) as f64,
                ],
            };
            log.write_state(&msg)?;
            let step = FrankaStepMsg {
                timestamp: Stamp::from_secs(s.t),
                t: s.t,
                callback_us: s.callback_s * 1e6,
                hand: s.hand,
                success_rate: s.success_rate,
                tau_controller: s.tau_controller,
                clipped_effort: s.clipped_effort,
                clipped_rate: s.clipped_rate,
            };
            log.write_json(channel, s.t, &step)?;
        }
        Ok(log.finish(status)?)
    }
}

/// Topic of the per-callback robot quantities.
pub const FRANKA_TOPIC: &str = "/franka";

/// One `/franka` message (schema `osmc.FrankaStep`).
#[derive(Debug, Clone, Serialize)]
struct FrankaStepMsg {
    timestamp: Stamp,
    t: f64,
    callback_us: f64,
    hand: [f64; 3],
    success_rate: f64,
    tau_controller: [f64; FRANKA_DOF],
    clipped_effort: u8,
    clipped_rate: u8,
}

const FRANKA_SCHEMA: &str = r#"{
  "title": "osmc.FrankaStep",
  "description": "One torque callback on a Franka (docs/franka.md)",
  "type": "object",
  "properties": {
    "timestamp": {"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}}, "required": ["sec", "nsec"]},
    "t": {"type": "number", "description": "robot time from the loop's start (s)"},
    "callback_us": {"type": "number", "description": "the callback's duration (µs)"},
    "hand": {"type": "array", "items": {"type": "number"}, "description": "the robot's O_T_EE translation (m)"},
    "success_rate": {"type": "number", "description": "the robot's control_command_success_rate"},
    "tau_controller": {"type": "array", "items": {"type": "number"}, "description": "the controller's torques before the limits (N m)"},
    "clipped_effort": {"type": "integer", "description": "joints cut to their effort limit"},
    "clipped_rate": {"type": "integer", "description": "joints whose change was cut to the torque-rate limit"}
  },
  "required": ["timestamp", "t", "callback_us", "hand", "success_rate", "tau_controller", "clipped_effort", "clipped_rate"]
}"#;
