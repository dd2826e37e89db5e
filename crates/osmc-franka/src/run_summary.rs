//! The end of a run in numbers, from the records of the robot's own state stream: the hand's
//! largest deviation (`O_T_EE`), ξ against its set point, the robot's command success rate,
//! the limits' cuts, and the callback-time distribution.

use crate::callback_timing::TimingSummary;
use crate::torque_loop::LoopOutcome;
use serde::Serialize;

/// The success rate is judged from this robot time on (s): the robot's rate is a moving
/// average over its last cycles, which starts low before the first commands arrived.
pub const SUCCESS_RATE_FROM: f64 = 0.2;

/// The summary of one run (`--json` prints it; the log's `/status` carries it).
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// "ok" or "failed".
    pub status: String,
    /// Why the run failed ("" when ok).
    pub reason: String,
    /// The scenario's name.
    pub scenario: String,
    /// The controller.
    pub controller: String,
    /// Where the URDF came from.
    pub urdf: String,
    /// The tip link of the task.
    pub tip: String,
    /// Callbacks run.
    pub callbacks: usize,
    /// Robot time reached (s).
    pub t_end: f64,
    /// The largest distance of the robot's hand from its start (m).
    pub hand_deviation_max: f64,
    /// ξ at the first callback.
    pub xi_start: Vec<f64>,
    /// ξ at the last callback.
    pub xi_end: Vec<f64>,
    /// The schedule's ξ set point at the end.
    pub xi_set_end: Vec<f64>,
    /// |ξ − ξ_set| at the end, largest component.
    pub xi_error_end: f64,
    /// The smallest `control_command_success_rate` from [`SUCCESS_RATE_FROM`] on (None for a
    /// run that ended before).
    pub success_rate_min: Option<f64>,
    /// The robot's `control_command_success_rate` at the end.
    pub success_rate_end: f64,
    /// Commands with a joint cut to its effort limit.
    pub effort_clipped_steps: usize,
    /// Commands with a joint's change cut to the torque-rate limit.
    pub rate_clipped_steps: usize,
    /// The callback-time distribution.
    pub callback_time: Option<TimingSummary>,
}

impl RunSummary {
    /// Sums up `outcome`.
    pub fn of(
        outcome: &LoopOutcome,
        scenario: &str,
        controller: &str,
        urdf: &str,
        tip: &str,
    ) -> Self {
        let steps = outcome.records.steps();
        let (_, r) = outcome.records.dims;
        let first = steps.first().copied().unwrap_or_default();
        let last = steps.last().copied().unwrap_or_default();
        let xi_error_end = (0..r)
            .map(|k| (last.xi[k] - last.xi_set[k]).abs())
            .fold(0.0, f64::max);
        let rates = steps
            .iter()
            .filter(|s| s.t >= SUCCESS_RATE_FROM)
            .map(|s| s.success_rate);
        let (status, reason) = match &outcome.failure {
            None => ("ok".to_string(), String::new()),
            Some(e) => ("failed".to_string(), e.to_string()),
        };
        RunSummary {
            status,
            reason,
            scenario: scenario.to_string(),
            controller: controller.to_string(),
            urdf: urdf.to_string(),
            tip: tip.to_string(),
            callbacks: steps.len(),
            t_end: outcome.t_end,
            hand_deviation_max: outcome.records.hand_deviation(0.0, f64::INFINITY),
            xi_start: first.xi[..r].to_vec(),
            xi_end: last.xi[..r].to_vec(),
            xi_set_end: last.xi_set[..r].to_vec(),
            xi_error_end,
            success_rate_min: rates.reduce(f64::min),
            success_rate_end: last.success_rate,
            effort_clipped_steps: steps.iter().filter(|s| s.clipped_effort > 0).count(),
            rate_clipped_steps: steps.iter().filter(|s| s.clipped_rate > 0).count(),
            callback_time: outcome.times.summary(),
        }
    }
}

impl std::fmt::Display for RunSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{}: {} on {} (tip {}), {} callbacks, {:.3} s of robot time: {}{}",
            self.scenario,
            self.controller,
            self.urdf,
            self.tip,
            self.callbacks,
            self.t_end,
            self.status,
            if self.reason.is_empty() {
                String::new()
            } else {
                format!(" ({})", self.reason)
            }
        )?;
        writeln!(
            f,
            "hand deviation (robot's O_T_EE) max {:.3} mm; xi {:?} -> {:?}, set point {:?}, error {:.4}",
            self.hand_deviation_max * 1e3,
            self.xi_start,
            self.xi_end,
            self.xi_set_end,
            self.xi_error_end
        )?;
        writeln!(
            f,
            "control_command_success_rate min {} (from t = {SUCCESS_RATE_FROM} s), end {:.3}; \
             commands cut: {} at the effort limit, {} at the rate limit",
            self.success_rate_min
                .map_or_else(|| "-".to_string(), |v| format!("{v:.3}")),
            self.success_rate_end,
            self.effort_clipped_steps,
            self.rate_clipped_steps
        )?;
        match &self.callback_time {
            Some(t) => write!(f, "{t}"),
            None => write!(f, "no callback ran"),
        }
    }
}
