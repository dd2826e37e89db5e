//! The inverse left Jacobian of SO(3): how the rotation error e = log(R R_dᵀ) of an
//! orientation task moves with the angular velocity ω of R (world axes, as the rows of the
//! LOCAL_WORLD_ALIGNED frame Jacobian), ė = J_l⁻¹(e) ω (Chirikjian, *Stochastic Models,
//! Information Theory, and Lie Groups* vol. 2, §10.6; Solà et al., "A micro Lie theory",
//! eq. 146).

use nalgebra::{Matrix3, Vector3};

/// Below this angle (rad) the coefficient of [e]×² is taken from its series (the closed form
/// subtracts two numbers of order 1/θ²).
const SERIES_BELOW_RAD: f64 = 0.02;

/// J_l⁻¹(e) = I − ½[e]× + (1/θ² − (1 + cos θ)/(2θ sin θ)) [e]×², θ = |e| < π; at θ = π the
/// logarithm itself jumps (R R_dᵀ a half turn) and the coefficient grows without bound.
pub(crate) fn left_jacobian_inverse(e: &Vector3<f64>) -> Matrix3<f64> {
    let theta = e.norm();
    let k = e.cross_matrix();
    // (1 − (θ/2) cot(θ/2)) / θ² = 1/12 + θ²/720 + θ⁴/30240 + …
    let c = if theta < SERIES_BELOW_RAD {
        let t2 = theta * theta;
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    } else {
        1.0 / (theta * theta) - (1.0 + theta.cos()) / (2.0 * theta * theta.sin())
    };
    Matrix3::identity() - 0.5 * k + c * k * k
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// Agreement of the closed form with finite differences of the logarithm.
    const FD_TOL: f64 = 1e-6;

    /// ė = J_l⁻¹(e) ω against finite differences of e(t) = log(exp(tω) R R_dᵀ), on both
    /// sides of the series threshold and near a half turn.
    #[test]
    fn the_inverse_left_jacobian_is_the_rate_of_the_logarithm() {
        let h = 1e-6;
        let w = Vector3::new(0.3, -0.7, 0.2);
        for angle in [1e-3, 0.019, 0.021, 0.8, 2.5, 3.1] {
            let e = Vector3::new(0.48, 0.6, -0.64).normalize() * angle;
            let r = UnitQuaternion::from_scaled_axis(e);
            let log = |t: f64| {
                crate::spatial::kinematics::rotation_log(
                    &(UnitQuaternion::from_scaled_axis(w * t) * r),
                )
            };
            let fd = (log(h) - log(-h)) / (2.0 * h);
            let exact = left_jacobian_inverse(&e) * w;
            assert!(
                (fd - exact).norm() < FD_TOL * (1.0 + exact.norm()),
                "θ = {angle}: {fd} vs {exact}"
            );
        }
    }
}
