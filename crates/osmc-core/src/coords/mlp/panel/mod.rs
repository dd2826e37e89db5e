//! The layer product Z = W B of the network's sweeps for a few right-hand columns
//! (B = [a | A | …], k ≤ [`MAX_PANEL_COLUMNS`]), register-blocked, under runtime SIMD dispatch.
//!
//! Why not faer's matrix product: the sweeps multiply a wide matrix (512 × 256 in the thesis's
//! networks) by a *skinny* block of 1 to 2n + 1 columns. A general kernel packs and tiles for
//! square products; measured on these shapes it reaches ≈ 15 multiply–adds per cycle and costs
//! nearly as much for 3 columns as for 4 (benches/BASELINES.md, "f32 coordinates"), while the
//! product is a stream over W doing k multiply–adds per weight. This kernel keeps that stream:
//!
//! - W is stored once more, **packed in panels** one SIMD vector high (16 rows of f32 under
//!   AVX-512, 8 under AVX2; the last panel zero-padded), four panels to a group, interleaved
//!   by column: a group holds its 4 panel rows of column 0, then of column 1, …, so a sweep
//!   reads W as one sequential stream. The product is bound by that stream (the weights come
//!   from L2: k ≤ 3 columns cost the same as one), so its layout matters more than the FMAs.
//! - The k columns' partial sums of R panels (R·k vectors) stay in registers for the whole
//!   pass over j: per j, R panel loads and k broadcasts feed R·k fused multiply–adds. R is
//!   chosen by k and the register file (32 vector registers under AVX-512, 16 under AVX2).
//! - Explicit `pulp` vector operations inside a [`pulp::WithSimd`], so pulp compiles the kernel
//!   once per instruction set and picks one at run time. (Plain loops over fixed-size arrays
//!   were measured 10× slower: LLVM kept the accumulators in memory and issued scalar FMAs.)
//!
//! Each entry is one FMA chain over j in order, the same sum as a dot product.

use pulp::{Simd, WithSimd};

/// The most right-hand columns the panel kernel carries; wider blocks use faer.
pub(crate) const MAX_PANEL_COLUMNS: usize = 8;

/// One layer's W (out × in) packed in panels (see the module docs).
#[derive(Debug)]
pub struct PackedLayer<T> {
    /// panels × in × lanes, panel-major, from `start` on: the buffer is over-allocated by
    /// one cache line and the panels start at its first 64-byte boundary, so no vector
    /// load straddles two lines (a large allocation is typically 16 bytes off a page).
    buf: Vec<T>,
    start: usize,
    len: usize,
    out: usize,
    inn: usize,
    /// Panel height: the SIMD lanes of `T` on this machine.
    lanes: usize,
}

/// A zeroed buffer of `len` + one cache line of elements and the index of its first element
/// on a 64-byte boundary.
fn aligned_buffer<T: Clone>(len: usize, fill: T) -> (Vec<T>, usize) {
    let size = std::mem::size_of::<T>().max(1);
    let extra = 64 / size;
    let buf = vec![fill; len + extra];
    let misalign = (buf.as_ptr() as usize) % 64;
    let start = if misalign == 0 {
        0
    } else {
        (64 - misalign) / size
    };
    (buf, start)
}

impl<T: Clone> Clone for PackedLayer<T> {
    /// A new buffer, aligned afresh (a derived clone would keep the offset of the old one).
    fn clone(&self) -> Self {
        // The buffer always holds the extra line, so it has a first element.
        let (mut buf, start) = aligned_buffer(self.len, self.buf[0].clone());
        buf[start..start + self.len].clone_from_slice(self.data());
        PackedLayer {
            buf,
            start,
            len: self.len,
            out: self.out,
            inn: self.inn,
            lanes: self.lanes,
        }
    }
}

impl<T> PackedLayer<T> {
    /// The packed panels.
    fn data(&self) -> &[T] {
        &self.buf[self.start..self.start + self.len]
    }
}

/// Panels are stored in groups of this many, interleaved by column (one sequential stream
/// per group: the rows of all its panels at column j, then at j + 1, …).
const GROUP: usize = 4;

/// The group of a panel: its first panel and the number of panels in it (the last group
/// holds the remainder).
fn group_of(panel: usize, panels: usize) -> (usize, usize) {
    let first = panel / GROUP * GROUP;
    (first, GROUP.min(panels - first))
}

/// An element type the panel kernel works on.
pub trait PanelElem: Copy + Default + Send + Sync + 'static {
    /// SIMD lanes of this scalar under `arch`.
    fn lanes(arch: pulp::Arch) -> usize;
    /// The product with one more column computed in f64 (`v64` → `dst64`): for f32 the
    /// weights widened exactly as loaded ([`product_with_f64_value`]), for f64 a plain product.
    fn product_mixed(
        arch: pulp::Arch,
        w: &PackedLayer<Self>,
        cols: (&[Self], usize, &mut [Self]),
        value: (&[f64], &mut [f64]),
    );
    /// The product in this scalar (dispatches on k).
    fn panel_product(
        arch: pulp::Arch,
        w: &PackedLayer<Self>,
        b: &[Self],
        k: usize,
        dst: &mut [Self],
    );
}

impl<T: PanelElem> PackedLayer<T> {
    /// Packs W given by `w(i, j)`, shape out × in, for the SIMD width `arch` detects.
    pub(crate) fn new(
        arch: pulp::Arch,
        out: usize,
        inn: usize,
        w: impl Fn(usize, usize) -> T,
    ) -> Self {
        let p = T::lanes(arch);
        let panels = out.div_ceil(p);
        let len = panels * inn * p;
        let (mut buf, start) = aligned_buffer(len, T::default());
        let data = &mut buf[start..start + len];
        for panel in 0..panels {
            let (first, g) = group_of(panel, panels);
            let r = panel - first;
            for j in 0..inn {
                for t in 0..p {
                    let i = panel * p + t;
                    if i < out {
                        data[(first * inn + j * g + r) * p + t] = w(i, j);
                    }
                }
            }
        }
        PackedLayer {
            buf,
            start,
            len,
            out,
            inn,
            lanes: p,
        }
    }

    /// dst (out × k, column-major) = W · B with B (in × k, column-major), k ≤ 8, with the
    /// `arch` the layer was packed for.
    pub(crate) fn product(&self, arch: pulp::Arch, b: &[T], k: usize, dst: &mut [T]) {
        assert!(
            (1..=MAX_PANEL_COLUMNS).contains(&k)
                && b.len() >= self.inn * k
                && dst.len() >= self.out * k,
            "panel product: k = {k}, B {} (need {}), dst {} (need {})",
            b.len(),
            self.inn * k,
            dst.len(),
            self.out * k
        );
        T::panel_product(arch, self, b, k, dst);
    }
}

/// The kernel for one scalar: `$t` with pulp's `$v` vector operations.
macro_rules! panel_kernel {
    ($t:ty, $vec:ident, $lanes:ident, $as_simd:ident, $splat:ident, $fma:ident, $store:ident, $prod:ident, $mixed:ident) => {
        /// The product with K columns, R panels at a time (a last group of fewer panels
        /// one at a time).
        struct $prod<'a, const R: usize, const K: usize> {
            w: &'a PackedLayer<$t>,
            b: &'a [$t],
            dst: &'a mut [$t],
        }

        impl<const R: usize, const K: usize> WithSimd for $prod<'_, R, K> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: Simd>(self, simd: S) {
                let $prod { w, b, dst } = self;
                // Packed for this arch (the same detection): one vector per panel row.
                assert_eq!(w.lanes, S::$lanes, "panel height");
                let (out, inn) = (w.out, w.inn);
                let panels = out.div_ceil(S::$lanes);
                let cols: [&[$t]; K] = std::array::from_fn(|c| &b[c * inn..(c + 1) * inn]);
                let (vecs, _) = S::$as_simd(w.data());
                let mut first = 0;
                while first < panels {
                    let g = GROUP.min(panels - first);
                    let base = first * inn;
                    let mut r0 = 0;
                    while r0 < g {
                        if r0 + R <= g {
                            group::<S, R, K>(
                                simd,
                                vecs,
                                base,
                                g,
                                r0,
                                inn,
                                &cols,
                                dst,
                                out,
                                first + r0,
                            );
                            r0 += R;
                        } else {
                            group::<S, 1, K>(
                                simd,
                                vecs,
                                base,
                                g,
                                r0,
                                inn,
                                &cols,
                                dst,
                                out,
                                first + r0,
                            );
                            r0 += 1;
                        }
                    }
                    first += g;
                }

                /// Panels p0 … p0 + R − 1 (panels r0 … of the group at `base` with g panels).
                #[inline(always)]
                #[allow(clippy::too_many_arguments)]
                fn group<S: Simd, const R: usize, const K: usize>(
                    simd: S,
                    vecs: &[S::$vec],
                    base: usize,
                    g: usize,
                    r0: usize,
                    inn: usize,
                    cols: &[&[$t]; K],
                    dst: &mut [$t],
                    out: usize,
                    p0: usize,
                ) {
                    let zero = simd.$splat(0.0);
                    let mut acc = [[zero; R]; K];
                    let block = &vecs[base..base + inn * g];
                    for j in 0..inn {
                        let row = &block[j * g + r0..j * g + r0 + R];
                        let rows: [S::$vec; R] = std::array::from_fn(|r| row[r]);
                        for c in 0..K {
                            let bj = simd.$splat(cols[c][j]);
                            for r in 0..R {
                                acc[c][r] = simd.$fma(rows[r], bj, acc[c][r]);
                            }
                        }
                    }
                    for c in 0..K {
                        for r in 0..R {
                            let i0 = (p0 + r) * S::$lanes;
                            let len = S::$lanes.min(out - i0);
                            simd.$store(&mut dst[c * out + i0..c * out + i0 + len], acc[c][r]);
                        }
                    }
                }
            }
        }

        impl PanelElem for $t {
            fn product_mixed(
                arch: pulp::Arch,
                w: &PackedLayer<$t>,
                cols: (&[$t], usize, &mut [$t]),
                value: (&[f64], &mut [f64]),
            ) {
                $mixed(arch, w, cols, value)
            }

            fn lanes(arch: pulp::Arch) -> usize {
                struct Lanes;
                impl WithSimd for Lanes {
                    type Output = usize;
                    #[inline(always)]
                    fn with_simd<S: Simd>(self, _simd: S) -> usize {
                        S::$lanes
                    }
                }
                arch.dispatch(Lanes)
            }

            fn panel_product(
                arch: pulp::Arch,
                w: &PackedLayer<$t>,
                b: &[$t],
                k: usize,
                dst: &mut [$t],
            ) {
                // R·k accumulators plus R panel rows and a broadcast within the register
                // file: 32 vectors under AVX-512 (one 64-byte vector per panel row), 16 otherwise.
                let wide = <$t as PanelElem>::lanes(arch) * std::mem::size_of::<$t>() >= 64;
                match (k, wide) {
                    (1, _) => arch.dispatch($prod::<4, 1> { w, b, dst }),
                    (2, _) => arch.dispatch($prod::<4, 2> { w, b, dst }),
                    (3, true) => arch.dispatch($prod::<4, 3> { w, b, dst }),
                    (4, true) => arch.dispatch($prod::<4, 4> { w, b, dst }),
                    (5, true) => arch.dispatch($prod::<4, 5> { w, b, dst }),
                    (6, true) => arch.dispatch($prod::<4, 6> { w, b, dst }),
                    (7, true) => arch.dispatch($prod::<2, 7> { w, b, dst }),
                    (8, true) => arch.dispatch($prod::<2, 8> { w, b, dst }),
                    (3, false) => arch.dispatch($prod::<2, 3> { w, b, dst }),
                    (4, false) => arch.dispatch($prod::<2, 4> { w, b, dst }),
                    (5, false) => arch.dispatch($prod::<2, 5> { w, b, dst }),
                    (6, false) => arch.dispatch($prod::<2, 6> { w, b, dst }),
                    (7, false) => arch.dispatch($prod::<1, 7> { w, b, dst }),
                    (8, false) => arch.dispatch($prod::<1, 8> { w, b, dst }),
                    _ => unreachable!("checked by PackedLayer::product"),
                }
            }
        }
    };
}

panel_kernel!(
    f32,
    f32s,
    F32_LANES,
    as_simd_f32s,
    splat_f32s,
    mul_add_e_f32s,
    partial_store_f32s,
    ProductF32,
    panel_mixed_f32
);
panel_kernel!(
    f64,
    f64s,
    F64_LANES,
    as_simd_f64s,
    splat_f64s,
    mul_add_e_f64s,
    partial_store_f64s,
    ProductF64,
    panel_mixed_f64
);

/// The f32 product with one more column in f64: `dst64` (out) = W · `v64` with the f32
/// weights widened exactly to f64 as they are loaded — the network's value computed as the
/// f64 network computes it, in the same stream over W as the f32 derivative columns
/// ([`crate::coords::Coordinates::in_mixed`]). AVX-512 and AVX2 widen 8 or 4 lanes at a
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

/// [`PanelElem::product_mixed`] for f32.
fn panel_mixed_f32(
    arch: pulp::Arch,
    w: &PackedLayer<f32>,
    cols: (&[f32], usize, &mut [f32]),
    value: (&[f64], &mut [f64]),
) {
    product_with_f64_value(w, arch, cols, value);
}

/// [`PanelElem::product_mixed`] for f64: the value column is one more f64 product.
fn panel_mixed_f64(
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

#[cfg(test)]
mod tests {
    use super::*;

    fn check<T: PanelElem + Into<f64> + From<i16>>(out: usize, inn: usize, tol: f64) {
        let arch = pulp::Arch::new();
        let wv = |i: usize, j: usize| T::from(((i * 7 + j * 13) % 19) as i16 - 9);
        let packed = PackedLayer::new(arch, out, inn, wv);
        for k in 1..=MAX_PANEL_COLUMNS {
            let b: Vec<T> = (0..inn * k).map(|x| T::from((x % 11) as i16 - 5)).collect();
            let mut dst = vec![T::default(); out * k];
            packed.product(arch, &b, k, &mut dst);
            for c in 0..k {
                for i in 0..out {
                    let want: f64 = (0..inn)
                        .map(|j| wv(i, j).into() * b[c * inn + j].into())
                        .sum();
                    let got: f64 = dst[c * out + i].into();
                    assert!(
                        (got - want).abs() <= tol,
                        "{out}×{inn}, k = {k}: ({i}, {c}) {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn panel_products_equal_the_plain_sums() {
        // Small integers: every product and partial sum is exact in both scalars, so the
        // kernel must reproduce the sums exactly, padding and partial groups included.
        for (out, inn) in [
            (1, 1),
            (2, 256),
            (3, 5),
            (17, 3),
            (64, 9),
            (100, 31),
            (512, 3),
            (256, 40),
        ] {
            check::<f32>(out, inn, 0.0);
            check::<f64>(out, inn, 0.0);
        }
    }

    #[test]
    fn the_f64_value_column_is_the_f64_product_of_the_f32_weights() {
        // f32 weights widened exactly: the column must equal the f64 sums of the same
        // numbers to f64 rounding (not to f32's).
        let arch = pulp::Arch::new();
        for (out, inn) in [(1, 1), (2, 256), (17, 3), (100, 31), (256, 512)] {
            let wv = |i: usize, j: usize| ((i * 7 + j * 13) % 19) as f32 * 0.1 - 0.9;
            let packed = PackedLayer::new(arch, out, inn, wv);
            let v: Vec<f64> = (0..inn).map(|j| (j as f64 * 0.37).sin()).collect();
            let mut dst64 = vec![0.0f64; out];
            let b: Vec<f32> = (0..inn * 3).map(|x| ((x % 11) as f32) - 5.0).collect();
            let (mut dst, mut plain) = (vec![0.0f32; out * 3], vec![0.0f32; out * 3]);
            product_with_f64_value(&packed, arch, (&b, 3, &mut dst), (&v, &mut dst64));
            packed.product(arch, &b, 3, &mut plain);
            assert_eq!(
                dst, plain,
                "{out}×{inn}: the f32 columns as the plain kernel gives them"
            );
            for i in 0..out {
                let want: f64 = (0..inn).map(|j| f64::from(wv(i, j)) * v[j]).sum();
                assert!(
                    (dst64[i] - want).abs() <= 1e-13 * (1.0 + want.abs()),
                    "{out}×{inn} row {i}: {} vs {want}",
                    dst64[i]
                );
            }
        }
    }

    #[test]
    fn packed_panels_start_on_a_cache_line_also_after_a_clone() {
        let arch = pulp::Arch::new();
        for (out, inn) in [(1, 1), (256, 512), (37, 5)] {
            let a = PackedLayer::<f32>::new(arch, out, inn, |i, j| (i + j) as f32);
            let b = a.clone();
            let c = PackedLayer::<f64>::new(arch, out, inn, |i, j| (i * j) as f64).clone();
            for ptr in [
                a.data().as_ptr() as usize,
                b.data().as_ptr() as usize,
                c.data().as_ptr() as usize,
            ] {
                assert_eq!(ptr % 64, 0, "{out}×{inn}");
            }
            assert_eq!(a.data(), b.data());
        }
    }
}
