//! The derivatives of the network: N(q) by forward or reverse accumulation and Ṅ(q, q̇) q̇
//! along a line (formulas in the parent module's docs), and the coordinate trait on them,
//! in f64 and f32 through one implementation generic over [`MlpScalar`].

use super::sweep::check_input;
use super::{Accumulation, Mlp, MlpScalar, MlpWorkspace};
use crate::coords::SelfMotionCoordinates;
use crate::coords::activation::{
    scale_by_tanh_derivative, tanh_layer_second_order, tanh_layer_with_directions,
    tanh_layer_with_rate,
};
use crate::error::{OsmcError, Result};
use nalgebra::DMatrix;

impl Mlp {
    /// φ(q) and N(q) with a chosen accumulation order (the trait method uses
    /// [`Accumulation::Auto`]). Both orders give the same N to rounding. In any
    /// [`MlpScalar`]: f64 with an [`Mlp::workspace`], f32 with a `workspace_in::<f32>()`.
    pub fn value_and_jacobian_with<T: MlpScalar>(
        &self,
        ws: &mut MlpWorkspace<T>,
        q: &[T],
        phi: &mut [T],
        jac: &mut DMatrix<T>,
        mode: Accumulation,
    ) -> Result<()> {
        let (n, r) = (self.n(), self.r());
        check_input("q", q, n)?;
        self.check_phi(phi)?;
        self.check_jac(jac)?;
        self.check_workspace(ws)?;
        if mode.is_forward(n, r) {
            self.jacobian_forward(ws, q, phi, jac);
        } else {
            self.jacobian_reverse(ws, q, phi, jac);
        }
        Ok(())
    }

    /// Forward accumulation: blocks [a | A] with A = ∂a/∂q, k = 1 + n columns.
    fn jacobian_forward<T: MlpScalar>(
        &self,
        ws: &mut MlpWorkspace<T>,
        q: &[T],
        phi: &mut [T],
        jac: &mut DMatrix<T>,
    ) {
        let n = self.n();
        let k = n + 1;
        let p = T::params(self);
        self.load_input(ws, q);
        // ∂q̃/∂q = diag(s).
        for j in 0..n {
            let col = &mut ws.input[(j + 1) * n..(j + 2) * n];
            col.fill(T::cast_f64(0.0));
            col[j] = p.scale[j];
        }
        self.sweep(ws, k, |arch, block, out| {
            let (a, dirs) = block.split_at_mut(out);
            tanh_layer_with_directions(arch, a, dirs);
        });
        let outb = &ws.layer[self.num_layers() - 1];
        let r = self.r();
        phi.copy_from_slice(&outb[..r]);
        for j in 0..n {
            for i in 0..r {
                jac[(i, j)] = outb[(j + 1) * r + i];
            }
        }
    }

    /// Reverse accumulation: value pass, then Gᵀ ← W_lᵀ D_l Gᵀ from the output backwards.
    fn jacobian_reverse<T: MlpScalar>(
        &self,
        ws: &mut MlpWorkspace<T>,
        q: &[T],
        phi: &mut [T],
        jac: &mut DMatrix<T>,
    ) {
        let (n, r) = (self.n(), self.r());
        let p = T::params(self);
        self.forward_value(ws, q);
        let last = self.num_layers() - 1;
        phi.copy_from_slice(&ws.layer[last][..r]);
        // Gᵀ starts as W_Lᵀ (in_L × r); the hidden layers then scale and multiply it.
        let w_out = &p.weights[last];
        let mut width = w_out.ncols();
        {
            let g = &mut ws.back[0][..width * r];
            for c in 0..r {
                for j in 0..width {
                    g[c * width + j] = w_out[(c, j)];
                }
            }
        }
        let mut cur = 0;
        for l in (0..last).rev() {
            let w = &p.weights[l];
            let h = &ws.layer[l][..width];
            let [b0, b1] = &mut ws.back;
            let (src, dst) = if cur == 0 { (b0, b1) } else { (b1, b0) };
            let src = &mut src[..width * r];
            scale_by_tanh_derivative(self.arch, src, h);
            let inw = w.ncols();
            let dst = &mut dst[..inw * r];
            p.packed_t[l].product_chunked(self.arch, src, r, dst);
            width = inw;
            cur = 1 - cur;
        }
        let g = &ws.back[cur][..n * r];
        for j in 0..n {
            for i in 0..r {
                jac[(i, j)] = g[i * n + j] * p.scale[j];
            }
        }
    }
}

impl Mlp {
    /// Ṅ(q, q̇) q̇ (the trait's `jacobian_dot_times`, in any scalar).
    pub(super) fn jacobian_dot_times_in<T: MlpScalar>(
        &self,
        ws: &mut MlpWorkspace<T>,
        q: &[T],
        qd: &[T],
        out: &mut [T],
    ) -> Result<()> {
        let (n, r) = (self.n(), self.r());
        check_input("q", q, n)?;
        check_input("qd", qd, n)?;
        if out.len() != r {
            return Err(OsmcError::dim("jacobian_dot_times out", r, out.len()));
        }
        self.check_workspace(ws)?;
        let p = T::params(self);
        // Input block [q̃ | s ⊙ q̇ | 0].
        self.load_input(ws, q);
        for j in 0..n {
            ws.input[n + j] = p.scale[j] * qd[j];
            ws.input[2 * n + j] = T::cast_f64(0.0);
        }
        self.sweep(ws, 3, |arch, block, out| {
            let (a, rest) = block.split_at_mut(out);
            let (ad, add) = rest.split_at_mut(out);
            tanh_layer_second_order(arch, a, ad, &mut add[..out]);
        });
        // The output layer is linear: z̈_L = W_L ä_{L−1} (the bias only entered column 0).
        let outb = &ws.layer[self.num_layers() - 1];
        out.copy_from_slice(&outb[2 * r..3 * r]);
        Ok(())
    }
}

impl Mlp {
    /// φ(q), N(q) and Ṅ(q, q̇) (the trait's `value_jacobian_and_rate`, in any scalar): one
    /// forward sweep of the blocks [a | A | Ȧ] (1 + 2n columns; the layer rule is in
    /// `activation::tanh_layer_with_rate`; input [q̃ | diag(s) | 0]; the linear output layer
    /// gives [φ | N | Ṅ]), whatever the shape: for many joints and few coordinates N alone is
    /// cheaper in reverse, but Ṅ would then take 2n Hessian–vector products by polarisation
    /// (on the Panda's 7 → 256 → 128 → 1 network 14 of them, ≈ 7× the one sweep of 15
    /// columns).
    pub(super) fn value_jacobian_and_rate_in<T: MlpScalar>(
        &self,
        ws: &mut MlpWorkspace<T>,
        q: &[T],
        qd: &[T],
        phi: &mut [T],
        jac: &mut DMatrix<T>,
        jac_dot: &mut DMatrix<T>,
    ) -> Result<()> {
        let (n, r) = (self.n(), self.r());
        check_input("q", q, n)?;
        check_input("qd", qd, n)?;
        self.check_phi(phi)?;
        self.check_jac(jac)?;
        self.check_jac(jac_dot)?;
        self.check_workspace(ws)?;
        let k = 1 + 2 * n;
        let p = T::params(self);
        self.load_input(ws, q);
        let zero = T::cast_f64(0.0);
        ws.input[n..k * n].fill(zero);
        for j in 0..n {
            ws.input[(j + 1) * n + j] = p.scale[j];
        }
        self.sweep_with_scratch(ws, k, 1, |arch, block, out| {
            tanh_layer_with_rate(arch, block, out, qd);
        });
        let outb = &ws.layer[self.num_layers() - 1];
        phi.copy_from_slice(&outb[..r]);
        for j in 0..n {
            for i in 0..r {
                jac[(i, j)] = outb[(j + 1) * r + i];
                jac_dot[(i, j)] = outb[(n + j + 1) * r + i];
            }
        }
        Ok(())
    }
}

/// The trait in one scalar, forwarding to the generic implementation.
macro_rules! coordinates_in {
    ($t:ty, $doc:literal) => {
        #[doc = $doc]
        impl SelfMotionCoordinates<$t> for Mlp {
            type Workspace = MlpWorkspace<$t>;

            fn input_dim(&self) -> usize {
                self.n()
            }

            fn output_dim(&self) -> usize {
                self.r()
            }

            fn workspace(&self) -> MlpWorkspace<$t> {
                self.workspace_in::<$t>()
            }

            fn value(&self, ws: &mut MlpWorkspace<$t>, q: &[$t], phi: &mut [$t]) -> Result<()> {
                self.value_in(ws, q, phi)
            }

            fn value_and_jacobian(
                &self,
                ws: &mut MlpWorkspace<$t>,
                q: &[$t],
                phi: &mut [$t],
                jac: &mut DMatrix<$t>,
            ) -> Result<()> {
                self.value_and_jacobian_with(ws, q, phi, jac, Accumulation::Auto)
            }

            fn jacobian_dot_times(
                &self,
                ws: &mut MlpWorkspace<$t>,
                q: &[$t],
                qd: &[$t],
                out: &mut [$t],
            ) -> Result<()> {
                self.jacobian_dot_times_in(ws, q, qd, out)
            }

            fn value_jacobian_and_rate(
                &self,
                ws: &mut MlpWorkspace<$t>,
                q: &[$t],
                qd: &[$t],
                phi: &mut [$t],
                jac: &mut DMatrix<$t>,
                jac_dot: &mut DMatrix<$t>,
            ) -> Result<()> {
                self.value_jacobian_and_rate_in(ws, q, qd, phi, jac, jac_dot)
            }
        }
    };
}

coordinates_in!(f64, "The network in f64 (the default scalar).");
coordinates_in!(
    f32,
    "The network in f32, with the weights as trained (an F32 file's numbers) and the f32 tanh \
     (`coords/tanh_f32.rs`, ≤ 1.5 ulp)."
);
