//! Analytic self-motion coordinates (stand-ins until the core's `coords::analytic` lands on
//! main; same definitions).
//!
//! `JointSubset`: ξ = (q_k)_{k ∈ K}, the interpretable but non-orthogonal choice of thesis
//! §7.4 (the "naive augmentation"); N has a single 1 per row, Ṅ = 0.

use nalgebra::DMatrix;
use osmc_core::coords::SelfMotionCoordinates;
use osmc_core::{OsmcError, Result};

/// ξ = q_k for the chosen joints (0-based indices).
#[derive(Debug, Clone, PartialEq)]
pub struct JointSubset {
    n: usize,
    joints: Vec<usize>,
}

impl JointSubset {
    /// Coordinates ξᵢ = q_{joints[i]} of an n-joint chain (0-based, distinct, < n).
    pub fn new(n: usize, joints: Vec<usize>) -> Result<Self> {
        for (i, &j) in joints.iter().enumerate() {
            if j >= n || joints[..i].contains(&j) {
                return Err(OsmcError::InvalidParameter {
                    what: "joints".into(),
                    index: i,
                    value: j as f64,
                    reason: format!("must be distinct joint indices below {n}"),
                });
            }
        }
        Ok(JointSubset { n, joints })
    }
}

fn check(what: &str, v: &[f64], n: usize) -> Result<()> {
    if v.len() != n {
        return Err(OsmcError::DimensionMismatch {
            what: what.into(),
            expected: n.to_string(),
            got: v.len().to_string(),
        });
    }
    Ok(())
}

impl SelfMotionCoordinates for JointSubset {
    type Workspace = ();
    fn input_dim(&self) -> usize {
        self.n
    }
    fn output_dim(&self) -> usize {
        self.joints.len()
    }
    fn workspace(&self) -> Self::Workspace {}
    fn value(&self, _ws: &mut (), q: &[f64], phi: &mut [f64]) -> Result<()> {
        check("q", q, self.n)?;
        check("phi", phi, self.joints.len())?;
        for (p, &j) in phi.iter_mut().zip(&self.joints) {
            *p = q[j];
        }
        Ok(())
    }
    fn value_and_jacobian(
        &self,
        ws: &mut (),
        q: &[f64],
        phi: &mut [f64],
        jac: &mut DMatrix<f64>,
    ) -> Result<()> {
        self.value(ws, q, phi)?;
        jac.fill(0.0);
        for (i, &j) in self.joints.iter().enumerate() {
            jac[(i, j)] = 1.0;
        }
        Ok(())
    }
    fn jacobian_dot_times(
        &self,
        _ws: &mut (),
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        check("q", q, self.n)?;
        check("qd", qd, self.n)?;
        out.fill(0.0);
        Ok(())
    }
}

/// ξ_k = q_k − q_{k+1}, k = 1..n−1: N rows ⟂ 𝟙, so for the task "phi" (J = 𝟙ᵀ) J Nᵀ = 0
/// exactly under the identity metric. N constant, Ṅ = 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JointDifferences {
    n: usize,
}

impl JointDifferences {
    /// For an n-joint chain, n ≥ 2.
    pub fn new(n: usize) -> Result<Self> {
        if n < 2 {
            return Err(OsmcError::InvalidParameter {
                what: "joint differences n".into(),
                index: 0,
                value: n as f64,
                reason: "needs at least 2 joints".into(),
            });
        }
        Ok(JointDifferences { n })
    }
}

impl SelfMotionCoordinates for JointDifferences {
    type Workspace = ();
    fn input_dim(&self) -> usize {
        self.n
    }
    fn output_dim(&self) -> usize {
        self.n - 1
    }
    fn workspace(&self) -> Self::Workspace {}
    fn value(&self, _ws: &mut (), q: &[f64], phi: &mut [f64]) -> Result<()> {
        check("q", q, self.n)?;
        check("phi", phi, self.n - 1)?;
        for k in 0..self.n - 1 {
            phi[k] = q[k] - q[k + 1];
        }
        Ok(())
    }
    fn value_and_jacobian(
        &self,
        ws: &mut (),
        q: &[f64],
        phi: &mut [f64],
        jac: &mut DMatrix<f64>,
    ) -> Result<()> {
        self.value(ws, q, phi)?;
        jac.fill(0.0);
        for k in 0..self.n - 1 {
            jac[(k, k)] = 1.0;
            jac[(k, k + 1)] = -1.0;
        }
        Ok(())
    }
    fn jacobian_dot_times(
        &self,
        _ws: &mut (),
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        check("q", q, self.n)?;
        check("qd", qd, self.n)?;
        out.fill(0.0);
        Ok(())
    }
}
