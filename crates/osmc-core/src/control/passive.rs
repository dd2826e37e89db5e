//! The passive "controller" τ = 0: the free chain, for energy-drift checks of the
//! integrator (the log's energy is conserved up to the integration error).

use crate::control::controller::{Command, Controller, Diagnostic, Setpoint, State, StepView};
use crate::control::params::Params;
use crate::control::registry::{NeedsCoordinates, Registration, build_fns};
use crate::coords::Coordinates;
use crate::error::{Result, check_vec};
use crate::robot::RobotModel;
use crate::task::Task;

/// τ = 0.
#[derive(Debug)]
pub struct Passive {
    task: Task,
    tau: Vec<f64>,
    dim: usize,
}

impl Passive {
    /// Zero torque for `chain`; `setpoint_dim` is what the caller will pass (ignored).
    pub fn new(chain: &impl RobotModel, task: Task, setpoint_dim: usize) -> Self {
        Passive {
            task,
            tau: vec![0.0; chain.dof()],
            dim: setpoint_dim,
        }
    }
}

impl Controller for Passive {
    fn name(&self) -> &'static str {
        REGISTRATION.name
    }
    fn command(&self) -> Command {
        Command::Torque
    }
    fn dof(&self) -> usize {
        self.tau.len()
    }
    fn task(&self) -> &Task {
        &self.task
    }
    fn setpoint_dim(&self) -> usize {
        self.dim
    }
    fn step(&mut self, state: State<'_>, _setpoint: Setpoint<'_>) -> Result<()> {
        check_vec("q", state.q, self.tau.len())
    }
    fn output(&self) -> StepView<'_> {
        StepView {
            command: &self.tau,
            x: None,
            xi: None,
            sigma_min_ja: None,
            accelerations: None,
            self_motion_command: None,
        }
    }
    fn diagnostics(&self, _visit: &mut dyn FnMut(&'static str, Diagnostic<'_>)) {}
}

fn build<R: RobotModel>(
    chain: &R,
    _coords: Option<&Coordinates>,
    task: &Task,
    _params: &Params,
) -> Result<Box<dyn Controller>> {
    Ok(Box::new(Passive::new(chain, *task, task.dim())))
}

/// The registry row of the passive chain.
pub(crate) const REGISTRATION: Registration = Registration {
    name: "passive",
    aliases: &[],
    summary: "no control torque, τ = 0 (energy-drift checks)",
    command: Command::Torque,
    coordinates: NeedsCoordinates::No,
    trajectory: false,
    params: &[],
    build: build_fns!(build),
};
