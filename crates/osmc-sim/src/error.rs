//! Errors of the simulator. They fall in the three classes of the CLI's exit codes:
//! bad input (exit 2: a file, the field and what is wrong), a failed run (exit 1: the time
//! and the reason; the log keeps what was simulated), and I/O while writing outputs.

use osmc_core::OsmcError;
use thiserror::Error;

/// Errors of scenario loading and simulation.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SimError {
    /// A scenario or model file is wrong: unknown key, wrong type, inconsistent sizes,
    /// a model for another robot or task, a missing file.
    #[error("{file}: {field}: {reason}")]
    BadInput {
        /// The file concerned (scenario, URDF or model).
        file: String,
        /// The field (`controller.stiffness`, `schedule[2].x_d`, ...) or `"file"`.
        field: String,
        /// What is wrong.
        reason: String,
        /// The core's error behind it, with its numbers (when osmc-core refused).
        #[source]
        cause: Option<Box<OsmcError>>,
    },
    /// The simulation diverged or hit a singularity.
    #[error("run failed at t = {time:.4} s: {reason}")]
    RunFailed {
        /// Simulated time at which the run stopped (s).
        time: f64,
        /// What happened (NaN, |q̇| beyond the bound, J_a singular, ...).
        reason: String,
        /// The core's error behind it (a singular J_a, a non-finite state, ...).
        #[source]
        cause: Option<Box<OsmcError>>,
    },
    /// Writing an output (log, JSON) failed.
    #[error("{path}: {reason}")]
    Output {
        /// The file being written.
        path: String,
        /// The operating system's or the MCAP writer's message.
        reason: String,
    },
}

impl SimError {
    /// The CLI's exit code for this error: 2 for bad input, 1 for a failed run or output.
    pub fn exit_code(&self) -> i32 {
        match self {
            SimError::BadInput { .. } => 2,
            SimError::RunFailed { .. } | SimError::Output { .. } => 1,
        }
    }

    /// The core's error behind this one, if osmc-core refused.
    pub fn core_error(&self) -> Option<&OsmcError> {
        match self {
            SimError::BadInput { cause, .. } | SimError::RunFailed { cause, .. } => {
                cause.as_deref()
            }
            SimError::Output { .. } => None,
        }
    }

    pub(crate) fn bad(file: &str, field: &str, reason: impl Reason) -> Self {
        let (reason, cause) = reason.split();
        SimError::BadInput {
            file: file.to_string(),
            field: field.to_string(),
            reason,
            cause: cause.map(Box::new),
        }
    }

    pub(crate) fn failed(time: f64, reason: impl Reason) -> Self {
        let (reason, cause) = reason.split();
        SimError::RunFailed {
            time,
            reason,
            cause: cause.map(Box::new),
        }
    }

    pub(crate) fn output(path: &std::path::Path, reason: impl ToString) -> Self {
        SimError::Output {
            path: path.display().to_string(),
            reason: reason.to_string(),
        }
    }
}

/// What a [`SimError`] says: a message, and the core's error when there is one.
pub(crate) trait Reason {
    fn split(self) -> (String, Option<OsmcError>);
}

impl Reason for OsmcError {
    fn split(self) -> (String, Option<OsmcError>) {
        (self.to_string(), Some(self))
    }
}

impl Reason for crate::closed_loop::LoopFailure {
    fn split(self) -> (String, Option<OsmcError>) {
        match self {
            crate::closed_loop::LoopFailure::Core(e) => e.split(),
        }
    }
}

impl Reason for String {
    fn split(self) -> (String, Option<OsmcError>) {
        (self, None)
    }
}

impl Reason for &String {
    fn split(self) -> (String, Option<OsmcError>) {
        (self.clone(), None)
    }
}

impl Reason for &str {
    fn split(self) -> (String, Option<OsmcError>) {
        (self.to_string(), None)
    }
}

/// Result alias of the simulator.
pub type SimResult<T> = std::result::Result<T, SimError>;
