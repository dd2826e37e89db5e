//! The typed controller spec and the table that turns it into a [`Controller`]. Scenario
//! files (osmc-sim) and the Python classes (osmc-py) both build controllers here, so adding
//! a controller is its file (the law, a [`Controller`] implementation and a
//! [`Registration`]) plus one line in [`REGISTRY`].

use crate::chain::PlanarChain;
use crate::control::augmented_state::DEFAULT_SINGULAR_THRESHOLD;
use crate::control::controller::{Command, Controller};
use crate::control::damping::DampingStructure;
use crate::control::feedforward::FeedforwardVelocity;
use crate::control::gains::JointImpedance;
use crate::coords::Coordinates;
use crate::error::{OsmcError, Result};
use crate::robot::RobotModel;
use crate::spatial::SpatialChain;
use crate::task::Task;

/// Default gain of the resolved-rate correction q̇ = J⁺(ẋ_d + k (x_d − f)) (1/s).
pub const DEFAULT_CORRECTION_GAIN: f64 = 10.0;

/// ζ when none is given: the thesis's choice for its impedance experiments.
pub const DEFAULT_DAMPING_RATIO: f64 = 0.7;

/// The joint impedance of the null-space baseline.
#[derive(Debug, Clone, PartialEq)]
pub enum JointGains {
    /// K₀, D₀ given per joint (n each).
    Impedance(JointImpedance),
    /// Designed from the ξ entries of [`ControllerSpec::stiffness`] and
    /// [`ControllerSpec::damping_ratio`] with M(q₀)
    /// ([`crate::control::nullspace::joint_impedance_from_ratios`]).
    RatiosAt {
        /// q₀ (n).
        q0: Vec<f64>,
    },
}

/// Whether a controller passes its self-motion torque through the dynamically consistent
/// null-space projector P = I − Jᵀ J^{M#ᵀ} (docs/nullspace.md).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Projection {
    /// On for tasks of m ≥ 2 coordinates (where exact orthogonal coordinates generically do
    /// not exist), off for m = 1.
    #[default]
    Auto,
    /// Always.
    On,
    /// Never.
    Off,
}

impl Projection {
    /// The scenario / Python spelling.
    pub fn name(self) -> &'static str {
        match self {
            Projection::Auto => "auto",
            Projection::On => "on",
            Projection::Off => "off",
        }
    }

    /// Parses [`Self::name`]; the error lists the accepted names.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "auto" => Ok(Projection::Auto),
            "on" => Ok(Projection::On),
            "off" => Ok(Projection::Off),
            other => Err(OsmcError::UnknownName {
                what: "projection".into(),
                got: other.into(),
                known: "auto (on for m >= 2), on, off".into(),
            }),
        }
    }

    /// Whether the projection applies to a task of `m` coordinates.
    pub fn enabled(self, m: usize) -> bool {
        match self {
            Projection::Auto => m >= 2,
            Projection::On => true,
            Projection::Off => false,
        }
    }
}

/// Everything a controller may be configured with. Each controller reads the fields its
/// law uses (its [`Registration::uses`]); the others keep their defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSpec {
    /// The task space (m coordinates).
    pub task: Task,
    /// K per controlled coordinate, task first (n for the augmented controllers, m for the
    /// task impedance, m + r for the null-space baseline with [`JointGains::RatiosAt`]).
    pub stiffness: Vec<f64>,
    /// ζ per controlled coordinate (same layout as `stiffness`).
    pub damping_ratio: Vec<f64>,
    /// σ_min below which an inverting controller refuses the step.
    pub singular_threshold: f64,
    /// k of the resolved-rate correction (1/s).
    pub correction_gain: f64,
    /// Gain of the augmented resolver's closed-loop Δξ = k (ξ_ref − φ(q)); 0 = open loop.
    pub xi_gain: f64,
    /// Null-space baseline: the joints (0-based) that the set points after the task part
    /// drive (default: the joint-subset coordinates' joints, else all joints).
    pub joints: Option<Vec<usize>>,
    /// Null-space baseline: the joint impedance.
    pub joint_gains: Option<JointGains>,
    /// Feed-forward: the velocity of the J̇_a and C terms.
    pub feedforward_velocity: FeedforwardVelocity,
    /// Augmented impedance: the mass its damping is designed on.
    pub damping: DampingStructure,
    /// Projected OSMC: whether the ξ torque goes through the projector.
    pub projection: Projection,
    /// Controllers with a task part: add the operational-space velocity compensation
    /// Jᵀ μ, μ = M_x (J M⁻¹ C q̇ − J̇ q̇), so that the task dynamics do not see the
    /// self-motion's velocity terms.
    pub compensate_velocity: bool,
}

impl ControllerSpec {
    /// A spec for `task` with no gains and the default thresholds.
    pub fn new(task: Task) -> Self {
        ControllerSpec {
            task,
            stiffness: Vec::new(),
            damping_ratio: Vec::new(),
            singular_threshold: DEFAULT_SINGULAR_THRESHOLD,
            correction_gain: DEFAULT_CORRECTION_GAIN,
            xi_gain: 0.0,
            joints: None,
            joint_gains: None,
            feedforward_velocity: FeedforwardVelocity::Measured,
            damping: DampingStructure::default(),
            projection: Projection::default(),
            compensate_velocity: false,
        }
    }
}

/// Which spec fields a controller reads (a front end asks for exactly these).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Uses {
    /// [`ControllerSpec::stiffness`].
    pub stiffness: bool,
    /// [`ControllerSpec::damping_ratio`].
    pub damping_ratio: bool,
    /// [`ControllerSpec::correction_gain`].
    pub correction_gain: bool,
}

/// How many gains a controller takes, for a front end that broadcasts a scalar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GainLayout {
    /// One per task coordinate (m).
    Task,
    /// One per joint or augmented coordinate (n = m + r).
    Joints,
}

/// Whether a controller needs self-motion coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NeedsCoordinates {
    /// It fails without them.
    Required,
    /// It does not use them (a front end may still log ξ).
    No,
}

/// Builds a controller for a robot model of type `R`, coordinates and spec.
pub type BuildFn<R> = fn(&R, Option<&Coordinates>, &ControllerSpec) -> Result<Box<dyn Controller>>;

/// A controller's constructor for every robot-model type the registry serves: one field
/// per [`RegistryRobot`] implementation, all filled from the controller's one generic
/// `build::<R>` by [`build_fns!`]. Adding a robot model adds a field here, a line in the
/// macro and its `RegistryRobot` implementation; no controller file changes.
#[derive(Debug, Clone, Copy)]
pub struct BuildFns {
    /// For [`PlanarChain`].
    pub planar: BuildFn<PlanarChain>,
    /// For [`SpatialChain`].
    pub spatial: BuildFn<SpatialChain>,
}

/// A robot model the registry can build every controller for.
pub trait RegistryRobot: RobotModel {
    /// This model's constructor out of a registration's [`BuildFns`].
    fn constructor(fns: &BuildFns) -> BuildFn<Self>;
}

impl RegistryRobot for PlanarChain {
    fn constructor(fns: &BuildFns) -> BuildFn<Self> {
        fns.planar
    }
}

impl RegistryRobot for SpatialChain {
    fn constructor(fns: &BuildFns) -> BuildFn<Self> {
        fns.spatial
    }
}

/// [`BuildFns`] from a controller's generic `fn build<R: RobotModel>(…)`.
macro_rules! build_fns {
    ($build:ident) => {
        $crate::control::registry::BuildFns {
            planar: $build::<$crate::chain::PlanarChain>,
            spatial: $build::<$crate::spatial::SpatialChain>,
        }
    };
}
pub(crate) use build_fns;

/// One row of [`REGISTRY`].
#[derive(Debug, Clone, Copy)]
pub struct Registration {
    /// The name in scenario files, logs and [`Controller::name`].
    pub name: &'static str,
    /// Other accepted names.
    pub aliases: &'static [&'static str],
    /// One line: what it is (thesis equation).
    pub summary: &'static str,
    /// Torque or velocity.
    pub command: Command,
    /// Coordinates needed?
    pub coordinates: NeedsCoordinates,
    /// True when it tracks a trajectory (uses ẋ_d and ẍ_d, e.g. from the prefilter).
    pub trajectory: bool,
    /// Spec fields it reads.
    pub uses: Uses,
    /// The named options it reads beyond the gains, as front ends spell them
    /// (`"damping_design"`, `"projection"`, `"compensate_velocity"`); a front end refuses
    /// an option the controller does not list.
    pub options: &'static [&'static str],
    /// How many stiffness / damping-ratio entries it takes.
    pub gains: GainLayout,
    /// The constructors, one per robot-model type.
    pub build: BuildFns,
}

/// Every controller, in the order listings show them.
pub const REGISTRY: &[Registration] = &[
    crate::control::passive::REGISTRATION,
    crate::control::kinematic::REGISTRATION,
    crate::control::impedance::REGISTRATION,
    crate::control::augmented::REGISTRATION,
    crate::control::feedforward::REGISTRATION,
    crate::control::nullspace::REGISTRATION,
    crate::control::resolved_rate::PSEUDOINVERSE_REGISTRATION,
    crate::control::resolved_rate::AUGMENTED_INVERSE_REGISTRATION,
    crate::control::jacobian_transpose::REGISTRATION,
    crate::control::projected::REGISTRATION,
    crate::control::cartesian_impedance::REGISTRATION,
    crate::control::operational_space::REGISTRATION,
];

/// The registration named `name` (or aliased so).
pub fn lookup(name: &str) -> Option<&'static Registration> {
    REGISTRY
        .iter()
        .find(|r| r.name == name || r.aliases.contains(&name))
}

/// Refuses `option` for a controller whose registration does not list it (a front end's
/// check before it sets the spec field).
pub fn check_option(reg: &Registration, option: &str) -> Result<()> {
    if reg.options.contains(&option) {
        return Ok(());
    }
    let takers: Vec<&str> = REGISTRY
        .iter()
        .filter(|r| r.options.contains(&option))
        .map(|r| r.name)
        .collect();
    Err(OsmcError::Missing {
        what: reg.name.to_string(),
        reason: format!(
            "does not take {option} (the controllers that do: {}; {} takes {})",
            takers.join(", "),
            reg.name,
            if reg.options.is_empty() {
                "no option".to_string()
            } else {
                reg.options.join(", ")
            }
        ),
    })
}

/// The names of [`REGISTRY`].
pub fn names() -> Vec<&'static str> {
    REGISTRY.iter().map(|r| r.name).collect()
}

/// Builds the controller `name` for a robot model; `UnknownName` lists the known names.
pub fn build<R: RegistryRobot>(
    name: &str,
    chain: &R,
    coords: Option<&Coordinates>,
    spec: &ControllerSpec,
) -> Result<Box<dyn Controller>> {
    let reg = lookup(name).ok_or_else(|| OsmcError::UnknownName {
        what: "controller".into(),
        got: name.to_string(),
        known: names().join(", "),
    })?;
    if reg.coordinates == NeedsCoordinates::Required && coords.is_none() {
        return Err(OsmcError::Missing {
            what: format!("{} coordinates", reg.name),
            reason: "this controller needs self-motion coordinates (a model or analytic ones)"
                .into(),
        });
    }
    (R::constructor(&reg.build))(chain, coords, spec)
}

/// The coordinates of a controller that requires them (checked by [`build`]).
pub(crate) fn required<'c>(coords: Option<&'c Coordinates>, name: &str) -> Result<&'c Coordinates> {
    coords.ok_or_else(|| OsmcError::Missing {
        what: format!("{name} coordinates"),
        reason: "this controller needs self-motion coordinates".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_found() {
        let mut all: Vec<&str> = REGISTRY
            .iter()
            .flat_map(|r| std::iter::once(r.name).chain(r.aliases.iter().copied()))
            .collect();
        let len = all.len();
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), len, "a name is registered twice");
        for r in REGISTRY {
            assert_eq!(lookup(r.name).map(|x| x.name), Some(r.name));
        }
        let chain = PlanarChain::thesis(3).expect("chain");
        let spec = ControllerSpec::new(Task::parse("xy").expect("task"));
        let e = build("nope", &chain, None, &spec).expect_err("unknown");
        assert!(e.to_string().contains("augmented_impedance"), "{e}");
        let e = build("augmented_impedance", &chain, None, &spec).expect_err("no coords");
        assert!(e.to_string().contains("coordinates"), "{e}");
    }
}
