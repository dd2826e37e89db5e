//! End-of-run metrics: per schedule phase the coupling peaks (max ‖x − x_d‖ while
//! only ξ_d changed, max ‖ξ − ξ_d‖ while only x_d changed) and settling times; for square
//! tracing the joint-space distance between the configurations at consecutive cycle starts;
//! for passive runs the energy drift. Recorded at every integration step (exact states at
//! the step grid), against the commanded set points (before any prefilter).

use crate::domain_watch::DomainReport;
use serde::Serialize;

/// A set-point change of at most this norm is no change: a zero pose offset composed on SO(3)
/// (x₀ ⊕ 0) comes back with rounding of ~1e-17, which must not turn a ξ-only phase into "both".
pub const SET_POINT_CHANGE_TOL: f64 = 1e-12;

/// What changed at the start of a phase.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PhaseKind {
    /// The initial hold (nothing commanded yet).
    Initial,
    /// Only the task set point changed.
    TaskOnly,
    /// Only the self-motion set point changed.
    SelfOnly,
    /// Both changed.
    Both,
    /// A schedule entry that changed nothing.
    None,
}

/// Metrics of one phase [start, end).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PhaseMetrics {
    /// Start (s).
    pub start: f64,
    /// End (s).
    pub end: f64,
    /// What changed at `start`.
    pub kind: PhaseKind,
    /// ‖Δx_set‖ at the start.
    pub task_jump: f64,
    /// ‖Δξ_set‖ at the start.
    pub self_jump: f64,
    /// max ‖x − x_set‖ over the phase (the coupling measure for SelfOnly phases).
    pub peak_task_deviation: f64,
    /// max ‖ξ − ξ_set‖ over the phase (the coupling measure for TaskOnly phases).
    pub peak_self_deviation: f64,
    /// Time from `start` until the changed coordinates stay inside the settling band
    /// (None: still outside at the end of the phase, or nothing changed).
    pub settling_time: Option<f64>,
    /// ‖q(last sample) − q(first sample)‖ over the phase (rad): the joint reconfiguration
    /// that `peak_task_deviation` is compared with ("per radian").
    pub joint_travel: f64,
}

/// Energy drift of a passive run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct EnergyDrift {
    /// E(0) (J).
    pub initial: f64,
    /// max |E(t) − E(0)| (J).
    pub max_abs: f64,
    /// E(T) − E(0) (J).
    pub final_drift: f64,
    /// max |E − E(0)| beyond [`MAX_PASSIVE_ENERGY_DRIFT`] of |E(0)|: the integration of the
    /// passive chain is not trustworthy (the step is too large for the motion).
    pub excessive: bool,
}

/// Largest relative energy drift max |E − E(0)| / |E(0)| a passive run may show before
/// its metrics flag it (1 %; RK4 at 1 ms keeps the shipped passive run far below).
pub const MAX_PASSIVE_ENERGY_DRIFT: f64 = 0.01;
/// Energies below this (J) count as zero when the drift is made relative.
pub const ENERGY_FLOOR: f64 = 1e-9;

/// Square-tracing drift between cycles.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CycleMetrics {
    /// ‖q(t_{k+1}) − q(t_k)‖ for consecutive cycle starts (rad).
    pub joint_distance: Vec<f64>,
    /// ‖q(t_k) − q(0)‖ for every cycle start after the first (rad).
    pub distance_from_start: Vec<f64>,
}

/// All metrics of a run.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct Metrics {
    /// Simulated time reached (s).
    pub t_end: f64,
    /// Number of integration steps.
    pub steps: usize,
    /// Per phase.
    pub phases: Vec<PhaseMetrics>,
    /// For passive runs.
    pub energy_drift: Option<EnergyDrift>,
    /// For square tracing.
    pub cycles: Option<CycleMetrics>,
    /// Wall-clock time of the run (s).
    pub wall_time: f64,
    /// Whether the run stayed inside the coordinate model's domain (None: the coordinates
    /// record no domain, e.g. analytic ones).
    pub domain: Option<DomainReport>,
    /// The robot's own limits over the run (None: the robot declares none).
    pub robot_limits: Option<crate::robot_limits::LimitReport>,
}

struct PhaseAcc {
    m: PhaseMetrics,
    target: Vec<f64>,
    band_x: f64,
    band_xi: f64,
    last_out: Option<f64>,
    seen: bool,
    /// q at the phase's first recorded sample (n; preallocated).
    q_first: Vec<f64>,
}

/// The task error e = x ⊖ x_d of two task vectors into the last argument (m each): the
/// robot model's `task_error` (a rotation error on SO(3) for orientation rows).
pub(crate) type TaskDifference = Box<dyn Fn(&[f64], &[f64], &mut [f64]) + Send>;

/// Streaming accumulator of [`Metrics`].
pub(crate) struct MetricsAcc {
    m: usize,
    /// x ⊖ x_d of the task rows, and its scratch (m).
    task_diff: TaskDifference,
    diff: Vec<f64>,
    phases: Vec<PhaseAcc>,
    current: usize,
    energy: Option<EnergyDrift>,
    cycle_period: Option<f64>,
    cycle_q: Vec<Vec<f64>>,
    next_cycle: usize,
    half_step: f64,
    steps: usize,
    t_end: f64,
}

fn norm_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

fn task_norm(task_diff: &TaskDifference, diff: &mut [f64], a: &[f64], b: &[f64]) -> f64 {
    task_diff(a, b, diff);
    diff.iter().map(|v| v * v).sum::<f64>().sqrt()
}

impl MetricsAcc {
    /// `changes`: (time, set point after the change) for every schedule entry, in order;
    /// `initial`: the set point at t = 0; m: task dimension; task deviations are measured
    /// with `task_diff` (the robot's task error).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        task_diff: TaskDifference,
        m: usize,
        initial: &[f64],
        changes: &[(f64, Vec<f64>)],
        duration: f64,
        settle_fraction: f64,
        settle_abs: f64,
        step: f64,
    ) -> Self {
        let mut diff = vec![0.0; m];
        let mut phases = Vec::new();
        let mut prev = initial.to_vec();
        let mut starts: Vec<(f64, Vec<f64>, PhaseKind, f64, f64)> =
            vec![(0.0, initial.to_vec(), PhaseKind::Initial, 0.0, 0.0)];
        for (t, sp) in changes {
            let dx = task_norm(&task_diff, &mut diff, &sp[..m], &prev[..m]);
            let dxi = norm_diff(&sp[m..], &prev[m..]);
            let kind = match (dx > SET_POINT_CHANGE_TOL, dxi > SET_POINT_CHANGE_TOL) {
                (true, false) => PhaseKind::TaskOnly,
                (false, true) => PhaseKind::SelfOnly,
                (true, true) => PhaseKind::Both,
                (false, false) => PhaseKind::None,
            };
            if *t <= 0.0 {
                // A change at t = 0 replaces the initial phase.
                starts[0] = (0.0, sp.clone(), kind, dx, dxi);
            } else {
                starts.push((*t, sp.clone(), kind, dx, dxi));
            }
            prev = sp.clone();
        }
        for (i, (t, sp, kind, dx, dxi)) in starts.iter().enumerate() {
            let end = starts.get(i + 1).map(|s| s.0).unwrap_or(duration);
            phases.push(PhaseAcc {
                m: PhaseMetrics {
                    start: *t,
                    end,
                    kind: *kind,
                    task_jump: *dx,
                    self_jump: *dxi,
                    peak_task_deviation: 0.0,
                    peak_self_deviation: 0.0,
                    settling_time: None,
                    joint_travel: 0.0,
                },
                target: sp.clone(),
                band_x: (settle_fraction * dx).max(settle_abs),
                band_xi: (settle_fraction * dxi).max(settle_abs),
                last_out: None,
                seen: false,
                q_first: vec![0.0; initial.len()],
            });
        }
        MetricsAcc {
            m,
            task_diff,
            diff,
            phases,
            current: 0,
            energy: None,
            cycle_period: None,
            cycle_q: Vec::new(),
            next_cycle: 0,
            half_step: 0.5 * step,
            steps: 0,
            t_end: 0.0,
        }
    }

    pub(crate) fn track_cycles(&mut self, period: f64) {
        self.cycle_period = Some(period);
    }

    pub(crate) fn track_energy(&mut self) {
        self.energy = Some(EnergyDrift {
            initial: f64::NAN,
            max_abs: 0.0,
            final_drift: 0.0,
            excessive: false,
        });
    }

    /// Records the exact state at time t: f_a(q) = [x; ξ], q, and the energy.
    pub(crate) fn record(&mut self, t: f64, xa: &[f64], q: &[f64], energy: f64) {
        self.t_end = t;
        while self.current + 1 < self.phases.len()
            && t >= self.phases[self.current + 1].m.start - self.half_step
        {
            self.current += 1;
        }
        let m = self.m;
        let p = &mut self.phases[self.current];
        if !p.seen {
            p.q_first.copy_from_slice(q);
        }
        p.seen = true;
        p.m.joint_travel = norm_diff(q, &p.q_first);
        let ex = task_norm(&self.task_diff, &mut self.diff, &xa[..m], &p.target[..m]);
        let exi = norm_diff(&xa[m..], &p.target[m..]);
        p.m.peak_task_deviation = p.m.peak_task_deviation.max(ex);
        p.m.peak_self_deviation = p.m.peak_self_deviation.max(exi);
        let out = match p.m.kind {
            PhaseKind::TaskOnly => ex > p.band_x,
            PhaseKind::SelfOnly => exi > p.band_xi,
            PhaseKind::Both | PhaseKind::Initial => ex > p.band_x || exi > p.band_xi,
            PhaseKind::None => false,
        };
        if out {
            p.last_out = Some(t);
        }
        if let Some(e) = self.energy.as_mut() {
            if e.initial.is_nan() {
                e.initial = energy;
            }
            let d = energy - e.initial;
            e.max_abs = e.max_abs.max(d.abs());
            e.final_drift = d;
            e.excessive = e.max_abs > MAX_PASSIVE_ENERGY_DRIFT * e.initial.abs().max(ENERGY_FLOOR);
        }
        if let Some(period) = self.cycle_period
            && t >= self.next_cycle as f64 * period - self.half_step
        {
            self.cycle_q.push(q.to_vec());
            self.next_cycle += 1;
        }
    }

    pub(crate) fn count_step(&mut self) {
        self.steps += 1;
    }

    /// The metrics so far (also after a failed run).
    pub(crate) fn finish(&self, step: f64, wall_time: f64) -> Metrics {
        let phases = self
            .phases
            .iter()
            .filter(|p| p.seen)
            .map(|p| {
                let mut m = p.m.clone();
                let changed =
                    !matches!(m.kind, PhaseKind::None) && (m.task_jump > 0.0 || m.self_jump > 0.0);
                let horizon = m.end.min(self.t_end);
                // A phase ends where the run ended if that is sooner (a --duration shorter
                // than the schedule, a failure): never beyond t_end.
                m.end = horizon;
                m.settling_time = match p.last_out {
                    _ if !changed => None,
                    None => Some(0.0),
                    Some(tl) if tl < horizon - 1.5 * step => Some(tl + step - m.start),
                    _ => None,
                };
                m
            })
            .collect();
        let cycles = self.cycle_period.map(|_| CycleMetrics {
            joint_distance: self
                .cycle_q
                .windows(2)
                .map(|w| norm_diff(&w[1], &w[0]))
                .collect(),
            distance_from_start: self
                .cycle_q
                .iter()
                .skip(1)
                .map(|q| norm_diff(q, &self.cycle_q[0]))
                .collect(),
        });
        Metrics {
            t_end: self.t_end,
            steps: self.steps,
            phases,
            energy_drift: self.energy.clone(),
            cycles,
            wall_time,
            domain: None,
            robot_limits: None,
        }
    }
}

impl Metrics {
    /// A plain-text table for the terminal.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:>8} {:>8}  {:<8} {:>9} {:>9} {:>13} {:>13} {:>9}",
            "start/s",
            "end/s",
            "change",
            "|dx_set|",
            "|dxi_set|",
            "max|x-x_d|",
            "max|xi-xi_d|",
            "settle/s"
        );
        for p in &self.phases {
            let kind = match p.kind {
                PhaseKind::Initial => "initial",
                PhaseKind::TaskOnly => "x",
                PhaseKind::SelfOnly => "xi",
                PhaseKind::Both => "x+xi",
                PhaseKind::None => "-",
            };
            let settle = p
                .settling_time
                .map(|v| format!("{v:.3}"))
                .unwrap_or_else(|| "-".into());
            let mark = |on: bool| if on { "*" } else { " " };
            let _ = writeln!(
                s,
                "{:>8.3} {:>8.3}  {:<8} {:>9.4} {:>9.4} {:>12.3e}{} {:>12.3e}{} {:>9}",
                p.start,
                p.end,
                kind,
                p.task_jump,
                p.self_jump,
                p.peak_task_deviation,
                mark(p.kind == PhaseKind::SelfOnly),
                p.peak_self_deviation,
                mark(p.kind == PhaseKind::TaskOnly),
                settle
            );
        }
        let _ = writeln!(
            s,
            "(* = coupling: deviation of the coordinates that were not commanded)"
        );
        if let Some(e) = &self.energy_drift {
            let _ = writeln!(
                s,
                "energy: E(0) = {} J, max |E - E(0)| = {} J, final drift {} J",
                or_na(e.initial, |v| format!("{v:.6}")),
                or_na(e.max_abs, |v| format!("{v:.3e}")),
                or_na(e.final_drift, |v| format!("{v:.3e}"))
            );
            if e.excessive {
                let _ = writeln!(
                    s,
                    "warning: the energy drifted by {:.1} % of E(0), beyond {} % (osmc_sim::metrics::MAX_PASSIVE_ENERGY_DRIFT): reduce the step",
                    100.0 * e.max_abs / e.initial.abs().max(ENERGY_FLOOR),
                    100.0 * MAX_PASSIVE_ENERGY_DRIFT
                );
            }
        }
        if let Some(d) = &self.domain
            && let (Some(t), Some(why)) = (d.first_exit, &d.first_reason)
        {
            let _ = writeln!(
                s,
                "warning: the state left the coordinates' domain at t = {t:.3} s ({why}); {:.3} s outside in all: the learned coordinates are not trustworthy there",
                d.time_outside
            );
        }
        if let Some(r) = &self.robot_limits {
            for line in r.lines() {
                let _ = writeln!(s, "{line}");
            }
        }
        if let Some(c) = &self.cycles {
            let list = |v: &[f64]| {
                v.iter()
                    .map(|d| format!("{d:.2e}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            let _ = writeln!(
                s,
                "cycle-to-cycle |q_k+1 - q_k| (rad): {}",
                list(&c.joint_distance)
            );
            let _ = writeln!(
                s,
                "drift from start |q_k - q_0| (rad): {}",
                list(&c.distance_from_start)
            );
        }
        let _ = writeln!(
            s,
            "{} steps to t = {:.3} s in {:.2} s wall ({:.1}x real time)",
            self.steps,
            self.t_end,
            self.wall_time,
            if self.wall_time > 0.0 {
                self.t_end / self.wall_time
            } else {
                f64::INFINITY
            }
        );
        s
    }
}

/// `fmt(v)`, or "n/a (not finite)" for NaN and ±inf (a run that failed before the quantity
/// could be computed).
fn or_na(v: f64, fmt: impl Fn(f64) -> String) -> String {
    if v.is_finite() {
        fmt(v)
    } else {
        "n/a (not finite)".to_string()
    }
}

#[cfg(test)]
mod na_tests {
    use super::or_na;

    #[test]
    fn non_finite_energies_print_as_not_available() {
        assert_eq!(or_na(f64::NAN, |v| format!("{v:.6}")), "n/a (not finite)");
        assert_eq!(or_na(0.5, |v| format!("{v:.1}")), "0.5");
    }
}
