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

/// J_l(s) = I + ((1 − cos θ)/θ²)[s]× + ((θ − sin θ)/θ³)[s]×², θ = |s|: the angular velocity
/// ω = J_l(s) ṡ of R = exp(s) R₀ (world axes) as its rotation vector s moves (Solà et al.,
/// eq. 143). The inverse of [`left_jacobian_inverse`].
pub(crate) fn left_jacobian(s: &Vector3<f64>) -> Matrix3<f64> {
    let theta = s.norm();
    let k = s.cross_matrix();
    let (a, b) = if theta < SERIES_BELOW_RAD {
        let t2 = theta * theta;
        (
            0.5 - t2 / 24.0 + t2 * t2 / 720.0,
            1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0,
        )
    } else {
        (
            (1.0 - theta.cos()) / (theta * theta),
            (theta - theta.sin()) / (theta * theta * theta),
        )
    };
    Matrix3::identity() + a * k + b * k * k
}

/// Relative step of the central difference in [`left_jacobian_rate`].
const RATE_STEP: f64 = 1e-5;

/// (d/dt J_l(s)) ṡ for s moving at ṡ, by a central difference of J_l along ṡ (J_l is smooth;
/// the error is O(h²) ≈ 1e-10 relative): the term of ω̇ = J_l s̈ + (d/dt J_l) ṡ.
pub(crate) fn left_jacobian_rate(s: &Vector3<f64>, sd: &Vector3<f64>) -> Vector3<f64> {
    let speed = sd.norm();
    if speed == 0.0 {
        return Vector3::zeros();
    }
    let h = RATE_STEP / speed;
    (left_jacobian(&(s + h * sd)) - left_jacobian(&(s - h * sd))) * sd / (2.0 * h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// Agreement of the closed form with finite differences of the logarithm.
    const FD_TOL: f64 = 1e-6;

    /// J_l is the inverse of J_l⁻¹, and ω = J_l(s) ṡ is the angular velocity of exp(s(t)) R₀
    /// (finite differences of exp(s(t + h)) exp(s(t − h))ᵀ), small and large angles.
    #[test]
    fn the_left_jacobian_maps_the_rate_of_the_rotation_vector_to_the_angular_velocity() {
        let h = 1e-6;
        let r0 = UnitQuaternion::from_scaled_axis(Vector3::new(0.1, 2.9, -0.4));
        let sd = Vector3::new(-0.2, 0.5, 0.9);
        for angle in [1e-3, 0.019, 0.021, 0.8, 2.5, 3.1] {
            let s = Vector3::new(0.48, 0.6, -0.64).normalize() * angle;
            let jl = left_jacobian(&s);
            assert!((jl * left_jacobian_inverse(&s) - Matrix3::identity()).norm() < 1e-12);
            let rot = |t: f64| UnitQuaternion::from_scaled_axis(s + sd * t) * r0;
            let omega =
                crate::spatial::kinematics::rotation_log(&(rot(h) * rot(-h).inverse())) / (2.0 * h);
            assert!(
                (omega - jl * sd).norm() < FD_TOL,
                "θ = {angle}: {omega} vs {}",
                jl * sd
            );
            let rate =
                (left_jacobian(&(s + sd * h)) - left_jacobian(&(s - sd * h))) * sd / (2.0 * h);
            assert!((left_jacobian_rate(&s, &sd) - rate).norm() < FD_TOL);
        }
    }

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
