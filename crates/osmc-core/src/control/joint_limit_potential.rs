//! A potential that keeps the joints away from their position limits, acting in the null
//! space of the task. Within a margin δ of a limit it rises quadratically,
//!
//! U(q) = ½ k Σᵢ [max(0, qᵢ − (uᵢ − δ))² + max(0, (lᵢ + δ) − qᵢ)²],
//!
//! and its torque τ_lim = −∂U/∂q is passed through the dynamically consistent projector
//! P = I − Jᵀ M_x J M⁻¹ (thesis eq. 3.21–3.22), so that it moves the self-motion only: the
//! task acceleration J M⁻¹ P τ_lim is zero. The null-space controllers take it as an option
//! (`joint_limit_stiffness` k > 0, `joint_limit_margin` δ); it wraps the law the registry
//! builds, so every one of them gets the same potential the same way. Joints without
//! position limits (continuous joints, the thesis's planar chains) feel nothing.

use crate::control::controller::{Command, Controller, Diagnostic, Setpoint, State, StepView};
use crate::control::params::{self, Bounds, Param, Params, Shape};
use crate::control::task_dynamics::TaskDynamics;
use crate::error::{OsmcError, Result};
use crate::robot::{RobotModel, TaskRows};
use crate::task::Task;

/// k of the potential (0: off, the default).
pub const JOINT_LIMIT_STIFFNESS: Param = Param {
    name: "joint_limit_stiffness",
    shape: Shape::Scalar,
    unit: "N·m/rad",
    default: params::Default::Number(0.0),
    bounds: Bounds::NON_NEGATIVE,
    doc: "stiffness k of the joint-limit potential within joint_limit_margin of a position limit, projected into the task's null space (0: off)",
};

/// δ of the potential.
pub const JOINT_LIMIT_MARGIN: Param = Param {
    name: "joint_limit_margin",
    shape: Shape::Scalar,
    unit: "rad",
    default: params::Default::Number(DEFAULT_JOINT_LIMIT_MARGIN),
    bounds: Bounds::POSITIVE,
    doc: "distance δ from a position limit at which the joint-limit potential begins",
};

/// δ when none is given: 0.2 rad (11°), a tenth of a Panda joint's smallest range.
pub const DEFAULT_JOINT_LIMIT_MARGIN: f64 = 0.2;

/// The potential of the module documentation: the bounds where it begins, k.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimitPotential {
    lower: Vec<f64>,
    upper: Vec<f64>,
    stiffness: f64,
}

impl JointLimitPotential {
    /// From a robot's position limits; `None` when k = 0. A margin of half a joint's range
    /// or more (the potential would push from both sides at once) is refused, naming it.
    pub fn new<R: RobotModel>(robot: &R, stiffness: f64, margin: f64) -> Result<Option<Self>> {
        if stiffness == 0.0 {
            return Ok(None);
        }
        let n = robot.dof();
        let (mut lower, mut upper) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
        let limits = robot.joint_limits();
        for i in 0..n {
            if let Some((lo, hi)) = limits.range(crate::limits::LimitKind::Position, i) {
                if 2.0 * margin >= hi - lo {
                    return Err(OsmcError::InvalidParameter {
                        what: "joint_limit_margin".into(),
                        index: i,
                        value: margin,
                        reason: format!(
                            "must be less than half of joint {}'s range [{}, {}]",
                            i + 1,
                            crate::fmt_num(lo),
                            crate::fmt_num(hi)
                        ),
                    });
                }
                lower[i] = lo + margin;
                upper[i] = hi - margin;
            }
        }
        Ok(Some(JointLimitPotential {
            lower,
            upper,
            stiffness,
        }))
    }

    /// From a controller's resolved parameters.
    pub fn from_params<R: RobotModel>(robot: &R, p: &Params) -> Result<Option<Self>> {
        Self::new(
            robot,
            p.number(&JOINT_LIMIT_STIFFNESS)?,
            p.number(&JOINT_LIMIT_MARGIN)?,
        )
    }

    /// U(q) (J).
    pub fn energy(&self, q: &[f64]) -> f64 {
        let mut u = 0.0;
        for (i, &qi) in q.iter().enumerate() {
            let d = (qi - self.upper[i]).max(0.0) + (self.lower[i] - qi).max(0.0);
            u += 0.5 * self.stiffness * d * d;
        }
        u
    }

    /// τ_lim = −∂U/∂q into `out` (n).
    pub fn torque(&self, q: &[f64], out: &mut [f64]) {
        for (i, (o, &qi)) in out.iter_mut().zip(q).enumerate() {
            *o = -self.stiffness * ((qi - self.upper[i]).max(0.0) - (self.lower[i] - qi).max(0.0));
        }
    }
}

/// A torque controller with the projected joint-limit potential added to its command.
#[derive(Debug)]
pub struct WithJointLimits<R: RobotModel> {
    inner: Box<dyn Controller>,
    chain: R,
    rows: TaskRows,
    td: TaskDynamics<R>,
    potential: JointLimitPotential,
    x_d: Vec<f64>,
    q: Vec<f64>,
    tau_lim: Vec<f64>,
    tau_projected: Vec<f64>,
    tau: Vec<f64>,
}

impl<R: RobotModel> WithJointLimits<R> {
    /// Wraps `inner`, a torque controller of `chain`'s task `task`.
    pub fn new(
        inner: Box<dyn Controller>,
        chain: &R,
        task: &Task,
        potential: JointLimitPotential,
    ) -> Result<Self> {
        let (n, m) = (chain.dof(), task.dim());
        Ok(WithJointLimits {
            rows: chain.task_rows(task)?,
            td: TaskDynamics::new(chain, m),
            chain: chain.clone(),
            inner,
            potential,
            x_d: vec![0.0; m],
            q: vec![0.0; n],
            tau_lim: vec![0.0; n],
            tau_projected: vec![0.0; n],
            tau: vec![0.0; n],
        })
    }
}

impl<R: RobotModel> Controller for WithJointLimits<R> {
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
        // The law checks the sizes and values of the state first.
        self.inner.step(state, setpoint)?;
        self.q.copy_from_slice(state.q);
        self.potential.torque(state.q, &mut self.tau_lim);
        if self.tau_lim.iter().any(|t| *t != 0.0) {
            self.td
                .update(&self.chain, &self.rows, (state.q, state.qd), &self.x_d, 0.0)?;
            self.td
                .project_dynamically_consistent(&self.tau_lim, &mut self.tau_projected);
        } else {
            self.tau_projected.fill(0.0);
        }
        for ((t, &c), &p) in self
            .tau
            .iter_mut()
            .zip(self.inner.output().command)
            .zip(&self.tau_projected)
        {
            *t = c + p;
        }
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
        visit("tau_joint_limits", Diagnostic::Vector(&self.tau_projected));
        visit(
            "joint_limit_energy",
            Diagnostic::Scalar(self.potential.energy(&self.q)),
        );
    }
}
