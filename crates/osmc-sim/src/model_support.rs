//! Trained coordinate models (.safetensors, docs/weights.md) for scenarios, loaded with the
//! core's `load_weights` and checked against the scenario's robot and task.

use crate::error::{SimError, SimResult};
use osmc_core::coords::{Coordinates, Domain, load_weights};
use osmc_core::{PlanarChain, Task};
use std::path::Path;

/// Relative tolerance when comparing the model's robot parameters with the scenario's.
pub const ROBOT_MATCH_RTOL: f64 = 1e-6;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= ROBOT_MATCH_RTOL * a.abs().max(b.abs()).max(1e-12)
}

/// Loads a model and checks it is for this robot (same links and gravity) and task; returns
/// the coordinates and the domain stored in the model (if any).
pub fn load(
    path: &Path,
    chain: &PlanarChain,
    task: &Task,
) -> SimResult<(Coordinates, Option<Domain>)> {
    let file = path.display().to_string();
    if !path.exists() {
        return Err(SimError::bad(&file, "coordinates.model", "file not found"));
    }
    let (mlp, meta) =
        load_weights(path).map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
    let mchain = meta
        .chain()
        .map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
    let mtask = meta
        .task_space()
        .map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
    if mtask != *task {
        return Err(SimError::bad(
            &file,
            "coordinates.model",
            format!(
                "model is for task {:?}, the scenario's robot.task is {:?}",
                mtask.to_string(),
                task.to_string()
            ),
        ));
    }
    if mchain.dof() != chain.dof() {
        return Err(SimError::bad(
            &file,
            "coordinates.model",
            format!(
                "model is for a {}-joint robot, the scenario's robot has {}",
                mchain.dof(),
                chain.dof()
            ),
        ));
    }
    for (i, (a, b)) in mchain.links().iter().zip(chain.links()).enumerate() {
        let pairs = [
            ("length", a.length, b.length),
            ("mass", a.mass, b.mass),
            ("com x", a.com[0], b.com[0]),
            ("com y", a.com[1], b.com[1]),
            ("inertia", a.inertia, b.inertia),
        ];
        for (what, x, y) in pairs {
            if !close(x, y) {
                return Err(SimError::bad(
                    &file,
                    "coordinates.model",
                    format!(
                        "model is for another robot: link {} {what} {x} vs {y} in the scenario",
                        i + 1
                    ),
                ));
            }
        }
    }
    if !close(mchain.gravity(), chain.gravity()) {
        return Err(SimError::bad(
            &file,
            "coordinates.model",
            format!(
                "model was trained with gravity {} but the scenario uses {}",
                mchain.gravity(),
                chain.gravity()
            ),
        ));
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
    let r = &meta.robot;
    let _ = writeln!(s, "model        {file}");
    let _ = writeln!(s, "format       {}", meta.format_version);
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

/// Loads a model for a spatial chain: the task and the number of joints must match.
/// The weights format (docs/weights.md) records a planar robot's links only, so the
/// robot itself cannot be compared yet, and the recorded domain (a planar joint box and
/// task region) is not watched on a spatial chain.
pub fn load_for_spatial(
    path: &Path,
    chain: &osmc_core::spatial::SpatialChain,
    task: &Task,
) -> SimResult<(Coordinates, Option<Domain>)> {
    let file = path.display().to_string();
    if !path.exists() {
        return Err(SimError::bad(&file, "coordinates.model", "file not found"));
    }
    let (mlp, meta) =
        load_weights(path).map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
    let mtask = meta
        .task_space()
        .map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
    if mtask != *task {
        return Err(SimError::bad(
            &file,
            "coordinates.model",
            format!(
                "model is for task {:?}, the scenario's robot.task is {:?}",
                mtask.to_string(),
                task.to_string()
            ),
        ));
    }
    let n = osmc_core::RobotModel::dof(chain);
    if mlp.input_dim() != n {
        return Err(SimError::bad(
            &file,
            "coordinates.model",
            format!(
                "model takes {} joints, the scenario's robot has {n}",
                mlp.input_dim()
            ),
        ));
    }
    Ok((Coordinates::from(mlp), None))
}
