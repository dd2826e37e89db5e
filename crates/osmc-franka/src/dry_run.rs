//! A dry run: the robot model, the controller, the schedule and the first torques the loop
//! would command on a given state — computed, printed, never sent.

use crate::controller_setup::FrankaController;
use crate::error::{FrankaLoopError, Result};
use crate::robot_model::FRANKA_DOF;
use crate::torque_limits::CONTROL_PERIOD;
use std::fmt::Write;

/// Where the state of a dry run came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateSource {
    /// The robot's state (read once, nothing commanded).
    Robot,
    /// The scenario's `initial.q0`, at rest (no robot reachable).
    Scenario,
}

fn list(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", parts.join(", "))
}

/// The robot model, the controller and the schedule of `ctl`.
pub fn describe(ctl: &FrankaController) -> String {
    let mut s = String::new();
    let (m, r) = ctl.dims();
    let names = ctl.lp.robot().joint_names();
    // Writing into a String cannot fail.
    let _ = writeln!(s, "robot model: URDF {}", ctl.urdf.origin);
    let _ = writeln!(
        s,
        "  {} joints {:?}, tip {} ({}), task {} (m = {m}, r = {r})",
        names.len(),
        names,
        ctl.adapted.tip,
        ctl.adapted.tip_reason,
        ctl.lp.task()
    );
    let _ = writeln!(
        s,
        "  gravity: left to the robot (the controller's model has g = 0); torques limited to \
         the URDF's efforts {} N·m and {} N·m/s",
        list(&ctl.limits.effort),
        ctl.limits.rate
    );
    let _ = writeln!(
        s,
        "controller: {} {}",
        ctl.lp.controller_name(),
        ctl.lp.controller_parameters()
    );
    let _ = writeln!(
        s,
        "schedule ({}; set points [x_d; xi_d], from the start [x0; xi0] = {}):",
        if ctl.lp.has_prefilter() {
            "through the scenario's prefilter"
        } else {
            "steps"
        },
        list(ctl.lp.xa0())
    );
    for (t, sp) in ctl.lp.changes() {
        let _ = writeln!(s, "  t = {t:.3} s: {}", list(sp));
    }
    s.pop();
    s
}

/// The first torques the loop would command on (q, q̇): the controller's and, limited, what
/// would be sent; `previous` is the torque the rate limit starts from (the robot's `tau_J_d`,
/// or zero).
pub fn first_step(
    ctl: &mut FrankaController,
    q: &[f64; FRANKA_DOF],
    qd: &[f64; FRANKA_DOF],
    previous: &[f64; FRANKA_DOF],
    source: StateSource,
) -> Result<String> {
    let state = match source {
        StateSource::Robot => "the robot's state (nothing commanded)",
        StateSource::Scenario => "the scenario's initial.q0 at rest",
    };
    let tau = ctl
        .lp
        .step(0.0, CONTROL_PERIOD, q, qd)
        .map_err(|e| FrankaLoopError::Controller {
            time: 0.0,
            reason: format!("on {state} q = {}: {e}", list(q)),
        })?
        .to_vec();
    let mut cmd = tau.clone();
    ctl.limits.apply(&mut cmd, previous);
    let mut s = String::new();
    let _ = writeln!(s, "first step on {state}: q = {}", list(q));
    let _ = writeln!(s, "  controller torques {}", list(&tau));
    let _ = write!(s, "  commanded (limited) {}", list(&cmd));
    Ok(s)
}
