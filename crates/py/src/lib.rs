//! pyo3 bindings of m2acd, built by maturin as `m2acd._native`. No logic lives here: every
//! function converts and validates arguments, calls a Rust crate and converts the result back.
//!
//! - [`kinematics`]: `Robot`, `IkResult`, `IkBatchResult` (`m2acd-kinematics`).
//! - [`errors`]: `IkError` and the mapping of the crates' error enums to Python exceptions.
//! - [`convert`]: numpy ↔ Rust conversion and validation.
use pyo3::prelude::*;

pub mod convert;
pub mod errors;
pub mod kinematics;

/// The native core of the `m2acd` Python package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<kinematics::PyRobot>()?;
    m.add_class::<kinematics::IkResult>()?;
    m.add_class::<kinematics::IkBatchResult>()?;
    m.add("IkError", py.get_type::<errors::IkError>())?;
    Ok(())
}
