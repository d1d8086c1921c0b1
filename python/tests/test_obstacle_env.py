"""The obstacle-aware reach envs (issue 13): scene families, the encoding, reset options."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import m2acd
from m2acd.envs import OBSTACLE_OBSERVATION_NAMES, OBSERVATION_NAMES

KIN = "m2acd/SCR3ReachObstaclesKinematic-v0"


def test_check_env_passes_and_the_observation_has_the_encoding():
    env = gym.make(KIN)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert obs.shape == (42,)
    assert env.unwrapped.task.observation_names == list(OBSERVATION_NAMES + OBSTACLE_OBSERVATION_NAMES)
    assert info["family"] in m2acd.SCENE_FAMILIES
    assert 0 <= info["problem_seed"] < m2acd.TEST_SEED_OFFSET
    assert env.observation_space.contains(obs)
    # Episodes are scenes: a collision ends them, the straight line mostly collides.
    cfg = env.unwrapped.task_config()
    assert cfg["terminate_on_collision"] and cfg["check_motion"] and cfg["obstacle_observation"]


def test_generate_problem_is_deterministic_and_rejects_bad_input():
    a = m2acd.generate_problem("bin", 7)
    b = m2acd.generate_problem("bin", 7)
    assert a["json"] == b["json"]
    assert a["target_m"] != m2acd.generate_problem("bin", 8)["target_m"]
    assert m2acd.generate_problem("bin", 7, test=True)["seed"] == 7 + m2acd.TEST_SEED_OFFSET
    assert len(a["scene"]) == 5, "a bin is a floor and four walls"
    with pytest.raises(ValueError, match="kitchen"):
        m2acd.generate_problem("kitchen", 0)
    with pytest.raises(ValueError, match="seed"):
        m2acd.generate_problem("bin", -1)


def test_reset_takes_a_problem_or_any_scene():
    env = gym.make(KIN)
    p = m2acd.generate_problem("wall", 2)
    obs, info = env.reset(options={"problem": {"family": "wall", "seed": 2}})
    assert info["family"] == "wall" and info["problem_seed"] == 2
    np.testing.assert_allclose(obs[17:20], p["target_m"], atol=1e-6)
    # The TCP clearance is the wall's distance: within range, the vector as long as it.
    i = OBSERVATION_NAMES.__len__()
    near, clear = obs[i : i + 3], obs[i + 3]
    assert 0 < clear < 0.3
    assert abs(np.linalg.norm(near) - clear) < 1e-5

    # Any scene: a dict of our format, drawn start and target free among it.
    sphere = {"type": "sphere", "radius_m": 0.05, "position_m": [0.45, 0.0, 0.3]}
    obs, info = env.reset(seed=5, options={"scene": {"obstacles": [sphere]}})
    assert "family" not in info
    assert len(env.unwrapped.task.scene) == 1
    tcp = obs[14:17]
    d = np.linalg.norm(tcp - np.array([0.45, 0.0, 0.3])) - 0.05
    assert abs(obs[i + 3] - min(d, 0.3)) < 1e-5
    # ... with a given start and target.
    q = p["start_q_rad"]
    obs, _ = env.reset(options={"scene": m2acd.Scene(obstacles=[sphere]), "start_q_rad": q, "target_m": p["target_m"]})
    np.testing.assert_allclose(env.unwrapped.task.joint_positions_rad, q)
    with pytest.raises(ValueError, match="problem"):
        env.reset(options={"problem": {"family": "wall"}})
    with pytest.raises(ValueError, match="scene"):
        env.reset(options={"scene": 3})
    with pytest.raises(ValueError, match="unknown"):
        env.reset(options={"room": 1})


def test_straight_line_collides_and_a_contact_ends_the_episode():
    env = gym.make(KIN)
    ended_by_contact = 0
    for seed in range(6):
        obs, info = env.reset(options={"problem": {"family": "wall", "seed": seed}})
        while True:
            d = obs[20:23]
            a = d / max(np.abs(d).max(), 0.02)
            obs, r, term, trunc, info = env.step(a.astype(np.float32))
            if term or trunc:
                break
        if info["collided"]:
            assert term and not info["is_success"]
            assert info["reward_terms"]["collision"] < 0
            ended_by_contact += 1
    assert ended_by_contact >= 5


def test_vector_env_matches_single_envs():
    vec = gym.make_vec(KIN, num_envs=2, vectorization_mode="vector_entry_point")
    obs, _ = vec.reset(seed=10)
    assert obs.shape == (2, 42)
    singles = [gym.make(KIN) for _ in range(2)]
    for i, e in enumerate(singles):
        o, _ = e.reset(seed=10 + i)
        np.testing.assert_array_equal(o, obs[i])
    a = np.array([[0.2, -0.1, 0.3], [0.0, 0.5, -0.2]], np.float32)
    obs, *_ = vec.step(a)
    for i, e in enumerate(singles):
        o, *_ = e.step(a[i])
        np.testing.assert_array_equal(o, obs[i])


def test_training_evaluates_on_the_held_out_split_and_exports_the_encoding_names():
    from m2acd.agents.loop import env_metadata, eval_env_kwargs, make_vec_env

    env = make_vec_env(KIN, 1, {"scene_families": ["bin"]})
    assert eval_env_kwargs(env, {"scene_families": ["bin"]}) == {"scene_families": ["bin"], "scene_split": "test"}
    meta = env_metadata(KIN, {}, 42, env)
    assert meta["observation_names"] == list(OBSERVATION_NAMES + OBSTACLE_OBSERVATION_NAMES)
    free = make_vec_env("m2acd/SCR3ReachKinematic-v0", 1, {})
    assert eval_env_kwargs(free, {}) == {}
    single = gym.make(KIN, scene_split="test")
    _, info = single.reset(seed=1)
    assert info["problem_seed"] >= m2acd.TEST_SEED_OFFSET


@pytest.mark.slow
def test_a_short_training_run_learns_on_the_bin_family(tmp_path):
    """5,000 env steps of M2ACD on the bin family against the same agent untrained, both
    evaluated by the training loop on the same 50 held-out problems: the trained policy ends
    much nearer its targets and earns more (measured: final distance 0.21 m against 0.72 m,
    return 22 against −5; success is still rare at this budget, 2 of 50, so it is not asserted)."""
    from m2acd.agents.loop import TrainConfig, train

    def run(steps: int, name: str) -> dict:
        cfg = TrainConfig(algo="m2acd", seed=0, total_steps=steps, num_envs=4, env_id=KIN,
                          env_kwargs={"scene_families": ["bin"]}, eval_interval=steps, eval_episodes=50,
                          checkpoint_interval=10**9, tensorboard=False)
        return train(cfg, tmp_path / name, progress=False, export=False).evals[-1]

    untrained = run(8, "untrained")  # fewer steps than learning_starts: no update
    trained = run(5000, "trained")
    assert trained["mean_final_distance_m"] < 0.5 * untrained["mean_final_distance_m"], (trained, untrained)
    assert trained["mean_return"] > untrained["mean_return"] + 10.0, (trained, untrained)
