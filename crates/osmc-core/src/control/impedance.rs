//! Task impedance control (thesis eq. 3.31):
//!
//! τ = Jᵀ [−K (f(q) − x_d) − D(q) (J q̇ − ẋ_d)] + g(q),
//!
//! with D(q) by damping design (3.29) on the task mass M_x = (J M⁻¹ Jᵀ)⁻¹ (3.19).
//! The self-motion is left uncontrolled (§3.4.3); [`crate::control::nullspace`] adds
//! the projected joint impedance of the state-of-the-art baseline.

use crate::control::augmented_state::{DEFAULT_SINGULAR_THRESHOLD, check_threshold};
use crate::control::controller::{
    Command, Controller, Diagnostic, Setpoint, State, StepView, check_step, visit_all,
};
use crate::control::damping::DampingDesign;
use crate::control::gains::{Gains, check_gain_dim};
use crate::control::params::{
    COMPENSATE_VELOCITY, Params, SINGULAR_THRESHOLD, TASK_DAMPING_RATIO, TASK_STIFFNESS,
};
use crate::control::registry::{NeedsCoordinates, Registration, build_fns};
use crate::coords::Coordinates;
use crate::error::{OsmcError, Result, check_vec};
use crate::linalg::dense::{mat_vec, mul, symmetrize, tr_mat_vec};
use crate::linalg::singular::sigma_min;
use crate::linalg::symmetric_eigen::SymmetricEigen;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::planar::chain::PlanarChain;
use crate::planar::kinematics::select_task_rows;
use crate::robot::{RobotData, RobotModel};
use crate::task::Task;
use nalgebra::DMatrix;

/// Immutable configuration of [`TaskImpedance`].
#[derive(Debug, Clone, PartialEq)]
pub struct TaskImpedanceConfig {
    /// Task space (m coordinates, 1 ≤ m ≤ n).
    pub task: Task,
    /// K and ζ per task coordinate (m entries).
    pub gains: Gains,
    /// σ_min(J) below which the step returns `OsmcError::Singular`.
    pub singular_threshold: f64,
}

impl TaskImpedanceConfig {
    /// A configuration with [`DEFAULT_SINGULAR_THRESHOLD`].
    pub fn new(task: Task, gains: Gains) -> Self {
        TaskImpedanceConfig {
            task,
            gains,
            singular_threshold: DEFAULT_SINGULAR_THRESHOLD,
        }
    }
}

/// Everything a log needs from one task-impedance step.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskImpedanceOutput {
    /// Joint torques τ (n).
    pub tau: Vec<f64>,
    /// x = f(q) (m).
    pub x: Vec<f64>,
    /// f(q) − x_d (m).
    pub x_error: Vec<f64>,
    /// ẋ = J q̇ (m).
    pub x_dot: Vec<f64>,
    /// Task force f (m).
    pub f: Vec<f64>,
    /// Smallest singular value of J.
    pub sigma_min_j: f64,
}

impl TaskImpedanceOutput {
    /// Copies `o` into `self` without allocating (same sizes).
    pub(crate) fn copy_from(&mut self, o: &Self) {
        self.tau.copy_from_slice(&o.tau);
        self.x.copy_from_slice(&o.x);
        self.x_error.copy_from_slice(&o.x_error);
        self.x_dot.copy_from_slice(&o.x_dot);
        self.f.copy_from_slice(&o.f);
        self.sigma_min_j = o.sigma_min_j;
    }
}

/// Preallocated workspace of [`TaskImpedance`].
#[derive(Debug, Clone)]
pub struct TaskImpedanceWorkspace<R: RobotModel = PlanarChain> {
    pub(crate) chain: R::Workspace,
    pub(crate) j: DMatrix<f64>,
    pub(crate) x: Vec<f64>,
    pub(crate) gram: DMatrix<f64>,
    pub(crate) eig: SymmetricEigen,
    pub(crate) chol: DMatrix<f64>,
    /// M⁻¹ Jᵀ (n × m).
    pub(crate) minv_jt: DMatrix<f64>,
    /// Λ_x = J M⁻¹ Jᵀ (m × m).
    pub(crate) lambda: DMatrix<f64>,
    pub(crate) damping: DampingDesign,
    pub(crate) col: Vec<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) out: TaskImpedanceOutput,
}

impl<R: RobotModel> TaskImpedanceWorkspace<R> {
    pub(crate) fn new(chain: &R, m: usize) -> Self {
        let n = chain.dof();
        TaskImpedanceWorkspace {
            chain: chain.workspace(),
            j: DMatrix::zeros(m, n),
            x: vec![0.0; m],
            gram: DMatrix::zeros(m, m),
            eig: SymmetricEigen::new(m),
            chol: DMatrix::zeros(n, n),
            minv_jt: DMatrix::zeros(n, m),
            lambda: DMatrix::zeros(m, m),
            damping: DampingDesign::new(m),
            col: vec![0.0; n],
            v: vec![0.0; m],
            out: TaskImpedanceOutput {
                tau: vec![0.0; n],
                x: vec![0.0; m],
                x_error: vec![0.0; m],
                x_dot: vec![0.0; m],
                f: vec![0.0; m],
                sigma_min_j: 0.0,
            },
        }
    }

    /// The output of the last step.
    pub fn output(&self) -> &TaskImpedanceOutput {
        &self.out
    }

    /// The task mass M_x of the last step (m × m).
    pub fn task_mass(&self) -> &DMatrix<f64> {
        self.damping.mass()
    }

    /// The designed damping D(q) of the last step (m × m).
    pub fn task_damping(&self) -> &DMatrix<f64> {
        self.damping.damping()
    }

    /// The task Jacobian J of the last step (m × n).
    pub fn task_jacobian(&self) -> &DMatrix<f64> {
        &self.j
    }

    /// M⁻¹ Jᵀ of the last step (n × m).
    pub fn inverse_mass_times_jacobian_transpose(&self) -> &DMatrix<f64> {
        &self.minv_jt
    }
}

/// The task impedance controller (3.31).
#[derive(Debug, Clone)]
pub struct TaskImpedance<R: RobotModel = PlanarChain> {
    chain: R,
    config: TaskImpedanceConfig,
}

impl<R: RobotModel> TaskImpedance<R> {
    /// Checks that the gains have m entries and m ≤ n.
    pub fn new(chain: &R, config: TaskImpedanceConfig) -> Result<Self> {
        let (n, m) = (chain.dof(), config.task.dim());
        if m > n {
            return Err(OsmcError::dim("task dimension m", format!("<= {n}"), m));
        }
        check_gain_dim("task gains", config.gains.dim(), m)?;
        check_threshold(config.singular_threshold)?;
        chain.task_rows(&config.task)?;
        Ok(TaskImpedance {
            chain: chain.clone(),
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &TaskImpedanceConfig {
        &self.config
    }

    /// The chain model the controller uses.
    pub fn chain(&self) -> &R {
        &self.chain
    }

    /// Allocates the workspace.
    pub fn workspace(&self) -> TaskImpedanceWorkspace<R> {
        TaskImpedanceWorkspace::new(&self.chain, self.config.task.dim())
    }

    /// One step: τ of eq. 3.31 for (q, q̇), x_d (m) and ẋ_d (m). Allocation-free.
    pub fn torque<'w>(
        &self,
        ws: &'w mut TaskImpedanceWorkspace<R>,
        q: &[f64],
        qd: &[f64],
        x_d: &[f64],
        x_d_dot: &[f64],
    ) -> Result<&'w TaskImpedanceOutput> {
        task_impedance_step(&self.chain, &self.config, ws, q, qd, x_d, x_d_dot)?;
        Ok(&ws.out)
    }
}

/// The body of [`TaskImpedance::torque`], shared with the null-space baseline. Leaves
/// J, M (chain workspace), its Cholesky factor, M⁻¹Jᵀ, Λ_x and M_x in `ws`.
pub(crate) fn task_impedance_step<R: RobotModel>(
    chain: &R,
    config: &TaskImpedanceConfig,
    ws: &mut TaskImpedanceWorkspace<R>,
    q: &[f64],
    qd: &[f64],
    x_d: &[f64],
    x_d_dot: &[f64],
) -> Result<()> {
    let (n, m) = (chain.dof(), config.task.dim());
    check_vec("q", q, n)?;
    check_vec("qd", qd, n)?;
    check_vec("x_d", x_d, m)?;
    check_vec("x_d_dot", x_d_dot, m)?;
    if ws.j.shape() != (m, n) {
        return Err(OsmcError::dim(
            "controller workspace J",
            format!("({m}, {n})"),
            format!("{:?}", ws.j.shape()),
        ));
    }
    chain.stage_positions(&mut ws.chain, q);
    let rows = chain.task_rows(&config.task)?;
    chain.staged_task_pose(&ws.chain, &rows, &mut ws.x);
    select_task_rows(&rows, ws.chain.jacobian(), &mut ws.j)?;
    let smin = sigma_min(&ws.j, &mut ws.gram, &mut ws.eig)?;
    if smin.is_nan() || smin < config.singular_threshold {
        return Err(OsmcError::Singular {
            what: "J".into(),
            sigma_min: smin,
            threshold: config.singular_threshold,
        });
    }
    chain.stage_mass(&mut ws.chain);
    ws.chol.copy_from(ws.chain.mass());
    if !cholesky_in_place(&mut ws.chol) {
        return Err(OsmcError::NotPositiveDefinite {
            what: "mass matrix".into(),
        });
    }
    for i in 0..m {
        for k in 0..n {
            ws.col[k] = ws.j[(i, k)];
        }
        cholesky_solve_in_place(&ws.chol, &mut ws.col);
        for k in 0..n {
            ws.minv_jt[(k, i)] = ws.col[k];
        }
    }
    mul(&ws.j, &ws.minv_jt, &mut ws.lambda);
    symmetrize(&mut ws.lambda);
    let d = ws
        .damping
        .from_inverse_mass(&ws.lambda, &config.gains, "J M⁻¹ Jᵀ")?;
    let out = &mut ws.out;
    mat_vec(&ws.j, qd, &mut out.x_dot);
    chain.task_error(&rows, &ws.x, x_d, &mut out.x_error);
    for i in 0..m {
        out.x[i] = ws.x[i];
        ws.v[i] = out.x_dot[i] - x_d_dot[i];
    }
    let k = config.gains.stiffness();
    for i in 0..m {
        let mut s = 0.0;
        for j in 0..m {
            s += d[(i, j)] * ws.v[j];
        }
        out.f[i] = -k[i] * out.x_error[i] - s;
    }
    chain.stage_gravity(&mut ws.chain);
    tr_mat_vec(&ws.j, &out.f, &mut out.tau);
    for i in 0..n {
        out.tau[i] += ws.chain.gravity()[i];
    }
    out.sigma_min_j = smin;
    Ok(())
}

/// [`TaskImpedance`] with its workspace as a [`Controller`]; the set points are x_d, ẋ_d (m).
#[derive(Debug)]
pub struct TaskImpedanceStepper<R: RobotModel = PlanarChain> {
    ctl: TaskImpedance<R>,
    ws: TaskImpedanceWorkspace<R>,
    /// With it, Jᵀ μ is added (μ = M_x (J M⁻¹ C q̇ − J̇ q̇)).
    velocity: Option<crate::control::task_dynamics::VelocityCompensation>,
}

impl<R: RobotModel> TaskImpedanceStepper<R> {
    /// Pairs the controller with a fresh workspace.
    pub fn new(ctl: TaskImpedance<R>) -> Self {
        let ws = ctl.workspace();
        TaskImpedanceStepper {
            ctl,
            ws,
            velocity: None,
        }
    }

    /// Adds the operational-space velocity compensation Jᵀ μ to every step.
    pub fn with_velocity_compensation(mut self) -> Self {
        let (n, m) = (self.ctl.chain.dof(), self.ctl.config.task.dim());
        self.velocity = Some(crate::control::task_dynamics::VelocityCompensation::new(
            n, m,
        ));
        self
    }
}

impl<R: RobotModel> Controller for TaskImpedanceStepper<R> {
    fn name(&self) -> &'static str {
        REGISTRATION.name
    }
    fn command(&self) -> Command {
        Command::Torque
    }
    fn dof(&self) -> usize {
        self.ctl.chain.dof()
    }
    fn task(&self) -> &Task {
        &self.ctl.config.task
    }
    fn setpoint_dim(&self) -> usize {
        self.ctl.config.task.dim()
    }
    fn step(&mut self, state: State<'_>, sp: Setpoint<'_>) -> Result<()> {
        check_step(self.dof(), self.setpoint_dim(), &state, &sp, true)?;
        task_impedance_step(
            &self.ctl.chain,
            &self.ctl.config,
            &mut self.ws,
            state.q,
            state.qd,
            sp.pos,
            sp.vel,
        )?;
        if let Some(v) = &mut self.velocity {
            let rows = self.ctl.chain.task_rows(&self.ctl.config.task)?;
            v.update(
                &self.ctl.chain,
                &mut self.ws.chain,
                &rows,
                &self.ws.j,
                state.qd,
            )?;
            for (t, c) in self.ws.out.tau.iter_mut().zip(&v.torque) {
                *t += c;
            }
        }
        Ok(())
    }
    fn output(&self) -> StepView<'_> {
        let o = &self.ws.out;
        StepView {
            command: &o.tau,
            x: Some(&o.x),
            xi: None,
            sigma_min_ja: None,
            accelerations: None,
            self_motion_command: None,
        }
    }
    fn diagnostics(&self, visit: &mut dyn FnMut(&'static str, Diagnostic<'_>)) {
        let o = &self.ws.out;
        visit_all(
            visit,
            &[
                ("x", &o.x),
                ("x_error", &o.x_error),
                ("x_dot", &o.x_dot),
                ("f", &o.f),
            ],
            &[("sigma_min_j", o.sigma_min_j)],
        );
    }
}

fn build<R: RobotModel>(
    chain: &R,
    _coords: Option<&Coordinates>,
    task: &Task,
    p: &Params,
) -> Result<Box<dyn Controller>> {
    let gains = Gains::new(p.numbers(&TASK_STIFFNESS)?, p.numbers(&TASK_DAMPING_RATIO)?)?;
    let mut config = TaskImpedanceConfig::new(*task, gains);
    config.singular_threshold = p.number(&SINGULAR_THRESHOLD)?;
    let stepper = TaskImpedanceStepper::new(TaskImpedance::new(chain, config)?);
    Ok(Box::new(if p.flag(&COMPENSATE_VELOCITY)? {
        stepper.with_velocity_compensation()
    } else {
        stepper
    }))
}

/// The registry row of the task impedance (eq. 3.31).
pub(crate) const REGISTRATION: Registration = Registration {
    name: "task_impedance",
    aliases: &[],
    summary: "task impedance with the damping design of eq. 3.29 (eq. 3.31)",
    command: Command::Torque,
    coordinates: NeedsCoordinates::No,
    trajectory: false,
    params: &[
        TASK_STIFFNESS,
        TASK_DAMPING_RATIO,
        SINGULAR_THRESHOLD,
        COMPENSATE_VELOCITY,
        crate::control::saturation::SATURATE,
    ],
    build: build_fns!(build),
};
