//! The controllers a scenario can select, evaluated on the quantities of one state
//! ([`Kin`]). Each arm cites its equation. The linear algebra is small (n ≤ 16).

use crate::scenario::{ControllerKind, Resolver};
use nalgebra::{DMatrix, DVector};

/// Kinematic and dynamic quantities at one state, filled by the closed loop.
#[derive(Debug, Clone)]
pub struct Kin {
    /// m, task dimension.
    pub m: usize,
    /// r, number of self-motion coordinates.
    pub r: usize,
    /// Joint velocities.
    pub qd: DVector<f64>,
    /// Augmented coordinates f_a(q) = [x; ξ] (n).
    pub xa: DVector<f64>,
    /// Augmented Jacobian J_a = [J; N] (n × n).
    pub ja: DMatrix<f64>,
    /// J̇ q̇ of the task rows and Ṅ q̇ (n), at the actual q̇.
    pub jad_qd: DVector<f64>,
    /// Mass matrix M (n × n).
    pub mass: DMatrix<f64>,
    /// Coriolis matrix C (n × n).
    pub coriolis: DMatrix<f64>,
    /// Gravity torques g (n).
    pub gravity: DVector<f64>,
}

impl Kin {
    /// Zeroed quantities for n joints, m task coordinates.
    pub fn new(n: usize, m: usize) -> Self {
        Kin {
            m,
            r: n - m,
            qd: DVector::zeros(n),
            xa: DVector::zeros(n),
            ja: DMatrix::zeros(n, n),
            jad_qd: DVector::zeros(n),
            mass: DMatrix::zeros(n, n),
            coriolis: DMatrix::zeros(n, n),
            gravity: DVector::zeros(n),
        }
    }

    /// The task Jacobian J (first m rows of J_a).
    pub fn j(&self) -> DMatrix<f64> {
        self.ja.rows(0, self.m).into_owned()
    }

    /// The self-motion Jacobian N (last r rows of J_a).
    pub fn n_jac(&self) -> DMatrix<f64> {
        self.ja.rows(self.m, self.r).into_owned()
    }
}

/// Desired trajectory in augmented coordinates: position, velocity, acceleration (n each).
#[derive(Debug, Clone)]
pub struct Desired {
    /// [x_d; ξ_d].
    pub pos: DVector<f64>,
    /// [ẋ_d; ξ̇_d].
    pub vel: DVector<f64>,
    /// [ẍ_d; ξ̈_d].
    pub acc: DVector<f64>,
}

/// The output of one controller evaluation.
#[derive(Debug, Clone)]
pub struct ControlOutput {
    /// Joint torques (dynamic loop) or joint velocities (kinematic loop).
    pub u: DVector<f64>,
    /// The part of `u` that stems from the self-motion controller (Nᵀη, or the projected
    /// τ₀ of the baseline): the source of ẍ_err = J M⁻¹ u_self (eq. 6.5).
    pub u_self: DVector<f64>,
}

/// The configured controller with its gains.
#[derive(Debug, Clone)]
pub struct Controller {
    /// Which law.
    pub kind: ControllerKind,
    /// Diagonal stiffness K_a = diag(K_x, K_ξ) (n).
    pub stiffness: DVector<f64>,
    /// Damping ratios D_ζ (n).
    pub damping_ratio: DVector<f64>,
    /// Resolver for the resolved-rate loop.
    pub resolver: Resolver,
    /// Correction gain of the resolved-rate loop (1/s).
    pub correction_gain: f64,
}

/// Why a controller could not be evaluated.
#[derive(Debug, Clone, PartialEq)]
pub enum ControlFailure {
    /// A matrix that must be inverted is singular.
    Singular(&'static str),
}

impl std::fmt::Display for ControlFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ControlFailure::Singular(w) => write!(f, "{w} is singular"),
        }
    }
}

type CResult<T> = std::result::Result<T, ControlFailure>;

impl Controller {
    /// Evaluates the control law at the state described by `k` for the desired `d`.
    pub fn evaluate(&self, k: &Kin, d: &Desired) -> CResult<ControlOutput> {
        let n = k.xa.len();
        let (m, r) = (k.m, k.r);
        match self.kind {
            ControllerKind::Passive => Ok(ControlOutput {
                u: DVector::zeros(n),
                u_self: DVector::zeros(n),
            }),
            ControllerKind::Kinematic => {
                // Eq. 6.2: q̇ = Jᵀ K_x (x_d − f) + Nᵀ K_ξ (ξ_d − φ).
                let e = (&d.pos - &k.xa).component_mul(&self.stiffness);
                let j = k.j();
                let nj = k.n_jac();
                let u_task = j.transpose() * e.rows(0, m);
                let u_self = nj.transpose() * e.rows(m, r);
                Ok(ControlOutput {
                    u: &u_task + &u_self,
                    u_self,
                })
            }
            ControllerKind::ResolvedRate => {
                // Eq. 7.3 / 7.4 with the correctional velocity ẋ_d + k (x_d − x) ([39], eq. 20).
                let xdot =
                    d.vel.rows(0, m) + (d.pos.rows(0, m) - k.xa.rows(0, m)) * self.correction_gain;
                let u = match self.resolver {
                    Resolver::Pseudoinverse => {
                        let j = k.j();
                        let jjt = &j * j.transpose();
                        let sol = jjt
                            .cholesky()
                            .ok_or(ControlFailure::Singular("J Jᵀ"))?
                            .solve(&xdot);
                        j.transpose() * sol
                    }
                    Resolver::AugmentedInverse => {
                        let mut rhs = DVector::zeros(n);
                        rhs.rows_mut(0, m).copy_from(&xdot);
                        k.ja.clone()
                            .lu()
                            .solve(&rhs)
                            .ok_or(ControlFailure::Singular("J_a"))?
                    }
                };
                Ok(ControlOutput {
                    u,
                    u_self: DVector::zeros(n),
                })
            }
            ControllerKind::AugmentedImpedance | ControllerKind::AugmentedFeedforward => {
                // Eq. 6.7 / 4.27: f_a = K_a (x_d − f_a) + D_a (ẋ_d − J_a q̇), D_a from eq. 4.28.
                let minv = k
                    .mass
                    .clone()
                    .cholesky()
                    .ok_or(ControlFailure::Singular("M"))?
                    .inverse();
                let lambda = &k.ja * &minv * k.ja.transpose(); // M_a⁻¹
                let ma = lambda
                    .clone()
                    .cholesky()
                    .ok_or(ControlFailure::Singular("J_a M⁻¹ J_aᵀ"))?
                    .inverse();
                let da = damping_design(&ma, &self.stiffness, &self.damping_ratio);
                let xad = &k.ja * &k.qd;
                let mut f = (&d.pos - &k.xa).component_mul(&self.stiffness) + &da * (&d.vel - xad);
                if self.kind == ControllerKind::AugmentedFeedforward {
                    f += feedforward(k, d, &ma, &minv)?;
                }
                let mut f_self = DVector::zeros(n);
                f_self.rows_mut(m, r).copy_from(&f.rows(m, r));
                let u_self = k.ja.transpose() * f_self;
                Ok(ControlOutput {
                    u: k.ja.transpose() * f + &k.gravity,
                    u_self,
                })
            }
            ControllerKind::Nullspace => {
                // Eq. 7.1: τ = Jᵀ f + (I − Jᵀ J^{#ᵀ}) τ₀ + g, J^# = M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹ (dynamically
                // consistent), τ₀ = Nᵀ η the self-motion impedance in the chosen coordinates.
                let minv = k
                    .mass
                    .clone()
                    .cholesky()
                    .ok_or(ControlFailure::Singular("M"))?
                    .inverse();
                let j = k.j();
                let nj = k.n_jac();
                let mx = (&j * &minv * j.transpose())
                    .cholesky()
                    .ok_or(ControlFailure::Singular("J M⁻¹ Jᵀ"))?
                    .inverse();
                let mxi = (&nj * &minv * nj.transpose())
                    .cholesky()
                    .ok_or(ControlFailure::Singular("N M⁻¹ Nᵀ"))?
                    .inverse();
                let kx = self.stiffness.rows(0, m).into_owned();
                let kxi = self.stiffness.rows(m, r).into_owned();
                let dx = damping_design(&mx, &kx, &self.damping_ratio.rows(0, m).into_owned());
                let dxi = damping_design(&mxi, &kxi, &self.damping_ratio.rows(m, r).into_owned());
                let f = (d.pos.rows(0, m) - k.xa.rows(0, m)).component_mul(&kx)
                    + &dx * (d.vel.rows(0, m) - &j * &k.qd);
                let eta = (d.pos.rows(m, r) - k.xa.rows(m, r)).component_mul(&kxi)
                    + &dxi * (d.vel.rows(m, r) - &nj * &k.qd);
                let tau0 = nj.transpose() * eta;
                let jsharp_t = &mx * &j * &minv; // J^{#ᵀ} = M_x J M⁻¹ (m × n)
                let proj = DMatrix::identity(n, n) - j.transpose() * jsharp_t;
                let u_self = proj * tau0;
                Ok(ControlOutput {
                    u: j.transpose() * f + &u_self + &k.gravity,
                    u_self,
                })
            }
        }
    }
}

/// Damping design (eq. 3.29 / 4.28): D = M^{1/2} D_ζ K^{1/2} + K^{1/2} D_ζ M^{1/2} for a
/// diagonal stiffness K and diagonal damping ratios D_ζ, M symmetric positive definite.
pub fn damping_design(
    mass: &DMatrix<f64>,
    stiffness: &DVector<f64>,
    zeta: &DVector<f64>,
) -> DMatrix<f64> {
    let eig = mass.clone().symmetric_eigen();
    let sqrt_vals = eig.eigenvalues.map(|v| v.max(0.0).sqrt());
    let m_half =
        &eig.eigenvectors * DMatrix::from_diagonal(&sqrt_vals) * eig.eigenvectors.transpose();
    let k_half = stiffness.map(|v| v.max(0.0).sqrt());
    let dz_kh = DMatrix::from_diagonal(&zeta.component_mul(&k_half));
    &m_half * &dz_kh + &dz_kh * &m_half
}

/// Feed-forward force (eq. 6.11/6.12): f_FF = M_a [ẍ_d − J̇_a q̇ + J_a M⁻¹ C q̇]. The thesis
/// substitutes q̇ = J_a⁻¹ ẋ_d (perfect tracking); using the measured q̇ instead cancels the
/// disturbing terms of eq. 6.5 exactly, so that J_a q̈ + J̇_a q̇ = ẍ_d + M_a⁻¹ f_FB.
fn feedforward(
    k: &Kin,
    d: &Desired,
    ma: &DMatrix<f64>,
    minv: &DMatrix<f64>,
) -> CResult<DVector<f64>> {
    let cc = &k.ja * minv * (&k.coriolis * &k.qd);
    Ok(ma * (&d.acc - &k.jad_qd + cc))
}
