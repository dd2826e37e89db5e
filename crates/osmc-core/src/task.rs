//! Task spaces: ordered, non-empty subsets of a robot's tip pose, written as strings such
//! as `"x"`, `"xy"`, `"xyphi"` (planar chains: x, y, φ) or `"xyz"`, `"pose"` (spatial
//! chains: position x, y, z and the orientation rows rx, ry, rz). Which axes a robot has,
//! and at which row of its pose each lives, is the robot's business
//! ([`crate::robot::RobotModel::pose_row`]); a [`Task`] names axes only, and
//! [`crate::robot::RobotModel::task_rows`] resolves it against a robot.

use crate::error::{OsmcError, Result};
use std::fmt;
use std::str::FromStr;

/// The most axes a task can have (the spatial pose: 3 positions, 3 orientations).
pub const MAX_TASK_DIM: usize = 6;

/// One coordinate of a tip pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TaskAxis {
    /// Tip x position (m).
    X,
    /// Tip y position (m).
    Y,
    /// Tip z position (m), spatial chains.
    Z,
    /// Planar tip orientation φ = Σ qᵢ (rad), planar chains.
    Phi,
    /// Orientation about the world x axis (rad; its velocity is ω_x), spatial chains.
    Rx,
    /// Orientation about the world y axis (rad; its velocity is ω_y), spatial chains.
    Ry,
    /// Orientation about the world z axis (rad; its velocity is ω_z), spatial chains.
    Rz,
}

impl TaskAxis {
    /// Every axis, in the order task strings are matched (longest names first).
    const ALL: [TaskAxis; 7] = [
        TaskAxis::Phi,
        TaskAxis::Rx,
        TaskAxis::Ry,
        TaskAxis::Rz,
        TaskAxis::X,
        TaskAxis::Y,
        TaskAxis::Z,
    ];

    /// The name used in task strings.
    pub fn name(self) -> &'static str {
        match self {
            TaskAxis::X => "x",
            TaskAxis::Y => "y",
            TaskAxis::Z => "z",
            TaskAxis::Phi => "phi",
            TaskAxis::Rx => "rx",
            TaskAxis::Ry => "ry",
            TaskAxis::Rz => "rz",
        }
    }
}

/// A task space: an ordered, non-empty list of distinct [`TaskAxis`], written as a string
/// such as `"x"`, `"xy"`, `"yx"`, `"phi"`, `"xyphi"`, `"xyz"`, or `"pose"` (= `"xyzrxryrz"`).
/// m = [`Task::dim`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Task {
    axes: [TaskAxis; MAX_TASK_DIM],
    len: usize,
}

impl Task {
    /// Parses a task string; see the type's documentation. Whether a robot has the axes is
    /// checked when the task is resolved against it.
    pub fn parse(s: &str) -> Result<Self> {
        let err = |reason: &str| OsmcError::InvalidTask {
            task: s.to_string(),
            reason: reason.to_string(),
        };
        if s.chars().any(char::is_whitespace) {
            return Err(err(
                "contains white space; write the axes together, e.g. \"xy\" or \"xyphi\"",
            ));
        }
        if s.is_empty() {
            return Err(err(
                "empty; use an ordered subset of the tip pose such as \"xy\" (planar: x, y, phi; spatial: x, y, z, rx, ry, rz or \"pose\")",
            ));
        }
        let expanded = if s == "pose" { "xyzrxryrz" } else { s };
        let mut axes = [TaskAxis::X; MAX_TASK_DIM];
        let mut len = 0;
        let mut rest = expanded;
        while !rest.is_empty() {
            let Some(axis) = TaskAxis::ALL
                .into_iter()
                .find(|a| rest.starts_with(a.name()))
            else {
                return Err(err(&format!(
                    "unexpected {rest:?}; the axes are x, y, phi (planar) and x, y, z, rx, ry, rz (spatial)"
                )));
            };
            if axes[..len].contains(&axis) {
                return Err(err(&format!("{} appears twice", axis.name())));
            }
            axes[len] = axis;
            len += 1;
            rest = &rest[axis.name().len()..];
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
}

impl FromStr for Task {
    type Err = OsmcError;
    fn from_str(s: &str) -> Result<Self> {
        Task::parse(s)
    }
}

impl fmt::Display for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.len == MAX_TASK_DIM
            && self.axes
                == [
                    TaskAxis::X,
                    TaskAxis::Y,
                    TaskAxis::Z,
                    TaskAxis::Rx,
                    TaskAxis::Ry,
                    TaskAxis::Rz,
                ]
        {
            return f.write_str("pose");
        }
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
        use TaskAxis::*;
        for (s, axes) in [
            ("x", vec![X]),
            ("xy", vec![X, Y]),
            ("yx", vec![Y, X]),
            ("phi", vec![Phi]),
            ("xyphi", vec![X, Y, Phi]),
            ("phix", vec![Phi, X]),
            ("xyz", vec![X, Y, Z]),
            ("zrx", vec![Z, Rx]),
            ("pose", vec![X, Y, Z, Rx, Ry, Rz]),
        ] {
            let t = Task::parse(s).expect("valid task");
            assert_eq!(t.axes(), axes.as_slice(), "{s}");
            assert_eq!(t.to_string(), s);
        }
    }

    #[test]
    fn refuses_bad_strings() {
        for s in ["", "w", "xx", "xyx", "phiphi", "ph", "r", "posex", "x y"] {
            let e = Task::parse(s).expect_err(s);
            assert!(matches!(e, OsmcError::InvalidTask { .. }), "{s}: {e}");
        }
    }
}
