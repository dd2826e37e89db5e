//! The joint-space mass matrix M(q) of a spatial serial chain by the composite-rigid-body
//! algorithm (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, §6.2; Pinocchio's
//! `crba` in its world convention), in O(n²) and in the world frame.
//!
//! Spatial vectors are Plücker coordinates at the world origin O: a motion (ω, v_O) with
//! v_O the velocity of the body point at O, a force (n_O, f) with n_O the moment about O.
//! Joint j's motion subspace is Sⱼ = (zⱼ, oⱼ × zⱼ) (revolute) or (0, zⱼ) (prismatic). A body
//! of mass m, centre c and world inertia I_c about c has the spatial inertia
//! I·(ω, v) = (I_O ω + h × v, m v − h × ω) with h = m c and I_O = I_c + m (|c|² 1 − c cᵀ)
//! (the parallel-axis theorem). The composite Ĩⱼ = Σ_{k ≥ j} Iₖ of the subtree that joint j
//! moves is a plain sum in these fixed world coordinates, and (Featherstone eq. 6.18)
//!
//! M_ij = Sᵢ · (Ĩⱼ Sⱼ) for i ≤ j, M_ji = M_ij.

use crate::spatial::kinematics::fill_world_inertias;
use crate::spatial::model::{JointKind, MAX_SPATIAL_DOF, SpatialChain};
use crate::spatial::workspace::SpatialWorkspace;
use nalgebra::{Matrix3, Vector3};

/// Sⱼ = (angular, linear) of joint j in world Plücker coordinates at the origin.
#[inline(always)]
pub(crate) fn motion_subspace(
    kind: JointKind,
    axis: &Vector3<f64>,
    origin: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    match kind {
        JointKind::Revolute => (*axis, origin.cross(axis)),
        JointKind::Prismatic => (Vector3::zeros(), *axis),
    }
}

/// M(q) into `ws.mass` by the CRBA (after the positions): one backward sweep that adds each
/// body to the composite inertia, forms Fⱼ = Ĩⱼ Sⱼ and projects it on Sᵢ, i ≤ j. No
/// allocation; every intermediate is a fixed-size vector or 3 × 3 matrix.
pub(crate) fn fill_mass(chain: &SpatialChain, ws: &mut SpatialWorkspace) {
    crate::spatial::simd::dispatch(Crba { chain, ws });
}

/// [`fill_mass`] under [`crate::spatial::simd::dispatch`].
struct Crba<'a> {
    chain: &'a SpatialChain,
    ws: &'a mut SpatialWorkspace,
}

impl pulp::WithSimd for Crba<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        fill_mass_impl(self.chain, self.ws);
    }
}

#[inline(always)]
fn fill_mass_impl(chain: &SpatialChain, ws: &mut SpatialWorkspace) {
    fill_world_inertias(chain, ws);
    let n = ws.n;
    let mut s = [(Vector3::zeros(), Vector3::zeros()); MAX_SPATIAL_DOF];
    for ((sj, joint), (z, o)) in s
        .iter_mut()
        .zip(&chain.joints)
        .zip(ws.axis.iter().zip(&ws.origin))
    {
        *sj = motion_subspace(joint.kind, z, o);
    }
    // The composite inertia of bodies j..n: mass, first moment h = Σ m c, I_O.
    let (mut mass, mut h, mut io) = (0.0, Vector3::zeros(), Matrix3::zeros());
    let m = ws.mass.as_mut_slice();
    for j in (0..n).rev() {
        let (c, mj) = (ws.com[j], chain.joints[j].body.mass);
        // m (|c|² 1 − c cᵀ): the inertia of the point mass at c about O.
        let shift = Matrix3::from_diagonal_element(c.norm_squared()) - c * c.transpose();
        io += ws.inertia[j] + shift * mj;
        h += c * mj;
        mass += mj;
        let (w, v) = s[j];
        let f_ang = io * w + h.cross(&v);
        let f_lin = v * mass - h.cross(&w);
        for (i, (wi, vi)) in s.iter().enumerate().take(j + 1) {
            let mij = wi.dot(&f_ang) + vi.dot(&f_lin);
            m[j * n + i] = mij;
            m[i * n + j] = mij;
        }
    }
}
