//! First-order kinematic controller (thesis eq. 6.2), the transposed-Jacobian law on the
//! augmented coordinates:
//!
//! q̇ = Jᵀ K_x (x_d − f(q)) + Nᵀ K_ξ (ξ_d − φ(q)) = J_aᵀ K_a (x_{a,d} − f_a(q)),
//!
//! with the pseudo-dynamics "τ = q̇" of §6.2. Its linearisation at fixed Jacobians (6.3)
//! is Δq̇ = Ã Δq with Ã = −J_aᵀ diag(K_a) J_a, negative definite wherever J_a has full
//! rank; [`KinematicController::linearisation`] returns it. Nothing is inverted, so a
//! singular J_a is not an error here: σ_min(J_a) is reported for the log.

use crate::control::augmented_state::{AugmentedState, check_coords};
use crate::control::controller::{
    Command, Controller, Diagnostic, Setpoint, State, StepView, check_step, visit_all,
};
use crate::control::gains::{Stiffness, check_gain_dim};
use crate::control::params::{self, Bounds, Param, Params, Shape};
use crate::control::registry::{NeedsCoordinates, Registration, build_fns, required};
use crate::coords::Coordinates;
use crate::coords::SelfMotionCoordinates;
use crate::error::{Result, check_vec};
use crate::linalg::dense::tr_mat_vec;
use crate::planar::chain::PlanarChain;
use crate::robot::RobotModel;
use crate::task::Task;
use nalgebra::DMatrix;

/// Immutable configuration of [`KinematicController`].
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicConfig {
    /// Task space (m coordinates).
    pub task: Task,
    /// K_a = diag(K_x, K_ξ): n entries, task first.
    pub stiffness: Stiffness,
}

/// Everything a log needs from one kinematic step.
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicOutput {
    /// Commanded joint velocities q̇ (n).
    pub qd: Vec<f64>,
    /// x = f(q) (m).
    pub x: Vec<f64>,
    /// ξ = φ(q) (r).
    pub xi: Vec<f64>,
    /// f(q) − x_d (m).
    pub x_error: Vec<f64>,
    /// φ(q) − ξ_d (r).
    pub xi_error: Vec<f64>,
    /// Smallest singular value of J_a.
    pub sigma_min_ja: f64,
}

/// Preallocated workspace of [`KinematicController`].
#[derive(Debug, Clone)]
pub struct KinematicWorkspace<W, R: RobotModel = PlanarChain> {
    pub(crate) state: AugmentedState<W, R>,
    ke: Vec<f64>,
    linear: DMatrix<f64>,
    out: KinematicOutput,
}

impl<W, R: RobotModel> KinematicWorkspace<W, R> {
    /// The output of the last step.
    pub fn output(&self) -> &KinematicOutput {
        &self.out
    }
}

/// The first-order controller (6.2) for coordinates `C`.
#[derive(Debug, Clone)]
pub struct KinematicController<C, R: RobotModel = PlanarChain> {
    chain: R,
    coords: C,
    config: KinematicConfig,
}

impl<C: SelfMotionCoordinates, R: RobotModel> KinematicController<C, R> {
    /// Checks the coordinate sizes and that K has n entries.
    pub fn new(chain: &R, coords: C, config: KinematicConfig) -> Result<Self> {
        check_coords(chain, &config.task, &coords)?;
        check_gain_dim("kinematic stiffness", config.stiffness.dim(), chain.dof())?;
        Ok(KinematicController {
            chain: chain.clone(),
            coords,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &KinematicConfig {
        &self.config
    }

    /// The coordinates.
    pub fn coords(&self) -> &C {
        &self.coords
    }

    /// Allocates the workspace.
    pub fn workspace(&self) -> KinematicWorkspace<C::Workspace, R> {
        let (n, m) = (self.chain.dof(), self.config.task.dim());
        KinematicWorkspace {
            state: AugmentedState::new(&self.chain, &self.config.task, &self.coords),
            ke: vec![0.0; n],
            linear: DMatrix::zeros(n, n),
            out: KinematicOutput {
                qd: vec![0.0; n],
                x: vec![0.0; m],
                xi: vec![0.0; n - m],
                x_error: vec![0.0; m],
                xi_error: vec![0.0; n - m],
                sigma_min_ja: 0.0,
            },
        }
    }

    /// q̇ of eq. 6.2 at q for the set points x_d (m), ξ_d (r). Allocation-free.
    pub fn velocity<'w>(
        &self,
        ws: &'w mut KinematicWorkspace<C::Workspace, R>,
        q: &[f64],
        x_d: &[f64],
        xi_d: &[f64],
    ) -> Result<&'w KinematicOutput> {
        let (n, m) = (self.chain.dof(), self.config.task.dim());
        check_vec("q", q, n)?;
        check_vec("x_d", x_d, m)?;
        check_vec("xi_d", xi_d, n - m)?;
        ws.state.check_dims(n, m)?;
        let st = &mut ws.state;
        let rows = self.chain.task_rows(&self.config.task)?;
        st.kinematics(&self.chain, &rows, &self.coords, q, None)?;
        let k = self.config.stiffness.values();
        let out = &mut ws.out;
        self.chain.task_error(&rows, &st.x, x_d, &mut out.x_error);
        for i in 0..m {
            out.x[i] = st.x[i];
            ws.ke[i] = -k[i] * out.x_error[i];
        }
        for i in 0..n - m {
            out.xi[i] = st.xi[i];
            out.xi_error[i] = st.xi[i] - xi_d[i];
            ws.ke[m + i] = -k[m + i] * out.xi_error[i];
        }
        tr_mat_vec(&st.ja, &ws.ke, &mut out.qd);
        out.sigma_min_ja = st.sigma_min;
        Ok(&ws.out)
    }

    /// Ã(q) = −J_aᵀ diag(K_a) J_a of eq. 6.3 (n × n, symmetric).
    pub fn linearisation<'w>(
        &self,
        ws: &'w mut KinematicWorkspace<C::Workspace, R>,
        q: &[f64],
    ) -> Result<&'w DMatrix<f64>> {
        let (n, m) = (self.chain.dof(), self.config.task.dim());
        check_vec("q", q, n)?;
        ws.state.check_dims(n, m)?;
        let st = &mut ws.state;
        let rows = self.chain.task_rows(&self.config.task)?;
        st.kinematics(&self.chain, &rows, &self.coords, q, None)?;
        let k = self.config.stiffness.values();
        for i in 0..n {
            for j in 0..n {
                let mut s = 0.0;
                for l in 0..n {
                    s += st.ja[(l, i)] * k[l] * st.ja[(l, j)];
                }
                ws.linear[(i, j)] = -s;
            }
        }
        Ok(&ws.linear)
    }
}

/// [`KinematicController`] with its workspace as a [`Controller`]. Besides q̇ it reports
/// the self-motion part of the command, Nᵀ K_ξ (ξ_d − ξ).
#[derive(Debug)]
pub struct KinematicStepper<C: SelfMotionCoordinates, R: RobotModel = PlanarChain> {
    ctl: KinematicController<C, R>,
    ws: KinematicWorkspace<C::Workspace, R>,
    qd_self: Vec<f64>,
}

impl<C: SelfMotionCoordinates, R: RobotModel> KinematicStepper<C, R> {
    /// Pairs the controller with a fresh workspace.
    pub fn new(ctl: KinematicController<C, R>) -> Self {
        let ws = ctl.workspace();
        let qd_self = vec![0.0; ctl.chain.dof()];
        KinematicStepper { ctl, ws, qd_self }
    }

    /// The controller.
    pub fn controller(&self) -> &KinematicController<C, R> {
        &self.ctl
    }

    /// Ã(q) of eq. 6.3 (see [`KinematicController::linearisation`]).
    pub fn linearisation(&mut self, q: &[f64]) -> Result<&DMatrix<f64>> {
        self.ctl.linearisation(&mut self.ws, q)
    }
}

impl<C, R: RobotModel> Controller for KinematicStepper<C, R>
where
    C: SelfMotionCoordinates + Send + std::fmt::Debug,
    C::Workspace: Send + std::fmt::Debug,
{
    fn name(&self) -> &'static str {
        REGISTRATION.name
    }
    fn command(&self) -> Command {
        Command::Velocity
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
        check_step(self.dof(), self.dof(), &state, &sp, false)?;
        let m = self.ctl.config.task.dim();
        self.ctl
            .velocity(&mut self.ws, state.q, &sp.pos[..m], &sp.pos[m..])?;
        // Nᵀ K_ξ (ξ_d − ξ): the rows of J_a after the task ones times the ξ part of K e.
        let ja = &self.ws.state.ja;
        for (j, v) in self.qd_self.iter_mut().enumerate() {
            let mut s = 0.0;
            for i in m..ja.nrows() {
                s += ja[(i, j)] * self.ws.ke[i];
            }
            *v = s;
        }
        Ok(())
    }
    fn output(&self) -> StepView<'_> {
        let o = &self.ws.out;
        StepView {
            command: &o.qd,
            x: Some(&o.x),
            xi: Some(&o.xi),
            sigma_min_ja: Some(o.sigma_min_ja),
            accelerations: None,
            self_motion_command: Some(&self.qd_self),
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
    let config = KinematicConfig {
        task: *task,
        stiffness: Stiffness::new(p.numbers(&STIFFNESS)?)?,
    };
    Ok(Box::new(KinematicStepper::new(KinematicController::new(
        chain, coords, config,
    )?)))
}

/// K_a of the kinematic loop: a rate per coordinate, not a spring.
pub const STIFFNESS: Param = Param {
    name: "stiffness",
    shape: Shape::Coordinates,
    unit: "1/s",
    default: params::Default::Required,
    bounds: Bounds::NON_NEGATIVE,
    doc: "gain K_a of q̇ = J_aᵀ K_a (x_a,d − f_a(q)) (eq. 6.2)",
};

/// The registry row of the first-order kinematic controller (eq. 6.2).
pub(crate) const REGISTRATION: Registration = Registration {
    name: "kinematic",
    aliases: &[],
    summary: "first-order kinematic loop q̇ = J_aᵀ K_a (x_a,d − f_a(q)) (eq. 6.2)",
    command: Command::Velocity,
    coordinates: NeedsCoordinates::Required,
    trajectory: false,
    params: &[STIFFNESS],
    build: build_fns!(build),
};
