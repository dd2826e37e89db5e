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
//! Layer products run through the panel kernel (`panel/`: W and Wᵀ packed once) — forward
//! blocks of up to 8 columns and the r reverse rows, so a small layer pays no general-product
//! packing or dispatch there — and through faer's product for wider forward blocks (the
//! Panda's one-sweep rate); elementwise work (tanh, the derivative factors) runs vectorised
//! under `pulp`'s runtime dispatch. The network
//! evaluates in f64 (the default, `SelfMotionCoordinates<f64>`) or in f32
//! (`SelfMotionCoordinates<f32>`, with the weights as trained: an F32 weight file's numbers
//! are kept, not rounded back from f64) by one implementation generic over [`MlpScalar`]
//! (`scalar.rs`), with the same accumulation choice. All scratch lives in an
//! [`MlpWorkspace<T>`], so no call allocates once it exists. The network and its
//! constructors are here; the value sweep in `sweep.rs`, the derivatives in `derivatives.rs`.

mod derivatives;
mod panel;
mod scalar;
mod sweep;

pub use scalar::MlpScalar;

use super::tensors::{RawLayer, Values, check_network, check_normalisation, weights_err};
use crate::error::Result;
use faer::MatRef;
use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scalar::Params;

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
/// into an [`MlpWorkspace`], in f64 or f32.
///
/// The parameters are held in both scalars: the f64 copy is exact for weights given in f32
/// or f64, the f32 copy holds an F32 file's numbers as stored (and the f32 rounding of
/// weights given in f64).
#[derive(Debug, Clone)]
pub struct Mlp {
    p64: Params<f64>,
    p32: Params<f32>,
    /// The input normalisation as given (f64, as in the file's metadata).
    normalisation: Option<Normalisation>,
    arch: pulp::Arch,
}

/// Preallocated scratch of one [`Mlp`] evaluation in the scalar `T` (see
/// [`Mlp::workspace`], [`Mlp::workspace_in`]).
#[derive(Debug)]
pub struct MlpWorkspace<T = f64> {
    /// Network input block, n × COLS column-major: [q̃ | directions …].
    input: Vec<T>,
    /// Per layer l, out_l × COLS column-major: [a_l | derivatives …].
    layer: Vec<Vec<T>>,
    /// Reverse accumulation ping-pong buffers, max width × r.
    back: [Vec<T>; 2],
    /// Columns allocated per block.
    cols: usize,
    /// The value column in f64 beside an f32 evaluation ([`Mlp::workspace_mixed`]).
    mixed: Option<MixedValue>,
}

/// The f64 value sweep of a mixed-precision evaluation: the normalised input and each
/// layer's value (z, then tanh z for the hidden layers), computed from the f32 weights
/// widened exactly, in the same pass over W as the f32 derivative columns.
#[derive(Debug)]
pub(crate) struct MixedValue {
    input: Vec<f64>,
    layers: Vec<Vec<f64>>,
}

impl Mlp {
    /// Builds a network from `(W_l, b_l)` pairs, W_l of shape out_l × in_l, and an optional
    /// input normalisation. Layers 0 … L−2 are followed by tanh, layer L−1 is linear.
    ///
    /// Errors ([`crate::OsmcError::Weights`], naming the tensor as in the weight file,
    /// `layers.{l}.weight` / `.bias` / `normalisation.offset` …): no layers, an empty
    /// matrix, a bias of the wrong length, shapes that do not chain (in_{l+1} ≠ out_l), a
    /// normalisation of the wrong length, any non-finite number. The checks are the weight
    /// format's (`coords/tensors.rs`), shared with the file loader.
    pub fn new(
        layers: Vec<(DMatrix<f64>, Vec<f64>)>,
        normalisation: Option<Normalisation>,
    ) -> Result<Self> {
        let raw = layers
            .into_iter()
            .map(|(w, b)| RawLayer {
                // Row-major, as in the file.
                weight: Values::F64(w.transpose().as_slice().to_vec()),
                shape: [w.nrows(), w.ncols()],
                bias: Values::F64(b),
            })
            .collect();
        Self::from_raw(raw, normalisation)
    }

    /// Builds a network from row-major weight data (as stored in a weight file):
    /// `(data, [out, in], bias)` per layer. Same checks as [`Mlp::new`].
    pub fn from_row_major(
        layers: Vec<(Vec<f64>, [usize; 2], Vec<f64>)>,
        normalisation: Option<Normalisation>,
    ) -> Result<Self> {
        let raw = layers
            .into_iter()
            .map(|(w, shape, b)| RawLayer {
                weight: Values::F64(w),
                shape,
                bias: Values::F64(b),
            })
            .collect();
        Self::from_raw(raw, normalisation)
    }

    /// [`Mlp::from_row_major`] with f32 weights (a network trained in f32): the f32
    /// evaluation uses exactly these numbers, the f64 one their exact widening.
    pub fn from_row_major_f32(
        layers: Vec<(Vec<f32>, [usize; 2], Vec<f32>)>,
        normalisation: Option<Normalisation>,
    ) -> Result<Self> {
        let raw = layers
            .into_iter()
            .map(|(w, shape, b)| RawLayer {
                weight: Values::F32(w),
                shape,
                bias: Values::F32(b),
            })
            .collect();
        Self::from_raw(raw, normalisation)
    }

    /// The one constructor: checks the layers (`tensors::check_network`) and stores them in
    /// both scalars.
    pub(crate) fn from_raw(
        layers: Vec<RawLayer>,
        normalisation: Option<Normalisation>,
    ) -> Result<Self> {
        check_network(&layers, normalisation.as_ref())?;
        let n = layers[0].shape[1];
        let (offset, scale) = match &normalisation {
            None => (vec![0.0; n], vec![1.0; n]),
            Some(Normalisation { offset, scale }) => (offset.clone(), scale.clone()),
        };
        Ok(Mlp {
            p64: Params::from_raw(&layers, &offset, &scale),
            p32: Params::from_raw(&layers, &offset, &scale),
            normalisation,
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
    pub fn with_normalisation(mut self, normalisation: Option<Normalisation>) -> Result<Self> {
        let n = self.n();
        let (offset, scale) = match &normalisation {
            None => (vec![0.0; n], vec![1.0; n]),
            Some(norm) => {
                check_normalisation(n, norm)?;
                (norm.offset.clone(), norm.scale.clone())
            }
        };
        self.p64.set_normalisation(&offset, &scale);
        self.p32.set_normalisation(&offset, &scale);
        self.normalisation = normalisation;
        Ok(self)
    }

    /// L, the number of layers (hidden layers + the linear output layer).
    pub fn num_layers(&self) -> usize {
        self.p64.weights.len()
    }

    /// Layer sizes [n, width₁, …, r].
    pub fn sizes(&self) -> Vec<usize> {
        let mut s = vec![self.n()];
        s.extend(self.p64.weights.iter().map(|w| w.nrows()));
        s
    }

    /// W_l (out_l × in_l) in f64.
    pub fn weight(&self, l: usize) -> Option<MatRef<'_, f64>> {
        self.weight_in(l)
    }

    /// b_l (length out_l) in f64.
    pub fn bias(&self, l: usize) -> Option<&[f64]> {
        self.bias_in(l)
    }

    /// W_l (out_l × in_l) as the evaluation in `T` uses it (`weight_in::<f32>` gives an F32
    /// file's numbers as stored).
    pub fn weight_in<T: MlpScalar>(&self, l: usize) -> Option<MatRef<'_, T>> {
        T::params(self).weights.get(l).map(|w| w.as_ref())
    }

    /// b_l (length out_l) as the evaluation in `T` uses it.
    pub fn bias_in<T: MlpScalar>(&self, l: usize) -> Option<&[T]> {
        T::params(self).biases.get(l).map(|b| b.as_slice())
    }

    /// Checks that every number survives the conversion to f32 (|x| ≤ f32::MAX): a weight
    /// beyond the f32 range would turn into ±inf there and φ and N into NaN, so an f32 or
    /// mixed evaluation of such a file is refused, naming the tensor and the element.
    pub fn check_f32_range(&self) -> crate::Result<()> {
        let out_of_range = |x: f64| !(x as f32).is_finite();
        for l in 0..self.num_layers() {
            let w = &self.p64.weights[l];
            for j in 0..w.ncols() {
                for i in 0..w.nrows() {
                    if out_of_range(w[(i, j)]) {
                        return Err(f32_err(
                            &format!("layers.{l}.weight"),
                            &format!("row {i}, column {j}"),
                            w[(i, j)],
                        ));
                    }
                }
            }
            if let Some(i) = self.p64.biases[l].iter().position(|&b| out_of_range(b)) {
                return Err(f32_err(
                    &format!("layers.{l}.bias"),
                    &format!("index {i}"),
                    self.p64.biases[l][i],
                ));
            }
        }
        if let Some(norm) = &self.normalisation {
            for (what, v) in [
                ("normalisation.offset", &norm.offset),
                ("normalisation.scale", &norm.scale),
            ] {
                if let Some(i) = v.iter().position(|&x| out_of_range(x)) {
                    return Err(f32_err(what, &format!("index {i}"), v[i]));
                }
            }
        }
        Ok(())
    }

    /// The input normalisation, if any.
    pub fn normalisation(&self) -> Option<Normalisation> {
        self.normalisation.clone()
    }

    /// n, the number of inputs (joints).
    pub fn input_dim(&self) -> usize {
        self.n()
    }

    /// r, the number of outputs (coordinates).
    pub fn output_dim(&self) -> usize {
        self.r()
    }

    fn n(&self) -> usize {
        self.p64.weights[0].ncols()
    }

    fn r(&self) -> usize {
        self.p64.weights[self.p64.weights.len() - 1].nrows()
    }
}

fn f32_err(tensor: &str, at: &str, value: f64) -> crate::OsmcError {
    crate::coords::tensors::weights_err(
        tensor,
        format!(
            "element at {at} is {value:e}, beyond the f32 range (±{:e}): f32 or mixed precision would make it infinite; use precision \"f64\"",
            f32::MAX
        ),
    )
}
