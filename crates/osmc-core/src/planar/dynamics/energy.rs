//! Kinetic and potential energy of the chain.
//!
//! T = Σ ½ m_k |ċ_k|² + ½ I_k ω_k² is computed from the link velocities, not from M, so that
//! T = ½ q̇ᵀ M q̇ is a check of the mass matrix. V = Σ m_k g y_{c_k} (zero at the base height).

use crate::error::{Result, check_result, check_vec};
use crate::planar::chain::{PlanarChain, Workspace};
use crate::planar::kinematics::{update_positions, update_velocities};

/// Kinetic energy T(q, q̇) (J).
pub fn kinetic_energy(
    chain: &PlanarChain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<f64> {
    ws.check(chain)?;
    check_vec("q", q, chain.dof())?;
    check_vec("qd", qd, chain.dof())?;
    update_positions(chain, ws, q);
    update_velocities(chain, ws, qd);
    let t: f64 = chain
        .links()
        .iter()
        .enumerate()
        .map(|(k, l)| {
            let v = ws.cd[k];
            0.5 * l.mass * (v[0] * v[0] + v[1] * v[1]) + 0.5 * l.inertia * ws.omega[k] * ws.omega[k]
        })
        .sum();
    check_result("the kinetic energy T(q, qd)", &[t], &[("qd", qd)])?;
    Ok(t)
}

/// Potential energy V(q) in the gravity field (J).
pub fn potential_energy(chain: &PlanarChain, ws: &mut Workspace, q: &[f64]) -> Result<f64> {
    ws.check(chain)?;
    check_vec("q", q, chain.dof())?;
    update_positions(chain, ws, q);
    Ok(chain
        .links()
        .iter()
        .enumerate()
        .map(|(k, l)| l.mass * chain.gravity() * ws.c[k][1])
        .sum())
}
