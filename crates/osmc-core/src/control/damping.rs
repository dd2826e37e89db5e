//! Damping design by factorisation (thesis eq. 3.29, after Albu-Schäffer et al. \[1\]):
//!
//! D = M^½ D_ζ K^½ + K^½ D_ζ M^½,
//!
//! with M the (task or augmented) mass, K = diag(kᵢ), D_ζ = diag(ζᵢ). Because K and D_ζ
//! are diagonal, Dᵢⱼ = (M^½)ᵢⱼ (ζᵢ√kᵢ + ζⱼ√kⱼ). In one dimension D = 2ζ√(mk).
//!
//! The controllers know the *inverse* mass Λ = J M⁻¹ Jᵀ (eq. 3.19, 4.23, 4.28), so
//! [`DampingDesign::from_inverse_mass`] decomposes Λ = V diag(λ) Vᵀ once and forms both
//! M^½ = V diag(λ^−½) Vᵀ and M = V diag(1/λ) Vᵀ from it, instead of inverting first.

use crate::control::gains::Gains;
use crate::error::{OsmcError, Result};
use crate::linalg::symmetric_eigen::SymmetricEigen;
use nalgebra::DMatrix;

/// Which mass the augmented impedance's damping is designed on (thesis §4.3). The two agree
/// for exactly orthogonal coordinates, where M_a = diag(M_x, M_ξ).
///
/// * [`DampingStructure::Independent`] — eq. 4.20–4.24, the two independent impedance
///   controllers of "the overall controller" (4.22): D_x by damping design on
///   M_x = (J M⁻¹ Jᵀ)⁻¹ and D_ξ on M_ξ = (N M⁻¹ Nᵀ)⁻¹, so D_a = diag(D_x, D_ξ). The task
///   force never depends on ξ̇, nor η on ẋ.
/// * [`DampingStructure::Augmented`] — eq. 4.27–4.28: D_a on the full
///   M_a = (J_a M⁻¹ J_aᵀ)⁻¹. Where the learned N is not exactly orthogonal, M_a has
///   off-diagonal blocks (J M⁻¹ Nᵀ ≠ 0), and so has D_a: the task force then carries a
///   term D_xξ ξ̇ that pushes the task whenever ξ moves — with a stiff task and a soft ξ, a
///   coupling far larger than the fit error's own J M⁻¹ Nᵀ η (measured on the Panda:
///   scripts/panda_decoupling.py).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DampingStructure {
    /// D_x on M_x and D_ξ on M_ξ (eq. 4.20–4.24).
    Independent,
    /// D_a on M_a (eq. 4.27–4.28). The default: on the planar arm with model 5 (m = 1,
    /// exact coordinates exist) the two measure alike — speed-matched OSMC/projector
    /// median 1.25 vs 1.06, worst 2.83 vs 4.14 over the same 12 trials, both set by the path
    /// (scripts/decoupling.py) — so the thesis's controller as the experiments ran it stays.
    Augmented,
}

impl Default for DampingStructure {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl DampingStructure {
    /// The default design (see [`DampingStructure::Augmented`] for why).
    pub const DEFAULT: Self = DampingStructure::Augmented;

    /// The scenario / Python spelling.
    pub const fn name(self) -> &'static str {
        match self {
            DampingStructure::Independent => "independent",
            DampingStructure::Augmented => "augmented",
        }
    }

    /// Parses [`Self::name`]; the error lists the accepted names.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "independent" => Ok(DampingStructure::Independent),
            "augmented" => Ok(DampingStructure::Augmented),
            other => Err(OsmcError::UnknownName {
                what: "damping design".into(),
                got: other.into(),
                known: "independent (eq. 4.20-4.24), augmented (eq. 4.27-4.28)".into(),
            }),
        }
    }

    /// The inverse mass the design uses: Λ_a itself, or Λ_a with its off-diagonal blocks
    /// (task rows 0..m against ξ rows m..n) zeroed into `out` — whose inverse is
    /// diag(M_x, M_ξ) because the diagonal blocks of Λ_a are J M⁻¹ Jᵀ and N M⁻¹ Nᵀ.
    pub fn inverse_mass<'a>(
        self,
        lambda_a: &'a DMatrix<f64>,
        m: usize,
        out: &'a mut DMatrix<f64>,
    ) -> &'a DMatrix<f64> {
        match self {
            DampingStructure::Augmented => lambda_a,
            DampingStructure::Independent => {
                out.copy_from(lambda_a);
                let n = lambda_a.nrows();
                for i in 0..m {
                    for j in m..n {
                        out[(i, j)] = 0.0;
                        out[(j, i)] = 0.0;
                    }
                }
                out
            }
        }
    }
}

/// Relative eigenvalue floor for the inverse mass Λ: λ_min(Λ) ≤ this × λ_max(Λ) means Λ
/// is numerically singular (its mass matrix would be garbage). A singular Jacobian is
/// normally caught before by the controller's σ_min threshold; this guards the rest.
pub const INVERSE_MASS_RELATIVE_FLOOR: f64 = 1e3 * f64::EPSILON;

/// Preallocated damping design for m × m masses.
#[derive(Debug, Clone)]
pub struct DampingDesign {
    eig: SymmetricEigen,
    mass: DMatrix<f64>,
    mass_sqrt: DMatrix<f64>,
    damping: DMatrix<f64>,
}

impl DampingDesign {
    /// Allocates the design for `dim` coordinates.
    pub fn new(dim: usize) -> Self {
        DampingDesign {
            eig: SymmetricEigen::new(dim),
            mass: DMatrix::zeros(dim, dim),
            mass_sqrt: DMatrix::zeros(dim, dim),
            damping: DMatrix::zeros(dim, dim),
        }
    }

    /// The number of coordinates.
    pub fn dim(&self) -> usize {
        self.eig.dim()
    }

    /// D from the inverse mass Λ = M⁻¹ (SPD, m × m). `what` names Λ in the
    /// `Singular` error raised when λ_min(Λ) ≤ [`INVERSE_MASS_RELATIVE_FLOOR`]·λ_max(Λ).
    pub fn from_inverse_mass(
        &mut self,
        inverse_mass: &DMatrix<f64>,
        gains: &Gains,
        what: &str,
    ) -> Result<&DMatrix<f64>> {
        self.check_gains(gains)?;
        self.eig.compute(inverse_mass)?;
        let (lo, hi) = (self.eig.min_value(), self.eig.max_value());
        let floor = INVERSE_MASS_RELATIVE_FLOOR * hi.abs();
        if lo.is_nan() || lo <= floor {
            return Err(OsmcError::Singular {
                what: what.to_string(),
                sigma_min: lo,
                threshold: floor,
            });
        }
        self.eig.apply_function(|l| 1.0 / l, &mut self.mass);
        self.eig
            .apply_function(|l| 1.0 / l.sqrt(), &mut self.mass_sqrt);
        self.fill_damping(gains);
        Ok(&self.damping)
    }

    /// D from the mass M itself (SPD, m × m).
    pub fn from_mass(&mut self, mass: &DMatrix<f64>, gains: &Gains) -> Result<&DMatrix<f64>> {
        self.check_gains(gains)?;
        self.eig.compute(mass)?;
        if self.eig.min_value().is_nan() || self.eig.min_value() <= 0.0 {
            return Err(OsmcError::NotPositiveDefinite {
                what: "mass for damping design".into(),
            });
        }
        self.mass.copy_from(mass);
        self.eig.apply_function(f64::sqrt, &mut self.mass_sqrt);
        self.fill_damping(gains);
        Ok(&self.damping)
    }

    fn check_gains(&self, gains: &Gains) -> Result<()> {
        crate::control::gains::check_gain_dim("damping design gains", gains.dim(), self.dim())
    }

    fn fill_damping(&mut self, gains: &Gains) {
        let (k, z) = (gains.stiffness(), gains.damping_ratios());
        let n = self.dim();
        for i in 0..n {
            let wi = z[i] * k[i].sqrt();
            for j in 0..n {
                self.damping[(i, j)] = self.mass_sqrt[(i, j)] * (wi + z[j] * k[j].sqrt());
            }
        }
    }

    /// The mass M of the last design.
    pub fn mass(&self) -> &DMatrix<f64> {
        &self.mass
    }

    /// M^½ of the last design.
    pub fn mass_sqrt(&self) -> &DMatrix<f64> {
        &self.mass_sqrt
    }

    /// D of the last design.
    pub fn damping(&self) -> &DMatrix<f64> {
        &self.damping
    }

    /// The eigenvalues of the last decomposed matrix (Λ or M).
    pub fn eigenvalues(&self) -> &[f64] {
        self.eig.values()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Relative tolerance for the designed damping.
    const DAMPING_TOL: f64 = 1e-12;
    /// Tolerance for modal damping ratios read off closed-loop eigenvalues.
    const RATIO_TOL: f64 = 1e-9;

    #[test]
    fn one_dimensional_design_is_two_zeta_sqrt_mk() {
        let mut d = DampingDesign::new(1);
        for (m, k, z) in [(2.0, 50.0, 0.7), (0.01, 3.0, 1.0), (7.5, 0.2, 0.0)] {
            let gains = Gains::new(&[k], &[z]).expect("valid");
            let want = 2.0 * z * (m * k).sqrt();
            let got = d
                .from_mass(&DMatrix::from_element(1, 1, m), &gains)
                .expect("spd")[(0, 0)];
            assert!(
                (got - want).abs() <= DAMPING_TOL * want.max(1.0),
                "{got} vs {want}"
            );
            let got = d
                .from_inverse_mass(&DMatrix::from_element(1, 1, 1.0 / m), &gains, "Λ")
                .expect("spd")[(0, 0)];
            assert!(
                (got - want).abs() <= DAMPING_TOL * want.max(1.0),
                "{got} vs {want}"
            );
        }
    }

    /// Modal damping ratios −Re λ/|λ| of M ë + D ė + K e = 0.
    fn damping_ratios(m: &DMatrix<f64>, d: &DMatrix<f64>, k: &DMatrix<f64>) -> Vec<f64> {
        let n = m.nrows();
        let minv = m.clone().try_inverse().expect("invertible");
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, n), (n, n))
            .copy_from(&DMatrix::identity(n, n));
        a.view_mut((n, 0), (n, n)).copy_from(&(-&minv * k));
        a.view_mut((n, n), (n, n)).copy_from(&(-&minv * d));
        a.complex_eigenvalues()
            .iter()
            .map(|l| -l.re / l.norm())
            .collect()
    }

    #[test]
    fn scalar_gains_give_the_requested_ratio_for_any_mass() {
        // With K = kI and one ζ, M ë + 2ζ√k M^½ ė + k e = 0 decouples in the eigenbasis
        // of M into modes with damping ratio exactly ζ.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for n in [2, 3, 5] {
            let b = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
            let m = &b * b.transpose() + DMatrix::identity(n, n) * 0.3;
            for z in [0.3, 0.7, 0.95] {
                let gains = Gains::uniform(40.0, z, n).expect("valid");
                let mut dd = DampingDesign::new(n);
                let minv = m.clone().try_inverse().expect("spd");
                let d = dd
                    .from_inverse_mass(&minv, &gains, "Λ")
                    .expect("spd")
                    .clone();
                assert!((dd.mass() - &m).amax() < 1e-10 * m.amax());
                for r in damping_ratios(&m, &d, &(DMatrix::identity(n, n) * 40.0)) {
                    assert!((r - z).abs() < RATIO_TOL, "n = {n}, ζ = {z}: {r}");
                }
            }
        }
    }

    #[test]
    fn diagonal_mass_gets_per_coordinate_ratios() {
        // When M and K commute (M diagonal), coordinate i is a 1-D oscillator with ζᵢ.
        let m = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&[0.5, 2.0, 0.1]));
        let (k, z) = ([10.0, 200.0, 3.0], [0.2, 0.7, 1.0]);
        let gains = Gains::new(&k, &z).expect("valid");
        let mut dd = DampingDesign::new(3);
        let d = dd.from_mass(&m, &gains).expect("spd").clone();
        let kk = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&k));
        let mut got = damping_ratios(&m, &d, &kk);
        got.sort_by(f64::total_cmp);
        // ζ = 1 is a double real root: both eigenvalues give ratio 1.
        let want = [0.2, 0.2, 0.7, 0.7, 1.0, 1.0];
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-6, "{got:?} vs {want:?}");
        }
    }

    #[test]
    fn singular_inverse_mass_is_reported() {
        let mut dd = DampingDesign::new(2);
        let gains = Gains::uniform(1.0, 0.7, 2).expect("valid");
        let lam = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        let e = dd
            .from_inverse_mass(&lam, &gains, "J_a M⁻¹ J_aᵀ")
            .expect_err("singular");
        assert!(
            matches!(e, OsmcError::Singular { ref what, .. } if what == "J_a M⁻¹ J_aᵀ"),
            "{e}"
        );
        let wrong = Gains::uniform(1.0, 0.7, 3).expect("valid");
        assert!(matches!(
            dd.from_inverse_mass(&DMatrix::identity(2, 2), &wrong, "Λ"),
            Err(OsmcError::DimensionMismatch { .. })
        ));
    }
}
