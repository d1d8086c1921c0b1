//! pyo3 bindings of m2acd, built by maturin as `m2acd._native`. No logic lives here: every
//! function converts and validates arguments, calls a Rust crate and converts the result back.
//!
//! - [`kinematics`]: `Robot`, `IkResult`, `IkBatchResult` (`m2acd-kinematics`).
//! - [`nurbs`]: `NurbsCurve`, `Resampled` and the `nurbs_*` functions (`m2acd-nurbs`).
//! - [`planner`]: `Policy`, `plan` (`m2acd-planner`).
//! - [`scene`]: `Scene`, `CollisionModel` (`m2acd-scene`).
//! - [`sim`]: `ReachTask`, `VecEnv`, `McapRecorder` and the task-config helpers (`m2acd-sim`).
//! - [`errors`]: `IkError` and the mapping of the crates' error enums to Python exceptions.
//! - [`convert`]: numpy ↔ Rust conversion and validation.
//!
//! The doc comments of the Python classes and functions are their Python docstrings, which
//! write units in brackets (`q [rad]`); rustdoc would read those as links.
#![allow(rustdoc::broken_intra_doc_links)]
use pyo3::prelude::*;

pub mod convert;
pub mod errors;
pub mod kinematics;
pub mod nurbs;
pub mod planner;
pub mod scene;
pub mod sim;

/// The native core of the `m2acd` Python package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<kinematics::PyRobot>()?;
    m.add_class::<kinematics::IkResult>()?;
    m.add_class::<kinematics::IkBatchResult>()?;
    nurbs::register(m)?;
    sim::register(m)?;
    scene::register(m)?;
    planner::register(m)?;
    m.add("IkError", py.get_type::<errors::IkError>())?;
    Ok(())
}
