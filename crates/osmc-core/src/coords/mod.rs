//! Self-motion coordinates ξ = φ(q) ∈ ℝʳ with Jacobian N(q) (r × n) and Ṅ(q, q̇) q̇
//! (thesis chapters 4–5). The learned MLP (eq. 5.5) and analytic coordinates for tests
//! and baselines implement [`SelfMotionCoordinates`].

pub(crate) mod activation;
pub mod domain;
pub mod dynamic;
pub mod mlp;
pub(crate) mod tanh;
pub(crate) mod tanh_f32;
pub(crate) mod tensors;
pub mod weights;

pub use domain::{Domain, DomainViolation};
pub use dynamic::{ANALYTIC_NAMES, Coordinates, CoordinatesWorkspace};
pub use mlp::{Accumulation, Mlp, MlpScalar, MlpWorkspace, Normalisation};
pub use weights::{
    MAX_WEIGHTS_BYTES, Metric, ModelMetadata, RobotParams, load_weights, load_weights_from_bytes,
    save_weights, weights_to_bytes,
};

use crate::error::Result;
use nalgebra::DMatrix;

/// The scalar a coordinate function evaluates in: f64 (the robot's math) or f32 (a network
/// trained in f32 run at its native precision).
pub trait Real: nalgebra::RealField + Copy {}

impl Real for f64 {}
impl Real for f32 {}

/// A coordinate function ξ = φ(q) on the joint space of an n-joint chain, evaluated in the
/// scalar `T` (f64 unless said otherwise; an implementation may offer several).
///
/// Like the chain algorithms, implementations are immutable and evaluate into a
/// preallocated workspace (`Self::Workspace`, made once by [`Self::workspace`]); no call
/// allocates after that.
pub trait SelfMotionCoordinates<T: Real = f64> {
    /// Scratch space for one evaluation.
    type Workspace;

    /// n, the number of joints (input size).
    fn input_dim(&self) -> usize;

    /// r, the number of coordinates (output size).
    fn output_dim(&self) -> usize;

    /// Allocates the workspace.
    fn workspace(&self) -> Self::Workspace;

    /// ξ = φ(q) into `phi` (length r).
    fn value(&self, ws: &mut Self::Workspace, q: &[T], phi: &mut [T]) -> Result<()>;

    /// ξ = φ(q) into `phi` (length r) and N(q) = ∂φ/∂q into `jac` (r × n).
    fn value_and_jacobian(
        &self,
        ws: &mut Self::Workspace,
        q: &[T],
        phi: &mut [T],
        jac: &mut DMatrix<T>,
    ) -> Result<()>;

    /// Ṅ(q, q̇) q̇ = Σ_{k,l} ∂²φ/∂q_k∂q_l q̇_k q̇_l into `out` (length r).
    fn jacobian_dot_times(
        &self,
        ws: &mut Self::Workspace,
        q: &[T],
        qd: &[T],
        out: &mut [T],
    ) -> Result<()>;
}

pub mod analytic;
pub use analytic::{JointDifferences, JointSubset, TwoLinkInverseMassPhi};
