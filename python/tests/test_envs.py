"""m2acd.envs: gymnasium checks, seeding, vector env = N single envs, options, rendering, MCAP,
and stable-baselines3 on our env."""

from __future__ import annotations

import json
import warnings

import gymnasium as gym
import numpy as np
import pytest

import m2acd
import m2acd.envs as envs
from m2acd.envs import KINEMATIC_ENV_ID, ENV_ID, ReachEnv, ReachVectorEnv

IDS = [ENV_ID, KINEMATIC_ENV_ID]


def _policy(obs: np.ndarray, step_m: float = 0.02) -> np.ndarray:
    """Straight at the target (the delta_x/y/z components), saturated."""
    delta = obs[..., 20:23]
    return np.clip(delta / step_m, -1.0, 1.0).astype(np.float32)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_passes_without_warnings(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    env.close()
    assert [str(w.message) for w in caught] == []


def test_registration_contract():
    assert envs.OBSERVATION_NAMES[:2] == ("q1", "q2") and len(envs.OBSERVATION_NAMES) == 26
    assert envs.OBSERVATION_NAMES[20:23] == ("delta_x", "delta_y", "delta_z")
    env = gym.make(KINEMATIC_ENV_ID, reward="dense", max_steps=7, success_radius_m=0.02,
                   min_target_distance_m=0.05, max_target_distance_m=0.1, r_min_m=0.02)
    cfg = env.unwrapped.task_config()
    assert cfg["mode"] == "kinematic" and cfg["reward"]["kind"] == "dense"
    assert cfg["max_steps"] == 7 and cfg["success_radius_m"] == 0.02 and cfg["reward"]["r_min_m"] == 0.02
    assert cfg["max_target_distance_m"] == 0.1
    json.dumps(cfg)  # plain JSON
    # The URDF the env's robot carries is the robot it models: parsed independently, its movable
    # joints and their limits are the ones the kinematics reports.
    import xml.etree.ElementTree as ET

    robot = m2acd.Robot.scr3()
    root = ET.fromstring(robot.urdf_xml)
    movable = [j for j in root.iter("joint") if j.get("type") in ("revolute", "prismatic")]
    assert [j.get("name") for j in movable] == list(robot.joint_names) and len(movable) == 7
    lo, hi = robot.joint_limits
    np.testing.assert_allclose([float(j.find("limit").get("lower")) for j in movable], lo, rtol=0, atol=1e-12)
    np.testing.assert_allclose([float(j.find("limit").get("upper")) for j in movable], hi, rtol=0, atol=1e-12)
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (26,) and info["is_success"] is False
    for k in range(7):
        obs, r, term, trunc, info = env.step(np.zeros(3, np.float32))
        if term:
            break
    assert trunc or term
    assert isinstance(r, float) and set(info) >= {"is_success", "distance_m", "collided", "reward_terms"}
    assert gym.make(ENV_ID).unwrapped.task_config()["mode"] == "dynamic"


def test_seeded_reset_reproduces_the_episode_exactly():
    env = ReachEnv()
    actions = np.random.default_rng(0).uniform(-1, 1, (15, 3)).astype(np.float32)

    def run(seed):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for a in actions:
            o, r, te, tr, _ = env.step(a)
            out.append(np.append(o, [r, te, tr]))
            if te or tr:
                break
        return out

    a, b = run(11), run(11)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    c = run(12)
    assert not np.array_equal(a[0], c[0])
    # unseeded resets continue the seeded stream deterministically
    env.reset(seed=3)
    o1 = env.reset()[0]
    env.reset(seed=3)
    o2 = env.reset()[0]
    np.testing.assert_array_equal(o1, o2)


def test_vector_env_equals_single_envs_across_autoresets():
    n, steps, max_steps = 4, 40, 12
    vec = gym.make_vec(KINEMATIC_ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", max_steps=max_steps)
    assert isinstance(vec.unwrapped, ReachVectorEnv) and isinstance(vec, gym.vector.VectorEnv)
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    singles = [ReachEnv(mode="kinematic", max_steps=max_steps) for _ in range(n)]
    rng = np.random.default_rng(1)
    vobs, _ = vec.reset(seed=100)
    sobs = np.stack([e.reset(seed=100 + i)[0] for i, e in enumerate(singles)])
    np.testing.assert_array_equal(vobs, sobs)
    done = np.zeros(n, bool)
    ended = 0
    for _ in range(steps):
        act = np.where(rng.random((n, 1)) < 0.5, _policy(vobs), rng.uniform(-1, 1, (n, 3))).astype(np.float32)
        vobs, vr, vte, vtr, vinfo = vec.step(act)
        for i, e in enumerate(singles):
            if done[i]:
                o, r, te, tr = e.reset()[0], 0.0, False, False
                assert vinfo["autoreset"][i]
            else:
                o, r, te, tr, info = e.step(act[i])
                assert vinfo["is_success"][i] == info["is_success"]
            np.testing.assert_array_equal(vobs[i], o)
            assert (vr[i], vte[i], vtr[i]) == (np.float32(r), te, tr)
        done = vte | vtr
        ended += int(done.sum())
    assert ended >= n  # every sub-env went through at least one autoreset
    vec.close()


def test_vector_env_returns_fresh_arrays_and_validates():
    vec = ReachVectorEnv(3, mode="kinematic")
    o0, _ = vec.reset(seed=0)
    o1, r1, *_ = vec.step(np.zeros((3, 3), np.float32))
    o2, r2, *_ = vec.step(np.zeros((3, 3)))  # float64 accepted
    assert o1.dtype == np.float32 and r1.dtype == np.float32 and o1.shape == (3, 26)
    assert not np.shares_memory(o1, o2) and not np.shares_memory(r1, r2) and not np.shares_memory(o0, o1)
    with pytest.raises(ValueError, match=r"actions: expected shape \(3, 3\), got \(2, 3\)"):
        vec.step(np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"actions: contains a non-finite"):
        vec.step(np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match=r"seed: expected an int or 3 seeds"):
        vec.reset(seed=[1, 2])
    a, _ = vec.reset(seed=[7, 8, 9])
    b, _ = vec.reset(seed=7)
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="num_envs"):
        ReachVectorEnv(0)
    assert vec.link_poses(2).shape == (len(m2acd.Robot.scr3().link_names), 4, 4)
    for bad in (3, -1):
        with pytest.raises(ValueError, match="index"):
            vec.link_poses(bad)


def test_straight_line_policy_reaches_and_reports_success():
    env = ReachEnv(mode="kinematic", max_target_distance_m=0.15)
    successes = 0
    for ep in range(5):
        obs, _ = env.reset(seed=ep)
        for _ in range(100):
            obs, r, te, tr, info = env.step(_policy(obs))
            if te or tr:
                break
        successes += bool(te and info["is_success"])
        if te and info["is_success"]:
            assert info["distance_m"] <= env.task_config()["success_radius_m"]
    assert successes >= 3


def test_reset_to_options_and_bad_input():
    env = ReachEnv(mode="kinematic")
    env.reset(seed=0)
    q = env.task.joint_positions_rad
    target = env.task.tcp_position_m + np.array([0.05, 0.0, 0.0])
    obs, _ = env.reset(options={"start_q_rad": q, "target_m": target})
    np.testing.assert_allclose(obs[17:20], target, atol=1e-6)
    np.testing.assert_allclose(obs[:7], q, atol=1e-6)
    with pytest.raises(ValueError, match=r"action: expected shape \(3,\), got \(4,\)"):
        env.step(np.zeros(4))
    with pytest.raises(ValueError, match=r"action: contains a non-finite value \(inf\)"):
        env.step([0.0, np.inf, 0.0])
    with pytest.raises(ValueError, match="success_radius_m"):
        ReachEnv(success_radius_m=-1.0)
    with pytest.raises(ValueError, match="max_steps"):
        ReachEnv(max_steps=0)
    with pytest.raises(ValueError, match="no_such_option: unknown task option"):
        ReachEnv(no_such_option=1)
    with pytest.raises(ValueError, match="reward"):
        ReachEnv(reward="shaped")
    with pytest.raises(ValueError, match="robot"):
        ReachEnv(robot="ur5")
    with pytest.raises(ValueError, match="gravity_m_s2: expected a finite number"):
        ReachEnv(gravity_m_s2=float("nan"))
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"target_m": target})


def test_reward_options_change_the_reward():
    rewards = {}
    for kind in ("tsr", "dense", "sparse"):
        env = ReachEnv(mode="kinematic", reward=kind)
        env.reset(seed=4)
        rewards[kind] = env.step(np.array([0.3, -0.2, 0.1], np.float32))[1]
    assert rewards["sparse"] == -1.0
    assert rewards["dense"] < 0.0
    assert len(set(rewards.values())) == 3
    a = ReachEnv(mode="kinematic", success_bonus=5.0, timeout_penalty=-2.0, max_steps=2)
    a.reset(seed=4)
    a.step(np.zeros(3))
    *_, tr, info = a.step(np.zeros(3))
    assert tr and info["reward_terms"]["terminal"] == -2.0


def test_rgb_array_render_draws_the_arm_and_target():
    env = gym.make(KINEMATIC_ENV_ID, render_mode="rgb_array")
    obs, _ = env.reset(seed=2)
    f0 = env.render()
    assert f0.dtype == np.uint8 and f0.ndim == 3 and f0.shape[2] == 3 and f0.shape[0] >= 200
    red = (f0[..., 0] > 180) & (f0[..., 1] < 120) & (f0[..., 2] < 120)
    blue = (f0[..., 2] > 150) & (f0[..., 0] < 80)
    assert red.sum() > 20 and blue.sum() > 100
    for _ in range(5):
        obs, *_ = env.step(np.array([1.0, 1.0, -1.0], np.float32))
    f1 = env.render()
    assert f1.shape == f0.shape and (f1 != f0).any(axis=2).sum() > 100
    assert ReachEnv().render() is None
    env.close()


def test_record_mcap_saves_the_episode(tmp_path):
    from mcap.reader import make_reader

    env = ReachEnv(mode="kinematic", max_steps=6)
    path = tmp_path / "episode.mcap"
    env.record_mcap(path, profile="json")  # before reset: records the next episode
    env.reset(seed=1)
    steps = 0
    while True:
        steps += 1
        *_, te, tr, _ = env.step(np.array([0.5, 0.0, 0.0], np.float32))
        if te or tr:
            break
    assert path.exists() and not (tmp_path / "episode.mcap.tmp").exists()
    with open(path, "rb") as f:
        msgs = [(ch.topic, sch.name, json.loads(m.data)) for sch, ch, m in make_reader(f).iter_messages()]
    topics = {t for t, _, _ in msgs}
    assert {"/tf", "/tcp", "/target", "/joint_states", "/step"} <= topics
    step_msgs = [p for t, _, p in msgs if t == "/step"]
    assert len(step_msgs) == steps + 1 and step_msgs[-1]["step"] == steps
    assert step_msgs[1]["action"] == [0.5, 0.0, 0.0]
    assert any(s == "foxglove.FrameTransforms" for _, s, _ in msgs)
    # mid-episode recording, finished by close()
    env.reset(seed=2)
    env.step(np.zeros(3))
    p2 = tmp_path / "mid.mcap"
    env.record_mcap(p2)  # the default ROS 2 profile (decoded in test_ros2_recording.py)
    env.step(np.zeros(3))
    assert not p2.exists()
    env.close()
    assert p2.exists()


def test_step_from_threads_releases_the_gil_and_stays_deterministic():
    import threading

    def run(out, k):
        v = ReachVectorEnv(2, mode="kinematic")
        obs, _ = v.reset(seed=5)
        for _ in range(10):
            obs, *_ = v.step(_policy(obs))
        out[k] = obs

    out = [None, None]
    ts = [threading.Thread(target=run, args=(out, k)) for k in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    np.testing.assert_array_equal(out[0], out[1])


def test_stable_baselines3_checker_and_td3_learn():
    from stable_baselines3 import TD3
    from stable_baselines3.common.env_checker import check_env

    env = ReachEnv(mode="kinematic")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, warn=True)
    assert [str(w.message) for w in caught if "m2acd" in str(w.filename) or "stable_baselines3" in str(w.filename)] == []
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # small nets on a shared 2-core box: one thread is ~5x faster
    try:
        model = TD3("MlpPolicy", env, policy_kwargs={"net_arch": [64, 64]}, learning_starts=100, seed=0, device="cpu")
        model.learn(1000)
    finally:
        torch.set_num_threads(threads)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (3,) and np.all(np.abs(action) <= 1.0)
