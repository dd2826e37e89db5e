//! Rigid-body dynamics of the planar chain: M q̈ + C q̇ + g = τ (thesis eq. 3.16).
//! One algorithm per file; each has an independent second route in the tests.

pub mod coriolis;
pub mod crba;
pub mod energy;
pub mod forward;
pub mod gravity;
pub mod rnea;

pub use coriolis::coriolis_matrix;
pub use crba::crba;
pub use energy::{kinetic_energy, potential_energy};
pub use forward::forward_dynamics;
pub use gravity::gravity_torques;
pub use rnea::rnea;
