//! `OsmcCoordinates`: self-motion coordinates ξ = φ(q) — a trained model read from a weight
//! file or a model directory (with its metadata, so a controller can check it is used with
//! the robot and task it was trained for), or analytic coordinates by name.

use crate::arguments::{check_out, give, handle, integers, take_back, text};
use crate::robot::OsmcRobot;
use crate::status::{CResult, OsmcStatus, guard};
use osmc_core::coords::{Coordinates, ModelMetadata, load_weights};
use osmc_core::{RobotModel, RobotVisitor, Task};
use std::ffi::c_char;

/// Self-motion coordinates (immutable; may be shared between controllers).
#[derive(Debug)]
pub struct OsmcCoordinates {
    pub(crate) coords: Coordinates,
    /// A trained model's metadata (its robot record and task), `None` for analytic ones.
    pub(crate) meta: Option<ModelMetadata>,
    /// The file or the name, for messages.
    pub(crate) label: String,
}

impl OsmcCoordinates {
    /// Refuses coordinates made for another robot or task: a model by its record (as a
    /// scenario's model is checked), any coordinates by their n. The message names them.
    pub(crate) fn check_for<R: RobotModel>(&self, robot: &R, task: &Task) -> CResult<()> {
        let refuse = |reason: String| osmc_core::OsmcError::ModelMismatch {
            reason: format!("coordinates {}: {reason}", self.label),
        };
        if let Some(meta) = &self.meta {
            meta.check_use(robot, task)
                .map_err(|e| refuse(e.to_string()))?;
        }
        if self.coords.input_dim() != robot.dof() {
            return Err(refuse(format!(
                "made for {} joints, the robot has {}",
                self.coords.input_dim(),
                robot.dof()
            ))
            .into());
        }
        Ok(())
    }
}

/// Reads a trained model: a `.safetensors` weight file, or a model directory holding
/// `model.safetensors` (docs/weights.md). On success `*out` holds new coordinates, to be
/// freed with `osmc_coordinates_free`.
///
/// Errors: `OSMC_STATUS_FILE` for a file that cannot be read or is malformed (the message
/// names the file or the tensor).
///
/// # Safety
/// `path` is NULL or a NUL-terminated string; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_coordinates_load(
    path: *const c_char,
    out: *mut *mut OsmcCoordinates,
) -> OsmcStatus {
    guard(|| {
        check_out(out, "out")?;
        // SAFETY: the caller's guarantee for `path`.
        let path = unsafe { text(path, "path")? };
        let (mlp, meta) = load_weights(path).map_err(|e| match e {
            // A weights error names the tensor; put the file in front.
            osmc_core::OsmcError::Weights { tensor, reason } => osmc_core::OsmcError::Weights {
                tensor: format!("{path}: {tensor}"),
                reason,
            },
            other => other,
        })?;
        let value = OsmcCoordinates {
            coords: Coordinates::from(mlp),
            meta: Some(meta),
            label: path.to_string(),
        };
        // SAFETY: `out` passed check_out and is writable (the caller's guarantee).
        unsafe { give(out, value) };
        Ok(())
    })
}

/// Analytic coordinates by name for `robot`: `"joint_subset"` (ξ = the listed joints),
/// `"joint_differences"`, and the ones the robot offers (`"swivel"`, the elbow angle of a
/// 7-DoF arm; `"two_link_inverse_mass_phi"` on a 2-link planar chain). `joints` lists joint
/// numbers 1..=n, as scenario files and Python write them; NULL (with `n_joints` 0) means
/// none.
///
/// Errors: `OSMC_STATUS_UNKNOWN_NAME` (the message lists the names this robot knows),
/// `OSMC_STATUS_INVALID_ARGUMENT` for a joint number out of range or listed twice.
///
/// # Safety
/// `robot` is NULL or a live robot; `name` is NULL or a NUL-terminated string; `joints` is
/// NULL or points to `n_joints` integers; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_coordinates_analytic(
    robot: *const OsmcRobot,
    name: *const c_char,
    joints: *const i64,
    n_joints: usize,
    out: *mut *mut OsmcCoordinates,
) -> OsmcStatus {
    guard(|| {
        check_out(out, "out")?;
        // SAFETY: the caller's guarantees for each pointer.
        let (robot, name, numbers) = unsafe {
            (
                handle(robot, "robot")?,
                text(name, "name")?,
                (!joints.is_null())
                    .then(|| integers(joints, n_joints, "joints"))
                    .transpose()?,
            )
        };
        let n = robot.robot.dof();
        let indices = numbers
            .map(|j| osmc_core::joint_numbers::joint_indices("joints", j, n))
            .transpose()?;
        let coords = robot.robot.visit(Analytic {
            name,
            joints: indices.as_deref(),
        })?;
        let value = OsmcCoordinates {
            coords,
            meta: None,
            label: name.to_string(),
        };
        // SAFETY: `out` passed check_out and is writable (the caller's guarantee).
        unsafe { give(out, value) };
        Ok(())
    })
}

struct Analytic<'a> {
    name: &'a str,
    joints: Option<&'a [usize]>,
}

impl RobotVisitor for Analytic<'_> {
    type Output = osmc_core::Result<Coordinates>;
    fn visit<R: osmc_core::control::registry::RegistryRobot>(self, robot: &R) -> Self::Output {
        Coordinates::analytic(self.name, robot, self.joints)
    }
}

/// r, the number of coordinates; 0 for NULL.
///
/// # Safety
/// `coords` is NULL or live coordinates from this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_coordinates_dim(coords: *const OsmcCoordinates) -> usize {
    // SAFETY: the caller's guarantee.
    unsafe { coords.as_ref() }.map_or(0, |c| c.coords.output_dim())
}

/// Frees coordinates; NULL does nothing. Controllers built with them stay valid.
///
/// # Safety
/// `coords` is NULL or coordinates from this library, not freed before nor used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_coordinates_free(coords: *mut OsmcCoordinates) {
    // SAFETY: the caller's guarantee.
    unsafe { take_back(coords) }
}
