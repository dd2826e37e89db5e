//! Task spaces: ordered, non-empty subsets of the tip pose (x, y, φ).

use crate::error::{OsmcError, Result};
use std::fmt;
use std::str::FromStr;

/// One coordinate of the planar tip pose f(q) = (x, y, φ).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TaskAxis {
    /// Tip x position (m).
    X,
    /// Tip y position (m).
    Y,
    /// Tip orientation φ = Σ qᵢ (rad).
    Phi,
}

impl TaskAxis {
    /// Row of this axis in the full pose (0 = x, 1 = y, 2 = φ).
    pub fn row(self) -> usize {
        match self {
            TaskAxis::X => 0,
            TaskAxis::Y => 1,
            TaskAxis::Phi => 2,
        }
    }

    /// The name used in task strings.
    pub fn name(self) -> &'static str {
        match self {
            TaskAxis::X => "x",
            TaskAxis::Y => "y",
            TaskAxis::Phi => "phi",
        }
    }
}

/// A task space: an ordered, non-empty subset of (x, y, φ), written as a string such as
/// `"x"`, `"xy"`, `"yx"`, `"phi"`, `"xyphi"`. m = [`Task::dim`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Task {
    axes: [TaskAxis; 3],
    len: usize,
}

impl Task {
    /// Parses a task string; see the type's documentation.
    pub fn parse(s: &str) -> Result<Self> {
        let err = |reason: &str| OsmcError::InvalidTask {
            task: s.to_string(),
            reason: reason.to_string(),
        };
        let mut axes = [TaskAxis::X; 3];
        let mut len = 0;
        if s.chars().any(char::is_whitespace) {
            return Err(err(
                "contains white space; write the axes together, e.g. \"xy\" or \"xyphi\"",
            ));
        }
        let mut rest = s;
        if rest.is_empty() {
            return Err(err(
                "empty; use an ordered subset of x, y, phi such as \"xy\"",
            ));
        }
        while !rest.is_empty() {
            let (axis, tail) = if let Some(t) = rest.strip_prefix("phi") {
                (TaskAxis::Phi, t)
            } else if let Some(t) = rest.strip_prefix('x') {
                (TaskAxis::X, t)
            } else if let Some(t) = rest.strip_prefix('y') {
                (TaskAxis::Y, t)
            } else {
                return Err(err(&format!(
                    "unexpected {rest:?}; only x, y and phi are allowed"
                )));
            };
            if axes[..len].contains(&axis) {
                return Err(err(&format!("{} appears twice", axis.name())));
            }
            axes[len] = axis;
            len += 1;
            rest = tail;
        }
        Ok(Task { axes, len })
    }

    /// The task's axes in order.
    pub fn axes(&self) -> &[TaskAxis] {
        &self.axes[..self.len]
    }

    /// m, the number of task coordinates.
    pub fn dim(&self) -> usize {
        self.len
    }

    /// Row indices into the full pose (0 = x, 1 = y, 2 = φ), in task order.
    pub fn rows(&self) -> impl Iterator<Item = usize> + '_ {
        self.axes().iter().map(|a| a.row())
    }
}

impl FromStr for Task {
    type Err = OsmcError;
    fn from_str(s: &str) -> Result<Self> {
        Task::parse(s)
    }
}

impl fmt::Display for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for a in self.axes() {
            f.write_str(a.name())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_ordered_subsets() {
        for (s, rows) in [
            ("x", vec![0]),
            ("xy", vec![0, 1]),
            ("yx", vec![1, 0]),
            ("phi", vec![2]),
            ("xyphi", vec![0, 1, 2]),
            ("phix", vec![2, 0]),
        ] {
            let t = Task::parse(s).expect("valid task");
            assert_eq!(t.rows().collect::<Vec<_>>(), rows, "{s}");
            assert_eq!(t.to_string(), s);
        }
    }

    #[test]
    fn refuses_bad_strings() {
        for s in ["", "z", "xx", "xyz", "phiphi", "ph"] {
            let e = Task::parse(s).expect_err(s);
            assert!(matches!(e, OsmcError::InvalidTask { .. }), "{s}: {e}");
        }
    }
}
