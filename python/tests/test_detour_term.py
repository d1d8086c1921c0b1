"""The reward's optional detour term (``detour_weight``, ``crates/sim/src/detour.rs``) from
Python: off by default, validated, reported in ``info["reward_terms"]["detour"]``, and a
potential difference: over an episode its sum is what the TCP's detour at the start and at the
end say."""

import gymnasium as gym
import numpy as np
import pytest

import m2acd
from m2acd.envs import make_task_config

KIN = "m2acd/SCR3ReachObstaclesKinematic-v0"


def test_off_by_default():
    cfg = make_task_config("obstacles")
    assert cfg["reward"]["detour_weight"] == 0.0
    env = gym.make(KIN)
    env.reset(options={"problem": {"family": "wall", "seed": m2acd.TEST_SEED_OFFSET}})
    _, _, _, _, info = env.step(np.array([1.0, 0.0, 0.0], dtype=np.float32))
    assert info["reward_terms"]["detour"] == 0.0


@pytest.mark.parametrize(
    "name, value",
    [("detour_weight", -0.5), ("detour_cell_m", 0.001), ("detour_probe_radius_m", -0.2), ("detour_margin_m", -1.0)],
)
def test_bad_values_raise_value_error_naming_them(name, value):
    with pytest.raises(ValueError, match=name):
        gym.make(KIN, **{name: value})


def test_the_dense_reward_refuses_it():
    with pytest.raises(ValueError, match="detour_weight"):
        gym.make(KIN, reward="dense", detour_weight=1.0)


def test_on_a_wall_going_up_and_over_is_paid_and_the_sum_telescopes():
    """The straight line into a wall earns TSR's progress; the same steps with the term on
    lose it again where the way round grows, and the term's sum over the episode is
    ``(δ_start − δ_end) / approach_scale_m`` (the task's own detour before and after)."""
    env = gym.make(KIN, detour_weight=1.0, safety_filter={})
    task = env.unwrapped.task
    sums, detours = [], []
    for seed in range(3):
        env.reset(options={"problem": {"family": "wall", "seed": m2acd.TEST_SEED_OFFSET + seed}})
        start = task.detour_m
        total = 0.0
        for _ in range(25):
            _, _, term, trunc, info = env.step(np.array([0.0, 0.0, 1.0], dtype=np.float32))
            total += info["reward_terms"]["detour"]
            if term or trunc:
                break
        sums.append(total)
        detours.append((start - task.detour_m) / 0.02)
        assert start >= 0.0
    np.testing.assert_allclose(sums, detours, rtol=0, atol=1e-9)
    assert any(abs(s) > 0.1 for s in sums), sums
