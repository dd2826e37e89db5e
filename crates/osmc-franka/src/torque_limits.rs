//! The torques a Franka accepts: each joint's effort limit from the URDF the robot serves, and
//! the torque rate the Franka documents (1000 N·m/s, libfranka's `kMaxTorqueRate`), applied to
//! every command before it is sent. Kept here, local to the torque loop, as a saturation of
//! the command; the controllers themselves know nothing of it.

use crate::error::{FrankaLoopError, Result};
use osmc_core::limits::{FRANKA_TORQUE_RATE_LIMIT, JointLimits, LimitKind};

/// The Franka's documented limit of the rate of the commanded torque (N·m/s, every joint).
pub const MAX_TORQUE_RATE: f64 = FRANKA_TORQUE_RATE_LIMIT;

/// The Franka's control period (s): the torque rate is limited per period of this length.
pub const CONTROL_PERIOD: f64 = 1e-3;

/// Effort and rate limits of the commanded joint torques.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueLimits {
    /// |τ_i| ≤ effort_i (N·m), from the URDF's `<limit effort>`.
    pub effort: Vec<f64>,
    /// |τ_i(k) − τ_i(k−1)| ≤ rate · [`CONTROL_PERIOD`] (N·m/s).
    pub rate: f64,
}

/// How much a command was changed by the limits (for the run's summary).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Clipped {
    /// Joints cut to their effort limit.
    pub effort: usize,
    /// Joints whose change was cut to the rate limit.
    pub rate: usize,
}

impl TorqueLimits {
    /// The effort and effort-rate limits of the robot model (`RobotModel::joint_limits`: the
    /// URDF's `<limit effort>`, the Franka's data-sheet torque rate). A joint without an
    /// effort limit is refused: the loop needs every joint's torque limit.
    pub fn from_model(limits: &JointLimits, joints: &[String]) -> Result<Self> {
        let mut effort = Vec::with_capacity(joints.len());
        let mut rate = MAX_TORQUE_RATE;
        for (i, name) in joints.iter().enumerate() {
            effort.push(limits.effort(i).ok_or_else(|| {
                FrankaLoopError::bad(
                    "the robot's URDF",
                    format!(
                        "joint {name:?} has no <limit effort=…>: the loop needs its torque limit"
                    ),
                )
            })?);
            if let Some((_, r)) = limits.range(LimitKind::EffortRate, i) {
                rate = rate.min(r);
            }
        }
        Ok(TorqueLimits { effort, rate })
    }

    /// Limits `tau` in place: first the change from `previous` to ± rate · [`CONTROL_PERIOD`],
    /// then the effort limit. A non-finite entry becomes `previous` (then limited), so no NaN
    /// reaches the robot.
    pub fn apply(&self, tau: &mut [f64], previous: &[f64]) -> Clipped {
        let step = self.rate * CONTROL_PERIOD;
        let mut clipped = Clipped::default();
        for i in 0..tau.len() {
            let prev = previous[i];
            let mut t = if tau[i].is_finite() { tau[i] } else { prev };
            let change = t - prev;
            if change.abs() > step {
                t = prev + step.copysign(change);
                clipped.rate += 1;
            }
            let e = self.effort[i];
            if t.abs() > e {
                t = e.copysign(t);
                clipped.effort += 1;
            }
            tau[i] = t;
        }
        clipped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_then_effort() {
        let lim = TorqueLimits {
            effort: vec![87.0, 12.0],
            rate: MAX_TORQUE_RATE,
        };
        let mut tau = [5.0, -20.0];
        let c = lim.apply(&mut tau, &[0.0, -11.5]);
        assert_eq!(tau, [1.0, -12.0]);
        assert_eq!(c, Clipped { effort: 1, rate: 2 });
        let mut nan = [f64::NAN, 3.0];
        lim.apply(&mut nan, &[2.0, 3.0]);
        assert_eq!(nan, [2.0, 3.0]);
    }
}
