//! A robot's joint limits: position, velocity, effort and effort rate, per joint, where the
//! description gives them (a URDF's `<limit lower upper velocity effort>`; the effort rate,
//! which URDF has no attribute for, from the robot's data sheet — Franka's arms:
//! [`FRANKA_TORQUE_RATE_LIMIT`]). What every front end needs of them lives here: saturating a
//! torque command to the effort limits without allocating ([`JointLimits::saturate_effort`]),
//! and naming every limit a state or a command crosses, with where and by how much
//! ([`JointLimits::visit_crossings`]).

use crate::error::{OsmcError, Result, fmt_num};

/// The torque-rate limit of every joint of the Franka Panda and FR3 (N·m/s), from Franka's
/// documented robot limits; libfranka's torque callback aborts a command that changes faster.
pub const FRANKA_TORQUE_RATE_LIMIT: f64 = 1000.0;

/// The effort-rate limit a robot's data sheet gives where its URDF (which has no attribute
/// for it) cannot: [`FRANKA_TORQUE_RATE_LIMIT`] for a robot named `panda…` or `fr3…` (the
/// URDF's `<robot name>`, any case), `None` otherwise.
pub fn data_sheet_effort_rate(robot_name: &str) -> Option<f64> {
    let name = robot_name.to_ascii_lowercase();
    (name.starts_with("panda") || name.starts_with("fr3")).then_some(FRANKA_TORQUE_RATE_LIMIT)
}

/// A limit's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LimitKind {
    /// q within [lower, upper] (rad or m).
    Position,
    /// |q̇| ≤ v_max (rad/s or m/s).
    Velocity,
    /// |τ| ≤ τ_max (N·m or N).
    Effort,
    /// |τ̇| ≤ τ̇_max (N·m/s or N/s).
    EffortRate,
}

impl LimitKind {
    /// Every kind, in the order reports list them.
    pub const ALL: [LimitKind; 4] = [
        LimitKind::Position,
        LimitKind::Velocity,
        LimitKind::Effort,
        LimitKind::EffortRate,
    ];

    /// `"position"`, `"velocity"`, `"effort"` or `"effort_rate"`.
    pub fn name(self) -> &'static str {
        match self {
            LimitKind::Position => "position",
            LimitKind::Velocity => "velocity",
            LimitKind::Effort => "effort",
            LimitKind::EffortRate => "effort_rate",
        }
    }

    /// The unit of a revolute joint's value.
    pub fn unit(self) -> &'static str {
        match self {
            LimitKind::Position => "rad",
            LimitKind::Velocity => "rad/s",
            LimitKind::Effort => "N·m",
            LimitKind::EffortRate => "N·m/s",
        }
    }
}

/// One limit crossed: which, at which joint (0-based), the value and the bound it passed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// The limit's kind.
    pub kind: LimitKind,
    /// The joint, 0-based.
    pub joint: usize,
    /// The value (q, q̇, τ or τ̇; signed).
    pub value: f64,
    /// The bound passed (the lower or upper position limit; ± the magnitude limit).
    pub bound: f64,
}

impl Crossing {
    /// How far beyond the bound the value is (> 0).
    pub fn excess(&self) -> f64 {
        (self.value - self.bound).abs()
    }
}

impl std::fmt::Display for Crossing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let u = self.kind.unit();
        write!(
            f,
            "joint {} {} {} {u} beyond its limit {} {u} by {} {u}",
            self.joint + 1,
            self.kind.name(),
            fmt_num(self.value),
            fmt_num(self.bound),
            fmt_num(self.excess())
        )
    }
}

/// The limits of every joint, each absent where the description gives none. A joint beyond
/// the stored lists (a model that declares none: [`JointLimits::NONE`]) has no limits.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointLimits {
    position: Vec<Option<(f64, f64)>>,
    velocity: Vec<Option<f64>>,
    effort: Vec<Option<f64>>,
    effort_rate: Vec<Option<f64>>,
}

/// A magnitude limit: finite and > 0 (URDF writes 0 for "not given").
fn check_magnitudes(what: &str, v: &[Option<f64>], n: usize) -> Result<()> {
    if v.len() != n {
        return Err(OsmcError::DimensionMismatch {
            what: format!("{what} limits"),
            expected: n.to_string(),
            got: v.len().to_string(),
        });
    }
    for (i, l) in v.iter().enumerate() {
        if let Some(l) = *l
            && !(l.is_finite() && l > 0.0)
        {
            return Err(OsmcError::InvalidParameter {
                what: format!("{what} limit of joint {}", i + 1),
                index: i,
                value: l,
                reason: "must be finite and > 0 (or absent)".into(),
            });
        }
    }
    Ok(())
}

impl JointLimits {
    /// No limits at all.
    pub const NONE: JointLimits = JointLimits {
        position: Vec::new(),
        velocity: Vec::new(),
        effort: Vec::new(),
        effort_rate: Vec::new(),
    };

    /// Position limits only (velocity, effort and effort rate absent).
    pub fn positions(position: Vec<Option<(f64, f64)>>) -> Self {
        let n = position.len();
        JointLimits {
            position,
            velocity: vec![None; n],
            effort: vec![None; n],
            effort_rate: vec![None; n],
        }
    }

    /// All four, checked: one entry per joint each, magnitudes finite and > 0, positions
    /// finite with lower ≤ upper. The error names the joint (1-based) and the kind.
    pub fn new(
        position: Vec<Option<(f64, f64)>>,
        velocity: Vec<Option<f64>>,
        effort: Vec<Option<f64>>,
        effort_rate: Vec<Option<f64>>,
    ) -> Result<Self> {
        let n = position.len();
        for (i, p) in position.iter().enumerate() {
            if let Some((lo, hi)) = *p
                && !(lo.is_finite() && hi.is_finite() && lo <= hi)
            {
                return Err(OsmcError::InvalidParameter {
                    what: format!("position limits of joint {}", i + 1),
                    index: i,
                    value: lo,
                    reason: format!("lower {lo} must be finite and <= upper {hi}"),
                });
            }
        }
        check_magnitudes("velocity", &velocity, n)?;
        check_magnitudes("effort", &effort, n)?;
        check_magnitudes("effort rate", &effort_rate, n)?;
        Ok(JointLimits {
            position,
            velocity,
            effort,
            effort_rate,
        })
    }

    /// The same position limits with these velocity, effort and effort-rate limits (one entry
    /// per joint each, checked as [`JointLimits::new`] checks them).
    pub fn with_rates(
        self,
        velocity: Vec<Option<f64>>,
        effort: Vec<Option<f64>>,
        effort_rate: Vec<Option<f64>>,
    ) -> Result<Self> {
        JointLimits::new(self.position, velocity, effort, effort_rate)
    }

    /// The same limits with the effort rate set on every joint that has none (a data
    /// sheet's figure the description lacks).
    pub fn with_default_effort_rate(mut self, rate: f64) -> Result<Self> {
        let n = self.position.len();
        let rates: Vec<Option<f64>> = self.effort_rate.iter().map(|r| r.or(Some(rate))).collect();
        check_magnitudes("effort rate", &rates, n)?;
        self.effort_rate = rates;
        Ok(self)
    }

    /// The position limits (lower, upper) of every joint.
    pub fn position_limits(&self) -> &[Option<(f64, f64)>] {
        &self.position
    }

    /// Joint `i`'s limit of `kind` as (lower, upper): the position range, or ±the
    /// magnitude; `None` where absent.
    pub fn range(&self, kind: LimitKind, i: usize) -> Option<(f64, f64)> {
        let magnitude = |v: &[Option<f64>]| v.get(i).copied().flatten().map(|l| (-l, l));
        match kind {
            LimitKind::Position => self.position.get(i).copied().flatten(),
            LimitKind::Velocity => magnitude(&self.velocity),
            LimitKind::Effort => magnitude(&self.effort),
            LimitKind::EffortRate => magnitude(&self.effort_rate),
        }
    }

    /// Joint `i`'s effort limit τ_max, where given.
    pub fn effort(&self, i: usize) -> Option<f64> {
        self.effort.get(i).copied().flatten()
    }

    /// Whether any joint has a limit of `kind`.
    pub fn has(&self, kind: LimitKind) -> bool {
        let n = self.position.len();
        (0..n).any(|i| self.range(kind, i).is_some())
    }

    /// Clamps every τᵢ to [−τ_max,ᵢ, τ_max,ᵢ] in place and returns how many joints it
    /// clamped. Allocation-free (a controller's step calls it).
    pub fn saturate_effort(&self, tau: &mut [f64]) -> usize {
        let mut clamped = 0;
        for (i, t) in tau.iter_mut().enumerate() {
            if let Some(l) = self.effort(i)
                && t.abs() > l
            {
                *t = t.clamp(-l, l);
                clamped += 1;
            }
        }
        clamped
    }

    /// Calls `visit` for every limit crossed by the joint positions `q`, velocities `qd`,
    /// efforts `tau` and effort rates `tau_rate` (each optional; a slice shorter than n
    /// checks its joints only). Allocation-free.
    pub fn visit_crossings(
        &self,
        values: [(LimitKind, Option<&[f64]>); 4],
        mut visit: impl FnMut(Crossing),
    ) {
        for (kind, v) in values {
            let Some(v) = v else { continue };
            for (joint, &value) in v.iter().enumerate() {
                let Some((lo, hi)) = self.range(kind, joint) else {
                    continue;
                };
                let bound = if value < lo {
                    lo
                } else if value > hi {
                    hi
                } else {
                    continue;
                };
                visit(Crossing {
                    kind,
                    joint,
                    value,
                    bound,
                });
            }
        }
    }

    /// One line per joint for `osmc inspect`: "joint 5: q in [-2.9, 2.9] rad, |qd| <= 2.61
    /// rad/s, |tau| <= 12 N·m, |tau rate| <= 1000 N·m/s".
    pub fn describe(&self, i: usize) -> String {
        let mut parts = Vec::new();
        if let Some((lo, hi)) = self.range(LimitKind::Position, i) {
            parts.push(format!("q in [{}, {}]", fmt_num(lo), fmt_num(hi)));
        }
        for (kind, sym) in [
            (LimitKind::Velocity, "|qd|"),
            (LimitKind::Effort, "|tau|"),
            (LimitKind::EffortRate, "|tau rate|"),
        ] {
            if let Some((_, hi)) = self.range(kind, i) {
                parts.push(format!("{sym} <= {} {}", fmt_num(hi), kind.unit()));
            }
        }
        if parts.is_empty() {
            "no limits".into()
        } else {
            parts.join(", ")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two() -> JointLimits {
        JointLimits::new(
            vec![Some((-1.0, 2.0)), None],
            vec![Some(2.0), Some(3.0)],
            vec![Some(10.0), None],
            vec![None, None],
        )
        .expect("limits")
        .with_default_effort_rate(1000.0)
        .expect("rate")
    }

    #[test]
    fn saturation_clamps_only_what_exceeds() {
        let l = two();
        let mut tau = [-14.0, 50.0];
        assert_eq!(l.saturate_effort(&mut tau), 1);
        assert_eq!(tau, [-10.0, 50.0]);
        let mut tau = [9.0, 1.0];
        assert_eq!(l.saturate_effort(&mut tau), 0);
        assert_eq!(tau, [9.0, 1.0]);
        let mut tau = [1e9, 1e9];
        assert_eq!(JointLimits::NONE.saturate_effort(&mut tau), 0);
    }

    #[test]
    fn crossings_name_the_joint_the_bound_and_the_excess() {
        let l = two();
        let mut seen = Vec::new();
        l.visit_crossings(
            [
                (LimitKind::Position, Some(&[2.5, 100.0])),
                (LimitKind::Velocity, Some(&[-2.5, 1.0])),
                (LimitKind::Effort, Some(&[3.0, 1e6])),
                (LimitKind::EffortRate, Some(&[0.0, -1500.0])),
            ],
            |c| seen.push(c),
        );
        assert_eq!(seen.len(), 3, "{seen:?}");
        assert_eq!(
            (seen[0].kind, seen[0].joint, seen[0].bound),
            (LimitKind::Position, 0, 2.0)
        );
        assert!((seen[0].excess() - 0.5).abs() < 1e-15);
        assert_eq!((seen[1].kind, seen[1].bound), (LimitKind::Velocity, -2.0));
        assert_eq!((seen[2].kind, seen[2].joint), (LimitKind::EffortRate, 1));
        let s = seen[2].to_string();
        assert!(
            s.contains("joint 2 effort_rate -1500") && s.contains("by 500"),
            "{s}"
        );
    }

    #[test]
    fn bad_limits_are_refused_naming_the_joint() {
        let e = JointLimits::new(vec![None], vec![Some(-1.0)], vec![None], vec![None])
            .expect_err("negative");
        assert!(e.to_string().contains("velocity limit of joint 1"), "{e}");
        let e = JointLimits::new(vec![Some((1.0, 0.0))], vec![None], vec![None], vec![None])
            .expect_err("inverted");
        assert!(e.to_string().contains("joint 1"), "{e}");
        let e = JointLimits::new(vec![None, None], vec![None], vec![None], vec![None])
            .expect_err("short");
        assert!(e.to_string().contains("velocity limits"), "{e}");
        assert!(two().describe(0).contains("|tau rate| <= 1000"));
        assert_eq!(
            two().describe(1),
            "|qd| <= 3 rad/s, |tau rate| <= 1000 N·m/s"
        );
    }
}
