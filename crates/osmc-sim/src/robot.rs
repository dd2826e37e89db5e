//! The robots a scenario can simulate: any robot model of osmc-core's registry. Forward
//! dynamics, energies, the points the 3-D scene draws, analytic coordinates and the check
//! of a trained model's record are all [`RobotModel`](osmc_core::RobotModel) calls; the
//! loop ([`crate::closed_loop::ClosedLoop`]) and the build step are written once against
//! [`SimRobot`], and the model is picked once, from `robot.kind`, as an
//! [`AnyRobot`](osmc_core::AnyRobot) (`build::build_robot`).

use crate::error::SimError;
use osmc_core::control::registry::RegistryRobot;

/// A robot model the simulator runs: every model the controller registry serves.
pub trait SimRobot: RegistryRobot {}

impl<R: RegistryRobot> SimRobot for R {}

/// The error of a URDF that the planar reader refuses: with a hint at `robot.kind`.
pub(crate) fn planar_urdf_error(file: &str, e: String) -> SimError {
    let hint = if e.contains("planar") || e.contains("axis") || e.contains("mimic") {
        " (a spatial arm needs robot.kind = \"spatial\")"
    } else {
        ""
    };
    SimError::bad(file, "robot.urdf", format!("{e}{hint}"))
}
