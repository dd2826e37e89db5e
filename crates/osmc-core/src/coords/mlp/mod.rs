//! The learned self-motion coordinates: a tanh multilayer perceptron (thesis eq. 5.5,
//! generalised to any number of hidden layers of any width) with its Jacobian N(q) and the
//! directional second derivative Ṅ(q, q̇) q̇, both derived by hand.
//!
//! Network, with L layers (L − 1 hidden), input normalisation q̃ = (q − o) ⊙ s:
//!
//! ```text
//! a₀ = q̃,   z_l = W_l a_{l−1} + b_l,   a_l = tanh z_l  (l = 1 … L−1),   φ(q) = z_L
//! ```
//!
//! (in code the layers are numbered from 0, as in the weight file). Derivatives:
//!
//! - **N(q) = ∂φ/∂q** by the chain rule, N = W_L D_{L−1} W_{L−1} ⋯ D_1 W_1 S with
//!   D_l = diag(1 − a_l²) and S = diag(s). The product is evaluated in the cheaper order
//!   for its shape: *forward* accumulation carries the n input directions (a width × n
//!   matrix) through the layers together with the value, one product W [a | A] per layer;
//!   *reverse* accumulation runs the value pass and then carries the r output rows
//!   backwards (Gᵀ ← W_lᵀ D_l Gᵀ, a width × r matrix). [`Accumulation::Auto`] picks by
//!   shape: forward when n ≤ r, and also for small n (≤ 4, all the thesis's robots) with
//!   r < n, where one sweep over W carrying 1 + n columns is measured to be cheaper than
//!   the two sweeps of reverse accumulation; reverse otherwise.
//! - **Ṅ(q, q̇) q̇ = d²/dt² φ(q + t q̇) at t = 0**, by propagating value, first and second
//!   derivative along the line (one product W [a | ȧ | ä] per layer):
//!   z = W a + b, ż = W ȧ, z̈ = W ä; a' = tanh z, ȧ' = (1 − a'²) ż,
//!   ä' = (1 − a'²) z̈ − 2 a' (1 − a'²) ż²; input ȧ₀ = s ⊙ q̇, ä₀ = 0; output z̈_L = Ṅ q̇.
//!
//! Layer products use faer (single-threaded, `Par::Seq`), elementwise work (tanh, the
//! derivative factors) runs vectorised under `pulp`'s runtime dispatch. Evaluation is f64;
//! all scratch lives in an [`MlpWorkspace`], so no call allocates once it exists. The
//! network and its value pass are here; the derivatives in `derivatives.rs`.

mod derivatives;

use super::SelfMotionCoordinates;
use super::activation::tanh_layer;
use crate::error::{OsmcError, Result};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Input normalisation q̃ = (q − offset) ⊙ scale, applied elementwise before layer 0.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalisation {
    /// Subtracted from q (length n).
    pub offset: Vec<f64>,
    /// Multiplies q − offset (length n).
    pub scale: Vec<f64>,
}

/// The order in which N(q) = ∂φ/∂q is accumulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accumulation {
    /// The faster order for the shape: forward when n ≤ r (fewer directions to carry)
    /// and also when n ≤ [`FORWARD_MAX_INPUTS`] with r < n; reverse otherwise. faer's
    /// matrix–matrix kernel carries up to 4 right-hand columns in one sweep over W at
    /// 1.05–1.35× the cost of one matrix–vector product (5 columns ≈ 2.1×, 8 ≈ 2.5×),
    /// while reverse accumulation needs two sweeps (value, then the r rows back); measured
    /// on the thesis's networks (benches/BASELINES.md), forward wins for all of them
    /// (n ≤ 4), reverse from n = 7 with r = 1.
    Auto,
    /// Carry the n input directions forwards (cost ∝ n per layer).
    Forward,
    /// Carry the r output rows backwards after the value pass (cost ∝ r per layer).
    Reverse,
}

/// Up to this many joints [`Accumulation::Auto`] accumulates forwards even when r < n
/// (see there for the measurements behind it).
pub const FORWARD_MAX_INPUTS: usize = 4;

impl Accumulation {
    /// Whether this order accumulates forwards for a network with n inputs, r outputs.
    pub fn is_forward(self, n: usize, r: usize) -> bool {
        match self {
            Accumulation::Forward => true,
            Accumulation::Reverse => false,
            Accumulation::Auto => n <= r || n <= FORWARD_MAX_INPUTS,
        }
    }
}

/// A tanh multilayer perceptron ξ = φ(q) ∈ ℝʳ on ℝⁿ (thesis eq. 5.5): immutable, evaluated
/// into an [`MlpWorkspace`].
#[derive(Debug, Clone)]
pub struct Mlp {
    /// W_l, shape out_l × in_l (faer, column-major).
    weights: Vec<Mat<f64>>,
    /// W_lᵀ, shape in_l × out_l, column-major (i.e. W_l row-major): the same numbers in the
    /// other layout, see [`Mlp::op`].
    transposed: Vec<Mat<f64>>,
    /// b_l, length out_l.
    biases: Vec<Vec<f64>>,
    /// o and s; identity (o = 0, s = 1) when absent.
    offset: Vec<f64>,
    scale: Vec<f64>,
    normalised: bool,
    arch: pulp::Arch,
}

/// Preallocated scratch of one [`Mlp`] evaluation (see [`Mlp::workspace`]).
#[derive(Debug)]
pub struct MlpWorkspace {
    /// Network input block, n × COLS column-major: [q̃ | directions …].
    input: Vec<f64>,
    /// Per layer l, out_l × COLS column-major: [a_l | derivatives …].
    layer: Vec<Vec<f64>>,
    /// Reverse accumulation ping-pong buffers, max width × r.
    back: [Vec<f64>; 2],
    /// Columns allocated per block.
    cols: usize,
}

fn weights_err(tensor: impl Into<String>, reason: impl Into<String>) -> OsmcError {
    OsmcError::Weights {
        tensor: tensor.into(),
        reason: reason.into(),
    }
}

impl Mlp {
    /// Builds a network from `(W_l, b_l)` pairs, W_l of shape out_l × in_l, and an optional
    /// input normalisation. Layers 0 … L−2 are followed by tanh, layer L−1 is linear.
    ///
    /// Errors ([`OsmcError::Weights`], naming the tensor as in the weight file,
    /// `layers.{l}.weight` / `.bias` / `normalisation.offset` …): no layers, an empty
    /// matrix, a bias of the wrong length, shapes that do not chain (in_{l+1} ≠ out_l), a
    /// normalisation of the wrong length, any non-finite number.
    pub fn new(
        layers: Vec<(DMatrix<f64>, Vec<f64>)>,
        normalisation: Option<Normalisation>,
    ) -> Result<Self> {
        let mut weights = Vec::with_capacity(layers.len());
        let mut biases = Vec::with_capacity(layers.len());
        for (l, (w, b)) in layers.into_iter().enumerate() {
            let name = format!("layers.{l}.weight");
            check_finite_tensor(&name, w.as_slice())?;
            weights.push(Mat::from_fn(w.nrows(), w.ncols(), |i, j| w[(i, j)]));
            biases.push(b);
        }
        Self::from_parts(weights, biases, normalisation)
    }

    /// Builds a network from row-major weight data (as stored in a weight file):
    /// `(data, [out, in], bias)` per layer. Same checks as [`Mlp::new`].
    pub fn from_row_major(
        layers: Vec<(Vec<f64>, [usize; 2], Vec<f64>)>,
        normalisation: Option<Normalisation>,
    ) -> Result<Self> {
        let mut weights = Vec::with_capacity(layers.len());
        let mut biases = Vec::with_capacity(layers.len());
        for (l, (data, [rows, cols], b)) in layers.into_iter().enumerate() {
            let name = format!("layers.{l}.weight");
            if rows.checked_mul(cols) != Some(data.len()) {
                return Err(weights_err(
                    name,
                    format!(
                        "shape ({rows}, {cols}) needs {} numbers, got {}",
                        rows * cols,
                        data.len()
                    ),
                ));
            }
            check_finite_tensor(&name, &data)?;
            weights.push(Mat::from_fn(rows, cols, |i, j| data[i * cols + j]));
            biases.push(b);
        }
        Self::from_parts(weights, biases, normalisation)
    }

    fn from_parts(
        weights: Vec<Mat<f64>>,
        biases: Vec<Vec<f64>>,
        normalisation: Option<Normalisation>,
    ) -> Result<Self> {
        if weights.is_empty() {
            return Err(weights_err(
                "layers.0.weight",
                "a network needs at least one layer",
            ));
        }
        for (l, (w, b)) in weights.iter().zip(&biases).enumerate() {
            let (rows, cols) = (w.nrows(), w.ncols());
            if rows == 0 || cols == 0 {
                return Err(weights_err(
                    format!("layers.{l}.weight"),
                    format!("shape ({rows}, {cols}) is empty"),
                ));
            }
            if b.len() != rows {
                return Err(weights_err(
                    format!("layers.{l}.bias"),
                    format!(
                        "shape ({},) does not match layers.{l}.weight of shape ({rows}, {cols}): expected ({rows},)",
                        b.len()
                    ),
                ));
            }
            check_finite_tensor(&format!("layers.{l}.bias"), b)?;
            if l > 0 {
                let prev = weights[l - 1].nrows();
                if cols != prev {
                    return Err(weights_err(
                        format!("layers.{l}.weight"),
                        format!(
                            "shape ({rows}, {cols}) does not chain: layers.{}.weight has {prev} outputs, so {prev} inputs are expected",
                            l - 1
                        ),
                    ));
                }
            }
        }
        let n = weights[0].ncols();
        let (offset, scale, normalised) = match normalisation {
            None => (vec![0.0; n], vec![1.0; n], false),
            Some(Normalisation { offset, scale }) => {
                for (what, v) in [
                    ("normalisation.offset", &offset),
                    ("normalisation.scale", &scale),
                ] {
                    if v.len() != n {
                        return Err(weights_err(
                            what,
                            format!(
                                "length {} does not match the network input size n = {n}",
                                v.len()
                            ),
                        ));
                    }
                    check_finite_tensor(what, v)?;
                }
                (offset, scale, true)
            }
        };
        let transposed = weights.iter().map(|w| w.transpose().to_owned()).collect();
        Ok(Mlp {
            weights,
            transposed,
            biases,
            offset,
            scale,
            normalised,
            arch: pulp::Arch::new(),
        })
    }

    /// A network with seeded random weights for tests and benches: `sizes` = [n, width₁, …,
    /// r], Xavier-uniform weights U(±√(6/(in+out))), biases U(±0.1).
    pub fn random(sizes: &[usize], seed: u64) -> Result<Self> {
        if sizes.len() < 2 {
            return Err(weights_err(
                "layers.0.weight",
                format!("sizes {sizes:?} need at least an input and an output size"),
            ));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut layers = Vec::with_capacity(sizes.len() - 1);
        for w in sizes.windows(2) {
            let (fan_in, fan_out) = (w[0], w[1]);
            let bound = (6.0 / (fan_in + fan_out).max(1) as f64).sqrt();
            let weight = DMatrix::from_fn(fan_out, fan_in, |_, _| rng.random_range(-bound..bound));
            let bias = (0..fan_out).map(|_| rng.random_range(-0.1..0.1)).collect();
            layers.push((weight, bias));
        }
        Self::new(layers, None)
    }

    /// The same network with another input normalisation (`None` removes it).
    pub fn with_normalisation(self, normalisation: Option<Normalisation>) -> Result<Self> {
        Self::from_parts(self.weights, self.biases, normalisation)
    }

    /// L, the number of layers (hidden layers + the linear output layer).
    pub fn num_layers(&self) -> usize {
        self.weights.len()
    }

    /// Layer sizes [n, width₁, …, r].
    pub fn sizes(&self) -> Vec<usize> {
        let mut s = vec![self.weights[0].ncols()];
        s.extend(self.weights.iter().map(|w| w.nrows()));
        s
    }

    /// W_l (out_l × in_l).
    pub fn weight(&self, l: usize) -> Option<MatRef<'_, f64>> {
        self.weights.get(l).map(|w| w.as_ref())
    }

    /// b_l (length out_l).
    pub fn bias(&self, l: usize) -> Option<&[f64]> {
        self.biases.get(l).map(|b| b.as_slice())
    }

    /// The input normalisation, if any.
    pub fn normalisation(&self) -> Option<Normalisation> {
        self.normalised.then(|| Normalisation {
            offset: self.offset.clone(),
            scale: self.scale.clone(),
        })
    }

    /// W_l (or W_lᵀ when `transpose`) as the left factor of a product with `k` right-hand
    /// columns, in the stored layout for which faer's kernel is fastest. Measured on the
    /// thesis's sizes (benches/BASELINES.md): a matrix–vector product (k = 1) is ≈ 1.7×
    /// faster with a row-major matrix (dot products) than with a column-major one (axpys),
    /// while a k ≥ 2 product is 3–4× faster with a column-major left factor. Keeping both
    /// layouts costs memory only.
    fn op(&self, l: usize, transpose: bool, k: usize) -> MatRef<'_, f64> {
        match (transpose, k == 1) {
            (false, true) => self.transposed[l].transpose(),
            (false, false) => self.weights[l].as_ref(),
            (true, true) => self.weights[l].transpose(),
            (true, false) => self.transposed[l].as_ref(),
        }
    }

    fn n(&self) -> usize {
        self.weights[0].ncols()
    }

    fn r(&self) -> usize {
        self.weights[self.weights.len() - 1].nrows()
    }

    /// Allocates the workspace. It also runs one evaluation of each kind, because faer's
    /// matrix–matrix kernel allocates a per-thread packing buffer on its first use; after
    /// this (on the same thread) no call allocates.
    pub fn workspace(&self) -> MlpWorkspace {
        let (n, r) = (self.n(), self.r());
        let cols = (n + 1).max(3);
        let max_width = self.weights.iter().map(|w| w.ncols()).max().unwrap_or(n);
        let mut ws = MlpWorkspace {
            input: vec![0.0; n * cols],
            layer: self
                .weights
                .iter()
                .map(|w| vec![0.0; w.nrows() * cols])
                .collect(),
            back: [vec![0.0; max_width * r], vec![0.0; max_width * r]],
            cols,
        };
        let q = vec![0.0; n];
        let mut phi = vec![0.0; r];
        let mut jac = DMatrix::zeros(r, n);
        for mode in [Accumulation::Forward, Accumulation::Reverse] {
            // Cannot fail: every shape was made to match above.
            let _ = self.value_and_jacobian_with(&mut ws, &q, &mut phi, &mut jac, mode);
        }
        let _ = self.jacobian_dot_times(&mut ws, &q, &q, &mut phi);
        ws
    }

    fn check_workspace(&self, ws: &MlpWorkspace) -> Result<()> {
        let n = self.n();
        let expected = (n + 1).max(3);
        if ws.cols != expected
            || ws.input.len() != n * expected
            || ws.layer.len() != self.weights.len()
            || ws.back[0].len() < self.r()
        {
            return Err(OsmcError::dim(
                "MLP workspace",
                format!(
                    "one made by this network (n = {n}, {} layers)",
                    self.weights.len()
                ),
                format!("{} layers, {} columns", ws.layer.len(), ws.cols),
            ));
        }
        for (l, w) in self.weights.iter().enumerate() {
            if ws.layer[l].len() != w.nrows() * expected {
                return Err(OsmcError::dim(
                    "MLP workspace",
                    format!("layer {l} of {} units", w.nrows()),
                    format!("{} entries", ws.layer[l].len()),
                ));
            }
        }
        Ok(())
    }

    /// The forward sweep on `k` columns: the input block [q̃ | …] must be filled in
    /// `ws.input`; afterwards `ws.layer[l]` holds [a_l | …], with `hidden` applied to the
    /// hidden layers' blocks after adding the bias to column 0. The output layer gets
    /// its bias added to column 0 only.
    fn sweep(
        &self,
        ws: &mut MlpWorkspace,
        k: usize,
        hidden: impl Fn(pulp::Arch, &mut [f64], usize),
    ) {
        let n = self.n();
        let last = self.weights.len() - 1;
        for (l, (w, b)) in self.weights.iter().zip(&self.biases).enumerate() {
            let out = w.nrows();
            let (before, rest) = ws.layer.split_at_mut(l);
            let rhs: &[f64] = if l == 0 {
                &ws.input[..n * k]
            } else {
                &before[l - 1][..w.ncols() * k]
            };
            let dst = &mut rest[0][..out * k];
            matmul(
                MatMut::from_column_major_slice_mut(dst, out, k),
                Accum::Replace,
                self.op(l, false, k),
                MatRef::from_column_major_slice(rhs, w.ncols(), k),
                1.0,
                Par::Seq,
            );
            for (z, bi) in dst[..out].iter_mut().zip(b) {
                *z += bi;
            }
            if l < last {
                hidden(self.arch, dst, out);
            }
        }
    }

    fn check_phi(&self, phi: &[f64]) -> Result<()> {
        if phi.len() != self.r() {
            return Err(OsmcError::dim("phi", self.r(), phi.len()));
        }
        Ok(())
    }

    fn check_jac(&self, jac: &DMatrix<f64>) -> Result<()> {
        let (r, n) = (self.r(), self.n());
        if jac.shape() != (r, n) {
            return Err(OsmcError::dim(
                "jacobian",
                format!("({r}, {n})"),
                format!("({}, {})", jac.nrows(), jac.ncols()),
            ));
        }
        Ok(())
    }

    fn load_input(&self, ws: &mut MlpWorkspace, q: &[f64]) {
        for ((x, &qi), (&o, &s)) in ws
            .input
            .iter_mut()
            .zip(q)
            .zip(self.offset.iter().zip(&self.scale))
        {
            *x = (qi - o) * s;
        }
    }

    /// Value pass only (one column): afterwards ws.layer[l][..out_l] = a_l, and the output
    /// block holds φ.
    fn forward_value(&self, ws: &mut MlpWorkspace, q: &[f64]) {
        self.load_input(ws, q);
        self.sweep(ws, 1, |arch, block, out| {
            tanh_layer(arch, &mut block[..out])
        });
    }
}

fn check_finite_tensor(name: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(weights_err(
            name,
            format!("element {i} is not finite ({})", v[i]),
        )),
        None => Ok(()),
    }
}
