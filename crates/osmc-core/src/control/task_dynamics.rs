//! The task-space quantities the practitioners' controllers share, in preallocated buffers:
//! x = f(q), J, σ_min(J), M and its Cholesky factor, M⁻¹Jᵀ, Λ⁻¹ = J M⁻¹ Jᵀ and the task
//! mass M_x = (J M⁻¹ Jᵀ)⁻¹ (Khatib's Λ), C q̇, J̇ q̇, g; the operational-space velocity
//! compensation μ = M_x (J M⁻¹ C q̇ − J̇ q̇) (Khatib 1987, eq. 51), the dynamically consistent
//! projection P τ₀ = τ₀ − Jᵀ M_x J M⁻¹ τ₀ (thesis eq. 3.21–3.22) and the joint-posture
//! reference of a null-space PD.

use crate::control::controller::Setpoint;
use crate::error::{OsmcError, Result};
use crate::linalg::dense::{mat_vec, mul, symmetrize, tr_mat_vec};
use crate::linalg::singular::sigma_min;
use crate::linalg::symmetric_eigen::SymmetricEigen;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::planar::kinematics::select_task_rows;
use crate::robot::{RobotData, RobotModel, TaskRows};
use nalgebra::DMatrix;

/// Buffers of the task-space quantities at one state.
#[derive(Debug, Clone)]
pub(crate) struct TaskDynamics<R: RobotModel> {
    pub chain: R::Workspace,
    pub x: Vec<f64>,
    pub x_error: Vec<f64>,
    pub x_dot: Vec<f64>,
    pub j: DMatrix<f64>,
    gram: DMatrix<f64>,
    eig: SymmetricEigen,
    pub sigma_min: f64,
    chol: DMatrix<f64>,
    /// M⁻¹ Jᵀ (n × m).
    minv_jt: DMatrix<f64>,
    /// Λ⁻¹ = J M⁻¹ Jᵀ (m × m) and its Cholesky factor.
    pub lambda_inv: DMatrix<f64>,
    lchol: DMatrix<f64>,
    /// M_x = (J M⁻¹ Jᵀ)⁻¹ (m × m).
    pub mx: DMatrix<f64>,
    /// C q̇ (n), J̇ q̇ (m), J M⁻¹ C q̇ (m).
    pub c_qd: Vec<f64>,
    pub jdot_qd: Vec<f64>,
    pub j_minv_cqd: Vec<f64>,
    col: Vec<f64>,
    colm: Vec<f64>,
}

impl<R: RobotModel> TaskDynamics<R> {
    pub fn new(chain: &R, m: usize) -> Self {
        let n = chain.dof();
        TaskDynamics {
            chain: chain.workspace(),
            x: vec![0.0; m],
            x_error: vec![0.0; m],
            x_dot: vec![0.0; m],
            j: DMatrix::zeros(m, n),
            gram: DMatrix::zeros(m, m),
            eig: SymmetricEigen::new(m),
            sigma_min: 0.0,
            chol: DMatrix::zeros(n, n),
            minv_jt: DMatrix::zeros(n, m),
            lambda_inv: DMatrix::zeros(m, m),
            lchol: DMatrix::zeros(m, m),
            mx: DMatrix::zeros(m, m),
            c_qd: vec![0.0; n],
            jdot_qd: vec![0.0; m],
            j_minv_cqd: vec![0.0; m],
            col: vec![0.0; n],
            colm: vec![0.0; m],
        }
    }

    /// x, J, σ_min(J) (refused below `threshold`), e = x ⊖ x_d, ẋ = J q̇; M, its factor,
    /// M⁻¹Jᵀ, Λ⁻¹ and M_x; C q̇, J̇ q̇, J M⁻¹ C q̇; g. `q`, `qd` validated by the caller.
    pub fn update(
        &mut self,
        chain: &R,
        rows: &TaskRows,
        (q, qd): (&[f64], &[f64]),
        x_d: &[f64],
        threshold: f64,
    ) -> Result<()> {
        let (n, m) = (chain.dof(), self.x.len());
        chain.stage_positions(&mut self.chain, q);
        chain.staged_task_pose(&self.chain, rows, &mut self.x);
        select_task_rows(rows, self.chain.jacobian(), &mut self.j)?;
        self.sigma_min = sigma_min(&self.j, &mut self.gram, &mut self.eig)?;
        if self.sigma_min.is_nan() || self.sigma_min < threshold {
            return Err(OsmcError::Singular {
                what: "J".into(),
                sigma_min: self.sigma_min,
                threshold,
            });
        }
        chain.task_error(rows, &self.x, x_d, &mut self.x_error);
        mat_vec(&self.j, qd, &mut self.x_dot);
        chain.stage_mass(&mut self.chain);
        self.chol.copy_from(self.chain.mass());
        if !cholesky_in_place(&mut self.chol) {
            return Err(OsmcError::NotPositiveDefinite {
                what: "mass matrix".into(),
            });
        }
        for i in 0..m {
            for k in 0..n {
                self.col[k] = self.j[(i, k)];
            }
            cholesky_solve_in_place(&self.chol, &mut self.col);
            for k in 0..n {
                self.minv_jt[(k, i)] = self.col[k];
            }
        }
        mul(&self.j, &self.minv_jt, &mut self.lambda_inv);
        symmetrize(&mut self.lambda_inv);
        self.lchol.copy_from(&self.lambda_inv);
        if !cholesky_in_place(&mut self.lchol) {
            return Err(OsmcError::Singular {
                what: "J M⁻¹ Jᵀ".into(),
                sigma_min: self.sigma_min,
                threshold,
            });
        }
        for c in 0..m {
            self.colm.fill(0.0);
            self.colm[c] = 1.0;
            cholesky_solve_in_place(&self.lchol, &mut self.colm);
            for i in 0..m {
                self.mx[(i, c)] = self.colm[i];
            }
        }
        symmetrize(&mut self.mx);
        chain.stage_velocities(&mut self.chain, qd);
        chain.stage_coriolis(&mut self.chain);
        mat_vec(self.chain.coriolis(), qd, &mut self.c_qd);
        for (i, o) in self.jdot_qd.iter_mut().enumerate() {
            let r = rows.rows()[i];
            let mut s = 0.0;
            for k in 0..n {
                s += self.chain.jacobian_dot()[(r, k)] * qd[k];
            }
            *o = s;
        }
        self.col.copy_from_slice(&self.c_qd);
        cholesky_solve_in_place(&self.chol, &mut self.col);
        mat_vec(&self.j, &self.col, &mut self.j_minv_cqd);
        chain.stage_gravity(&mut self.chain);
        Ok(())
    }

    /// P τ₀ = τ₀ − Jᵀ M_x J M⁻¹ τ₀ into `out` (n), the dynamically consistent projection.
    pub fn project_dynamically_consistent(&mut self, tau0: &[f64], out: &mut [f64]) {
        self.col.copy_from_slice(tau0);
        cholesky_solve_in_place(&self.chol, &mut self.col);
        let m = self.colm.len();
        let mut a = [0.0; crate::task::MAX_TASK_DIM];
        mat_vec(&self.j, &self.col, &mut a[..m]);
        mat_vec(&self.mx, &a[..m], &mut self.colm);
        tr_mat_vec(&self.j, &self.colm, out);
        for (o, &t) in out.iter_mut().zip(tau0) {
            *o = t - *o;
        }
    }

    /// M v into `out` (n).
    pub fn mass_times(&self, v: &[f64], out: &mut [f64]) {
        mat_vec(self.chain.mass(), v, out);
    }

    /// g (n), after [`Self::update`].
    pub fn gravity(&self) -> &[f64] {
        self.chain.gravity().as_slice()
    }
}

/// The joint-posture reference of a null-space PD: the joints the set point drives after
/// its task part (the coordinates' joint subset, else every joint) take their set points;
/// every other joint keeps the configuration of the first step (franka_ros's
/// `q_d_nullspace_` and robosuite's `initial_joint`, both the state when the controller
/// starts).
#[derive(Debug, Clone)]
pub(crate) struct Posture {
    pub joints: Vec<usize>,
    pub q_ref: Vec<f64>,
    started: bool,
}

impl Posture {
    pub fn new(n: usize, joints: Vec<usize>) -> Result<Self> {
        for (i, &j) in joints.iter().enumerate() {
            if j >= n || joints[..i].contains(&j) {
                return Err(OsmcError::InvalidParameter {
                    what: "null-space posture joints".into(),
                    index: i,
                    value: j as f64,
                    reason: format!("must be distinct joint indices < n = {n}"),
                });
            }
        }
        Ok(Posture {
            joints,
            q_ref: vec![0.0; n],
            started: false,
        })
    }

    /// q_d of this step into `q_ref`; the set point's entries after the first `m`.
    pub fn update(&mut self, q: &[f64], sp: &Setpoint<'_>, m: usize) {
        if !self.started {
            self.q_ref.copy_from_slice(q);
            self.started = true;
        }
        for (i, &j) in self.joints.iter().enumerate() {
            self.q_ref[j] = sp.pos[m + i];
        }
    }
}

/// The joint gains of a practitioners' null-space PD from a spec laid out as
/// [task (m); posture joints (k)]: K₀ⱼ for the listed joints from the entries after m, the
/// smallest of them for the others, D₀ⱼ = 2 ζⱼ √K₀ⱼ (a unit-inertia design, as both
/// franka_ros and robosuite write it). Returns (K₀, D₀).
pub(crate) fn posture_gains(
    n: usize,
    m: usize,
    joints: &[usize],
    k: &[f64],
    z: &[f64],
) -> Result<(Vec<f64>, Vec<f64>)> {
    if k.len() < m + joints.len() || z.len() < m + joints.len() {
        return Err(OsmcError::dim(
            "null-space posture gains (task, then one per posture joint)",
            m + joints.len(),
            format!("{} stiffnesses, {} ratios", k.len(), z.len()),
        ));
    }
    let (kj, zj) = (&k[m..m + joints.len()], &z[m..m + joints.len()]);
    let k_min = kj.iter().copied().fold(f64::INFINITY, f64::min);
    let z_min = zj.iter().copied().fold(f64::INFINITY, f64::min);
    let (mut k0, mut z0) = (vec![k_min; n], vec![z_min; n]);
    for (i, &j) in joints.iter().enumerate() {
        k0[j] = kj[i];
        z0[j] = zj[i];
    }
    crate::control::gains::Gains::new(&k0, &z0)?;
    let d0 = k0
        .iter()
        .zip(&z0)
        .map(|(k, z)| 2.0 * z * k.sqrt())
        .collect();
    Ok((k0, d0))
}

/// The task index of the first of three consecutive orientation rows (a spatial pose's
/// rx, ry, rz at pose rows 3–5), when the task controls the whole orientation.
pub(crate) fn rotation_rows<R: RobotModel>(chain: &R, rows: &TaskRows) -> Option<usize> {
    if chain.pose_dim() != 6 {
        return None;
    }
    rows.rows().windows(3).position(|w| w == [3, 4, 5])
}

/// Rescales the rotation-vector part v = log(R R_dᵀ) of a task error (three entries from
/// `start`) by `scale(θ)`, θ = ‖v‖: how a controller that writes its orientation error
/// through quaternions or rotation-matrix columns sees the same rotation.
pub(crate) fn rescale_rotation_error(e: &mut [f64], start: usize, scale: impl Fn(f64) -> f64) {
    let v = &mut e[start..start + 3];
    let theta = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let s = scale(theta);
    for x in v {
        *x *= s;
    }
}

/// The operational-space velocity compensation μ = M_x (J M⁻¹ C q̇ − J̇ q̇) (Khatib 1987) for a
/// controller that does not otherwise form M_x, in its own buffers: with Jᵀ μ added to its
/// torque the task acceleration loses the self-motion's velocity terms.
#[derive(Debug, Clone)]
pub(crate) struct VelocityCompensation {
    chol: DMatrix<f64>,
    lambda: DMatrix<f64>,
    minv_jt: DMatrix<f64>,
    col: Vec<f64>,
    acc: Vec<f64>,
    /// μ of the last call (m).
    pub mu: Vec<f64>,
    /// Jᵀ μ of the last call (n).
    pub torque: Vec<f64>,
}

impl VelocityCompensation {
    pub fn new(n: usize, m: usize) -> Self {
        VelocityCompensation {
            chol: DMatrix::zeros(n, n),
            lambda: DMatrix::zeros(m, m),
            minv_jt: DMatrix::zeros(n, m),
            col: vec![0.0; n],
            acc: vec![0.0; m],
            mu: vec![0.0; m],
            torque: vec![0.0; n],
        }
    }

    /// μ and Jᵀ μ at the state whose positions are staged in `ws` (J the task rows, m × n):
    /// stages M, q̇'s velocities and C itself. `qd` validated by the caller.
    pub fn update<R: RobotModel>(
        &mut self,
        chain: &R,
        ws: &mut R::Workspace,
        rows: &TaskRows,
        j: &DMatrix<f64>,
        qd: &[f64],
    ) -> Result<()> {
        let (n, m) = (chain.dof(), self.mu.len());
        chain.stage_mass(ws);
        self.chol.copy_from(ws.mass());
        if !cholesky_in_place(&mut self.chol) {
            return Err(OsmcError::NotPositiveDefinite {
                what: "mass matrix".into(),
            });
        }
        for i in 0..m {
            for k in 0..n {
                self.col[k] = j[(i, k)];
            }
            cholesky_solve_in_place(&self.chol, &mut self.col);
            for k in 0..n {
                self.minv_jt[(k, i)] = self.col[k];
            }
        }
        mul(j, &self.minv_jt, &mut self.lambda);
        symmetrize(&mut self.lambda);
        if !cholesky_in_place(&mut self.lambda) {
            return Err(OsmcError::NotPositiveDefinite {
                what: "J M⁻¹ Jᵀ".into(),
            });
        }
        chain.stage_velocities(ws, qd);
        chain.stage_coriolis(ws);
        mat_vec(ws.coriolis(), qd, &mut self.col);
        cholesky_solve_in_place(&self.chol, &mut self.col);
        mat_vec(j, &self.col, &mut self.acc);
        for (i, &r) in rows.rows().iter().enumerate() {
            for k in 0..n {
                self.acc[i] -= ws.jacobian_dot()[(r, k)] * qd[k];
            }
        }
        // μ = (J M⁻¹ Jᵀ)⁻¹ acc by the factor of J M⁻¹ Jᵀ.
        self.mu.copy_from_slice(&self.acc);
        cholesky_solve_in_place(&self.lambda, &mut self.mu);
        tr_mat_vec(j, &self.mu, &mut self.torque);
        Ok(())
    }
}

/// Validates a practitioners' controller's configuration — the task (m < n, on this robot), task
/// gains K, ζ (m each), joint gains K₀, D₀ (n each), the singularity threshold — and returns the
/// task damping 2 ζ √K per axis (a unit-mass design, as franka_ros and robosuite write it).
pub(crate) fn check_posture_controller<R: RobotModel>(
    chain: &R,
    task: &crate::task::Task,
    (k, zeta): (&[f64], &[f64]),
    (k0, d0): (&[f64], &[f64]),
    singular_threshold: f64,
) -> Result<Vec<f64>> {
    let (n, m) = (chain.dof(), task.dim());
    chain.task_rows(task)?;
    if m >= n {
        return Err(OsmcError::dim("task dimension m", format!("< {n}"), m));
    }
    crate::control::gains::Gains::new(k, zeta)?;
    crate::control::gains::check_gain_dim("task gains", k.len(), m)?;
    crate::control::gains::JointImpedance::new(k0, d0)?;
    crate::control::gains::check_gain_dim("joint gains", k0.len(), n)?;
    crate::control::augmented_state::check_threshold(singular_threshold)?;
    Ok(k.iter()
        .zip(zeta)
        .map(|(k, z)| 2.0 * z * k.sqrt())
        .collect())
}
