//! `OsmcRobot`: a robot model read from a URDF (file or text), planar or spatial as
//! osmc-core's `AnyRobot` decides, and the set-up calls a C caller needs of it (n, and the
//! task vector x(q) to place set points).

use crate::arguments::{
    check_out, give, handle, numbers, numbers_out, optional_text, take_back, text,
};
use crate::status::{CResult, Failure, OsmcStatus, guard};
use osmc_core::{AnyRobot, RobotVisitor, Task};
use std::ffi::c_char;
use std::path::Path;

/// A robot model (immutable; may be shared between threads and controllers).
#[derive(Debug)]
pub struct OsmcRobot {
    pub(crate) robot: AnyRobot,
}

/// Reads the robot a URDF file describes.
///
/// With `tip` (a link name) the robot is the spatial chain from the root to that link; with
/// `tip` NULL it is a planar chain if the file is one, else the spatial chain to the last
/// link. On success `*out` holds a new robot, to be freed with `osmc_robot_free`.
///
/// Errors: `OSMC_STATUS_FILE` for a file that cannot be read or is not a valid URDF (the
/// message names the file), `OSMC_STATUS_INVALID_ARGUMENT` for NULL `path` or `out`.
///
/// # Safety
/// `path` and `tip` are NULL or NUL-terminated strings; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_robot_from_urdf_file(
    path: *const c_char,
    tip: *const c_char,
    out: *mut *mut OsmcRobot,
) -> OsmcStatus {
    guard(|| {
        check_out(out, "out")?;
        // SAFETY: the caller's guarantee for `path` and `tip`.
        let (path, tip) = unsafe { (text(path, "path")?, optional_text(tip, "tip")?) };
        let robot = AnyRobot::from_urdf(Path::new(path), tip)?;
        // SAFETY: `out` passed check_out and is writable (the caller's guarantee).
        unsafe { give(out, OsmcRobot { robot }) };
        Ok(())
    })
}

/// `osmc_robot_from_urdf_file` on URDF text held in memory.
///
/// # Safety
/// `urdf` and `tip` are NULL or NUL-terminated strings; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_robot_from_urdf_string(
    urdf: *const c_char,
    tip: *const c_char,
    out: *mut *mut OsmcRobot,
) -> OsmcStatus {
    guard(|| {
        check_out(out, "out")?;
        // SAFETY: the caller's guarantee for `urdf` and `tip`.
        let (urdf, tip) = unsafe { (text(urdf, "urdf")?, optional_text(tip, "tip")?) };
        let robot = AnyRobot::parse_urdf(urdf, tip)?;
        // SAFETY: `out` passed check_out and is writable (the caller's guarantee).
        unsafe { give(out, OsmcRobot { robot }) };
        Ok(())
    })
}

/// Frees a robot; NULL does nothing. Controllers and coordinates made with it stay valid
/// (they hold their own copy).
///
/// # Safety
/// `robot` is NULL or a robot from this library, not freed before nor used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_robot_free(robot: *mut OsmcRobot) {
    // SAFETY: the caller's guarantee.
    unsafe { take_back(robot) }
}

/// n, the robot's number of joints; 0 for NULL.
///
/// # Safety
/// `robot` is NULL or a live robot from this library.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_robot_dof(robot: *const OsmcRobot) -> usize {
    // SAFETY: the caller's guarantee.
    unsafe { robot.as_ref() }.map_or(0, |r| r.robot.dof())
}

/// The task vector x(q) of `task` (`"pose"`, `"xyz"`, `"xy"`, …; m entries: positions in m,
/// orientation as the rotation vector log(R) in rad) at the joint angles `q` (n): the
/// quantity a controller's set point is compared with. A set-up call: it allocates.
///
/// Errors: `OSMC_STATUS_DIMENSION_MISMATCH` when `n` or `m` do not fit the robot and the
/// task, `OSMC_STATUS_NON_FINITE` for a NaN in `q`, `OSMC_STATUS_INVALID_ARGUMENT` for a
/// task the robot lacks.
///
/// # Safety
/// `robot` is NULL or a live robot; `task` is NULL or a NUL-terminated string; `q` points
/// to `n` numbers and `x_out` to `m` writable numbers (or NULL).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_robot_task_vector(
    robot: *const OsmcRobot,
    task: *const c_char,
    q: *const f64,
    n: usize,
    x_out: *mut f64,
    m: usize,
) -> OsmcStatus {
    guard(|| {
        // SAFETY: the caller's guarantees for each pointer.
        let (robot, task, q, x_out) = unsafe {
            (
                handle(robot, "robot")?,
                text(task, "task")?,
                numbers(q, n, "q")?,
                numbers_out(x_out, m, "x_out")?,
            )
        };
        let task = Task::parse(task)?;
        if m != task.dim() {
            return Err(Failure::dimension("x_out", task.dim(), m));
        }
        let x = robot.robot.visit(TaskVector { q, task: &task })?;
        x_out.copy_from_slice(&x);
        Ok(())
    })
}

struct TaskVector<'a> {
    q: &'a [f64],
    task: &'a Task,
}

impl RobotVisitor for TaskVector<'_> {
    type Output = CResult<Vec<f64>>;
    fn visit<R: osmc_core::control::registry::RegistryRobot>(self, robot: &R) -> Self::Output {
        let mut ws = robot.workspace();
        Ok(osmc_core::task_error::task_vector(
            robot, &mut ws, self.q, self.task,
        )?)
    }
}
