//! # osmc-sim
//!
//! Closed-loop simulation of the OSMC controllers (thesis chapter 6, §7.1): fixed-step RK4
//! of the robot dynamics (or of the first-order kinematic loop) under a controller chosen
//! by a TOML scenario, MCAP logs that Foxglove opens, and end-of-run metrics. The `osmc`
//! binary (src/bin/osmc.rs) is the command-line front end.
//!
//! Entry points: [`run_scenario_file`] / [`run_scenario`] with [`RunOptions`], returning a
//! [`RunResult`] (logged arrays via [`RunResult::array`], [`Metrics`], failure if any).

pub mod closed_loop;
pub mod coordinates;
pub mod error;
pub mod kin;
pub mod law;
pub mod log;
pub mod metrics;
pub mod model_support;
pub mod rk4;
pub mod run;
pub mod scenario;
pub mod urdf_support;

pub use error::{SimError, SimResult};
pub use metrics::Metrics;
pub use run::{RunOptions, RunResult, run_scenario, run_scenario_file};
pub use scenario::Scenario;
