//! numpy ↔ Rust conversion with validation. Every check names the argument and the expected
//! shape, and raises `ValueError` (never a panic, never a NaN passed on to the Rust crates).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use numpy::ndarray::{Array, IxDyn};
use numpy::{Element, IntoPyArray, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Largest `|RᵀR − I|` entry (and `|det R − 1|`) accepted for the rotation block of a pose.
pub(crate) const ROTATION_ORTHONORMAL_TOL: f64 = 1e-6;
/// Largest deviation from `[0, 0, 0, 1]` accepted in the bottom row of a pose.
pub(crate) const BOTTOM_ROW_TOL: f64 = 1e-9;

/// An owned, C-ordered copy of a numpy array: its shape and its elements.
#[derive(Debug, Clone)]
pub(crate) struct Owned<T> {
    /// numpy shape.
    pub(crate) shape: Vec<usize>,
    /// Elements in C (row-major) order.
    pub(crate) data: Vec<T>,
}

/// A `ValueError` whose message starts with the argument's name.
pub(crate) fn value_error(name: &str, msg: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{name}: {msg}"))
}

/// Formats a shape the numpy way, `(3,)`, `(N, 4, 4)`.
pub(crate) fn fmt_shape(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Converts any array-like of real numbers (numpy array, list, scalar; bool/int/uint/float
/// dtypes) to an owned array of `T` (`dtype` is numpy's name for `T`, e.g. `"float64"`).
/// Complex, object and string inputs are refused with a `ValueError` naming `name`.
pub(crate) fn to_owned<T: Element + Copy>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    dtype: &str,
) -> PyResult<Owned<T>> {
    // Fast path: already an array of T (any memory layout; `to_vec` handles contiguous ones).
    if let Ok(arr) = obj.cast::<PyArrayDyn<T>>() {
        if let Ok(data) = arr.to_vec() {
            return Ok(Owned {
                shape: arr.shape().to_vec(),
                data,
            });
        }
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
        value_error(
            name,
            format!("expected an array of real numbers, cannot convert it ({e})"),
        )
    })?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
        let dt = arr.getattr("dtype")?.str()?.to_string();
        return Err(value_error(
            name,
            format!("expected an array of real numbers, got dtype {dt}"),
        ));
    }
    // `asarray(order="C")`, not `ascontiguousarray`, which turns 0-d arrays into 1-d ones.
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("dtype", dtype)?;
    kwargs.set_item("order", "C")?;
    let arr = np.call_method("asarray", (arr,), Some(&kwargs))?;
    let arr = arr.cast_into::<PyArrayDyn<T>>().map_err(PyErr::from)?;
    let data = arr
        .to_vec()
        .map_err(|e| value_error(name, format!("cannot read the array ({e})")))?;
    Ok(Owned {
        shape: arr.shape().to_vec(),
        data,
    })
}

/// Checks `shape` against a pattern: `Some(d)` must equal `d`, `None` is free (e.g. `N`).
/// `expected` is the human-readable form used in the message, e.g. `"(N, 4, 4)"`.
pub(crate) fn check_shape(
    name: &str,
    shape: &[usize],
    pattern: &[Option<usize>],
    expected: &str,
) -> PyResult<()> {
    let ok = shape.len() == pattern.len()
        && shape
            .iter()
            .zip(pattern)
            .all(|(s, p)| p.is_none_or(|p| p == *s));
    if ok {
        Ok(())
    } else {
        Err(value_error(
            name,
            format!("expected shape {expected}, got {}", fmt_shape(shape)),
        ))
    }
}

/// Actions as float32: read as float64, refused if not finite, then clamped into float32's
/// range before the cast (the task clips every action to [-1, 1] anyway). A finite action
/// beyond float32 (`1e300`) is a large action, not numpy's "overflow in cast" warning and then
/// a "non-finite" error.
pub(crate) fn actions_f32(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Owned<f32>> {
    let a = to_owned::<f64>(obj, name, "float64")?;
    check_finite(name, &a.data)?;
    let m = f64::from(f32::MAX);
    Ok(Owned {
        shape: a.shape,
        data: a.data.iter().map(|v| v.clamp(-m, m) as f32).collect(),
    })
}

/// Refuses NaN and ±∞ (in `f64` or `f32` data), naming the first offending flat index.
pub(crate) fn check_finite<T: Copy + Into<f64>>(name: &str, data: &[T]) -> PyResult<()> {
    match data.iter().position(|v| !(*v).into().is_finite()) {
        None => Ok(()),
        Some(i) => Err(value_error(
            name,
            format!(
                "contains a non-finite value ({}) at flat index {i}",
                data[i].into()
            ),
        )),
    }
}

/// A finite `f64` vector of length `len` (shape `(len,)`).
pub(crate) fn vector_f64(obj: &Bound<'_, PyAny>, name: &str, len: usize) -> PyResult<Vec<f64>> {
    let a = to_owned::<f64>(obj, name, "float64")?;
    check_shape(name, &a.shape, &[Some(len)], &format!("({len},)"))?;
    check_finite(name, &a.data)?;
    Ok(a.data)
}

/// A finite `f64` matrix of shape `(N, cols)`, returned as `(N, row-major data)`.
pub(crate) fn rows_f64(
    obj: &Bound<'_, PyAny>,
    name: &str,
    cols: usize,
) -> PyResult<(usize, Vec<f64>)> {
    let a = to_owned::<f64>(obj, name, "float64")?;
    check_shape(name, &a.shape, &[None, Some(cols)], &format!("(N, {cols})"))?;
    check_finite(name, &a.data)?;
    Ok((a.shape[0], a.data))
}

/// A finite scalar `> 0` (or `≥ 0` with `allow_zero`), for tolerances and limits.
pub(crate) fn positive(name: &str, v: f64, allow_zero: bool) -> PyResult<f64> {
    if v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0)) {
        Ok(v)
    } else {
        let bound = if allow_zero { "≥ 0" } else { "> 0" };
        Err(value_error(
            name,
            format!("expected a finite number {bound}, got {v}"),
        ))
    }
}

/// A non-negative integer count (Python ints may be negative; `usize` extraction would raise
/// `OverflowError`, so counts are taken as `i64` and checked here).
pub(crate) fn count(name: &str, v: i64) -> PyResult<usize> {
    usize::try_from(v).map_err(|_| value_error(name, format!("expected an integer ≥ 0, got {v}")))
}

/// A homogeneous transform (row-major 4×4, `[R p; 0 0 0 1]`) → isometry. `R` must be a
/// rotation (`|RᵀR − I| ≤ 1e-6` entrywise, `det R > 0`) and the bottom row `[0, 0, 0, 1]`
/// (within 1e-9); `R` is then converted to a unit quaternion (nalgebra's
/// `UnitQuaternion::from_rotation_matrix`, Shepperd's method).
pub(crate) fn isometry_from_rows(name: &str, m: &[f64]) -> PyResult<Isometry3<f64>> {
    debug_assert_eq!(m.len(), 16);
    check_finite(name, m)?;
    let bottom = [m[12], m[13], m[14], m[15] - 1.0];
    if bottom.iter().any(|v| v.abs() > BOTTOM_ROW_TOL) {
        return Err(value_error(
            name,
            format!(
                "the bottom row of a homogeneous transform must be [0, 0, 0, 1], got [{}, {}, {}, {}]",
                m[12], m[13], m[14], m[15]
            ),
        ));
    }
    let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let dev = (r.transpose() * r - Matrix3::identity()).abs().max();
    let det = r.determinant();
    if dev > ROTATION_ORTHONORMAL_TOL || (det - 1.0).abs() > ROTATION_ORTHONORMAL_TOL {
        return Err(value_error(
            name,
            format!(
                "the upper-left 3×3 block must be a rotation matrix (|RᵀR − I| = {dev:.3e}, det = {det:.6})"
            ),
        ));
    }
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Isometry3::from_parts(
        Translation3::new(m[3], m[7], m[11]),
        rot,
    ))
}

/// One pose of shape `(4, 4)`.
pub(crate) fn pose(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Isometry3<f64>> {
    let a = to_owned::<f64>(obj, name, "float64")?;
    check_shape(name, &a.shape, &[Some(4), Some(4)], "(4, 4)")?;
    isometry_from_rows(name, &a.data)
}

/// A stack of poses of shape `(N, 4, 4)`.
pub(crate) fn poses(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Isometry3<f64>>> {
    let a = to_owned::<f64>(obj, name, "float64")?;
    check_shape(name, &a.shape, &[None, Some(4), Some(4)], "(N, 4, 4)")?;
    a.data
        .chunks_exact(16)
        .enumerate()
        .map(|(i, m)| isometry_from_rows(&format!("{name}[{i}]"), m))
        .collect()
}

/// Writes the row-major 4×4 homogeneous matrix of `t` into `out` (16 values).
pub(crate) fn isometry_rows_into(t: &Isometry3<f64>, out: &mut [f64]) {
    let h = t.to_homogeneous();
    for r in 0..4 {
        for c in 0..4 {
            out[4 * r + c] = h[(r, c)];
        }
    }
}

/// A fresh numpy array of the given shape from row-major data.
pub(crate) fn array<'py, T: Element>(
    py: Python<'py>,
    shape: &[usize],
    data: Vec<T>,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let a = Array::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| PyValueError::new_err(format!("internal shape error: {e}")))?;
    Ok(a.into_pyarray(py))
}

/// A fresh `(4, 4)` float64 array of `t`.
pub(crate) fn pose_array<'py>(
    py: Python<'py>,
    t: &Isometry3<f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut v = vec![0.0; 16];
    isometry_rows_into(t, &mut v);
    array(py, &[4, 4], v)
}

/// A fresh `(N, 4, 4)` float64 array of the poses.
pub(crate) fn poses_array<'py>(
    py: Python<'py>,
    ts: &[Isometry3<f64>],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut v = vec![0.0; 16 * ts.len()];
    for (t, out) in ts.iter().zip(v.chunks_exact_mut(16)) {
        isometry_rows_into(t, out);
    }
    array(py, &[ts.len(), 4, 4], v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use m2acd_kinematics::Robot;

    #[test]
    fn pose_rows_round_trip_matches_the_rust_fk_to_1e_12() {
        let robot = Robot::scr3();
        for k in 0..50 {
            let q: Vec<f64> = (0..7)
                .map(|i| ((k * 7 + i) as f64 * 0.37).sin() * 1.5)
                .collect();
            let t = robot.fk(&q).unwrap();
            let mut rows = [0.0; 16];
            isometry_rows_into(&t, &mut rows);
            let h = t.to_homogeneous();
            for r in 0..4 {
                for c in 0..4 {
                    assert_eq!(rows[4 * r + c], h[(r, c)]);
                }
            }
            let back = isometry_from_rows("target", &rows).unwrap();
            let d = (back.to_homogeneous() - h).abs().max();
            assert!(d < 1e-12, "round trip error {d}");
        }
    }

    #[test]
    fn shapes_format_like_numpy() {
        assert_eq!(fmt_shape(&[3]), "(3,)");
        assert_eq!(fmt_shape(&[]), "()");
        assert_eq!(fmt_shape(&[2, 4, 4]), "(2, 4, 4)");
    }

    #[test]
    fn rotation_and_bottom_row_are_checked() {
        let mut m = [0.0; 16];
        for i in 0..4 {
            m[5 * i] = 1.0;
        }
        assert!(isometry_from_rows("t", &m).is_ok());
        let mut scaled = m;
        scaled[0] = 2.0;
        let mut mirrored = m;
        mirrored[0] = -1.0;
        let mut bottom = m;
        bottom[12] = 0.5;
        let mut nan = m;
        nan[3] = f64::NAN;
        for bad in [scaled, mirrored, bottom, nan] {
            assert!(isometry_from_rows("t", &bad).is_err());
        }
    }
}
