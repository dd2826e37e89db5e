//! Trained coordinate models (.safetensors, docs/weights.md) for scenarios, loaded with the
//! core's `load_weights` and checked against the scenario's robot and task.

use crate::error::{SimError, SimResult};
use osmc_core::coords::{Coordinates, Domain, load_weights};
use osmc_core::{PlanarChain, Task};
use std::path::Path;

/// Relative tolerance when comparing the model's robot parameters with the scenario's.
pub const ROBOT_MATCH_RTOL: f64 = 1e-6;

/// Absolute tolerance (m) on a spatial model's reference tip position.
pub const ROBOT_MATCH_ATOL_M: f64 = 1e-6;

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

/// Loads a model for a spatial chain and checks it is for this robot and task: a spatial
/// record (docs/weights.md) with the scenario's tip, gravity and joints in order, and — when
/// the model pins its robot by numbers — the same tip position and diag M at the recorded
/// configuration (so an edited URDF under the same name is caught). Returns the coordinates
/// and the domain the model records (watched on the spatial chain as on a planar one).
pub fn load_for_spatial(
    path: &Path,
    chain: &osmc_core::spatial::SpatialChain,
    task: &Task,
) -> SimResult<(Coordinates, Option<Domain>)> {
    let file = path.display().to_string();
    let bad = |reason: String| SimError::bad(&file, "coordinates.model", reason);
    if !path.exists() {
        return Err(SimError::bad(&file, "coordinates.model", "file not found"));
    }
    let (mlp, meta) =
        load_weights(path).map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
    let mtask = meta
        .task_space()
        .map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
    if mtask != *task {
        return Err(bad(format!(
            "model is for task {:?}, the scenario's robot.task is {:?}",
            mtask.to_string(),
            task.to_string()
        )));
    }
    let Some(robot) = meta.robot.spatial() else {
        return Err(bad(format!(
            "model is for a planar {}-joint chain, the scenario's robot is spatial ({} joints, tip {:?})",
            meta.dof(),
            chain.dof(),
            chain.tip_name()
        )));
    };
    let n = chain.dof();
    if robot.joint_names.len() != n || mlp.input_dim() != n {
        return Err(bad(format!(
            "model is for a {}-joint robot (URDF {:?}), the scenario's robot has {n}",
            robot.joint_names.len(),
            robot.urdf
        )));
    }
    if robot.tip != chain.tip_name() {
        return Err(bad(format!(
            "model was trained with tip link {:?} (URDF {:?}), the scenario's tip is {:?}",
            robot.tip,
            robot.urdf,
            chain.tip_name()
        )));
    }
    if let Some((i, (a, b))) = robot
        .joint_names
        .iter()
        .zip(chain.joint_names())
        .enumerate()
        .find(|(_, (a, b))| a != b)
    {
        return Err(bad(format!(
            "model is for another robot: joint {} is {a:?} in the model (URDF {:?}) but {b:?} in the scenario",
            i + 1,
            robot.urdf
        )));
    }
    let g = chain.gravity().norm();
    if !close(robot.gravity, g) {
        return Err(bad(format!(
            "model was trained with gravity {} but the scenario uses {g}",
            robot.gravity
        )));
    }
    if let Some(r) = &robot.reference {
        use osmc_core::RobotModel;
        let mut ws = chain.workspace();
        let mut pose = vec![0.0; chain.pose_dim()];
        chain
            .tip_pose(&mut ws, &r.q, &mut pose)
            .map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
        for (k, (&a, &b)) in r.tip_position.iter().zip(&pose[..3]).enumerate() {
            if (a - b).abs() > ROBOT_MATCH_ATOL_M {
                return Err(bad(format!(
                    "model is for another robot (URDF {:?}): tip {} at the reference q is {a} m in the model, {b} m in the scenario",
                    robot.urdf,
                    ["x", "y", "z"][k]
                )));
            }
        }
        let mass = chain
            .mass_matrix(&mut ws, &r.q)
            .map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
        for (i, &a) in r.mass_diagonal.iter().enumerate() {
            let b = mass[(i, i)];
            if !close(a, b) {
                return Err(bad(format!(
                    "model is for another robot (URDF {:?}): M[{i},{i}] at the reference q is {a} in the model, {b} in the scenario",
                    robot.urdf
                )));
            }
        }
    }
    if let Some(d) = &meta.domain {
        // A model's domain was validated against its own n on loading; n matches here.
        d.validate(n, task.dim())
            .map_err(|e| SimError::bad(&file, "coordinates.model", e))?;
    }
    Ok((Coordinates::from(mlp), meta.domain))
}
