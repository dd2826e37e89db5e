//! Trained coordinate models (.safetensors, docs/weights.md) for scenarios, loaded with the
//! core's `load_weights` and checked against the scenario's robot and task.

use crate::error::{SimError, SimResult};
use osmc_core::coords::{Coordinates, Domain, load_weights};
use osmc_core::{RobotModel, Task};
use std::path::Path;

/// Relative tolerance when comparing the model's robot parameters with the scenario's.
pub use osmc_core::robot::RECORD_MATCH_RTOL as ROBOT_MATCH_RTOL;

/// Absolute tolerance (m) on a spatial model's reference tip position.
pub use osmc_core::robot::RECORD_MATCH_ATOL_M as ROBOT_MATCH_ATOL_M;

/// Loads a model and checks it is for this robot and task (osmc-core's
/// [`ModelMetadata::check_use`](osmc_core::coords::ModelMetadata::check_use): the same task,
/// links, joints, tip and gravity, as Python's controllers check); returns the coordinates and the domain stored
/// in the model (if any).
pub fn load<R: RobotModel>(
    path: &Path,
    robot: &R,
    task: &Task,
) -> SimResult<(Coordinates, Option<Domain>)> {
    let file = path.display().to_string();
    if !path.exists() {
        return Err(SimError::bad(&file, "coordinates.model", "file not found"));
    }
    let (mlp, meta) =
        load_weights(path).map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
    meta.check_use(robot, task)
        .map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
    if let Some(d) = &meta.domain {
        // A model's domain was validated against its own n on loading; n matches here.
        d.validate(robot.dof(), task.dim())
            .map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
    }
    Ok((Coordinates::from(mlp), meta.domain))
}

/// A human-readable description of a model file: its metadata.
pub fn describe(path: &Path) -> SimResult<String> {
    use std::fmt::Write;
    let file = path.display().to_string();
    if !path.exists() {
        return Err(SimError::bad(&file, "model", "file not found"));
    }
    let (mlp, meta) = load_weights(path).map_err(|e| SimError::bad(&file, "model", e))?;
    let mut s = String::new();
    let _ = writeln!(s, "model        {file}");
    let _ = writeln!(s, "format       {}", meta.format_version);
    match &meta.robot {
        osmc_core::coords::RobotRecord::Planar(r) => {
            let _ = writeln!(
                s,
                "robot        {} joints, gravity {} m/s^2",
                r.lengths.len(),
                r.gravity
            );
            let _ = writeln!(s, "  lengths    {:?}", r.lengths);
            let _ = writeln!(s, "  masses     {:?}", r.masses);
            let _ = writeln!(s, "  com        {:?}", r.com);
            let _ = writeln!(s, "  inertia    {:?}", r.inertia);
        }
        osmc_core::coords::RobotRecord::Spatial(r) => {
            let _ = writeln!(
                s,
                "robot        spatial, {} joints, gravity {} m/s^2",
                r.joint_names.len(),
                r.gravity
            );
            let _ = writeln!(s, "  urdf       {}", r.urdf);
            let _ = writeln!(s, "  tip        {}", r.tip);
            let _ = writeln!(s, "  joints     {:?}", r.joint_names);
        }
    }
    let _ = writeln!(s, "task         {}", meta.task);
    let _ = writeln!(s, "metric       {}", meta.metric.name());
    let _ = writeln!(s, "architecture {:?} ({})", mlp.sizes(), meta.activation);
    match &meta.normalisation {
        Some(nm) => {
            let _ = writeln!(s, "normalise    {nm:?}");
        }
        None => {
            let _ = writeln!(s, "normalise    none");
        }
    }
    match &meta.domain {
        Some(d) => {
            let _ = writeln!(
                s,
                "domain       q in [{:?}, {:?}], sigma_min(J) >= {}, task region {:?} .. {:?}",
                d.q_min, d.q_max, d.min_sigma, d.task_min, d.task_max
            );
        }
        None => {
            let _ = writeln!(s, "domain       none recorded");
        }
    }
    let training = serde_json::to_string_pretty(&meta.training).unwrap_or_default();
    let _ = writeln!(s, "training     {training}");
    Ok(s)
}
