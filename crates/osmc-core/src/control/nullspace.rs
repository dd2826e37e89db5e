//! The state-of-the-art baseline (thesis eq. 3.33): task impedance (3.31) plus a joint
//! impedance projected into the null space with the dynamically consistent projector,
//!
//! τ = Jᵀ f + P τ₀ + g,  τ₀ = −K₀ (q − q_d) − D₀ q̇,
//! P = I − Jᵀ J^{M#ᵀ},  J^{M#} = M⁻¹ Jᵀ (J M⁻¹ Jᵀ)⁻¹  (so J^{M#ᵀ} = M_x J M⁻¹).
//!
//! P is statically consistent, J^{M#ᵀ} P = 0 (3.21), and dynamically consistent,
//! J M⁻¹ P = 0 (3.22): the projected torque produces no task acceleration.

use crate::control::controller::{
    Command, Controller, Diagnostic, Setpoint, State, StepView, check_step, visit_all,
};
use crate::control::gains::{Gains, JointImpedance, check_gain_dim};
use crate::control::impedance::{
    TaskImpedanceConfig, TaskImpedanceOutput, TaskImpedanceWorkspace, task_impedance_step,
};
use crate::control::params::{
    self, Bounds, COMPENSATE_VELOCITY, DAMPING_RATIO, Param, Params, SINGULAR_THRESHOLD, STIFFNESS,
    Shape,
};
use crate::control::registry::{NeedsCoordinates, Registration, build_fns};
use crate::coords::Coordinates;
use crate::error::{Result, check_vec};
use crate::planar::chain::PlanarChain;
use crate::robot::RobotModel;
use crate::task::Task;
use nalgebra::DMatrix;

/// Immutable configuration of [`NullspaceImpedance`].
#[derive(Debug, Clone, PartialEq)]
pub struct NullspaceImpedanceConfig {
    /// The task impedance part.
    pub task: TaskImpedanceConfig,
    /// K₀, D₀ of the joint impedance (n entries each).
    pub joint: JointImpedance,
    /// Add the operational-space velocity compensation Jᵀ μ, μ = M_x (J M⁻¹ C q̇ − J̇ q̇).
    pub compensate_velocity: bool,
}

/// Everything a log needs from one baseline step.
#[derive(Debug, Clone, PartialEq)]
pub struct NullspaceImpedanceOutput {
    /// The task-impedance part (its `tau` is Jᵀ f + g, without the null-space torque).
    pub task: TaskImpedanceOutput,
    /// Joint torques τ = Jᵀ f + P τ₀ + g (n).
    pub tau: Vec<f64>,
    /// The unprojected joint impedance τ₀ (n).
    pub tau0: Vec<f64>,
    /// The projected torque τ_N = P τ₀ (n).
    pub tau_null: Vec<f64>,
    /// The velocity compensation μ (m; zeros when it is off).
    pub mu: Vec<f64>,
}

/// Preallocated workspace of [`NullspaceImpedance`].
#[derive(Debug, Clone)]
pub struct NullspaceImpedanceWorkspace<R: RobotModel = PlanarChain> {
    task: TaskImpedanceWorkspace<R>,
    jsharp_t: DMatrix<f64>,
    projector: DMatrix<f64>,
    velocity: crate::control::task_dynamics::VelocityCompensation,
    out: NullspaceImpedanceOutput,
}

impl<R: RobotModel> NullspaceImpedanceWorkspace<R> {
    /// The output of the last step.
    pub fn output(&self) -> &NullspaceImpedanceOutput {
        &self.out
    }

    /// P of the last step (n × n).
    pub fn projector(&self) -> &DMatrix<f64> {
        &self.projector
    }

    /// J^{M#ᵀ} = M_x J M⁻¹ of the last step (m × n).
    pub fn dynamically_consistent_inverse_transpose(&self) -> &DMatrix<f64> {
        &self.jsharp_t
    }

    /// The task-impedance workspace (J, M_x, M⁻¹Jᵀ of the last step).
    pub fn task_workspace(&self) -> &TaskImpedanceWorkspace<R> {
        &self.task
    }
}

/// The null-space projection baseline (3.33).
#[derive(Debug, Clone)]
pub struct NullspaceImpedance<R: RobotModel = PlanarChain> {
    chain: R,
    config: NullspaceImpedanceConfig,
}

impl<R: RobotModel> NullspaceImpedance<R> {
    /// Checks gain sizes (task: m, joint: n).
    pub fn new(chain: &R, config: NullspaceImpedanceConfig) -> Result<Self> {
        crate::control::impedance::TaskImpedance::new(chain, config.task.clone())?;
        check_gain_dim("joint impedance", config.joint.dim(), chain.dof())?;
        Ok(NullspaceImpedance {
            chain: chain.clone(),
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &NullspaceImpedanceConfig {
        &self.config
    }

    /// Allocates the workspace.
    pub fn workspace(&self) -> NullspaceImpedanceWorkspace<R> {
        let (n, m) = (self.chain.dof(), self.config.task.task.dim());
        let task = TaskImpedanceWorkspace::new(&self.chain, m);
        NullspaceImpedanceWorkspace {
            out: NullspaceImpedanceOutput {
                task: task.out.clone(),
                tau: vec![0.0; n],
                tau0: vec![0.0; n],
                tau_null: vec![0.0; n],
                mu: vec![0.0; m],
            },
            task,
            velocity: crate::control::task_dynamics::VelocityCompensation::new(n, m),
            jsharp_t: DMatrix::zeros(m, n),
            projector: DMatrix::zeros(n, n),
        }
    }

    /// One step for (q, q̇), the task set point x_d, ẋ_d (m) and the joint set point
    /// q_d (n). Allocation-free.
    pub fn torque<'w>(
        &self,
        ws: &'w mut NullspaceImpedanceWorkspace<R>,
        q: &[f64],
        qd: &[f64],
        x_d: &[f64],
        x_d_dot: &[f64],
        q_d: &[f64],
    ) -> Result<&'w NullspaceImpedanceOutput> {
        let n = self.chain.dof();
        check_vec("q_d", q_d, n)?;
        if ws.projector.nrows() != n || ws.jsharp_t.nrows() != self.config.task.task.dim() {
            return Err(crate::error::OsmcError::dim(
                "controller workspace P",
                format!("({n}, {n})"),
                format!("{:?}", ws.projector.shape()),
            ));
        }
        task_impedance_step(
            &self.chain,
            &self.config.task,
            &mut ws.task,
            q,
            qd,
            x_d,
            x_d_dot,
        )?;
        let t = &ws.task;
        let m = t.j.nrows();
        let mx = t.damping.mass();
        // J^{M#ᵀ} = M_x (M⁻¹Jᵀ)ᵀ
        for i in 0..m {
            for k in 0..n {
                let mut s = 0.0;
                for l in 0..m {
                    s += mx[(i, l)] * t.minv_jt[(k, l)];
                }
                ws.jsharp_t[(i, k)] = s;
            }
        }
        // P = I − Jᵀ J^{M#ᵀ}
        for i in 0..n {
            for k in 0..n {
                let mut s = 0.0;
                for l in 0..m {
                    s += t.j[(l, i)] * ws.jsharp_t[(l, k)];
                }
                ws.projector[(i, k)] = if i == k { 1.0 } else { 0.0 } - s;
            }
        }
        let (k0, d0) = (self.config.joint.stiffness(), self.config.joint.damping());
        let out = &mut ws.out;
        for i in 0..n {
            out.tau0[i] = -k0[i] * (q[i] - q_d[i]) - d0[i] * qd[i];
        }
        crate::linalg::dense::mat_vec(&ws.projector, &out.tau0, &mut out.tau_null);
        out.task.copy_from(&t.out);
        for i in 0..n {
            out.tau[i] = t.out.tau[i] + out.tau_null[i];
        }
        if self.config.compensate_velocity {
            let rows = self.chain.task_rows(&self.config.task.task)?;
            let t = &mut ws.task;
            ws.velocity
                .update(&self.chain, &mut t.chain, &rows, &t.j, qd)?;
            ws.out.mu.copy_from_slice(&ws.velocity.mu);
            for (o, c) in ws.out.tau.iter_mut().zip(&ws.velocity.torque) {
                *o += c;
            }
        }
        Ok(&ws.out)
    }
}

/// The joint impedance that realises ξ-gains on joint-subset coordinates ξ = q_k (k in
/// `joints`, 0-based): K₀ₖ = K_ξ, D₀ₖ = 2 ζ √(K₀ₖ Mₖₖ(q₀)) (damping-ratio scaling at the
/// initial configuration). The other joints get the smallest K_ξ and its damping; the
/// [`NullspaceStepper`] holds their set point at the current angle, so they feel
/// damping only (the joint impedance needs K > 0 on every joint).
pub fn joint_impedance_from_ratios<R: RobotModel>(
    chain: &R,
    q0: &[f64],
    joints: &[usize],
    k_xi: &[f64],
    zeta_xi: &[f64],
) -> Result<JointImpedance> {
    let n = chain.dof();
    check_vec("q0", q0, n)?;
    if k_xi.len() != joints.len() || zeta_xi.len() != joints.len() {
        return Err(crate::error::OsmcError::dim(
            "self-motion gains (one per joint of the subset)",
            joints.len(),
            format!("{} stiffnesses, {} ratios", k_xi.len(), zeta_xi.len()),
        ));
    }
    check_joints(joints, n)?;
    let mut ws = chain.workspace();
    let mass = chain.mass_matrix(&mut ws, q0)?;
    let k_min = k_xi.iter().copied().fold(f64::INFINITY, f64::min);
    let z_min = zeta_xi.iter().copied().fold(f64::INFINITY, f64::min);
    let mut k0 = vec![k_min; n];
    let mut d0: Vec<f64> = (0..n)
        .map(|j| 2.0 * z_min * (k_min * mass[(j, j)]).sqrt())
        .collect();
    for (i, &j) in joints.iter().enumerate() {
        k0[j] = k_xi[i];
        d0[j] = 2.0 * zeta_xi[i] * (k0[j] * mass[(j, j)]).sqrt();
    }
    JointImpedance::new(&k0, &d0)
}

fn check_joints(joints: &[usize], n: usize) -> Result<()> {
    for (i, &j) in joints.iter().enumerate() {
        if j >= n || joints[..i].contains(&j) {
            return Err(crate::error::OsmcError::InvalidParameter {
                what: "null-space joints".into(),
                index: i,
                value: j as f64,
                reason: format!("must be distinct joint indices < n = {n}"),
            });
        }
    }
    Ok(())
}

/// [`NullspaceImpedance`] as a [`Controller`]: the set points are [x_d; q_d,k] (m + k) for
/// the k joints it drives (`joints`); the joints not listed follow q (damping only).
#[derive(Debug)]
pub struct NullspaceStepper<R: RobotModel = PlanarChain> {
    ctl: NullspaceImpedance<R>,
    ws: NullspaceImpedanceWorkspace<R>,
    joints: Vec<usize>,
    q_d: Vec<f64>,
    xi: Vec<f64>,
}

impl<R: RobotModel> NullspaceStepper<R> {
    /// Pairs the controller with a fresh workspace; `joints` (0-based, distinct) are the
    /// joints whose set points follow the task part of the set point.
    pub fn new(ctl: NullspaceImpedance<R>, joints: Vec<usize>) -> Result<Self> {
        let n = ctl.chain.dof();
        check_joints(&joints, n)?;
        let ws = ctl.workspace();
        let xi = vec![0.0; joints.len()];
        Ok(NullspaceStepper {
            ctl,
            ws,
            joints,
            q_d: vec![0.0; n],
            xi,
        })
    }
}

impl<R: RobotModel> Controller for NullspaceStepper<R> {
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
        &self.ctl.config.task.task
    }
    fn setpoint_dim(&self) -> usize {
        self.ctl.config.task.task.dim() + self.joints.len()
    }
    fn step(&mut self, state: State<'_>, sp: Setpoint<'_>) -> Result<()> {
        check_step(self.dof(), self.setpoint_dim(), &state, &sp, true)?;
        let m = self.ctl.config.task.task.dim();
        // Joints outside the list: set point = current angle (no spring force).
        self.q_d.copy_from_slice(state.q);
        for (i, &j) in self.joints.iter().enumerate() {
            self.q_d[j] = sp.pos[m + i];
            self.xi[i] = state.q[j];
        }
        self.ctl.torque(
            &mut self.ws,
            state.q,
            state.qd,
            &sp.pos[..m],
            &sp.vel[..m],
            &self.q_d,
        )?;
        Ok(())
    }
    fn output(&self) -> StepView<'_> {
        let o = &self.ws.out;
        StepView {
            command: &o.tau,
            x: Some(&o.task.x),
            xi: Some(&self.xi),
            sigma_min_ja: None,
            accelerations: None,
            self_motion_command: Some(&o.tau_null),
        }
    }
    fn diagnostics(&self, visit: &mut dyn FnMut(&'static str, Diagnostic<'_>)) {
        let o = &self.ws.out;
        let t = &o.task;
        visit_all(
            visit,
            &[
                ("x", &t.x),
                ("x_error", &t.x_error),
                ("x_dot", &t.x_dot),
                ("f", &t.f),
                ("tau_task", &t.tau),
                ("tau0", &o.tau0),
                ("tau_null", &o.tau_null),
                ("mu", &o.mu),
            ],
            &[("sigma_min_j", t.sigma_min_j)],
        );
    }
}

/// The joints a posture or joint impedance acts on (default: the joint-subset coordinates'
/// joints, else every joint).
pub const JOINTS: Param = Param {
    name: "joints",
    shape: Shape::JointList,
    unit: "",
    default: params::Default::Absent,
    bounds: Bounds::ANY,
    doc: "the joints (numbers 1..=n) the set points after the task part drive (default: the joint-subset coordinates' joints, else all)",
};

/// K₀ per joint, given directly (with [`JOINT_DAMPING`]).
pub const JOINT_STIFFNESS: Param = Param {
    name: "joint_stiffness",
    shape: Shape::Joints,
    unit: "N·m/rad",
    default: params::Default::Absent,
    bounds: Bounds::NON_NEGATIVE,
    doc: "joint stiffness K₀ (with joint_damping; replaces the design from stiffness and damping_ratio)",
};

/// D₀ per joint, given directly (with [`JOINT_STIFFNESS`]).
pub const JOINT_DAMPING: Param = Param {
    name: "joint_damping",
    shape: Shape::Joints,
    unit: "N·m·s/rad",
    default: params::Default::Absent,
    bounds: Bounds::NON_NEGATIVE,
    doc: "joint damping D₀ (with joint_stiffness)",
};

/// q₀ of the joint-impedance design D₀ᵢ = 2 ζ √(K₀ᵢ Mᵢᵢ(q₀)).
pub const JOINT_GAINS_AT: Param = Param {
    name: "joint_gains_at",
    shape: Shape::Joints,
    unit: "rad",
    default: params::Default::InitialConfiguration,
    bounds: Bounds::ANY,
    doc: "q₀ at which the ξ stiffness and damping ratios become D₀ᵢ = 2 ζ √(K₀ᵢ Mᵢᵢ(q₀))",
};

/// The joints of a posture: the parameter, else the coordinates' joint subset, else all.
pub(crate) fn posture_joints(
    n: usize,
    coords: Option<&Coordinates>,
    p: &Params,
) -> Result<Vec<usize>> {
    Ok(
        match (
            p.joints(&JOINTS)?,
            coords.and_then(Coordinates::joint_subset),
        ) {
            (Some(j), _) => j.to_vec(),
            (None, Some(j)) => j.to_vec(),
            (None, None) => (0..n).collect(),
        },
    )
}

/// K₀, D₀ given directly, if they are (both or neither).
pub(crate) fn given_joint_impedance(p: &Params) -> Result<Option<JointImpedance>> {
    match (
        p.numbers_opt(&JOINT_STIFFNESS)?,
        p.numbers_opt(&JOINT_DAMPING)?,
    ) {
        (Some(k), Some(d)) => Ok(Some(JointImpedance::new(k, d)?)),
        (None, None) => Ok(None),
        (Some(_), None) => Err(crate::error::OsmcError::Missing {
            what: "joint_damping".into(),
            reason: "give it with joint_stiffness".into(),
        }),
        (None, Some(_)) => Err(crate::error::OsmcError::Missing {
            what: "joint_stiffness".into(),
            reason: "give it with joint_damping".into(),
        }),
    }
}

fn build<R: RobotModel>(
    chain: &R,
    coords: Option<&Coordinates>,
    task: &Task,
    p: &Params,
) -> Result<Box<dyn Controller>> {
    let n = chain.dof();
    let m = task.dim();
    let joints = posture_joints(n, coords, p)?;
    let (ks, zs) = (p.numbers(&STIFFNESS)?, p.numbers(&DAMPING_RATIO)?);
    let given = given_joint_impedance(p)?;
    if given.is_some() && p.given(&JOINT_GAINS_AT) {
        return Err(crate::error::OsmcError::Missing {
            what: "joint_gains_at".into(),
            reason: "give either it or joint_stiffness and joint_damping".into(),
        });
    }
    let joint = match (given, p.numbers_opt(&JOINT_GAINS_AT)?) {
        (Some(j), _) => j,
        (None, Some(q0)) => joint_impedance_from_ratios(chain, q0, &joints, &ks[m..], &zs[m..])?,
        (None, None) => {
            return Err(crate::error::OsmcError::Missing {
                what: "null-space joint impedance".into(),
                reason: "give joint_stiffness and joint_damping, or joint_gains_at".into(),
            });
        }
    };
    let config = NullspaceImpedanceConfig {
        task: TaskImpedanceConfig {
            task: *task,
            gains: Gains::new(&ks[..m], &zs[..m])?,
            singular_threshold: p.number(&SINGULAR_THRESHOLD)?,
        },
        joint,
        compensate_velocity: p.flag(&COMPENSATE_VELOCITY)?,
    };
    Ok(Box::new(NullspaceStepper::new(
        NullspaceImpedance::new(chain, config)?,
        joints,
    )?))
}

/// The registry row of the null-space projection baseline (eq. 3.33, 7.1).
pub(crate) const REGISTRATION: Registration = Registration {
    name: "nullspace",
    aliases: &["nullspace_impedance"],
    summary: "task impedance + joint impedance projected with the dynamically consistent projector (eq. 3.33)",
    command: Command::Torque,
    coordinates: NeedsCoordinates::No,
    trajectory: false,
    params: &[
        STIFFNESS,
        DAMPING_RATIO,
        SINGULAR_THRESHOLD,
        JOINTS,
        JOINT_STIFFNESS,
        JOINT_DAMPING,
        JOINT_GAINS_AT,
        COMPENSATE_VELOCITY,
        crate::control::saturation::SATURATE,
        crate::control::joint_limit_potential::JOINT_LIMIT_STIFFNESS,
        crate::control::joint_limit_potential::JOINT_LIMIT_MARGIN,
    ],
    build: build_fns!(build),
};
