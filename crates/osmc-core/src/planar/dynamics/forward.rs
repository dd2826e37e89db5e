//! Forward dynamics q̈ = M⁻¹(q) [τ − C(q, q̇) q̇ − g(q)] (thesis eq. 3.17), by CRBA for M,
//! RNEA at q̈ = 0 for the bias C q̇ + g, and a Cholesky factorisation M = L Lᵀ.

use crate::error::{OsmcError, Result, check_vec};
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::planar::chain::{PlanarChain, Workspace};
use crate::planar::dynamics::crba::fill_mass;
use crate::planar::dynamics::rnea::fill_rnea;
use crate::planar::kinematics::update_positions;
use crate::robot::MAX_DOF;
use nalgebra::DVector;

const ZERO: [f64; MAX_DOF] = [0.0; MAX_DOF];

/// q̈ for torques `tau`, stored in `ws.qdd` (also leaves M in `ws.mass`).
pub fn forward_dynamics<'w>(
    chain: &PlanarChain,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>> {
    ws.check(chain)?;
    let n = chain.dof();
    check_vec("q", q, n)?;
    check_vec("qd", qd, n)?;
    check_vec("tau", tau, n)?;
    update_positions(chain, ws, q);
    fill_mass(chain, ws);
    // Bias C q̇ + g: RNEA with q̈ = 0.
    fill_rnea(chain, ws, qd, &ZERO[..n], chain.gravity());
    for i in 0..n {
        ws.qdd[i] = tau[i] - ws.tau[i];
    }
    ws.chol.copy_from(&ws.mass);
    if !cholesky_in_place(&mut ws.chol) {
        return Err(OsmcError::NotPositiveDefinite {
            what: "mass matrix".into(),
        });
    }
    cholesky_solve_in_place(&ws.chol, ws.qdd.as_mut_slice());
    // Finite inputs can still overflow (tau = 1e308): an error naming the result, never
    // inf/NaN output.
    if let Some(index) = ws.qdd.iter().position(|v| !v.is_finite()) {
        return Err(OsmcError::NonFinite {
            what: "forward dynamics qdd".into(),
            index,
            value: ws.qdd[index],
        });
    }
    Ok(&ws.qdd)
}
