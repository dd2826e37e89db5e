//! The elementwise work of one tanh layer of the MLP (thesis eq. 5.5) and of its first
//! and second derivatives, vectorised under runtime SIMD dispatch.
//!
//! Each kernel is a [`pulp::WithSimd`] whose `with_simd` is `#[inline(always)]`: pulp calls
//! it from a function compiled with the detected target features (AVX2/FMA …), so the
//! loops, including the inlined [`tanh`], auto-vectorise for them. (A closure passed to
//! `Arch::dispatch` is not reliably inlined there and then runs as scalar SSE2 code.)

use super::tanh::tanh;
use pulp::{Simd, WithSimd};

/// a ← tanh a.
struct Value<'a> {
    a: &'a mut [f64],
}

impl WithSimd for Value<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        for x in self.a.iter_mut() {
            *x = tanh(*x);
        }
    }
}

/// a ← tanh a, then every direction column d ← (1 − a²) ⊙ d (forward accumulation).
struct WithDirections<'a> {
    a: &'a mut [f64],
    dirs: &'a mut [f64],
}

impl WithSimd for WithDirections<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        for x in self.a.iter_mut() {
            *x = tanh(*x);
        }
        let a = &*self.a;
        for col in self.dirs.chunks_exact_mut(a.len()) {
            for (d, &h) in col.iter_mut().zip(a) {
                *d *= 1.0 - h * h;
            }
        }
    }
}

/// Value, first and second derivative along a line: with h = tanh z,
/// ḣ = (1 − h²) ż, ḧ = (1 − h²) z̈ − 2 h (1 − h²) ż².
struct SecondOrder<'a> {
    z: &'a mut [f64],
    zd: &'a mut [f64],
    zdd: &'a mut [f64],
}

impl WithSimd for SecondOrder<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        for ((x, zd), zdd) in self
            .z
            .iter_mut()
            .zip(self.zd.iter_mut())
            .zip(self.zdd.iter_mut())
        {
            let h = tanh(*x);
            let d = 1.0 - h * h;
            let v = *zd;
            *x = h;
            *zd = d * v;
            *zdd = d * *zdd - 2.0 * h * d * v * v;
        }
    }
}

/// Every column g of `cols` ← (1 − h²) ⊙ g (reverse accumulation: Gᵀ ← D Gᵀ).
struct ScaleColumns<'a> {
    cols: &'a mut [f64],
    h: &'a [f64],
}

impl WithSimd for ScaleColumns<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        for col in self.cols.chunks_exact_mut(self.h.len()) {
            for (g, &hi) in col.iter_mut().zip(self.h) {
                *g *= 1.0 - hi * hi;
            }
        }
    }
}

/// a ← tanh a.
pub fn tanh_layer(arch: pulp::Arch, a: &mut [f64]) {
    arch.dispatch(Value { a });
}

/// a ← tanh a and each `a.len()`-long column of `dirs` scaled by 1 − a².
pub fn tanh_layer_with_directions(arch: pulp::Arch, a: &mut [f64], dirs: &mut [f64]) {
    arch.dispatch(WithDirections { a, dirs });
}

/// (z, ż, z̈) ← (h, ḣ, ḧ) of h = tanh z along a line (equal lengths).
pub fn tanh_layer_second_order(arch: pulp::Arch, z: &mut [f64], zd: &mut [f64], zdd: &mut [f64]) {
    arch.dispatch(SecondOrder { z, zd, zdd });
}

/// Each `h.len()`-long column of `cols` scaled by 1 − h² (h = the layer's tanh output).
pub fn scale_by_tanh_derivative(arch: pulp::Arch, cols: &mut [f64], h: &[f64]) {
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
