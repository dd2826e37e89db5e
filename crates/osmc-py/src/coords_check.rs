//! Whether coordinates belong to the chain and the task they are used with: a trained model
//! by osmc-core's `ModelMetadata::check_use` (its task and robot record — for a spatial arm
//! the URDF's joint names, tip, gravity and reference numbers, for a planar chain the links
//! and gravity), the check the simulator makes when a scenario loads a model, so both refuse
//! the same things with the same message; analytic coordinates by their n and task.

use crate::coords::PyCoordinates;
use crate::errors::value_error;
use osmc_core::{RobotModel, Task};
use pyo3::prelude::*;

impl PyCoordinates {
    /// Refuses coordinates made for another robot, task or number of joints, naming them
    /// and what differs.
    pub(crate) fn check_for<R: RobotModel>(&self, robot: &R, task: &Task) -> PyResult<()> {
        let refuse = |reason: String| {
            Err(value_error(format!(
                "coordinates: {}: {reason}",
                self.label()
            )))
        };
        if let Some(meta) = &self.meta
            && let Err(e) = meta.check_use(robot, task)
        {
            return refuse(e.to_string());
        }
        if self.input_dim() != robot.dof() {
            return refuse(format!(
                "made for {} joints, this chain has {}",
                self.input_dim(),
                robot.dof()
            ));
        }
        if let Some(own) = self.task_space()
            && own != *task
        {
            return refuse(format!(
                "made for task {:?}, the controller's task is {:?}",
                own.to_string(),
                task.to_string()
            ));
        }
        Ok(())
    }
}
