//! The coupling per radian: how far the task moves per radian of self-motion.
//!
//! A ξ-only phase of a schedule (only the self-motion set point changed, [`PhaseKind::SelfOnly`])
//! reconfigures the arm; any task deviation in it is coupling. Its size grows with the
//! reconfiguration, and learned ξ and joint angles have different scales, so the measure is
//! taken per radian of joint motion:
//!
//! coupling per rad = max over the ξ-only phases of peak ‖x − x_set‖ / ‖q(end) − q(start)‖
//!
//! (units: m per rad for position tasks, the task's own units per rad otherwise). A phase whose
//! joint travel is at most [`MIN_TRAVEL_RAD`] is no reconfiguration and gives no value (the
//! ratio would be noise over nothing); a schedule without such a phase has no coupling per rad.
//! `osmc sweep`, `osmc.simulate_many`, `osmc.coupling_per_rad` and the report all use this
//! definition.

use crate::metrics::{PhaseKind, PhaseMetrics};

/// Joint travel (rad) a ξ-only phase must exceed to count as a reconfiguration.
pub const MIN_TRAVEL_RAD: f64 = 0.05;

/// The task deviation per radian of one phase: `peak_task_deviation / joint_travel`, or None
/// when the joints travelled at most [`MIN_TRAVEL_RAD`] (or a value is not finite).
pub fn phase_per_rad(peak_task_deviation: f64, joint_travel: f64) -> Option<f64> {
    if joint_travel.is_finite() && peak_task_deviation.is_finite() && joint_travel > MIN_TRAVEL_RAD
    {
        Some(peak_task_deviation / joint_travel)
    } else {
        None
    }
}

/// The largest [`phase_per_rad`] over (peak task deviation, joint travel) pairs of ξ-only
/// phases; None when no phase counts.
pub fn max_per_rad(phases: impl IntoIterator<Item = (f64, f64)>) -> Option<f64> {
    phases
        .into_iter()
        .filter_map(|(dev, travel)| phase_per_rad(dev, travel))
        .reduce(f64::max)
}

/// The coupling per radian of a run: [`max_per_rad`] over its ξ-only phases.
pub fn coupling_per_rad(phases: &[PhaseMetrics]) -> Option<f64> {
    max_per_rad(
        phases
            .iter()
            .filter(|p| p.kind == PhaseKind::SelfOnly)
            .map(|p| (p.peak_task_deviation, p.joint_travel)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phase(kind: PhaseKind, dev: f64, travel: f64) -> PhaseMetrics {
        PhaseMetrics {
            start: 0.0,
            end: 1.0,
            kind,
            task_jump: 0.0,
            self_jump: 0.0,
            peak_task_deviation: dev,
            peak_self_deviation: 0.0,
            settling_time: None,
            joint_travel: travel,
        }
    }

    #[test]
    fn the_largest_ratio_over_the_self_only_phases_that_moved() {
        let phases = [
            phase(PhaseKind::Initial, 1.0, 1.0),
            phase(PhaseKind::SelfOnly, 0.02, 0.5),
            phase(PhaseKind::TaskOnly, 9.0, 1.0),
            phase(PhaseKind::SelfOnly, 0.03, 0.4),
            // Too little travel: excluded, although its ratio would be the largest.
            phase(PhaseKind::SelfOnly, 0.01, MIN_TRAVEL_RAD),
        ];
        assert_eq!(coupling_per_rad(&phases), Some(0.03 / 0.4));
    }

    #[test]
    fn no_reconfiguration_no_value() {
        assert_eq!(coupling_per_rad(&[]), None);
        let still = [phase(PhaseKind::SelfOnly, 0.1, 0.5 * MIN_TRAVEL_RAD)];
        assert_eq!(coupling_per_rad(&still), None);
        assert_eq!(phase_per_rad(0.1, f64::NAN), None);
        assert_eq!(phase_per_rad(f64::NAN, 1.0), None);
        assert_eq!(
            phase_per_rad(0.1, MIN_TRAVEL_RAD * 1.0001),
            Some(0.1 / (MIN_TRAVEL_RAD * 1.0001))
        );
        assert_eq!(max_per_rad([(0.1, 1.0), (0.3, 2.0)]), Some(0.15));
    }
}
