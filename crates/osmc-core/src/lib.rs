//! # osmc-core
//!
//! The math of osmc: planar chain kinematics and rigid-body dynamics (thesis chapter 3,
//! appendix B), learned orthogonal self-motion coordinates ξ = φ(q) (chapters 4–5), and
//! the controllers that use them (chapters 4, 6, 7).
//!
//! Algorithms follow Pinocchio's Model/Data split: an immutable [`PlanarChain`] and a
//! preallocated [`Workspace`]; nothing allocates once the workspace exists.
//!
//! ```
//! use osmc_core::planar::{dynamics, kinematics};
//! use osmc_core::{PlanarChain, Task, Workspace};
//! let chain = PlanarChain::thesis(3)?;           // three links of 1/3 m, 1/3 kg each
//! let mut ws = Workspace::new(&chain);
//! let q = [0.3, -0.2, 0.5];
//! let [x, y, phi] = kinematics::forward_kinematics(&chain, &mut ws, &q)?;
//! assert!((phi - 0.6).abs() < 1e-12);
//! let m = dynamics::crba(&chain, &mut ws, &q)?;
//! assert_eq!(m.shape(), (3, 3));
//! # let _ = (x, y, Task::parse("xy")?);
//! # Ok::<(), osmc_core::OsmcError>(())
//! ```

#![warn(missing_docs)]

pub mod batch;
pub mod control;
pub mod coords;
pub mod error;
pub mod files;
pub mod integrability;
pub mod joint_numbers;
pub mod limits;
pub(crate) mod linalg;
pub mod planar;
pub mod robot;
pub mod robots;
pub mod sampling;
pub mod spatial;
pub mod task;
pub mod task_error;
mod urdf_checks;

/// The README's examples, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;

pub use error::{OsmcError, Result, fmt_num};
pub use integrability::{IntegrabilityReport, IntegrabilityWorkspace};
pub use linalg::singular;
pub use planar::chain::{Link, Placement, PlanarChain, Workspace};
pub use robot::{MAX_DOF, RobotModel, STANDARD_GRAVITY, TaskSpace};
pub use robots::{AnyRobot, RobotVisitor};
pub use task::{Task, TaskAxis};
