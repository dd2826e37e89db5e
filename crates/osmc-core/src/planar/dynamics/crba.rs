//! The mass matrix M(q) by the Composite Rigid Body Algorithm (Featherstone, *Rigid Body
//! Dynamics Algorithms*, ch. 6), specialised to a planar chain.
//!
//! In the plane a spatial inertia is (mass m, first moment h = m c, rotational inertia
//! about the origin I_o = I + m|c|²), all in world coordinates. The composite body
//! k..n has Mᶜ_k = Σ m, hᶜ_k = Σ m c, Iᶜ_k = Σ (I + m|c|²), accumulated from the tip.
//! Joint i is a rotation about p_{i−1}, so for i ≤ j (the composite of the later joint)
//!
//! M_ij = Iᶜ_j − (p_{i−1} + p_{j−1})·hᶜ_j + Mᶜ_j p_{i−1}·p_{j−1},
//!
//! (times s_i s_j for axis signs s = ±1), which is the rotational inertia of bodies j..n about the pair of points — the planar
//! form of M_ij = S_iᵀ Iᶜ_j S_j. Cost: O(n) composites plus O(n²) entries.

use crate::error::{Result, check_vec};
use crate::planar::chain::{PlanarChain, Workspace};
use crate::planar::kinematics::update_positions;
use nalgebra::DMatrix;

/// M(q), n × n, symmetric positive definite, stored in `ws.mass`.
pub fn crba<'w>(chain: &PlanarChain, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w DMatrix<f64>> {
    ws.check(chain)?;
    check_vec("q", q, chain.dof())?;
    update_positions(chain, ws, q);
    fill_mass(chain, ws);
    Ok(&ws.mass)
}

/// CRBA after [`update_positions`].
pub(crate) fn fill_mass(chain: &PlanarChain, ws: &mut Workspace) {
    let n = ws.n;
    let (mut mc, mut h, mut io) = (0.0, [0.0, 0.0], 0.0);
    ws.comp_mass[n] = 0.0;
    for k in (0..n).rev() {
        let l = &chain.links()[k];
        let c = ws.c[k];
        mc += l.mass;
        h = [h[0] + l.mass * c[0], h[1] + l.mass * c[1]];
        io += l.inertia + l.mass * (c[0] * c[0] + c[1] * c[1]);
        ws.comp_mass[k] = mc;
        ws.comp_first[k] = h;
        ws.comp_second[k] = io;
    }
    let signs = &chain.placement().signs;
    for j in 0..n {
        let pj = ws.p[j];
        let (mc, h, io) = (ws.comp_mass[j], ws.comp_first[j], ws.comp_second[j]);
        for i in 0..=j {
            let pi = ws.p[i];
            let v = io - (pi[0] + pj[0]) * h[0] - (pi[1] + pj[1]) * h[1]
                + mc * (pi[0] * pj[0] + pi[1] * pj[1]);
            let v = signs[i] * signs[j] * v;
            ws.mass[(i, j)] = v;
            ws.mass[(j, i)] = v;
        }
    }
}
