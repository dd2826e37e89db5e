//! The thesis's controllers (chapters 3.4, 4.3, 6, 7), one per file, each with an
//! immutable configuration, a preallocated workspace and an allocation-free step that
//! returns the command together with the quantities a log needs.
//!
//! * [`damping`] — damping design (3.29) with the in-place Jacobi eigensolver of
//!   [`crate::linalg::symmetric_eigen`].
//! * [`impedance`] — task impedance (3.31).
//! * [`augmented`] — augmented impedance on J_a = [J; N] (4.27–4.29) with the
//!   acceleration decomposition of eq. 6.5.
//! * [`feedforward`] — feed-forward + feedback (6.12 and the overall controller).
//! * [`prefilter`] — the second-order set-point prefilter (6.13).
//! * [`kinematic`] — the first-order kinematic controller (6.2) and its linearisation (6.3).
//! * [`nullspace`] — the state-of-the-art baseline (3.33) with the dynamically consistent
//!   projector.
//! * [`projected`] — projected OSMC: the augmented impedance with the ξ torque through the
//!   dynamically consistent projector (eq. 4.22, 7.5), for tasks of m ≥ 2.
//! * [`cartesian_impedance`], [`operational_space`] — the practitioners' 7-DoF controllers
//!   (franka_ros's Cartesian impedance example, robosuite's OSC), for comparison.
//! * [`params`] — the declared controller parameters and their checks, one
//!   [`ControllerSpec`] for every front end.
//! * [`resolve`](mod@resolve) — position-level resolvers for square tracing (7.3, 7.4) and numerical IK.
//!
//! Controllers that invert J, J_a or their masses refuse a (near-)singular matrix — the
//! edge of a coordinate chart — with `OsmcError::Singular { what, sigma_min, threshold }`
//! (threshold configurable, default [`DEFAULT_SINGULAR_THRESHOLD`]).
//!
//! Controllers keep their own copy of the chain model and own the coordinates; the step
//! takes the workspace and the measured state and returns a reference to an output struct
//! in the workspace (τ or q̇/Δq plus what a log needs). Gains of the augmented controllers
//! have n entries: the m task coordinates first, then the r self-motion coordinates.
//!
//! ```
//! use osmc_core::control::{AugmentedImpedance, AugmentedImpedanceConfig, Gains};
//! use osmc_core::coords::TwoLinkInverseMassPhi;
//! use osmc_core::{PlanarChain, Task};
//! let chain = PlanarChain::thesis(2)?;
//! let coords = TwoLinkInverseMassPhi::new(&chain)?; // exactly J M⁻¹ Nᵀ = 0 for "phi"
//! let gains = Gains::new(&[50.0, 20.0], &[0.7, 0.7])?; // (φ, ξ)
//! let ctl = AugmentedImpedance::new(&chain, coords, AugmentedImpedanceConfig::new(Task::parse("phi")?, gains))?;
//! let mut ws = ctl.workspace(); // allocates once
//! let out = ctl.torque(&mut ws, &[0.3, 0.8], &[0.1, -0.2], &[1.1], &[0.2])?; // allocation-free
//! assert_eq!(out.tau.len(), 2);
//! assert!(out.xdd_err[0].abs() < 1e-12); // η causes no task acceleration
//! # Ok::<(), osmc_core::OsmcError>(())
//! ```

pub mod augmented;
pub(crate) mod augmented_state;
pub mod cartesian_impedance;
pub mod chart_prefilter;
pub mod controller;
pub mod damping;
pub mod diagnostics;
pub mod feedforward;
pub mod gains;
pub mod impedance;
pub mod jacobian_transpose;
pub mod joint_limit_potential;
pub mod kinematic;
pub mod nullspace;
pub mod operational_space;
pub mod params;
pub mod passive;
pub mod prefilter;
pub mod projected;
pub mod registry;
pub mod resolve;
pub mod resolved_rate;
pub mod saturation;
pub(crate) mod task_dynamics;

pub use cartesian_impedance::CartesianImpedance;
pub use controller::{
    Command, Controller, Diagnostic, Setpoint, State, StepView, TaskAccelerations,
};
pub use diagnostics::{AccelerationDecomposition, augmented_sigma_min};
pub use operational_space::OperationalSpace;
pub use params::{
    ControllerSpec, DEFAULT_DAMPING_RATIO, Param, ParamError, Params, RawValue, Shape, resolve,
};
pub use projected::ProjectedOsmc;
pub use registry::{
    NeedsCoordinates, Projection, REGISTRY, Registration, build, build_resolved, registration,
};
pub use resolved_rate::DEFAULT_CORRECTION_GAIN;
pub use resolved_rate::ResolvedRate;

pub use crate::linalg::symmetric_eigen::{self, JACOBI_MAX_SWEEPS, SymmetricEigen};
pub use augmented::{
    AugmentedImpedance, AugmentedImpedanceConfig, AugmentedImpedanceOutput,
    AugmentedImpedanceStepper, AugmentedImpedanceWorkspace,
};
pub use augmented_state::DEFAULT_SINGULAR_THRESHOLD;
pub use chart_prefilter::ChartPrefilter;
pub use damping::{DampingDesign, DampingStructure, INVERSE_MASS_RELATIVE_FLOOR};
pub use feedforward::{
    FeedforwardConfig, FeedforwardController, FeedforwardOutput, FeedforwardStepper,
    FeedforwardVelocity, FeedforwardWorkspace,
};
pub use gains::{Gains, JointImpedance, Stiffness};
pub use impedance::{
    TaskImpedance, TaskImpedanceConfig, TaskImpedanceOutput, TaskImpedanceStepper,
    TaskImpedanceWorkspace,
};
pub use kinematic::{
    KinematicConfig, KinematicController, KinematicOutput, KinematicStepper, KinematicWorkspace,
};
pub use nullspace::{
    NullspaceImpedance, NullspaceImpedanceConfig, NullspaceImpedanceOutput,
    NullspaceImpedanceWorkspace, NullspaceStepper, joint_impedance_from_ratios,
};
pub use prefilter::{Prefilter, PrefilterState, THESIS_OMEGA0, THESIS_ZETA};
pub use resolve::{
    AugmentedResolver, AugmentedResolverConfig, AugmentedResolverWorkspace, IkConfig,
    PseudoInverseResolver, PseudoInverseWorkspace, ResolverOutput, solve_augmented_ik,
    solve_task_ik,
};
