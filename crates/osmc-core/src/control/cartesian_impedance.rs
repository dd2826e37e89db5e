//! The Cartesian impedance controller of franka_ros's `cartesian_impedance_example_controller`
//! (Franka Emika, franka_ros, `franka_example_controllers`, Apache-2.0), the controller most
//! Panda users start from:
//!
//! τ = Jᵀ (−K ẽ − D (J q̇ − ẋ_d)) + (I − Jᵀ J^{T+}) (K₀ (q_d − q) − D₀ q̇) + C q̇ + g,
//!
//! * D = 2 ζ √K per task axis (franka_ros: ζ = 1, D = 2√K — a unit-mass design, not the
//!   task inertia), D₀ = 2 ζ₀ √K₀ per joint likewise;
//! * ẽ = x − x_d in position; in orientation franka_ros takes the vector part of the error
//!   quaternion, −R vec(q⁻¹ q_d) = sin(θ/2) u, i.e. the rotation vector v = log(R R_dᵀ)
//!   scaled by sin(θ/2)/θ (half the nominal rotational stiffness near the goal);
//! * J^{T+} is the *damped* pseudo-inverse of Jᵀ, V diag(σ/(σ² + λ²)) Uᵀ = (J Jᵀ + λ² I)⁻¹ J,
//!   λ = 0.2 (franka_ros's `pseudoInverse(…, damped = true)`): a kinematic, not a dynamically
//!   consistent, null-space projector, so the posture torque reaches the task;
//! * q_d: the set point's posture joints, every other joint at the configuration of the first
//!   step (`q_d_nullspace_` = the state at `starting()`);
//! * C q̇ (libfranka's `coriolis()`) and g (which the robot adds itself) are compensated.
//!
//! franka_ros also limits the torque rate (1 N·m per 1 ms step) inside the controller; here
//! that limit belongs to the plant (the robot), not to the law. With `compensate_velocity`
//! the task also gets −Jᵀ M_x J̇ q̇, the one velocity term the joint-space C q̇ leaves.

use crate::control::controller::{
    Command, Controller, Diagnostic, Setpoint, State, StepView, check_step, visit_all,
};
use crate::control::nullspace::{
    JOINT_DAMPING, JOINT_STIFFNESS, JOINTS, given_joint_impedance, posture_joints,
};
use crate::control::params::{
    COMPENSATE_VELOCITY, DAMPING_RATIO, Param, Params, SINGULAR_THRESHOLD, STIFFNESS,
};
use crate::control::registry::{NeedsCoordinates, Registration, build_fns};
use crate::control::task_dynamics::{
    Posture, TaskDynamics, posture_gains, rescale_rotation_error, rotation_rows,
};
use crate::coords::Coordinates;
use crate::error::{OsmcError, Result};
use crate::linalg::dense::{mat_vec, tr_mat_vec};
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::robot::RobotModel;
use crate::task::Task;
use nalgebra::DMatrix;

/// franka_ros's damping of the pseudo-inverse, λ in σ/(σ² + λ²).
pub const FRANKA_PINV_DAMPING: f64 = 0.2;

/// The franka_ros Cartesian impedance as a [`Controller`]; set points [x_d; q_d,k] for the
/// posture joints k.
#[derive(Debug)]
pub struct CartesianImpedance<R: RobotModel> {
    chain: R,
    task: Task,
    k: Vec<f64>,
    d: Vec<f64>,
    k0: Vec<f64>,
    d0: Vec<f64>,
    compensate: bool,
    singular_threshold: f64,
    posture: Posture,
    td: TaskDynamics<R>,
    jjt: DMatrix<f64>,
    f: Vec<f64>,
    mu: Vec<f64>,
    a: Vec<f64>,
    tau0: Vec<f64>,
    tau_null: Vec<f64>,
    tau: Vec<f64>,
    xi: Vec<f64>,
}

impl<R: RobotModel> CartesianImpedance<R> {
    /// Task gains K, ζ (m each), joint gains K₀, D₀ (n each), the posture joints.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        chain: &R,
        task: Task,
        (k, zeta): (&[f64], &[f64]),
        (k0, d0): (Vec<f64>, Vec<f64>),
        joints: Vec<usize>,
        compensate_velocity: bool,
        singular_threshold: f64,
    ) -> Result<Self> {
        let (n, m) = (chain.dof(), task.dim());
        let d = crate::control::task_dynamics::check_posture_controller(
            chain,
            &task,
            (k, zeta),
            (&k0, &d0),
            singular_threshold,
        )?;
        let r = joints.len();
        Ok(CartesianImpedance {
            chain: chain.clone(),
            task,
            k: k.to_vec(),
            d,
            k0,
            d0,
            compensate: compensate_velocity,
            singular_threshold,
            posture: Posture::new(n, joints)?,
            td: TaskDynamics::new(chain, m),
            jjt: DMatrix::zeros(m, m),
            f: vec![0.0; m],
            mu: vec![0.0; m],
            a: vec![0.0; m],
            tau0: vec![0.0; n],
            tau_null: vec![0.0; n],
            tau: vec![0.0; n],
            xi: vec![0.0; r],
        })
    }
}

impl<R: RobotModel> Controller for CartesianImpedance<R> {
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
        self.task.dim() + self.posture.joints.len()
    }
    fn step(&mut self, s: State<'_>, sp: Setpoint<'_>) -> Result<()> {
        check_step(self.dof(), self.setpoint_dim(), &s, &sp, true)?;
        let (n, m) = (self.dof(), self.task.dim());
        let rows = self.chain.task_rows(&self.task)?;
        let td = &mut self.td;
        td.update(
            &self.chain,
            &rows,
            (s.q, s.qd),
            &sp.pos[..m],
            self.singular_threshold,
        )?;
        if let Some(i) = rotation_rows(&self.chain, &rows) {
            // sin(θ/2)/θ → ½ as θ → 0.
            rescale_rotation_error(&mut td.x_error, i, |t| {
                if t < 1e-8 { 0.5 } else { (0.5 * t).sin() / t }
            });
        }
        for i in 0..m {
            self.f[i] = -self.k[i] * td.x_error[i] - self.d[i] * (td.x_dot[i] - sp.vel[i]);
        }
        // Null space: τ_N = τ₀ − Jᵀ (J Jᵀ + λ² I)⁻¹ J τ₀.
        self.posture.update(s.q, &sp, m);
        for i in 0..n {
            self.tau0[i] = self.k0[i] * (self.posture.q_ref[i] - s.q[i]) - self.d0[i] * s.qd[i];
        }
        for i in 0..m {
            for j in 0..m {
                let mut acc = 0.0;
                for k in 0..n {
                    acc += td.j[(i, k)] * td.j[(j, k)];
                }
                self.jjt[(i, j)] = acc
                    + if i == j {
                        FRANKA_PINV_DAMPING * FRANKA_PINV_DAMPING
                    } else {
                        0.0
                    };
            }
        }
        if !cholesky_in_place(&mut self.jjt) {
            return Err(OsmcError::NotPositiveDefinite {
                what: "J Jᵀ + λ² I".into(),
            });
        }
        mat_vec(&td.j, &self.tau0, &mut self.a);
        cholesky_solve_in_place(&self.jjt, &mut self.a);
        tr_mat_vec(&td.j, &self.a, &mut self.tau_null);
        for i in 0..n {
            self.tau_null[i] = self.tau0[i] - self.tau_null[i];
        }
        if self.compensate {
            mat_vec(&td.mx, &td.jdot_qd, &mut self.mu);
            for v in &mut self.mu {
                *v = -*v;
            }
        } else {
            self.mu.fill(0.0);
        }
        for i in 0..m {
            self.a[i] = self.f[i] + self.mu[i];
        }
        tr_mat_vec(&td.j, &self.a, &mut self.tau);
        let g = td.gravity();
        for i in 0..n {
            self.tau[i] += self.tau_null[i] + td.c_qd[i] + g[i];
        }
        for (x, &j) in self.xi.iter_mut().zip(&self.posture.joints) {
            *x = s.q[j];
        }
        Ok(())
    }
    fn output(&self) -> StepView<'_> {
        StepView {
            command: &self.tau,
            x: Some(&self.td.x),
            xi: Some(&self.xi),
            sigma_min_ja: None,
            accelerations: None,
            self_motion_command: Some(&self.tau_null),
        }
    }
    fn diagnostics(&self, visit: &mut dyn FnMut(&'static str, Diagnostic<'_>)) {
        visit_all(
            visit,
            &[
                ("x", &self.td.x),
                ("x_error", &self.td.x_error),
                ("x_dot", &self.td.x_dot),
                ("f", &self.f),
                ("mu", &self.mu),
                ("q_posture", &self.posture.q_ref),
                ("tau0", &self.tau0),
                ("tau_null", &self.tau_null),
            ],
            &[("sigma_min_j", self.td.sigma_min)],
        );
    }
}

/// What a practitioners' controller takes from its parameters: its task gains (K, ζ: the
/// first m entries), its posture gains (K₀, D₀) and its posture joints.
#[allow(clippy::type_complexity)]
pub(crate) fn posture_controller_spec<R: RobotModel>(
    chain: &R,
    coords: Option<&Coordinates>,
    task: &Task,
    p: &Params,
) -> Result<((Vec<f64>, Vec<f64>), (Vec<f64>, Vec<f64>), Vec<usize>)> {
    let (n, m) = (chain.dof(), task.dim());
    let joints = posture_joints(n, coords, p)?;
    let (k, z) = (p.numbers(&STIFFNESS)?, p.numbers(&DAMPING_RATIO)?);
    let posture = match given_joint_impedance(p)? {
        Some(j) => (j.stiffness().to_vec(), j.damping().to_vec()),
        None => posture_gains(n, m, &joints, k, z)?,
    };
    Ok(((k[..m].to_vec(), z[..m].to_vec()), posture, joints))
}

/// The parameters of the practitioners' controllers.
pub(crate) const POSTURE_CONTROLLER_PARAMS: &[Param] = &[
    STIFFNESS,
    DAMPING_RATIO,
    SINGULAR_THRESHOLD,
    JOINTS,
    JOINT_STIFFNESS,
    JOINT_DAMPING,
    COMPENSATE_VELOCITY,
    crate::control::saturation::SATURATE,
    crate::control::joint_limit_potential::JOINT_LIMIT_STIFFNESS,
    crate::control::joint_limit_potential::JOINT_LIMIT_MARGIN,
];

fn build<R: RobotModel>(
    chain: &R,
    coords: Option<&Coordinates>,
    task: &Task,
    p: &Params,
) -> Result<Box<dyn Controller>> {
    let (task_gains, posture, joints) = posture_controller_spec(chain, coords, task, p)?;
    Ok(Box::new(CartesianImpedance::new(
        chain,
        *task,
        (&task_gains.0, &task_gains.1),
        posture,
        joints,
        p.flag(&COMPENSATE_VELOCITY)?,
        p.number(&SINGULAR_THRESHOLD)?,
    )?))
}

/// The registry row of the franka_ros Cartesian impedance.
pub(crate) const REGISTRATION: Registration = Registration {
    name: "cartesian_impedance",
    aliases: &["franka_cartesian_impedance"],
    summary: "franka_ros's Cartesian impedance: J^T(-K e - D xdot) + damped Moore-Penrose null-space posture PD + C qdot + g",
    command: Command::Torque,
    coordinates: NeedsCoordinates::No,
    trajectory: false,
    params: POSTURE_CONTROLLER_PARAMS,
    build: build_fns!(build),
};
