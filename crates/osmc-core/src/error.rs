//! The one error type of osmc. Every variant carries the offending values so that a
//! message can name the culprit without the caller having to reconstruct it.

use thiserror::Error;

/// Errors returned by every fallible osmc function.
///
/// Variants carry the values that were wrong (`expected`/`got`, the index of a bad
/// number, the name of a URDF joint). Nothing in osmc panics on user input; bad input
/// comes back as one of these.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum OsmcError {
    /// An argument has the wrong length or shape.
    #[error("{what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// The argument, e.g. `"q"` or `"tau"`.
        what: String,
        /// The expected shape, e.g. `"3"` or `"(3, 3)"`.
        expected: String,
        /// The shape that was passed.
        got: String,
    },
    /// A number that must be finite is NaN or infinite.
    #[error("{what}[{index}] is not finite ({})", fmt_num(*.value))]
    NonFinite {
        /// The argument, e.g. `"q"` or `"lengths"`.
        what: String,
        /// Position of the first non-finite entry.
        index: usize,
        /// The value found there.
        value: f64,
    },
    /// A parameter is outside its allowed range (a length ≤ 0, a mass ≤ 0, ...).
    #[error("{what}[{index}] = {} is invalid: {reason}", fmt_num(*.value))]
    InvalidParameter {
        /// The parameter, e.g. `"lengths"` or `"masses"`.
        what: String,
        /// Index of the offending entry (0 for scalars).
        index: usize,
        /// The value found.
        value: f64,
        /// What it must satisfy.
        reason: String,
    },
    /// The number of joints is outside 1..=16.
    #[error("a chain needs between 1 and {max} joints, got {got}")]
    DofOutOfRange {
        /// The number of joints asked for.
        got: usize,
        /// The largest supported number of joints.
        max: usize,
    },
    /// A task string is not an ordered, non-empty subset of `x`, `y`, `phi`.
    #[error("invalid task {task:?}: {reason}")]
    InvalidTask {
        /// The string that was given.
        task: String,
        /// Why it was refused.
        reason: String,
    },
    /// The mass matrix (or another SPD matrix) could not be factorised.
    #[error("{what} is not positive definite")]
    NotPositiveDefinite {
        /// Which matrix.
        what: String,
    },
    /// A matrix that must be inverted is (nearly) singular: the edge of a coordinate chart.
    #[error(
        "{what} is singular: smallest singular value {:.3e} below {threshold:.3e}",
        .sigma_min.max(0.0)
    )]
    Singular {
        /// Which matrix, e.g. `"J_a"`.
        what: String,
        /// Its smallest singular value.
        sigma_min: f64,
        /// The threshold it fell below.
        threshold: f64,
    },
    /// A URDF file could not be turned into a planar chain.
    #[error("URDF {element}: {reason}")]
    Urdf {
        /// The joint or link (`"joint 'j2'"`, `"link 'l3'"`) or `"file"`.
        element: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        reason: String,
    },
    /// A weight file is malformed.
    #[error("weights {tensor}: {reason}")]
    Weights {
        /// The tensor or metadata key concerned (`"layers.1.weight"`, `"metadata"`).
        tensor: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A model file's robot record does not describe the robot it is used with.
    #[error("{reason}")]
    ModelMismatch {
        /// What differs, with both numbers.
        reason: String,
    },
    /// An iterative solver (inverse kinematics) stopped at its iteration cap.
    #[error(
        "{what} did not converge: residual {residual:.3e} above {tolerance:.3e} after {iterations} iterations"
    )]
    NotConverged {
        /// The solver, e.g. `"inverse kinematics"`.
        what: String,
        /// Iterations made.
        iterations: usize,
        /// The residual norm reached.
        residual: f64,
        /// The tolerance it had to fall below.
        tolerance: f64,
    },
    /// A sampler could not collect the requested number of samples.
    #[error(
        "sampling: only {got} of {wanted} samples accepted after {draws} draws; \
         the region or threshold rejects almost everything"
    )]
    SamplingExhausted {
        /// Samples requested.
        wanted: usize,
        /// Samples accepted.
        got: usize,
        /// Draws made before giving up.
        draws: usize,
    },
    /// The caller asked a long computation to stop (Python: a pending KeyboardInterrupt).
    #[error("{what}: interrupted")]
    Interrupted {
        /// The computation.
        what: String,
    },
    /// A name (controller, coordinate kind) is not one of the known ones.
    #[error("unknown {what} {got:?}; known: {known}")]
    UnknownName {
        /// What was named, e.g. `"controller"`.
        what: String,
        /// The name given.
        got: String,
        /// The accepted names, comma-separated.
        known: String,
    },
    /// A required input was not given (coordinates for a controller that needs them, …).
    #[error("{what}: {reason}")]
    Missing {
        /// The input, e.g. `"augmented_impedance coordinates"`.
        what: String,
        /// Why it is needed.
        reason: String,
    },
    /// A result does not fit in the memory the process may use.
    #[error("{what}: cannot allocate {bytes} bytes")]
    OutOfMemory {
        /// What was being allocated, e.g. `"sample_configurations output (count × n)"`.
        what: String,
        /// The size asked for.
        bytes: usize,
    },
}

/// A number for a message: the shortest decimal that round-trips, in exponent notation
/// outside [1e-4, 1e15) so that 1e300 prints as `1e300`, not as 301 digits.
pub fn fmt_num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Result alias used throughout osmc.
pub type Result<T> = std::result::Result<T, OsmcError>;

impl OsmcError {
    pub(crate) fn dim(what: &str, expected: impl ToString, got: impl ToString) -> Self {
        OsmcError::DimensionMismatch {
            what: what.to_string(),
            expected: expected.to_string(),
            got: got.to_string(),
        }
    }
}

/// Checks that `v` has length `n` and holds only finite numbers.
pub(crate) fn check_vec(what: &str, v: &[f64], n: usize) -> Result<()> {
    if v.len() != n {
        return Err(OsmcError::dim(what, n, v.len()));
    }
    check_finite(what, v)
}

/// Checks that every entry of `v` is finite.
/// Checks that a result computed from finite arguments is finite: when it overflowed
/// (q̇ = 1e300 squared), the error names the argument with the largest magnitude — the one
/// that made it overflow — with its value, instead of handing NaN or inf back.
pub(crate) fn check_result(result: &str, v: &[f64], args: &[(&str, &[f64])]) -> Result<()> {
    let Some(bad) = v.iter().copied().find(|x| !x.is_finite()) else {
        return Ok(());
    };
    let mut culprit = ("(none)", 0usize, 0.0f64);
    for (name, a) in args {
        for (i, &x) in a.iter().enumerate() {
            if x.abs() >= culprit.2.abs() {
                culprit = (name, i, x);
            }
        }
    }
    Err(OsmcError::InvalidParameter {
        what: culprit.0.to_string(),
        index: culprit.1,
        value: culprit.2,
        reason: format!(
            "too large: {result} overflows to {} (the result must be finite)",
            fmt_num(bad)
        ),
    })
}

pub(crate) fn check_finite(what: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(OsmcError::NonFinite {
            what: what.to_string(),
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_and_tiny_numbers_print_with_an_exponent() {
        assert_eq!(fmt_num(1e300), "1e300");
        assert_eq!(fmt_num(-2.5e-300), "-2.5e-300");
        assert_eq!(fmt_num(0.25), "0.25");
        assert_eq!(fmt_num(f64::NAN), "NaN");
        let e = OsmcError::InvalidParameter {
            what: "masses".into(),
            index: 0,
            value: 1e300,
            reason: "too heavy".into(),
        };
        assert_eq!(e.to_string(), "masses[0] = 1e300 is invalid: too heavy");
        let s = OsmcError::Singular {
            what: "J_a".into(),
            sigma_min: -1.25e-15,
            threshold: 1e-6,
        };
        assert!(s.to_string().contains("value 0.000e0 below"), "{s}");
    }
}
