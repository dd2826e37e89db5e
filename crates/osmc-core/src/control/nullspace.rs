//! The state-of-the-art baseline (thesis eq. 3.33): task impedance (3.31) plus a joint
//! impedance projected into the null space with the dynamically consistent projector,
//!
//! τ = Jᵀ f + P τ₀ + g,  τ₀ = −K₀ (q − q_d) − D₀ q̇,
//! P = I − Jᵀ J^{M#ᵀ},  J^{M#} = M⁻¹ Jᵀ (J M⁻¹ Jᵀ)⁻¹  (so J^{M#ᵀ} = M_x J M⁻¹).
//!
//! P is statically consistent, J^{M#ᵀ} P = 0 (3.21), and dynamically consistent,
//! J M⁻¹ P = 0 (3.22): the projected torque produces no task acceleration.

use crate::chain::PlanarChain;
use crate::control::gains::{JointImpedance, check_gain_dim};
use crate::control::impedance::{
    TaskImpedanceConfig, TaskImpedanceOutput, TaskImpedanceWorkspace, task_impedance_step,
};
use crate::error::{Result, check_vec};
use nalgebra::DMatrix;

/// Immutable configuration of [`NullspaceImpedance`].
#[derive(Debug, Clone, PartialEq)]
pub struct NullspaceImpedanceConfig {
    /// The task impedance part.
    pub task: TaskImpedanceConfig,
    /// K₀, D₀ of the joint impedance (n entries each).
    pub joint: JointImpedance,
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
}

/// Preallocated workspace of [`NullspaceImpedance`].
#[derive(Debug, Clone)]
pub struct NullspaceImpedanceWorkspace {
    task: TaskImpedanceWorkspace,
    jsharp_t: DMatrix<f64>,
    projector: DMatrix<f64>,
    out: NullspaceImpedanceOutput,
}

impl NullspaceImpedanceWorkspace {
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
    pub fn task_workspace(&self) -> &TaskImpedanceWorkspace {
        &self.task
    }
}

/// The null-space projection baseline (3.33).
#[derive(Debug, Clone)]
pub struct NullspaceImpedance {
    chain: PlanarChain,
    config: NullspaceImpedanceConfig,
}

impl NullspaceImpedance {
    /// Checks gain sizes (task: m, joint: n).
    pub fn new(chain: &PlanarChain, config: NullspaceImpedanceConfig) -> Result<Self> {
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
    pub fn workspace(&self) -> NullspaceImpedanceWorkspace {
        let (n, m) = (self.chain.dof(), self.config.task.task.dim());
        let task = TaskImpedanceWorkspace::new(&self.chain, m);
        NullspaceImpedanceWorkspace {
            out: NullspaceImpedanceOutput {
                task: task.out.clone(),
                tau: vec![0.0; n],
                tau0: vec![0.0; n],
                tau_null: vec![0.0; n],
            },
            task,
            jsharp_t: DMatrix::zeros(m, n),
            projector: DMatrix::zeros(n, n),
        }
    }

    /// One step for (q, q̇), the task set point x_d, ẋ_d (m) and the joint set point
    /// q_d (n). Allocation-free.
    pub fn torque<'w>(
        &self,
        ws: &'w mut NullspaceImpedanceWorkspace,
        q: &[f64],
        qd: &[f64],
        x_d: &[f64],
        xd_d: &[f64],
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
            xd_d,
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
        crate::control::dense::mat_vec(&ws.projector, &out.tau0, &mut out.tau_null);
        out.task.copy_from(&t.out);
        for i in 0..n {
            out.tau[i] = t.out.tau[i] + out.tau_null[i];
        }
        Ok(&ws.out)
    }
}
