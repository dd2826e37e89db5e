//! The parameters several controllers share (each controller lists the ones it reads).

use super::{Bounds, Default, Param, Shape};

/// ζ when none is given: the thesis's choice for its impedance experiments.
pub const DEFAULT_DAMPING_RATIO: f64 = 0.7;

/// K per controlled coordinate, task first (the augmented controllers, eq. 4.27–4.29).
pub const STIFFNESS: Param = Param {
    name: "stiffness",
    shape: Shape::Coordinates,
    unit: "N/m, N·m/rad; ξ: per its unit",
    default: Default::Required,
    bounds: Bounds::NON_NEGATIVE,
    doc: "stiffness K of the task and self-motion coordinates",
};

/// K per task coordinate (the task-space controllers).
pub const TASK_STIFFNESS: Param = Param {
    name: "stiffness",
    shape: Shape::Task,
    unit: "N/m, N·m/rad",
    default: Default::Required,
    bounds: Bounds::NON_NEGATIVE,
    doc: "task stiffness K",
};

/// ζ per controlled coordinate (the damping design of eq. 3.29).
pub const DAMPING_RATIO: Param = Param {
    name: "damping_ratio",
    shape: Shape::Coordinates,
    unit: "",
    default: Default::Number(DEFAULT_DAMPING_RATIO),
    bounds: Bounds::NON_NEGATIVE,
    doc: "damping ratio ζ of the damping design (eq. 3.29)",
};

/// ζ per task coordinate.
pub const TASK_DAMPING_RATIO: Param = Param {
    name: "damping_ratio",
    shape: Shape::Task,
    unit: "",
    default: Default::Number(DEFAULT_DAMPING_RATIO),
    bounds: Bounds::NON_NEGATIVE,
    doc: "task damping ratio ζ (eq. 3.29)",
};

/// σ_min below which an inverting controller refuses the step.
pub const SINGULAR_THRESHOLD: Param = Param {
    name: "singular_threshold",
    shape: Shape::Scalar,
    unit: "",
    default: Default::Number(crate::control::augmented_state::DEFAULT_SINGULAR_THRESHOLD),
    bounds: Bounds::POSITIVE,
    doc: "σ_min of the inverted Jacobian below which a step is refused (the chart's edge)",
};

/// The operational-space velocity compensation (docs/nullspace.md).
pub const COMPENSATE_VELOCITY: Param = Param {
    name: "compensate_velocity",
    shape: Shape::Flag,
    unit: "",
    default: Default::Flag(false),
    bounds: Bounds::ANY,
    doc: "add Jᵀμ, μ = M_x (J M⁻¹ C q̇ − J̇ q̇): the task dynamics do not see the self-motion's velocity terms",
};
