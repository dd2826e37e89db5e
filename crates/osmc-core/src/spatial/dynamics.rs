//! Rigid-body dynamics of a spatial serial chain, M(q) q̈ + C(q, q̇) q̇ + g(q) = τ, by
//! routes that the tests hold against each other and against Pinocchio:
//!
//! * M by the composite-rigid-body algorithm (`spatial/crba.rs`, O(n²)), the one
//!   every caller gets;
//! * from the body Jacobians at the centres of mass (Jv,ᵢ, Jω,ᵢ, world frame; Siciliano et
//!   al., *Robotics*, §7.2): M = Σ mᵢ Jv,ᵢᵀ Jv,ᵢ + Jω,ᵢᵀ Iᵢ Jω,ᵢ,
//!   C = Σ mᵢ Jv,ᵢᵀ J̇v,ᵢ + Jω,ᵢᵀ (Iᵢ J̇ω,ᵢ + Bᵢ Jω,ᵢ) with
//!   Bᵢ = ½(\[ωᵢ\]× Iᵢ − Iᵢ \[ωᵢ\]× − \[Iᵢ ωᵢ\]×), g = −Σ mᵢ Jv,ᵢᵀ g₀. This C is the one of the
//!   Christoffel symbols of M, Cᵢⱼ = Σₖ ½(∂ₖMᵢⱼ + ∂ⱼMᵢₖ − ∂ᵢMⱼₖ) q̇ₖ (Echeandia & Wensing,
//!   2021; the planar chain's and Pinocchio's convention), so Ṁ = C + Cᵀ exactly;
//!   (M this way, O(n³), is the CRBA's second route: [`mass_matrix_body_jacobians`]);
//! * the recursive Newton–Euler algorithm (`spatial/rnea.rs`) in the world frame,
//!   with the base accelerated by −g₀: τ = RNEA(q, q̇, q̈) in O(n).
//!
//! Forward dynamics solves M q̈ = τ − RNEA(q, q̇, 0) by Cholesky.

use crate::error::{OsmcError, Result, check_vec};
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::spatial::crba::fill_mass;
use crate::spatial::kinematics::{
    fill_body_jacobians, fill_world_inertias, update_positions, update_velocities,
};
use crate::spatial::model::SpatialChain;
use crate::spatial::rnea::fill_rnea;
use crate::spatial::workspace::SpatialWorkspace;
use nalgebra::{DMatrix, DVector};

/// M(q) = Σ mᵢ Jv,ᵢᵀ Jv,ᵢ + Jω,ᵢᵀ Iᵢ Jω,ᵢ into `ws.mass` (after the positions): the
/// body-Jacobian route, O(n³), kept as the second route of the CRBA.
pub(crate) fn fill_mass_body_jacobians(chain: &SpatialChain, ws: &mut SpatialWorkspace) {
    fill_body_jacobians(chain, ws);
    fill_world_inertias(chain, ws);
    let n = ws.n;
    ws.mass.fill(0.0);
    for (i, joint) in chain.joints.iter().enumerate() {
        let (m, inertia) = (joint.body.mass, ws.inertia[i]);
        for k in 0..=i {
            let iw = inertia * ws.body_jw[i * n + k];
            let mv = ws.body_jv[i * n + k] * m;
            for j in 0..=k {
                let s = ws.body_jv[i * n + j].dot(&mv) + ws.body_jw[i * n + j].dot(&iw);
                ws.mass[(j, k)] += s;
            }
        }
    }
    for k in 0..n {
        for j in 0..k {
            ws.mass[(k, j)] = ws.mass[(j, k)];
        }
    }
}

/// C(q, q̇) into `ws.coriolis` (after the velocities).
pub(crate) fn fill_coriolis(chain: &SpatialChain, ws: &mut SpatialWorkspace) {
    fill_world_inertias(chain, ws);
    let n = ws.n;
    ws.coriolis.fill(0.0);
    for (i, joint) in chain.joints.iter().enumerate() {
        let (m, inertia, w) = (joint.body.mass, ws.inertia[i], ws.omega[i]);
        for k in 0..=i {
            let lin = ws.body_jv_dot[i * n + k] * m;
            // B Jω,ₖ with B = ½([ω]× I − I [ω]× − [I ω]×), the Christoffel-consistent choice
            // (Echeandia & Wensing 2021): B ω = ω × I ω and B + Bᵀ = İ.
            let jw = ws.body_jw[i * n + k];
            let b = (w.cross(&(inertia * jw)) - inertia * w.cross(&jw) - (inertia * w).cross(&jw))
                * 0.5;
            let ang = inertia * ws.body_jw_dot[i * n + k] + b;
            for j in 0..=i {
                ws.coriolis[(j, k)] +=
                    ws.body_jv[i * n + j].dot(&lin) + ws.body_jw[i * n + j].dot(&ang);
            }
        }
    }
}

/// g(q) into `ws.gravity` (after the positions).
pub(crate) fn fill_gravity(chain: &SpatialChain, ws: &mut SpatialWorkspace) {
    fill_body_jacobians(chain, ws);
    let n = ws.n;
    let g0 = chain.gravity;
    for j in 0..n {
        let mut s = 0.0;
        for (i, joint) in chain.joints.iter().enumerate().skip(j) {
            s -= joint.body.mass * ws.body_jv[i * n + j].dot(&g0);
        }
        ws.gravity[j] = s;
    }
}

fn checked(chain: &SpatialChain, ws: &mut SpatialWorkspace, q: &[f64]) -> Result<()> {
    ws.check(chain)?;
    check_vec("q", q, chain.dof())?;
    update_positions(chain, ws, q);
    Ok(())
}

/// The joint-space mass matrix M(q), n × n, symmetric positive definite, by the
/// composite-rigid-body algorithm (`spatial/crba.rs`).
pub fn mass_matrix<'w>(
    chain: &SpatialChain,
    ws: &'w mut SpatialWorkspace,
    q: &[f64],
) -> Result<&'w DMatrix<f64>> {
    checked(chain, ws, q)?;
    fill_mass(chain, ws);
    Ok(&ws.mass)
}

/// M(q) by the body-Jacobian route (O(n³)), the second route against which the tests and
/// the benches hold [`mass_matrix`] (the CRBA); same result to rounding.
pub fn mass_matrix_body_jacobians<'w>(
    chain: &SpatialChain,
    ws: &'w mut SpatialWorkspace,
    q: &[f64],
) -> Result<&'w DMatrix<f64>> {
    checked(chain, ws, q)?;
    fill_mass_body_jacobians(chain, ws);
    Ok(&ws.mass)
}

/// The Coriolis matrix C(q, q̇) with Ṁ = C + Cᵀ, n × n.
pub fn coriolis_matrix<'w>(
    chain: &SpatialChain,
    ws: &'w mut SpatialWorkspace,
    q: &[f64],
    qd: &[f64],
) -> Result<&'w DMatrix<f64>> {
    checked(chain, ws, q)?;
    check_vec("qd", qd, chain.dof())?;
    update_velocities(chain, ws, qd);
    fill_coriolis(chain, ws);
    Ok(&ws.coriolis)
}

/// The gravity torques g(q).
pub fn gravity_torques<'w>(
    chain: &SpatialChain,
    ws: &'w mut SpatialWorkspace,
    q: &[f64],
) -> Result<&'w DVector<f64>> {
    checked(chain, ws, q)?;
    fill_gravity(chain, ws);
    Ok(&ws.gravity)
}

/// τ = M q̈ + C q̇ + g by recursive Newton–Euler.
pub fn rnea<'w>(
    chain: &SpatialChain,
    ws: &'w mut SpatialWorkspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'w DVector<f64>> {
    checked(chain, ws, q)?;
    check_vec("qd", qd, chain.dof())?;
    check_vec("qdd", qdd, chain.dof())?;
    fill_rnea(chain, ws, qd, qdd);
    crate::error::check_result(
        "the inverse dynamics tau(q, qd, qdd)",
        ws.tau.as_slice(),
        &[("qd", qd), ("qdd", qdd)],
    )?;
    Ok(&ws.tau)
}

/// q̈ = M⁻¹ (τ − C q̇ − g).
pub fn forward_dynamics<'w>(
    chain: &SpatialChain,
    ws: &'w mut SpatialWorkspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>> {
    checked(chain, ws, q)?;
    let n = chain.dof();
    check_vec("qd", qd, n)?;
    check_vec("tau", tau, n)?;
    // The bias C q̇ + g: RNEA at q̈ = 0.
    let zeros = std::mem::take(&mut ws.zeros);
    fill_rnea(chain, ws, qd, &zeros);
    ws.zeros = zeros;
    fill_mass(chain, ws);
    ws.chol.copy_from(&ws.mass);
    if !cholesky_in_place(&mut ws.chol) {
        return Err(OsmcError::NotPositiveDefinite {
            what: "mass matrix".into(),
        });
    }
    for i in 0..n {
        ws.qdd[i] = tau[i] - ws.tau[i];
    }
    cholesky_solve_in_place(&ws.chol, ws.qdd.as_mut_slice());
    Ok(&ws.qdd)
}

/// Potential energy V(q) = −Σ mᵢ g₀ · cᵢ (zero at the world origin), with g = ∂V/∂q.
pub fn potential_energy(chain: &SpatialChain, ws: &mut SpatialWorkspace, q: &[f64]) -> Result<f64> {
    checked(chain, ws, q)?;
    Ok(chain
        .joints
        .iter()
        .zip(&ws.com)
        .map(|(j, c)| -j.body.mass * chain.gravity.dot(c))
        .sum())
}

/// Kinetic energy T = ½ Σ mᵢ |ċᵢ|² + ωᵢ · Iᵢ ωᵢ, from the body velocities (a route
/// independent of M).
pub fn kinetic_energy(
    chain: &SpatialChain,
    ws: &mut SpatialWorkspace,
    q: &[f64],
    qd: &[f64],
) -> Result<f64> {
    checked(chain, ws, q)?;
    check_vec("qd", qd, chain.dof())?;
    update_velocities(chain, ws, qd);
    fill_world_inertias(chain, ws);
    let t: f64 = chain
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let w = ws.omega[i];
            0.5 * (j.body.mass * ws.com_dot[i].norm_squared() + w.dot(&(ws.inertia[i] * w)))
        })
        .sum();
    crate::error::check_result("the kinetic energy T(q, qd)", &[t], &[("qd", qd)])?;
    Ok(t)
}
