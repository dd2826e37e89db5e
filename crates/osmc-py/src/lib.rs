//! Python bindings of osmc (`osmc._osmc`, re-exported by the `osmc` package).
//!
//! This crate only converts: NumPy arrays in, osmc-core calls, NumPy arrays out. All math
//! lives in osmc-core. Batched calls release the GIL and run on rayon's pool.

#![warn(missing_docs)]

mod blocks;
mod chain;
mod control;
mod convert;
mod coords;
mod coords_check;
mod coupling;
mod diagnostics;
mod errors;
mod integrability;
mod prefilter;
mod robot;
mod robot_calls;
mod sim;
mod spatial;

use pyo3::prelude::*;

#[pymodule]
fn _osmc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<chain::PyPlanarChain>()?;
    m.add_class::<spatial::PySpatialChain>()?;
    m.add_class::<coords::PyCoordinates>()?;
    m.add_class::<control::PyAugmentedImpedance>()?;
    m.add_class::<control::PyFeedforward>()?;
    m.add_class::<prefilter::PyPrefilter>()?;
    m.add_class::<control::PyController>()?;
    m.add_function(wrap_pyfunction!(control::controllers, m)?)?;
    m.add_function(wrap_pyfunction!(control::controller_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(diagnostics::task_accelerations, m)?)?;
    m.add_function(wrap_pyfunction!(diagnostics::sigma_min, m)?)?;
    m.add_function(wrap_pyfunction!(diagnostics::nullspace_joint_impedance, m)?)?;
    m.add_class::<control::PyKinematic>()?;
    m.add_class::<control::PyTaskImpedance>()?;
    m.add_class::<control::PyNullspaceImpedance>()?;
    m.add_class::<control::PyPseudoInverseResolver>()?;
    m.add_class::<control::PyAugmentedResolver>()?;
    m.add_function(wrap_pyfunction!(integrability::integrability, m)?)?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(coupling::coupling_per_rad, m)?)?;
    m.add(
        "COUPLING_MIN_TRAVEL_RAD",
        osmc_sim::coupling::MIN_TRAVEL_RAD,
    )?;
    m.add_function(wrap_pyfunction!(sim::simulate_many, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // Whether this build checks its debug assertions (the `test` profile, which the test suite
    // installs to share its compiled dependencies): slower, so the benches refuse to time it.
    m.add("DEBUG_ASSERTIONS", cfg!(debug_assertions))?;
    m.add("LOG_FIELDS", osmc_sim::fields::FIELDS.to_vec())?;
    Ok(())
}
