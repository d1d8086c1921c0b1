"""NURBS curves for smoothing jittery robot paths (bindings of the Rust crate ``m2acd-nurbs``).

Points are float64 arrays of shape (N, D) with D = 1..7 (3 for tool paths in the ``base``
frame, metres; 7 for joint paths, radians). Algorithms after *The NURBS Book* (Piegl & Tiller)
and the paper's "NURBS curve smoothing" section (Eq. 23–30):

- :func:`interpolate` -- global interpolation through every distinct point (NB §9.2, Eq. 23–26).
- :func:`approximate` / :func:`approximate_with_report` -- least squares with pinned ends
  (NB §9.4.1), by control-point count or tolerance, optional bending penalty.
- :func:`keypoints` / :func:`smooth_keypoints` -- the paper's "11 critical points" method.
- :class:`Curve` -- ``evaluate(u)``, ``derivative(u, order)``, ``resample(period_s, max_speed,
  max_accel)`` (time parametrisation from rest to rest), ``curvature(u)``, ``g0_max_gap()``,
  ``sample_by_arc_length(count)``.
- Continuity metrics: :func:`g0_max_gap` (Eq. 29), :func:`g1_variation` (Eq. 30),
  :func:`turning_angles`, :func:`max_turning_angle_rad`, :func:`total_turning_rad`,
  :func:`spatial_jerk_rms`, :func:`compare_smoothness`.

Consecutive duplicate points are dropped; fewer distinct points than ``degree + 1`` lower the
degree. Wrong shapes, NaN/inf and out-of-range options raise ``ValueError`` naming the argument.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np
import numpy.typing as npt

from m2acd import _native

Curve = _native.NurbsCurve
"""A clamped NURBS curve (NB Eq. 4.1); see ``help(m2acd.nurbs.Curve)``."""
Resampled = _native.Resampled
"""A re-timed curve: ``time_s``, ``u``, ``position``, ``velocity``, ``acceleration``, ``max_jerk``."""

__all__ = [
    "Curve",
    "Resampled",
    "interpolate",
    "approximate",
    "approximate_with_report",
    "keypoints",
    "smooth_keypoints",
    "g0_max_gap",
    "g1_variation",
    "turning_angles",
    "max_turning_angle_rad",
    "total_turning_rad",
    "spatial_jerk_rms",
    "curvature",
    "compare_smoothness",
]


def interpolate(
    points: npt.ArrayLike,
    degree: int = 3,
    *,
    parametrization: str = "chord",
    end_tangents: Optional[npt.ArrayLike] = None,
) -> Curve:
    """A clamped B-spline through every distinct point of ``points`` (N, D): ``C(ū_k) = Q_k``.

    ``parametrization``: ``"chord"`` (paper Eq. 24, default), ``"centripetal"`` or
    ``"uniform"``. ``end_tangents``: optional (2, D) tangent directions at the two ends
    (scaled by the total chord length, NB §9.2.2).
    """
    return _native.nurbs_interpolate(points, degree, parametrization, end_tangents)


def approximate_with_report(
    points: npt.ArrayLike,
    degree: int = 3,
    *,
    control_points: Optional[int] = None,
    tolerance: Optional[float] = None,
    parametrization: str = "chord",
    smoothing: float = 0.0,
    floor: float = 1e-4,
) -> tuple[Curve, dict[str, Any]]:
    """Least-squares fit with ``C(0) = Q_0``, ``C(1) = Q_m`` (NB §9.4.1, Eq. 9.63–9.69).

    Exactly ``control_points`` control points when given; else the fewest whose max error is
    ≤ ``tolerance`` (points' units) when given; else (the default) the fewest whose RMS residual
    is at most the data's own noise level, estimated from the points (``m2acd_nurbs::noise_sigma``;
    never closer than ``floor``, default 0.1 mm): a fit closer than the noise would follow it.
    ``smoothing`` (λ ≥ 0) adds the bending penalty ``λ · n_pts · ∫|C''|² du`` at the count so
    chosen: a larger λ bends less (the report's errors are the penalised curve's). Returns
    ``(curve, report)`` with report keys ``max_error``, ``rms_error``, ``params``, ``fits_tried``.
    """
    return _native.nurbs_approximate(points, degree, control_points, tolerance, parametrization, smoothing, floor)


def approximate(
    points: npt.ArrayLike,
    degree: int = 3,
    *,
    control_points: Optional[int] = None,
    tolerance: Optional[float] = None,
    parametrization: str = "chord",
    smoothing: float = 0.0,
    floor: float = 1e-4,
) -> Curve:
    """Like :func:`approximate_with_report`, returning only the curve."""
    return approximate_with_report(
        points,
        degree,
        control_points=control_points,
        tolerance=tolerance,
        parametrization=parametrization,
        smoothing=smoothing,
        floor=floor,
    )[0]


def keypoints(
    points: npt.ArrayLike, k: int, *, turning_share: float = 0.3, turning_window: int = 2
) -> npt.NDArray[np.int64]:
    """Indices (strictly increasing, first and last included) of ``k ≥ 2`` critical points.

    Measure ``M_i = (1 − τ) s_i/s_n + τ θ_i/θ_n`` with ``s`` the cumulative chord length, ``θ``
    the cumulative turning over a window of ``turning_window`` points and τ = ``turning_share``
    in [0, 1]; key point ``j`` is the point whose ``M`` is nearest ``j/(k−1)``.
    """
    return _native.nurbs_keypoints(points, k, turning_share, turning_window)


def smooth_keypoints(
    points: npt.ArrayLike, k: int = 11, degree: int = 3, *, parametrization: str = "chord"
) -> Curve:
    """The paper's smoothing: :func:`keypoints` (``k = 11`` in the paper) then :func:`interpolate`."""
    return _native.nurbs_smooth_keypoints(points, k, degree, parametrization)


def g0_max_gap(curve: Curve) -> float:
    """G0 (paper Eq. 29): largest gap between consecutive polynomial segments, in L."""
    return curve.g0_max_gap()


def curvature(curve: Curve, u: float) -> float:
    """``κ(u) = sqrt(|C'|²|C''|² − (C'·C'')²) / |C'|³`` in 1/L."""
    return curve.curvature(u)


def g1_variation(samples: npt.ArrayLike) -> float:
    """G1 (paper Eq. 30): mean ``|g_{i+1} − g_i|`` of the unit chord directions ``g_i`` of
    ``samples`` (N, D); dimensionless, 0 for a straight line, larger is less continuous."""
    return _native.nurbs_polyline_metric(samples, "g1_variation")


def turning_angles(samples: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """``θ_i = ∠(c_i − c_{i−1}, c_{i+1} − c_i)`` in rad, skipping zero-length steps."""
    return _native.nurbs_turning_angles(samples)


def max_turning_angle_rad(samples: npt.ArrayLike) -> float:
    """Largest turning angle between consecutive steps, rad."""
    return _native.nurbs_polyline_metric(samples, "max_turning_angle_rad")


def total_turning_rad(samples: npt.ArrayLike) -> float:
    """Sum of the turning angles, rad."""
    return _native.nurbs_polyline_metric(samples, "total_turning_rad")


def spatial_jerk_rms(samples: npt.ArrayLike) -> float:
    """RMS of ``|Δ³c_i| / h³`` of samples evenly spaced in arc length (h the mean step), 1/L²."""
    return _native.nurbs_polyline_metric(samples, "spatial_jerk_rms")


def compare_smoothness(raw: npt.ArrayLike, curve: Curve) -> dict[str, Any]:
    """The paper's raw-vs-smoothed comparison ("G1 improves by 275%") as a dict.

    Keys: ``samples``, ``g0_max_gap``, ``g1_raw``, ``g1_smoothed``, ``g1_improvement_percent``
    (``(g1_raw/g1_smoothed − 1)·100``, None for a straight line: ``g1_smoothed`` ≤ 1e-12,
    rounding noise), ``max_turning_raw_rad``, ``max_turning_smoothed_rad``,
    ``total_turning_raw_rad``, ``total_turning_smoothed_rad``, ``max_curvature_smoothed``,
    ``jerk_raw``, ``jerk_smoothed``, ``max_deviation``.
    """
    return _native.nurbs_compare_smoothness(raw, curve)
