//! A vectorisable hyperbolic tangent for the MLP's hidden layers (thesis eq. 5.5).
//!
//! `f64::tanh` calls libm once per element; at the thesis's widths (512–1024 units) that
//! costs as much as the layer's matrix–vector product. [`tanh`] is branch-free straight-line
//! code (compare-and-select instead of branches, the exponential by bit manipulation), so a
//! loop over a slice auto-vectorises; `tanh_in_place` runs such a loop under runtime SIMD
//! dispatch (AVX2/FMA where available) through `pulp`, without `unsafe`.
//!
//! Method (Cephes `tanh`, S. L. Moshier):
//! - |x| < 0.625: tanh x = x + x·s·P(s)/Q(s), s = x², a (2,3) rational minimax fit;
//! - |x| ≥ 0.625: tanh |x| = 1 − 2/(e^{2|x|} + 1), no cancellation since the result is > 0.55;
//! - |x| is clamped to 20 before the exponential: 1 − tanh 20 ≈ 8.5e-18 rounds to 0, so the
//!   result saturates to ±1 exactly as `f64::tanh` does, and e^{40} cannot overflow.
//!
//! The sign is restored with `copysign`, so tanh(−0) = −0. The two formulas share one
//! division (the slowest vector instruction here). Only plain multiplications and additions
//! are used — no `mul_add`, which becomes a libm call wherever the compiler does not see
//! the FMA target feature — so every dispatch level (scalar, AVX2, …) is fast and gives
//! bit-identical results. Accuracy against `f64::tanh`: see the tests (≤ 2 ulp, ≤ 1e-15
//! absolute).

/// Clamp for |x|: beyond it tanh rounds to ±1 in f64.
const SATURATION: f64 = 20.0;
/// Below this |x| the rational approximation is used.
const SMALL: f64 = 0.625;

/// Cephes tanh numerator P(s) (highest power first).
const P: [f64; 3] = [
    -0.964_399_179_425_052_3,
    -99.287_723_100_191_85,
    -1_614.687_684_417_084_5,
];
/// Cephes tanh denominator Q(s) = s³ + Q₀s² + Q₁s + Q₂ (monic).
const Q: [f64; 3] = [
    112.811_678_491_632_93,
    2_235.488_390_601_004_5,
    4_844.063_053_251_255,
];

/// 1.5·2⁵²: adding it rounds a double of magnitude < 2⁵¹ to the nearest integer and leaves
/// that integer in the low mantissa bits.
const ROUND_SHIFT: f64 = 6_755_399_441_055_744.0;
const LOG2_E: f64 = std::f64::consts::LOG2_E;
/// ln 2 split in a high part with trailing zero bits (k·LN2_HI is exact for |k| < 2¹¹) and
/// the remainder (fdlibm).
const LN2_HI: f64 = 0.693_147_180_369_123_8;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;

/// e^v for 0 ≤ v ≤ 2·SATURATION, branch-free: v = k ln 2 + r with |r| ≤ ln2/2, e^r by its
/// Taylor polynomial to degree 13 (truncation < 4e-18 relative), 2^k from the exponent bits.
#[inline(always)]
fn exp_bounded(v: f64) -> f64 {
    let t = v * LOG2_E + ROUND_SHIFT;
    let k = t - ROUND_SHIFT;
    let r = (v - k * LN2_HI) - k * LN2_LO;
    // Horner on Σ r^j / j!, j = 0..=13.
    let mut p: f64 = 1.0 / 6_227_020_800.0; // 1/13!
    for c in [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        p = p * r + c;
    }
    // k is a small non-negative integer held in the low bits of t; build 2^k directly.
    let k_bits = t.to_bits().wrapping_sub(ROUND_SHIFT.to_bits());
    let scale = f64::from_bits(k_bits.wrapping_add(1023) << 52);
    p * scale
}

/// tanh x for one finite x, written so that a loop calling it vectorises (see the module
/// documentation for the method and accuracy).
#[inline(always)]
pub fn tanh(x: f64) -> f64 {
    let ax = x.abs();
    // A select, not `min`, so that a NaN propagates instead of becoming 20.
    let ax = if ax > SATURATION { SATURATION } else { ax };
    let small_arg = ax < SMALL;
    // Large branch: 1 − 2/(e^{2|x|} + 1); small branch: x + x s P(s)/Q(s). Both need one
    // division; selecting its operands first halves the divisions (the slowest vector
    // instruction here) without changing either formula.
    let e = exp_bounded(2.0 * ax);
    let s = ax * ax;
    let num = (P[0] * s + P[1]) * s + P[2];
    let den = ((s + Q[0]) * s + Q[1]) * s + Q[2];
    let quotient = if small_arg { num } else { 2.0 } / if small_arg { den } else { e + 1.0 };
    let y = if small_arg {
        ax + ax * s * quotient
    } else {
        1.0 - quotient
    };
    y.copysign(x)
}

/// Replaces every element of `xs` by its tanh, vectorised under runtime SIMD dispatch (the
/// tests' entry point; the network calls `activation::tanh_layer` directly).
#[cfg(test)]
pub fn tanh_in_place(arch: pulp::Arch, xs: &mut [f64]) {
    super::activation::tanh_layer(arch, xs);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest accepted error in units of the last place of `f64::tanh`'s result.
    const MAX_ULP: f64 = 2.0;
    /// Largest accepted absolute error anywhere on ℝ.
    const MAX_ABS: f64 = 1e-15;

    fn ulp(y: f64) -> f64 {
        let a = y.abs();
        if a == 0.0 {
            f64::from_bits(1)
        } else {
            f64::from_bits(a.to_bits() + 1) - a
        }
    }

    fn check(x: f64, worst_ulp: &mut f64, worst_abs: &mut f64) {
        let want = x.tanh();
        let got = tanh(x);
        let err = (got - want).abs();
        let in_ulp = err / ulp(want);
        assert!(
            in_ulp <= MAX_ULP && err <= MAX_ABS,
            "tanh({x:e}) = {got:e}, f64::tanh = {want:e}: error {err:e} = {in_ulp} ulp"
        );
        *worst_ulp = worst_ulp.max(in_ulp);
        *worst_abs = worst_abs.max(err);
    }

    #[test]
    fn matches_std_tanh_on_a_dense_grid() {
        let (mut wu, mut wa) = (0.0_f64, 0.0_f64);
        // Dense over the interesting range, both signs, including the branch point.
        let steps = 400_000;
        for i in 0..=steps {
            let x = -25.0 + 50.0 * i as f64 / steps as f64;
            check(x, &mut wu, &mut wa);
        }
        // Around the switch between the two formulas and the saturation clamp.
        for centre in [SMALL, SATURATION, 19.06] {
            for k in -2000..=2000 {
                let x = centre + k as f64 * 1e-9;
                check(x, &mut wu, &mut wa);
                check(-x, &mut wu, &mut wa);
            }
        }
        // Tiny, subnormal and huge magnitudes.
        let mut x = 1e-310;
        while x < 1e300 {
            check(x, &mut wu, &mut wa);
            check(-x, &mut wu, &mut wa);
            x *= 1.37;
        }
        for x in [
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -f64::MAX,
            1e-8,
            0.5,
            1.0,
        ] {
            check(x, &mut wu, &mut wa);
        }
        assert!(wu > 0.0, "the comparison must have measured something");
        eprintln!("tanh against f64::tanh: worst {wu:.2} ulp, worst absolute error {wa:.2e}");
    }

    #[test]
    fn keeps_the_sign_of_zero_and_saturates() {
        assert_eq!(tanh(0.0).to_bits(), 0.0_f64.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0_f64).to_bits());
        assert_eq!(tanh(30.0), 1.0);
        assert_eq!(tanh(-1e300), -1.0);
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert!(tanh(f64::NAN).is_nan());
    }

    #[test]
    fn slice_version_equals_scalar_version_bitwise() {
        let mut xs: Vec<f64> = (0..1037).map(|i| (i as f64 - 518.0) * 0.0371).collect();
        let want: Vec<f64> = xs.iter().map(|&x| tanh(x)).collect();
        tanh_in_place(pulp::Arch::new(), &mut xs);
        for (i, (g, w)) in xs.iter().zip(&want).enumerate() {
            assert_eq!(g.to_bits(), w.to_bits(), "element {i}");
        }
    }
}
