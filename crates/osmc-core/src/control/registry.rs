//! The table that turns a [`ControllerSpec`] into a [`Controller`]. Scenario files
//! (osmc-sim) and Python (osmc-py) both build controllers here, so adding a controller is
//! its file (the law, a [`Controller`] implementation and a [`Registration`] with its
//! declared parameters) plus one line in [`REGISTRY`].

use crate::control::controller::{Command, Controller};
use crate::control::params::{Context, ControllerSpec, Param, ParamError, Params, resolve};
use crate::coords::Coordinates;
use crate::error::{OsmcError, Result};
use crate::robot::RobotModel;
use crate::task::Task;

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

/// Whether a controller needs self-motion coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NeedsCoordinates {
    /// It fails without them.
    Required,
    /// It does not use them (a front end may still log ξ).
    No,
}

/// Builds a controller for a robot model of type `R` from coordinates, the task and the
/// checked parameters.
pub type BuildFn<R> = fn(&R, Option<&Coordinates>, &Task, &Params) -> Result<Box<dyn Controller>>;

#[doc(hidden)]
#[macro_export]
macro_rules! define_build_fns {
    (() $($variant:ident $field:ident $ty:path),* $(,)?) => {
        /// A controller's constructor for every robot-model type the registry serves: one
        /// field per model of [`for_each_robot_model!`](crate::robots::for_each_robot_model),
        /// all filled from the controller's one generic `build::<R>` by the crate-private
        /// `build_fns!` macro. Adding a robot model adds nothing here.
        #[derive(Debug, Clone, Copy)]
        pub struct BuildFns {
            $(
                #[doc = concat!("For [`", stringify!($ty), "`].")]
                pub $field: BuildFn<$ty>,
            )*
        }

        $(
            impl RegistryRobot for $ty {
                fn constructor(fns: &BuildFns) -> BuildFn<Self> {
                    fns.$field
                }
            }
        )*
    };
}

crate::for_each_robot_model!(define_build_fns!());

/// A robot model the registry can build every controller for (implemented for every
/// model of [`for_each_robot_model!`](crate::robots::for_each_robot_model)).
pub trait RegistryRobot: RobotModel {
    /// This model's constructor out of a registration's [`BuildFns`].
    fn constructor(fns: &BuildFns) -> BuildFn<Self>;
}

#[doc(hidden)]
#[macro_export]
macro_rules! build_fns_of {
    (($build:ident) $($variant:ident $field:ident $ty:path),* $(,)?) => {
        $crate::control::registry::BuildFns {
            $( $field: $build::<$ty>, )*
        }
    };
}

/// [`BuildFns`] from a controller's generic `fn build<R: RobotModel>(…)`.
macro_rules! build_fns {
    ($build:ident) => {
        $crate::for_each_robot_model!(build_fns_of!($build))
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
    /// The parameters its law reads, declared once (docs/controllers.md is generated from
    /// them; scenario keys and Python keywords are checked against them).
    pub params: &'static [Param],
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

/// The names of [`REGISTRY`].
pub fn names() -> Vec<&'static str> {
    REGISTRY.iter().map(|r| r.name).collect()
}

/// The registration named `name`; `UnknownName` lists the known names.
pub fn registration(name: &str) -> Result<&'static Registration> {
    lookup(name).ok_or_else(|| OsmcError::UnknownName {
        what: "controller".into(),
        got: name.to_string(),
        known: names().join(", "),
    })
}

/// Builds the controller `name` for a robot model: checks the spec's parameters against the
/// declaration ([`resolve`]; the error names the parameter) and builds.
pub fn build<R: RegistryRobot>(
    name: &str,
    chain: &R,
    coords: Option<&Coordinates>,
    spec: &ControllerSpec,
) -> Result<Box<dyn Controller>> {
    let reg = registration(name)?;
    let params =
        resolve(reg, chain.dof(), spec, Context::default()).map_err(ParamError::into_error)?;
    build_resolved(reg, chain, coords, &spec.task, &params)
}

/// Builds from parameters already checked by [`resolve`] (a front end that resolves first
/// to name the culprit in its own terms).
pub fn build_resolved<R: RegistryRobot>(
    reg: &Registration,
    chain: &R,
    coords: Option<&Coordinates>,
    task: &Task,
    params: &Params,
) -> Result<Box<dyn Controller>> {
    if reg.coordinates == NeedsCoordinates::Required && coords.is_none() {
        return Err(OsmcError::Missing {
            what: format!("{} coordinates", reg.name),
            reason: "this controller needs self-motion coordinates (a model or analytic ones)"
                .into(),
        });
    }
    let mut controller = (R::constructor(&reg.build))(chain, coords, task, params)?;
    use crate::control::joint_limit_potential as jl;
    if reg.params.contains(&jl::JOINT_LIMIT_STIFFNESS)
        && let Some(potential) = jl::JointLimitPotential::from_params(chain, params)?
    {
        controller = Box::new(jl::WithJointLimits::new(
            controller, chain, task, potential,
        )?);
    }
    let saturate = reg.command == Command::Torque
        && reg.params.contains(&crate::control::saturation::SATURATE)
        && crate::control::saturation::saturation_enabled(chain, params)?;
    Ok(if saturate {
        Box::new(crate::control::saturation::Saturated::new(
            controller,
            chain.joint_limits().clone(),
        ))
    } else {
        controller
    })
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
    use crate::PlanarChain;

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
