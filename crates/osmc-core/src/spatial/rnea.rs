//! Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q) of a spatial serial chain by the
//! recursive Newton–Euler algorithm (Luh, Walker & Paul 1980; Siciliano et al.,
//! *Robotics*, §7.5) in the world frame, in O(n), with the base accelerated by −g₀ so that
//! gravity enters as an inertial force.
//!
//! Forward sweep, body i with joint axis zᵢ through oᵢ and centre of mass cᵢ:
//!
//! * the acceleration of the point oᵢ carried by body i − 1,
//!   aᵢ = aᵢ₋₁ + ω̇ᵢ₋₁ × (oᵢ − oᵢ₋₁) + ωᵢ₋₁ × (ωᵢ₋₁ × (oᵢ − oᵢ₋₁)) = aᵢ₋₁ + Wᵢ₋₁ (oᵢ − oᵢ₋₁)
//!   with Wᵢ = [ω̇ᵢ]× + [ωᵢ]×² (one 3 × 3 map per body instead of two double cross
//!   products);
//! * the joint's motion: revolute ω̇ᵢ = ω̇ᵢ₋₁ + zᵢ q̈ᵢ + (ωᵢ₋₁ × zᵢ) q̇ᵢ, ωᵢ = ωᵢ₋₁ + zᵢ q̇ᵢ;
//!   prismatic aᵢ += zᵢ q̈ᵢ + 2 (ωᵢ × zᵢ) q̇ᵢ;
//! * the body's inertial force fᵢ = mᵢ (aᵢ + Wᵢ (cᵢ − oᵢ)), and its
//!   moment about the world origin Nᵢ = Iᵢ ω̇ᵢ + ωᵢ × Iᵢ ωᵢ + cᵢ × fᵢ, the first two terms
//!   formed in the body frame (Iᵢ = Rᵢ Īᵢ Rᵢᵀ is never built).
//!
//! Backward sweep: the subtree sums F = Σ_{k ≥ i} fₖ, N = Σ_{k ≥ i} Nₖ, and
//! τᵢ = zᵢ · (N − oᵢ × F) (the moment about oᵢ) or zᵢ · F (prismatic). Taking the moments
//! about one point makes the backward sweep two running sums instead of a lever-arm
//! transfer per joint.

use crate::spatial::model::{JointKind, SpatialChain};
use crate::spatial::workspace::SpatialWorkspace;
use nalgebra::{Matrix3, Vector3};

/// τ = RNEA(q, q̇, q̈) into `ws.tau` (after the positions; `qd`, `qdd` of length n).
pub(crate) fn fill_rnea(chain: &SpatialChain, ws: &mut SpatialWorkspace, qd: &[f64], qdd: &[f64]) {
    crate::spatial::simd::dispatch(Rnea { chain, ws, qd, qdd });
}

/// [`fill_rnea`] under [`crate::spatial::simd::dispatch`].
struct Rnea<'a> {
    chain: &'a SpatialChain,
    ws: &'a mut SpatialWorkspace,
    qd: &'a [f64],
    qdd: &'a [f64],
}

impl pulp::WithSimd for Rnea<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        fill_rnea_impl(self.chain, self.ws, self.qd, self.qdd);
    }
}

#[inline(always)]
fn fill_rnea_impl(chain: &SpatialChain, ws: &mut SpatialWorkspace, qd: &[f64], qdd: &[f64]) {
    let n = ws.n;
    let (mut w, mut wd) = (Vector3::zeros(), Vector3::zeros());
    let (mut a, mut o) = (-chain.gravity, Vector3::zeros());
    // The previous body's acceleration map: a(p) − a(oᵢ₋₁) = W (p − oᵢ₋₁).
    let mut map = Matrix3::zeros();
    let model = chain.joints.iter().zip(qd).zip(qdd);
    let frames = ws.axis.iter().zip(&ws.origin).zip(&ws.com).zip(&ws.rot);
    let out = ws.accel.iter_mut().zip(ws.force.iter_mut());
    for ((((joint, &v), &acc), (((z, oi), c), rot)), (f, mo)) in model.zip(frames).zip(out) {
        a += map * (oi - o);
        match joint.kind {
            JointKind::Revolute => {
                wd += z * acc + w.cross(z) * v;
                w += z * v;
            }
            JointKind::Prismatic => a += z * acc + w.cross(z) * (2.0 * v),
        }
        o = *oi;
        map = acceleration_map(&w, &wd);
        let fi = (a + map * (c - oi)) * joint.body.mass;
        // Iᵢ ω̇ᵢ + ωᵢ × Iᵢ ωᵢ = Rᵢ (Īᵢ ω̂̇ + ω̂ × Īᵢ ω̂) with ω̂ = Rᵢᵀ ωᵢ: cheaper than forming
        // Iᵢ = Rᵢ Īᵢ Rᵢᵀ for two products.
        let (wb, wdb) = (rot.tr_mul(&w), rot.tr_mul(&wd));
        let body = &joint.body.inertia;
        *mo = rot * (body * wdb + wb.cross(&(body * wb))) + c.cross(&fi);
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

/// W = [ω̇]× + [ω]×² = [ω̇]× + ω ωᵀ − |ω|² 1, so that ω̇ × d + ω × (ω × d) = W d: the
/// relative acceleration of two points of a rigid body, formed once per body and applied
/// to its centre of mass and to the next joint origin.
#[inline(always)]
fn acceleration_map(w: &Vector3<f64>, wd: &Vector3<f64>) -> Matrix3<f64> {
    let s = w.norm_squared();
    let (x, y, z) = (w.x, w.y, w.z);
    Matrix3::new(
        x * x - s,
        x * y - wd.z,
        x * z + wd.y,
        y * x + wd.z,
        y * y - s,
        y * z - wd.x,
        z * x - wd.y,
        z * y + wd.x,
        z * z - s,
    )
}
