//! The scalars the network evaluates in, and the network's numbers in each of them.
//!
//! One implementation of the sweeps (`sweep.rs`, `derivatives.rs`) serves f64 and f32: it is
//! generic over [`MlpScalar`], which bundles what the sweeps need from a scalar — faer's
//! matrix product (`faer::traits::ComplexField`), the vectorised elementwise kernels
//! (`activation::Act`, with the f64 or f32 tanh) and the network's parameters stored in
//! that scalar.

use super::Mlp;
use super::panel::{PackedLayer, PanelElem};
use crate::coords::Real;
use crate::coords::activation::Act;
use crate::coords::tensors::RawLayer;
use faer::Mat;

/// A scalar an [`Mlp`] evaluates in: f64 (the default) or f32 (the network at the
/// precision it was trained in). Sealed: the network stores its parameters in exactly these.
pub trait MlpScalar: Real + faer::traits::ComplexField + Act + PanelElem + sealed::Sealed {}

impl MlpScalar for f64 {}
impl MlpScalar for f32 {}

pub(crate) mod sealed {
    use super::{Mlp, Params};

    /// What the generic sweeps need beyond arithmetic (not nameable outside the crate).
    pub trait Sealed: Sized {
        /// The network's parameters in this scalar.
        fn params(mlp: &Mlp) -> &Params<Self>;
        /// An f64 (an input normalisation, a constant) in this scalar, rounded.
        fn cast_f64(x: f64) -> Self;
        /// Widened to f64 (for error reports).
        fn widen(self) -> f64;
        /// Element `i` of a stored tensor in this scalar (f32 data stays as stored).
        fn tensor_elem(v: &crate::coords::tensors::Values, i: usize) -> Self;
    }

    impl Sealed for f64 {
        fn params(mlp: &Mlp) -> &Params<f64> {
            &mlp.p64
        }
        #[inline(always)]
        fn cast_f64(x: f64) -> f64 {
            x
        }
        fn widen(self) -> f64 {
            self
        }
        fn tensor_elem(v: &crate::coords::tensors::Values, i: usize) -> f64 {
            v.get_f64(i)
        }
    }

    impl Sealed for f32 {
        fn params(mlp: &Mlp) -> &Params<f32> {
            &mlp.p32
        }
        #[inline(always)]
        fn cast_f64(x: f64) -> f32 {
            x as f32
        }
        fn widen(self) -> f64 {
            f64::from(self)
        }
        fn tensor_elem(v: &crate::coords::tensors::Values, i: usize) -> f32 {
            v.get_f32(i)
        }
    }
}

/// The network's numbers in one scalar (see [`Mlp`]).
#[derive(Debug, Clone)]
pub struct Params<T> {
    /// W_l, shape out_l × in_l (faer, column-major).
    pub(super) weights: Vec<Mat<T>>,
    /// W_l packed in panels for the skinny products of the sweeps (`panel/`).
    pub(super) packed: Vec<PackedLayer<T>>,
    /// W_lᵀ packed the same way, for reverse accumulation's Gᵀ ← W_lᵀ D_l Gᵀ (r columns).
    pub(super) packed_t: Vec<PackedLayer<T>>,
    /// b_l, length out_l.
    pub(super) biases: Vec<Vec<T>>,
    /// o and s; identity (o = 0, s = 1) when absent.
    pub(super) offset: Vec<T>,
    pub(super) scale: Vec<T>,
}

impl<T: MlpScalar> Params<T> {
    /// The parameters of already checked layers, each number taken in T (f32 tensors as
    /// stored, f64 ones rounded for T = f32).
    pub(super) fn from_raw(layers: &[RawLayer], offset: &[f64], scale: &[f64]) -> Self {
        let mut weights = Vec::with_capacity(layers.len());
        let mut biases = Vec::with_capacity(layers.len());
        for layer in layers {
            let [rows, cols] = layer.shape;
            let w = &layer.weight;
            weights.push(Mat::from_fn(rows, cols, |i, j| {
                T::tensor_elem(w, i * cols + j)
            }));
            biases.push((0..rows).map(|i| T::tensor_elem(&layer.bias, i)).collect());
        }
        let packed = weights
            .iter()
            .map(|w| PackedLayer::new(pulp::Arch::new(), w.nrows(), w.ncols(), |i, j| w[(i, j)]))
            .collect();
        let packed_t = weights
            .iter()
            .map(|w| PackedLayer::new(pulp::Arch::new(), w.ncols(), w.nrows(), |i, j| w[(j, i)]))
            .collect();
        let mut p = Params {
            weights,
            packed,
            packed_t,
            biases,
            offset: Vec::new(),
            scale: Vec::new(),
        };
        p.set_normalisation(offset, scale);
        p
    }

    pub(super) fn set_normalisation(&mut self, offset: &[f64], scale: &[f64]) {
        self.offset = offset.iter().map(|&x| T::cast_f64(x)).collect();
        self.scale = scale.iter().map(|&x| T::cast_f64(x)).collect();
    }
}
