//! Analytic self-motion coordinates for tests and baselines.
//!
//! * [`JointSubset`] — ξ = (q_k)_{k ∈ indices}: the naive augmentation of thesis §7.4.
//!   N is a constant selection matrix, Ṅq̇ = 0. Not orthogonal to J in general.
//! * [`JointDifferences`] — ξ_k = q_k − q_{k+1}, k = 1..n−1, on any n-joint chain. Every
//!   row of N is ⟂ 𝟙, so for the task "phi" (J = [1 … 1]) it is *exactly* orthogonal
//!   under the identity metric: J Nᵀ = 0 (thesis eq. 4.8). N constant, Ṅq̇ = 0.
//! * [`TwoLinkInverseMassPhi`] — on a 2-link chain with the task "phi", the coordinate
//!   that is exactly orthogonal under the inverse-mass metric, J M⁻¹ Nᵀ = 0 (eq. 4.14),
//!   in closed form (derivation on the type).

use crate::coords::{Real, SelfMotionCoordinates};
use crate::error::{OsmcError, Result, check_vec};
use nalgebra::DMatrix;
use std::f64::consts::PI;

fn check_jac(jac: &DMatrix<f64>, r: usize, n: usize) -> Result<()> {
    if jac.shape() != (r, n) {
        return Err(OsmcError::dim(
            "N",
            format!("({r}, {n})"),
            format!("{:?}", jac.shape()),
        ));
    }
    Ok(())
}

fn check_out(what: &str, out: &[f64], r: usize) -> Result<()> {
    if out.len() != r {
        return Err(OsmcError::dim(what, r, out.len()));
    }
    Ok(())
}

/// ξ = (q_{k₁}, …, q_{k_r}): a subset of the joint angles (thesis §7.4, the naive
/// augmentation). N has a single 1 per row (column k_i), Ṅq̇ = 0.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JointSubset {
    n: usize,
    indices: Vec<usize>,
}

impl JointSubset {
    /// Selects the joints `indices` (0-based, distinct, each < n, at least one) of an
    /// n-joint chain.
    pub fn new(n: usize, indices: &[usize]) -> Result<Self> {
        if n == 0 || n > crate::robot::MAX_DOF {
            return Err(OsmcError::DofOutOfRange {
                got: n,
                max: crate::robot::MAX_DOF,
            });
        }
        if indices.is_empty() || indices.len() > n {
            return Err(OsmcError::dim(
                "joint subset indices",
                format!("1..={n} indices"),
                indices.len(),
            ));
        }
        for (i, &k) in indices.iter().enumerate() {
            if k >= n {
                return Err(OsmcError::InvalidParameter {
                    what: "joint subset indices".into(),
                    index: i,
                    value: k as f64,
                    reason: format!("must be < n = {n}"),
                });
            }
            if indices[..i].contains(&k) {
                return Err(OsmcError::InvalidParameter {
                    what: "joint subset indices".into(),
                    index: i,
                    value: k as f64,
                    reason: "appears twice".into(),
                });
            }
        }
        Ok(JointSubset {
            n,
            indices: indices.to_vec(),
        })
    }

    /// The selected joints.
    pub fn indices(&self) -> &[usize] {
        &self.indices
    }

    /// n (the same in every scalar).
    pub fn input_dim(&self) -> usize {
        self.n
    }

    /// r (the same in every scalar).
    pub fn output_dim(&self) -> usize {
        self.indices.len()
    }

    /// The (empty) workspace, in every scalar.
    pub fn workspace(&self) {}
}

/// Lengths and finiteness of an input in any scalar (the f64 route has `check_vec`).
fn check_input<T: Real>(what: &str, v: &[T], n: usize) -> Result<()> {
    if v.len() != n {
        return Err(OsmcError::dim(what, n, v.len()));
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(OsmcError::NonFinite {
            what: what.to_string(),
            index,
            value: f64::NAN,
        }),
        None => Ok(()),
    }
}

/// In any scalar: ξ = q_k is exact in f32 as in f64 (an f32 network and these coordinates
/// plug into the same f32 pipeline).
impl<T: Real> SelfMotionCoordinates<T> for JointSubset {
    type Workspace = ();

    fn input_dim(&self) -> usize {
        self.n
    }

    fn output_dim(&self) -> usize {
        self.indices.len()
    }

    fn workspace(&self) -> Self::Workspace {}

    fn value(&self, _ws: &mut (), q: &[T], phi: &mut [T]) -> Result<()> {
        check_input("q", q, self.n)?;
        if phi.len() != self.indices.len() {
            return Err(OsmcError::dim("phi", self.indices.len(), phi.len()));
        }
        for (p, &k) in phi.iter_mut().zip(&self.indices) {
            *p = q[k];
        }
        Ok(())
    }

    fn value_and_jacobian(
        &self,
        ws: &mut (),
        q: &[T],
        phi: &mut [T],
        jac: &mut DMatrix<T>,
    ) -> Result<()> {
        let (r, n) = (self.indices.len(), self.n);
        if jac.shape() != (r, n) {
            return Err(OsmcError::dim(
                "N",
                format!("({r}, {n})"),
                format!("{:?}", jac.shape()),
            ));
        }
        self.value(ws, q, phi)?;
        jac.fill(T::zero());
        for (i, &k) in self.indices.iter().enumerate() {
            jac[(i, k)] = T::one();
        }
        Ok(())
    }

    fn jacobian_dot_times(&self, _ws: &mut (), q: &[T], qd: &[T], out: &mut [T]) -> Result<()> {
        check_input("q", q, self.n)?;
        check_input("qd", qd, self.n)?;
        if out.len() != self.indices.len() {
            return Err(OsmcError::dim("Ndot qd", self.indices.len(), out.len()));
        }
        out.fill(T::zero());
        Ok(())
    }
}

/// ξ_k = s_k q_k − s_{k+1} q_{k+1}, k = 1..n−1 (r = n − 1), with the axis signs s_k of
/// the chain (all +1 by default): the rows s_k eᵀ_k − s_{k+1} eᵀ_{k+1} of N are ⟂ s, and
/// for the task "phi" J = sᵀ, so J Nᵀ = s_k² − s_{k+1}² = 0 exactly — orthogonal under the
/// identity metric on any chain with n ≥ 2. Together with φ the coordinates (φ, ξ) are a
/// global linear chart of ℝⁿ. N constant, Ṅq̇ = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct JointDifferences {
    signs: Vec<f64>,
}

impl JointDifferences {
    /// Coordinates for an n-joint chain with all axis signs +1, 2 ≤ n ≤ 16.
    pub fn new(n: usize) -> Result<Self> {
        if !(2..=crate::robot::MAX_DOF).contains(&n) {
            return Err(OsmcError::InvalidParameter {
                what: "joint differences n".into(),
                index: 0,
                value: n as f64,
                reason: format!("needs 2..={} joints", crate::robot::MAX_DOF),
            });
        }
        Ok(JointDifferences {
            signs: vec![1.0; n],
        })
    }

    /// Coordinates for a chain whose joint axes have the signs `signs` (±1 each; a URDF
    /// placement's −z axes), 2 ≤ n ≤ 16.
    pub fn with_signs(signs: &[f64]) -> Result<Self> {
        let mut c = Self::new(signs.len())?;
        c.signs.copy_from_slice(signs);
        Ok(c)
    }
}

impl JointDifferences {
    /// n (the same in every scalar).
    pub fn input_dim(&self) -> usize {
        self.signs.len()
    }

    /// r = n − 1 (the same in every scalar).
    pub fn output_dim(&self) -> usize {
        self.signs.len() - 1
    }

    /// The (empty) workspace, in every scalar.
    pub fn workspace(&self) {}
}

/// In any scalar: the signs are ±1, so ξ is one subtraction in f32 as in f64.
impl<T: Real> SelfMotionCoordinates<T> for JointDifferences {
    type Workspace = ();

    fn input_dim(&self) -> usize {
        self.signs.len()
    }

    fn output_dim(&self) -> usize {
        self.signs.len() - 1
    }

    fn workspace(&self) -> Self::Workspace {}

    fn value(&self, _ws: &mut (), q: &[T], phi: &mut [T]) -> Result<()> {
        let n = self.signs.len();
        check_input("q", q, n)?;
        if phi.len() != n - 1 {
            return Err(OsmcError::dim("phi", n - 1, phi.len()));
        }
        let s = |k: usize| T::from_subset(&self.signs[k]);
        for k in 0..n - 1 {
            phi[k] = s(k) * q[k] - s(k + 1) * q[k + 1];
        }
        Ok(())
    }

    fn value_and_jacobian(
        &self,
        ws: &mut (),
        q: &[T],
        phi: &mut [T],
        jac: &mut DMatrix<T>,
    ) -> Result<()> {
        let n = self.signs.len();
        if jac.shape() != (n - 1, n) {
            return Err(OsmcError::dim(
                "N",
                format!("({}, {n})", n - 1),
                format!("{:?}", jac.shape()),
            ));
        }
        self.value(ws, q, phi)?;
        jac.fill(T::zero());
        for k in 0..n - 1 {
            jac[(k, k)] = T::from_subset(&self.signs[k]);
            jac[(k, k + 1)] = -T::from_subset(&self.signs[k + 1]);
        }
        Ok(())
    }

    fn jacobian_dot_times(&self, _ws: &mut (), q: &[T], qd: &[T], out: &mut [T]) -> Result<()> {
        let n = self.signs.len();
        check_input("q", q, n)?;
        check_input("qd", qd, n)?;
        if out.len() != n - 1 {
            return Err(OsmcError::dim("Ndot qd", n - 1, out.len()));
        }
        out.fill(T::zero());
        Ok(())
    }
}

/// The exactly dynamically orthogonal coordinate of a 2-link chain for the task "phi"
/// (J = [1 1]) under the metric M⁻¹ (thesis eq. 4.14).
///
/// **Derivation.** With link-2 centre of mass r₂ (link frame), β = m₂ l₁ |r₂|,
/// δ = atan2(r₂y, r₂x), u = q₂ + δ, b(u) = β cos u, c = I₂ + m₂|r₂|² and
/// α = I₁ + m₁|r₁|² + m₂ l₁², the mass matrix depends on q₂ only:
/// M = [[α + c + 2b, c + b], [c + b, c]], det M = αc − b². Hence
/// M⁻¹𝟙 = (−b, α + b)/det M, and a row N ⟂_{M⁻¹} J needs N·(−b, α + b) = 0, i.e.
/// N ∝ (α + b, b). The integrating factor 1/(α + b) makes it a gradient:
///
/// ξ = φ(q) = q₁ + q₂ − α F(u),  F(u) = ∫₀ᵘ dv/(α + β cos v),
/// N = (1, 1 − α/(α + β cos u)),  Ṅq̇ = φ₂₂ q̇₂² with φ₂₂ = −αβ sin u/(α + β cos u)².
///
/// For α > β ≥ 0, with s = √(α² − β²) and k = √((α − β)/(α + β)),
/// F(u) = (2/s) atan(k tan(u/2)) on (−π, π).
///
/// **Chart.** tan(u/2) jumps at u = ±π, where that primitive drops by 2π/s. We use the
/// continuous primitive on all of ℝ: with w = u − 2π·round(u/2π) ∈ [−π, π],
/// F(u) = (2/s) atan2(k sin(w/2), cos(w/2)) + (2π/s) round(u/2π), which is smooth and
/// strictly increasing (F' = 1/(α + β cos u) > 0). So the chart is global on the joint
/// angles taken in ℝ² (not wrapped): ξ is *not* 2π-periodic in q₂
/// (φ(q₁, q₂ + 2π) = φ(q) + 2π(1 − α/s)), and N never vanishes (N₁ = 1), so J_a = [J; N]
/// is invertible everywhere: det J_a = N₂ − 1 = −α/(α + b) ≠ 0.
///
/// **Placement.** For a chain with axis signs s_k and angle offsets o_k (a URDF
/// placement) the derivation holds in the relative link angles r_k = s_k q_k + o_k, where
/// M, J = [1 1] and N take the form above; in q, J_q = J S, N_q = N S and
/// M_q = S M S with S = diag(s), so J_q M_q⁻¹ N_qᵀ = J M⁻¹ Nᵀ = 0 still. We evaluate
/// φ(r(q)), N_q = (s₁, s₂(1 − α/(α + β cos u))) with u = r₂ + δ, and Ṅq̇ = φ₂₂ q̇₂² (s₂² = 1).
///
/// Chains other than two links, or with α ≤ β (where α + β cos u can vanish and the
/// coordinate does not exist globally), are refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoLinkInverseMassPhi {
    alpha: f64,
    beta: f64,
    delta: f64,
    signs: [f64; 2],
    offsets: [f64; 2],
}

impl TwoLinkInverseMassPhi {
    /// The coordinate from the derivation's parameters (α, β, δ) and the placement's axis
    /// signs and angle offsets of the two joints; refuses α ≤ β, where α + β cos u can
    /// vanish. A planar chain's own parameters: [`TwoLinkInverseMassPhi::new`].
    pub fn from_parameters(
        alpha: f64,
        beta: f64,
        delta: f64,
        signs: [f64; 2],
        offsets: [f64; 2],
    ) -> Result<Self> {
        if alpha.is_nan() || alpha <= beta {
            return Err(OsmcError::InvalidParameter {
                what: "two-link inverse-mass coordinate: alpha".into(),
                index: 0,
                value: alpha,
                reason: format!(
                    "needs alpha = I1 + m1|r1|^2 + m2 l1^2 > beta = m2 l1 |r2| = {beta}"
                ),
            });
        }
        Ok(TwoLinkInverseMassPhi {
            alpha,
            beta,
            delta,
            signs,
            offsets,
        })
    }

    /// (α, β, δ) of the derivation.
    pub fn parameters(&self) -> (f64, f64, f64) {
        (self.alpha, self.beta, self.delta)
    }

    /// The continuous primitive F(u) = ∫₀ᵘ dv/(α + β cos v).
    fn primitive(&self, u: f64) -> f64 {
        let (a, b) = (self.alpha, self.beta);
        let s = (a * a - b * b).sqrt();
        let k = ((a - b) / (a + b)).sqrt();
        let turns = (u / (2.0 * PI)).round();
        let w = u - 2.0 * PI * turns;
        let (sh, ch) = (0.5 * w).sin_cos();
        (2.0 / s) * (k * sh).atan2(ch) + (2.0 * PI / s) * turns
    }

    /// Relative link angles r_k = s_k q_k + o_k.
    fn relative(&self, q: &[f64]) -> [f64; 2] {
        [
            self.signs[0] * q[0] + self.offsets[0],
            self.signs[1] * q[1] + self.offsets[1],
        ]
    }

    fn eval_value(&self, q: &[f64]) -> f64 {
        let r = self.relative(q);
        r[0] + r[1] - self.alpha * self.primitive(r[1] + self.delta)
    }

    /// N = (s₁, s₂(1 − α/(α + β cos u))).
    fn eval_jacobian(&self, q: &[f64]) -> [f64; 2] {
        let den = self.alpha + self.beta * (self.relative(q)[1] + self.delta).cos();
        [self.signs[0], self.signs[1] * (1.0 - self.alpha / den)]
    }

    /// Ṅq̇ = φ₂₂ q̇₂².
    fn eval_jacobian_dot_times(&self, q: &[f64], qd: &[f64]) -> f64 {
        let u = self.relative(q)[1] + self.delta;
        let den = self.alpha + self.beta * u.cos();
        -self.alpha * self.beta * u.sin() / (den * den) * qd[1] * qd[1]
    }

    /// n = 2 (the same in every scalar).
    pub fn input_dim(&self) -> usize {
        2
    }

    /// r = 1 (the same in every scalar).
    pub fn output_dim(&self) -> usize {
        1
    }

    /// The (empty) workspace, in every scalar.
    pub fn workspace(&self) {}
}

/// Lengths and finiteness of an f32 input, widened into a 2-array.
fn widen2(what: &str, v: &[f32]) -> Result<[f64; 2]> {
    check_input(what, v, 2)?;
    Ok([f64::from(v[0]), f64::from(v[1])])
}

/// In f32 the closed form is evaluated in f64 on the widened input and rounded once: the
/// primitive F(u) = (2/s) atan(k tan(u/2)) + … would lose digits to cancellation in
/// ξ = q₁ + q₂ − α F(u) if evaluated in f32, and costs a few ns either way.
impl SelfMotionCoordinates<f32> for TwoLinkInverseMassPhi {
    type Workspace = ();

    fn input_dim(&self) -> usize {
        2
    }

    fn output_dim(&self) -> usize {
        1
    }

    fn workspace(&self) -> Self::Workspace {}

    fn value(&self, _ws: &mut (), q: &[f32], phi: &mut [f32]) -> Result<()> {
        let q = widen2("q", q)?;
        if phi.len() != 1 {
            return Err(OsmcError::dim("phi", 1, phi.len()));
        }
        phi[0] = self.eval_value(&q) as f32;
        Ok(())
    }

    fn value_and_jacobian(
        &self,
        ws: &mut (),
        q: &[f32],
        phi: &mut [f32],
        jac: &mut DMatrix<f32>,
    ) -> Result<()> {
        if jac.shape() != (1, 2) {
            return Err(OsmcError::dim("N", "(1, 2)", format!("{:?}", jac.shape())));
        }
        SelfMotionCoordinates::<f32>::value(self, ws, q, phi)?;
        let n = self.eval_jacobian(&widen2("q", q)?);
        jac[(0, 0)] = n[0] as f32;
        jac[(0, 1)] = n[1] as f32;
        Ok(())
    }

    fn jacobian_dot_times(
        &self,
        _ws: &mut (),
        q: &[f32],
        qd: &[f32],
        out: &mut [f32],
    ) -> Result<()> {
        let (q, qd) = (widen2("q", q)?, widen2("qd", qd)?);
        if out.len() != 1 {
            return Err(OsmcError::dim("Ndot qd", 1, out.len()));
        }
        out[0] = self.eval_jacobian_dot_times(&q, &qd) as f32;
        Ok(())
    }
}

impl SelfMotionCoordinates for TwoLinkInverseMassPhi {
    type Workspace = ();

    fn input_dim(&self) -> usize {
        2
    }

    fn output_dim(&self) -> usize {
        1
    }

    fn workspace(&self) -> Self::Workspace {}

    fn value(&self, _ws: &mut (), q: &[f64], phi: &mut [f64]) -> Result<()> {
        check_vec("q", q, 2)?;
        check_out("phi", phi, 1)?;
        phi[0] = self.eval_value(q);
        Ok(())
    }

    fn value_and_jacobian(
        &self,
        ws: &mut (),
        q: &[f64],
        phi: &mut [f64],
        jac: &mut DMatrix<f64>,
    ) -> Result<()> {
        check_jac(jac, 1, 2)?;
        self.value(ws, q, phi)?;
        let n = self.eval_jacobian(q);
        jac[(0, 0)] = n[0];
        jac[(0, 1)] = n[1];
        Ok(())
    }

    fn jacobian_dot_times(
        &self,
        _ws: &mut (),
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        check_vec("q", q, 2)?;
        check_vec("qd", qd, 2)?;
        check_out("Ndot qd", out, 1)?;
        out[0] = self.eval_jacobian_dot_times(q, qd);
        Ok(())
    }
}
