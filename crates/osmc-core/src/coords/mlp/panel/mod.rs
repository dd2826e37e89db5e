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
//!
//! The kernel for each scalar is in `kernel.rs`; the f32 product with an f64 value column
//! (mixed precision) in `mixed.rs`.

mod kernel;
mod mixed;

/// The most right-hand columns the panel kernel carries in one pass; the forward sweeps
/// use faer's product for wider blocks.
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
    /// weights widened exactly as loaded ([`product_with_f64_value`](mixed::product_with_f64_value)), for f64 a plain product.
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

    /// Rows of W (the layer's outputs).
    pub(crate) fn rows(&self) -> usize {
        self.out
    }

    /// Columns of W (the layer's inputs).
    pub(crate) fn cols(&self) -> usize {
        self.inn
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

    /// [`Self::product`] for any k ≥ 1: chunks of at most [`MAX_PANEL_COLUMNS`] columns,
    /// balanced (9 → 5 + 4, not 8 + 1: the kernel is fastest with several columns), each
    /// streaming W once more (the reverse rows: r columns, one chunk for r ≤ 8).
    pub(crate) fn product_chunked(&self, arch: pulp::Arch, b: &[T], k: usize, dst: &mut [T]) {
        let (out, inn) = (self.out, self.inn);
        let chunks = k.div_ceil(MAX_PANEL_COLUMNS);
        let mut c0 = 0;
        for c in 0..chunks {
            let width = (k - c0).div_ceil(chunks - c);
            self.product(
                arch,
                &b[c0 * inn..(c0 + width) * inn],
                width,
                &mut dst[c0 * out..(c0 + width) * out],
            );
            c0 += width;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::mixed::product_with_f64_value;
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
