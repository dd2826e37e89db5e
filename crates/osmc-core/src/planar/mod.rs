//! The planar serial chain of the thesis (chapter 3, appendix B): revolute joints about z,
//! links in the x–y plane, the tip pose (x, y, φ).
//!
//! * `chain.rs` — the immutable [`PlanarChain`] (links, [`Placement`]) and its [`Workspace`];
//! * `kinematics.rs` — f, J, J̇ (eq. 3.1–3.5); `dynamics/` — one algorithm per file (CRBA,
//!   Coriolis, gravity, RNEA, forward dynamics, energies);
//! * `urdf.rs` — a planar chain from a URDF; `model.rs` — its [`RobotModel`](crate::RobotModel)
//!   implementation; `analytic.rs` — the analytic coordinates that need its parameters and
//!   its weight-file record.

pub mod analytic;
pub mod chain;
pub mod dynamics;
pub mod kinematics;
mod model;
pub mod urdf;

pub use chain::{Link, Placement, PlanarChain, Workspace};
