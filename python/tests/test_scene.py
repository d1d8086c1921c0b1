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


def test_motion_plan_solves_an_mbm_problem_and_the_path_is_free_when_rechecked():
    d = MBM / "problems" / "bookshelf_small_panda"
    scene = m2acd.Scene.from_file(d / "scene0001.yaml")
    model = m2acd.CollisionModel.from_urdf(URDF, scene, srdf=SRDF)
    # Start and goal from the request file (the seven arm joints, in URDF order).
    text = (d / "request0001.yaml").read_text()
    import re

    names = model.joint_names

    def values(section):
        out = {}
        for n in names:
            m = re.search(rf"joint_name: {n}\s*\n\s*position: ([-0-9.e]+)", section)
            if m:
                out[n] = float(m.group(1))
        return [out[n] for n in names]

    goal = values(text.split("goal_constraints")[1])
    start_block = text.split("goal_constraints")[0]
    start_names = re.search(r"name:\s*\[([^\]]*)\]", start_block)
    start_pos = re.search(r"position:\s*\[([^\]]*)\]", start_block)
    if start_names and start_pos:
        sn = [s.strip() for s in start_names.group(1).split(",")]
        sp = [float(s) for s in start_pos.group(1).split(",")]
        start = [sp[sn.index(n)] for n in names]
    else:
        pytest.skip("request start state not in flow style")
    a = m2acd.motion_plan(model, start, goal, seed=1)
    b = m2acd.motion_plan(model, start, goal, seed=1)
    assert np.array_equal(a["path_rad"], b["path_rad"])
    path = a["path_rad"]
    assert np.allclose(path[0], start) and np.allclose(path[-1], goal)
    # Independent re-check every 0.005 rad of joint motion.
    for q0, q1 in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.max(np.abs(q1 - q0)) / 0.005)))
        qs = q0 + (q1 - q0) * np.linspace(0, 1, n + 1)[:, None]
        assert model.are_valid(qs).all()
    assert a["min_clearance_m"] > 0
    # Bad input: ValueError; an impossible budget: TimeoutError.
    with pytest.raises(ValueError):
        m2acd.motion_plan(model, start[:3], goal)
    with pytest.raises(ValueError):
        m2acd.motion_plan(model, start)
    with pytest.raises(ValueError):
        m2acd.motion_plan(model, start, goal, goal_pose=[0.4, 0, 0.4])
    with pytest.raises(ValueError):
        m2acd.motion_plan(model, [9.0] + list(start[1:]), goal)
    with pytest.raises(TimeoutError):
        m2acd.motion_plan(model, start, goal, time_limit_s=1e-7)
