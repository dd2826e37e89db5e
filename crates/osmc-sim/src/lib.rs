//! # osmc-sim
//!
//! Closed-loop simulation of the OSMC controllers (thesis chapter 6, §7.1): fixed-step RK4
//! of the robot dynamics (or of the first-order kinematic loop) under a controller chosen
//! by a TOML scenario, MCAP logs that Foxglove opens, and end-of-run metrics. The `osmc`
//! binary (src/bin/osmc.rs) is the command-line front end.
//!
//! A run is two steps: [`build::prepare`] turns a [`Scenario`] into a validated, typed run
//! (robot, coordinates, a controller from osmc-core's registry, initial state, schedule) and
//! the loop in [`run`] integrates, logs ([`fields::FIELDS`] names what) and measures it. Both
//! are generic over the robot ([`robot::SimRobot`]: a planar chain, or a spatial arm from
//! URDF with `robot.kind = "spatial"`); [`run_scenario`] picks the type once. A plant outside
//! osmc (a robot) runs the same prepared controller through [`measured_loop::MeasuredLoop`].
//!
//! Entry points (also for the Python binding `osmc.simulate(scenario, model=None, out=None)`):
//! [`run_scenario_file`] / [`run_scenario`] with [`RunOptions`] (model override, log path,
//! duration override, progress bar), returning a [`RunResult`]: the logged arrays via
//! [`RunResult::array`] (names in [`RunResult::FIELDS`], row-major samples × width), the
//! [`Metrics`] (serde; [`RunResult::metrics_json`]), the log path, and `failure` when the run
//! diverged (the arrays and the log then hold what was simulated). Bad input is an
//! `Err(SimError::BadInput)`; [`SimError::exit_code`] maps errors to the CLI's codes.

#![warn(missing_docs)]

pub mod build;
pub mod closed_loop;
pub mod controller_params;
pub mod coupling;
mod domain_watch;
pub mod error;
pub mod fields;
pub mod integrability;
pub mod interrupt;
mod kin;
pub mod limits;
pub mod log;
pub mod measured_loop;
pub mod metrics;
pub mod model_support;
pub mod output_file;
pub mod rk4;
pub mod robot;
pub mod robot_limits;
pub mod run;
pub mod scenario;
mod square;
pub mod sweep;
mod urdf_support;

pub use error::{SimError, SimResult};
pub use metrics::Metrics;
pub use run::{RunOptions, RunResult, run_scenario, run_scenario_file};
pub use scenario::Scenario;
pub use sweep::{Progress, SweepOptions, SweepResult, SweepRow, perturbed_configurations, sweep};
