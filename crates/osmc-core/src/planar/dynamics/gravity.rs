//! Gravity torques g(q) = ∂V/∂q for V = Σ_k m_k g y_{c_k} (gravity along −y).
//!
//! ∂y_{c_k}/∂q_i = (c_k − p_{i−1})_x for k ≥ i, so g_i = g (hᶜ_{i,x} − Mᶜ_i p_{i−1,x}) with
//! the composite mass Mᶜ_i and first moment hᶜ_i of bodies i..n. This closed form is
//! independent of RNEA, which computes the same vector as a second route.

use crate::error::{Result, check_vec};
use crate::planar::chain::{PlanarChain, Workspace};
use crate::planar::kinematics::update_positions;
use nalgebra::DVector;

/// g(q), stored in `ws.gravity`.
pub fn gravity_torques<'w>(
    chain: &PlanarChain,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w DVector<f64>> {
    ws.check(chain)?;
    check_vec("q", q, chain.dof())?;
    update_positions(chain, ws, q);
    fill_gravity(chain, ws);
    Ok(&ws.gravity)
}

/// Fills `ws.gravity` after [`update_positions`].
pub(crate) fn fill_gravity(chain: &PlanarChain, ws: &mut Workspace) {
    let g = chain.gravity();
    let signs = &chain.placement().signs;
    let (mut mc, mut hx) = (0.0, 0.0);
    for k in (0..ws.n).rev() {
        let m = chain.links()[k].mass;
        mc += m;
        hx += m * ws.c[k][0];
        ws.gravity[k] = signs[k] * g * (hx - mc * ws.p[k][0]);
    }
}
