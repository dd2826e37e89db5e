//! Forward kinematics f(q) = (x, y, φ), joint positions, the tip Jacobian J(q) and its
//! time derivative J̇(q, q̇) of a planar chain (thesis appendix B, eq. B.1–B.3).
//!
//! Everything is analytic. With θᵢ = Σ_{k≤i} q_k and dᵢ = pᵢ − p_{i−1} = lᵢ(cos θᵢ, sin θᵢ):
//!
//! * tip p_n = p₀ + Σ dᵢ, φ = θ_n (+ the placement's constant offsets, see [`crate::planar::chain::Placement`]);
//! * with axis signs s_j = ±1 every column j below is multiplied by s_j;
//! * column j of J: ∂p_n/∂q_j = ẑ × (p_n − p_{j−1}) = (−(y_n − y_{j−1}), x_n − x_{j−1}),
//!   ∂φ/∂q_j = 1;
//! * column j of J̇: ẑ × (ṗ_n − ṗ_{j−1}), with ṗ_k = Σ_{i≤k} ωᵢ ẑ × dᵢ, ωᵢ = θ̇ᵢ; the φ row is 0;
//! * J̇q̇ of the tip = −Σ ωᵢ² dᵢ (the centripetal acceleration at q̈ = 0), 0 for φ.

use crate::error::{OsmcError, Result, check_vec};
use crate::planar::chain::{PlanarChain, Workspace};
use crate::robot::{RobotModel, TaskSpace};
use crate::task::Task;
use nalgebra::DMatrix;

/// Fills θ, joint positions and centres of mass for `q` (unchecked; callers validate).
pub(crate) fn update_positions(chain: &PlanarChain, ws: &mut Workspace, q: &[f64]) {
    let pl = chain.placement();
    let mut theta = 0.0;
    let mut p = pl.base;
    ws.p[0] = p;
    for (i, link) in chain.links().iter().enumerate() {
        theta += pl.signs[i] * q[i] + pl.offsets[i];
        let (s, c) = theta.sin_cos();
        ws.theta[i] = theta;
        ws.c[i] = [
            p[0] + c * link.com[0] - s * link.com[1],
            p[1] + s * link.com[0] + c * link.com[1],
        ];
        p = [p[0] + link.length * c, p[1] + link.length * s];
        ws.p[i + 1] = p;
    }
}

/// Fills ω, joint-origin and centre-of-mass velocities for `qd` (after [`update_positions`]).
pub(crate) fn update_velocities(chain: &PlanarChain, ws: &mut Workspace, qd: &[f64]) {
    let signs = &chain.placement().signs;
    let mut omega = 0.0;
    let mut v = [0.0, 0.0];
    ws.pd[0] = v;
    for i in 0..ws.n {
        omega += signs[i] * qd[i];
        ws.omega[i] = omega;
        let base = ws.p[i];
        let rc = [ws.c[i][0] - base[0], ws.c[i][1] - base[1]];
        ws.cd[i] = [v[0] - omega * rc[1], v[1] + omega * rc[0]];
        let d = [ws.p[i + 1][0] - base[0], ws.p[i + 1][1] - base[1]];
        v = [v[0] - omega * d[1], v[1] + omega * d[0]];
        ws.pd[i + 1] = v;
    }
}

/// f(q) = (x, y, φ) of the tip (eq. B.3). Also fills the joint positions in `ws`.
pub fn forward_kinematics(chain: &PlanarChain, ws: &mut Workspace, q: &[f64]) -> Result<[f64; 3]> {
    ws.check(chain)?;
    check_vec("q", q, chain.dof())?;
    update_positions(chain, ws, q);
    Ok(tip_pose(chain, ws))
}

pub(crate) fn tip_pose(chain: &PlanarChain, ws: &Workspace) -> [f64; 3] {
    let tip = ws.p[ws.n];
    [
        tip[0],
        tip[1],
        ws.theta[ws.n - 1] + chain.placement().phi_offset,
    ]
}

/// Positions of the base, every joint and the tip: n + 1 points (x, y).
pub fn joint_positions<'w>(
    chain: &PlanarChain,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w [[f64; 2]]> {
    forward_kinematics(chain, ws, q)?;
    Ok(&ws.p)
}

/// The full 3 × n tip Jacobian (rows x, y, φ), stored in `ws.jacobian`.
pub fn jacobian<'w>(
    chain: &PlanarChain,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w DMatrix<f64>> {
    forward_kinematics(chain, ws, q)?;
    fill_jacobian(chain, ws);
    Ok(&ws.jacobian)
}

pub(crate) fn fill_jacobian(chain: &PlanarChain, ws: &mut Workspace) {
    let signs = &chain.placement().signs;
    let tip = ws.p[ws.n];
    for j in 0..ws.n {
        let (pj, s) = (ws.p[j], signs[j]);
        ws.jacobian[(0, j)] = -s * (tip[1] - pj[1]);
        ws.jacobian[(1, j)] = s * (tip[0] - pj[0]);
        ws.jacobian[(2, j)] = s;
    }
}

/// J̇(q, q̇), full 3 × n, stored in `ws.jacobian_dot`.
pub fn jacobian_dot<'w>(
    chain: &PlanarChain,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<&'w DMatrix<f64>> {
    forward_kinematics(chain, ws, q)?;
    check_vec("qd", qd, chain.dof())?;
    update_velocities(chain, ws, qd);
    fill_jacobian_dot(chain, ws);
    Ok(&ws.jacobian_dot)
}

pub(crate) fn fill_jacobian_dot(chain: &PlanarChain, ws: &mut Workspace) {
    let signs = &chain.placement().signs;
    let tipd = ws.pd[ws.n];
    for j in 0..ws.n {
        let (pdj, s) = (ws.pd[j], signs[j]);
        ws.jacobian_dot[(0, j)] = -s * (tipd[1] - pdj[1]);
        ws.jacobian_dot[(1, j)] = s * (tipd[0] - pdj[0]);
        ws.jacobian_dot[(2, j)] = 0.0;
    }
}

/// J̇(q, q̇) q̇ of the full pose (x, y, φ), in O(n) without forming J̇.
pub fn jacobian_dot_times_qdot(
    chain: &PlanarChain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<[f64; 3]> {
    forward_kinematics(chain, ws, q)?;
    check_vec("qd", qd, chain.dof())?;
    let a = jdot_qd_unchecked(chain, ws, qd);
    crate::error::check_result("J̇(q, qd) qd", &a, &[("qd", qd)])?;
    Ok(a)
}

/// −Σ ωᵢ² dᵢ after [`update_positions`].
pub(crate) fn jdot_qd_unchecked(chain: &PlanarChain, ws: &mut Workspace, qd: &[f64]) -> [f64; 3] {
    let signs = &chain.placement().signs;
    let mut omega = 0.0;
    let mut a = [0.0, 0.0];
    for i in 0..ws.n {
        omega += signs[i] * qd[i];
        ws.omega[i] = omega;
        let w2 = omega * omega;
        a[0] -= w2 * (ws.p[i + 1][0] - ws.p[i][0]);
        a[1] -= w2 * (ws.p[i + 1][1] - ws.p[i][1]);
    }
    [a[0], a[1], 0.0]
}

/// Copies the rows of `task` out of a full pose matrix (`pose_dim` × n: 3 × n for a
/// planar chain) into `out` (m × n).
pub fn select_task_rows(
    task: &impl TaskSpace,
    full: &DMatrix<f64>,
    out: &mut DMatrix<f64>,
) -> Result<()> {
    let (m, n) = (task.dim(), full.ncols());
    if let Some(bad) = (0..m)
        .map(|i| task.pose_row(i))
        .find(|&r| r >= full.nrows())
    {
        return Err(OsmcError::dim(
            "full Jacobian rows (the task selects a row beyond them)",
            format!("> {bad}"),
            full.nrows(),
        ));
    }
    if out.shape() != (m, n) {
        return Err(OsmcError::dim(
            "task Jacobian",
            format!("({m}, {n})"),
            format!("{:?}", out.shape()),
        ));
    }
    for r in 0..m {
        let row = task.pose_row(r);
        for j in 0..n {
            out[(r, j)] = full[(row, j)];
        }
    }
    Ok(())
}

/// The task Jacobian J(q) (m × n) of `task`, written into `out`.
pub fn task_jacobian(
    chain: &PlanarChain,
    ws: &mut Workspace,
    q: &[f64],
    task: &Task,
    out: &mut DMatrix<f64>,
) -> Result<()> {
    let rows = chain.task_rows(task)?;
    jacobian(chain, ws, q)?;
    select_task_rows(&rows, &ws.jacobian, out)
}

/// The task Jacobian's derivative J̇(q, q̇) (m × n) of `task`, written into `out`.
pub fn task_jacobian_dot(
    chain: &PlanarChain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    task: &Task,
    out: &mut DMatrix<f64>,
) -> Result<()> {
    let rows = chain.task_rows(task)?;
    jacobian_dot(chain, ws, q, qd)?;
    select_task_rows(&rows, &ws.jacobian_dot, out)
}

/// Picks the entries of `task` (rows resolved by [`RobotModel::task_rows`]) out of a full
/// pose into `out` (length m).
pub fn select_task(task: &impl TaskSpace, pose: &[f64], out: &mut [f64]) -> Result<()> {
    if out.len() != task.dim() {
        return Err(OsmcError::dim("task vector", task.dim(), out.len()));
    }
    for (i, o) in out.iter_mut().enumerate() {
        let r = task.pose_row(i);
        *o = *pose
            .get(r)
            .ok_or_else(|| OsmcError::dim("pose", format!("> {r}"), pose.len()))?;
    }
    Ok(())
}
