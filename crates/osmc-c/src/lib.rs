//! The C interface of osmc: robots read from URDF, self-motion coordinates (a trained model
//! or analytic ones) and every controller of osmc-core's registry behind opaque handles, for
//! C and C++ control stacks (libfranka, ros2_control). The header is `include/osmc.h`
//! (generated from this crate by cbindgen; `tests/header.rs` fails when it is stale).
//!
//! Conventions of every call:
//!
//! - A fallible call returns an [`OsmcStatus`] (`OSMC_STATUS_OK` = 0) and on failure leaves a
//!   message — naming the argument, the file or the parameter, with the numbers — for
//!   [`osmc_last_error_message`] on the calling thread.
//! - No panic crosses the boundary: each call runs inside `catch_unwind` and reports one as
//!   `OSMC_STATUS_PANIC`.
//! - `osmc_*_new`/`_from_*`/`_load`/`_analytic` hand out a handle through an out-pointer;
//!   `osmc_*_free` takes it back (NULL does nothing).
//! - [`osmc_controller_step`] allocates nothing and takes no lock; the other calls are
//!   set-up calls and may allocate.
//!
//! This crate converts only: the math is osmc-core's.

// A C ABI dereferences the caller's raw pointers and exports unmangled symbols, which the
// workspace's `unsafe_code = "deny"` forbids; here it is allowed. Every unsafe block is a
// pointer-to-reference conversion in `arguments.rs` or a call of one, with a SAFETY comment
// that names the caller's guarantee from the function's documented contract.
#![allow(unsafe_code)]
#![warn(missing_docs)]

pub mod arguments;
pub mod controller;
pub mod coordinates;
pub mod params;
pub mod robot;
pub mod status;

pub use controller::{
    OsmcCommand, OsmcController, osmc_controller_command, osmc_controller_dof,
    osmc_controller_free, osmc_controller_new, osmc_controller_setpoint_dim, osmc_controller_step,
    osmc_controller_x, osmc_controller_xi,
};
pub use coordinates::{
    OsmcCoordinates, osmc_coordinates_analytic, osmc_coordinates_dim, osmc_coordinates_free,
    osmc_coordinates_load,
};
pub use robot::{
    OsmcRobot, osmc_robot_dof, osmc_robot_free, osmc_robot_from_urdf_file,
    osmc_robot_from_urdf_string, osmc_robot_task_vector,
};
pub use status::{OsmcStatus, osmc_last_error_message, osmc_status_name};
