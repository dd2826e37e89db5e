//! The forward sweep of the network (eq. 5.5: z_l = W_l a_{l−1} + b_l, a_l = tanh z_l) on
//! a block of columns, its workspace, and the argument checks — one implementation for
//! every [`MlpScalar`].

use super::panel::MAX_PANEL_COLUMNS;
use super::{Accumulation, MixedValue, Mlp, MlpScalar, MlpWorkspace, Params};
use crate::coords::activation::tanh_layer;
use crate::error::{OsmcError, Result};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use nalgebra::DMatrix;

impl Mlp {
    /// Allocates the f64 workspace (see [`Mlp::workspace_in`]).
    pub fn workspace(&self) -> MlpWorkspace {
        self.workspace_in::<f64>()
    }

    /// Allocates the workspace of an evaluation in `T`. It also runs one evaluation of each
    /// kind, so that anything allocated lazily on first use (per thread) is allocated here;
    /// after this (on the same thread) no call allocates.
    pub fn workspace_in<T: MlpScalar>(&self) -> MlpWorkspace<T> {
        let (n, r) = (self.n(), self.r());
        let p = T::params(self);
        let cols = block_columns(n);
        let max_width = p.weights.iter().map(|w| w.ncols()).max().unwrap_or(n);
        let zero = T::cast_f64(0.0);
        let mut ws = MlpWorkspace {
            input: vec![zero; n * cols],
            layer: p
                .weights
                .iter()
                .map(|w| vec![zero; w.nrows() * cols])
                .collect(),
            back: [vec![zero; max_width * r], vec![zero; max_width * r]],
            cols,
            mixed: None,
        };
        let q = vec![zero; n];
        let mut phi = vec![zero; r];
        let mut jac = DMatrix::from_element(r, n, zero);
        for mode in [Accumulation::Forward, Accumulation::Reverse] {
            // Cannot fail: every shape was made to match above.
            let _ = self.value_and_jacobian_with(&mut ws, &q, &mut phi, &mut jac, mode);
        }
        let _ = self.jacobian_dot_times_in(&mut ws, &q, &q, &mut phi);
        let mut jac_dot = jac.clone();
        let _ = self.value_jacobian_and_rate_in(&mut ws, &q, &q, &mut phi, &mut jac, &mut jac_dot);
        ws
    }

    /// An f32 workspace that also carries the value in f64 (mixed precision): every f32
    /// evaluation into it computes φ as the f64 network does — the f32 weights widened
    /// exactly, in the same pass over W — beside the f32 derivative columns. Set the f64
    /// input with [`Self::load_value_input`] before each evaluation and read φ with
    /// [`Self::mixed_value`]. (Crate-internal: `Coordinates::with_precision(Precision::Mixed)` is the public face.)
    pub(crate) fn workspace_mixed(&self) -> MlpWorkspace<f32> {
        let mut ws = self.workspace_in::<f32>();
        ws.mixed = Some(MixedValue {
            input: vec![0.0; self.n()],
            layers: self
                .p64
                .weights
                .iter()
                .map(|w| vec![0.0; w.nrows()])
                .collect(),
        });
        ws
    }

    /// The normalised f64 input (q − o) ⊙ s of a mixed evaluation (no-op otherwise).
    pub(crate) fn load_value_input(&self, ws: &mut MlpWorkspace<f32>, q: &[f64]) {
        if let Some(m) = &mut ws.mixed {
            for ((x, &qi), (&o, &s)) in m
                .input
                .iter_mut()
                .zip(q)
                .zip(self.p64.offset.iter().zip(&self.p64.scale))
            {
                *x = (qi - o) * s;
            }
        }
    }

    /// φ in f64 from the last mixed evaluation.
    pub(crate) fn mixed_value<'w>(&self, ws: &'w MlpWorkspace<f32>) -> Option<&'w [f64]> {
        ws.mixed
            .as_ref()
            .map(|m| &m.layers[self.num_layers() - 1][..self.r()])
    }

    pub(super) fn check_workspace<T>(&self, ws: &MlpWorkspace<T>) -> Result<()> {
        let n = self.n();
        let layers = self.num_layers();
        let expected = block_columns(n);
        if ws.cols != expected
            || ws.input.len() != n * expected
            || ws.layer.len() != layers
            || ws.back[0].len() < self.r()
        {
            return Err(OsmcError::dim(
                "MLP workspace",
                format!("one made by this network (n = {n}, {layers} layers)"),
                format!("{} layers, {} columns", ws.layer.len(), ws.cols),
            ));
        }
        for (l, w) in self.p64.weights.iter().enumerate() {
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
    pub(super) fn sweep<T: MlpScalar>(
        &self,
        ws: &mut MlpWorkspace<T>,
        k: usize,
        hidden: impl Fn(pulp::Arch, &mut [T], usize),
    ) {
        self.sweep_with_scratch(ws, k, 0, hidden);
    }

    /// [`Self::sweep`] whose `hidden` step sees `scratch` more columns after the k of the
    /// product (workspace columns the product does not touch).
    pub(super) fn sweep_with_scratch<T: MlpScalar>(
        &self,
        ws: &mut MlpWorkspace<T>,
        k: usize,
        scratch: usize,
        hidden: impl Fn(pulp::Arch, &mut [T], usize),
    ) {
        let p: &Params<T> = T::params(self);
        let last = p.weights.len() - 1;
        for (l, b) in p.biases.iter().enumerate() {
            self.layer_product(ws, l, k);
            let out = b.len();
            let dst = &mut ws.layer[l][..out * (k + scratch)];
            if let Some(m) = &mut ws.mixed {
                // The f64 value: bias in f64, tanh in f64; the f32 block's value column takes
                // the rounded f64 pre-activation, so its derivative factors start from it.
                let z64 = &mut m.layers[l];
                for (z, &bi) in z64.iter_mut().zip(&self.p64.biases[l]) {
                    *z += bi;
                }
                for (z, &v) in dst[..out].iter_mut().zip(z64.iter()) {
                    *z = T::cast_f64(v);
                }
                if l < last {
                    tanh_layer(self.arch, z64);
                }
            } else {
                for (z, &bi) in dst[..out].iter_mut().zip(b) {
                    *z += bi;
                }
            }
            if l < last {
                hidden(self.arch, dst, out);
            }
        }
    }

    /// The product of layer `l` in a forward sweep on `k` columns: `ws.layer[l]` ←
    /// W_l [a_{l−1} | …], by the panel kernel for k ≤ [`MAX_PANEL_COLUMNS`] and faer's
    /// matrix product beyond (the Panda's one-sweep rate carries 15 columns: a general
    /// kernel reads W once for all of them, measured faster than two panel passes of 8 + 7
    /// also on a 48-wide network, benches/BASELINES.md).
    fn layer_product<T: MlpScalar>(&self, ws: &mut MlpWorkspace<T>, l: usize, k: usize) {
        let p: &Params<T> = T::params(self);
        let packed = &p.packed[l];
        let (out, inn) = (packed.rows(), packed.cols());
        let (before, rest) = ws.layer.split_at_mut(l);
        let rhs: &[T] = if l == 0 {
            &ws.input[..inn * k]
        } else {
            &before[l - 1][..inn * k]
        };
        let dst = &mut rest[0][..out * k];
        if k <= MAX_PANEL_COLUMNS {
            match &mut ws.mixed {
                Some(m) => {
                    let (before64, rest64) = m.layers.split_at_mut(l);
                    let v64: &[f64] = if l == 0 { &m.input } else { &before64[l - 1] };
                    T::product_mixed(self.arch, packed, (rhs, k, dst), (v64, &mut rest64[0]));
                }
                None => packed.product(self.arch, rhs, k, dst),
            }
            return;
        }
        matmul(
            MatMut::from_column_major_slice_mut(dst, out, k),
            Accum::Replace,
            p.weights[l].as_ref(),
            MatRef::from_column_major_slice(rhs, inn, k),
            T::ONE,
            Par::Seq,
        );
        if let Some(m) = &mut ws.mixed {
            // Wider than the panel kernel: the f64 value in a pass of its own (with column 0
            // recomputed beside it, the same sums).
            let (before64, rest64) = m.layers.split_at_mut(l);
            let v64: &[f64] = if l == 0 { &m.input } else { &before64[l - 1] };
            T::product_mixed(
                self.arch,
                packed,
                (&rhs[..inn], 1, &mut dst[..out]),
                (v64, &mut rest64[0]),
            );
        }
    }

    /// The layer products of a forward sweep on `k` columns and nothing else (no bias, tanh
    /// or derivative factors), on whatever the workspace holds: the roofline the benches
    /// compare the sweeps with. Not a numerical operation.
    #[doc(hidden)]
    pub fn forward_products_in<T: MlpScalar>(&self, ws: &mut MlpWorkspace<T>, k: usize) {
        let k = k.min(ws.cols);
        for l in 0..self.num_layers() {
            self.layer_product(ws, l, k);
        }
    }

    pub(super) fn check_phi<T>(&self, phi: &[T]) -> Result<()> {
        if phi.len() != self.r() {
            return Err(OsmcError::dim("phi", self.r(), phi.len()));
        }
        Ok(())
    }

    pub(super) fn check_jac<T: MlpScalar>(&self, jac: &DMatrix<T>) -> Result<()> {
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

    pub(super) fn load_input<T: MlpScalar>(&self, ws: &mut MlpWorkspace<T>, q: &[T]) {
        let p = T::params(self);
        for ((x, &qi), (&o, &s)) in ws
            .input
            .iter_mut()
            .zip(q)
            .zip(p.offset.iter().zip(&p.scale))
        {
            *x = (qi - o) * s;
        }
    }

    /// Value pass only (one column): afterwards ws.layer[l][..out_l] = a_l, and the output
    /// block holds φ.
    pub(super) fn forward_value<T: MlpScalar>(&self, ws: &mut MlpWorkspace<T>, q: &[T]) {
        self.load_input(ws, q);
        self.sweep(ws, 1, |arch, block, out| {
            tanh_layer(arch, &mut block[..out])
        });
    }

    /// φ(q) into `phi` (the trait's `value`, in any scalar).
    pub(super) fn value_in<T: MlpScalar>(
        &self,
        ws: &mut MlpWorkspace<T>,
        q: &[T],
        phi: &mut [T],
    ) -> Result<()> {
        check_input("q", q, self.n())?;
        self.check_phi(phi)?;
        self.check_workspace(ws)?;
        self.forward_value(ws, q);
        phi.copy_from_slice(&ws.layer[self.num_layers() - 1][..self.r()]);
        Ok(())
    }
}

/// Columns of a sweep block: [a | A] (1 + n), [a | ȧ | ä] (3) or [a | A | Ȧ] (1 + 2n) and
/// a scratch column for the rate sweep's elementwise step.
fn block_columns(n: usize) -> usize {
    (2 * n + 2).max(3)
}

/// Length n and finite entries, in any scalar (the error reports the value widened).
pub(super) fn check_input<T: MlpScalar>(what: &str, v: &[T], n: usize) -> Result<()> {
    if v.len() != n {
        return Err(OsmcError::dim(what, n, v.len()));
    }
    match v.iter().position(|&x| !x.widen().is_finite()) {
        Some(index) => Err(OsmcError::NonFinite {
            what: what.to_string(),
            index,
            value: v[index].widen(),
        }),
        None => Ok(()),
    }
}
