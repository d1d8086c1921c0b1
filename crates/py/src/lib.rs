//! pyo3 bindings of m2acd, built by maturin as `m2acd._native`. No logic lives here: every
//! function converts arguments, calls a Rust crate and converts the result back.
use pyo3::prelude::*;

/// The native core of the `m2acd` Python package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
