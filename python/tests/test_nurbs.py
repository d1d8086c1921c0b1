"""m2acd.nurbs: interpolation, approximation, key points, re-timing, metrics, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from m2acd import nurbs


def _jittery_path(n: int = 80, seed: int = 0) -> np.ndarray:
    """A quarter circle of radius 0.2 m in the base frame with ±1 mm jitter."""
    t = np.linspace(0, np.pi / 2, n)
    p = np.stack([0.5 + 0.2 * np.cos(t), 0.2 * np.sin(t), 0.3 + 0.05 * t], axis=1)
    return p + np.random.default_rng(seed).uniform(-1e-3, 1e-3, p.shape)


def test_interpolation_passes_through_every_point():
    pts = _jittery_path(30)
    c = nurbs.interpolate(pts)
    assert isinstance(c, nurbs.Curve) and c.dim == 3 and c.degree == 3
    assert c.domain == (0.0, 1.0)
    lo, hi = c.domain
    # chord-length parameters (paper Eq. 24)
    d = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    u = np.concatenate([[0.0], np.cumsum(d) / d.sum()])
    np.testing.assert_allclose(c.evaluate(u), pts, atol=1e-10)
    assert c.evaluate(0.5).shape == (3,)
    np.testing.assert_allclose(c.evaluate(lo), pts[0], atol=1e-12)
    np.testing.assert_allclose(c.evaluate(hi), pts[-1], atol=1e-12)
    assert c.control_points.shape == (30, 3) and c.knots.shape == (34,)
    np.testing.assert_array_equal(c.weights, np.ones(30))


def test_collinear_points_give_a_straight_line_and_joint_paths_work():
    pts = np.linspace([0.0, 0.0, 0.0], [0.3, -0.1, 0.2], 12)
    c = nurbs.interpolate(pts)
    u = np.linspace(0, 1, 101)
    np.testing.assert_allclose(c.evaluate(u), np.outer(u, pts[-1]), atol=1e-12)
    assert nurbs.g1_variation(c.evaluate(u)) < 1e-9
    q = np.random.default_rng(1).uniform(-1, 1, (15, 7))
    cq = nurbs.interpolate(q, degree=5)
    assert cq.dim == 7 and cq.degree == 5 and cq.evaluate([0.0, 1.0]).shape == (2, 7)


def test_derivatives_match_finite_differences():
    c = nurbs.interpolate(_jittery_path(20))
    h = 1e-6
    for u in [0.1, 0.37, 0.8]:
        fd1 = (c.evaluate(u + h) - c.evaluate(u - h)) / (2 * h)
        np.testing.assert_allclose(c.derivative(u, 1), fd1, rtol=1e-5, atol=1e-6)
        fd2 = (c.derivative(u + h, 1) - c.derivative(u - h, 1)) / (2 * h)
        np.testing.assert_allclose(c.derivative(u, 2), fd2, rtol=1e-4, atol=1e-3)
    np.testing.assert_array_equal(c.derivative(0.3, 0), c.evaluate(0.3))
    assert c.derivative(np.array([0.2, 0.4]), 3).shape == (2, 3)


def test_end_tangents_are_honoured():
    pts = _jittery_path(10)
    t = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    c = nurbs.interpolate(pts, end_tangents=t)
    for u, want in [(0.0, t[0]), (1.0, t[1])]:
        d = c.derivative(u, 1)
        np.testing.assert_allclose(d / np.linalg.norm(d), want, atol=1e-9)


def test_approximation_by_tolerance_and_by_count():
    pts = _jittery_path(200)
    c, rep = nurbs.approximate_with_report(pts, tolerance=0.003)
    assert rep["max_error"] <= 0.003 and rep["rms_error"] <= rep["max_error"]
    assert rep["params"].shape == (200,) and rep["fits_tried"] >= 1
    assert c.control_points.shape[0] < 200
    np.testing.assert_allclose(c.evaluate(0.0), pts[0], atol=1e-12)
    np.testing.assert_allclose(c.evaluate(1.0), pts[-1], atol=1e-12)
    c8 = nurbs.approximate(pts, control_points=8)
    assert c8.control_points.shape == (8, 3)
    smooth = nurbs.approximate(pts, control_points=40, smoothing=1e-4)
    rough = nurbs.approximate(pts, control_points=40)
    u = np.linspace(0, 1, 400)
    assert nurbs.spatial_jerk_rms(smooth.evaluate(u)) < nurbs.spatial_jerk_rms(rough.evaluate(u))


def test_keypoints_and_keypoint_smoothing_reduce_g1():
    pts = _jittery_path(120)
    idx = nurbs.keypoints(pts, 11)
    assert idx.shape == (11,) and idx[0] == 0 and idx[-1] == 119 and (np.diff(idx) > 0).all()
    c = nurbs.smooth_keypoints(pts, 11)
    np.testing.assert_allclose(c.evaluate(0.0), pts[0], atol=1e-12)
    rep = nurbs.compare_smoothness(pts, c)
    assert rep["samples"] == 120
    assert rep["g1_smoothed"] < rep["g1_raw"]
    assert rep["g1_improvement_percent"] == pytest.approx((rep["g1_raw"] / rep["g1_smoothed"] - 1) * 100)
    assert rep["g0_max_gap"] < 1e-12 and rep["max_deviation"] < 0.01
    assert nurbs.g0_max_gap(c) == rep["g0_max_gap"]
    assert nurbs.max_turning_angle_rad(pts) > rep["max_turning_smoothed_rad"]
    ang = nurbs.turning_angles(pts)
    assert ang.shape == (118,)
    assert nurbs.total_turning_rad(pts) == pytest.approx(ang.sum())


def test_resample_respects_the_limits():
    c = nurbs.interpolate(_jittery_path(15, seed=3))
    r = c.resample(period_s=0.01, max_speed=0.2, max_accel=0.8)
    assert isinstance(r, nurbs.Resampled) and len(r) > 10
    t = r.time_s
    assert t[0] == 0.0 and np.all(np.diff(t) <= 0.01 + 1e-12) and np.all(np.diff(t[:-1]) > 0.01 - 1e-9)
    speed = np.linalg.norm(r.velocity, axis=1)
    assert speed.max() <= 0.2 * (1 + 1e-6)
    assert np.linalg.norm(r.acceleration, axis=1).max() <= 0.8 * (1 + 1e-3)
    assert speed[0] < 1e-9 and speed[-1] < 1e-9
    np.testing.assert_allclose(r.position[-1], c.evaluate(1.0), atol=1e-9)
    assert r.position.shape == r.velocity.shape == r.acceleration.shape == (len(r), 3)
    assert r.max_jerk > 0 and np.isfinite(r.max_jerk)
    # arc length covered ≈ curve length
    s = nurbs.Curve.sample_by_arc_length(c, 500)
    length = np.linalg.norm(np.diff(s, axis=0), axis=1).sum()
    covered = np.sum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))
    assert covered == pytest.approx(length, rel=2e-2)


def test_weights_and_direct_construction():
    knots = [0, 0, 0, 1, 1, 1]
    ctrl = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    c = nurbs.Curve(2, knots, ctrl)
    np.testing.assert_allclose(c.evaluate(0.5), [1.0, 0.5])
    c.set_weight(1, 4.0)
    assert c.evaluate(0.5)[1] > 0.5 and c.weights[1] == 4.0
    # a rational quadratic with w1 = cos(45°) is a quarter circle (NB Ex. 7.1)
    arc = nurbs.Curve(2, knots, [[1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], [1.0, np.sqrt(0.5), 1.0])
    r = np.linalg.norm(arc.evaluate(np.linspace(0, 1, 50)), axis=1)
    np.testing.assert_allclose(r, 1.0, atol=1e-12)
    assert arc.curvature(0.3) == pytest.approx(1.0, rel=1e-9)
    assert "NurbsCurve" in repr(arc)


def test_determinism():
    pts = _jittery_path(60)
    a, b = nurbs.approximate(pts), nurbs.approximate(pts.copy())
    np.testing.assert_array_equal(a.control_points, b.control_points)
    np.testing.assert_array_equal(a.knots, b.knots)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: nurbs.interpolate(np.zeros(5)), r"points: expected shape \(N, D\)"),
        (lambda: nurbs.interpolate(np.zeros((5, 8))), r"points: expected 1 to 7 columns"),
        (lambda: nurbs.interpolate([[0, 0], [1, np.nan]]), r"points: contains a non-finite value \(NaN\) at flat index 3"),
        (lambda: nurbs.interpolate(np.zeros((4, 3))), r"interpolate: need at least 2 distinct points"),
        (lambda: nurbs.interpolate(np.eye(3), degree=0), r"interpolate: degree 0"),
        (lambda: nurbs.interpolate(np.eye(3), degree=-1), r"degree: expected an integer ≥ 0"),
        (lambda: nurbs.interpolate(np.eye(3), parametrization="foley"), r"parametrization"),
        (lambda: nurbs.interpolate(np.eye(3), end_tangents=np.zeros(3)), r"end_tangents: expected shape \(2, 3\)"),
        (lambda: nurbs.approximate(np.eye(3), tolerance=0.0), r"tolerance: expected a finite number > 0"),
        (lambda: nurbs.approximate(np.eye(3), smoothing=-1.0), r"smoothing"),
        (lambda: nurbs.keypoints(np.eye(3), 1), r"keypoints: invalid option"),
        (lambda: nurbs.keypoints(np.eye(3), 3, turning_share=2.0), r"keypoints: invalid option"),
        (lambda: nurbs.interpolate(np.eye(3)).evaluate(1.5), r"u: value 1.5 at index 0 is outside the domain"),
        (lambda: nurbs.interpolate(np.eye(3)).evaluate(np.zeros((2, 2))), r"u: expected a scalar or shape \(M,\)"),
        (lambda: nurbs.interpolate(np.eye(3)).evaluate(np.nan), r"u: contains a non-finite"),
        (lambda: nurbs.interpolate(np.eye(3)).derivative(0.5, 4), r"order: expected 0..=3"),
        (lambda: nurbs.interpolate(np.eye(3)).resample(period_s=0.0), r"period_s"),
        (lambda: nurbs.interpolate(np.eye(3)).set_weight(1, -1.0), r"set_weight: weight 1 is -1"),
        (lambda: nurbs.interpolate(np.eye(3)).set_weight(9, 1.0), r"set_weight: control point index 9"),
        (lambda: nurbs.Curve(2, [0, 0, 1, 1], np.eye(3)), r"NurbsCurve: "),
        (lambda: nurbs.Curve(2, [0, 0, 0, 1, 1, 1], np.eye(3), [1, 1]), r"weights: expected shape \(3,\)"),
        (lambda: nurbs.compare_smoothness(np.zeros((4, 2)), nurbs.interpolate(np.eye(3))), r"raw: expected shape \(N, 3\)"),
    ],
)
def test_bad_input_raises_value_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def _helix(n: int) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n)
    return np.stack([0.1 * np.cos(t), 0.1 * np.sin(t), 0.05 * t / (2 * np.pi)], axis=1)


def _off(curve, truth: np.ndarray) -> float:
    s = np.asarray(curve.sample_by_arc_length(1000))
    return float(np.sqrt(((s[:, None, :] - truth[None, :, :]) ** 2).sum(-1)).min(axis=1).max())


def test_default_approximation_follows_the_true_helix_not_the_noise():
    """The review's case: 100 helix points with 2 mm noise. Against the true helix, the default
    fit is close and turns like it; a 2 mm max-error tolerance fits the noise; the bending penalty
    (at a tolerance's count) bends less the larger it is."""
    clean = _helix(100)
    noisy = clean + np.random.default_rng(1).normal(0, 0.002, clean.shape)
    truth = _helix(20001)
    t_true = nurbs.total_turning_rad(clean)
    dflt = nurbs.approximate(noisy)
    t_def = nurbs.total_turning_rad(np.asarray(dflt.sample_by_arc_length(100)))
    # the ends are pinned at the noisy first and last points (≈ 3.5 mm of 3-D noise), which
    # bounds how close any pinned fit can be; a 2 mm max-error tolerance is much farther off
    ends = max(np.linalg.norm(noisy[0] - clean[0]), np.linalg.norm(noisy[-1] - clean[-1]))
    assert _off(dflt, truth) < max(0.003, ends + 0.001), (_off(dflt, truth), ends)
    assert abs(t_def - t_true) < 0.15 * t_true, (t_def, t_true)
    tight = nurbs.approximate(noisy, tolerance=0.002)
    assert _off(tight, truth) > 1.5 * _off(dflt, truth)
    assert nurbs.total_turning_rad(np.asarray(tight.sample_by_arc_length(100))) > 2 * t_true
    turning = [nurbs.total_turning_rad(np.asarray(nurbs.approximate(noisy, tolerance=0.006, smoothing=lam)
                                                  .sample_by_arc_length(100))) for lam in (0.0, 1e-6, 1e-5, 1e-4)]
    assert all(b <= a + 1e-9 for a, b in zip(turning, turning[1:])), turning
