//! Chain and coordinate quantities at one state, filled by the closed loop for the metrics
//! and the log's diagnostics (the controllers compute their own inside osmc-core).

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
    /// J̇ q̇ of the task rows (first m entries; the rest unused), at the actual q̇.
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
