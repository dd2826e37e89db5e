//! Mixed precision: the f32 panel product with one more column in f64, the f32 weights
//! widened exactly as they stream in (the network's value as the f64 network computes it).

use super::{GROUP, MAX_PANEL_COLUMNS, PackedLayer, group_of};
use pulp::{Simd, WithSimd};

/// The f32 product with one more column in f64: `dst64` (out) = W · `v64` with the f32
/// weights widened exactly to f64 as they are loaded — the network's value computed as the
/// f64 network computes it, in the same stream over W as the f32 derivative columns
/// ([`Coordinates::with_precision`](crate::coords::Coordinates::with_precision) with [`Precision::Mixed`](crate::coords::Precision::Mixed)). AVX-512 and AVX2 widen 8 or 4 lanes at a
/// time; elsewhere the value column is a plain f64 loop after the f32 product.
pub(crate) fn product_with_f64_value(
    w: &PackedLayer<f32>,
    arch: pulp::Arch,
    (b, k, dst): (&[f32], usize, &mut [f32]),
    (v64, dst64): (&[f64], &mut [f64]),
) {
    assert!(
        (1..=MAX_PANEL_COLUMNS).contains(&k)
            && b.len() >= w.inn * k
            && dst.len() >= w.out * k
            && v64.len() >= w.inn
            && dst64.len() >= w.out,
        "mixed panel product: k = {k}, B {}, dst {}, value input {}, value output {} for {} × {}",
        b.len(),
        dst.len(),
        v64.len(),
        dst64.len(),
        w.out,
        w.inn
    );
    if arch.dispatch(Mixed {
        w,
        b,
        k,
        dst: &mut *dst,
        v64,
        dst64: &mut *dst64,
    }) {
        return;
    }
    // No widening vector path: the f32 product, then the same f64 sum one element at a time.
    w.product(arch, b, k, dst);
    let p = w.lanes;
    let panels = w.out.div_ceil(p);
    for panel in 0..panels {
        let (first, g) = group_of(panel, panels);
        let r = panel - first;
        for t in 0..p.min(w.out - panel * p) {
            let mut s = 0.0f64;
            for (j, &x) in v64[..w.inn].iter().enumerate() {
                s = f64::from(w.data()[(first * w.inn + j * g + r) * p + t]).mul_add(x, s);
            }
            dst64[panel * p + t] = s;
        }
    }
}

/// [`PanelElem::product_mixed`](super::PanelElem::product_mixed) for f32.
pub(super) fn panel_mixed_f32(
    arch: pulp::Arch,
    w: &PackedLayer<f32>,
    cols: (&[f32], usize, &mut [f32]),
    value: (&[f64], &mut [f64]),
) {
    product_with_f64_value(w, arch, cols, value);
}

/// [`PanelElem::product_mixed`](super::PanelElem::product_mixed) for f64: the value column is one more f64 product.
pub(super) fn panel_mixed_f64(
    arch: pulp::Arch,
    w: &PackedLayer<f64>,
    (b, k, dst): (&[f64], usize, &mut [f64]),
    (v64, dst64): (&[f64], &mut [f64]),
) {
    w.product(arch, b, k, dst);
    w.product(arch, v64, 1, dst64);
}

/// A SIMD level that widens one f32 vector into two f64 vectors.
trait Widen: Simd {
    fn widen(self, v: Self::f32s) -> [Self::f64s; 2];
}

#[cfg(target_arch = "x86_64")]
impl Widen for pulp::x86::V4 {
    #[inline(always)]
    fn widen(self, v: pulp::f32x16) -> [pulp::f64x8; 2] {
        let [lo, hi]: [pulp::f32x8; 2] = pulp::cast(v);
        [
            self.convert_f32x8_to_f64x8(lo),
            self.convert_f32x8_to_f64x8(hi),
        ]
    }
}

#[cfg(target_arch = "x86_64")]
impl Widen for pulp::x86::V3 {
    #[inline(always)]
    fn widen(self, v: pulp::f32x8) -> [pulp::f64x4; 2] {
        let [lo, hi]: [pulp::f32x4; 2] = pulp::cast(v);
        [
            self.convert_f32x4_to_f64x4(lo),
            self.convert_f32x4_to_f64x4(hi),
        ]
    }
}

/// The fused kernel of [`product_with_f64_value`]; `true` when a vector path ran.
struct Mixed<'a> {
    w: &'a PackedLayer<f32>,
    b: &'a [f32],
    k: usize,
    dst: &'a mut [f32],
    v64: &'a [f64],
    dst64: &'a mut [f64],
}

impl WithSimd for Mixed<'_> {
    type Output = bool;
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> bool {
        // The dispatch is generic; the widening exists for the concrete x86 levels, which
        // the type id picks out (a constant after monomorphisation).
        #[cfg(target_arch = "x86_64")]
        {
            let any = &simd as &dyn std::any::Any;
            if let Some(&v4) = any.downcast_ref::<pulp::x86::V4>() {
                mixed_k::<_, 2>(v4, self);
                return true;
            }
            if let Some(&v3) = any.downcast_ref::<pulp::x86::V3>() {
                mixed_k::<_, 1>(v3, self);
                return true;
            }
        }
        let _ = (simd, self);
        false
    }
}

/// [`mixed_panels`] with the column count as a constant.
#[inline(always)]
fn mixed_k<S: Widen, const R: usize>(simd: S, m: Mixed<'_>) {
    match m.k {
        1 => mixed_panels::<S, R, 1>(simd, m),
        2 => mixed_panels::<S, R, 2>(simd, m),
        3 => mixed_panels::<S, R, 3>(simd, m),
        4 => mixed_panels::<S, R, 4>(simd, m),
        5 => mixed_panels::<S, R, 5>(simd, m),
        6 => mixed_panels::<S, R, 6>(simd, m),
        7 => mixed_panels::<S, R, 7>(simd, m),
        8 => mixed_panels::<S, R, 8>(simd, m),
        _ => unreachable!("checked by product_with_f64_value"),
    }
}

/// dst = W B (K f32 columns) and dst64 = W v64 (the f32 weights widened to f64 as loaded),
/// R panels at a time: per j, R panel rows feed R·K f32 FMAs and, widened, 2R f64 FMAs.
#[inline(always)]
fn mixed_panels<S: Widen, const R: usize, const K: usize>(simd: S, m: Mixed<'_>) {
    let Mixed {
        w,
        b,
        dst,
        v64,
        dst64,
        ..
    } = m;
    let (out, inn) = (w.out, w.inn);
    debug_assert_eq!(w.lanes, S::F32_LANES);
    let panels = out.div_ceil(S::F32_LANES);
    let cols: [&[f32]; K] = std::array::from_fn(|c| &b[c * inn..(c + 1) * inn]);
    let (vecs, _) = S::as_simd_f32s(w.data());
    let mut first = 0;
    while first < panels {
        let g = GROUP.min(panels - first);
        let block = &vecs[first * inn..(first + g) * inn];
        let mut r0 = 0;
        while r0 < g {
            if r0 + R <= g {
                mixed_group::<S, R, K>(
                    simd,
                    block,
                    g,
                    r0,
                    first,
                    (&cols, &mut *dst),
                    (v64, &mut *dst64),
                    (out, inn),
                );
                r0 += R;
            } else {
                mixed_group::<S, 1, K>(
                    simd,
                    block,
                    g,
                    r0,
                    first,
                    (&cols, &mut *dst),
                    (v64, &mut *dst64),
                    (out, inn),
                );
                r0 += 1;
            }
        }
        first += g;
    }
}

/// Panels r0 … r0 + RR − 1 of the group at panel `first` (g panels) for [`mixed_panels`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn mixed_group<S: Widen, const RR: usize, const K: usize>(
    simd: S,
    block: &[S::f32s],
    g: usize,
    r0: usize,
    first: usize,
    (cols, dst): (&[&[f32]; K], &mut [f32]),
    (v64, dst64): (&[f64], &mut [f64]),
    (out, inn): (usize, usize),
) {
    let zero = simd.splat_f32s(0.0);
    let zero64 = simd.splat_f64s(0.0);
    let mut acc = [[zero; RR]; K];
    let mut acc64 = [[zero64; 2]; RR];
    for j in 0..inn {
        let row = &block[j * g + r0..j * g + r0 + RR];
        let rows: [S::f32s; RR] = std::array::from_fn(|r| row[r]);
        for c in 0..K {
            let bj = simd.splat_f32s(cols[c][j]);
            for r in 0..RR {
                acc[c][r] = simd.mul_add_e_f32s(rows[r], bj, acc[c][r]);
            }
        }
        let bx = simd.splat_f64s(v64[j]);
        for r in 0..RR {
            let [lo, hi] = simd.widen(rows[r]);
            acc64[r][0] = simd.mul_add_e_f64s(lo, bx, acc64[r][0]);
            acc64[r][1] = simd.mul_add_e_f64s(hi, bx, acc64[r][1]);
        }
    }
    for r in 0..RR {
        let i0 = (first + r0 + r) * S::F32_LANES;
        let len = S::F32_LANES.min(out - i0);
        for c in 0..K {
            simd.partial_store_f32s(&mut dst[c * out + i0..c * out + i0 + len], acc[c][r]);
        }
        for (h, &v) in acc64[r].iter().enumerate() {
            let s0 = i0 + h * S::F64_LANES;
            if s0 < out {
                let l = S::F64_LANES.min(out - s0);
                simd.partial_store_f64s(&mut dst64[s0..s0 + l], v);
            }
        }
    }
}
