//! A vectorisable single-precision hyperbolic tangent for the f32 evaluation of the MLP's
//! hidden layers (thesis eq. 5.5), the f32 counterpart of [`super::tanh::tanh`].
//!
//! Like the f64 one it is branch-free straight-line code (compare-and-select, the
//! exponential by bit manipulation, only plain multiplications and additions — no
//! `mul_add`, which is a libm call wherever the FMA target feature is not visible), so a
//! loop over a slice auto-vectorises under `pulp`'s runtime dispatch
//! (`activation::tanh_layer::<f32>`), eight lanes per AVX2 register instead of four, and
//! every dispatch level gives bit-identical results.
//!
//! Method (Cephes `tanhf`, S. L. Moshier):
//! - |x| < 0.625: tanh x = x + x·s·P(s), s = x², P a degree-4 minimax polynomial;
//! - |x| ≥ 0.625: tanh |x| = 1 − 2/(e^{2|x|} + 1), no cancellation since the result > 0.55;
//!   e^v = 2^k e^r with v = k ln 2 + r (ln 2 split in two, Cody–Waite), e^r by the Cephes
//!   `expf` polynomial;
//! - |x| is clamped to 10 before the exponential: 1 − tanh 10 ≈ 4.1e-9 is below half an
//!   ulp of 1 (2⁻²⁵ ≈ 3.0e-8), so the result saturates to ±1 exactly as the correctly
//!   rounded tanh does, and e^{20} ≈ 4.9e8 cannot overflow.
//!
//! The sign is restored with `copysign`, so tanh(−0) = −0, and a NaN propagates.
//!
//! **Accuracy:** at most [`MAX_ULP_F32`] units in the last place of the f32 result,
//! measured against `f64::tanh` (which is accurate to ≪ 1 f32 ulp) as
//! |tanh_f32(x) − tanh(x)| / ulp_f32(tanh(x)), where ulp_f32(y) = 2^(⌊log₂|y|⌋ − 23) is the
//! spacing of the f32 numbers at |y| (2⁻¹⁴⁹ below the normal range); a correctly rounded
//! result has 0.5. The test `tanh_f32::tests::ulp_bound_holds_on_a_dense_sweep` measures it
//! over every 97th f32 in [0, 12] (both signs), ±20 000 consecutive f32s
//! around the branch point, 9 and the clamp, a seeded random sample of 10⁶ inputs in
//! [−12, 12] and a geometric sweep from 10⁻⁴⁵ to 10³⁸ (2.5·10⁷ inputs in all); the worst
//! measured was 1.30 ulp, at x ≈ 0.6257 (the exponential branch just above the switch).

/// The accuracy bound of [`tanh_f32`] in f32 ulp (see the module documentation for how it
/// is measured; the measured worst case was 1.30). Read by the test that measures it.
#[allow(dead_code)]
pub const MAX_ULP_F32: f64 = 1.5;

/// Clamp for |x|: beyond it tanh rounds to ±1 in f32.
const SATURATION: f32 = 10.0;
/// Below this |x| the polynomial is used.
const SMALL: f32 = 0.625;

/// Cephes `tanhf` polynomial P(s) (highest power first).
const P: [f32; 5] = [
    -5.704_988_7e-3,
    2.063_909e-2,
    -5.373_971_6e-2,
    1.333_144_2e-1,
    -3.333_328e-1,
];

/// Cephes `expf` polynomial for e^r − 1 − r = r² E(r), |r| ≤ ln2/2 (highest power first).
const E: [f32; 6] = [
    1.987_569_1e-4,
    1.398_199_9e-3,
    8.333_452e-3,
    4.166_579_6e-2,
    1.666_666_5e-1,
    0.5, // 5.0000001e-1 in Cephes, which rounds to 0.5 in f32
];

/// 1.5·2²³: adding it rounds an f32 of magnitude < 2²² to the nearest integer and leaves
/// that integer in the low mantissa bits.
const ROUND_SHIFT: f32 = 12_582_912.0;
const LOG2_E: f32 = std::f32::consts::LOG2_E;
/// ln 2 = LN2_HI + LN2_LO, LN2_HI with 9 significant bits, so k·LN2_HI is exact for the
/// k ≤ 29 that occur here (Cephes `expf` C1, C2).
const LN2_HI: f32 = 0.693_359_4;
const LN2_LO: f32 = -2.121_944_4e-4;

/// e^v for 0 ≤ v ≤ 2·SATURATION, branch-free (see the module documentation).
#[inline(always)]
fn exp_bounded(v: f32) -> f32 {
    let t = v * LOG2_E + ROUND_SHIFT;
    let k = t - ROUND_SHIFT;
    let r = (v - k * LN2_HI) - k * LN2_LO;
    let mut p = E[0];
    for c in &E[1..] {
        p = p * r + c;
    }
    let p = p * (r * r) + r + 1.0;
    // k is a small non-negative integer held in the low bits of t; build 2^k directly.
    let k_bits = t.to_bits().wrapping_sub(ROUND_SHIFT.to_bits());
    let scale = f32::from_bits(k_bits.wrapping_add(127) << 23);
    p * scale
}

/// tanh x in f32, written so that a loop calling it vectorises; error ≤ [`MAX_ULP_F32`] ulp
/// (module documentation).
#[inline(always)]
pub fn tanh_f32(x: f32) -> f32 {
    let ax = x.abs();
    // A select, not `min`, so that a NaN propagates instead of becoming 10.
    let ax = if ax > SATURATION { SATURATION } else { ax };
    let s = ax * ax;
    let mut p = P[0];
    for c in &P[1..] {
        p = p * s + c;
    }
    let small = ax + ax * s * p;
    let large = 1.0 - 2.0 / (exp_bounded(2.0 * ax) + 1.0);
    let y = if ax < SMALL { small } else { large };
    y.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The f32 spacing at |y| (2⁻¹⁴⁹ below the normal range).
    fn ulp_f32(y: f64) -> f64 {
        let a = y.abs();
        if a < f64::from(f32::MIN_POSITIVE) {
            return 2f64.powi(-149);
        }
        let e = ((a.to_bits() >> 52) & 0x7ff) as i32 - 1023;
        2f64.powi(e - 23)
    }

    /// Error of tanh_f32(x) in f32 ulp of the exact result.
    fn err_ulp(x: f32) -> f64 {
        let want = f64::from(x).tanh();
        let got = f64::from(tanh_f32(x));
        (got - want).abs() / ulp_f32(want)
    }

    struct Worst {
        ulp: f64,
        at: f32,
        count: usize,
    }

    impl Worst {
        fn check(&mut self, x: f32) {
            for x in [x, -x] {
                let e = err_ulp(x);
                assert!(
                    e <= MAX_ULP_F32,
                    "tanh_f32({x:e}) = {:e}, f64::tanh = {:e}: {e} ulp > {MAX_ULP_F32}",
                    tanh_f32(x),
                    f64::from(x).tanh()
                );
                if e > self.ulp {
                    self.ulp = e;
                    self.at = x;
                }
                self.count += 1;
            }
        }
    }

    #[test]
    fn ulp_bound_holds_on_a_dense_sweep() {
        let mut w = Worst {
            ulp: 0.0,
            at: 0.0,
            count: 0,
        };
        // Every 97th f32 from 0 to 12 (past the clamp), both signs.
        let end = 12.0_f32.to_bits();
        let mut bits = 0_u32;
        while bits <= end {
            w.check(f32::from_bits(bits));
            bits += 97;
        }
        // Every f32 near the branch point and the clamp.
        for centre in [SMALL, SATURATION, 9.0] {
            let c = centre.to_bits();
            for d in 0..20_000_u32 {
                w.check(f32::from_bits(c - d));
                w.check(f32::from_bits(c + d));
            }
        }
        // A seeded random sample.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(20261215);
        for _ in 0..1_000_000 {
            w.check(rng.random_range(-12.0_f32..12.0));
        }
        // Tiny, subnormal and huge magnitudes.
        // (In f64 steps: an f32 subnormal times 1.37 can round back to itself.)
        let mut x = f64::from(f32::from_bits(1));
        while x < 1e38 {
            w.check(x as f32);
            x *= 1.37;
        }
        for x in [f32::MIN_POSITIVE, f32::MAX, 1e-8, 0.5, 1.0, 3.0] {
            w.check(x);
        }
        assert!(
            w.count > 20_000_000 && w.ulp > 0.5,
            "the sweep must measure"
        );
        eprintln!(
            "tanh_f32 against f64::tanh: worst {:.3} ulp at x = {:e} over {} inputs",
            w.ulp, w.at, w.count
        );
    }

    #[test]
    fn keeps_the_sign_of_zero_and_saturates() {
        assert_eq!(tanh_f32(0.0).to_bits(), 0.0_f32.to_bits());
        assert_eq!(tanh_f32(-0.0).to_bits(), (-0.0_f32).to_bits());
        assert_eq!(tanh_f32(10.0), 1.0);
        assert_eq!(tanh_f32(-1e30), -1.0);
        assert_eq!(tanh_f32(f32::INFINITY), 1.0);
        assert_eq!(tanh_f32(f32::NEG_INFINITY), -1.0);
        assert!(tanh_f32(f32::NAN).is_nan());
        let tiny = f32::from_bits(3);
        assert_eq!(tanh_f32(tiny), tiny);
    }

    #[test]
    fn vectorised_layer_equals_the_scalar_function_bitwise() {
        let mut xs: Vec<f32> = (0..1037).map(|i| (i as f32 - 518.0) * 0.0371).collect();
        let want: Vec<f32> = xs.iter().map(|&x| tanh_f32(x)).collect();
        super::super::activation::tanh_layer(pulp::Arch::new(), &mut xs);
        for (i, (g, w)) in xs.iter().zip(&want).enumerate() {
            assert_eq!(g.to_bits(), w.to_bits(), "element {i}");
        }
    }
}
