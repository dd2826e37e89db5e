//! Kinematics of a spatial serial chain, all in the world frame.
//!
//! Body frames: Tᵢ = Tᵢ₋₁ · originᵢ · motionᵢ(qᵢ), motion a rotation
//! R = 1 + sin q \[a\]× + (1 − cos q) \[a\]×² (Rodrigues) or a translation q a. With zᵢ the
//! world axis and oᵢ the frame origin, column j of the Jacobian of a point p carried by
//! body i ≥ j is
//!
//! * revolute: linear zⱼ × (p − oⱼ), angular zⱼ;
//! * prismatic: linear zⱼ, angular 0,
//!
//! (Siciliano et al., *Robotics*, eq. 3.30), and its time derivative follows from
//! żⱼ = ωⱼ × zⱼ: revolute żⱼ × (p − oⱼ) + zⱼ × (ṗ − ȯⱼ) and żⱼ, prismatic żⱼ and 0. The
//! tip Jacobian is Pinocchio's frame Jacobian in LOCAL_WORLD_ALIGNED: rows (v, ω) of the
//! tip origin in world-aligned axes; J̇ q̇ is then the tip's classical acceleration at q̈ = 0.

use crate::error::{Result, check_vec};
use crate::spatial::model::{JointKind, MAX_SPATIAL_DOF, SpatialChain};
use crate::spatial::sincos::sin_cos_all;
use crate::spatial::workspace::SpatialWorkspace;
use nalgebra::{DMatrix, Matrix3, Matrix4, Vector3};

/// Fills the body frames, axes, centres of mass and the tip frame for `q` (unchecked;
/// callers validate); the tip Jacobian ([`fill_jacobian`]) and the world inertias
/// ([`fill_world_inertias`]) follow on demand.
///
/// A revolute joint whose axis is a coordinate axis ±eₖ (every joint of the shipped arms)
/// rotates two columns of the frame in place, R·Rot(±eₖ, q): 12 products where the
/// Rodrigues matrix costs a 3 × 3 product (Pinocchio's `JointModelRX/RY/RZ` for the same
/// reason); any other axis uses R·(1 + sin q [a]× + (1 − cos q) [a]×²).
pub(crate) fn update_positions(chain: &SpatialChain, ws: &mut SpatialWorkspace, q: &[f64]) {
    crate::spatial::simd::dispatch(Positions { chain, ws, q });
}

/// [`update_positions`] under [`crate::spatial::simd::dispatch`].
struct Positions<'a> {
    chain: &'a SpatialChain,
    ws: &'a mut SpatialWorkspace,
    q: &'a [f64],
}

impl pulp::WithSimd for Positions<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        update_positions_impl(self.chain, self.ws, self.q);
    }
}

#[inline(always)]
fn update_positions_impl(chain: &SpatialChain, ws: &mut SpatialWorkspace, q: &[f64]) {
    // The sines and cosines first, all at once (vectorised across joints; prismatic joints'
    // are computed and ignored): a libm call inside the frame loop would spill every live
    // vector register around it (none is callee-saved) and sit on the critical path.
    let (mut sin, mut cos) = ([0.0; MAX_SPATIAL_DOF], [0.0; MAX_SPATIAL_DOF]);
    sin_cos_all(q, &mut sin, &mut cos);
    let mut r = Matrix3::identity();
    let mut p = Vector3::zeros();
    let frames = ws
        .rot
        .iter_mut()
        .zip(ws.origin.iter_mut())
        .zip(ws.axis.iter_mut())
        .zip(ws.com.iter_mut());
    let model = chain
        .joints
        .iter()
        .zip(&chain.origin_pos)
        .zip(&chain.origin_rot)
        .zip(&chain.axis_cross)
        .zip(&chain.axis_cross2)
        .zip(q.iter().zip(sin.iter().zip(&cos)));
    for ((((rot, origin), axis), com), (((((joint, op), or), ax), ax2), (&qi, (&s, &c)))) in
        frames.zip(model)
    {
        p += r * op;
        r *= or;
        let aligned = coordinate_axis(&joint.axis);
        let z = match aligned {
            Some((k, sign)) => column(&r, k) * sign,
            None => r * joint.axis,
        };
        match joint.kind {
            JointKind::Revolute => match aligned {
                Some((k, sign)) => r = rotate_columns(&r, k, sign * s, c),
                None => r *= Matrix3::identity() + ax * s + ax2 * (1.0 - c),
            },
            JointKind::Prismatic => p += z * qi,
        }
        *rot = r;
        *origin = p;
        *axis = z;
        *com = p + r * joint.body.com;
    }
    ws.tip_pos = p + r * chain.tip.translation.vector;
    ws.tip_rot = r * chain.tip_rot;
    ws.bodies_current = false;
    ws.inertias_current = false;
}

/// The tip frame Jacobian into `ws.jacobian` (after [`update_positions`]; the dynamics
/// never need it, so only `jacobian`, `jacobian_dot` and the positions stage fill it, as
/// for the planar chain).
pub(crate) fn fill_jacobian(chain: &SpatialChain, ws: &mut SpatialWorkspace) {
    let columns = ws.jacobian.as_mut_slice().chunks_exact_mut(6);
    for (((col, joint), z), o) in columns.zip(&chain.joints).zip(&ws.axis).zip(&ws.origin) {
        let (lin, ang) = match joint.kind {
            JointKind::Revolute => (z.cross(&(ws.tip_pos - o)), *z),
            JointKind::Prismatic => (*z, Vector3::zeros()),
        };
        col[..3].copy_from_slice(lin.as_slice());
        col[3..].copy_from_slice(ang.as_slice());
    }
}

/// The world inertias Iᵢ = Rᵢ Īᵢ Rᵢᵀ about the centres of mass (after [`update_positions`];
/// once per configuration: the kinematics alone never need them, and the RNEA applies
/// Īᵢ in the body frame instead).
pub(crate) fn fill_world_inertias(chain: &SpatialChain, ws: &mut SpatialWorkspace) {
    if ws.inertias_current {
        return;
    }
    for ((inertia, r), joint) in ws.inertia.iter_mut().zip(&ws.rot).zip(&chain.joints) {
        *inertia = rotated_inertia(r, &joint.body.inertia);
    }
    ws.inertias_current = true;
}

/// `Some((k, ±1))` when `a` is exactly ±eₖ.
#[inline(always)]
fn coordinate_axis(a: &Vector3<f64>) -> Option<(usize, f64)> {
    match (a.x, a.y, a.z) {
        (x, 0.0, 0.0) if x.abs() == 1.0 => Some((0, x)),
        (0.0, y, 0.0) if y.abs() == 1.0 => Some((1, y)),
        (0.0, 0.0, z) if z.abs() == 1.0 => Some((2, z)),
        _ => None,
    }
}

/// Column k of R (R eₖ, the world axis of a joint along eₖ, without the product).
#[inline(always)]
fn column(r: &Matrix3<f64>, k: usize) -> Vector3<f64> {
    match k {
        0 => r.fixed_view::<3, 1>(0, 0).into_owned(),
        1 => r.fixed_view::<3, 1>(0, 1).into_owned(),
        _ => r.fixed_view::<3, 1>(0, 2).into_owned(),
    }
}

/// R·Rot(eₖ, θ) given sin θ and cos θ: with (a, b) = (k + 1, k + 2) mod 3, column a
/// becomes c·Rₐ + s·R_b and column b becomes c·R_b − s·Rₐ; column k stays. (Built by value
/// with constant column indices: storing columns at a run-time index and reloading the
/// matrix stalls store forwarding.)
#[inline(always)]
fn rotate_columns(r: &Matrix3<f64>, k: usize, s: f64, c: f64) -> Matrix3<f64> {
    let (r0, r1, r2) = (
        r.fixed_view::<3, 1>(0, 0).into_owned(),
        r.fixed_view::<3, 1>(0, 1).into_owned(),
        r.fixed_view::<3, 1>(0, 2).into_owned(),
    );
    match k {
        0 => Matrix3::from_columns(&[r0, r1 * c + r2 * s, r2 * c - r1 * s]),
        1 => Matrix3::from_columns(&[r0 * c - r2 * s, r1, r2 * c + r0 * s]),
        _ => Matrix3::from_columns(&[r0 * c + r1 * s, r1 * c - r0 * s, r2]),
    }
}

/// R Ī Rᵀ from T = R Ī: the six entries of the upper triangle, mirrored (so it is exactly
/// symmetric).
#[inline(always)]
fn rotated_inertia(r: &Matrix3<f64>, body: &Matrix3<f64>) -> Matrix3<f64> {
    let t = r * body;
    let e =
        |i: usize, j: usize| t[(i, 0)] * r[(j, 0)] + t[(i, 1)] * r[(j, 1)] + t[(i, 2)] * r[(j, 2)];
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// The Jacobians of every body's centre of mass (after [`update_positions`]).
pub(crate) fn fill_body_jacobians(chain: &SpatialChain, ws: &mut SpatialWorkspace) {
    if ws.bodies_current {
        return;
    }
    let n = ws.n;
    for i in 0..n {
        for (j, joint) in chain.joints.iter().enumerate().take(i + 1) {
            let z = ws.axis[j];
            let (lin, ang) = match joint.kind {
                JointKind::Revolute => (z.cross(&(ws.com[i] - ws.origin[j])), z),
                JointKind::Prismatic => (z, Vector3::zeros()),
            };
            ws.body_jv[i * n + j] = lin;
            ws.body_jw[i * n + j] = ang;
        }
    }
    ws.bodies_current = true;
}

/// Fills ωᵢ, ȯᵢ, żᵢ, ċᵢ, the tip velocity, J̇ of the tip and the body Jacobians' time
/// derivatives for `qd` (after [`update_positions`]; unchecked).
pub(crate) fn update_velocities(chain: &SpatialChain, ws: &mut SpatialWorkspace, qd: &[f64]) {
    fill_body_jacobians(chain, ws);
    let n = ws.n;
    let (mut w, mut v, mut o) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
    for (i, joint) in chain.joints.iter().enumerate() {
        // ȯᵢ = ȯᵢ₋₁ + ωᵢ₋₁ × (oᵢ − oᵢ₋₁) (+ zᵢ q̇ᵢ for a prismatic joint)
        v += w.cross(&(ws.origin[i] - o));
        o = ws.origin[i];
        match joint.kind {
            JointKind::Revolute => w += ws.axis[i] * qd[i],
            JointKind::Prismatic => v += ws.axis[i] * qd[i],
        }
        ws.omega[i] = w;
        ws.origin_dot[i] = v;
        ws.axis_dot[i] = w.cross(&ws.axis[i]);
        ws.com_dot[i] = v + w.cross(&(ws.com[i] - o));
    }
    ws.tip_dot = v + w.cross(&(ws.tip_pos - o));
    for (j, joint) in chain.joints.iter().enumerate() {
        let (z, zd) = (ws.axis[j], ws.axis_dot[j]);
        let (lin, ang) = match joint.kind {
            JointKind::Revolute => (
                zd.cross(&(ws.tip_pos - ws.origin[j])) + z.cross(&(ws.tip_dot - ws.origin_dot[j])),
                zd,
            ),
            JointKind::Prismatic => (zd, Vector3::zeros()),
        };
        for k in 0..3 {
            ws.jacobian_dot[(k, j)] = lin[k];
            ws.jacobian_dot[(3 + k, j)] = ang[k];
        }
        for i in j..n {
            let (lin, ang) = match joint.kind {
                JointKind::Revolute => (
                    zd.cross(&(ws.com[i] - ws.origin[j]))
                        + z.cross(&(ws.com_dot[i] - ws.origin_dot[j])),
                    zd,
                ),
                JointKind::Prismatic => (zd, Vector3::zeros()),
            };
            ws.body_jv_dot[i * n + j] = lin;
            ws.body_jw_dot[i * n + j] = ang;
        }
    }
}

/// The tip frame f(q) as a homogeneous 4 × 4 matrix; fills the positions in `ws`.
pub fn frame_pose(
    chain: &SpatialChain,
    ws: &mut SpatialWorkspace,
    q: &[f64],
) -> Result<Matrix4<f64>> {
    ws.check(chain)?;
    check_vec("q", q, chain.dof())?;
    update_positions(chain, ws, q);
    Ok(ws.tip_frame())
}

/// The 6 × n tip frame Jacobian (LOCAL_WORLD_ALIGNED: rows v, ω), in `ws.jacobian`.
pub fn jacobian<'w>(
    chain: &SpatialChain,
    ws: &'w mut SpatialWorkspace,
    q: &[f64],
) -> Result<&'w DMatrix<f64>> {
    frame_pose(chain, ws, q)?;
    fill_jacobian(chain, ws);
    Ok(&ws.jacobian)
}

/// J̇(q, q̇) of the tip frame Jacobian, 6 × n, in `ws.jacobian_dot`.
pub fn jacobian_dot<'w>(
    chain: &SpatialChain,
    ws: &'w mut SpatialWorkspace,
    q: &[f64],
    qd: &[f64],
) -> Result<&'w DMatrix<f64>> {
    jacobian(chain, ws, q)?;
    check_vec("qd", qd, chain.dof())?;
    update_velocities(chain, ws, qd);
    Ok(&ws.jacobian_dot)
}

/// J̇ q̇ of the tip (6: the classical linear acceleration of the tip origin and the angular
/// acceleration at q̈ = 0).
pub fn jacobian_dot_times_qdot(
    chain: &SpatialChain,
    ws: &mut SpatialWorkspace,
    q: &[f64],
    qd: &[f64],
) -> Result<[f64; 6]> {
    let jd = jacobian_dot(chain, ws, q, qd)?;
    let mut out = [0.0; 6];
    for (r, o) in out.iter_mut().enumerate() {
        *o = (0..qd.len()).map(|c| jd[(r, c)] * qd[c]).sum();
    }
    crate::error::check_result("J̇(q, qd) qd", &out, &[("qd", qd)])?;
    Ok(out)
}

/// The tip pose as 6 numbers: the position, then the rotation vector log(R) (axis × angle,
/// |angle| ≤ π). Its first three rows have the tip Jacobian's first three rows as
/// derivative; the rotation vector's derivative is *not* the angular velocity (orientation
/// tasks need an error on SO(3)).
pub(crate) fn pose_vector(ws: &SpatialWorkspace, pose: &mut [f64]) {
    let r = nalgebra::Rotation3::from_matrix_unchecked(ws.tip_rot);
    let rv = rotation_log(&nalgebra::UnitQuaternion::from_rotation_matrix(&r));
    pose[..3].copy_from_slice(ws.tip_pos.as_slice());
    pose[3..6].copy_from_slice(rv.as_slice());
}

/// log of a rotation as a rotation vector (axis × angle, angle in [0, π]) by
/// θ = 2 atan2(|v|, w) on the quaternion (w, v) with w ≥ 0: accurate to rounding for small
/// angles, where an acos of the trace (or of w) loses half the digits (1e-6 relative at
/// θ = 2e-5).
pub(crate) fn rotation_log(q: &nalgebra::UnitQuaternion<f64>) -> Vector3<f64> {
    let (mut w, mut v) = (q.scalar(), q.imag());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let s = v.norm();
    if s < f64::EPSILON {
        // θ/s → 2/w as s → 0 (w → 1).
        return v * (2.0 / w);
    }
    v * (2.0 * s.atan2(w) / s)
}
