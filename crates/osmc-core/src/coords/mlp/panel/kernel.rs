//! The panel product Z = W B in f32 and f64: one kernel, written once as a macro over pulp's
//! vector operations of the scalar, with R panels × K columns of accumulators in registers.

use super::mixed::{panel_mixed_f32, panel_mixed_f64};
use super::{GROUP, PackedLayer, PanelElem};
use pulp::{Simd, WithSimd};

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
