//! The one controller interface: every controller of the thesis, once configured, is a
//! [`Controller`] — the measured state and the set points in, the command (torque or
//! joint velocity) and named diagnostics out, in one allocation-free [`Controller::step`].
//! Controllers are built from a typed [`crate::control::ControllerSpec`] through the table
//! in [`crate::control::registry`]; scenarios and the Python classes both go through it.

use crate::error::{OsmcError, Result};
use crate::task::Task;

/// What a controller's command is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// Joint torques τ (N·m): the dynamic loop M q̈ + C q̇ + g = τ.
    Torque,
    /// Joint velocities q̇ (rad/s): the first-order loop q̇ = u (eq. 6.2, 7.3, 7.4).
    Velocity,
}

impl Command {
    /// `"torque"` or `"velocity"`.
    pub fn name(self) -> &'static str {
        match self {
            Command::Torque => "torque",
            Command::Velocity => "velocity",
        }
    }
}

/// The measured state of one step.
#[derive(Debug, Clone, Copy)]
pub struct State<'a> {
    /// Joint angles q (n).
    pub q: &'a [f64],
    /// Joint velocities q̇ (n); ignored by velocity-commanding controllers.
    pub qd: &'a [f64],
}

/// The set points of one step: position, velocity and acceleration of the controlled
/// coordinates, each [`Controller::setpoint_dim`] long with the m task coordinates first
/// (then ξ, or the joint set points of the null-space baseline). A controller reads what
/// its law uses (e.g. the augmented impedance only the position).
#[derive(Debug, Clone, Copy)]
pub struct Setpoint<'a> {
    /// x_d (then ξ_d).
    pub pos: &'a [f64],
    /// ẋ_d (then ξ̇_d).
    pub vel: &'a [f64],
    /// ẍ_d (then ξ̈_d).
    pub acc: &'a [f64],
}

/// The task-acceleration decomposition of eq. 6.5 (m each).
#[derive(Debug, Clone, Copy)]
pub struct TaskAccelerations<'a> {
    /// ẍ_err = J M⁻¹ τ_self, the task acceleration caused by the self-motion command.
    pub xdd_err: &'a [f64],
    /// ẍ_curv = J̇ q̇.
    pub xdd_curv: &'a [f64],
    /// ẍ_CC = J M⁻¹ C q̇.
    pub xdd_cc: &'a [f64],
}

/// The result of the last step, borrowed from the controller. Which quantities are
/// present is a property of the controller (fixed when it is built), not of the step.
#[derive(Debug, Clone, Copy)]
pub struct StepView<'a> {
    /// τ or q̇ (n), see [`Controller::command`].
    pub command: &'a [f64],
    /// x = f(q) (m), when the law evaluates it.
    pub x: Option<&'a [f64]>,
    /// ξ = φ(q) (r), when the law evaluates the coordinates.
    pub xi: Option<&'a [f64]>,
    /// σ_min(J_a), when the law forms J_a.
    pub sigma_min_ja: Option<f64>,
    /// The eq. 6.5 decomposition, when the law computes it.
    pub accelerations: Option<TaskAccelerations<'a>>,
    /// The self-motion part of the command (P τ₀, Nᵀ K_ξ e_ξ), when the law separates it.
    pub self_motion_command: Option<&'a [f64]>,
}

/// A named diagnostic of the last step (the keys of the Python log dictionaries).
#[derive(Debug, Clone, Copy)]
pub enum Diagnostic<'a> {
    /// A vector.
    Vector(&'a [f64]),
    /// A scalar.
    Scalar(f64),
}

/// A configured controller with its preallocated workspace.
pub trait Controller: Send + std::fmt::Debug {
    /// The registry name (`"augmented_impedance"`, …).
    fn name(&self) -> &'static str;
    /// What [`StepView::command`] is.
    fn command(&self) -> Command;
    /// n.
    fn dof(&self) -> usize;
    /// The task space (m coordinates).
    fn task(&self) -> &Task;
    /// Length of each set-point vector.
    fn setpoint_dim(&self) -> usize;
    /// One control step; allocation-free. Checks the sizes of `state` and `setpoint`.
    fn step(&mut self, state: State<'_>, setpoint: Setpoint<'_>) -> Result<()>;
    /// The result of the last step (zeros before the first).
    fn output(&self) -> StepView<'_>;
    /// Visits the named diagnostics of the last step, in a fixed order.
    fn diagnostics(&self, visit: &mut dyn FnMut(&'static str, Diagnostic<'_>));
}

/// Checks the sizes of a step's inputs (shared by the implementations).
pub(crate) fn check_step(
    n: usize,
    dim: usize,
    state: &State<'_>,
    setpoint: &Setpoint<'_>,
    uses_velocity: bool,
) -> Result<()> {
    crate::error::check_vec("q", state.q, n)?;
    if uses_velocity {
        crate::error::check_vec("qd", state.qd, n)?;
    }
    for (what, v) in [
        ("set-point position", setpoint.pos),
        ("set-point velocity", setpoint.vel),
        ("set-point acceleration", setpoint.acc),
    ] {
        if v.len() != dim {
            return Err(OsmcError::dim(what, dim, v.len()));
        }
    }
    Ok(())
}

/// Visits vectors then scalars under their names.
pub(crate) fn visit_all(
    visit: &mut dyn FnMut(&'static str, Diagnostic<'_>),
    vectors: &[(&'static str, &[f64])],
    scalars: &[(&'static str, f64)],
) {
    for (k, v) in vectors {
        visit(k, Diagnostic::Vector(v));
    }
    for (k, v) in scalars {
        visit(k, Diagnostic::Scalar(*v));
    }
}
