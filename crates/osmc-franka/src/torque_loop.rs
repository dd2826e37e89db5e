//! The controller inside franka-rs's torque callback (`Robot::control_torques`, libfranka's
//! `Robot::control` with a torque callback): per callback, the robot time advanced by the
//! period the robot reports, one controller step on the measured (q, q̇), the torque limits,
//! and a record kept; nothing allocates and nothing is written until the loop has ended.
//!
//! Gravity is the robot's: the controller's model has g = 0 ([`crate::robot_model`]), so the
//! command is the controller's τ less its g(q). On a controller error the loop stops stepping
//! it and ramps the torques to zero at the rate limit, then finishes the motion.

use crate::callback_timing::CallbackTimes;
use crate::controller_setup::FrankaController;
use crate::error::FrankaLoopError;
use crate::robot_model::FRANKA_DOF;
use crate::step_record::{StepRecord, StepRecords};
use crate::torque_limits::CONTROL_PERIOD;
use franka::{Robot, RobotState, Torques};
use std::time::Instant;

/// Room kept beyond the scheduled callbacks (a ramp to zero after a controller error).
const SPARE_CALLBACKS: usize = 2000;

/// The longest run (s of robot time): every callback's record is kept in memory (under 1 kB
/// each, so 10 minutes stay below 0.5 GB).
pub const MAX_DURATION: f64 = 600.0;

/// What one run of the loop gives.
#[derive(Debug)]
pub struct LoopOutcome {
    /// Every callback's record.
    pub records: StepRecords,
    /// Every callback's duration.
    pub times: CallbackTimes,
    /// Robot time reached (s).
    pub t_end: f64,
    /// Why the loop ended early: the controller refused, or the robot aborted.
    pub failure: Option<FrankaLoopError>,
}

/// The loop's state across callbacks: robot time, the last command, the records.
#[derive(Debug)]
pub struct CallbackState {
    duration: f64,
    t: f64,
    previous: Option<[f64; FRANKA_DOF]>,
    stopped: Option<(f64, String)>,
    rec: StepRecord,
    records: StepRecords,
    times: CallbackTimes,
}

impl CallbackState {
    /// For a run of `duration` s of robot time with task dimension m and r = 7 − m.
    pub fn new(m: usize, r: usize, duration: f64) -> Result<Self, FrankaLoopError> {
        if !(duration.is_finite() && duration > 0.0 && duration <= MAX_DURATION) {
            return Err(FrankaLoopError::bad(
                "--duration",
                format!("{duration} s: must be in (0, {MAX_DURATION}]"),
            ));
        }
        let capacity = (duration / CONTROL_PERIOD).ceil() as usize + SPARE_CALLBACKS;
        Ok(CallbackState {
            duration,
            t: 0.0,
            previous: None,
            stopped: None,
            rec: StepRecord::default(),
            records: StepRecords::with_capacity(m, r, capacity)?,
            times: CallbackTimes::with_capacity(capacity),
        })
    }

    /// One callback: the robot time advanced by `period` (s), the controller stepped on the
    /// state, the command limited and recorded. Allocation-free (but for a controller error).
    pub fn step(&mut self, ctl: &mut FrankaController, state: &RobotState, period: f64) -> Torques {
        let start = Instant::now();
        self.t += period;
        let t = self.t;
        // The rate limit starts from the torque the robot last had commanded.
        let prev = *self.previous.get_or_insert(state.tau_J_d);
        let mut cmd = [0.0; FRANKA_DOF];
        if self.stopped.is_none() {
            match ctl.lp.step(t, CONTROL_PERIOD, &state.q, &state.dq) {
                Ok(tau) => cmd.copy_from_slice(tau),
                Err(e) => self.stopped = Some((t, e.to_string())),
            }
        }
        let (m, r) = self.records.dims;
        let rec = &mut self.rec;
        rec.tau_controller = cmd;
        let clipped = ctl.limits.apply(&mut cmd, &prev);
        self.previous = Some(cmd);
        fill_record(rec, ctl, state, t, m, r);
        rec.tau = cmd;
        rec.clipped_effort = clipped.effort as u8;
        rec.clipped_rate = clipped.rate as u8;
        let finished = match self.stopped {
            None => t >= self.duration - 0.5 * CONTROL_PERIOD,
            Some(_) => cmd.iter().all(|v| *v == 0.0),
        };
        let elapsed = start.elapsed();
        rec.callback_s = elapsed.as_secs_f64();
        self.records.push(rec);
        self.times.push(elapsed);
        let mut out = Torques::new(cmd);
        out.motion_finished = finished;
        out
    }

    /// The outcome, with the robot's result of the loop.
    pub fn finish(self, address: &str, result: franka::FrankaResult<()>) -> LoopOutcome {
        let failure = match (self.stopped, result) {
            (Some((time, reason)), _) => Some(FrankaLoopError::Controller { time, reason }),
            (None, Err(source)) => Some(FrankaLoopError::robot(address, "the torque loop", source)),
            (None, Ok(())) => None,
        };
        LoopOutcome {
            records: self.records,
            times: self.times,
            t_end: self.t,
            failure,
        }
    }
}

/// Runs `ctl` on the robot for `duration` seconds of robot time; `cutoff_hz` is franka-rs's
/// low-pass filter of the command (1000 Hz: off).
pub fn run(
    robot: &Robot,
    address: &str,
    ctl: &mut FrankaController,
    duration: f64,
    cutoff_hz: f64,
) -> Result<LoopOutcome, FrankaLoopError> {
    let (m, r) = ctl.dims();
    let mut cb = CallbackState::new(m, r, duration)?;
    let result = robot.control_torques(
        |state: &RobotState, period| cb.step(ctl, state, period.as_secs_f64()),
        false,
        cutoff_hz,
    );
    Ok(cb.finish(address, result))
}

/// The record of one callback from the controller's last step and the robot's state.
fn fill_record(
    rec: &mut StepRecord,
    ctl: &FrankaController,
    state: &RobotState,
    t: f64,
    m: usize,
    r: usize,
) {
    rec.t = t;
    rec.q = state.q;
    rec.qd = state.dq;
    rec.tau_ext = state.tau_ext_hat_filtered;
    rec.hand = [state.O_T_EE[12], state.O_T_EE[13], state.O_T_EE[14]];
    rec.success_rate = state.control_command_success_rate;
    let out = ctl.lp.output();
    if let Some(x) = out.x {
        rec.x[..m].copy_from_slice(&x[..m]);
    }
    if let Some(xi) = out.xi {
        rec.xi[..r].copy_from_slice(&xi[..r]);
    }
    rec.sigma_min = out.sigma_min_ja.unwrap_or(0.0);
    let d = ctl.lp.desired();
    rec.x_d[..m].copy_from_slice(&d.pos[..m]);
    rec.xi_d[..r].copy_from_slice(&d.pos[m..m + r]);
    let sp = ctl.lp.setpoint();
    rec.x_set[..m].copy_from_slice(&sp[..m]);
    rec.xi_set[..r].copy_from_slice(&sp[m..m + r]);
}
