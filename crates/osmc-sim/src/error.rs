//! Errors of the simulator. They fall in the three classes of the CLI's exit codes:
//! bad input (exit 2: a file, the field and what is wrong), a failed run (exit 1: the time
//! and the reason; the log keeps what was simulated), and I/O while writing outputs.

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
    },
    /// The simulation diverged or hit a singularity.
    #[error("run failed at t = {time:.4} s: {reason}")]
    RunFailed {
        /// Simulated time at which the run stopped (s).
        time: f64,
        /// What happened (NaN, |q̇| beyond the bound, J_a singular, ...).
        reason: String,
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

    pub(crate) fn bad(file: &str, field: &str, reason: impl ToString) -> Self {
        SimError::BadInput {
            file: file.to_string(),
            field: field.to_string(),
            reason: reason.to_string(),
        }
    }

    pub(crate) fn failed(time: f64, reason: impl ToString) -> Self {
        SimError::RunFailed {
            time,
            reason: reason.to_string(),
        }
    }

    pub(crate) fn output(path: &std::path::Path, reason: impl ToString) -> Self {
        SimError::Output {
            path: path.display().to_string(),
            reason: reason.to_string(),
        }
    }
}

/// Result alias of the simulator.
pub type SimResult<T> = std::result::Result<T, SimError>;
