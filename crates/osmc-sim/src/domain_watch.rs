//! Watching a run against the coordinate model's domain (the joint box, σ_min threshold and
//! task region it was trained on, stored in its metadata): learned coordinates are only
//! trustworthy there, so a run that leaves it says so — a flag on every `/state` sample, a
//! summary in the metrics (first exit, time outside, the bound that was crossed), and, when
//! the scenario sets `limits.stop_outside_domain`, the end of the run.

use osmc_core::coords::{Domain, DomainProbe, DomainViolation};
use osmc_core::{Result, RobotModel, Task};
use serde::Serialize;

/// What the metrics report about the domain (absent when the coordinates have none).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct DomainReport {
    /// True while every checked state lay inside the domain.
    pub stayed_inside: bool,
    /// Time (s) of the first state outside, if any.
    pub first_exit: Option<f64>,
    /// The bound crossed at the first exit (e.g. "q2 = 2.61 rad outside the model's joint box
    /// [-1.5, 2.0]").
    pub first_reason: Option<String>,
    /// Simulated time spent outside (s), counted on the integration grid.
    pub time_outside: f64,
}

/// Checks states against a [`Domain`] on the run's robot (the core's [`DomainProbe`]: the
/// joint box, σ_min of the task rows, the task region) and accumulates a [`DomainReport`].
#[derive(Debug)]
pub(crate) struct DomainWatch<R: RobotModel> {
    domain: Domain,
    probe: Box<DomainProbe<R>>,
    report: DomainReport,
    /// Whether the last observed state was inside.
    pub inside: bool,
}

impl<R: RobotModel> DomainWatch<R> {
    /// A watch of `domain` for `task` on `robot` (refuses an axis the robot lacks).
    pub(crate) fn new(domain: Domain, robot: &R, task: &Task) -> Result<Self> {
        Ok(DomainWatch {
            domain,
            probe: Box::new(DomainProbe::new(robot, task)?),
            report: DomainReport {
                stayed_inside: true,
                first_exit: None,
                first_reason: None,
                time_outside: 0.0,
            },
            inside: true,
        })
    }

    /// Observes the state at time `t`, held for `dt` seconds; returns the violation if
    /// `q` lies outside. Allocates only on the first exit (the message).
    pub(crate) fn observe(
        &mut self,
        t: f64,
        dt: f64,
        q: &[f64],
    ) -> Result<Option<DomainViolation>> {
        let v = self.probe.check(&self.domain, q)?;
        self.inside = v.is_none();
        if let Some(v) = &v {
            self.report.time_outside += dt;
            if self.report.first_exit.is_none() {
                self.report.stayed_inside = false;
                self.report.first_exit = Some(t);
                self.report.first_reason = Some(v.to_string());
            }
        }
        Ok(v)
    }

    pub(crate) fn report(&self) -> DomainReport {
        self.report.clone()
    }
}
