//! Moving the robot to the scenario's `initial.q0` before the torque loop (`--move-to-start`):
//! a joint-position motion under the robot's own joint impedance controller along a cosine
//! profile, q(t) = q_a + (q_b − q_a)(1 − cos(π t / T))/2, whose duration T keeps every
//! joint's peak speed (π/2)|Δq|/T at or below [`PEAK_SPEED`] and is at least [`MIN_DURATION`].

use crate::error::{FrankaLoopError, Result};
use crate::robot_model::FRANKA_DOF;
use franka::{ControllerMode, JointPositions, Robot, RobotState};

/// The peak joint speed of the move (rad/s): well below every Franka joint's limit (2.17 rad/s).
pub const PEAK_SPEED: f64 = 1.0;

/// The shortest move (s).
pub const MIN_DURATION: f64 = 1.0;

/// The duration of the move from `from` to `to` (s).
pub fn duration(from: &[f64; FRANKA_DOF], to: &[f64; FRANKA_DOF]) -> f64 {
    let widest = (0..FRANKA_DOF)
        .map(|i| (to[i] - from[i]).abs())
        .fold(0.0, f64::max);
    (std::f64::consts::FRAC_PI_2 * widest / PEAK_SPEED).max(MIN_DURATION)
}

/// The position on the profile at time t of a move of duration `total`.
pub fn profile(
    from: &[f64; FRANKA_DOF],
    to: &[f64; FRANKA_DOF],
    t: f64,
    total: f64,
) -> [f64; FRANKA_DOF] {
    let s = 0.5 * (1.0 - (std::f64::consts::PI * (t / total).clamp(0.0, 1.0)).cos());
    let mut q = [0.0; FRANKA_DOF];
    for i in 0..FRANKA_DOF {
        q[i] = from[i] + (to[i] - from[i]) * s;
    }
    q
}

/// Moves the robot from its commanded position (`q_d` of `state`) to `to`; returns the time it
/// took (s of robot time).
pub fn move_to(
    robot: &Robot,
    address: &str,
    state: &RobotState,
    to: &[f64; FRANKA_DOF],
) -> Result<f64> {
    if to.iter().any(|v| !v.is_finite()) {
        return Err(FrankaLoopError::bad(
            "initial.q0",
            format!("{to:?}: not finite"),
        ));
    }
    let from = state.q_d;
    let total = duration(&from, to);
    let mut t = 0.0;
    robot
        .control_joint_positions(
            |_state, period| {
                t += period.as_secs_f64();
                let mut out = JointPositions::new(profile(&from, to, t, total));
                out.motion_finished = t >= total;
                out
            },
            ControllerMode::JointImpedance,
            true,
            franka::MAX_CUTOFF_FREQUENCY,
        )
        .map_err(|source| {
            FrankaLoopError::robot(address, "moving to the scenario's initial.q0", source)
        })?;
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_profile_starts_and_ends_at_rest_within_the_peak_speed() {
        let a = [0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.785];
        let b = [0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.785];
        let total = duration(&a, &b);
        assert!((total - MIN_DURATION).abs() < 1e-12, "{total}");
        assert_eq!(profile(&a, &b, 0.0, total), a);
        assert_eq!(profile(&a, &b, total, total), b);
        let h = 1e-4;
        let speed = (0..FRANKA_DOF)
            .map(|i| {
                (profile(&a, &b, 0.5 * total + h, total)[i]
                    - profile(&a, &b, 0.5 * total, total)[i])
                    .abs()
                    / h
            })
            .fold(0.0, f64::max);
        assert!(speed <= PEAK_SPEED + 1e-3, "{speed}");
        let far = [2.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.785];
        assert!((duration(&a, &far) - std::f64::consts::FRAC_PI_2 * 2.0).abs() < 1e-12);
    }
}
