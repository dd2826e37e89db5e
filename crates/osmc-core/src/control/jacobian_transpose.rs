//! Jacobian-transpose PD with gravity compensation (Craig, *Introduction to Robotics*,
//! §10.7): τ = Jᵀ (−K (f(q) − x_d) − D (J q̇ − ẋ_d)) + g(q) with Dᵢ = 2 ζᵢ √kᵢ (unit-mass
//! scaling). No inversion, no null-space control: the simplest task controller, and the
//! worked example of docs/ARCHITECTURE.md ("adding a controller": this file plus one line
//! in the registry).

use crate::control::controller::{
    Command, Controller, Diagnostic, Setpoint, State, StepView, check_step, visit_all,
};
use crate::control::gains::Gains;
use crate::control::params::{
    self, Bounds, COMPENSATE_VELOCITY, Param, Params, Shape, TASK_DAMPING_RATIO, TASK_STIFFNESS,
};
use crate::control::registry::{NeedsCoordinates, Registration, build_fns};
use crate::coords::Coordinates;
use crate::error::Result;
use crate::planar::chain::PlanarChain;
use crate::robot::{RobotData, RobotModel, TaskRows};
use crate::task::Task;

/// Joint viscous damping D₀ (diagonal): τ −= D₀ q̇. On a redundant arm this law leaves
/// the self-motion free and undamped; D₀ damps it (and adds Jᵀ-invisible damping only:
/// the task damping D is still set by ζ). Default 0, the law of Craig §10.7.
pub const JOINT_DAMPING: Param = Param {
    name: "joint_damping",
    shape: Shape::Joints,
    unit: "N·m·s/rad",
    default: params::Default::Number(0.0),
    bounds: Bounds::NON_NEGATIVE,
    doc: "joint viscous damping D₀, τ −= D₀ q̇ (damps the self-motion the law leaves free)",
};

/// The controller; the set points are x_d, ẋ_d (m each).
#[derive(Debug)]
pub struct JacobianTransposePd<R: RobotModel = PlanarChain> {
    chain: R,
    ws: R::Workspace,
    task: Task,
    /// The task's rows in this robot's pose.
    rows: TaskRows,
    gains: Gains,
    /// D₀, one per joint.
    joint_damping: Vec<f64>,
    x: Vec<f64>,
    f: Vec<f64>,
    tau: Vec<f64>,
    /// With it, Jᵀ μ is added (μ = M_x (J M⁻¹ C q̇ − J̇ q̇)), J's task rows in `jt`.
    velocity: Option<(
        crate::control::task_dynamics::VelocityCompensation,
        nalgebra::DMatrix<f64>,
    )>,
}

impl<R: RobotModel> Controller for JacobianTransposePd<R> {
    fn name(&self) -> &'static str {
        REGISTRATION.name
    }
    fn command(&self) -> Command {
        Command::Torque
    }
    fn dof(&self) -> usize {
        self.chain.dof()
    }
    fn task(&self) -> &Task {
        &self.task
    }
    fn setpoint_dim(&self) -> usize {
        self.task.dim()
    }
    fn step(&mut self, s: State<'_>, sp: Setpoint<'_>) -> Result<()> {
        let (n, m) = (self.dof(), self.task.dim());
        check_step(n, m, &s, &sp, true)?;
        crate::error::check_finite("x_d", sp.pos)?;
        crate::error::check_finite("x_d_dot", sp.vel)?;
        // q, q̇ and the workspace are checked: the unchecked stages are safe.
        self.chain.check_workspace(&self.ws)?;
        self.chain.stage_positions(&mut self.ws, s.q);
        self.chain
            .staged_task_pose(&self.ws, &self.rows, &mut self.x);
        self.chain.stage_gravity(&mut self.ws);
        let j = self.ws.jacobian();
        let (k, z) = (self.gains.stiffness(), self.gains.damping_ratios());
        // The error x ⊖ x_d into f first, then f = −K e − D (J q̇ − ẋ_d).
        self.chain
            .task_error(&self.rows, &self.x, sp.pos, &mut self.f);
        for (i, &r) in self.rows.rows().iter().enumerate() {
            let xd: f64 = (0..n).map(|c| j[(r, c)] * s.qd[c]).sum();
            self.f[i] = -k[i] * self.f[i] - 2.0 * z[i] * k[i].sqrt() * (xd - sp.vel[i]);
        }
        for c in 0..n {
            self.tau[c] = self
                .f
                .iter()
                .zip(self.rows.rows())
                .map(|(f, &r)| j[(r, c)] * f)
                .sum();
        }
        let g = self.ws.gravity();
        for c in 0..n {
            self.tau[c] += g[c] - self.joint_damping[c] * s.qd[c];
        }
        if let Some((v, jt)) = &mut self.velocity {
            crate::planar::kinematics::select_task_rows(&self.rows, self.ws.jacobian(), jt)?;
            v.update(&self.chain, &mut self.ws, &self.rows, jt, s.qd)?;
            for (t, c) in self.tau.iter_mut().zip(&v.torque) {
                *t += c;
            }
        }
        Ok(())
    }
    fn output(&self) -> StepView<'_> {
        StepView {
            command: &self.tau,
            x: Some(&self.x),
            xi: None,
            sigma_min_ja: None,
            accelerations: None,
            self_motion_command: None,
        }
    }
    fn diagnostics(&self, visit: &mut dyn FnMut(&'static str, Diagnostic<'_>)) {
        visit_all(visit, &[("x", &self.x), ("f", &self.f)], &[]);
    }
}

fn build<R: RobotModel>(
    chain: &R,
    _coords: Option<&Coordinates>,
    task: &Task,
    p: &Params,
) -> Result<Box<dyn Controller>> {
    let m = task.dim();
    let gains = Gains::new(p.numbers(&TASK_STIFFNESS)?, p.numbers(&TASK_DAMPING_RATIO)?)?;
    crate::control::gains::check_gain_dim("Jacobian-transpose gains", gains.dim(), m)?;
    Ok(Box::new(JacobianTransposePd {
        chain: chain.clone(),
        ws: chain.workspace(),
        task: *task,
        rows: chain.task_rows(task)?,
        gains,
        joint_damping: p.numbers(&JOINT_DAMPING)?.to_vec(),
        x: vec![0.0; m],
        f: vec![0.0; m],
        tau: vec![0.0; chain.dof()],
        velocity: p.flag(&COMPENSATE_VELOCITY)?.then(|| {
            (
                crate::control::task_dynamics::VelocityCompensation::new(chain.dof(), m),
                nalgebra::DMatrix::zeros(m, chain.dof()),
            )
        }),
    }))
}

/// The registry row of the Jacobian-transpose PD controller.
pub(crate) const REGISTRATION: Registration = Registration {
    name: "jacobian_transpose",
    aliases: &[],
    summary: "Jacobian-transpose PD + gravity compensation, D = 2 ζ √k (no null-space control)",
    command: Command::Torque,
    coordinates: NeedsCoordinates::No,
    trajectory: false,
    params: &[
        TASK_STIFFNESS,
        TASK_DAMPING_RATIO,
        COMPENSATE_VELOCITY,
        JOINT_DAMPING,
        crate::control::saturation::SATURATE,
    ],
    build: build_fns!(build),
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::params::ControllerSpec;
    use crate::control::registry;

    /// The damping term is exactly −D₀ q̇ on top of the undamped law (rounding aside).
    const TERM_TOL: f64 = 1e-12;

    fn torque(spec: &ControllerSpec, q: &[f64], qd: &[f64], xd: &[f64]) -> Vec<f64> {
        let chain = crate::PlanarChain::thesis(3).expect("chain");
        let mut ctl = registry::build("jacobian_transpose", &chain, None, spec).expect("builds");
        ctl.step(
            State { q, qd },
            Setpoint {
                pos: xd,
                vel: &[0.0, 0.0],
                acc: &[0.0, 0.0],
            },
        )
        .expect("steps");
        ctl.output().command.to_vec()
    }

    #[test]
    fn joint_damping_adds_minus_d0_qd() {
        let task = Task::parse("xy").expect("task");
        let plain = ControllerSpec::new(task).with("stiffness", 80.0);
        let (q, qd, xd) = ([0.4, 0.9, -0.3], [0.7, -1.1, 0.5], [0.5, 0.3]);
        let base = torque(&plain, &q, &qd, &xd);
        // The default 0 is the law without the term.
        let zero = torque(&plain.clone().with("joint_damping", 0.0), &q, &qd, &xd);
        assert_eq!(base, zero);
        let d0 = [2.0, 0.5, 1.5];
        let damped = torque(
            &plain.clone().with("joint_damping", d0.to_vec()),
            &q,
            &qd,
            &xd,
        );
        for i in 0..3 {
            let term = damped[i] - base[i];
            assert!(
                (term + d0[i] * qd[i]).abs() < TERM_TOL,
                "joint {i}: {term} vs {}",
                -d0[i] * qd[i]
            );
        }
        // Negative damping would inject energy: refused by name.
        let chain = crate::PlanarChain::thesis(3).expect("chain");
        let bad = plain.with("joint_damping", -1.0);
        let e = registry::build("jacobian_transpose", &chain, None, &bad).expect_err("refused");
        assert!(e.to_string().contains("joint_damping"), "{e}");
    }
}
