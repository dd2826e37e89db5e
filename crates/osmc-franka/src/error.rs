//! Errors of the torque loop, in the CLI's exit-code classes: bad input (exit 2: a scenario,
//! a URDF, an option), a robot that refused or a run that stopped (exit 1).

use osmc_sim::SimError;
use thiserror::Error;

/// Errors of the Franka torque loop.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum FrankaLoopError {
    /// The scenario, its coordinates or controller (osmc-sim's checks, by field).
    #[error(transparent)]
    Scenario(#[from] SimError),
    /// An input of this crate is wrong: the robot's URDF, an option, a scenario that cannot
    /// run on a Franka.
    #[error("{what}: {reason}")]
    BadInput {
        /// The input concerned (`--urdf`, `robot.task`, the robot's URDF, …).
        what: String,
        /// What is wrong, with its numbers.
        reason: String,
    },
    /// The robot (or franka-sim) refused or the connection failed.
    #[error("robot {address}: {action}: {source}")]
    Robot {
        /// The address connected to.
        address: String,
        /// What was being done (connecting, reading the state, the torque loop, …).
        action: &'static str,
        /// franka-rs's error (boxed: a control exception carries the robot's last states).
        #[source]
        source: Box<franka::FrankaError>,
    },
    /// The controller refused a measured state (non-finite, singular J_a, …); the loop sent the
    /// robot its last torques rate-limited towards zero and finished the motion.
    #[error("controller stopped at t = {time:.4} s: {reason}")]
    Controller {
        /// Robot time from the start of the loop (s).
        time: f64,
        /// The core's refusal.
        reason: String,
    },
    /// Writing an output failed.
    #[error("{path}: {reason}")]
    Output {
        /// The file being written.
        path: String,
        /// The operating system's message.
        reason: String,
    },
}

impl FrankaLoopError {
    /// The CLI's exit code: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            FrankaLoopError::Scenario(e) => e.exit_code(),
            FrankaLoopError::BadInput { .. } => 2,
            FrankaLoopError::Robot { .. }
            | FrankaLoopError::Controller { .. }
            | FrankaLoopError::Output { .. } => 1,
        }
    }

    /// A [`FrankaLoopError::Robot`].
    pub fn robot(address: &str, action: &'static str, source: franka::FrankaError) -> Self {
        FrankaLoopError::Robot {
            address: address.to_string(),
            action,
            source: Box::new(source),
        }
    }

    /// A [`FrankaLoopError::BadInput`].
    pub fn bad(what: impl Into<String>, reason: impl ToString) -> Self {
        FrankaLoopError::BadInput {
            what: what.into(),
            reason: reason.to_string(),
        }
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, FrankaLoopError>;
