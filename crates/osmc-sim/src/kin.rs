//! The augmented coordinates and their Jacobian at one state, filled by the closed loop for
//! the log (the controllers compute their own inside osmc-core).

use nalgebra::{DMatrix, DVector};

/// f_a(q) and J_a(q) at one state.
#[derive(Debug, Clone)]
pub(crate) struct Kin {
    /// Augmented coordinates f_a(q) = [x; ξ] (n).
    pub xa: DVector<f64>,
    /// Augmented Jacobian J_a = [J; N] (n × n).
    pub ja: DMatrix<f64>,
}

impl Kin {
    /// Zeroed quantities for n joints (m is the task dimension; J_a is n × n either way).
    pub fn new(n: usize, _m: usize) -> Self {
        Kin {
            xa: DVector::zeros(n),
            ja: DMatrix::zeros(n, n),
        }
    }
}
