"""Garbage in, ValueError out: hypothesis throws random arrays (any shape, dtype, NaN/inf,
huge values) at every entry point of the bindings. Nothing may crash the interpreter or raise
anything but ``ValueError`` (``IkError`` is one)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from m2acd import Robot, nurbs
from m2acd.envs import ReachEnv, ReachVectorEnv

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])

_dtypes = st.sampled_from([np.float64, np.float32, np.int64, np.int8, np.uint16, np.bool_, np.complex128, np.float16])
_floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@st.composite
def garbage(draw, shapes=None):
    """An array of a random (or given) shape and dtype, or some non-array object."""
    kind = draw(st.integers(0, 9))
    if kind == 0:
        return draw(st.sampled_from([None, "abc", [1, [2, 3]], {"a": 1}, object(), b"\x00", 3.5, [], ()]))
    dtype = draw(_dtypes)
    shape = draw(shapes) if shapes is not None else draw(hnp.array_shapes(min_dims=0, max_dims=4, max_side=9))
    if np.issubdtype(dtype, np.floating) or np.issubdtype(dtype, np.complexfloating):
        elements = _floats if dtype == np.float64 else None
    else:
        elements = None
    return draw(hnp.arrays(dtype, shape, elements=elements))


def _near(dims):
    """Shapes close to the expected one (so that value checks are reached too)."""
    return st.one_of(
        st.just(tuple(dims)),
        hnp.array_shapes(min_dims=len(dims), max_dims=len(dims), min_side=0, max_side=max(dims) + 2),
    )


def _call(fn, *args, **kwargs):
    try:
        fn(*args, **kwargs)
    except ValueError:
        pass


ROBOT = Robot.scr3()


@SETTINGS
@given(q=garbage(_near((7,))))
def test_kinematics_single(q):
    _call(ROBOT.fk, q)
    _call(ROBOT.jacobian, q)
    _call(ROBOT.link_poses, q)
    _call(ROBOT.within_limits, q)


@SETTINGS
@given(qs=garbage(_near((5, 7))), targets=garbage(_near((3, 4, 4))), seeds=garbage(_near((3, 7))))
def test_kinematics_batch(qs, targets, seeds):
    _call(ROBOT.fk_batch, qs)
    _call(ROBOT.ik_batch, targets, seeds, max_restarts=1, max_iterations=5)
    seed = seeds[0] if getattr(seeds, "ndim", 0) > 1 and len(seeds) > 0 else seeds
    _call(ROBOT.ik_path, targets, seed, max_restarts=1, max_iterations=5)


@SETTINGS
@given(target=garbage(_near((4, 4))), seed=garbage(_near((7,))))
def test_ik(target, seed):
    _call(ROBOT.ik, target, seed, max_restarts=1, max_iterations=5)
    _call(ROBOT.ik, target, seed, solver="decoupled", max_restarts=1, max_iterations=5)


@SETTINGS
@given(pose=st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3), st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2)))
def test_ik_on_valid_but_arbitrary_poses_raises_only_ik_error(pose):
    x, y, z, a, b, c = pose
    t = np.eye(4)
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    t[:3, :3] = (
        np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
        @ np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
        @ np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    )
    t[:3, 3] = [x, y, z]
    from m2acd import IkError

    for solver in ("newton-mp", "decoupled"):
        try:
            res = ROBOT.ik(t, solver=solver, max_restarts=1, max_iterations=10)
            assert np.all(np.isfinite(res.q))
        except IkError as e:
            assert e.best is None or np.all(np.isfinite(e.best.q))


@SETTINGS
@given(points=garbage(_near((12, 3))), u=garbage(_near((4,))), k=st.integers(-3, 20), deg=st.integers(-1, 11))
def test_nurbs(points, u, k, deg):
    _call(nurbs.interpolate, points, deg)
    _call(nurbs.approximate, points, max(deg, 1), control_points=max(k, 0) if k > 5 else None)
    _call(nurbs.keypoints, points, k)
    _call(nurbs.smooth_keypoints, points, k)
    _call(nurbs.g1_variation, points)
    _call(nurbs.turning_angles, points)
    curve = nurbs.interpolate(np.array([[0.0, 0, 0], [0.1, 0.2, 0.0], [0.3, 0.1, 0.2], [0.4, 0.4, 0.1]]))
    _call(curve.evaluate, u)
    _call(curve.derivative, u, k)
    _call(nurbs.compare_smoothness, points, curve)
    _call(nurbs.Curve, deg, u, points)


ENV = ReachEnv(mode="kinematic")
ENV.reset(seed=0)
VEC = ReachVectorEnv(2, mode="kinematic")
VEC.reset(seed=0)


@SETTINGS
@given(action=garbage(_near((3,))), actions=garbage(_near((2, 3))))
def test_env_steps(action, actions):
    try:
        _, _, te, tr, _ = ENV.step(action)
        if te or tr:
            ENV.reset()
    except ValueError:
        pass
    _call(VEC.step, actions)


@SETTINGS
@given(q=garbage(_near((7,))), target=garbage(_near((3,))))
def test_env_reset_to(q, target):
    _call(ENV.reset, options={"start_q_rad": q, "target_m": target})
    ENV.reset(seed=1)


@pytest.mark.parametrize("bad", [-1, 2**64, "7", 1.5, [0, 1, 2]])
def test_bad_seeds(bad):
    with pytest.raises((ValueError, TypeError)):
        ENV.reset(seed=bad)
