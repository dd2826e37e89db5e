//! The robot's own limits during a run: every step's state and command checked against the
//! position, velocity, effort and effort-rate limits of the robot model
//! ([`osmc_core::limits::JointLimits`]), and the torque saturation the controller applied.
//! The run's metrics carry the [`LimitReport`] (per limit: how many steps crossed it, the
//! first and the worst crossing with joint, time, value and bound), the CLI's table says
//! each limit crossed in words, every logged sample counts the joints beyond each limit
//! (the `limits` field), and `limits.stop_at_robot_limits` ends the run at the first
//! crossing. Saturation clamps the effort, so a saturated run crosses no effort limit: its
//! `saturated` entry says where and by how much the law asked for more.

use osmc_core::limits::{Crossing, JointLimits, LimitKind};
use serde::Serialize;

/// One crossing at a time.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct TimedCrossing {
    /// Time (s).
    pub t: f64,
    /// The joint, 1-based (as scenarios number them).
    pub joint: usize,
    /// The value (q, q̇, τ or τ̇; for `saturated` the law's τ).
    pub value: f64,
    /// The bound it passed.
    pub bound: f64,
    /// |value − bound|.
    pub excess: f64,
}

impl TimedCrossing {
    fn of(t: f64, c: &Crossing) -> Self {
        TimedCrossing {
            t,
            joint: c.joint + 1,
            value: c.value,
            bound: c.bound,
            excess: c.excess(),
        }
    }
}

/// One limit over a run.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct LimitUse {
    /// Steps in which some joint was beyond the limit.
    pub steps: usize,
    /// The first crossing.
    pub first: Option<TimedCrossing>,
    /// The crossing with the largest excess.
    pub worst: Option<TimedCrossing>,
}

impl LimitUse {
    fn add(&mut self, t: f64, c: &Crossing, counted: &mut bool) {
        let tc = TimedCrossing::of(t, c);
        if !*counted {
            self.steps += 1;
            *counted = true;
        }
        if self.first.is_none() {
            self.first = Some(tc);
        }
        if self.worst.is_none_or(|w| tc.excess > w.excess) {
            self.worst = Some(tc);
        }
    }
}

/// Every limit of the robot over a run.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct LimitReport {
    /// q beyond [lower, upper].
    pub position: LimitUse,
    /// |q̇| beyond v_max.
    pub velocity: LimitUse,
    /// |τ| of the command beyond τ_max (never with saturation on).
    pub effort: LimitUse,
    /// |τ̇| of the command between consecutive steps beyond τ̇_max.
    pub effort_rate: LimitUse,
    /// Steps in which saturation clamped the law's torque; the value is the law's.
    pub saturated: LimitUse,
}

/// A value as the report's lines print it (three decimals: mrad, mN·m).
fn fmt_num(v: f64) -> String {
    format!("{v:.3}")
}

impl LimitReport {
    /// The limits, in [`LimitKind::ALL`]'s order.
    fn of_kind(&mut self, kind: LimitKind) -> &mut LimitUse {
        match kind {
            LimitKind::Position => &mut self.position,
            LimitKind::Velocity => &mut self.velocity,
            LimitKind::Effort => &mut self.effort,
            LimitKind::EffortRate => &mut self.effort_rate,
        }
    }

    /// Whether any limit was crossed (saturation alone is not a crossing).
    pub fn crossed(&self) -> bool {
        [
            &self.position,
            &self.velocity,
            &self.effort,
            &self.effort_rate,
        ]
        .iter()
        .any(|u| u.steps > 0)
    }

    /// One line per limit crossed, and one for saturation, in words (the CLI's table).
    pub fn lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        let entries = [
            (LimitKind::Position, &self.position),
            (LimitKind::Velocity, &self.velocity),
            (LimitKind::Effort, &self.effort),
            (LimitKind::EffortRate, &self.effort_rate),
        ];
        for (kind, u) in entries {
            if let (Some(f), Some(w)) = (u.first, u.worst) {
                let unit = kind.unit();
                out.push(format!(
                    "warning: the {} limit was crossed in {} steps, first at t = {:.3} s (joint {}: {} {unit}, limit {} {unit}); worst joint {} at t = {:.3} s: {} {unit} against {} {unit}, by {} {unit}",
                    kind.name().replace('_', " "),
                    u.steps,
                    f.t,
                    f.joint,
                    fmt_num(f.value),
                    fmt_num(f.bound),
                    w.joint,
                    w.t,
                    fmt_num(w.value),
                    fmt_num(w.bound),
                    fmt_num(w.excess),
                ));
            }
        }
        if let Some(w) = self.saturated.worst {
            out.push(format!(
                "saturation: the torque was clamped to the effort limits in {} steps; the law asked most at t = {:.3} s, joint {}: {} N·m against {} N·m",
                self.saturated.steps,
                w.t,
                w.joint,
                fmt_num(w.value),
                fmt_num(w.bound)
            ));
        }
        out
    }
}

/// Watches a run's steps against the robot's limits (allocation-free per step).
#[derive(Debug)]
pub(crate) struct LimitWatch {
    limits: JointLimits,
    torque: bool,
    report: LimitReport,
    tau_prev: Vec<f64>,
    rate: Vec<f64>,
    has_prev: bool,
    /// The joints beyond each limit at the last step, and the joints saturated.
    pub(crate) counts: [usize; 5],
}

impl LimitWatch {
    /// A watch of `limits`; `torque` when the command is a torque (effort limits apply).
    pub(crate) fn new(limits: JointLimits, n: usize, torque: bool) -> Self {
        LimitWatch {
            limits,
            torque,
            report: LimitReport::default(),
            tau_prev: vec![0.0; n],
            rate: vec![0.0; n],
            has_prev: false,
            counts: [0; 5],
        }
    }

    /// One step at time `t`: the grid state (q, q̇), the command τ, the law's τ before
    /// saturation, the step h. Returns the step's first crossing.
    pub(crate) fn observe(
        &mut self,
        t: f64,
        (q, qd): (&[f64], &[f64]),
        (tau, law): (&[f64], &[f64]),
        h: f64,
    ) -> Option<Crossing> {
        if self.torque && self.has_prev {
            for i in 0..tau.len() {
                self.rate[i] = (tau[i] - self.tau_prev[i]) / h;
            }
        }
        let efforts = self.torque.then_some(tau);
        let rates = (self.torque && self.has_prev).then_some(&self.rate[..]);
        let mut counted = [false; 4];
        let mut first = None;
        self.counts = [0; 5];
        let (report, counts) = (&mut self.report, &mut self.counts);
        self.limits.visit_crossings(
            [
                (LimitKind::Position, Some(q)),
                (LimitKind::Velocity, Some(qd)),
                (LimitKind::Effort, efforts),
                (LimitKind::EffortRate, rates),
            ],
            |c| {
                let k = c.kind as usize;
                counts[k] += 1;
                report.of_kind(c.kind).add(t, &c, &mut counted[k]);
                first.get_or_insert(c);
            },
        );
        if self.torque {
            let mut counted = false;
            for (i, (&l, &c)) in law.iter().zip(tau).enumerate() {
                if l != c {
                    self.counts[4] += 1;
                    let bound = if l > 0.0 { c.abs() } else { -c.abs() };
                    let crossing = Crossing {
                        kind: LimitKind::Effort,
                        joint: i,
                        value: l,
                        bound,
                    };
                    self.report.saturated.add(t, &crossing, &mut counted);
                }
            }
            self.tau_prev.copy_from_slice(tau);
            self.has_prev = true;
        }
        first
    }

    /// The report so far.
    pub(crate) fn report(&self) -> &LimitReport {
        &self.report
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_watch_counts_steps_and_keeps_the_first_and_worst_crossings() {
        let limits = JointLimits::new(
            vec![Some((-1.0, 1.0)), None],
            vec![Some(2.0), None],
            vec![Some(10.0), Some(5.0)],
            vec![Some(1000.0), None],
        )
        .expect("limits");
        let mut w = LimitWatch::new(limits, 2, true);
        assert!(
            w.observe(
                0.0,
                (&[0.0, 0.0], &[0.0, 0.0]),
                (&[0.0, 5.0], &[0.0, 9.0]),
                1e-3
            )
            .is_none()
        );
        assert_eq!(w.counts, [0, 0, 0, 0, 1]);
        // 2 N·m in 1 ms on joint 1 = 2000 N·m/s; q beyond its upper limit.
        let c = w
            .observe(
                0.001,
                (&[1.5, 0.0], &[0.0, 0.0]),
                (&[2.0, 5.0], &[2.0, 5.0]),
                1e-3,
            )
            .expect("crossed");
        assert_eq!((c.kind, c.joint), (LimitKind::Position, 0));
        assert_eq!(w.counts, [1, 0, 0, 1, 0]);
        w.observe(
            0.002,
            (&[1.2, 0.0], &[3.0, 0.0]),
            (&[2.0, 5.0], &[2.0, 5.0]),
            1e-3,
        );
        let r = w.report();
        assert_eq!(r.position.steps, 2);
        assert_eq!(r.position.first.map(|f| f.t), Some(0.001));
        assert!((r.position.worst.expect("worst").excess - 0.5).abs() < 1e-12);
        assert_eq!(r.velocity.steps, 1);
        assert_eq!(r.effort_rate.worst.map(|w| w.joint), Some(1));
        assert_eq!(
            r.saturated.worst.map(|w| (w.joint, w.value, w.bound)),
            Some((2, 9.0, 5.0))
        );
        assert!(r.crossed());
        let lines = r.lines();
        assert_eq!(lines.len(), 4, "{lines:?}");
        assert!(
            lines[0].contains("position limit was crossed in 2 steps"),
            "{}",
            lines[0]
        );
        assert!(lines[3].starts_with("saturation:"), "{}", lines[3]);
    }
}
