//! Augmented impedance control (thesis eq. 4.27–4.29, 6.4):
//!
//! f_a = −K_a (f_a(q) − x_{a,d}) − D_a(q) J_a q̇,   τ = J_aᵀ f_a + g(q),
//!
//! on the augmented coordinates x_a = [f(q); φ(q)] with J_a = [J; N] (n × n),
//! M_a = (J_a M⁻¹ J_aᵀ)⁻¹ and D_a by damping design (3.29) — by default on the two
//! blocks M_x and M_ξ separately (eq. 4.20–4.24, [`DampingStructure::Independent`]), or on
//! the whole M_a as eq. 4.28 writes it ([`DampingStructure::Augmented`]); the two agree
//! for exactly orthogonal coordinates. Besides τ the step
//! reports the task-acceleration decomposition of eq. 6.5,
//!
//! ẍ = M_x⁻¹ f + ẍ_err + ẍ_curv − ẍ_CC,  ẍ_err = J M⁻¹ Nᵀ η,  ẍ_curv = J̇ q̇,
//! ẍ_CC = J M⁻¹ C q̇,
//!
//! with f_a = [f; η]. ẍ_err is the block (1, 2) of Λ_a = J_a M⁻¹ J_aᵀ times η: zero for
//! exactly orthogonal coordinates (eq. 4.14).

use crate::control::augmented_state::{
    AugmentedState, DEFAULT_SINGULAR_THRESHOLD, check_coords, check_threshold,
};
use crate::control::controller::{
    Command, Controller, Diagnostic, Setpoint, State, StepView, TaskAccelerations, check_step,
    visit_all,
};
use crate::control::damping::{DampingDesign, DampingStructure};
use crate::control::gains::{Gains, check_gain_dim};
use crate::control::params::{
    self, Bounds, COMPENSATE_VELOCITY, DAMPING_RATIO, Param, Params, SINGULAR_THRESHOLD, STIFFNESS,
    Shape,
};
use crate::control::registry::{NeedsCoordinates, Registration, build_fns, required};
use crate::coords::Coordinates;
use crate::coords::SelfMotionCoordinates;
use crate::error::{Result, check_vec};
use crate::linalg::dense::{mat_vec, tr_mat_vec};
use crate::planar::chain::PlanarChain;
use crate::robot::{RobotData, RobotModel};
use crate::task::Task;

/// Immutable configuration of [`AugmentedImpedance`].
#[derive(Debug, Clone, PartialEq)]
pub struct AugmentedImpedanceConfig {
    /// Task space (m coordinates).
    pub task: Task,
    /// K_a and ζ per augmented coordinate (n entries: the m task ones, then the r of ξ).
    pub gains: Gains,
    /// σ_min(J_a) below which the step returns `OsmcError::Singular`.
    pub singular_threshold: f64,
    /// The mass the damping is designed on.
    pub damping: DampingStructure,
    /// Add Jᵀ μ, μ = M_x (J M⁻¹ C q̇ − J̇ q̇): the task loses the self-motion's velocity terms.
    pub compensate_velocity: bool,
}

impl AugmentedImpedanceConfig {
    /// A configuration with [`DEFAULT_SINGULAR_THRESHOLD`] and the default
    /// [`DampingStructure`].
    pub fn new(task: Task, gains: Gains) -> Self {
        AugmentedImpedanceConfig {
            task,
            gains,
            singular_threshold: DEFAULT_SINGULAR_THRESHOLD,
            damping: DampingStructure::default(),
            compensate_velocity: false,
        }
    }
}

/// Everything a log needs from one augmented-impedance step.
#[derive(Debug, Clone, PartialEq)]
pub struct AugmentedImpedanceOutput {
    /// Joint torques τ (n).
    pub tau: Vec<f64>,
    /// Task coordinates x = f(q) (m).
    pub x: Vec<f64>,
    /// Self-motion coordinates ξ = φ(q) (r).
    pub xi: Vec<f64>,
    /// f(q) − x_d (m).
    pub x_error: Vec<f64>,
    /// φ(q) − ξ_d (r).
    pub xi_error: Vec<f64>,
    /// ẋ_a = J_a q̇ = [ẋ; ξ̇] (n).
    pub xa_dot: Vec<f64>,
    /// f_a = [f; η] (n).
    pub f_a: Vec<f64>,
    /// Smallest singular value of J_a.
    pub sigma_min_ja: f64,
    /// ẍ_err = J M⁻¹ Nᵀ η (m), eq. 6.5.
    pub xdd_err: Vec<f64>,
    /// ẍ_curv = J̇ q̇ (m), eq. 6.5.
    pub xdd_curv: Vec<f64>,
    /// ẍ_CC = J M⁻¹ C q̇ (m), eq. 6.5.
    pub xdd_cc: Vec<f64>,
}

impl AugmentedImpedanceOutput {
    pub(crate) fn new(n: usize, m: usize) -> Self {
        let r = n - m;
        AugmentedImpedanceOutput {
            tau: vec![0.0; n],
            x: vec![0.0; m],
            xi: vec![0.0; r],
            x_error: vec![0.0; m],
            xi_error: vec![0.0; r],
            xa_dot: vec![0.0; n],
            f_a: vec![0.0; n],
            sigma_min_ja: 0.0,
            xdd_err: vec![0.0; m],
            xdd_curv: vec![0.0; m],
            xdd_cc: vec![0.0; m],
        }
    }
}

/// Preallocated workspace of [`AugmentedImpedance`]; `W` is the coordinates' workspace.
#[derive(Debug, Clone)]
pub struct AugmentedImpedanceWorkspace<W, R: RobotModel = PlanarChain> {
    pub(crate) state: AugmentedState<W, R>,
    pub(crate) damping: DampingDesign,
    /// Λ_a with its off-diagonal blocks zeroed (the independent design).
    pub(crate) lambda_blocks: nalgebra::DMatrix<f64>,
    pub(crate) e: Vec<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) velocity: crate::control::task_dynamics::VelocityCompensation,
    pub(crate) out: AugmentedImpedanceOutput,
}

impl<W, R: RobotModel> AugmentedImpedanceWorkspace<W, R> {
    /// The output of the last step.
    pub fn output(&self) -> &AugmentedImpedanceOutput {
        &self.out
    }

    /// The mass the last step's damping was designed on (n × n): M_a, or diag(M_x, M_ξ)
    /// with [`DampingStructure::Independent`].
    pub fn augmented_mass(&self) -> &nalgebra::DMatrix<f64> {
        self.damping.mass()
    }

    /// D_a of the last step (n × n).
    pub fn augmented_damping(&self) -> &nalgebra::DMatrix<f64> {
        self.damping.damping()
    }

    /// J_a of the last step (n × n).
    pub fn augmented_jacobian(&self) -> &nalgebra::DMatrix<f64> {
        &self.state.ja
    }

    /// Λ_a = J_a M⁻¹ J_aᵀ of the last step (n × n).
    pub fn inverse_augmented_mass(&self) -> &nalgebra::DMatrix<f64> {
        &self.state.lambda
    }
}

/// The augmented impedance controller (4.27–4.29) for coordinates `C`.
#[derive(Debug, Clone)]
pub struct AugmentedImpedance<C, R: RobotModel = PlanarChain> {
    chain: R,
    coords: C,
    config: AugmentedImpedanceConfig,
}

impl<C: SelfMotionCoordinates, R: RobotModel> AugmentedImpedance<C, R> {
    /// Checks that the coordinates map n joints to r = n − m values and that the gains
    /// have n entries. The controller keeps its own copy of the chain model.
    pub fn new(chain: &R, coords: C, config: AugmentedImpedanceConfig) -> Result<Self> {
        check_coords(chain, &config.task, &coords)?;
        check_gain_dim("augmented gains", config.gains.dim(), chain.dof())?;
        check_threshold(config.singular_threshold)?;
        Ok(AugmentedImpedance {
            chain: chain.clone(),
            coords,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &AugmentedImpedanceConfig {
        &self.config
    }

    /// The coordinates.
    pub fn coords(&self) -> &C {
        &self.coords
    }

    /// The chain model the controller uses.
    pub fn chain(&self) -> &R {
        &self.chain
    }

    /// Allocates the workspace.
    pub fn workspace(&self) -> AugmentedImpedanceWorkspace<C::Workspace, R> {
        let (n, m) = (self.chain.dof(), self.config.task.dim());
        AugmentedImpedanceWorkspace {
            state: AugmentedState::new(&self.chain, &self.config.task, &self.coords),
            damping: DampingDesign::new(n),
            lambda_blocks: nalgebra::DMatrix::zeros(n, n),
            e: vec![0.0; n],
            v: vec![0.0; n],
            velocity: crate::control::task_dynamics::VelocityCompensation::new(n, m),
            out: AugmentedImpedanceOutput::new(n, m),
        }
    }

    /// One control step: τ for the state (q, q̇) and the set points x_d (m), ξ_d (r).
    /// Allocation-free. Errors: wrong lengths / non-finite inputs, `Singular` when
    /// σ_min(J_a) < threshold or Λ_a is numerically singular.
    pub fn torque<'w>(
        &self,
        ws: &'w mut AugmentedImpedanceWorkspace<C::Workspace, R>,
        q: &[f64],
        qd: &[f64],
        x_d: &[f64],
        xi_d: &[f64],
    ) -> Result<&'w AugmentedImpedanceOutput> {
        let chain = &self.chain;
        let rows = chain.task_rows(&self.config.task)?;
        let (n, m) = (chain.dof(), self.config.task.dim());
        check_vec("q", q, n)?;
        check_vec("qd", qd, n)?;
        check_vec("x_d", x_d, m)?;
        check_vec("xi_d", xi_d, n - m)?;
        ws.state.check_dims(n, m)?;
        let st = &mut ws.state;
        st.kinematics(
            chain,
            &rows,
            &self.coords,
            q,
            Some(self.config.singular_threshold),
        )?;
        st.inverse_mass(chain)?;
        let design = self
            .config
            .damping
            .inverse_mass(&st.lambda, m, &mut ws.lambda_blocks);
        let d = ws
            .damping
            .from_inverse_mass(design, &self.config.gains, "J_a M⁻¹ J_aᵀ")?;
        let out = &mut ws.out;
        chain.task_error(&rows, &st.x, x_d, &mut out.x_error);
        for i in 0..m {
            out.x[i] = st.x[i];
            ws.e[i] = out.x_error[i];
        }
        for i in 0..n - m {
            out.xi[i] = st.xi[i];
            out.xi_error[i] = st.xi[i] - xi_d[i];
            ws.e[m + i] = out.xi_error[i];
        }
        mat_vec(&st.ja, qd, &mut out.xa_dot);
        // f_a = −K e − D_a ẋ_a  (4.27)
        mat_vec(d, &out.xa_dot, &mut ws.v);
        let k = self.config.gains.stiffness();
        for i in 0..n {
            out.f_a[i] = -k[i] * ws.e[i] - ws.v[i];
        }
        // τ = J_aᵀ f_a + g  (4.29)
        chain.stage_gravity(&mut st.chain);
        tr_mat_vec(&st.ja, &out.f_a, &mut out.tau);
        for i in 0..n {
            out.tau[i] += st.chain.gravity()[i];
        }
        out.sigma_min_ja = st.sigma_min;
        st.decomposition(
            chain,
            &rows,
            qd,
            &out.f_a,
            &mut out.xdd_err,
            &mut out.xdd_curv,
            &mut out.xdd_cc,
        );
        if self.config.compensate_velocity {
            ws.velocity.update(chain, &mut st.chain, &rows, &st.j, qd)?;
            for (t, c) in ws.out.tau.iter_mut().zip(&ws.velocity.torque) {
                *t += c;
            }
        }
        Ok(&ws.out)
    }
}

/// [`AugmentedImpedance`] with its workspace as a [`Controller`].
#[derive(Debug)]
pub struct AugmentedImpedanceStepper<C: SelfMotionCoordinates, R: RobotModel = PlanarChain> {
    ctl: AugmentedImpedance<C, R>,
    ws: AugmentedImpedanceWorkspace<C::Workspace, R>,
}

impl<C: SelfMotionCoordinates, R: RobotModel> AugmentedImpedanceStepper<C, R> {
    /// Pairs the controller with a fresh workspace.
    pub fn new(ctl: AugmentedImpedance<C, R>) -> Self {
        let ws = ctl.workspace();
        AugmentedImpedanceStepper { ctl, ws }
    }
}

impl<C, R: RobotModel> Controller for AugmentedImpedanceStepper<C, R>
where
    C: SelfMotionCoordinates + Send + std::fmt::Debug,
    C::Workspace: Send + std::fmt::Debug,
{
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
        self.dof()
    }
    fn step(&mut self, state: State<'_>, sp: Setpoint<'_>) -> Result<()> {
        check_step(self.dof(), self.dof(), &state, &sp, true)?;
        let m = self.ctl.config.task.dim();
        self.ctl
            .torque(&mut self.ws, state.q, state.qd, &sp.pos[..m], &sp.pos[m..])?;
        Ok(())
    }
    fn output(&self) -> StepView<'_> {
        let o = &self.ws.out;
        StepView {
            command: &o.tau,
            x: Some(&o.x),
            xi: Some(&o.xi),
            sigma_min_ja: Some(o.sigma_min_ja),
            accelerations: Some(TaskAccelerations {
                xdd_err: &o.xdd_err,
                xdd_curv: &o.xdd_curv,
                xdd_cc: &o.xdd_cc,
            }),
            self_motion_command: None,
        }
    }
    fn diagnostics(&self, visit: &mut dyn FnMut(&'static str, Diagnostic<'_>)) {
        let o = &self.ws.out;
        visit_all(
            visit,
            &[
                ("x", &o.x),
                ("xi", &o.xi),
                ("x_error", &o.x_error),
                ("xi_error", &o.xi_error),
                ("xa_dot", &o.xa_dot),
                ("f_a", &o.f_a),
                ("xdd_err", &o.xdd_err),
                ("xdd_curv", &o.xdd_curv),
                ("xdd_cc", &o.xdd_cc),
            ],
            &[("sigma_min_ja", o.sigma_min_ja)],
        );
    }
}

fn build<R: RobotModel>(
    chain: &R,
    coords: Option<&Coordinates>,
    task: &Task,
    p: &Params,
) -> Result<Box<dyn Controller>> {
    let coords = required(coords, REGISTRATION.name)?.clone();
    let gains = Gains::new(p.numbers(&STIFFNESS)?, p.numbers(&DAMPING_RATIO)?)?;
    let mut config = AugmentedImpedanceConfig::new(*task, gains);
    config.singular_threshold = p.number(&SINGULAR_THRESHOLD)?;
    config.damping = DampingStructure::parse(p.choice(&DAMPING_DESIGN)?)?;
    config.compensate_velocity = p.flag(&COMPENSATE_VELOCITY)?;
    Ok(Box::new(AugmentedImpedanceStepper::new(
        AugmentedImpedance::new(chain, coords, config)?,
    )))
}

/// The mass the augmented impedance's damping is designed on ([`DampingStructure`]).
pub const DAMPING_DESIGN: Param = Param {
    name: "damping_design",
    shape: Shape::Choice(&["augmented", "independent"]),
    unit: "",
    default: params::Default::Choice(DampingStructure::DEFAULT.name()),
    bounds: Bounds::ANY,
    doc: "D_a on the whole M_a (eq. 4.27–4.28) or D_x on M_x and D_ξ on M_ξ (eq. 4.20–4.24)",
};

/// The registry row of the augmented impedance (eq. 4.27–4.29, 6.4).
pub(crate) const REGISTRATION: Registration = Registration {
    name: "augmented_impedance",
    aliases: &[],
    summary: "augmented impedance on J_a = [J; N] (eq. 4.27-4.29, 6.4)",
    command: Command::Torque,
    coordinates: NeedsCoordinates::Required,
    trajectory: false,
    params: &[
        STIFFNESS,
        DAMPING_RATIO,
        SINGULAR_THRESHOLD,
        DAMPING_DESIGN,
        COMPENSATE_VELOCITY,
        crate::control::saturation::SATURATE,
    ],
    build: build_fns!(build),
};
