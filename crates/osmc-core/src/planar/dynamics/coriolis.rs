//! The Coriolis/centrifugal matrix C(q, q̇) from the Christoffel symbols of M, so that
//! Ṁ = C + Cᵀ exactly (the convention of thesis eq. 3.16).
//!
//! With the centre-of-mass Jacobians J_k (2 × n, column i = ẑ × (c_k − p_{i−1}) for i ≤ k)
//! the mass matrix is M = Σ_k m_k J_kᵀ J_k + I_k 𝟙_kᵀ𝟙_k, where the rotational part has a
//! constant Jacobian. Put c_ijl = Σ_k m_k J_k[:, i]·∂_l J_k[:, j]; because
//! ∂_l J_k[:, j] = ∂²c_k/∂q_j∂q_l, c_ijl is symmetric in (j, l), and then the Christoffel
//! symbol Γ_ijl = ½(∂_l M_ij + ∂_j M_il − ∂_i M_jl) = c_ijl. Hence
//!
//! C = Σ_k m_k J_kᵀ J̇_k,   C_ij = Σ_{k ≥ max(i,j)} m_k (c_k − p_{i−1})·(ċ_k − ṗ_{j−1}),
//!
//! (the cross products drop out: a rotation by 90° preserves dot products). With the
//! composite sums Mᶜ, hᶜ = Σ m c, vᶜ = Σ m ċ, xᶜ = Σ m c·ċ over k ≥ K = max(i, j):
//! C_ij = xᶜ − p_{i−1}·vᶜ − ṗ_{j−1}·hᶜ + Mᶜ p_{i−1}·ṗ_{j−1} (times s_i s_j for axis signs).
//! Cost O(n²).

use crate::error::{Result, check_vec};
use crate::planar::chain::{PlanarChain, Workspace};
use crate::planar::kinematics::{update_positions, update_velocities};
use nalgebra::DMatrix;

/// C(q, q̇), n × n, stored in `ws.coriolis`.
pub fn coriolis_matrix<'w>(
    chain: &PlanarChain,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<&'w DMatrix<f64>> {
    ws.check(chain)?;
    check_vec("q", q, chain.dof())?;
    check_vec("qd", qd, chain.dof())?;
    update_positions(chain, ws, q);
    update_velocities(chain, ws, qd);
    fill_coriolis(chain, ws);
    Ok(&ws.coriolis)
}

/// Fills `ws.coriolis` after positions and velocities are up to date.
pub(crate) fn fill_coriolis(chain: &PlanarChain, ws: &mut Workspace) {
    let n = ws.n;
    let (mut mc, mut h, mut v, mut x) = (0.0, [0.0, 0.0], [0.0, 0.0], 0.0);
    for k in (0..n).rev() {
        let m = chain.links()[k].mass;
        let (c, cd) = (ws.c[k], ws.cd[k]);
        mc += m;
        h = [h[0] + m * c[0], h[1] + m * c[1]];
        v = [v[0] + m * cd[0], v[1] + m * cd[1]];
        x += m * (c[0] * cd[0] + c[1] * cd[1]);
        ws.comp_mass[k] = mc;
        ws.comp_first[k] = h;
        ws.comp_vel[k] = v;
        ws.comp_cross[k] = x;
    }
    let signs = &chain.placement().signs;
    for i in 0..n {
        let pi = ws.p[i];
        for j in 0..n {
            let k = i.max(j);
            let pdj = ws.pd[j];
            let (mc, h, v, x) = (
                ws.comp_mass[k],
                ws.comp_first[k],
                ws.comp_vel[k],
                ws.comp_cross[k],
            );
            ws.coriolis[(i, j)] = signs[i]
                * signs[j]
                * (x - (pi[0] * v[0] + pi[1] * v[1]) - (pdj[0] * h[0] + pdj[1] * h[1])
                    + mc * (pi[0] * pdj[0] + pi[1] * pdj[1]));
        }
    }
}
