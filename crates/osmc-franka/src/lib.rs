//! # osmc-franka
//!
//! Runs any torque controller of osmc inside the Franka torque loop, over the Franka Control
//! Interface (franka-rs: FCI v10 for the FR3, v5 for the Panda), against a robot or franka-sim
//! (docs/franka.md). The scenario is an osmc scenario: osmc-sim parses and builds it
//! (`osmc_sim::build::prepare`), re-pointed at the URDF the robot serves and at the robot's
//! initial configuration; the controller then runs on measured states
//! ([`osmc_sim::measured_loop::MeasuredLoop`]) inside franka-rs's 1 kHz callback:
//!
//! - [`robot_connection`]: connecting, the state, the robot's URDF;
//! - [`robot_model`]: the scenario on the robot (URDF, tip, gravity left to the robot, q₀);
//! - [`controller_setup`]: the controller and the torque limits built from them;
//! - [`torque_loop`]: the callback; [`torque_limits`]: effort and rate limits of the command;
//! - [`step_record`]: what each callback keeps and the MCAP log written from it;
//! - [`callback_timing`]: the callback-time distribution; [`run_summary`]: the run in numbers;
//! - [`move_to_start`]: the robot to the scenario's `initial.q0` first (`--move-to-start`);
//! - [`dry_run`]: everything but the commanding.
//!
//! A crate of its own so that the simulator (`osmc`, osmc-sim) builds without franka-rs.

#![warn(missing_docs)]

pub mod callback_timing;
pub mod controller_setup;
pub mod dry_run;
pub mod error;
pub mod move_to_start;
pub mod robot_connection;
pub mod robot_model;
pub mod run_summary;
pub mod step_record;
pub mod torque_limits;
pub mod torque_loop;

pub use controller_setup::FrankaController;
pub use error::{FrankaLoopError, Result};
