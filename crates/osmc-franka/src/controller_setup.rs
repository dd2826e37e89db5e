//! A scenario's controller set up for a Franka: the scenario re-pointed at the robot's URDF and
//! initial configuration ([`crate::robot_model::adapt_scenario`]), built and checked by
//! osmc-sim (`osmc_sim::build::prepare`: coordinates, controller, schedule — every refusal by
//! scenario field), and the torque limits read from the same URDF.

use crate::error::{FrankaLoopError, Result};
use crate::robot_model::{Adapted, FRANKA_DOF, RobotUrdf, adapt_scenario};
use crate::torque_limits::TorqueLimits;
use osmc_core::control::Command;
use osmc_core::spatial::SpatialChain;
use osmc_sim::measured_loop::MeasuredLoop;
use osmc_sim::{RunOptions, Scenario};
use std::path::Path;

/// Everything the torque loop runs.
#[derive(Debug)]
pub struct FrankaController {
    /// The controller on the schedule, stepped on measured states.
    pub lp: MeasuredLoop<SpatialChain>,
    /// The torque limits applied to every command.
    pub limits: TorqueLimits,
    /// The robot's URDF.
    pub urdf: RobotUrdf,
    /// The tip the task is measured at, and why.
    pub adapted: Adapted,
    /// The scenario as it runs on the robot.
    pub scenario: Scenario,
}

impl FrankaController {
    /// Builds the controller of `sc` on the robot described by `urdf`, starting at `q0`;
    /// `model` replaces `coordinates.model`, `tip` the tip link.
    pub fn new(
        sc: &Scenario,
        urdf: RobotUrdf,
        tip: Option<&str>,
        q0: &[f64],
        model: Option<&Path>,
    ) -> Result<Self> {
        let reg = sc
            .spec
            .controller
            .registration()
            .map_err(|e| FrankaLoopError::bad(format!("{}: controller.kind", sc.file), e))?;
        if reg.command != Command::Torque {
            return Err(FrankaLoopError::bad(
                format!("{}: controller.kind", sc.file),
                format!(
                    "{} commands joint velocities; the torque loop runs torque controllers",
                    reg.name
                ),
            ));
        }
        let (scenario, adapted) = adapt_scenario(sc, &urdf, tip, q0)?;
        let chain = osmc_sim::build::build_spatial(&scenario)?;
        if chain.dof() != FRANKA_DOF {
            return Err(FrankaLoopError::bad(
                "the robot's URDF",
                format!(
                    "{} moving joints up to {:?}, a Franka has {FRANKA_DOF}",
                    chain.dof(),
                    adapted.tip
                ),
            ));
        }
        let limits = TorqueLimits::from_model(chain.joint_limits(), chain.joint_names())?;
        let opts = RunOptions {
            model: model.map(Path::to_path_buf),
            ..RunOptions::default()
        };
        let prepared = osmc_sim::build::prepare(&scenario, &opts, chain)?;
        Ok(FrankaController {
            lp: MeasuredLoop::new(prepared),
            limits,
            urdf,
            adapted,
            scenario,
        })
    }

    /// m and r.
    pub fn dims(&self) -> (usize, usize) {
        let m = self.lp.task().dim();
        (m, FRANKA_DOF - m)
    }
}
