//! The domain of a coordinate model: where its ξ = φ(q) were fitted and may be trusted.
//!
//! Learned coordinates cannot exist on the whole joint space: on a closed self-motion manifold
//! a coordinate function has extrema where N vanishes (thesis Theorems 4/5, Fig. 6.6), and near
//! singular configurations the fit is poor (sec. 8.2). A model therefore carries its domain — the
//! training distribution of thesis Algorithm 1 —
//!
//! * a joint box q_min ≤ q ≤ q_max (line 4),
//! * a threshold on the task Jacobian's smallest singular value σ_min(J) ≥ min_sigma (line 6),
//! * optionally an axis-aligned task-space region task_min ≤ f(q) ≤ task_max (line 8),
//!
//! stored under `domain` in the weight file's metadata (docs/weights.md). [`DomainProbe::check`]
//! tells whether a configuration lies inside and, if not, which bound it violates; the simulator
//! uses it to flag states that leave the model's domain.

use crate::error::{OsmcError, Result};
use crate::linalg::symmetric_eigen::SymmetricEigen;
use crate::robot::{RobotData, RobotModel, TaskRows};
use crate::task::Task;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Where a coordinate model is valid (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    /// Lower joint bounds (rad), one per joint.
    pub q_min: Vec<f64>,
    /// Upper joint bounds (rad), one per joint.
    pub q_max: Vec<f64>,
    /// Smallest admissible σ_min(J) of the task Jacobian (osmc's convention: σ_min itself).
    pub min_sigma: f64,
    /// Lower task-space bounds, one per task coordinate, or `None` for no region.
    #[serde(default)]
    pub task_min: Option<Vec<f64>>,
    /// Upper task-space bounds, one per task coordinate, or `None` for no region.
    #[serde(default)]
    pub task_max: Option<Vec<f64>>,
}

/// The first bound a configuration violates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DomainViolation {
    /// Joint `joint` (0-based) at `value` outside [lo, hi].
    Joint {
        /// The joint (0-based).
        joint: usize,
        /// Its angle (rad).
        value: f64,
        /// The domain's lower bound.
        lo: f64,
        /// The domain's upper bound.
        hi: f64,
    },
    /// σ_min(J) = `sigma` below the model's `min_sigma`.
    Singular {
        /// σ_min(J) at the configuration.
        sigma: f64,
        /// The domain's threshold.
        min_sigma: f64,
    },
    /// Task coordinate `axis` (its name) at `value` outside [lo, hi].
    Task {
        /// The task coordinate's name ("x", "y", "phi").
        axis: &'static str,
        /// Its value.
        value: f64,
        /// The region's lower bound.
        lo: f64,
        /// The region's upper bound.
        hi: f64,
    },
}

impl fmt::Display for DomainViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            DomainViolation::Joint {
                joint,
                value,
                lo,
                hi,
            } => write!(
                f,
                "q{} = {value:.4} rad outside the model's joint box [{lo:.4}, {hi:.4}]",
                joint + 1
            ),
            DomainViolation::Singular { sigma, min_sigma } => write!(
                f,
                "sigma_min(J) = {sigma:.4} below the model's threshold {min_sigma:.4} (near-singular)"
            ),
            DomainViolation::Task {
                axis,
                value,
                lo,
                hi,
            } => write!(
                f,
                "{axis} = {value:.4} outside the model's task region [{lo:.4}, {hi:.4}]"
            ),
        }
    }
}

impl Domain {
    /// Checks the shapes (n joints, m task coordinates) and values (finite, lo < hi,
    /// min_sigma ≥ 0); errors name the field as `metadata.domain.<field>`.
    pub fn validate(&self, n: usize, m: usize) -> Result<()> {
        let err = |field: &str, reason: String| OsmcError::Weights {
            tensor: format!("metadata.domain.{field}"),
            reason,
        };
        let boxes = |lo_name: &str, lo: &[f64], hi: &[f64], want: usize| -> Result<()> {
            if lo.len() != want || hi.len() != want {
                return Err(err(
                    lo_name,
                    format!("needs {want} entries (got {} and {})", lo.len(), hi.len()),
                ));
            }
            for (i, (&a, &b)) in lo.iter().zip(hi).enumerate() {
                if !(a.is_finite() && b.is_finite() && a < b) {
                    return Err(err(
                        lo_name,
                        format!(
                            "entry {} must be finite with min < max (got [{a}, {b}])",
                            i + 1
                        ),
                    ));
                }
            }
            Ok(())
        };
        boxes("q_min", &self.q_min, &self.q_max, n)?;
        if !(self.min_sigma.is_finite() && self.min_sigma >= 0.0) {
            return Err(err(
                "min_sigma",
                format!("must be finite and >= 0 (got {})", self.min_sigma),
            ));
        }
        match (&self.task_min, &self.task_max) {
            (None, None) => Ok(()),
            (Some(lo), Some(hi)) => boxes("task_min", lo, hi, m),
            _ => Err(err(
                "task_min",
                "task_min and task_max must be given together".to_string(),
            )),
        }
    }
}

/// Checks configurations of any robot against a [`Domain`] with preallocated buffers: the
/// same bounds in the same order as [`DomainProbe::check`] (joint box, σ_min of the task rows of
/// the pose Jacobian, task region), for a spatial chain as for a planar one. σ_min is
/// √λ_min(J Jᵀ) by the in-place Jacobi solver, so no task size allocates.
#[derive(Debug, Clone)]
pub struct DomainProbe<R: RobotModel> {
    robot: R,
    ws: R::Workspace,
    task: Task,
    rows: TaskRows,
    pose: Vec<f64>,
    gram: DMatrix<f64>,
    eigen: SymmetricEigen,
}

impl<R: RobotModel> DomainProbe<R> {
    /// A probe for `task` on `robot` (refuses an axis the robot lacks).
    pub fn new(robot: &R, task: &Task) -> Result<Self> {
        let rows = robot.task_rows(task)?;
        let m = task.dim();
        Ok(DomainProbe {
            robot: robot.clone(),
            ws: robot.workspace(),
            task: *task,
            rows,
            pose: vec![0.0; m],
            gram: DMatrix::zeros(m, m),
            eigen: SymmetricEigen::new(m),
        })
    }

    /// `None` when `q` lies in `domain`, else the first violated bound; allocation-free.
    /// Errors on a domain or q of the wrong size.
    pub fn check(&mut self, domain: &Domain, q: &[f64]) -> Result<Option<DomainViolation>> {
        let n = self.robot.dof();
        if q.len() != n || domain.q_min.len() != n {
            return Err(OsmcError::dim("q", domain.q_min.len(), q.len()));
        }
        for (joint, ((&value, &lo), &hi)) in
            q.iter().zip(&domain.q_min).zip(&domain.q_max).enumerate()
        {
            if value.is_nan() || value < lo || value > hi {
                return Ok(Some(DomainViolation::Joint {
                    joint,
                    value,
                    lo,
                    hi,
                }));
            }
        }
        self.robot.stage_positions(&mut self.ws, q);
        let j = self.ws.jacobian();
        let rows = self.rows.rows();
        for (a, &ra) in rows.iter().enumerate() {
            for (b, &rb) in rows.iter().enumerate().skip(a) {
                let v = j.row(ra).dot(&j.row(rb));
                self.gram[(a, b)] = v;
                self.gram[(b, a)] = v;
            }
        }
        let sigma = match self.eigen.compute(&self.gram) {
            Ok(()) => self.eigen.min_value().max(0.0).sqrt(),
            Err(_) => f64::NAN,
        };
        if sigma.is_nan() || sigma < domain.min_sigma {
            return Ok(Some(DomainViolation::Singular {
                sigma,
                min_sigma: domain.min_sigma,
            }));
        }
        if let (Some(lo), Some(hi)) = (&domain.task_min, &domain.task_max) {
            self.robot
                .staged_task_pose(&self.ws, &self.rows, &mut self.pose);
            for (((axis, &value), &lo), &hi) in
                self.task.axes().iter().zip(&self.pose).zip(lo).zip(hi)
            {
                if value.is_nan() || value < lo || value > hi {
                    return Ok(Some(DomainViolation::Task {
                        axis: axis.name(),
                        value,
                        lo,
                        hi,
                    }));
                }
            }
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PlanarChain;

    fn domain3() -> Domain {
        Domain {
            q_min: vec![-1.0, 0.1, 0.1],
            q_max: vec![2.0, 2.5, 2.5],
            min_sigma: 0.1,
            task_min: Some(vec![-0.25]),
            task_max: Some(vec![0.75]),
        }
    }

    #[test]
    fn inside_and_each_kind_of_violation() {
        let chain = PlanarChain::thesis(3).expect("thesis robot");
        let task = Task::parse("x").expect("task");
        let mut probe = DomainProbe::new(&chain, &task).expect("probe");
        let d = domain3();
        // q = (1.2, 0.6, 0.4): x = −0.15, σ_min = |J| ≈ 1.6, inside.
        assert_eq!(probe.check(&d, &[1.2, 0.6, 0.4]).expect("check"), None);
        match probe.check(&d, &[1.2, 2.6, 0.4]).expect("check") {
            Some(DomainViolation::Joint {
                joint: 1, value, ..
            }) => assert_eq!(value, 2.6),
            other => panic!("expected joint 2 out of its box, got {other:?}"),
        }
        // Nearly stretched along +x: x ≈ 0.93 lies beyond the task region (σ_min ≈ 0.3 is fine).
        match probe.check(&d, &[-0.6, 0.3, 0.3]).expect("check") {
            Some(DomainViolation::Task {
                axis: "x", value, ..
            }) => assert!(value > 0.75),
            other => panic!("expected x outside the task region, got {other:?}"),
        }
        // Almost straight along +x: σ_min = |J| ≈ 0.17, below a stricter threshold of 0.5.
        let strict = Domain {
            min_sigma: 0.5,
            ..d.clone()
        };
        match probe.check(&strict, &[0.0, 0.11, 0.11]).expect("check") {
            Some(DomainViolation::Singular { sigma, min_sigma }) => {
                assert!(sigma < min_sigma && min_sigma == 0.5)
            }
            other => panic!("expected a near-singular violation, got {other:?}"),
        }
        // NaN never counts as inside.
        assert!(matches!(
            probe.check(&d, &[f64::NAN, 0.6, 0.4]).expect("check"),
            Some(DomainViolation::Joint { joint: 0, .. })
        ));
    }

    #[test]
    fn probe_sigma_is_the_controllers_sigma() {
        // Second route: σ_min of the task Jacobian by the controllers' solver
        // (`task_sigma_min`), against the probe's Gram-matrix Jacobi, on seeded draws; a
        // threshold between the two values is crossed by both alike.
        let chain = PlanarChain::thesis(3).expect("thesis robot");
        let mut ws = chain.workspace();
        for spec in ["x", "xy"] {
            let task = Task::parse(spec).expect("task");
            let mut probe = DomainProbe::new(&chain, &task).expect("probe");
            let mut state = 7u64;
            let mut draw = || {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 11) as f64 / (1u64 << 53) as f64) * 6.0 - 3.0
            };
            for _ in 0..50 {
                let q = [draw(), draw(), draw()];
                let reference =
                    crate::robot::task_sigma_min(&chain, &mut ws, &q, &task).expect("sigma");
                let open = Domain {
                    q_min: vec![-4.0; 3],
                    q_max: vec![4.0; 3],
                    min_sigma: f64::INFINITY,
                    task_min: None,
                    task_max: None,
                };
                match probe.check(&open, &q).expect("probe") {
                    Some(DomainViolation::Singular { sigma, .. }) => {
                        assert!((sigma - reference).abs() < 1e-12, "{sigma} vs {reference}")
                    }
                    other => panic!("expected the σ_min bound at {q:?}, got {other:?}"),
                }
            }
        }
        let mut probe = DomainProbe::new(&chain, &Task::parse("x").expect("task")).expect("probe");
        assert!(probe.check(&domain3(), &[0.0; 2]).is_err());
    }

    #[test]
    fn validate_names_the_field() {
        let mut d = domain3();
        assert!(d.validate(3, 1).is_ok());
        assert!(
            d.validate(2, 1)
                .expect_err("invalid")
                .to_string()
                .contains("metadata.domain.q_min")
        );
        d.q_max[2] = 0.0;
        let e = d.validate(3, 1).expect_err("invalid").to_string();
        assert!(e.contains("entry 3") && e.contains("q_min"), "{e}");
        let mut d = domain3();
        d.task_max = None;
        assert!(
            d.validate(3, 1)
                .expect_err("invalid")
                .to_string()
                .contains("together")
        );
        let mut d = domain3();
        d.min_sigma = f64::NAN;
        assert!(
            d.validate(3, 1)
                .expect_err("invalid")
                .to_string()
                .contains("min_sigma")
        );
    }
}
