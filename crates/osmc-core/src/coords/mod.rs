//! Self-motion coordinates ξ = φ(q) ∈ ℝʳ with Jacobian N(q) (r × n) and Ṅ(q, q̇) q̇
//! (thesis chapters 4–5). The learned MLP (eq. 5.5) and analytic coordinates for tests
//! and baselines implement [`SelfMotionCoordinates`].

pub(crate) mod activation;
pub mod domain;
pub mod dynamic;
pub mod mlp;
pub mod precision;
pub(crate) mod tanh;
pub(crate) mod tanh_f32;
pub(crate) mod tensors;
pub mod weights;

pub use domain::{Domain, DomainProbe, DomainViolation};
pub use dynamic::{ANALYTIC_NAMES, Coordinates, CoordinatesWorkspace, Precision, SWIVEL_NAME};
pub use mlp::{Accumulation, Mlp, MlpScalar, MlpWorkspace, Normalisation};
pub use weights::{
    MAX_WEIGHTS_BYTES, MODEL_FILE_IN_DIRECTORY, Metric, ModelMetadata, RobotParams, RobotRecord,
    RobotReference, SpatialRobot, load_weights, load_weights_from_bytes, model_file,
    read_weights_file, save_weights, weights_to_bytes,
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

    /// φ(q), N(q) and the rate Ṅ(q, q̇) = d/dt N(q(t)) = Σ_k ∂N/∂q_k q̇_k (r × n) in one
    /// call — what a step needs when it applies Ṅ to a velocity other than q̇ (the
    /// feed-forward term Ṅ(q, q̇) q̇_d of eq. 6.12). The default evaluates φ and N, then each
    /// column of Ṅ by polarisation of the quadratic form H(v) = Ṅ(q, v) v:
    /// Ṅ(q, q̇) e_j = ¼ [H(q̇ + e_j) − H(q̇ − e_j)] (2n calls; n, r ≤ [`MAX_RATE_DIM`]);
    /// the network overrides it with one sweep.
    fn value_jacobian_and_rate(
        &self,
        ws: &mut Self::Workspace,
        q: &[T],
        qd: &[T],
        phi: &mut [T],
        jac: &mut DMatrix<T>,
        jac_dot: &mut DMatrix<T>,
    ) -> Result<()> {
        self.value_and_jacobian(ws, q, phi, jac)?;
        let dims = (self.input_dim(), self.output_dim());
        rate_by_polarisation(dims, qd, jac_dot, |v, out| {
            self.jacobian_dot_times(ws, q, v, out)
        })
    }
}

/// The largest n and r [`SelfMotionCoordinates::value_jacobian_and_rate`]'s default
/// handles (its scratch lives on the stack, so that it allocates nothing).
pub const MAX_RATE_DIM: usize = 32;

/// Ṅ(q, q̇) (r × n) by polarisation of the quadratic form `h`(v, out) = Ṅ(q, v) v, column
/// by column (see [`SelfMotionCoordinates::value_jacobian_and_rate`]). Allocation-free.
pub(crate) fn rate_by_polarisation<T: Real>(
    (n, r): (usize, usize),
    qd: &[T],
    jac_dot: &mut DMatrix<T>,
    mut h: impl FnMut(&[T], &mut [T]) -> Result<()>,
) -> Result<()> {
    if n > MAX_RATE_DIM || r > MAX_RATE_DIM {
        return Err(crate::error::OsmcError::dim(
            "coordinates for Ṅ(q, q̇) by polarisation (n, r)",
            format!("at most {MAX_RATE_DIM} each"),
            format!("({n}, {r})"),
        ));
    }
    if jac_dot.shape() != (r, n) || qd.len() != n {
        return Err(crate::error::OsmcError::dim(
            "Ṅ(q, q̇) and q̇",
            format!("({r}, {n}) and {n}"),
            format!("{:?} and {}", jac_dot.shape(), qd.len()),
        ));
    }
    let mut v = [T::zero(); MAX_RATE_DIM];
    let (mut hp, mut hm) = ([T::zero(); MAX_RATE_DIM], [T::zero(); MAX_RATE_DIM]);
    let quarter: T = nalgebra::convert(0.25);
    for j in 0..n {
        v[..n].copy_from_slice(qd);
        v[j] += T::one();
        h(&v[..n], &mut hp[..r])?;
        v[j] -= T::one() + T::one();
        h(&v[..n], &mut hm[..r])?;
        for i in 0..r {
            jac_dot[(i, j)] = quarter * (hp[i] - hm[i]);
        }
    }
    Ok(())
}

pub mod analytic;
pub use analytic::{JointDifferences, JointSubset, TwoLinkInverseMassPhi};
