//! The one place where a Python chain object becomes a robot model: an `osmc.PlanarChain`
//! or `osmc.SpatialChain` as osmc-core's [`AnyRobot`], whose
//! [`visit`](AnyRobot::visit) runs the generic core code on the concrete model.

use crate::chain::PyPlanarChain;
use crate::errors::value_error;
use crate::spatial::PySpatialChain;
use osmc_core::AnyRobot;
use pyo3::prelude::*;

/// The robot model of `chain` (a copy: models are immutable and small), or a
/// `ValueError` naming the argument.
pub(crate) fn robot_of(chain: &Bound<'_, PyAny>) -> PyResult<AnyRobot> {
    if let Ok(c) = chain.cast::<PyPlanarChain>() {
        return Ok(c.get().chain.clone().into());
    }
    if let Ok(c) = chain.cast::<PySpatialChain>() {
        return Ok(c.get().chain.clone().into());
    }
    Err(value_error(format!(
        "chain: expected a PlanarChain or a SpatialChain, got {}",
        chain.get_type().name()?
    )))
}
