//! `OsmcController`: a controller of osmc-core's registry (`control::REGISTRY`), built by name
//! on a robot with optional coordinates, and its one step. The step only converts: it views
//! the caller's arrays as slices, calls `Controller::step` and copies the command out, so it
//! allocates nothing and takes no lock (the controller's workspace was preallocated when it
//! was built).

use crate::arguments::{
    check_out, give, handle, handle_mut, numbers, numbers_out, optional_text, take_back, text,
};
use crate::coordinates::OsmcCoordinates;
use crate::params::set_json;
use crate::robot::OsmcRobot;
use crate::status::{CResult, Failure, OsmcStatus, guard};
use osmc_core::control::registry::RegistryRobot;
use osmc_core::control::{self, Command, Controller, ControllerSpec, Setpoint, State};
use osmc_core::{RobotVisitor, Task};
use std::ffi::c_char;

/// A controller with its preallocated workspace. Not thread-safe: one thread steps it at a
/// time (it may move between threads).
#[derive(Debug)]
pub struct OsmcController {
    ctl: Box<dyn Controller>,
    /// The set-point velocity and acceleration used when the caller passes NULL.
    zeros: Vec<f64>,
    /// Set while a step runs: still set afterwards only if the step panicked, and then the
    /// workspace may be half-written, so further steps are refused.
    stepping: bool,
}

/// What a controller's command is.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OsmcCommand {
    /// Joint torques τ (N·m).
    Torque = 0,
    /// Joint velocities q̇ (rad/s).
    Velocity = 1,
}

/// Builds the registered controller `name` (`"projected_osmc"`, `"cartesian_impedance"`,
/// `"operational_space"`, `"augmented_impedance"`, …; docs/controllers.md) for `robot` and the
/// task `task` (`"pose"`, `"xyz"`, `"xy"`, …).
///
/// `coords` (NULL for none) are the self-motion coordinates, needed by the OSMC controllers;
/// a trained model is checked against the robot and the task. `params_json` (NULL or `""`
/// for none) is a JSON object of the controller's declared parameters, the keys of a
/// scenario's `[controller]` table: `{"stiffness": [1500, 1500, 1500, 150, 150, 150],
/// "damping_ratio": 0.7}`; joint lists are joint numbers 1..=n. A parameter not given takes
/// its declared default. On success `*out` holds the controller, to be freed with
/// `osmc_controller_free`; `robot` and `coords` may be freed at once.
///
/// Errors: `OSMC_STATUS_UNKNOWN_NAME` (the message lists the controllers),
/// `OSMC_STATUS_INVALID_ARGUMENT` for a task, a parameter or missing coordinates (the
/// message names the parameter), `OSMC_STATUS_MODEL_MISMATCH` for a model made for another
/// robot or task.
///
/// # Safety
/// `robot` is NULL or a live robot; `coords` is NULL or live coordinates; `name`, `task` and
/// `params_json` are NULL or NUL-terminated strings; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_controller_new(
    name: *const c_char,
    robot: *const OsmcRobot,
    coords: *const OsmcCoordinates,
    task: *const c_char,
    params_json: *const c_char,
    out: *mut *mut OsmcController,
) -> OsmcStatus {
    guard(|| {
        check_out(out, "out")?;
        // SAFETY: the caller's guarantees for each pointer (`coords` may be NULL).
        let (name, robot, coords, task, json) = unsafe {
            (
                text(name, "name")?,
                handle(robot, "robot")?,
                coords.as_ref(),
                text(task, "task")?,
                optional_text(params_json, "params_json")?,
            )
        };
        let reg = control::registration(name)?;
        let mut spec = ControllerSpec::new(Task::parse(task)?);
        set_json(reg, &mut spec, json.unwrap_or(""), robot.robot.dof())?;
        let ctl = robot.robot.visit(Build {
            name,
            coords,
            spec: &spec,
        })?;
        let value = OsmcController {
            zeros: vec![0.0; ctl.setpoint_dim()],
            ctl,
            stepping: false,
        };
        // SAFETY: `out` passed check_out and is writable (the caller's guarantee).
        unsafe { give(out, value) };
        Ok(())
    })
}

struct Build<'a> {
    name: &'a str,
    coords: Option<&'a OsmcCoordinates>,
    spec: &'a ControllerSpec,
}

impl RobotVisitor for Build<'_> {
    type Output = CResult<Box<dyn Controller>>;
    fn visit<R: RegistryRobot>(self, robot: &R) -> Self::Output {
        if let Some(c) = self.coords {
            c.check_for(robot, &self.spec.task)?;
        }
        Ok(control::build(
            self.name,
            robot,
            self.coords.map(|c| &c.coords),
            self.spec,
        )?)
    }
}

/// One control step: the measured joint angles `q` and velocities `qd` (n each) and the
/// set point — position `pos`, velocity `vel`, acceleration `acc`, each m =
/// `osmc_controller_setpoint_dim` long, task coordinates first (positions in m, orientation
/// as a rotation vector in rad), then ξ or the posture joints — in; the command (`n_out` = n
/// torques or joint velocities, `osmc_controller_command`) written to `command_out`. `vel`
/// and `acc` may be NULL for zero. Allocates nothing and takes no lock: call it from the
/// real-time loop.
///
/// Errors: `OSMC_STATUS_DIMENSION_MISMATCH` (the message has both lengths),
/// `OSMC_STATUS_NON_FINITE` (the array and the index), `OSMC_STATUS_NUMERICAL` (a singular
/// matrix at this state); `command_out` is then left as it was.
///
/// # Safety
/// `ctrl` is NULL or a live controller that no other thread uses during the call; `q` and
/// `qd` point to `n` numbers, `pos` (and `vel`, `acc` unless NULL) to `m`, `command_out` to
/// `n_out` writable numbers that overlap none of the inputs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_controller_step(
    ctrl: *mut OsmcController,
    q: *const f64,
    qd: *const f64,
    n: usize,
    pos: *const f64,
    vel: *const f64,
    acc: *const f64,
    m: usize,
    command_out: *mut f64,
    n_out: usize,
) -> OsmcStatus {
    guard(|| {
        // SAFETY: the caller's guarantees for each pointer.
        let (c, q, qd, pos, out) = unsafe {
            (
                handle_mut(ctrl, "ctrl")?,
                numbers(q, n, "q")?,
                numbers(qd, n, "qd")?,
                numbers(pos, m, "pos")?,
                numbers_out(command_out, n_out, "command_out")?,
            )
        };
        // SAFETY: as above; NULL stands for zeros of the controller's set-point length.
        let (vel, acc) = unsafe {
            (
                or_zeros(vel, m, &c.zeros, "vel")?,
                or_zeros(acc, m, &c.zeros, "acc")?,
            )
        };
        if c.stepping {
            return Err(Failure {
                status: OsmcStatus::Panic,
                message: format!(
                    "{}: a previous step panicked; build a new controller",
                    c.ctl.name()
                ),
            });
        }
        let dof = c.ctl.dof();
        if n_out != dof {
            return Err(Failure::dimension("command_out", dof, n_out));
        }
        c.stepping = true;
        let stepped = c.ctl.step(State { q, qd }, Setpoint { pos, vel, acc });
        c.stepping = false;
        stepped?;
        out.copy_from_slice(c.ctl.output().command);
        Ok(())
    })
}

/// The caller's array, or the controller's zeros for NULL.
///
/// # Safety
/// As for [`numbers`].
unsafe fn or_zeros<'a>(
    ptr: *const f64,
    m: usize,
    zeros: &'a [f64],
    what: &str,
) -> CResult<&'a [f64]> {
    match ptr.is_null() {
        true => Ok(zeros),
        // SAFETY: the caller's guarantee, passed on.
        false => unsafe { numbers(ptr, m, what) },
    }
}

/// Which of the last step's quantities a copy-out call reads.
#[derive(Clone, Copy)]
enum Output {
    X,
    Xi,
}

/// Copies x or ξ of the last step out.
///
/// # Safety
/// `ctrl` is NULL or a live controller; `out` is NULL or points to `len` writable numbers.
unsafe fn copy_output(
    ctrl: *const OsmcController,
    which: Output,
    out: *mut f64,
    len: usize,
) -> OsmcStatus {
    guard(|| {
        // SAFETY: this function's contract, the exported callers' guarantees.
        let (c, out) = unsafe { (handle(ctrl, "ctrl")?, numbers_out(out, len, "out")?) };
        let view = c.ctl.output();
        let (name, v) = match which {
            Output::X => ("x", view.x),
            Output::Xi => ("xi", view.xi),
        };
        let v = v.ok_or_else(|| {
            Failure::invalid(format!(
                "{}: its law does not evaluate {name}",
                c.ctl.name()
            ))
        })?;
        if v.len() != len {
            return Err(Failure::dimension(name, v.len(), len));
        }
        out.copy_from_slice(v);
        Ok(())
    })
}

/// The task vector x of the last step (m = the task's dimension), as the controller
/// evaluated it; zeros before the first step. Errors: `OSMC_STATUS_INVALID_ARGUMENT` when
/// the controller's law does not evaluate x, `OSMC_STATUS_DIMENSION_MISMATCH` for a wrong
/// `len`.
///
/// # Safety
/// `ctrl` is NULL or a live controller; `out` points to `len` writable numbers.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_controller_x(
    ctrl: *const OsmcController,
    out: *mut f64,
    len: usize,
) -> OsmcStatus {
    // SAFETY: the caller's guarantees, passed on.
    unsafe { copy_output(ctrl, Output::X, out, len) }
}

/// The self-motion coordinates ξ of the last step (r), as `osmc_controller_x` for x: the
/// set point that holds the current ξ.
///
/// # Safety
/// `ctrl` is NULL or a live controller; `out` points to `len` writable numbers.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_controller_xi(
    ctrl: *const OsmcController,
    out: *mut f64,
    len: usize,
) -> OsmcStatus {
    // SAFETY: the caller's guarantees, passed on.
    unsafe { copy_output(ctrl, Output::Xi, out, len) }
}

/// n, the controller's number of joints (the length of q, qd and the command); 0 for NULL.
///
/// # Safety
/// `ctrl` is NULL or a live controller.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_controller_dof(ctrl: *const OsmcController) -> usize {
    // SAFETY: the caller's guarantee.
    unsafe { ctrl.as_ref() }.map_or(0, |c| c.ctl.dof())
}

/// m, the length of each set-point array of `osmc_controller_step`; 0 for NULL.
///
/// # Safety
/// `ctrl` is NULL or a live controller.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_controller_setpoint_dim(ctrl: *const OsmcController) -> usize {
    // SAFETY: the caller's guarantee.
    unsafe { ctrl.as_ref() }.map_or(0, |c| c.ctl.setpoint_dim())
}

/// What the controller's command is (torques or joint velocities), in `*out`.
///
/// # Safety
/// `ctrl` is NULL or a live controller; `out` is NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_controller_command(
    ctrl: *const OsmcController,
    out: *mut OsmcCommand,
) -> OsmcStatus {
    guard(|| {
        // SAFETY: the caller's guarantees.
        let (c, out) = unsafe {
            (
                handle(ctrl, "ctrl")?,
                out.as_mut()
                    .ok_or_else(|| Failure::invalid("out: NULL where the command kind goes"))?,
            )
        };
        *out = match c.ctl.command() {
            Command::Torque => OsmcCommand::Torque,
            Command::Velocity => OsmcCommand::Velocity,
        };
        Ok(())
    })
}

/// Frees a controller; NULL does nothing.
///
/// # Safety
/// `ctrl` is NULL or a controller from this library, not freed before nor used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn osmc_controller_free(ctrl: *mut OsmcController) {
    // SAFETY: the caller's guarantee.
    unsafe { take_back(ctrl) }
}
