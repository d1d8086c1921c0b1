//! Python exceptions and the mapping of the Rust crates' error enums onto them.
//!
//! - [`IkError`] (`m2acd.IkError`, a `ValueError`): inverse kinematics failed; carries the best
//!   attempt as `best` (an `IkResult`, or `None` for a path jump), `index` (the path point, or
//!   `None`) and `joint` (the jumping joint of a path jump, or `None`).
//! - Everything else that is bad input is a plain `ValueError`; unreadable files are `OSError`.

use m2acd_kinematics::{IkSolution, KinematicsError};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;

use crate::kinematics::IkResult;

pyo3::create_exception!(
    m2acd,
    IkError,
    PyValueError,
    "Inverse kinematics found no solution within tolerance (a ValueError).\n\n\
     Attributes: ``best`` -- the best attempt (an ``IkResult``; ``None`` when a path was refused \
     for a joint jump), ``index`` -- the failing path point (``None`` for a single target), \
     ``joint`` -- the joint that would jump (``None`` unless a path jump)."
);

/// Builds an `IkError` with its attributes set.
fn ik_error(
    py: Python<'_>,
    msg: String,
    best: Option<IkSolution>,
    index: Option<usize>,
    joint: Option<usize>,
) -> PyErr {
    let err = IkError::new_err(msg);
    let value = err.value(py);
    let best = match best {
        Some(b) => match Py::new(py, IkResult::from(b)) {
            Ok(obj) => obj.into_any(),
            Err(e) => return e,
        },
        None => py.None(),
    };
    for (key, v) in [
        ("best", best),
        ("index", index.into_py_any(py).unwrap_or_else(|_| py.None())),
        ("joint", joint.into_py_any(py).unwrap_or_else(|_| py.None())),
    ] {
        if let Err(e) = value.setattr(key, v) {
            return e;
        }
    }
    err
}

/// Maps a [`KinematicsError`] to the Python exception documented in the module docs.
pub(crate) fn kinematics_error(py: Python<'_>, e: KinematicsError) -> PyErr {
    let msg = e.to_string();
    match e {
        KinematicsError::Unreachable { best } => ik_error(py, msg, Some(best), None, None),
        KinematicsError::PathPointUnreachable { index, best } => {
            ik_error(py, msg, Some(best), Some(index), None)
        }
        KinematicsError::PathJump { index, joint, .. } => {
            ik_error(py, msg, None, Some(index), Some(joint))
        }
        KinematicsError::Io { .. } => PyOSError::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}
