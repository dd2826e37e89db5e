//! Torque saturation to the robot's effort limits: τ_cmd,ᵢ = clamp(τᵢ, −τ_max,ᵢ, τ_max,ᵢ)
//! after the law (a real arm refuses or faults on a torque beyond its limit; clamping
//! keeps the command on the robot's side of it). It wraps any torque controller the
//! registry builds, so every law gets it through the one parameter `saturate`: `"auto"`
//! (the default) saturates where the robot declares effort limits — the spatial arms read
//! from a URDF; the thesis's planar chains declare none and run unchanged —, `"on"` and
//! `"off"` say so. The law's own command stays readable as the diagnostic
//! `tau_unsaturated`, the number of clamped joints as `saturated_joints`, so a log shows
//! where saturation acted.

use crate::control::controller::{Command, Controller, Diagnostic, Setpoint, State, StepView};
use crate::control::params::{self, Param, Params, Shape};
use crate::error::Result;
use crate::limits::{JointLimits, LimitKind};
use crate::robot::RobotModel;
use crate::task::Task;

/// The declared parameter every torque controller takes.
pub const SATURATE: Param = Param {
    name: "saturate",
    shape: Shape::Choice(&["auto", "on", "off"]),
    unit: "",
    default: params::Default::Choice("auto"),
    bounds: params::Bounds::ANY,
    doc: "clamp the torque command to the robot's effort limits: auto = where the robot declares them (URDF effort), on, off",
};

/// Whether `params` ask for saturation on `robot` (see the module documentation).
pub fn saturation_enabled<R: RobotModel>(robot: &R, params: &Params) -> Result<bool> {
    Ok(match params.choice(&SATURATE)? {
        "on" => true,
        "off" => false,
        _ => robot.joint_limits().has(LimitKind::Effort),
    })
}

/// A torque controller whose command is clamped to effort limits.
#[derive(Debug)]
pub struct Saturated {
    inner: Box<dyn Controller>,
    limits: JointLimits,
    tau: Vec<f64>,
    clamped: usize,
}

impl Saturated {
    /// Wraps `inner` (a torque controller) with `limits`.
    pub fn new(inner: Box<dyn Controller>, limits: JointLimits) -> Self {
        let n = inner.dof();
        Saturated {
            inner,
            limits,
            tau: vec![0.0; n],
            clamped: 0,
        }
    }

    /// How many joints the last step clamped.
    pub fn clamped(&self) -> usize {
        self.clamped
    }
}

impl Controller for Saturated {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn command(&self) -> Command {
        self.inner.command()
    }
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn task(&self) -> &Task {
        self.inner.task()
    }
    fn setpoint_dim(&self) -> usize {
        self.inner.setpoint_dim()
    }
    fn step(&mut self, state: State<'_>, setpoint: Setpoint<'_>) -> Result<()> {
        self.inner.step(state, setpoint)?;
        self.tau.copy_from_slice(self.inner.output().command);
        self.clamped = self.limits.saturate_effort(&mut self.tau);
        Ok(())
    }
    fn output(&self) -> StepView<'_> {
        StepView {
            command: &self.tau,
            ..self.inner.output()
        }
    }
    fn diagnostics(&self, visit: &mut dyn FnMut(&'static str, Diagnostic<'_>)) {
        self.inner.diagnostics(visit);
        visit(
            "tau_unsaturated",
            Diagnostic::Vector(self.inner.output().command),
        );
        visit("saturated_joints", Diagnostic::Scalar(self.clamped as f64));
    }
}
