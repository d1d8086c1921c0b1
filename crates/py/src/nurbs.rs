//! `m2acd._native.NurbsCurve`, `Resampled` and the `nurbs_*` functions: bindings of
//! `m2acd-nurbs` (wrapped with friendlier names by `m2acd/nurbs.py`).
//!
//! The Rust curve is generic over its dimension `D`; here `D = 1..=7` is chosen at run time
//! from the number of columns of the points (3 for tool paths in `base`, 7 for joint paths).

use m2acd_nurbs::{
    self as nurbs, ApproximationOptions, ApproximationTarget, InterpolationOptions,
    KeypointOptions, NurbsCurve, NurbsError, Parametrization, Sample, TimingLimits,
};
use nalgebra::SVector;
use numpy::PyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{
    array, check_finite, check_shape, count, positive, to_owned, value_error, Owned,
};

/// Largest curve dimension supported by the bindings.
pub const MAX_DIM: usize = 7;

/// A curve of any supported dimension.
#[derive(Debug, Clone)]
enum AnyCurve {
    D1(NurbsCurve<1>),
    D2(NurbsCurve<2>),
    D3(NurbsCurve<3>),
    D4(NurbsCurve<4>),
    D5(NurbsCurve<5>),
    D6(NurbsCurve<6>),
    D7(NurbsCurve<7>),
}

/// Runs `$body` with `$c` bound to the concrete `NurbsCurve<D>` (and `$D` the dimension).
macro_rules! with_curve {
    ($e:expr, $c:ident, $D:ident => $body:expr) => {
        match $e {
            AnyCurve::D1($c) => {
                const $D: usize = 1;
                $body
            }
            AnyCurve::D2($c) => {
                const $D: usize = 2;
                $body
            }
            AnyCurve::D3($c) => {
                const $D: usize = 3;
                $body
            }
            AnyCurve::D4($c) => {
                const $D: usize = 4;
                $body
            }
            AnyCurve::D5($c) => {
                const $D: usize = 5;
                $body
            }
            AnyCurve::D6($c) => {
                const $D: usize = 6;
                $body
            }
            AnyCurve::D7($c) => {
                const $D: usize = 7;
                $body
            }
        }
    };
}

/// Runs `$body` with the const `$D` set to the run-time dimension `$d` (1..=7).
macro_rules! with_dim {
    ($d:expr, $name:expr, $D:ident => $body:expr) => {
        match $d {
            1 => {
                const $D: usize = 1;
                $body
            }
            2 => {
                const $D: usize = 2;
                $body
            }
            3 => {
                const $D: usize = 3;
                $body
            }
            4 => {
                const $D: usize = 4;
                $body
            }
            5 => {
                const $D: usize = 5;
                $body
            }
            6 => {
                const $D: usize = 6;
                $body
            }
            7 => {
                const $D: usize = 7;
                $body
            }
            other => Err(value_error(
                $name,
                format!("expected 1 to {MAX_DIM} columns (the point dimension), got {other}"),
            )),
        }
    };
}

/// Wraps a concrete curve.
trait IntoAny {
    fn into_any(self) -> AnyCurve;
}
macro_rules! impl_into_any {
    ($($d:literal $v:ident),*) => {$(
        impl IntoAny for NurbsCurve<$d> {
            fn into_any(self) -> AnyCurve {
                AnyCurve::$v(self)
            }
        }
    )*};
}
impl_into_any!(1 D1, 2 D2, 3 D3, 4 D4, 5 D5, 6 D6, 7 D7);

/// A `NurbsError` as a `ValueError` prefixed with the function's name.
fn nurbs_error(what: &str, e: NurbsError) -> PyErr {
    PyValueError::new_err(format!("{what}: {e}"))
}

/// Points of shape `(N, D)`, finite, `1 ≤ D ≤ 7`.
fn point_rows(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Owned<f64>> {
    let a = to_owned::<f64>(obj, name, "float64")?;
    if a.shape.len() != 2 {
        return Err(value_error(
            name,
            format!(
                "expected shape (N, D) with D in 1..={MAX_DIM}, got {}",
                crate::convert::fmt_shape(&a.shape)
            ),
        ));
    }
    check_finite(name, &a.data)?;
    Ok(a)
}

/// Row-major `(N, D)` data → `SVector`s.
fn to_vectors<const D: usize>(data: &[f64]) -> Vec<SVector<f64, D>> {
    data.chunks_exact(D)
        .map(SVector::<f64, D>::from_column_slice)
        .collect()
}

/// `SVector`s → row-major data.
fn from_vectors<const D: usize>(v: &[SVector<f64, D>]) -> Vec<f64> {
    v.iter().flat_map(|p| p.iter().copied()).collect()
}

/// `"chord"`, `"centripetal"` or `"uniform"`.
fn parametrization(name: &str) -> PyResult<Parametrization> {
    match name {
        "chord" | "chord_length" => Ok(Parametrization::ChordLength),
        "centripetal" => Ok(Parametrization::Centripetal),
        "uniform" => Ok(Parametrization::Uniform),
        other => Err(value_error(
            "parametrization",
            format!("expected \"chord\", \"centripetal\" or \"uniform\", got {other:?}"),
        )),
    }
}

/// A clamped NURBS curve ``C(u) = Σ N_{i,p}(u) w_i P_i / Σ N_{i,p}(u) w_i`` (The NURBS Book,
/// Eq. 4.1) in D = 1..7 dimensions (3 for tool paths in ``base``, 7 for joint paths).
///
/// Build one with ``m2acd.nurbs.interpolate`` / ``approximate`` / ``smooth_keypoints``, or
/// directly: ``NurbsCurve(degree, knots, control_points (n, D), weights=None)``.
/// ``evaluate(u)`` and ``derivative(u, order)`` take a scalar (→ (D,)) or an array (M,)
/// (→ (M, D)); ``u`` must lie in ``domain``. ``resample(period_s, max_speed, max_accel)``
/// re-times the curve from rest to rest under speed and acceleration limits.
#[pyclass(module = "m2acd.nurbs", name = "NurbsCurve")]
pub struct PyCurve {
    inner: AnyCurve,
}

impl PyCurve {
    /// The parameters `u` as a flat list, with whether the input was a scalar; each must be
    /// finite and inside the domain.
    fn params(&self, u: &Bound<'_, PyAny>) -> PyResult<(bool, Vec<f64>)> {
        let a = to_owned::<f64>(u, "u", "float64")?;
        let scalar = a.shape.is_empty();
        if a.shape.len() > 1 {
            return Err(value_error(
                "u",
                format!(
                    "expected a scalar or shape (M,), got {}",
                    crate::convert::fmt_shape(&a.shape)
                ),
            ));
        }
        check_finite("u", &a.data)?;
        let (lo, hi) = with_curve!(&self.inner, c, _D => c.domain());
        if let Some(i) = a.data.iter().position(|v| *v < lo || *v > hi) {
            return Err(value_error(
                "u",
                format!(
                    "value {} at index {i} is outside the domain [{lo}, {hi}]",
                    a.data[i]
                ),
            ));
        }
        Ok((scalar, a.data))
    }

    fn dim(&self) -> usize {
        with_curve!(&self.inner, _c, D => D)
    }

    /// `(D,)` for a scalar input, `(M, D)` otherwise.
    fn out<'py>(
        &self,
        py: Python<'py>,
        scalar: bool,
        m: usize,
        data: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let d = self.dim();
        if scalar {
            array(py, &[d], data)
        } else {
            array(py, &[m, d], data)
        }
    }
}

#[pymethods]
impl PyCurve {
    /// Builds and validates a curve: ``1 ≤ degree ≤ 9``, ``knots`` (n + p + 2,) clamped and
    /// non-decreasing, ``control_points`` (n + 1, D), ``weights`` (n + 1,) > 0 (default all 1).
    #[new]
    #[pyo3(signature = (degree, knots, control_points, weights=None))]
    fn new(
        degree: i64,
        knots: &Bound<'_, PyAny>,
        control_points: &Bound<'_, PyAny>,
        weights: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let degree = count("degree", degree)?;
        let k = to_owned::<f64>(knots, "knots", "float64")?;
        check_shape("knots", &k.shape, &[None], "(n + p + 2,)")?;
        check_finite("knots", &k.data)?;
        let p = point_rows(control_points, "control_points")?;
        let n = p.shape[0];
        let w = match weights {
            Some(w) if !w.is_none() => {
                let w = to_owned::<f64>(w, "weights", "float64")?;
                check_shape("weights", &w.shape, &[Some(n)], &format!("({n},)"))?;
                check_finite("weights", &w.data)?;
                w.data
            }
            _ => vec![1.0; n],
        };
        with_dim!(p.shape[1], "control_points", D => {
            NurbsCurve::<D>::new(degree, k.data, to_vectors::<D>(&p.data), w)
                .map(|c| Self { inner: c.into_any() })
                .map_err(|e| nurbs_error("NurbsCurve", e))
        })
    }

    /// Degree ``p``.
    #[getter]
    fn degree(&self) -> usize {
        with_curve!(&self.inner, c, _D => c.degree())
    }

    /// Dimension ``D`` of the points.
    #[getter(dim)]
    fn py_dim(&self) -> usize {
        self.dim()
    }

    /// Knot vector ``U`` (n + p + 2,).
    #[getter]
    fn knots<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let k = with_curve!(&self.inner, c, _D => c.knots().to_vec());
        array(py, &[k.len()], k)
    }

    /// Control points ``P_i`` (n + 1, D).
    #[getter]
    fn control_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (n, data) = with_curve!(&self.inner, c, _D => (c.control_points().len(), from_vectors(c.control_points())));
        array(py, &[n, self.dim()], data)
    }

    /// Weights ``w_i`` (n + 1,).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let w = with_curve!(&self.inner, c, _D => c.weights().to_vec());
        array(py, &[w.len()], w)
    }

    /// Parameter domain ``(u_p, u_{n+1})``, usually ``(0.0, 1.0)``.
    #[getter]
    fn domain(&self) -> (f64, f64) {
        with_curve!(&self.inner, c, _D => c.domain())
    }

    /// Sets weight ``w_i`` (the paper's fine-tuning by the weight factor): raising it pulls the
    /// curve towards ``P_i`` on ``[u_i, u_{i+p+1})`` only (local support, NURBS Book §4.3).
    fn set_weight(&mut self, i: i64, w: f64) -> PyResult<()> {
        let i = count("i", i)?;
        with_curve!(&mut self.inner, c, _D => c.set_weight(i, w))
            .map_err(|e| nurbs_error("set_weight", e))
    }

    /// The point ``C(u)`` (NURBS Book A4.1): (D,) for a scalar ``u``, (M, D) for ``u`` (M,).
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (scalar, us) = self.params(u)?;
        let data = with_curve!(&self.inner, c, _D => {
            let mut pts = Vec::with_capacity(us.len());
            c.points_into(&us, &mut pts);
            from_vectors(&pts)
        });
        self.out(py, scalar, us.len(), data)
    }

    /// The derivative ``d^k C / du^k`` of order ``k`` = ``order`` (0..=3; NURBS Book A4.2,
    /// Eq. 4.8; right-hand limit at interior knots): (D,) or (M, D) like ``evaluate``.
    #[pyo3(signature = (u, order=1))]
    fn derivative<'py>(
        &self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        order: i64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let order = count("order", order)?;
        if order > 3 {
            return Err(value_error("order", format!("expected 0..=3, got {order}")));
        }
        let (scalar, us) = self.params(u)?;
        let data = with_curve!(&self.inner, c, _D => {
            let mut out = Vec::with_capacity(us.len() * self.dim());
            for &v in &us {
                let d = c.derivatives(v, order).map_err(|e| nurbs_error("derivative", e))?;
                out.extend(d.values[order].iter().copied());
            }
            out
        });
        self.out(py, scalar, us.len(), data)
    }

    /// Curvature ``κ(u) = sqrt(|C'|²|C''|² − (C'·C'')²) / |C'|³`` [1/L] at a scalar ``u``.
    fn curvature(&self, u: f64) -> PyResult<f64> {
        let (lo, hi) = self.domain();
        if !(u.is_finite() && (lo..=hi).contains(&u)) {
            return Err(value_error(
                "u",
                format!("expected a finite value in [{lo}, {hi}], got {u}"),
            ));
        }
        Ok(with_curve!(&self.inner, c, _D => nurbs::metrics::curvature(c, u)))
    }

    /// G0 (paper Eq. 29): the largest gap between consecutive polynomial segments at the
    /// interior knots [L] (rounding-level for a B-spline).
    fn g0_max_gap(&self) -> f64 {
        with_curve!(&self.inner, c, _D => nurbs::metrics::g0_max_gap(c))
    }

    /// ``count ≥ 2`` points evenly spaced in arc length, (count, D).
    fn sample_by_arc_length<'py>(
        &self,
        py: Python<'py>,
        count: i64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = crate::convert::count("count", count)?;
        if n < 2 {
            return Err(value_error("count", format!("expected ≥ 2, got {n}")));
        }
        let data = with_curve!(&self.inner, c, _D => from_vectors(&nurbs::metrics::sample_by_arc_length(c, n)));
        array(py, &[n, self.dim()], data)
    }

    /// Re-times the curve from rest to rest, sampled every ``period_s`` [s] with path speed ≤
    /// ``max_speed`` [L/s] and acceleration ≤ ``max_accel`` [L/s²] (trapezoidal profile on the
    /// arc-length grid, curvature-limited). Returns a ``Resampled``.
    #[pyo3(signature = (period_s=0.016, max_speed=0.25, max_accel=1.0))]
    fn resample(&self, period_s: f64, max_speed: f64, max_accel: f64) -> PyResult<Resampled> {
        let limits = TimingLimits {
            period_s: positive("period_s", period_s, false)?,
            max_speed: positive("max_speed", max_speed, false)?,
            max_accel: positive("max_accel", max_accel, false)?,
        };
        with_curve!(&self.inner, c, D => {
            let s: Vec<Sample<D>> = nurbs::resample(c, &limits).map_err(|e| nurbs_error("resample", e))?;
            Ok(Resampled::from_samples(&s))
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "NurbsCurve(dim={}, degree={}, control_points={})",
            self.dim(),
            self.degree(),
            with_curve!(&self.inner, c, _D => c.control_points().len())
        )
    }
}

/// A re-timed curve (``NurbsCurve.resample``): ``time_s`` (M,) [s], ``u`` (M,), ``position``
/// (M, D) [L], ``velocity`` (M, D) [L/s], ``acceleration`` (M, D) [L/s²] and ``max_jerk``
/// [L/s³], the largest ``|Δa/Δt|``.
#[pyclass(module = "m2acd.nurbs", frozen, name = "Resampled")]
pub struct Resampled {
    dim: usize,
    time_s: Vec<f64>,
    u: Vec<f64>,
    position: Vec<f64>,
    velocity: Vec<f64>,
    acceleration: Vec<f64>,
    max_jerk: f64,
}

impl Resampled {
    fn from_samples<const D: usize>(s: &[Sample<D>]) -> Self {
        Self {
            dim: D,
            time_s: s.iter().map(|x| x.time_s).collect(),
            u: s.iter().map(|x| x.u).collect(),
            position: s.iter().flat_map(|x| x.position.iter().copied()).collect(),
            velocity: s.iter().flat_map(|x| x.velocity.iter().copied()).collect(),
            acceleration: s
                .iter()
                .flat_map(|x| x.acceleration.iter().copied())
                .collect(),
            max_jerk: nurbs::metrics::max_jerk(s),
        }
    }
}

#[pymethods]
impl Resampled {
    /// Sample times since the start, s, (M,).
    #[getter]
    fn time_s<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, &[self.time_s.len()], self.time_s.clone())
    }
    /// Curve parameters of the samples, (M,).
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, &[self.u.len()], self.u.clone())
    }
    /// Positions ``C(u(t))``, (M, D).
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, &[self.time_s.len(), self.dim], self.position.clone())
    }
    /// Velocities ``dC/dt``, (M, D).
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, &[self.time_s.len(), self.dim], self.velocity.clone())
    }
    /// Accelerations ``d²C/dt²``, (M, D).
    #[getter]
    fn acceleration<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(
            py,
            &[self.time_s.len(), self.dim],
            self.acceleration.clone(),
        )
    }
    /// Largest ``|Δa/Δt|`` between samples, L/s³.
    #[getter]
    fn max_jerk(&self) -> f64 {
        self.max_jerk
    }
    fn __len__(&self) -> usize {
        self.time_s.len()
    }
    fn __repr__(&self) -> String {
        let t = self.time_s.last().copied().unwrap_or(0.0);
        format!(
            "Resampled(samples={}, duration_s={t:.4})",
            self.time_s.len()
        )
    }
}

/// Global interpolation (NURBS Book §9.2.1–9.2.2; paper Eq. 23–26): a clamped B-spline through
/// every distinct point of ``points`` (N, D). ``end_tangents``: optional (2, D) tangent
/// directions at the ends.
#[pyfunction]
#[pyo3(signature = (points, degree=3, parametrization="chord", end_tangents=None))]
pub fn nurbs_interpolate(
    points: &Bound<'_, PyAny>,
    degree: i64,
    parametrization: &str,
    end_tangents: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyCurve> {
    let degree = count("degree", degree)?;
    let par = self::parametrization(parametrization)?;
    let p = point_rows(points, "points")?;
    let d = p.shape[1];
    let tangents = match end_tangents {
        Some(t) if !t.is_none() => {
            let t = to_owned::<f64>(t, "end_tangents", "float64")?;
            check_shape(
                "end_tangents",
                &t.shape,
                &[Some(2), Some(d)],
                &format!("(2, {d})"),
            )?;
            check_finite("end_tangents", &t.data)?;
            Some(t.data)
        }
        _ => None,
    };
    with_dim!(d, "points", D => {
        let opts = InterpolationOptions::<D> {
            degree,
            parametrization: par,
            end_tangents: tangents.as_ref().map(|t| {
                (SVector::<f64, D>::from_column_slice(&t[..D]), SVector::<f64, D>::from_column_slice(&t[D..]))
            }),
        };
        nurbs::interpolate(&to_vectors::<D>(&p.data), &opts)
            .map(|c| PyCurve { inner: c.into_any() })
            .map_err(|e| nurbs_error("interpolate", e))
    })
}

/// Least-squares approximation with pinned ends (NURBS Book §9.4.1) of ``points`` (N, D):
/// exactly ``control_points`` control points if given, else the fewest whose max error is
/// ≤ ``tolerance`` [L] if given, else (the default) the fewest whose RMS residual is at most the
/// noise level estimated from the data (``floor`` ≥ 0 [L] the least it aims for);
/// ``smoothing`` ≥ 0 is the bending penalty weight λ. Returns
/// ``(curve, report)`` with report keys ``max_error``, ``rms_error``, ``params``,
/// ``fits_tried``.
#[pyfunction]
#[pyo3(signature = (points, degree=3, control_points=None, tolerance=None, parametrization="chord", smoothing=0.0, floor=1e-4))]
#[allow(clippy::too_many_arguments)]
pub fn nurbs_approximate<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    degree: i64,
    control_points: Option<i64>,
    tolerance: Option<f64>,
    parametrization: &str,
    smoothing: f64,
    floor: f64,
) -> PyResult<(PyCurve, Bound<'py, PyDict>)> {
    let degree = count("degree", degree)?;
    let target = match (control_points, tolerance) {
        (Some(n), _) => ApproximationTarget::ControlPoints(count("control_points", n)?),
        (None, Some(t)) => ApproximationTarget::Tolerance(positive("tolerance", t, false)?),
        (None, None) => ApproximationTarget::NoiseLevel {
            floor: positive("floor", floor, true)?,
        },
    };
    let opts = ApproximationOptions {
        degree,
        target,
        parametrization: self::parametrization(parametrization)?,
        smoothing: positive("smoothing", smoothing, true)?,
    };
    let p = point_rows(points, "points")?;
    with_dim!(p.shape[1], "points", D => {
        let r = nurbs::approximate_with_report(&to_vectors::<D>(&p.data), &opts)
            .map_err(|e| nurbs_error("approximate", e))?;
        let report = PyDict::new(py);
        report.set_item("max_error", r.max_error)?;
        report.set_item("rms_error", r.rms_error)?;
        report.set_item("params", array(py, &[r.params.len()], r.params.clone())?)?;
        report.set_item("fits_tried", r.fits_tried)?;
        Ok((PyCurve { inner: r.curve.into_any() }, report))
    })
}

/// Indices (strictly increasing, first and last included) of ``k`` ≥ 2 critical points of
/// ``points`` (N, D), by the measure ``M_i = (1 − τ) s_i/s_n + τ θ_i/θ_n`` (τ =
/// ``turning_share``, θ the windowed turning over ``turning_window`` points).
#[pyfunction]
#[pyo3(signature = (points, k, turning_share=0.3, turning_window=2))]
pub fn nurbs_keypoints<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    k: i64,
    turning_share: f64,
    turning_window: i64,
) -> PyResult<Bound<'py, PyArrayDyn<i64>>> {
    let k = count("k", k)?;
    let opts = KeypointOptions {
        turning_share,
        turning_window: count("turning_window", turning_window)?,
    };
    let p = point_rows(points, "points")?;
    let idx = with_dim!(p.shape[1], "points", D => {
        nurbs::keypoints_with(&to_vectors::<D>(&p.data), k, &opts).map_err(|e| nurbs_error("keypoints", e))
    })?;
    array(
        py,
        &[idx.len()],
        idx.into_iter().map(|i| i as i64).collect(),
    )
}

/// The paper's smoothing: ``k`` key points of ``points`` (N, D) (the paper uses 11),
/// interpolated (Eq. 23–28).
#[pyfunction]
#[pyo3(signature = (points, k=11, degree=3, parametrization="chord"))]
pub fn nurbs_smooth_keypoints(
    points: &Bound<'_, PyAny>,
    k: i64,
    degree: i64,
    parametrization: &str,
) -> PyResult<PyCurve> {
    let k = count("k", k)?;
    let degree = count("degree", degree)?;
    let par = self::parametrization(parametrization)?;
    let p = point_rows(points, "points")?;
    with_dim!(p.shape[1], "points", D => {
        let opts = InterpolationOptions::<D> { degree, parametrization: par, end_tangents: None };
        nurbs::smooth_keypoints(&to_vectors::<D>(&p.data), k, &opts)
            .map(|c| PyCurve { inner: c.into_any() })
            .map_err(|e| nurbs_error("smooth_keypoints", e))
    })
}

/// A polyline metric by name: ``"g1_variation"`` (paper Eq. 30, dimensionless),
/// ``"max_turning_angle_rad"``, ``"total_turning_rad"``, ``"spatial_jerk_rms"`` [1/L²].
#[pyfunction]
pub fn nurbs_polyline_metric(samples: &Bound<'_, PyAny>, metric: &str) -> PyResult<f64> {
    let p = point_rows(samples, "samples")?;
    with_dim!(p.shape[1], "samples", D => {
        let s = to_vectors::<D>(&p.data);
        match metric {
            "g1_variation" => Ok(nurbs::metrics::g1_variation(&s)),
            "max_turning_angle_rad" => Ok(nurbs::metrics::max_turning_angle_rad(&s)),
            "total_turning_rad" => Ok(nurbs::metrics::total_turning_rad(&s)),
            "spatial_jerk_rms" => Ok(nurbs::metrics::spatial_jerk_rms(&s)),
            other => Err(value_error("metric", format!("unknown metric {other:?}"))),
        }
    })
}

/// Turning angles ``θ_i = ∠(c_i − c_{i−1}, c_{i+1} − c_i)`` [rad] of ``samples`` (N, D).
#[pyfunction]
pub fn nurbs_turning_angles<'py>(
    py: Python<'py>,
    samples: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let p = point_rows(samples, "samples")?;
    let v = with_dim!(p.shape[1], "samples", D => Ok::<_, PyErr>(nurbs::metrics::turning_angles(&to_vectors::<D>(&p.data))))?;
    array(py, &[v.len()], v)
}

/// The paper's smoothness comparison of a raw polyline ``raw`` (N, D) with ``curve`` (same D):
/// a dict with the fields of ``SmoothnessReport`` (``g1_raw``, ``g1_smoothed``,
/// ``g1_improvement_percent`` (None for a straight line), ``g0_max_gap``, turning, curvature,
/// jerk, ``max_deviation``).
#[pyfunction]
pub fn nurbs_compare_smoothness<'py>(
    py: Python<'py>,
    raw: &Bound<'py, PyAny>,
    curve: &PyCurve,
) -> PyResult<Bound<'py, PyDict>> {
    let p = point_rows(raw, "raw")?;
    let d = p.shape[1];
    if d != curve.dim() {
        return Err(value_error(
            "raw",
            format!(
                "expected shape (N, {}) to match the curve, got (N, {d})",
                curve.dim()
            ),
        ));
    }
    let r =
        with_curve!(&curve.inner, c, D => nurbs::compare_smoothness(&to_vectors::<D>(&p.data), c));
    let out = PyDict::new(py);
    out.set_item("samples", r.samples)?;
    out.set_item("g0_max_gap", r.g0_max_gap)?;
    out.set_item("g1_raw", r.g1_raw)?;
    out.set_item("g1_smoothed", r.g1_smoothed)?;
    out.set_item("g1_improvement_percent", r.g1_improvement_percent)?;
    out.set_item("max_turning_raw_rad", r.max_turning_raw_rad)?;
    out.set_item("max_turning_smoothed_rad", r.max_turning_smoothed_rad)?;
    out.set_item("total_turning_raw_rad", r.total_turning_raw_rad)?;
    out.set_item("total_turning_smoothed_rad", r.total_turning_smoothed_rad)?;
    out.set_item("max_curvature_smoothed", r.max_curvature_smoothed)?;
    out.set_item("jerk_raw", r.jerk_raw)?;
    out.set_item("jerk_smoothed", r.jerk_smoothed)?;
    out.set_item("max_deviation", r.max_deviation)?;
    Ok(out)
}

/// Registers the NURBS classes and functions on the native module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCurve>()?;
    m.add_class::<Resampled>()?;
    m.add_function(wrap_pyfunction!(nurbs_interpolate, m)?)?;
    m.add_function(wrap_pyfunction!(nurbs_approximate, m)?)?;
    m.add_function(wrap_pyfunction!(nurbs_keypoints, m)?)?;
    m.add_function(wrap_pyfunction!(nurbs_smooth_keypoints, m)?)?;
    m.add_function(wrap_pyfunction!(nurbs_polyline_metric, m)?)?;
    m.add_function(wrap_pyfunction!(nurbs_turning_angles, m)?)?;
    m.add_function(wrap_pyfunction!(nurbs_compare_smoothness, m)?)?;
    Ok(())
}
