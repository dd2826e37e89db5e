//! Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q) of a spatial serial chain by the
//! recursive Newton–Euler algorithm (Luh, Walker & Paul 1980; Siciliano et al.,
//! *Robotics*, §7.5) in the world frame, in O(n), with the base accelerated by −g₀ so that
//! gravity enters as an inertial force.
//!
//! Forward sweep, body i with joint axis zᵢ through oᵢ and centre of mass cᵢ:
//!
//! * the acceleration of the point oᵢ carried by body i − 1,
//!   aᵢ = aᵢ₋₁ + ω̇ᵢ₋₁ × (oᵢ − oᵢ₋₁) + ωᵢ₋₁ × (ωᵢ₋₁ × (oᵢ − oᵢ₋₁));
//! * the joint's motion: revolute ω̇ᵢ = ω̇ᵢ₋₁ + zᵢ q̈ᵢ + (ωᵢ₋₁ × zᵢ) q̇ᵢ, ωᵢ = ωᵢ₋₁ + zᵢ q̇ᵢ;
//!   prismatic aᵢ += zᵢ q̈ᵢ + 2 (ωᵢ × zᵢ) q̇ᵢ;
//! * the body's inertial force fᵢ = mᵢ (aᵢ + ω̇ᵢ × rᵢ + ωᵢ × (ωᵢ × rᵢ)), rᵢ = cᵢ − oᵢ, and its
//!   moment about the world origin Nᵢ = Iᵢ ω̇ᵢ + ωᵢ × Iᵢ ωᵢ + cᵢ × fᵢ.
//!
//! Backward sweep: the subtree sums F = Σ_{k ≥ i} fₖ, N = Σ_{k ≥ i} Nₖ, and
//! τᵢ = zᵢ · (N − oᵢ × F) (the moment about oᵢ) or zᵢ · F (prismatic). Taking the moments
//! about one point makes the backward sweep two running sums instead of a lever-arm
//! transfer per joint.

use crate::spatial::model::{JointKind, SpatialChain};
use crate::spatial::workspace::SpatialWorkspace;
use nalgebra::Vector3;

/// τ = RNEA(q, q̇, q̈) into `ws.tau` (after the positions; `qd`, `qdd` of length n).
pub(crate) fn fill_rnea(chain: &SpatialChain, ws: &mut SpatialWorkspace, qd: &[f64], qdd: &[f64]) {
    let n = ws.n;
    let (mut w, mut wd) = (Vector3::zeros(), Vector3::zeros());
    let (mut a, mut o) = (-chain.gravity, Vector3::zeros());
    let model = chain.joints.iter().zip(qd).zip(qdd);
    let frames = ws.axis.iter().zip(&ws.origin).zip(&ws.com).zip(&ws.inertia);
    let out = ws.accel.iter_mut().zip(ws.force.iter_mut());
    for ((((joint, &v), &acc), (((z, oi), c), inertia)), (f, mo)) in model.zip(frames).zip(out) {
        let d = oi - o;
        a += wd.cross(&d) + w.cross(&w.cross(&d));
        match joint.kind {
            JointKind::Revolute => {
                wd += z * acc + w.cross(z) * v;
                w += z * v;
            }
            JointKind::Prismatic => a += z * acc + w.cross(z) * (2.0 * v),
        }
        o = *oi;
        let r = c - oi;
        let fi = (a + wd.cross(&r) + w.cross(&w.cross(&r))) * joint.body.mass;
        *mo = inertia * wd + w.cross(&(inertia * w)) + c.cross(&fi);
        *f = fi;
    }
    let (mut f, mut mo) = (Vector3::zeros(), Vector3::zeros());
    let sweep = ws.tau.as_mut_slice().iter_mut().zip(&chain.joints).zip(
        ws.axis
            .iter()
            .zip(&ws.origin)
            .zip(ws.accel[..n].iter().zip(&ws.force[..n])),
    );
    for ((tau, joint), ((z, oi), (fi, ni))) in sweep.rev() {
        f += fi;
        mo += ni;
        *tau = match joint.kind {
            JointKind::Revolute => z.dot(&(mo - oi.cross(&f))),
            JointKind::Prismatic => z.dot(&f),
        };
    }
}
