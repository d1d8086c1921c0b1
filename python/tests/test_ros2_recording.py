"""ROS 2 recordings and the FollowJointTrajectory goal, checked with two independent readers.

`m2acd plan --mcap FILE` (the README's example) and the env's `record_mcap` write the MCAP
`ros2` profile. Every message of every topic must decode with `rosbags` (its ROS 2 Humble and
Jazzy typestores, `deserialize_cdr`) and with `mcap-ros2-support` (which parses our schema
texts itself); both readers must agree; the schema texts must equal `rosbags`' message
definitions byte for byte; the decoded joint trajectory must equal the CSV to the last bit;
`/tf_static` + `/tf` must compose to the robot's FK. `--format ros2-yaml` must parse (PyYAML,
as `ros2 action send_goal` does) to a goal whose trajectory serialises, through `rosbags`, to
the very bytes of the recorded `/m2acd/joint_trajectory`.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys import Stores, get_typestore

import m2acd
from m2acd.envs import ReachEnv

ROOT = Path(__file__).resolve().parents[2]
START = ["0.544768059", "0.022876087", "0.47057345"]
TARGET = ["0.646975827", "0.026603052", "0.04075532"]
TOPICS = {
    "/robot_description": "std_msgs/msg/String",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/m2acd/rollout/joint_states": "sensor_msgs/msg/JointState",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/m2acd/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
    "/m2acd/markers": "visualization_msgs/msg/MarkerArray",
}
HUMBLE = get_typestore(Stores.ROS2_HUMBLE)
JAZZY = get_typestore(Stores.ROS2_JAZZY)


def _binary() -> Path:
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.fail("cargo is needed to build the m2acd binary")
    subprocess.run([cargo, "build", "--quiet", "--bin", "m2acd"], cwd=ROOT, check=True)
    return Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "debug" / "m2acd"


@pytest.fixture(scope="module")
def plan_run(tmp_path_factory):
    """The README example, once with CSV + the recording and once with --format ros2-yaml."""
    tmp = tmp_path_factory.mktemp("ros2")
    binary = _binary()
    base = [str(binary), "plan", "--start", *START, "--target", *TARGET]
    subprocess.run([*base, "--out", str(tmp / "csv"), "--mcap", str(tmp / "plan.mcap")], check=True, capture_output=True)
    subprocess.run([*base, "--out", str(tmp / "yaml"), "--format", "ros2-yaml"], check=True, capture_output=True)
    return tmp


def _read(path: Path):
    """[(topic, schema name, schema text, channel, raw message, mcap-ros2-support decoded)]."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        return [
            (ch.topic, sch.name, sch.data.decode(), sch.encoding, ch, m, dec)
            for sch, ch, m, dec in reader.iter_decoded_messages(log_time_order=False)
        ]


def _csv(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    return np.array([[float(v) for v in line.split(",")] for line in lines[1:]])


def _same(a, b, path="msg"):
    """Deep equality of a rosbags message and an mcap-ros2-support message (floats bit-exact)."""
    if hasattr(a, "__dataclass_fields__"):
        for field in dataclasses.fields(a):
            name = field.name
            if name.startswith("__") or name.isupper():  # rosbags: __msgtype__, constants
                continue
            _same(getattr(a, name), getattr(b, name), f"{path}.{name}")
    elif isinstance(a, np.ndarray) or isinstance(a, (list, tuple)):
        a_list, b_list = list(a), list(b)
        assert len(a_list) == len(b_list), path
        for k, (x, y) in enumerate(zip(a_list, b_list)):
            _same(x, y, f"{path}[{k}]")
    elif isinstance(a, (bytes, bytearray)):
        assert bytes(a) == bytes(b), path
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def _check_every_message(msgs):
    """Both readers decode everything and agree; schemas, encodings, QoS are the profile's."""
    assert msgs
    for topic, name, text, enc, ch, m, dec in msgs:
        assert enc == "ros2msg" and ch.message_encoding == "cdr"
        assert "offered_qos_profiles" in ch.metadata and "durability" in ch.metadata["offered_qos_profiles"]
        assert text == JAZZY.generate_msgdef(name, ros_version=2)[0], name
        if name != "visualization_msgs/msg/MarkerArray":  # Jazzy added the ARROW_STRIP constant
            assert text == HUMBLE.generate_msgdef(name, ros_version=2)[0], name
        for store in (HUMBLE, JAZZY):
            _same(store.deserialize_cdr(m.data, name), dec, f"{topic}")
        # round trip: rosbags re-serialises to the same bytes
        assert bytes(JAZZY.serialize_cdr(JAZZY.deserialize_cdr(m.data, name), name)) == m.data


def _compose(frames: dict, child: str):
    """base → child from {child: (parent, 4x4)}; returns (root, 4x4)."""
    T = np.eye(4)
    while child in frames:
        parent, M = frames[child]
        T = M @ T
        child = parent
    return child, T


def _matrix(tr):
    x, y, z, w = tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w
    R = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    M = np.eye(4)
    M[:3, :3] = R
    M[:3, 3] = [tr.translation.x, tr.translation.y, tr.translation.z]
    return M


def test_plan_recording_decodes_with_both_readers(plan_run):
    msgs = _read(plan_run / "plan.mcap")
    assert {t: n for t, n, *_ in msgs} == TOPICS
    _check_every_message(msgs)
    by = {}
    for topic, name, _, _, ch, m, _ in msgs:
        by.setdefault(topic, []).append((m, JAZZY.deserialize_cdr(m.data, name), ch))
    # the URDF, latched
    (m, urdf, ch), = by["/robot_description"]
    assert urdf.data == m2acd.Robot.scr3().urdf_xml
    assert "durability: 1" in ch.metadata["offered_qos_profiles"]  # transient local
    # the trajectory equals the CSV to the last bit, in one message
    csv = _csv(plan_run / "csv" / "joint_trajectory.csv")
    (m, traj, _), = by["/m2acd/joint_trajectory"]
    assert traj.joint_names == [f"joint{k}" for k in range(1, 8)]
    assert len(traj.points) == len(csv)
    for p, row in zip(traj.points, csv):
        assert np.array_equal(p.positions, row[1:8]) and np.array_equal(p.velocities, row[8:15])
        assert p.time_from_start.sec * 10**9 + p.time_from_start.nanosec == round(row[0] * 1e9)
    # /joint_states every 16 ms of the final trajectory, stamped with its clock
    js = by["/joint_states"]
    assert len(js) == len(csv)
    for (m, s, _), row in zip(js, csv):
        assert np.array_equal(s.position, row[1:8])
        assert m.log_time == round(row[0] * 1e9) == s.header.stamp.sec * 10**9 + s.header.stamp.nanosec
    raw = _csv(plan_run / "csv" / "tcp_raw.csv")
    assert len(by["/m2acd/rollout/joint_states"]) == len(raw)
    # /tf_static + /tf compose to the robot's FK of every sample
    robot = m2acd.Robot.scr3()
    (_, static, ch), = by["/tf_static"]
    assert "durability: 1" in ch.metadata["offered_qos_profiles"]
    fixed = {t.child_frame_id: (t.header.frame_id, _matrix(t.transform)) for t in static.transforms}
    assert len(by["/tf"]) == len(csv)
    for (m, tf, _), row in list(zip(by["/tf"], csv))[:: max(1, len(csv) // 10)]:
        frames = dict(fixed)
        frames.update({t.child_frame_id: (t.header.frame_id, _matrix(t.transform)) for t in tf.transforms})
        root, T = _compose(frames, "tcp")
        assert root == "base_link"
        np.testing.assert_allclose(T, robot.fk(row[1:8]), atol=1e-12)
    # markers: raw and smoothed paths equal to the CSVs, target sphere, all in base_link
    (_, markers, _), = by["/m2acd/markers"]
    ns = {mk.ns: mk for mk in markers.markers}
    assert set(ns) == {"tcp_raw", "tcp_smoothed", "target"}
    assert all(mk.header.frame_id == "base_link" for mk in markers.markers)
    pts = np.array([[p.x, p.y, p.z] for p in ns["tcp_raw"].points])
    assert np.array_equal(pts, raw[:, 2:5])
    smooth = _csv(plan_run / "csv" / "tcp_smoothed.csv")
    assert np.array_equal(np.array([[p.x, p.y, p.z] for p in ns["tcp_smoothed"].points]), smooth[:, 1:4])
    assert ns["target"].pose.position.x == float(TARGET[0])


def test_follow_joint_trajectory_goal_serialises_to_the_recorded_trajectory(plan_run):
    goal = yaml.safe_load((plan_run / "yaml" / "joint_trajectory.yaml").read_text())
    # fields of control_msgs/action/FollowJointTrajectory Goal (Humble / Jazzy)
    assert set(goal) <= {"trajectory", "multi_dof_trajectory", "path_tolerance", "goal_tolerance", "goal_time_tolerance"}
    t = goal["trajectory"]
    csv = _csv(plan_run / "csv" / "joint_trajectory.csv")
    assert len(t["points"]) == len(csv)
    for p, row in zip(t["points"], csv):
        # floats stay floats (rosidl refuses ints in float64[]), bit-exact
        assert all(type(v) is float for v in p["positions"] + p["velocities"])
        assert p["positions"] == list(row[1:8]) and p["velocities"] == list(row[8:15])
    # build the message with rosbags' classes from the YAML, serialise, compare with the bag
    T = JAZZY.types
    msg = T["trajectory_msgs/msg/JointTrajectory"](
        header=T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](**t["header"]["stamp"]), frame_id="base_link"
        ),
        joint_names=t["joint_names"],
        points=[
            T["trajectory_msgs/msg/JointTrajectoryPoint"](
                positions=np.array(p["positions"], np.float64),
                velocities=np.array(p["velocities"], np.float64),
                accelerations=np.array(p["accelerations"], np.float64),
                effort=np.array(p["effort"], np.float64),
                time_from_start=T["builtin_interfaces/msg/Duration"](**p["time_from_start"]),
            )
            for p in t["points"]
        ],
    )
    recorded = next(m for topic, *_, m, _ in _read(plan_run / "plan.mcap") if topic == "/m2acd/joint_trajectory")
    assert bytes(JAZZY.serialize_cdr(msg, "trajectory_msgs/msg/JointTrajectory")) == recorded.data


def test_env_recording_is_a_ros2_bag(tmp_path):
    env = ReachEnv(mode="kinematic", max_steps=6, obstacles=[{"center_m": [-0.4, 0.4, 0.1], "half_extents_m": [0.05, 0.04, 0.1]}])
    path = tmp_path / "episode.mcap"
    env.record_mcap(path)
    env.reset(seed=1)
    qs = [env.task.joint_positions_rad.copy()]
    while True:
        *_, te, tr, _ = env.step(np.array([0.5, 0.0, 0.0], np.float32))
        qs.append(env.task.joint_positions_rad.copy())
        if te or tr:
            break
    assert path.exists() and not (tmp_path / "episode.mcap.tmp").exists()
    msgs = _read(path)
    _check_every_message(msgs)
    topics = {t for t, *_ in msgs}
    assert topics == {"/robot_description", "/joint_states", "/tf", "/tf_static", "/m2acd/markers"}
    js = [JAZZY.deserialize_cdr(m.data, n) for t, n, *_, m, _ in msgs if t == "/joint_states"]
    assert len(js) == len(qs)
    for s, q in zip(js, qs):
        assert np.array_equal(s.position, q)
    markers = [JAZZY.deserialize_cdr(m.data, n) for t, n, *_, m, _ in msgs if t == "/m2acd/markers"]
    assert [mk.ns for mk in markers[-1].markers] == ["obstacles", "tcp", "target"]
    with pytest.raises(ValueError, match="profile"):
        env.record_mcap(tmp_path / "x.mcap", profile="ros1")
    env.close()


# --- scene obstacles on /m2acd/markers (`plan --scene`, `motion-plan --mcap`) -------------------

SCENE = ROOT / "tests" / "data" / "ros2_scene.json"
CUBE, SPHERE, CYLINDER, TRIANGLE_LIST = 1, 2, 3, 11  # visualization_msgs/msg/Marker constants


def _rot(q_xyzw):
    x, y, z, w = np.asarray(q_xyzw, float) / np.linalg.norm(q_xyzw)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _expected_obstacle_markers(scene: dict):
    """[(type, scale, position, rotation matrix, points or None)] from the scene file itself:
    a box's scale is its size, a sphere's its diameter, a cylinder's (diameter, diameter,
    height); a capsule is a cylinder between two spheres at ±height/2 along its local z; a
    mesh is a TRIANGLE_LIST of its triangles' vertices (in the mesh frame, scale 1)."""
    out = []
    for o in scene["obstacles"]:
        p = np.array(o["position_m"], float)
        R = _rot(o.get("quaternion_xyzw", [0, 0, 0, 1]))
        t = o["type"]
        if t == "box":
            out.append((CUBE, o["size_m"], p, R, None))
        elif t == "sphere":
            out.append((SPHERE, [2 * o["radius_m"]] * 3, p, R, None))
        elif t == "cylinder":
            d = 2 * o["radius_m"]
            out.append((CYLINDER, [d, d, o["height_m"]], p, R, None))
        elif t == "capsule":
            d, h = 2 * o["radius_m"], o["height_m"]
            out.append((CYLINDER, [d, d, h], p, R, None))
            for end in (-h / 2, h / 2):
                out.append((SPHERE, [d] * 3, p + R @ [0, 0, end], R, None))
        elif t == "mesh":
            v = np.array(o["vertices_m"], float)
            out.append((TRIANGLE_LIST, [1, 1, 1], p, R, v[np.array(o["triangles"]).ravel()]))
        else:
            raise AssertionError(t)
    return out


def _check_obstacle_markers(markers):
    import json

    scene = json.loads(SCENE.read_text())
    got = [mk for mk in markers.markers if mk.ns == "obstacles"]
    want = _expected_obstacle_markers(scene)
    assert len(want) == 7 and len(got) == len(want)
    for k, (mk, (kind, scale, pos, R, points)) in enumerate(zip(got, want)):
        assert mk.header.frame_id == "base_link" and mk.id == k and mk.action == 0
        assert mk.type == kind, (k, mk.type, kind)
        np.testing.assert_allclose([mk.scale.x, mk.scale.y, mk.scale.z], scale, rtol=0, atol=1e-15)
        np.testing.assert_allclose([mk.pose.position.x, mk.pose.position.y, mk.pose.position.z], pos, rtol=0, atol=1e-15)
        o = mk.pose.orientation
        np.testing.assert_allclose(_rot([o.x, o.y, o.z, o.w]), R, rtol=0, atol=1e-12)
        assert abs(np.linalg.norm([o.x, o.y, o.z, o.w]) - 1) < 1e-12
        if points is None:
            assert len(mk.points) == 0
        else:
            assert np.array_equal(np.array([[q.x, q.y, q.z] for q in mk.points]), points)


def _markers_of(path: Path):
    msgs = _read(path)
    _check_every_message(msgs)
    (m, name), = [(m, n) for t, n, *_, m, _ in msgs if t == "/m2acd/markers"]
    return msgs, JAZZY.deserialize_cdr(m.data, name)


def test_plan_with_a_scene_records_its_obstacles(tmp_path):
    binary = _binary()
    cmd = [str(binary), "plan", "--start", *START, "--target", *TARGET, "--scene", str(SCENE)]
    subprocess.run([*cmd, "--out", str(tmp_path / "o"), "--mcap", str(tmp_path / "p.mcap")], check=True, capture_output=True)
    _, markers = _markers_of(tmp_path / "p.mcap")
    _check_obstacle_markers(markers)
    assert [mk.ns for mk in markers.markers][-3:] == ["tcp_raw", "tcp_smoothed", "target"]


def test_motion_plan_recording_is_a_ros2_bag_with_the_scene(tmp_path):
    binary = _binary()
    goal = [0.4, 0.3, 0.2, 0.5, 0.1, 0.3, 0.2]
    cmd = [str(binary), "motion-plan", "--scene", str(SCENE), "--start", "0,0,0,0,0,0,0", "--goal", ",".join(map(str, goal))]
    for run in ("a", "b"):
        subprocess.run([*cmd, "--out", str(tmp_path / run), "--mcap", str(tmp_path / f"{run}.mcap")], check=True, capture_output=True)
    assert (tmp_path / "a.mcap").read_bytes() == (tmp_path / "b.mcap").read_bytes()
    msgs, markers = _markers_of(tmp_path / "a.mcap")
    assert {t: n for t, n, *_ in msgs} == {
        t: n for t, n in TOPICS.items() if t != "/m2acd/rollout/joint_states"
    }
    _check_obstacle_markers(markers)
    robot = m2acd.Robot.scr3()
    ns = {mk.ns: mk for mk in markers.markers}
    assert set(ns) == {"obstacles", "tcp_trajectory", "target"}
    np.testing.assert_allclose(
        [ns["target"].pose.position.x, ns["target"].pose.position.y, ns["target"].pose.position.z],
        robot.fk(goal)[:3, 3],
        rtol=0,
        atol=1e-15,
    )
    csv = _csv(tmp_path / "a" / "joint_trajectory.csv")
    tip = np.array([[p.x, p.y, p.z] for p in ns["tcp_trajectory"].points])
    np.testing.assert_allclose(tip, [robot.fk(row[1:8])[:3, 3] for row in csv], rtol=0, atol=1e-12)
    by = {}
    for topic, name, *_, m, _ in msgs:
        by.setdefault(topic, []).append((m, JAZZY.deserialize_cdr(m.data, name)))
    (_, traj), = by["/m2acd/joint_trajectory"]
    assert len(traj.points) == len(csv) == len(by["/joint_states"]) == len(by["/tf"])
    for p, (m, js), row in zip(traj.points, by["/joint_states"], csv):
        assert np.array_equal(p.positions, row[1:8]) and np.array_equal(p.velocities, row[8:15])
        assert np.array_equal(js.position, row[1:8])
        assert m.log_time == round(row[0] * 1e9)
    (_, static), = by["/tf_static"]
    fixed = {t.child_frame_id: (t.header.frame_id, _matrix(t.transform)) for t in static.transforms}
    for (_, tf), row in list(zip(by["/tf"], csv))[:: max(1, len(csv) // 8)]:
        frames = dict(fixed)
        frames.update({t.child_frame_id: (t.header.frame_id, _matrix(t.transform)) for t in tf.transforms})
        root, T = _compose(frames, "tcp")
        assert root == "base_link"
        np.testing.assert_allclose(T, robot.fk(row[1:8]), atol=1e-12)
