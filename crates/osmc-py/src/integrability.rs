//! `osmc.integrability`: osmc-core's Frobenius check of span(A Jᵀ) (the twist) over sampled
//! configurations of a planar or spatial chain, with the GIL released.

use crate::convert::{boxes, finite, non_negative, rows};
use crate::errors::{SignalCheck, to_py, value_error};
use osmc_core::control::registry::RegistryRobot;
use osmc_core::coords::Metric;
use osmc_core::integrability::{IntegrabilityReport, survey};
use osmc_core::sampling::{SamplingOptions, sample_configurations_until};
use osmc_core::{OsmcError, RobotModel, RobotVisitor, Task};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Where the configurations of a survey come from.
enum Source {
    Sampled(SamplingOptions),
    Given(Vec<f64>),
}

fn run<R: RobotModel>(
    robot: &R,
    task: &Task,
    metric: Metric,
    source: Source,
    check: &SignalCheck,
) -> osmc_core::Result<IntegrabilityReport> {
    let qs = match source {
        Source::Given(q) => q,
        Source::Sampled(mut opts) => {
            // The joint box: the caller's, else the robot's limits ([−π, π] where none).
            if opts.bounds.is_none() {
                opts.bounds = Some(robot.sampling_box());
            }
            let stop = || check.stop();
            sample_configurations_until(robot, task, &opts, &stop)?
        }
    };
    survey(robot, task, metric, &qs)
}

/// Do exact orthogonal self-motion coordinates exist for ``chain``, ``task`` and the metric
/// A? The *twist* of the distribution span(A Jᵀ) at ``samples`` configurations drawn by the
/// sampler (``chain.sample_configurations``: inside ``bounds`` — default [−π, π] for a
/// PlanarChain, the URDF's joint limits for a SpatialChain — with σ_min(J) ≥ ``threshold``,
/// seeded by ``seed``), or at the rows of ``configurations`` (k × n) when given.
///
/// The level sets of coordinates ξ with J A Nᵀ = 0 are integral manifolds of span(A Jᵀ),
/// which by Frobenius' theorem (thesis Thm. 1) exist exactly where that distribution is
/// involutive: the twist — the largest A⁻¹-norm of the part of a Lie bracket of an
/// A⁻¹-orthonormal frame normal to it — is 0 there (always for one task coordinate) and
/// > 0 where no exact coordinates exist (generically for m ≥ 2, e.g. a pose task: the
/// thesis's sec. 4.2.1 Observation 3 applies Frobenius to ker J instead).
///
/// Args:
///     chain: an ``osmc.PlanarChain`` or ``osmc.SpatialChain``.
///     task: the task string (``"x"``, ``"xy"``, ``"pose"``, …).
///     metric: ``"inverse_mass"`` (A = M⁻¹) or ``"identity"`` (A = I).
///     samples, seed, bounds, threshold: the sampler's count (≥ 1), seed, joint box (n × 2)
///         and σ_min threshold.
///     configurations: configurations to survey instead of sampling, shape (k, n).
///
/// Returns:
///     dict with ``task``, ``metric``, ``samples``, ``median``, ``p95``, ``max`` (the twist),
///     ``involutive`` (``max <= 1e-6``) and ``recommendation`` (which controller to use).
///
/// Raises:
///     OsmcValueError: a bad argument, named (unknown metric, samples ≤ 0, not a chain, a
///         task the chain lacks, bounds of the wrong shape).
///     OsmcNumericalError: J singular at a given configuration (the message says which).
///
/// Example:
///     >>> arm = osmc.PlanarChain([1/3, 1/3, 1/3])
///     >>> osmc.integrability(arm, "x", samples=10)["involutive"]
///     True
///     >>> r = osmc.integrability(arm, "xy", metric="identity", samples=10)
///     >>> r["involutive"], r["median"] > 0.1
///     (False, True)
#[pyfunction]
#[pyo3(signature = (chain, task, metric="inverse_mass", samples=100, seed=1, bounds=None, threshold=1e-3, configurations=None))]
#[allow(clippy::too_many_arguments)]
pub fn integrability<'py>(
    py: Python<'py>,
    chain: &Bound<'py, PyAny>,
    task: &str,
    metric: &str,
    samples: i64,
    seed: i64,
    bounds: Option<&Bound<'py, PyAny>>,
    threshold: f64,
    configurations: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let robot = crate::robot::robot_of(chain)?;
    let n = robot.dof();
    let metric = match metric {
        "inverse_mass" => Metric::InverseMass,
        "identity" => Metric::Identity,
        other => {
            return Err(value_error(format!(
                "metric: expected \"inverse_mass\" or \"identity\", got {other:?}"
            )));
        }
    };
    if samples <= 0 {
        return Err(value_error(format!(
            "samples: expected a positive integer, got {samples}"
        )));
    }
    let t = Task::parse(task).map_err(to_py)?;
    let source = match configurations {
        Some(c) => Source::Given(rows(c, "configurations", n)?.1),
        None => Source::Sampled(SamplingOptions {
            count: samples as usize,
            threshold: finite(threshold, "threshold")?,
            bounds: match bounds {
                Some(b) => Some(boxes(b, "bounds", n, false)?),
                None => None,
            },
            region: None,
            seed: non_negative(seed, "seed")? as u64,
            max_draws: None,
        }),
    };
    let check = SignalCheck::default();
    struct Survey<'a> {
        task: &'a Task,
        metric: Metric,
        source: Source,
        check: &'a SignalCheck,
    }
    impl RobotVisitor for Survey<'_> {
        type Output = osmc_core::Result<IntegrabilityReport>;
        fn visit<R: RegistryRobot>(self, robot: &R) -> Self::Output {
            run(robot, self.task, self.metric, self.source, self.check)
        }
    }
    let survey = Survey {
        task: &t,
        metric,
        source,
        check: &check,
    };
    let res = py.detach(|| robot.visit(survey));
    let report = match res {
        Ok(r) => r,
        Err(OsmcError::Interrupted { .. }) => return Err(check.error()),
        Err(e) => return Err(to_py(e)),
    };
    let d = PyDict::new(py);
    d.set_item("task", &report.task)?;
    d.set_item("metric", report.metric.name())?;
    d.set_item("samples", report.samples)?;
    d.set_item("median", report.median)?;
    d.set_item("p95", report.p95)?;
    d.set_item("max", report.max)?;
    d.set_item("involutive", report.involutive)?;
    d.set_item("recommendation", report.recommendation)?;
    Ok(d)
}
