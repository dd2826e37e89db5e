//! Watching a run against the coordinate model's domain (the joint box, σ_min threshold and
//! task region it was trained on, stored in its metadata): learned coordinates are only
//! trustworthy there, so a run that leaves it says so — a flag on every `/state` sample, a
//! summary in the metrics (first exit, time outside, the bound that was crossed), and, when
//! the scenario sets `limits.stop_outside_domain`, the end of the run.

use osmc_core::coords::{Domain, DomainProbe, DomainViolation};
use osmc_core::spatial::SpatialChain;
use osmc_core::{PlanarChain, Result, Task, Workspace};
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

/// Checks states against a [`Domain`] and accumulates a [`DomainReport`].
#[derive(Debug)]
pub(crate) struct DomainWatch {
    domain: Domain,
    robot: Probe,
    report: DomainReport,
    /// Whether the last observed state was inside.
    pub inside: bool,
}

/// What evaluates the bounds: the planar chain through [`Domain::check`] (as always), a
/// spatial chain through the core's [`DomainProbe`].
#[derive(Debug)]
enum Probe {
    Planar(Box<PlanarProbe>),
    Spatial(Box<DomainProbe<SpatialChain>>),
}

#[derive(Debug)]
struct PlanarProbe {
    chain: PlanarChain,
    task: Task,
    ws: Workspace,
}

impl DomainWatch {
    pub(crate) fn new(domain: Domain, chain: &PlanarChain, task: &Task) -> Self {
        Self::with_probe(
            domain,
            Probe::Planar(Box::new(PlanarProbe {
                ws: Workspace::new(chain),
                chain: chain.clone(),
                task: *task,
            })),
        )
    }

    /// A watch on a spatial chain (the domain's joint box, σ_min of the task rows and the
    /// task region, as on a planar chain).
    pub(crate) fn new_spatial(domain: Domain, chain: &SpatialChain, task: &Task) -> Result<Self> {
        Ok(Self::with_probe(
            domain,
            Probe::Spatial(Box::new(DomainProbe::new(chain, task)?)),
        ))
    }

    fn with_probe(domain: Domain, robot: Probe) -> Self {
        DomainWatch {
            domain,
            robot,
            report: DomainReport {
                stayed_inside: true,
                first_exit: None,
                first_reason: None,
                time_outside: 0.0,
            },
            inside: true,
        }
    }

    /// Observes the state at time `t`, held for `dt` seconds; returns the violation if
    /// `q` lies outside. Allocates only on the first exit (the message).
    pub(crate) fn observe(
        &mut self,
        t: f64,
        dt: f64,
        q: &[f64],
    ) -> Result<Option<DomainViolation>> {
        let v = match &mut self.robot {
            Probe::Planar(p) => {
                let PlanarProbe { chain, task, ws } = p.as_mut();
                self.domain.check(chain, ws, task, q)?
            }
            Probe::Spatial(p) => p.check(&self.domain, q)?,
        };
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
