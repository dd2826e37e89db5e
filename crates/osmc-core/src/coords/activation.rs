//! The elementwise work of one tanh layer of the MLP (thesis eq. 5.5) and of its first
//! and second derivatives, vectorised under runtime SIMD dispatch.
//!
//! Each kernel is a [`pulp::WithSimd`] whose `with_simd` is `#[inline(always)]`: pulp calls
//! it from a function compiled with the detected target features (AVX2/FMA …), so the
//! loops, including the inlined [`tanh`], auto-vectorise for them. (A closure passed to
//! `Arch::dispatch` is not reliably inlined there and then runs as scalar SSE2 code.)
//!
//! The kernels are generic over [`Act`], the element type with its branch-free tanh: f64
//! ([`tanh`]) and f32 ([`tanh_f32`]). Each instance is monomorphised and inlined into
//! pulp's feature-specific function exactly like a concrete one.

use super::tanh::tanh;
use super::tanh_f32::tanh_f32;
use pulp::{Simd, WithSimd};
use std::ops::{Add, Mul, MulAssign, Sub};

/// An element type of the network's elementwise work: arithmetic, the constants the
/// derivative factors need, and a tanh that vectorises when inlined into a loop.
pub trait Act:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + MulAssign + 'static
{
    /// 1.
    const ONE: Self;
    /// 2.
    const TWO: Self;
    /// 0.
    const ZERO: Self;
    /// tanh of one element, branch-free (see the tanh modules for method and accuracy).
    fn fast_tanh(self) -> Self;
}

impl Act for f64 {
    const ONE: f64 = 1.0;
    const TWO: f64 = 2.0;
    const ZERO: f64 = 0.0;
    #[inline(always)]
    fn fast_tanh(self) -> f64 {
        tanh(self)
    }
}

impl Act for f32 {
    const ONE: f32 = 1.0;
    const TWO: f32 = 2.0;
    const ZERO: f32 = 0.0;
    #[inline(always)]
    fn fast_tanh(self) -> f32 {
        tanh_f32(self)
    }
}

/// a ← tanh a.
struct Value<'a, T> {
    a: &'a mut [T],
}

impl<T: Act> WithSimd for Value<'_, T> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        for x in self.a.iter_mut() {
            *x = x.fast_tanh();
        }
    }
}

/// a ← tanh a, then every direction column d ← (1 − a²) ⊙ d (forward accumulation).
struct WithDirections<'a, T> {
    a: &'a mut [T],
    dirs: &'a mut [T],
}

impl<T: Act> WithSimd for WithDirections<'_, T> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        for x in self.a.iter_mut() {
            *x = x.fast_tanh();
        }
        let a = &*self.a;
        for col in self.dirs.chunks_exact_mut(a.len()) {
            for (d, &h) in col.iter_mut().zip(a) {
                *d *= T::ONE - h * h;
            }
        }
    }
}

/// Value, first and second derivative along a line: with h = tanh z,
/// ḣ = (1 − h²) ż, ḧ = (1 − h²) z̈ − 2 h (1 − h²) ż².
struct SecondOrder<'a, T> {
    z: &'a mut [T],
    zd: &'a mut [T],
    zdd: &'a mut [T],
}

impl<T: Act> WithSimd for SecondOrder<'_, T> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        for ((x, zd), zdd) in self
            .z
            .iter_mut()
            .zip(self.zd.iter_mut())
            .zip(self.zdd.iter_mut())
        {
            let h = x.fast_tanh();
            let d = T::ONE - h * h;
            let v = *zd;
            *x = h;
            *zd = d * v;
            *zdd = d * *zdd - T::TWO * h * d * v * v;
        }
    }
}

/// The block [z | Z_A | Ż_A | scratch] (out × (2 + 2n), column-major) of one layer of the
/// rate sweep ← [h | A | Ȧ | …] with h = tanh z, d = 1 − h², A = d ⊙ Z_A, ż = Z_A q̇,
/// ḋ = −2 h d ż and Ȧ = d ⊙ Ż_A + ḋ ⊙ Z_A (columnwise ⊙): the derivative along q̇ of
/// A = ∂a/∂q, exact for any direction q̇. Column by column, so that every loop vectorises
/// (ż and then ḋ live in the scratch column).
struct WithRate<'a, T> {
    block: &'a mut [T],
    out: usize,
    qd: &'a [T],
}

impl<T: Act> WithSimd for WithRate<'_, T> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        let (out, n) = (self.out, self.qd.len());
        let (a, rest) = self.block.split_at_mut(out);
        let (za, rest) = rest.split_at_mut(n * out);
        let (zad, rest) = rest.split_at_mut(n * out);
        let dd = &mut rest[..out];
        // ż = Z_A q̇
        dd.fill(T::ZERO);
        for (col, &v) in za.chunks_exact(out).zip(self.qd) {
            for (s, &z) in dd.iter_mut().zip(col) {
                *s = *s + z * v;
            }
        }
        // h, and ḋ = −2 h (1 − h²) ż in place of ż; a keeps h.
        for (x, s) in a.iter_mut().zip(dd.iter_mut()) {
            let h = x.fast_tanh();
            *x = h;
            *s = T::ZERO - T::TWO * h * (T::ONE - h * h) * *s;
        }
        let (a, dd) = (&*a, &*dd);
        for (col, cold) in za.chunks_exact_mut(out).zip(zad.chunks_exact_mut(out)) {
            for (((z, zd), &h), &s) in col.iter_mut().zip(cold.iter_mut()).zip(a).zip(dd) {
                let d = T::ONE - h * h;
                *zd = d * *zd + s * *z;
                *z *= d;
            }
        }
    }
}

/// Every column g of `cols` ← (1 − h²) ⊙ g (reverse accumulation: Gᵀ ← D Gᵀ).
struct ScaleColumns<'a, T> {
    cols: &'a mut [T],
    h: &'a [T],
}

impl<T: Act> WithSimd for ScaleColumns<'_, T> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        for col in self.cols.chunks_exact_mut(self.h.len()) {
            for (g, &hi) in col.iter_mut().zip(self.h) {
                *g *= T::ONE - hi * hi;
            }
        }
    }
}

/// a ← tanh a.
pub fn tanh_layer<T: Act>(arch: pulp::Arch, a: &mut [T]) {
    arch.dispatch(Value { a });
}

/// a ← tanh a and each `a.len()`-long column of `dirs` scaled by 1 − a².
pub fn tanh_layer_with_directions<T: Act>(arch: pulp::Arch, a: &mut [T], dirs: &mut [T]) {
    arch.dispatch(WithDirections { a, dirs });
}

/// (z, ż, z̈) ← (h, ḣ, ḧ) of h = tanh z along a line (equal lengths).
pub fn tanh_layer_second_order<T: Act>(arch: pulp::Arch, z: &mut [T], zd: &mut [T], zdd: &mut [T]) {
    arch.dispatch(SecondOrder { z, zd, zdd });
}

/// One hidden layer of the rate sweep: [z | Z_A | Ż_A] ← [h | A | Ȧ] along q̇ (see
/// `WithRate`); `block` is out × (2 + 2n) column-major (the last column scratch),
/// n = `qd.len()` ≥ 1.
pub fn tanh_layer_with_rate<T: Act>(arch: pulp::Arch, block: &mut [T], out: usize, qd: &[T]) {
    arch.dispatch(WithRate { block, out, qd });
}

/// Each `h.len()`-long column of `cols` scaled by 1 − h² (h = the layer's tanh output).
pub fn scale_by_tanh_derivative<T: Act>(arch: pulp::Arch, cols: &mut [T], h: &[T]) {
    arch.dispatch(ScaleColumns { cols, h });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_match_their_scalar_formulas() {
        let arch = pulp::Arch::new();
        let z: Vec<f64> = (0..37).map(|i| (i as f64 - 18.0) * 0.23).collect();
        let zd: Vec<f64> = (0..37).map(|i| (i as f64 * 0.7).sin()).collect();
        let zdd: Vec<f64> = (0..37).map(|i| (i as f64 * 0.3).cos()).collect();
        let (mut a, mut b, mut c) = (z.clone(), zd.clone(), zdd.clone());
        tanh_layer_second_order(arch, &mut a, &mut b, &mut c);
        let mut v = z.clone();
        tanh_layer(arch, &mut v);
        let mut w = z.clone();
        let mut dirs = [zd.clone(), zdd.clone()].concat();
        tanh_layer_with_directions(arch, &mut w, &mut dirs);
        let mut g = [zd.clone(), zdd.clone()].concat();
        scale_by_tanh_derivative(arch, &mut g, &v);
        for i in 0..37 {
            let h = z[i].tanh();
            let d = 1.0 - h * h;
            assert!((a[i] - h).abs() < 1e-15 && (v[i] - h).abs() < 1e-15 && w[i] == v[i]);
            assert!((b[i] - d * zd[i]).abs() < 1e-15);
            assert!((c[i] - (d * zdd[i] - 2.0 * h * d * zd[i] * zd[i])).abs() < 1e-15);
            assert!(
                (dirs[i] - d * zd[i]).abs() < 1e-15 && (dirs[37 + i] - d * zdd[i]).abs() < 1e-15
            );
            assert_eq!(g[i], dirs[i]);
            assert_eq!(g[37 + i], dirs[37 + i]);
        }
    }
}
