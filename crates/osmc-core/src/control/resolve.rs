//! Position-level redundancy resolution for the square-tracing experiment (thesis §7.1
//! Fig. 7.2, after Klein & Huang) and numerical inverse kinematics.
//!
//! * [`PseudoInverseResolver`] — Δq = J⁺ Δx = Jᵀ (J Jᵀ)⁻¹ Δx (eq. 7.3): not integrable,
//!   so a closed path in x does not return q to where it started.
//! * [`AugmentedResolver`] — Δq = J_a⁻¹ [Δx; Δξ] (eq. 7.4) with Δξ = 0 (open loop on ξ,
//!   as in the thesis) or Δξ = k (ξ_ref − φ(q)) (closed-loop correction): integrable, q
//!   returns after every cycle.
//!
//! Both offer `delta` (a pure increment Δx) and `toward` (Δx = x_target − f(q), i.e. the
//! increment plus the correction that keeps the tip on the path, cf. Klein & Huang eq. 20).
//!
//! * [`solve_task_ik`], [`solve_augmented_ik`] — f(q) = x₀ (and φ(q) = ξ₀) from an initial
//!   q by damped Newton (Levenberg–Marquardt) iterations
//!   Δq = Eᵀ (E Eᵀ + λ² I)⁻¹ e with a step limit and an iteration cap; these allocate
//!   (set-up, not a control step).

use crate::control::augmented_state::{
    AugmentedState, DEFAULT_SINGULAR_THRESHOLD, check_coords, check_threshold,
};
use crate::coords::SelfMotionCoordinates;
use crate::error::{OsmcError, Result, check_vec};
use crate::linalg::dense::{Lu, tr_mat_vec};
use crate::linalg::singular::sigma_min;
use crate::linalg::symmetric_eigen::SymmetricEigen;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::planar::chain::PlanarChain;
use crate::planar::kinematics::select_task_rows;
use crate::robot::{RobotData, RobotModel};
use crate::task::Task;
use nalgebra::{DMatrix, DVector};

/// The output of one resolver step.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolverOutput {
    /// The joint increment Δq (n).
    pub dq: Vec<f64>,
    /// x = f(q) before the step (m).
    pub x: Vec<f64>,
    /// ξ = φ(q) before the step (r; empty for the pseudo-inverse resolver).
    pub xi: Vec<f64>,
    /// Smallest singular value of the inverted Jacobian (J or J_a).
    pub sigma_min: f64,
}

/// Workspace of [`PseudoInverseResolver`].
#[derive(Debug, Clone)]
pub struct PseudoInverseWorkspace<R: RobotModel = PlanarChain> {
    chain: R::Workspace,
    j: DMatrix<f64>,
    gram: DMatrix<f64>,
    eig: SymmetricEigen,
    chol: DMatrix<f64>,
    y: Vec<f64>,
    out: ResolverOutput,
}

impl<R: RobotModel> PseudoInverseWorkspace<R> {
    /// The output of the last step.
    pub fn output(&self) -> &ResolverOutput {
        &self.out
    }
}

/// Δq = J⁺ Δx (eq. 7.3).
#[derive(Debug, Clone)]
pub struct PseudoInverseResolver<R: RobotModel = PlanarChain> {
    chain: R,
    task: Task,
    singular_threshold: f64,
}

impl<R: RobotModel> PseudoInverseResolver<R> {
    /// A resolver for `task` (m ≤ n) refusing σ_min(J) < `singular_threshold`.
    pub fn new(chain: &R, task: Task, singular_threshold: f64) -> Result<Self> {
        if task.dim() > chain.dof() {
            return Err(OsmcError::dim(
                "task dimension m",
                format!("<= {}", chain.dof()),
                task.dim(),
            ));
        }
        check_threshold(singular_threshold)?;
        chain.task_rows(&task)?;
        Ok(PseudoInverseResolver {
            chain: chain.clone(),
            task,
            singular_threshold,
        })
    }

    /// With [`DEFAULT_SINGULAR_THRESHOLD`].
    pub fn with_default_threshold(chain: &R, task: Task) -> Result<Self> {
        Self::new(chain, task, DEFAULT_SINGULAR_THRESHOLD)
    }

    /// Allocates the workspace.
    pub fn workspace(&self) -> PseudoInverseWorkspace<R> {
        let (n, m) = (self.chain.dof(), self.task.dim());
        PseudoInverseWorkspace {
            chain: self.chain.workspace(),
            j: DMatrix::zeros(m, n),
            gram: DMatrix::zeros(m, m),
            eig: SymmetricEigen::new(m),
            chol: DMatrix::zeros(m, m),
            y: vec![0.0; m],
            out: ResolverOutput {
                dq: vec![0.0; n],
                x: vec![0.0; m],
                xi: Vec::new(),
                sigma_min: 0.0,
            },
        }
    }

    /// Δq = J⁺(q) Δx. Allocation-free.
    pub fn delta<'w>(
        &self,
        ws: &'w mut PseudoInverseWorkspace<R>,
        q: &[f64],
        dx: &[f64],
    ) -> Result<&'w ResolverOutput> {
        self.step(ws, q, dx, false)
    }

    /// Δq = J⁺(q) (x_target − f(q)). Allocation-free.
    pub fn toward<'w>(
        &self,
        ws: &'w mut PseudoInverseWorkspace<R>,
        q: &[f64],
        x_target: &[f64],
    ) -> Result<&'w ResolverOutput> {
        self.step(ws, q, x_target, true)
    }

    fn step<'w>(
        &self,
        ws: &'w mut PseudoInverseWorkspace<R>,
        q: &[f64],
        v: &[f64],
        target: bool,
    ) -> Result<&'w ResolverOutput> {
        let (n, m) = (self.chain.dof(), self.task.dim());
        check_vec("q", q, n)?;
        check_vec(if target { "x_target" } else { "dx" }, v, m)?;
        if ws.j.shape() != (m, n) {
            return Err(OsmcError::dim(
                "resolver workspace J",
                format!("({m}, {n})"),
                format!("{:?}", ws.j.shape()),
            ));
        }
        self.chain.stage_positions(&mut ws.chain, q);
        let rows = self.chain.task_rows(&self.task)?;
        self.chain.staged_task_pose(&ws.chain, &rows, &mut ws.out.x);
        select_task_rows(&rows, ws.chain.jacobian(), &mut ws.j)?;
        let s = sigma_min(&ws.j, &mut ws.gram, &mut ws.eig)?;
        ws.out.sigma_min = s;
        if s.is_nan() || s < self.singular_threshold {
            return Err(OsmcError::Singular {
                what: "J".into(),
                sigma_min: s,
                threshold: self.singular_threshold,
            });
        }
        ws.chol.copy_from(&ws.gram);
        if !cholesky_in_place(&mut ws.chol) {
            return Err(OsmcError::Singular {
                what: "J Jᵀ".into(),
                sigma_min: s,
                threshold: self.singular_threshold,
            });
        }
        if target {
            self.chain.task_error(&rows, v, &ws.out.x, &mut ws.y);
        } else {
            ws.y.copy_from_slice(v);
        }
        cholesky_solve_in_place(&ws.chol, &mut ws.y);
        tr_mat_vec(&ws.j, &ws.y, &mut ws.out.dq);
        Ok(&ws.out)
    }
}

/// Immutable configuration of [`AugmentedResolver`].
#[derive(Debug, Clone, PartialEq)]
pub struct AugmentedResolverConfig {
    /// Task space (m coordinates).
    pub task: Task,
    /// k ≥ 0 of the closed-loop correction Δξ = k (ξ_ref − φ(q)); 0 = open loop (7.4).
    pub xi_gain: f64,
    /// σ_min(J_a) below which a step returns `OsmcError::Singular`.
    pub singular_threshold: f64,
}

impl AugmentedResolverConfig {
    /// Open loop on ξ (the thesis's eq. 7.4) with [`DEFAULT_SINGULAR_THRESHOLD`].
    pub fn open_loop(task: Task) -> Self {
        AugmentedResolverConfig {
            task,
            xi_gain: 0.0,
            singular_threshold: DEFAULT_SINGULAR_THRESHOLD,
        }
    }
}

/// Workspace of [`AugmentedResolver`].
#[derive(Debug, Clone)]
pub struct AugmentedResolverWorkspace<W, R: RobotModel = PlanarChain> {
    state: AugmentedState<W, R>,
    lu: Lu,
    rhs: Vec<f64>,
    out: ResolverOutput,
}

impl<W, R: RobotModel> AugmentedResolverWorkspace<W, R> {
    /// The output of the last step.
    pub fn output(&self) -> &ResolverOutput {
        &self.out
    }
}

/// Δq = J_a⁻¹ [Δx; Δξ] (eq. 7.4).
#[derive(Debug, Clone)]
pub struct AugmentedResolver<C, R: RobotModel = PlanarChain> {
    chain: R,
    coords: C,
    config: AugmentedResolverConfig,
}

impl<C: SelfMotionCoordinates, R: RobotModel> AugmentedResolver<C, R> {
    /// Checks coordinate sizes, k ≥ 0 and the threshold.
    pub fn new(chain: &R, coords: C, config: AugmentedResolverConfig) -> Result<Self> {
        check_coords(chain, &config.task, &coords)?;
        check_threshold(config.singular_threshold)?;
        if !config.xi_gain.is_finite() || config.xi_gain < 0.0 {
            return Err(OsmcError::InvalidParameter {
                what: "xi_gain".into(),
                index: 0,
                value: config.xi_gain,
                reason: "must be finite and >= 0".into(),
            });
        }
        Ok(AugmentedResolver {
            chain: chain.clone(),
            coords,
            config,
        })
    }

    /// The coordinates.
    pub fn coords(&self) -> &C {
        &self.coords
    }

    /// Allocates the workspace.
    pub fn workspace(&self) -> AugmentedResolverWorkspace<C::Workspace, R> {
        let (n, m) = (self.chain.dof(), self.config.task.dim());
        AugmentedResolverWorkspace {
            state: AugmentedState::new(&self.chain, &self.config.task, &self.coords),
            lu: Lu::new(n),
            rhs: vec![0.0; n],
            out: ResolverOutput {
                dq: vec![0.0; n],
                x: vec![0.0; m],
                xi: vec![0.0; n - m],
                sigma_min: 0.0,
            },
        }
    }

    /// Δq = J_a⁻¹ [Δx; k (ξ_ref − φ(q))]. Allocation-free.
    pub fn delta<'w>(
        &self,
        ws: &'w mut AugmentedResolverWorkspace<C::Workspace, R>,
        q: &[f64],
        dx: &[f64],
        xi_ref: &[f64],
    ) -> Result<&'w ResolverOutput> {
        self.step(ws, q, dx, xi_ref, false)
    }

    /// Δq = J_a⁻¹ [x_target − f(q); k (ξ_ref − φ(q))]. Allocation-free.
    pub fn toward<'w>(
        &self,
        ws: &'w mut AugmentedResolverWorkspace<C::Workspace, R>,
        q: &[f64],
        x_target: &[f64],
        xi_ref: &[f64],
    ) -> Result<&'w ResolverOutput> {
        self.step(ws, q, x_target, xi_ref, true)
    }

    fn step<'w>(
        &self,
        ws: &'w mut AugmentedResolverWorkspace<C::Workspace, R>,
        q: &[f64],
        v: &[f64],
        xi_ref: &[f64],
        target: bool,
    ) -> Result<&'w ResolverOutput> {
        let (n, m) = (self.chain.dof(), self.config.task.dim());
        check_vec("q", q, n)?;
        check_vec(if target { "x_target" } else { "dx" }, v, m)?;
        check_vec("xi_ref", xi_ref, n - m)?;
        let thr = self.config.singular_threshold;
        ws.state.check_dims(n, m)?;
        let st = &mut ws.state;
        let rows = self.chain.task_rows(&self.config.task)?;
        st.kinematics(&self.chain, &rows, &self.coords, q, Some(thr))?;
        ws.out.sigma_min = st.sigma_min;
        if !ws.lu.factor(&st.ja) {
            return Err(OsmcError::Singular {
                what: "J_a = [J; N] (LU pivot)".into(),
                sigma_min: st.sigma_min,
                threshold: thr,
            });
        }
        ws.out.x.copy_from_slice(&st.x);
        ws.out.xi.copy_from_slice(&st.xi);
        if target {
            self.chain.task_error(&rows, v, &st.x, &mut ws.rhs[..m]);
        } else {
            ws.rhs[..m].copy_from_slice(v);
        }
        for i in 0..n - m {
            ws.rhs[m + i] = self.config.xi_gain * (xi_ref[i] - st.xi[i]);
        }
        ws.lu.solve(&ws.rhs, &mut ws.out.dq);
        Ok(&ws.out)
    }
}

/// Settings of the damped-Newton inverse kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkConfig {
    /// Iteration cap.
    pub max_iterations: usize,
    /// Converged when the largest residual component is ≤ this.
    pub tolerance: f64,
    /// Levenberg–Marquardt damping λ (> 0 keeps steps bounded near singularities).
    pub damping: f64,
    /// Largest joint step per iteration (rad), ∞-norm.
    pub max_step: f64,
}

impl Default for IkConfig {
    fn default() -> Self {
        IkConfig {
            max_iterations: 500,
            tolerance: 1e-10,
            damping: 1e-3,
            max_step: 0.3,
        }
    }
}

fn check_ik_config(cfg: &IkConfig) -> Result<()> {
    for (what, v) in [
        ("ik tolerance", cfg.tolerance),
        ("ik damping", cfg.damping),
        ("ik max_step", cfg.max_step),
    ] {
        if !v.is_finite() || v <= 0.0 {
            return Err(OsmcError::InvalidParameter {
                what: what.into(),
                index: 0,
                value: v,
                reason: "must be finite and > 0".into(),
            });
        }
    }
    if cfg.max_iterations == 0 {
        return Err(OsmcError::InvalidParameter {
            what: "ik max_iterations".into(),
            index: 0,
            value: 0.0,
            reason: "must be >= 1".into(),
        });
    }
    Ok(())
}

/// Damped Newton on a residual e(q) = target − value(q) with Jacobian E(q) (k × n).
fn damped_newton(
    q0: &[f64],
    k: usize,
    cfg: &IkConfig,
    mut eval: impl FnMut(&[f64], &mut [f64], &mut DMatrix<f64>) -> Result<()>,
) -> Result<Vec<f64>> {
    check_ik_config(cfg)?;
    let n = q0.len();
    let mut q = q0.to_vec();
    let mut e = vec![0.0; k];
    let mut jac = DMatrix::zeros(k, n);
    let mut residual = f64::INFINITY;
    for _ in 0..cfg.max_iterations {
        eval(&q, &mut e, &mut jac)?;
        residual = e.iter().fold(0.0, |a: f64, v| a.max(v.abs()));
        if residual <= cfg.tolerance {
            return Ok(q);
        }
        let mut a = &jac * jac.transpose();
        for i in 0..k {
            a[(i, i)] += cfg.damping * cfg.damping;
        }
        let Some(chol) = a.cholesky() else {
            break;
        };
        let y = chol.solve(&DVector::from_column_slice(&e));
        let dq = jac.transpose() * y;
        let big = dq.amax();
        let scale = if big > cfg.max_step {
            cfg.max_step / big
        } else {
            1.0
        };
        for i in 0..n {
            q[i] += scale * dq[i];
        }
    }
    eval(&q, &mut e, &mut jac)?;
    let last = e.iter().fold(0.0, |a: f64, v| a.max(v.abs()));
    if last <= cfg.tolerance {
        return Ok(q);
    }
    Err(OsmcError::NotConverged {
        what: "inverse kinematics".into(),
        iterations: cfg.max_iterations,
        residual: last.min(residual),
        tolerance: cfg.tolerance,
    })
}

/// Solves f(q) = x₀ (m) from `q0` (n); returns q. Errors: `NotConverged` with the residual
/// reached, wrong sizes, bad settings.
pub fn solve_task_ik<R: RobotModel>(
    chain: &R,
    task: &Task,
    q0: &[f64],
    x0: &[f64],
    cfg: &IkConfig,
) -> Result<Vec<f64>> {
    let (n, m) = (chain.dof(), task.dim());
    check_vec("q0", q0, n)?;
    check_vec("x0", x0, m)?;
    let rows = chain.task_rows(task)?;
    let mut ws = chain.workspace();
    let mut x = vec![0.0; m];
    damped_newton(q0, m, cfg, |q, e, jac| {
        check_vec("q (ik iterate)", q, n)?;
        chain.stage_positions(&mut ws, q);
        chain.staged_task_pose(&ws, &rows, &mut x);
        select_task_rows(&rows, ws.jacobian(), jac)?;
        chain.task_error(&rows, x0, &x, e);
        Ok(())
    })
}

/// Solves f(q) = x₀ (m) and φ(q) = ξ₀ (r) from `q0` (n): the configuration "x₀ reached
/// with a given ξ". Same errors as [`solve_task_ik`].
pub fn solve_augmented_ik<C: SelfMotionCoordinates, R: RobotModel>(
    chain: &R,
    task: &Task,
    coords: &C,
    q0: &[f64],
    x0: &[f64],
    xi0: &[f64],
    cfg: &IkConfig,
) -> Result<Vec<f64>> {
    check_coords(chain, task, coords)?;
    let (n, m) = (chain.dof(), task.dim());
    check_vec("q0", q0, n)?;
    check_vec("x0", x0, m)?;
    check_vec("xi0", xi0, n - m)?;
    let rows = chain.task_rows(task)?;
    let mut st = AugmentedState::new(chain, task, coords);
    damped_newton(q0, n, cfg, |q, e, jac| {
        check_vec("q (ik iterate)", q, n)?;
        st.kinematics(chain, &rows, coords, q, None)?;
        chain.task_error(&rows, x0, &st.x, &mut e[..m]);
        for i in 0..n - m {
            e[m + i] = xi0[i] - st.xi[i];
        }
        jac.copy_from(&st.ja);
        Ok(())
    })
}
