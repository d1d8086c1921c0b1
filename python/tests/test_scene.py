"""Bindings of m2acd-scene and m2acd-planner: Scene, CollisionModel, Policy, plan.

References: hand-computed distances of a one-link arm, the MotionBenchMaker facts
(tests/data/mbm/README.md), forward kinematics of the planned joints.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import m2acd

MBM = Path(__file__).resolve().parents[2] / "tests" / "data" / "mbm"
URDF = MBM / "robot" / "panda_spherized.urdf"
SRDF = MBM / "robot" / "panda.srdf"

ONE_LINK = """<robot name="one"><link name="base"/><link name="link1"><collision><origin xyz="0.5 0 0" rpy="0 0 0"/>
<geometry><sphere radius="0.1"/></geometry></collision></link><joint name="j1" type="revolute"><parent link="base"/>
<child link="link1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>"""


@pytest.fixture(scope="module")
def one_link(tmp_path_factory):
    p = tmp_path_factory.mktemp("urdf") / "one.urdf"
    p.write_text(ONE_LINK)
    scene = m2acd.Scene(obstacles=[{"type": "sphere", "radius_m": 0.1, "position_m": [0.0, 0.6, 0.0], "name": "ball"}])
    return m2acd.CollisionModel.from_urdf(p, scene)


def test_one_link_distances_are_analytic(one_link):
    for th in np.linspace(-3, 3, 61):
        c = np.array([0.5 * math.cos(th), 0.5 * math.sin(th), 0.0])
        want = np.linalg.norm(c - [0, 0.6, 0]) - 0.2
        d, link, obstacle = one_link.min_distance([th])
        assert abs(d - want) < 1e-12 and link == "link1" and obstacle == "ball"
        assert one_link.is_valid([th]) == (want > 0)
    qs = np.linspace(-3, 3, 61)[:, None]
    assert np.array_equal(one_link.are_valid(qs), [one_link.is_valid(q) for q in qs])
    assert np.allclose(one_link.min_distances(qs), [one_link.min_distance(q)[0] for q in qs], rtol=0, atol=0)
    # Swinging the sphere through the ball: both ends free, the middle not.
    assert one_link.is_valid([1.0]) and one_link.is_valid([2.2])
    assert not one_link.motion_valid([1.0], [2.2])
    assert list(one_link.motions_valid([[1.0], [-1.0]], [[2.2], [-2.0]])) == [False, True]


def test_mbm_start_states_are_free():
    for family in ["cage_panda", "bookshelf_small_panda"]:
        scene = m2acd.Scene.from_file(MBM / "problems" / family / "scene0001.yaml")
        model = m2acd.CollisionModel.from_urdf(URDF, scene, srdf=SRDF)
        assert model.dof == 7 and model.joint_names[0] == "panda_joint1"
        start = [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
        assert model.is_valid(start)
        d, link, other = model.min_distance(start)
        assert d > 0 and link in model.link_names
    assert "Cube1" in m2acd.Scene.from_file(MBM / "problems" / "cage_panda" / "scene0001.yaml").names


def test_srdf_removes_pairs():
    scene = m2acd.Scene()
    with_srdf = m2acd.CollisionModel.from_urdf(URDF, scene, srdf=SRDF)
    without = m2acd.CollisionModel.from_urdf(URDF, scene)
    assert len(with_srdf.self_pairs) < len(without.self_pairs)


@pytest.mark.parametrize(
    "q, match",
    [([0.0] * 6, "expected shape"), ([0.0, math.nan, 0, -1, 0, 1, 0], "non-finite"), ("abc", "real numbers")],
)
def test_bad_joint_vectors_raise_value_error(q, match):
    model = m2acd.CollisionModel(m2acd.Robot.scr3(), m2acd.Scene())
    with pytest.raises(ValueError, match=match):
        model.is_valid(q)
    with pytest.raises(ValueError):
        model.are_valid(np.zeros((3, 6)))


def test_bad_scenes_and_options_raise(tmp_path):
    with pytest.raises(ValueError, match=r"obstacles\[0\].size_m"):
        m2acd.Scene(obstacles=[{"type": "box", "position_m": [0, 0, 0]}])
    bad = tmp_path / "bad.yaml"
    bad.write_text("world:\n  collision_objects:\n    - id: a\n      primitives:\n        - {type: box}\n      primitive_poses:\n        - {position: [0, 0, 0]}\n")
    with pytest.raises(ValueError, match=r"world.collision_objects\[0\].primitives\[0\].dimensions"):
        m2acd.Scene.from_file(bad)
    with pytest.raises(OSError):
        m2acd.Scene.from_file(tmp_path / "missing.json")
    srdf = tmp_path / "x.srdf"
    srdf.write_text('<robot name="x"><disable_collisions link1="panda_link1" link2="no_such_link" reason="x"/></robot>')
    with pytest.raises(ValueError, match="no_such_link"):
        m2acd.CollisionModel.from_urdf(URDF, m2acd.Scene(), srdf=srdf)
    with pytest.raises(ValueError, match="padding_m"):
        m2acd.CollisionModel(m2acd.Robot.scr3(), m2acd.Scene(), padding_m=-0.1)


def test_plan_binding_reaches_the_target_and_its_joints_are_the_tcp_path():
    start, target = [0.544768059, 0.022876087, 0.47057345], [0.646975827, 0.026603052, 0.04075532]
    p = m2acd.plan(start, target)
    again = m2acd.plan(start, target, policy=m2acd.Policy.default())
    assert p["success"] and np.array_equal(p["q_rad"], again["q_rad"])
    robot = m2acd.Robot.scr3()
    tcp = np.array([robot.fk(q)[:3, 3] for q in p["q_rad"]])
    assert np.max(np.linalg.norm(tcp - p["tcp_m"], axis=1)) < 1e-6
    assert np.linalg.norm(p["tcp_m"][-1] - target) < 1e-6
    with pytest.raises(ValueError, match="smoothing"):
        m2acd.plan(start, target, smoothing="spline")
    with pytest.raises(ValueError, match="outside the workspace"):
        m2acd.plan(start, [5.0, 0.0, 0.0])
