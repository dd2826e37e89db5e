//! The checks both URDF readers (planar and spatial) make of the numbers, joints and
//! inertias they read, in one place so that the two cannot drift apart.

use crate::error::Result;
use crate::planar::urdf::{joint_el, urdf_err};

/// Largest magnitude of a length (m), angle (rad), mass (kg) or inertia (kg·m²) in a URDF.
/// Far above any robot, far below what overflows: beyond it the mass matrix's products
/// (m·l², squared in the kinetic energy) leave the f64 range or lose every digit, and the
/// failure would surface later as an inf or NaN blamed on the controller.
pub const MAX_URDF_MAGNITUDE: f64 = 1e6;

/// Every number of `values` is finite and at most [`MAX_URDF_MAGNITUDE`] in magnitude.
pub(crate) fn finite(element: &str, what: &str, values: &[f64]) -> Result<()> {
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(urdf_err(
            element,
            format!("{what} holds a non-finite number ({v})"),
        ));
    }
    if let Some(v) = values.iter().find(|v| v.abs() > MAX_URDF_MAGNITUDE) {
        return Err(urdf_err(
            element,
            format!(
                "{what} holds {v:e}, beyond the bound of {MAX_URDF_MAGNITUDE:e} (osmc_core::planar::urdf::MAX_URDF_MAGNITUDE)"
            ),
        ));
    }
    Ok(())
}

/// The document's root element is `<robot>` (urdf-rs reads any root's children).
pub(crate) fn check_root(doc: &roxmltree::Document) -> Result<()> {
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(urdf_err(
            "file",
            format!(
                "the root element is <{}>, not <robot>: not a URDF",
                root.tag_name().name()
            ),
        ));
    }
    Ok(())
}

/// Limits with lower > upper would mean no joint position at all: refused for every joint.
pub(crate) fn check_limits(joint: &urdf_rs::Joint) -> Result<()> {
    let (lo, hi) = (joint.limit.lower, joint.limit.upper);
    if lo > hi {
        return Err(urdf_err(
            joint_el(&joint.name),
            format!("limit lower = {lo} is above upper = {hi}"),
        ));
    }
    Ok(())
}

/// A moving joint's velocity and effort limits, `None` where the URDF gives none (URDF
/// readers write 0 for a missing attribute); a negative or non-finite one is refused.
pub(crate) fn rate_limits(joint: &urdf_rs::Joint) -> Result<(Option<f64>, Option<f64>)> {
    let (v, e) = (joint.limit.velocity, joint.limit.effort);
    for (what, x) in [("velocity", v), ("effort", e)] {
        if !x.is_finite() || x < 0.0 {
            return Err(urdf_err(
                joint_el(&joint.name),
                format!("limit {what} = {x} must be finite and >= 0"),
            ));
        }
    }
    Ok(((v > 0.0).then_some(v), (e > 0.0).then_some(e)))
}

/// A moving joint with `<mimic>` would be simulated as an independent joint, which it is
/// not: refused (joints that are locked anyway, off the spatial chain's path, may mimic).
pub(crate) fn check_not_mimic(joint: &urdf_rs::Joint) -> Result<()> {
    if let Some(m) = &joint.mimic {
        return Err(urdf_err(
            joint_el(&joint.name),
            format!(
                "mimics joint '{}'; mimic joints are not supported (they would be simulated as independent)",
                m.joint
            ),
        ));
    }
    Ok(())
}

/// Relative tolerance of the inertia checks (rounding of the written digits).
const INERTIA_TOLERANCE: f64 = 1e-9;

/// A link's mass and rotational inertia are physical: mass ≥ 0, the inertia tensor
/// positive semi-definite, and its principal moments satisfy the triangle inequality
/// (I₁ + I₂ ≥ I₃: a real mass distribution), so a bad link is named here, not later as a
/// singular mass matrix or a diverging controller.
pub(crate) fn check_inertia(element: &str, mass: f64, i: &urdf_rs::Inertia) -> Result<()> {
    if mass < 0.0 {
        return Err(urdf_err(element, format!("mass {mass} is negative")));
    }
    let m = nalgebra::Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let e = m.symmetric_eigenvalues();
    let scale = e.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let tol = INERTIA_TOLERANCE * scale;
    let min = e.iter().copied().fold(f64::INFINITY, f64::min);
    if min < -tol {
        return Err(urdf_err(
            element,
            format!("inertia is not positive semi-definite (smallest principal moment {min:e})"),
        ));
    }
    let (a, b, c) = (e[0], e[1], e[2]);
    for (x, y, z) in [(a, b, c), (b, c, a), (c, a, b)] {
        if x + y < z - tol {
            return Err(urdf_err(
                element,
                format!(
                    "inertia violates the triangle inequality: principal moments {x:e} + {y:e} < {z:e}"
                ),
            ));
        }
    }
    Ok(())
}
