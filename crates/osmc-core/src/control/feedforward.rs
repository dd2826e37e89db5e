//! Feed-forward + feedback control on the augmented coordinates (thesis §6.3.1, eq. 6.7,
//! 6.12 and the overall controller after it):
//!
//! τ = J_aᵀ (f_FF + f_FB) + g(q),
//! f_FF = M_a [ẍ_d − J̇_a J_a⁻¹ ẋ_d + J_a M⁻¹ C J_a⁻¹ ẋ_d],
//! f_FB = K_a (x_d − f_a(q)) + D_a(q) (ẋ_d − J_a q̇),
//!
//! where x_d, ẋ_d, ẍ_d are the desired *augmented* coordinates [x; ξ] (n each), e.g. from
//! the prefilter (6.13). J̇_a = J̇_a(q, q̇) and C = C(q, q̇) at the actual velocity, as
//! written in 6.12; with q̇_d = J_a⁻¹ ẋ_d the term J̇_a q̇_d = [J̇ q̇_d; Ṅ(q, q̇) q̇_d].
//! Ṅ(q, q̇) comes with φ and N from one evaluation of the coordinates
//! ([`SelfMotionCoordinates::value_jacobian_and_rate`]: one sweep of a network, carrying
//! [a | A | Ȧ]), and is applied to q̇_d once J_a is known. On the desired trajectory (f_a(q) = x_d, J_a q̇ = ẋ_d) the closed loop
//! has ẍ_a = ẍ_d exactly.
//!
//! J_a⁻¹ is applied by an in-place LU with partial pivoting after the σ_min(J_a) check.

use crate::control::augmented_state::{
    AugmentedState, DEFAULT_SINGULAR_THRESHOLD, check_coords, check_threshold,
};
use crate::control::controller::{
    Command, Controller, Diagnostic, Setpoint, State, StepView, TaskAccelerations, check_step,
    visit_all,
};
use crate::control::damping::DampingDesign;
use crate::control::gains::{Gains, check_gain_dim};
use crate::control::params::{
    self, Bounds, DAMPING_RATIO, Param, Params, SINGULAR_THRESHOLD, STIFFNESS, Shape,
};
use crate::control::registry::{NeedsCoordinates, Registration, build_fns, required};
use crate::coords::Coordinates;
use crate::coords::SelfMotionCoordinates;
use crate::error::{OsmcError, Result, check_vec};
use crate::linalg::cholesky_solve_in_place;
use crate::linalg::dense::{Lu, mat_vec, tr_mat_vec};
use crate::planar::chain::PlanarChain;
use crate::robot::{RobotData, RobotModel};
use crate::task::Task;

/// At which joint velocity the velocity-dependent feed-forward terms of 6.12 are taken.
/// Both agree on the desired trajectory (q̇ = q̇_d); they differ in how a tracking error
/// feeds into f_FF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FeedforwardVelocity {
    /// As written in 6.12: J̇_a(q, q̇) q̇_d and C(q, q̇) q̇_d with the *measured* q̇ (Ṅ(q, q̇)
    /// from the same coordinate evaluation as φ and N).
    #[default]
    Measured,
    /// J̇_a(q, q̇_d) q̇_d and C(q, q̇_d) q̇_d: a pure function of q and the desired
    /// trajectory, one Ṅq̇ evaluation (cheaper with an MLP).
    Desired,
}

/// Immutable configuration of [`FeedforwardController`].
#[derive(Debug, Clone, PartialEq)]
pub struct FeedforwardConfig {
    /// Task space (m coordinates).
    pub task: Task,
    /// K_a and ζ of the feedback part (n entries, task first).
    pub gains: Gains,
    /// σ_min(J_a) below which the step returns `OsmcError::Singular`.
    pub singular_threshold: f64,
    /// Velocity of the J̇_a and C terms (default: measured, as in 6.12).
    pub velocity: FeedforwardVelocity,
}

impl FeedforwardConfig {
    /// A configuration with [`DEFAULT_SINGULAR_THRESHOLD`] and
    /// [`FeedforwardVelocity::Measured`].
    pub fn new(task: Task, gains: Gains) -> Self {
        FeedforwardConfig {
            task,
            gains,
            singular_threshold: DEFAULT_SINGULAR_THRESHOLD,
            velocity: FeedforwardVelocity::Measured,
        }
    }
}

/// Everything a log needs from one feed-forward step.
#[derive(Debug, Clone, PartialEq)]
pub struct FeedforwardOutput {
    /// Joint torques τ (n).
    pub tau: Vec<f64>,
    /// x = f(q) (m).
    pub x: Vec<f64>,
    /// ξ = φ(q) (r).
    pub xi: Vec<f64>,
    /// f_a(q) − x_d (n).
    pub xa_error: Vec<f64>,
    /// J_a q̇ − ẋ_d (n).
    pub xa_dot_error: Vec<f64>,
    /// Feed-forward force f_FF (n).
    pub f_ff: Vec<f64>,
    /// Feedback force f_FB (n).
    pub f_fb: Vec<f64>,
    /// Desired joint velocity q̇_d = J_a⁻¹ ẋ_d (n).
    pub qd_d: Vec<f64>,
    /// J̇_a(q, v) q̇_d = [J̇ q̇_d; Ṅ q̇_d] (n), v = q̇ or q̇_d per [`FeedforwardVelocity`].
    pub ja_dot_qd_d: Vec<f64>,
    /// Smallest singular value of J_a.
    pub sigma_min_ja: f64,
    /// ẍ_err = J M⁻¹ Nᵀ η (m), eq. 6.5 with f_a = f_FF + f_FB.
    pub xdd_err: Vec<f64>,
    /// ẍ_curv = J̇ q̇ (m), eq. 6.5.
    pub xdd_curv: Vec<f64>,
    /// ẍ_CC = J M⁻¹ C q̇ (m), eq. 6.5.
    pub xdd_cc: Vec<f64>,
}

/// Preallocated workspace of [`FeedforwardController`].
#[derive(Debug, Clone)]
pub struct FeedforwardWorkspace<W, R: RobotModel = PlanarChain> {
    state: AugmentedState<W, R>,
    damping: DampingDesign,
    lu: Lu,
    f_a: Vec<f64>,
    rhs: Vec<f64>,
    vp: Vec<f64>,
    vm: Vec<f64>,
    hp: Vec<f64>,
    out: FeedforwardOutput,
}

impl<W, R: RobotModel> FeedforwardWorkspace<W, R> {
    /// The output of the last step.
    pub fn output(&self) -> &FeedforwardOutput {
        &self.out
    }

    /// M_a of the last step (n × n).
    pub fn augmented_mass(&self) -> &nalgebra::DMatrix<f64> {
        self.damping.mass()
    }

    /// J_a of the last step (n × n).
    pub fn augmented_jacobian(&self) -> &nalgebra::DMatrix<f64> {
        &self.state.ja
    }
}

/// The feed-forward + feedback controller of §6.3.1 for coordinates `C`.
#[derive(Debug, Clone)]
pub struct FeedforwardController<C, R: RobotModel = PlanarChain> {
    chain: R,
    coords: C,
    config: FeedforwardConfig,
}

impl<C: SelfMotionCoordinates, R: RobotModel> FeedforwardController<C, R> {
    /// Checks the coordinate sizes and that the gains have n entries.
    pub fn new(chain: &R, coords: C, config: FeedforwardConfig) -> Result<Self> {
        check_coords(chain, &config.task, &coords)?;
        check_gain_dim("feed-forward gains", config.gains.dim(), chain.dof())?;
        check_threshold(config.singular_threshold)?;
        Ok(FeedforwardController {
            chain: chain.clone(),
            coords,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &FeedforwardConfig {
        &self.config
    }

    /// The coordinates.
    pub fn coords(&self) -> &C {
        &self.coords
    }

    /// Allocates the workspace.
    pub fn workspace(&self) -> FeedforwardWorkspace<C::Workspace, R> {
        let (n, m) = (self.chain.dof(), self.config.task.dim());
        let r = n - m;
        FeedforwardWorkspace {
            state: AugmentedState::new(&self.chain, &self.config.task, &self.coords),
            damping: DampingDesign::new(n),
            lu: Lu::new(n),
            f_a: vec![0.0; n],
            rhs: vec![0.0; n],
            vp: vec![0.0; n],
            vm: vec![0.0; n],
            hp: vec![0.0; r],
            out: FeedforwardOutput {
                tau: vec![0.0; n],
                x: vec![0.0; m],
                xi: vec![0.0; r],
                xa_error: vec![0.0; n],
                xa_dot_error: vec![0.0; n],
                f_ff: vec![0.0; n],
                f_fb: vec![0.0; n],
                qd_d: vec![0.0; n],
                ja_dot_qd_d: vec![0.0; n],
                sigma_min_ja: 0.0,
                xdd_err: vec![0.0; m],
                xdd_curv: vec![0.0; m],
                xdd_cc: vec![0.0; m],
            },
        }
    }

    /// One step for (q, q̇) and the desired augmented trajectory x_d, ẋ_d, ẍ_d (n each,
    /// [task; ξ]). Allocation-free.
    pub fn torque<'w>(
        &self,
        ws: &'w mut FeedforwardWorkspace<C::Workspace, R>,
        q: &[f64],
        qd: &[f64],
        xa_d: &[f64],
        xa_d_dot: &[f64],
        xa_d_ddot: &[f64],
    ) -> Result<&'w FeedforwardOutput> {
        let chain = &self.chain;
        let rows = chain.task_rows(&self.config.task)?;
        let (n, m) = (chain.dof(), self.config.task.dim());
        check_vec("q", q, n)?;
        check_vec("qd", qd, n)?;
        check_vec("xa_d", xa_d, n)?;
        check_vec("xa_d_dot", xa_d_dot, n)?;
        check_vec("xa_d_ddot", xa_d_ddot, n)?;
        ws.state.check_dims(n, m)?;
        let st = &mut ws.state;
        let thr = self.config.singular_threshold;
        let desired = self.config.velocity == FeedforwardVelocity::Desired;
        if desired {
            st.kinematics(chain, &rows, &self.coords, q, Some(thr))?;
        } else {
            // φ, N and Ṅ(q, q̇) in one evaluation: Ṅ(q, q̇) q̇_d below needs q̇_d = J_a⁻¹ ẋ_d,
            // which needs N, so a quadratic-form evaluation could only come after it.
            st.kinematics_with_rate(chain, &rows, &self.coords, (q, qd), Some(thr))?;
        }
        st.inverse_mass(chain)?;
        ws.damping
            .from_inverse_mass(&st.lambda, &self.config.gains, "J_a M⁻¹ J_aᵀ")?;
        if !ws.lu.factor(&st.ja) {
            return Err(OsmcError::Singular {
                what: "J_a = [J; N] (LU pivot)".into(),
                sigma_min: st.sigma_min,
                threshold: thr,
            });
        }
        let out = &mut ws.out;
        out.sigma_min_ja = st.sigma_min;
        out.x.copy_from_slice(&st.x);
        out.xi.copy_from_slice(&st.xi);
        // q̇_d = J_a⁻¹ ẋ_d
        ws.lu.solve(xa_d_dot, &mut out.qd_d);
        // J̇ and C at q̇ (measured) or q̇_d (desired).
        st.velocity_terms(chain, if desired { &out.qd_d } else { qd });
        // J̇_a(q, v) q̇_d: task rows of J̇, then Ṅ(q, v) q̇_d.
        for (i, &r) in rows.rows().iter().enumerate() {
            let mut s = 0.0;
            for k in 0..n {
                s += st.chain.jacobian_dot()[(r, k)] * out.qd_d[k];
            }
            out.ja_dot_qd_d[i] = s;
        }
        if desired {
            self.coords
                .jacobian_dot_times(&mut st.coords, q, &out.qd_d, &mut ws.hp)?;
            out.ja_dot_qd_d[m..].copy_from_slice(&ws.hp);
        } else {
            // Ṅ(q, q̇) q̇_d with the rate from the kinematics.
            for i in 0..n - m {
                let mut s = 0.0;
                for k in 0..n {
                    s += st.n_dot[(i, k)] * out.qd_d[k];
                }
                out.ja_dot_qd_d[m + i] = s;
            }
        }
        // J_a M⁻¹ C(q, v) q̇_d
        mat_vec(st.chain.coriolis(), &out.qd_d, &mut st.col);
        cholesky_solve_in_place(&st.chol, &mut st.col);
        mat_vec(&st.ja, &st.col, &mut ws.vp);
        for i in 0..n {
            ws.rhs[i] = xa_d_ddot[i] - out.ja_dot_qd_d[i] + ws.vp[i];
        }
        mat_vec(ws.damping.mass(), &ws.rhs, &mut out.f_ff);
        // Feedback (6.7)
        chain.task_error(&rows, &st.x, &xa_d[..m], &mut out.xa_error[..m]);
        for i in m..n {
            out.xa_error[i] = st.xi[i - m] - xa_d[i];
        }
        mat_vec(&st.ja, qd, &mut ws.vm);
        for i in 0..n {
            out.xa_dot_error[i] = ws.vm[i] - xa_d_dot[i];
        }
        mat_vec(ws.damping.damping(), &out.xa_dot_error, &mut ws.vp);
        let k = self.config.gains.stiffness();
        for i in 0..n {
            out.f_fb[i] = -k[i] * out.xa_error[i] - ws.vp[i];
            ws.f_a[i] = out.f_ff[i] + out.f_fb[i];
        }
        chain.stage_gravity(&mut st.chain);
        tr_mat_vec(&st.ja, &ws.f_a, &mut out.tau);
        for i in 0..n {
            out.tau[i] += st.chain.gravity()[i];
        }
        if desired {
            // The eq. 6.5 log terms are at the measured velocity.
            st.velocity_terms(chain, qd);
        }
        st.decomposition_terms(
            &rows,
            qd,
            &ws.f_a,
            &mut out.xdd_err,
            &mut out.xdd_curv,
            &mut out.xdd_cc,
        );
        Ok(&ws.out)
    }
}

/// [`FeedforwardController`] with its workspace as a [`Controller`].
#[derive(Debug)]
pub struct FeedforwardStepper<C: SelfMotionCoordinates, R: RobotModel = PlanarChain> {
    ctl: FeedforwardController<C, R>,
    ws: FeedforwardWorkspace<C::Workspace, R>,
}

impl<C: SelfMotionCoordinates, R: RobotModel> FeedforwardStepper<C, R> {
    /// Pairs the controller with a fresh workspace.
    pub fn new(ctl: FeedforwardController<C, R>) -> Self {
        let ws = ctl.workspace();
        FeedforwardStepper { ctl, ws }
    }
}

impl<C, R: RobotModel> Controller for FeedforwardStepper<C, R>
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
        self.ctl
            .torque(&mut self.ws, state.q, state.qd, sp.pos, sp.vel, sp.acc)?;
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
                ("xa_error", &o.xa_error),
                ("xa_dot_error", &o.xa_dot_error),
                ("f_ff", &o.f_ff),
                ("f_fb", &o.f_fb),
                ("qd_d", &o.qd_d),
                ("ja_dot_qd_d", &o.ja_dot_qd_d),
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
    let mut config = FeedforwardConfig::new(*task, gains);
    config.singular_threshold = p.number(&SINGULAR_THRESHOLD)?;
    config.velocity = match p.choice(&FEEDFORWARD_VELOCITY)? {
        "desired" => FeedforwardVelocity::Desired,
        _ => FeedforwardVelocity::Measured,
    };
    Ok(Box::new(FeedforwardStepper::new(
        FeedforwardController::new(chain, coords, config)?,
    )))
}

/// The velocity of the J̇_a and C terms ([`FeedforwardVelocity`]).
pub const FEEDFORWARD_VELOCITY: Param = Param {
    name: "feedforward_velocity",
    shape: Shape::Choice(&["measured", "desired"]),
    unit: "",
    default: params::Default::Choice("measured"),
    bounds: Bounds::ANY,
    doc: "J̇_a q̇_d and C q̇_d with the measured q̇ (eq. 6.12 as written) or with q̇_d (one Ṅq̇ evaluation)",
};

/// The registry row of the feed-forward + feedback controller (eq. 6.12).
pub(crate) const REGISTRATION: Registration = Registration {
    name: "augmented_feedforward",
    aliases: &["feedforward"],
    summary: "feed-forward + feedback on the augmented coordinates (eq. 6.12), fed by a trajectory",
    command: Command::Torque,
    coordinates: NeedsCoordinates::Required,
    trajectory: true,
    params: &[
        STIFFNESS,
        DAMPING_RATIO,
        SINGULAR_THRESHOLD,
        FEEDFORWARD_VELOCITY,
        crate::control::saturation::SATURATE,
    ],
    build: build_fns!(build),
};
