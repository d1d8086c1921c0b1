"""m2acd.Robot: FK/Jacobian against an independent numpy implementation of the URDF chain,
IK round trips, errors, batched calls."""

from __future__ import annotations

import threading
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import m2acd
from m2acd import IkError, Robot


# --- an independent reference: the URDF chain in plain numpy -------------------------------


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(a: np.ndarray, q: float) -> np.ndarray:
    a = a / np.linalg.norm(a)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(q) * k + (1 - np.cos(q)) * (k @ k)


class NumpyChain:
    """FK and the geometric Jacobian of a URDF chain, straight from the XML (Rodrigues)."""

    def __init__(self, xml: str, base: str, tip: str) -> None:
        root = ET.fromstring(xml)
        by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
        chain = []
        link = tip
        while link != base:
            j = by_child[link]
            chain.append(j)
            link = j.find("parent").get("link")
        self.joints = []
        for j in reversed(chain):
            o = j.find("origin")
            xyz = np.array([float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])
            rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
            t = np.eye(4)
            t[:3, :3] = _rpy(*rpy)
            t[:3, 3] = xyz
            ax = j.find("axis")
            axis = np.array([float(v) for v in (ax.get("xyz") if ax is not None else "1 0 0").split()])
            self.joints.append((j.get("type"), t, axis))

    def frames(self, q: np.ndarray):
        """(tip pose, [(world axis, world origin) per movable joint])."""
        t = np.eye(4)
        cols = []
        i = 0
        for kind, origin, axis in self.joints:
            t = t @ origin
            if kind == "fixed":
                continue
            z = t[:3, :3] @ (axis / np.linalg.norm(axis))
            cols.append((kind, z, t[:3, 3].copy()))
            m = np.eye(4)
            if kind in ("revolute", "continuous"):
                m[:3, :3] = _axis_angle(axis, q[i])
            else:
                m[:3, 3] = axis / np.linalg.norm(axis) * q[i]
            t = t @ m
            i += 1
        return t, cols

    def fk(self, q):
        return self.frames(q)[0]

    def jacobian(self, q):
        tip, cols = self.frames(q)
        p = tip[:3, 3]
        j = np.zeros((6, len(cols)))
        for i, (kind, z, o) in enumerate(cols):
            if kind == "prismatic":
                j[:3, i] = z
            else:
                j[:3, i] = np.cross(z, p - o)
                j[3:, i] = z
        return j


ROBOTS = {
    "scr3": (Robot.scr3, "base_link", "tcp"),
    "panda": (Robot.panda, "panda_link0", "panda_link8"),
}


def _random_qs(robot: Robot, n: int, seed: int, margin: float = 0.0) -> np.ndarray:
    lo, hi = robot.joint_limits
    rng = np.random.default_rng(seed)
    return rng.uniform(lo + margin, hi - margin, size=(n, robot.dof))


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_fk_and_jacobian_agree_with_numpy_reference(name):
    make, base, tip = ROBOTS[name]
    robot = make()
    ref = NumpyChain(robot.urdf_xml, base, tip)
    for q in _random_qs(robot, 50, seed=1):
        np.testing.assert_allclose(robot.fk(q), ref.fk(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(robot.jacobian(q), ref.jacobian(q), rtol=0, atol=1e-12)


def test_robot_properties():
    r = Robot.scr3()
    assert r.dof == 7 and r.name == "scr3"
    assert r.joint_names == [f"joint{i}" for i in range(1, 8)]
    lo, hi = r.joint_limits
    assert lo.shape == hi.shape == (7,) and lo.dtype == np.float64 and (lo < hi).all()
    assert r.velocity_limits.shape == (7,) and (r.velocity_limits > 0).all()
    assert r.link_names[0] == "base_link" and r.link_names[-1] == "tcp"
    assert "<robot" in r.urdf_xml
    assert "scr3" in repr(r)
    assert r.within_limits(np.zeros(7)) and not r.within_limits(hi + 0.1)


def test_link_poses_end_at_fk():
    r = Robot.scr3()
    q = _random_qs(r, 1, seed=2)[0]
    lp = r.link_poses(q)
    assert lp.shape == (len(r.link_names), 4, 4)
    np.testing.assert_array_equal(lp[0], np.eye(4))
    np.testing.assert_allclose(lp[-1], r.fk(q), atol=1e-12)


def test_jacobian_matches_finite_differences():
    r = Robot.scr3()
    q = _random_qs(r, 1, seed=3, margin=0.1)[0]
    j = r.jacobian(q)
    h = 1e-6
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = h
        dp = (r.fk(q + dq)[:3, 3] - r.fk(q - dq)[:3, 3]) / (2 * h)
        np.testing.assert_allclose(j[:3, i], dp, atol=1e-7)


def test_fk_batch_equals_fk_bitwise():
    r = Robot.panda()
    qs = _random_qs(r, 20, seed=4)
    batch = r.fk_batch(qs)
    assert batch.shape == (20, 4, 4)
    for q, t in zip(qs, batch):
        np.testing.assert_array_equal(r.fk(q), t)
    assert r.fk_batch(np.zeros((0, 7))).shape == (0, 4, 4)


@pytest.mark.parametrize("solver", ["newton-mp", "decoupled"])
def test_ik_round_trip_and_determinism(solver):
    r = Robot.scr3()
    qs = _random_qs(r, 10, seed=5, margin=0.2)
    for q in qs:
        target = r.fk(q)
        seed = np.clip(q + 0.3, *r.joint_limits)
        res = r.ik(target, seed, solver=solver)
        assert res.q.shape == (7,) and r.within_limits(res.q)
        assert res.position_error_m <= 1e-9 and res.rotation_error_rad <= 1e-9
        np.testing.assert_allclose(r.fk(res.q), target, atol=1e-8)
        again = r.ik(target, seed, solver=solver)
        np.testing.assert_array_equal(res.q, again.q)
        assert (res.iterations, res.restarts) == (again.iterations, again.restarts)


def test_ik_position_only_and_default_seed():
    r = Robot.panda()
    target = r.fk(_random_qs(r, 1, seed=6, margin=0.3)[0])
    res = r.ik(target, position_only=True)
    np.testing.assert_allclose(r.fk(res.q)[:3, 3], target[:3, 3], atol=1e-8)
    full = r.ik(target)
    np.testing.assert_allclose(r.fk(full.q), target, atol=1e-8)


def test_unreachable_target_raises_ik_error_with_best_attempt():
    r = Robot.scr3()
    target = np.eye(4)
    target[:3, 3] = [3.0, 0.0, 0.5]  # far outside the ~1 m reach
    with pytest.raises(IkError) as info:
        r.ik(target, max_restarts=3)
    e = info.value
    assert isinstance(e, ValueError) and m2acd.IkError is IkError
    assert e.best is not None and e.best.position_error_m > 1.0
    assert e.best.restarts == 3 and e.index is None
    assert "unreachable" in str(e)


def test_ik_path_follows_a_line_and_reports_the_failing_point():
    r = Robot.scr3()
    q0 = np.array([0.1, 0.5, 0.0, 1.0, 0.0, 0.6, 0.0])
    start = r.fk(q0)
    targets = np.repeat(start[None], 10, axis=0)
    targets[:, 0, 3] += np.linspace(0.0, 0.05, 10)
    path = r.ik_path(targets, q0)
    assert path.shape == (10, 7)
    for q, t in zip(path, targets):
        np.testing.assert_allclose(r.fk(q), t, atol=1e-8)
    assert np.abs(np.diff(path, axis=0)).max() < 0.5
    bad = targets.copy()
    bad[7, :3, 3] = [3.0, 0.0, 0.0]
    with pytest.raises(IkError) as info:
        r.ik_path(bad, q0, max_restarts=2)
    assert info.value.index == 7 and info.value.best is not None


def test_ik_batch_equals_single_solves():
    r = Robot.scr3()
    qs = _random_qs(r, 6, seed=7, margin=0.2)
    targets = r.fk_batch(qs)
    targets[2, :3, 3] = [3.0, 0.0, 0.0]
    seeds = np.clip(qs + 0.2, *r.joint_limits)
    batch = r.ik_batch(targets, seeds, max_restarts=3)
    assert len(batch) == 6 and batch.q.shape == (6, 7)
    assert batch.success.tolist() == [True, True, False, True, True, True]
    for i in range(6):
        if i == 2:
            with pytest.raises(IkError):
                r.ik(targets[i], seeds[i], max_restarts=3)
            continue
        single = r.ik(targets[i], seeds[i], max_restarts=3)
        np.testing.assert_array_equal(batch.q[i], single.q)
        assert batch.position_error_m[i] == single.position_error_m
    one_seed = r.ik_batch(targets[:2], seeds[0])
    assert one_seed.success.all()


def test_batched_calls_from_threads_give_the_same_results():
    r = Robot.scr3()
    qs = _random_qs(r, 200, seed=8)
    expected = r.fk_batch(qs)
    out = [None] * 4

    def work(k):
        out[k] = r.fk_batch(qs)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for o in out:
        np.testing.assert_array_equal(o, expected)


# --- bad input -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda r: r.fk(np.zeros(3)), r"q: expected shape \(7,\), got \(3,\)"),
        (lambda r: r.fk(np.zeros((7, 1))), r"q: expected shape \(7,\)"),
        (lambda r: r.fk([0, 0, 0, np.nan, 0, 0, 0]), r"q: contains a non-finite value \(NaN\) at flat index 3"),
        (lambda r: r.jacobian([np.inf] * 7), r"q: contains a non-finite"),
        (lambda r: r.fk("abcdefg"), r"q: expected an array of real numbers"),
        (lambda r: r.fk(np.zeros(7, complex)), r"q: expected an array of real numbers, got dtype complex128"),
        (lambda r: r.fk_batch(np.zeros(7)), r"qs: expected shape \(N, 7\), got \(7,\)"),
        (lambda r: r.ik(np.eye(3)), r"target: expected shape \(4, 4\), got \(3, 3\)"),
        (lambda r: r.ik(np.full((4, 4), np.nan)), r"target: contains a non-finite"),
        (lambda r: r.ik(2 * np.eye(4)), r"target: the bottom row"),
        (lambda r: r.ik(np.diag([2.0, 1, 1, 1])), r"target: the upper-left 3×3 block must be a rotation"),
        (lambda r: r.ik(np.diag([-1.0, 1, 1, 1])), r"target: the upper-left 3×3 block must be a rotation"),
        (lambda r: r.ik(np.eye(4), np.zeros(6)), r"seed: expected shape \(7,\), got \(6,\)"),
        (lambda r: r.ik(np.eye(4), solver="ccd"), r"solver: expected \"auto\", \"newton-mp\" or \"decoupled\""),
        (lambda r: r.ik(np.eye(4), position_tolerance_m=-1.0), r"position_tolerance_m: expected a finite number > 0"),
        (lambda r: r.ik(np.eye(4), rotation_tolerance_rad=float("nan")), r"rotation_tolerance_rad"),
        (lambda r: r.ik(np.eye(4), max_restarts=-1), r"max_restarts: expected an integer ≥ 0, got -1"),
        (lambda r: r.ik(np.eye(4), solver="decoupled", position_only=True), r"position_only"),
        (lambda r: r.ik_path(np.eye(4), np.zeros(7)), r"targets: expected shape \(N, 4, 4\), got \(4, 4\)"),
        (lambda r: r.ik_path(np.eye(4)[None], np.zeros(7), max_joint_step_rad=0.0), r"max_joint_step_rad"),
        (lambda r: r.ik_batch(np.tile(np.eye(4), (3, 1, 1)), np.zeros((2, 7))), r"seeds: expected shape \(3, 7\)"),
        (lambda r: r.ik_batch(np.tile(np.eye(4), (2, 1, 1)) * 2), r"targets\[0\]: the bottom row"),
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call(Robot.scr3())


def test_from_urdf_file_and_errors(tmp_path):
    r = Robot.scr3()
    path = tmp_path / "scr3.urdf"
    path.write_text(r.urdf_xml)
    r2 = Robot.from_urdf(path, "base_link", "tcp")
    q = _random_qs(r, 1, seed=9)[0]
    np.testing.assert_array_equal(r.fk(q), r2.fk(q))
    short = Robot.from_urdf(str(path), "base_link", "link4")
    assert short.dof == 4
    with pytest.raises(OSError):
        Robot.from_urdf(tmp_path / "missing.urdf", "base_link", "tcp")
    with pytest.raises(ValueError, match="not found"):
        Robot.from_urdf_string(r.urdf_xml, "base_link", "no_such_link")
    with pytest.raises(ValueError, match="invalid URDF"):
        Robot.from_urdf_string("<robot", "a", "b")


def test_help_is_useful():
    doc = Robot.__doc__
    assert "Newton-MP" in doc and "from_urdf" in doc
    assert "IkError" in Robot.ik.__doc__
    assert "target" in Robot.ik.__text_signature__
