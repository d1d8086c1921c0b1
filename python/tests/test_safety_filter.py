"""The obstacle env's optional safety filter (``safety_filter``, ``crates/sim/src/safety.rs``) from
Python: the option, its validation, ``info["safety_filtered"]``, and its effect on a policy that
runs straight into the obstacles, measured with an independent clearance query."""

import gymnasium as gym
import numpy as np
import pytest

import m2acd
from m2acd.envs import make_task_config

KIN = "m2acd/SCR3ReachObstaclesKinematic-v0"


def _straight(obs):
    d = obs[20:23]
    return (d / max(0.02, np.abs(d).max())).astype(np.float32)


def test_off_by_default_and_defaults_filled_in():
    assert make_task_config("obstacles")["safety_filter"] is None
    cfg = make_task_config("obstacles", safety_filter={"gain": 0.25})
    assert cfg["safety_filter"] == {"margin_m": 0.005, "gain": 0.25, "active_m": 0.06, "probe_m": 0.002}


@pytest.mark.parametrize(
    "filt, field",
    [
        ({"gain": 0.0}, "gain"),
        ({"gain": 1.5}, "gain"),
        ({"margin_m": -0.01}, "margin_m"),
        ({"active_m": 0.001}, "active_m"),
        ({"probe_m": 0.0}, "probe_m"),
        ({"margin": 0.01}, "margin"),
    ],
)
def test_bad_parameters_raise_value_error_naming_them(filt, field):
    with pytest.raises(ValueError, match=field):
        gym.make(KIN, safety_filter=filt)


def _episode(env, family, seed):
    """The straight line on one held-out problem: (collided, the smallest clearance of the
    arm to the obstacles and the table along the way by the scene's own CollisionModel, steps
    the filter changed)."""
    obs, _ = env.reset(options={"problem": {"family": family, "seed": m2acd.TEST_SEED_OFFSET + seed}})
    task = env.unwrapped.task
    model = m2acd.CollisionModel(env.unwrapped.robot, task.scene)
    lowest, filtered = np.inf, 0
    while True:
        obs, _, term, trunc, info = env.step(_straight(obs))
        lowest = min(lowest, model.min_distance(np.array(task.joint_positions_rad))[0])
        filtered += info["safety_filtered"]
        if term or trunc:
            return info["collided"], lowest, filtered


def test_the_straight_line_hits_the_wall_without_the_filter_and_slides_with_it():
    off, on = gym.make(KIN), gym.make(KIN, safety_filter={})
    hit_off = [_episode(off, "wall", s) for s in range(4)]
    hit_on = [_episode(on, "wall", s) for s in range(4)]
    assert sum(h for h, _, _ in hit_off) >= 3, hit_off
    assert all(f == 0 for _, _, f in hit_off)
    # With the filter: no contact, and the independently measured clearance stays positive.
    assert not any(h for h, _, _ in hit_on), hit_on
    assert all(low > 0.0 for _, low, _ in hit_on), hit_on
    # Where the straight line hit the wall, the filter changed steps to keep it off.
    assert all(on_[2] > 0 for off_, on_ in zip(hit_off, hit_on) if off_[0]), (hit_off, hit_on)


def test_the_vector_env_reports_the_filter_per_env():
    """The vector env (what training steps) says per env when the filter changed the step: the
    straight line in 4 envs of blocked problems gets filtered, and never without the filter."""
    counts = {}
    for name, kwargs in (("off", {}), ("on", {"safety_filter": {}})):
        vec = gym.make_vec(KIN, num_envs=4, vectorization_mode="vector_entry_point", **kwargs)
        obs, _ = vec.reset(seed=7)
        n = np.zeros(4, dtype=int)
        for _ in range(60):
            obs, _, _, _, info = vec.step(np.stack([_straight(o) for o in obs]))
            assert info["safety_filtered"].shape == (4,) and info["_safety_filtered"].all()
            n += info["safety_filtered"]
        counts[name] = n
        vec.close()
    assert counts["off"].sum() == 0 and counts["on"].sum() > 0, counts
