//! The augmented coordinates x_a = f_a(q) = [f(q); φ(q)] (thesis eq. 4.25), their
//! Jacobian J_a = [J; N] (4.26), its smallest singular value, and the inverse augmented
//! mass Λ_a = M_a⁻¹ = J_a M⁻¹ J_aᵀ (4.28), shared by the augmented, feed-forward,
//! kinematic controllers and the resolvers. Everything lives in preallocated buffers.

use crate::coords::SelfMotionCoordinates;
use crate::error::{OsmcError, Result};
use crate::linalg::dense::{mul, symmetrize};
use crate::linalg::singular::sigma_min;
use crate::linalg::symmetric_eigen::SymmetricEigen;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::planar::kinematics::select_task_rows;
use crate::robot::{RobotData, RobotModel, TaskRows, TaskSpace};
use crate::task::Task;
use nalgebra::DMatrix;

/// Default threshold on the smallest singular value of J_a (or J) below which a
/// controller that must invert it refuses with `OsmcError::Singular`: the edge of a
/// coordinate chart. Configurable per controller.
pub const DEFAULT_SINGULAR_THRESHOLD: f64 = 1e-6;

/// Checks that a configured singularity threshold is finite and ≥ 0.
pub(crate) fn check_threshold(t: f64) -> Result<()> {
    if !t.is_finite() {
        return Err(OsmcError::NonFinite {
            what: "singular_threshold".into(),
            index: 0,
            value: t,
        });
    }
    if t < 0.0 {
        return Err(OsmcError::InvalidParameter {
            what: "singular_threshold".into(),
            index: 0,
            value: t,
            reason: "must be >= 0".into(),
        });
    }
    Ok(())
}

/// Checks that `coords` maps the chain's n joints to r = n − m coordinates.
pub(crate) fn check_coords<C: SelfMotionCoordinates, R: RobotModel>(
    chain: &R,
    task: &Task,
    coords: &C,
) -> Result<()> {
    let n = chain.dof();
    if coords.input_dim() != n {
        return Err(OsmcError::dim(
            "coordinates input size (n)",
            n,
            coords.input_dim(),
        ));
    }
    if task.dim() >= n {
        return Err(OsmcError::dim(
            "task dimension m (must be < n for a redundant arm)",
            format!("< {n}"),
            task.dim(),
        ));
    }
    chain.task_rows(task)?;
    let r = n - task.dim();
    if coords.output_dim() != r {
        return Err(OsmcError::dim(
            "coordinates output size (r = n - m)",
            r,
            coords.output_dim(),
        ));
    }
    Ok(())
}

/// Buffers and results for x_a, J_a and Λ_a at one configuration.
#[derive(Debug, Clone)]
pub(crate) struct AugmentedState<W, R: RobotModel> {
    pub chain: R::Workspace,
    pub coords: W,
    pub m: usize,
    pub x: Vec<f64>,
    pub xi: Vec<f64>,
    pub j: DMatrix<f64>,
    pub n_mat: DMatrix<f64>,
    /// Ṅ(q, q̇) (r × n), filled by [`Self::kinematics_with_rate`] only.
    pub n_dot: DMatrix<f64>,
    pub ja: DMatrix<f64>,
    pub gram: DMatrix<f64>,
    pub eig: SymmetricEigen,
    pub sigma_min: f64,
    pub chol: DMatrix<f64>,
    /// M⁻¹ J_aᵀ (n × n).
    pub minv_jat: DMatrix<f64>,
    /// Λ_a = J_a M⁻¹ J_aᵀ (n × n).
    pub lambda: DMatrix<f64>,
    pub col: Vec<f64>,
}

impl<W, R: RobotModel> AugmentedState<W, R> {
    pub fn new<C: SelfMotionCoordinates<Workspace = W>>(
        chain: &R,
        task: &Task,
        coords: &C,
    ) -> Self {
        let n = chain.dof();
        let m = task.dim();
        let r = n.saturating_sub(m);
        AugmentedState {
            chain: chain.workspace(),
            coords: coords.workspace(),
            m,
            x: vec![0.0; m],
            xi: vec![0.0; r],
            j: DMatrix::zeros(m, n),
            n_mat: DMatrix::zeros(r, n),
            n_dot: DMatrix::zeros(r, n),
            ja: DMatrix::zeros(n, n),
            gram: DMatrix::zeros(n, n),
            eig: SymmetricEigen::new(n),
            sigma_min: 0.0,
            chol: DMatrix::zeros(n, n),
            minv_jat: DMatrix::zeros(n, n),
            lambda: DMatrix::zeros(n, n),
            col: vec![0.0; n],
        }
    }

    /// Refuses a workspace made for another chain size or task dimension (a workspace of
    /// one controller passed to another of the same type).
    pub fn check_dims(&self, n: usize, m: usize) -> Result<()> {
        if self.ja.ncols() != n || self.m != m {
            return Err(OsmcError::dim(
                "controller workspace (n, m)",
                format!("({n}, {m})"),
                format!("({}, {})", self.ja.ncols(), self.m),
            ));
        }
        Ok(())
    }

    /// x = f(q), J, ξ = φ(q), N, J_a and σ_min(J_a); with `threshold`, refuses
    /// σ_min < threshold. Leaves the chain positions of q in the chain workspace.
    /// `q` must already be validated.
    pub fn kinematics<C: SelfMotionCoordinates<Workspace = W>>(
        &mut self,
        chain: &R,
        task: &TaskRows,
        coords: &C,
        q: &[f64],
        threshold: Option<f64>,
    ) -> Result<()> {
        self.kinematics_impl(chain, task, coords, q, None, threshold)
    }

    /// [`Self::kinematics`], and Ṅ(q, q̇) into `n_dot` in the same coordinate evaluation
    /// (one sweep of a network). `qd` must already be validated.
    pub fn kinematics_with_rate<C: SelfMotionCoordinates<Workspace = W>>(
        &mut self,
        chain: &R,
        task: &TaskRows,
        coords: &C,
        (q, qd): (&[f64], &[f64]),
        threshold: Option<f64>,
    ) -> Result<()> {
        self.kinematics_impl(chain, task, coords, q, Some(qd), threshold)
    }

    fn kinematics_impl<C: SelfMotionCoordinates<Workspace = W>>(
        &mut self,
        chain: &R,
        task: &TaskRows,
        coords: &C,
        q: &[f64],
        qd: Option<&[f64]>,
        threshold: Option<f64>,
    ) -> Result<()> {
        chain.stage_positions(&mut self.chain, q);
        chain.staged_task_pose(&self.chain, task, &mut self.x);
        select_task_rows(task, self.chain.jacobian(), &mut self.j)?;
        match qd {
            None => {
                coords.value_and_jacobian(&mut self.coords, q, &mut self.xi, &mut self.n_mat)?
            }
            Some(qd) => coords.value_jacobian_and_rate(
                &mut self.coords,
                q,
                qd,
                &mut self.xi,
                &mut self.n_mat,
                &mut self.n_dot,
            )?,
        }
        let (m, n) = (self.m, self.ja.ncols());
        for c in 0..n {
            for i in 0..m {
                self.ja[(i, c)] = self.j[(i, c)];
            }
            for i in m..n {
                self.ja[(i, c)] = self.n_mat[(i - m, c)];
            }
        }
        crate::error::check_finite("N", self.n_mat.as_slice())?;
        self.sigma_min = sigma_min(&self.ja, &mut self.gram, &mut self.eig)?;
        if let Some(t) = threshold
            && (self.sigma_min.is_nan() || self.sigma_min < t)
        {
            return Err(OsmcError::Singular {
                what: "J_a = [J; N]".into(),
                sigma_min: self.sigma_min,
                threshold: t,
            });
        }
        Ok(())
    }

    /// M (in the chain workspace), its Cholesky factor, M⁻¹J_aᵀ and Λ_a, after
    /// [`Self::kinematics`].
    pub fn inverse_mass(&mut self, chain: &R) -> Result<()> {
        chain.stage_mass(&mut self.chain);
        self.chol.copy_from(self.chain.mass());
        if !cholesky_in_place(&mut self.chol) {
            return Err(OsmcError::NotPositiveDefinite {
                what: "mass matrix".into(),
            });
        }
        let n = self.ja.ncols();
        for i in 0..n {
            for k in 0..n {
                self.col[k] = self.ja[(i, k)];
            }
            cholesky_solve_in_place(&self.chol, &mut self.col);
            for k in 0..n {
                self.minv_jat[(k, i)] = self.col[k];
            }
        }
        mul(&self.ja, &self.minv_jat, &mut self.lambda);
        symmetrize(&mut self.lambda);
        Ok(())
    }

    /// J̇(q, q̇) (full) and C(q, q̇) into the chain workspace, after
    /// [`Self::kinematics`]. `qd` validated.
    pub fn velocity_terms(&mut self, chain: &R, qd: &[f64]) {
        chain.stage_velocities(&mut self.chain, qd);
        chain.stage_coriolis(&mut self.chain);
    }

    /// The task-acceleration decomposition of eq. 6.5 for f_a = [f; η], after
    /// [`Self::inverse_mass`]: ẍ_err = Λ_a[x, ξ] η, ẍ_curv = J̇ q̇, ẍ_CC = J M⁻¹ C q̇.
    /// Computes [`Self::velocity_terms`] first. `qd` validated.
    pub fn decomposition(
        &mut self,
        chain: &R,
        task: &TaskRows,
        qd: &[f64],
        f_a: &[f64],
        xdd_err: &mut [f64],
        xdd_curv: &mut [f64],
        xdd_cc: &mut [f64],
    ) {
        self.velocity_terms(chain, qd);
        self.decomposition_terms(task, qd, f_a, xdd_err, xdd_curv, xdd_cc);
    }

    /// [`Self::decomposition`] with the velocity terms already computed.
    pub fn decomposition_terms(
        &mut self,
        task: &TaskRows,
        qd: &[f64],
        f_a: &[f64],
        xdd_err: &mut [f64],
        xdd_curv: &mut [f64],
        xdd_cc: &mut [f64],
    ) {
        let (m, n) = (self.m, self.ja.ncols());
        for i in 0..m {
            let mut s = 0.0;
            for j in m..n {
                s += self.lambda[(i, j)] * f_a[j];
            }
            xdd_err[i] = s;
        }
        for (i, o) in xdd_curv.iter_mut().enumerate() {
            let r = task.pose_row(i);
            let mut s = 0.0;
            for k in 0..n {
                s += self.chain.jacobian_dot()[(r, k)] * qd[k];
            }
            *o = s;
        }
        crate::linalg::dense::mat_vec(self.chain.coriolis(), qd, &mut self.col);
        cholesky_solve_in_place(&self.chol, &mut self.col);
        crate::linalg::dense::mat_vec(&self.j, &self.col, xdd_cc);
    }
}
