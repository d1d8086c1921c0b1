"""The goal-conditioned variant: the panda-gym / gymnasium-robotics contract, order-1 scales, and
stable-baselines3's HerReplayBuffer working on it unchanged."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import m2acd
from m2acd.envs.goal import GOAL_SCALE_M

GOAL_KIN = "m2acd/SCR3ReachGoalKinematic-v0"


def test_check_env_and_contract():
    from gymnasium.utils.env_checker import check_env

    env = gym.make(GOAL_KIN)
    check_env(env.unwrapped, skip_render_check=True)
    u = env.unwrapped
    obs, info = env.reset(seed=3)
    assert set(obs) == {"observation", "achieved_goal", "desired_goal"}
    rows = []
    for _ in range(60):
        a = env.action_space.sample()
        obs, r, term, trunc, info = env.step(a)
        # the step reward is compute_reward of the step's goals (what HER relabels with)
        assert r == u.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
        # goals are (position − centre) / 0.25 m, from the TCP and target the task reports
        tcp = np.asarray(u.env._task.tcp_position_m)
        np.testing.assert_allclose(obs["achieved_goal"], (tcp - u.goal_center_m) / GOAL_SCALE_M, atol=1e-5)
        d = np.linalg.norm(obs["achieved_goal"] - obs["desired_goal"]) * GOAL_SCALE_M
        np.testing.assert_allclose(d, info["distance_m"], atol=1e-5)
        if abs(d - u.success_radius_m) > 1e-5:
            assert (r == 0.0) == (d <= u.success_radius_m)
        rows.append(np.concatenate([obs["observation"], obs["achieved_goal"], obs["desired_goal"]]))
        if term or trunc:
            obs, _ = env.reset()
    rows = np.asarray(rows)
    assert np.abs(rows).max() < 3.0, np.abs(rows).max(axis=0)


def test_compute_reward_is_vectorised_and_dense_option():
    env = gym.make(GOAL_KIN).unwrapped
    rng = np.random.default_rng(0)
    ag, dg = rng.normal(size=(50, 3)) * 0.05, rng.normal(size=(50, 3)) * 0.05
    batch = env.compute_reward(ag, dg, [{}] * 50)
    assert batch.shape == (50,)
    one = [env.compute_reward(a, d, {}) for a, d in zip(ag, dg)]
    np.testing.assert_array_equal(batch, one)
    dist = np.linalg.norm(ag - dg, axis=1) * GOAL_SCALE_M
    np.testing.assert_array_equal(batch, -(dist > env.success_radius_m).astype(np.float32))
    dense = gym.make(GOAL_KIN, reward_type="dense").unwrapped
    np.testing.assert_allclose(dense.compute_reward(ag, dg, None), -dist / 0.02, rtol=1e-6)
    with pytest.raises(ValueError, match="reward_type"):
        gym.make(GOAL_KIN, reward_type="tsr")


def test_same_seed_same_episode_as_the_plain_env():
    goal = gym.make(GOAL_KIN)
    plain = gym.make("m2acd/SCR3ReachKinematic-v0")
    g, _ = goal.reset(seed=11)
    p, _ = plain.reset(seed=11)
    c = goal.unwrapped.goal_center_m
    np.testing.assert_allclose(g["desired_goal"], (p[17:20] - c) / GOAL_SCALE_M, atol=1e-6)
    np.testing.assert_allclose(g["achieved_goal"], (p[14:17] - c) / GOAL_SCALE_M, atol=1e-6)


def test_sb3_her_runs_unchanged(tmp_path):
    from stable_baselines3 import TD3, HerReplayBuffer

    env = gym.make(GOAL_KIN)
    model = TD3("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer, learning_starts=100, seed=0,
                device="cpu", policy_kwargs={"net_arch": [32, 32]})
    model.learn(300)
    obs, _ = env.reset(seed=0)
    a, _ = model.predict(obs, deterministic=True)
    assert a.shape == (3,)
    assert m2acd.envs.GOAL_KINEMATIC_ENV_ID == GOAL_KIN


def test_clip_to_workspace_keeps_the_tcp_inside():
    """Driving straight down into the table: the default goal env clips the commanded TCP to the
    workspace (less WORKSPACE_MARGIN_M) and never ends the episode by leaving it; with
    clip_to_workspace=False the same actions leave the workspace, as the plain env does."""
    from m2acd.envs.goal import WORKSPACE_MARGIN_M

    down = np.array([0.0, 0.0, -1.0], np.float32)
    for clip in (True, False):
        env = gym.make(GOAL_KIN, clip_to_workspace=clip)
        u = env.unwrapped
        env.reset(seed=5)
        left = False
        for _ in range(100):
            obs, _, term, trunc, info = env.step(down)
            left |= info["left_workspace"]
            if term or trunc:
                break
        z_min = u.task_config()["workspace"]["min_m"][2]
        tcp_z = float(np.asarray(u.env._task.tcp_position_m)[2])
        if clip:
            assert not left and trunc and not term
            assert tcp_z == pytest.approx(z_min + WORKSPACE_MARGIN_M, abs=2e-3)
            # the wrapped env saw the clipped action: the observation's previous action is 0 in z
            assert obs["observation"][-1] == pytest.approx(0.0, abs=0.1)
        else:
            assert left and term and tcp_z < z_min


def test_clipped_action_is_the_action_away_from_the_boundary():
    env = gym.make(GOAL_KIN).unwrapped
    env.reset(seed=2)
    rng = np.random.default_rng(1)
    for _ in range(20):
        a = rng.uniform(-1, 1, 3).astype(np.float32)
        np.testing.assert_allclose(env.clipped_action(a), a, atol=1e-6)
    np.testing.assert_allclose(env.clipped_action(np.array([3.0, -3.0, 0.0])), [1.0, -1.0, 0.0], atol=1e-6)
