//! `osmc integrability`: do exact orthogonal self-motion coordinates exist for a robot, a
//! task and a metric? The robot comes from a URDF (planar or spatial) or from a coordinate
//! model's record, the configurations from the core's sampler (thesis Algorithm 1), the
//! twist of span(A Jᵀ) from `osmc_core::integrability` (Frobenius; the math is there).

use crate::error::{SimError, SimResult};
use osmc_core::control::registry::RegistryRobot;
use osmc_core::coords::{Metric, load_weights};
use osmc_core::integrability::{IntegrabilityReport, survey};
use osmc_core::sampling::{SamplingOptions, sample_configurations};
use osmc_core::{AnyRobot, RobotModel, RobotVisitor, Task};
use std::path::{Path, PathBuf};

/// σ_min(J) below which sampled configurations are rejected when the source records none
/// (a URDF): away from singular J, where the frame of span(A Jᵀ) is well defined.
pub const DEFAULT_THRESHOLD: f64 = 1e-3;

/// What `osmc integrability` was asked.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegrabilityOptions {
    /// A URDF (planar or spatial) or a coordinate model (`.safetensors`).
    pub source: PathBuf,
    /// The task string; required with a URDF, a model's own by default.
    pub task: Option<String>,
    /// The tip link of a spatial URDF (given: the URDF is read as a spatial chain).
    pub tip: Option<String>,
    /// A; default: the model's, else A = M⁻¹.
    pub metric: Option<Metric>,
    /// Number of configurations (≥ 1).
    pub samples: usize,
    /// Seed of the sampler.
    pub seed: u64,
}

/// The survey and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegrabilityRun {
    /// The source file as given.
    pub source: String,
    /// The name printed: the model's directory, or the URDF's file name.
    pub name: String,
    /// The twist statistics, verdict and recommendation.
    pub report: IntegrabilityReport,
}

impl IntegrabilityRun {
    /// The one line the CLI prints: median, p95, max, the verdict and the recommendation.
    pub fn line(&self) -> String {
        let r = &self.report;
        let a = match r.metric {
            Metric::InverseMass => "M⁻¹",
            Metric::Identity => "I",
        };
        format!(
            "{}: task {}, A = {a}, {} configurations: twist of span(A Jᵀ) median {}, p95 {}, max {} — {}; {}",
            self.name,
            r.task,
            r.samples,
            fmt_g3(r.median),
            fmt_g3(r.p95),
            fmt_g3(r.max),
            r.verdict(),
            r.recommendation
        )
    }

    /// The report as JSON, with the source (the keys of scripts/integrability.py's `--json`).
    pub fn json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(&self.report).unwrap_or_default();
        if let Some(o) = v.as_object_mut() {
            o.insert("source".into(), self.source.clone().into());
        }
        v
    }
}

/// A number with three significant digits, as Python's `{:.3g}` (exponent form outside
/// [1e-4, 1e3), trailing zeros dropped).
pub fn fmt_g3(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = format!("{v:.2e}");
    let (mantissa, exp) = e.split_once('e').unwrap_or((&e, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let trim = |s: &str| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    if !(-4..3).contains(&exp) {
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{}e{sign}{:02}", trim(mantissa), exp.abs())
    } else {
        let decimals = (2 - exp).max(0) as usize;
        trim(&format!("{v:.decimals$}"))
    }
}

/// A URDF as the robot it describes ([`AnyRobot::from_urdf`]).
fn load_urdf(path: &Path, tip: Option<&str>) -> SimResult<AnyRobot> {
    let file = path.display().to_string();
    if !path.exists() {
        return Err(SimError::bad(&file, "file", "file not found"));
    }
    AnyRobot::from_urdf(path, tip).map_err(|e| SimError::bad(&file, "URDF", e))
}

/// Runs the survey `opts` asks for. Bad input (a missing or malformed file, a bad task, no
/// samples) is `SimError::BadInput` naming the argument; a singular J at a sampled
/// configuration cannot happen above the threshold but would be reported the same way.
pub fn integrability(opts: &IntegrabilityOptions) -> SimResult<IntegrabilityRun> {
    let src = &opts.source;
    let file = src.display().to_string();
    if opts.samples == 0 {
        return Err(SimError::bad(&file, "--samples", "must be at least 1"));
    }
    // A weight file, or a model directory holding one.
    let is_model = osmc_core::coords::model_file(src)
        .extension()
        .is_some_and(|x| x == "safetensors");
    let (robot, task, metric, bounds, threshold, name) = if is_model {
        if !src.exists() {
            return Err(SimError::bad(&file, "file", "file not found"));
        }
        let (_, meta) = load_weights(src).map_err(|e| SimError::bad(&file, "model", e))?;
        let robot = match meta.robot.spatial() {
            Some(s) => {
                let urdf = s.urdf_path(src);
                if !urdf.exists() {
                    return Err(SimError::bad(
                        &file,
                        "robot.urdf",
                        format!("the model's URDF {} is not found", urdf.display()),
                    ));
                }
                load_urdf(&urdf, Some(&s.tip))?
            }
            None => meta
                .chain()
                .map_err(|e| SimError::bad(&file, "model", e))?
                .into(),
        };
        let task = opts.task.clone().unwrap_or_else(|| meta.task.clone());
        let (bounds, threshold) = match &meta.domain {
            Some(d) => (
                Some(
                    d.q_min
                        .iter()
                        .zip(&d.q_max)
                        .map(|(&a, &b)| [a, b])
                        .collect(),
                ),
                d.min_sigma,
            ),
            None => (None, DEFAULT_THRESHOLD),
        };
        let name = src
            .parent()
            .and_then(Path::file_name)
            .map_or_else(|| file.clone(), |s| s.to_string_lossy().into_owned());
        (
            robot,
            task,
            opts.metric.unwrap_or(meta.metric),
            bounds,
            threshold,
            name,
        )
    } else {
        let Some(task) = opts.task.clone() else {
            return Err(SimError::bad(&file, "--task", "is needed with a URDF"));
        };
        let robot = load_urdf(src, opts.tip.as_deref())?;
        let name = src
            .file_name()
            .map_or_else(|| file.clone(), |s| s.to_string_lossy().into_owned());
        (
            robot,
            task,
            opts.metric.unwrap_or(Metric::InverseMass),
            None,
            DEFAULT_THRESHOLD,
            name,
        )
    };
    let parsed = Task::parse(&task).map_err(|e| SimError::bad(&file, "--task", e))?;
    let sampling = |bounds| SamplingOptions {
        count: opts.samples,
        threshold,
        bounds,
        region: None,
        seed: opts.seed,
        max_draws: None,
    };
    struct Survey<'a> {
        task: &'a Task,
        metric: Metric,
        sampling: SamplingOptions,
        file: &'a str,
    }
    impl RobotVisitor for Survey<'_> {
        type Output = SimResult<IntegrabilityReport>;
        fn visit<R: RegistryRobot>(mut self, robot: &R) -> Self::Output {
            // The joint box: the model's domain, else the robot's limits ([−π, π] where
            // it has none).
            if self.sampling.bounds.is_none() {
                self.sampling.bounds = Some(robot.sampling_box());
            }
            run(robot, self.task, self.metric, &self.sampling, self.file)
        }
    }
    let report = robot.visit(Survey {
        task: &parsed,
        metric,
        sampling: sampling(bounds),
        file: &file,
    })?;
    Ok(IntegrabilityRun {
        source: file,
        name,
        report,
    })
}

fn run<R: RobotModel>(
    robot: &R,
    task: &Task,
    metric: Metric,
    sampling: &SamplingOptions,
    file: &str,
) -> SimResult<IntegrabilityReport> {
    robot
        .task_rows(task)
        .map_err(|e| SimError::bad(file, "--task", e))?;
    let qs = sample_configurations(robot, task, sampling)
        .map_err(|e| SimError::bad(file, "sampling", e))?;
    survey(robot, task, metric, &qs).map_err(|e| SimError::bad(file, "configurations", e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_significant_digits_as_python() {
        for (v, want) in [
            (0.0, "0"),
            (1.0, "1"),
            (0.98765, "0.988"),
            (12.345, "12.3"),
            (123.4, "123"),
            (1234.0, "1.23e+03"),
            (0.000123, "0.000123"),
            (1.2e-5, "1.2e-05"),
            (2.5e-10, "2.5e-10"),
            (0.5, "0.5"),
        ] {
            assert_eq!(fmt_g3(v), want, "{v}");
        }
    }
}
