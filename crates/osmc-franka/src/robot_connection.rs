//! Connecting to a robot (or franka-sim) through franka-rs, its state, and its URDF: served by
//! the robot on FCI v10 (`GetRobotModel`), or a file in its place.

use crate::error::{FrankaLoopError, Result};
use crate::robot_model::RobotUrdf;
use franka::{RealtimeConfig, Robot, RobotState};
use std::path::Path;

/// Connects to `address` (`host` or `host:port`; the FCI port 1337 by default). `realtime`
/// false is franka-rs's `RealtimeConfig::Ignore` (franka-sim, a machine without a realtime
/// kernel); true raises the loop to `SCHED_FIFO` and refuses a kernel that is not realtime.
pub fn connect(address: &str, realtime: bool) -> Result<Robot> {
    let config = if realtime {
        RealtimeConfig::Enforce
    } else {
        RealtimeConfig::Ignore
    };
    Robot::new(address, config)
        .map_err(|source| FrankaLoopError::robot(address, "connecting", source))
}

/// One robot state.
pub fn read_state(robot: &Robot, address: &str) -> Result<RobotState> {
    robot
        .read_once()
        .map_err(|source| FrankaLoopError::robot(address, "reading the state", source))
}

/// The robot's URDF: the one it serves, else `fallback` (an FCI v5 robot serves none).
pub fn robot_urdf(robot: &Robot, address: &str, fallback: Option<&Path>) -> Result<RobotUrdf> {
    match robot.robot_model() {
        Ok(text) => RobotUrdf::served(text, address),
        Err(source) => match fallback {
            Some(path) => RobotUrdf::file(path),
            None => Err(FrankaLoopError::robot(
                address,
                "fetching its URDF (give --urdf for a robot that serves none)",
                source,
            )),
        },
    }
}
