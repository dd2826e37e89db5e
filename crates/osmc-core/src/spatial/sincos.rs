//! sin q and cos q of all joint angles at once, for the positions pass: the seven libm
//! calls of a 7-DoF arm were a third of the frame pose. Here one branch-free loop that the
//! compiler vectorises across joints:
//!
//! * Cody–Waite reduction x = k π/2 + r, |r| ≤ π/4, with π/2 = P₁ + P₂ + P₃ (P₁, P₂ of 33
//!   significant bits, so k P₁ and k P₂ are exact for |k| < 2²⁰; derived from π by exact
//!   rational arithmetic), k by the 1.5·2⁵² rounding trick, whose low bits are k mod 4;
//! * the Taylor series of sin r to r¹⁷ and of cos r to r¹⁸ (truncation below 10⁻¹⁹ on
//!   |r| ≤ π/4), by Horner in r²;
//! * the quadrant k mod 4 by swapping and negating.
//!
//! Within 2 ulp of libm (tested; sin(−0) comes out +0); |x| > [`REDUCTION_LIMIT`] or a
//! non-finite x sends the whole call to libm.

/// Largest |x| the three-part reduction handles (k < 2¹⁶, far inside the exact range).
pub(crate) const REDUCTION_LIMIT: f64 = 1e5;

const P1: f64 = 1.570_796_326_734_125_6;
const P2: f64 = 6.077_100_506_303_966e-11;
const P3: f64 = 2.022_266_248_795_950_6e-21;
/// 1.5·2⁵²: t + ROUND − ROUND rounds t to the nearest integer for |t| < 2⁵¹.
const ROUND: f64 = 6_755_399_441_055_744.0;

/// (−1)ⁿ/(2n + 1)! for n = 1 … 8.
const SIN: [f64; 8] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5_040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];
/// (−1)ⁿ/(2n)! for n = 2 … 9.
const COS: [f64; 8] = [
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
    -1.0 / 6_402_373_705_728_000.0,
];

/// (sin x, cos x) for |x| ≤ [`REDUCTION_LIMIT`] (unchecked: larger x lose accuracy).
#[inline(always)]
fn reduced_sin_cos(x: f64) -> (f64, f64) {
    let shifted = x * std::f64::consts::FRAC_2_PI + ROUND;
    let k = shifted - ROUND;
    let quadrant = shifted.to_bits() & 3;
    let r = ((x - k * P1) - k * P2) - k * P3;
    let z = r * r;
    let mut ps = SIN[7];
    let mut pc = COS[7];
    for i in (0..7).rev() {
        ps = ps * z + SIN[i];
        pc = pc * z + COS[i];
    }
    let s = r + r * z * ps;
    let c = (1.0 - 0.5 * z) + z * z * pc;
    let (s, c) = if quadrant & 1 == 1 { (c, s) } else { (s, c) };
    let s = if quadrant & 2 == 2 { -s } else { s };
    let c = if (quadrant + 1) & 2 == 2 { -c } else { c };
    (s, c)
}

/// `sin[i], cos[i] = sin xᵢ, cos xᵢ` for `i < x.len()` (the outputs at least as long; two
/// arrays rather than pairs, so that the stores vectorise too).
#[inline(always)]
pub(crate) fn sin_cos_all(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    let out = sin.iter_mut().zip(cos.iter_mut()).zip(x);
    if x.iter().all(|v| v.abs() <= REDUCTION_LIMIT) {
        for ((s, c), &v) in out {
            (*s, *c) = reduced_sin_cos(v);
        }
    } else {
        for ((s, c), &v) in out {
            (*s, *c) = v.sin_cos();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place of the larger magnitude (floor 2⁻⁵³ absolute,
    /// where the value crosses zero).
    fn ulps(got: f64, want: f64) -> f64 {
        let scale = want.abs().max(got.abs()).max(f64::EPSILON / 2.0);
        (got - want).abs() / (scale * f64::EPSILON)
    }

    #[test]
    fn agrees_with_libm_to_two_ulp() {
        let mut xs: Vec<f64> = (-200_000..=200_000).map(|i| i as f64 * 1.3e-4).collect();
        xs.extend((0..20_000).map(|i| (i as f64 - 10_000.0) * 9.7));
        xs.extend([
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            REDUCTION_LIMIT,
            -REDUCTION_LIMIT,
        ]);
        for k in -64..=64 {
            let x = k as f64 * std::f64::consts::FRAC_PI_4;
            xs.extend([x, x.next_up(), x.next_down()]);
        }
        let (mut sin, mut cos) = (vec![0.0; xs.len()], vec![0.0; xs.len()]);
        sin_cos_all(&xs, &mut sin, &mut cos);
        for ((&x, &s), &c) in xs.iter().zip(&sin).zip(&cos) {
            let (ws, wc) = x.sin_cos();
            assert!(ulps(s, ws) <= 2.0, "sin {x:e}: {s:e} vs {ws:e}");
            assert!(ulps(c, wc) <= 2.0, "cos {x:e}: {c:e} vs {wc:e}");
        }
    }

    #[test]
    fn large_and_non_finite_angles_go_to_libm() {
        let xs = [1e6, -3e9, f64::INFINITY, f64::NAN, 0.5];
        let (mut sin, mut cos) = ([0.0; 5], [0.0; 5]);
        sin_cos_all(&xs, &mut sin, &mut cos);
        for (i, x) in xs.iter().enumerate() {
            let (s, c) = x.sin_cos();
            assert_eq!(sin[i].to_bits(), s.to_bits(), "sin {x}");
            assert_eq!(cos[i].to_bits(), c.to_bits(), "cos {x}");
        }
    }
}
