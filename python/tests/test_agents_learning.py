"""Learning is real: every algorithm reaches ≥ 90 % eval success on the easy reach config."""

from __future__ import annotations

import pytest

from m2acd.agents import ALGORITHMS
from m2acd.agents.loop import TrainConfig, train

import test_agents_standin as standin

#: env steps per algorithm on the easy config (targets within 0.1 m of the start)
BUDGET = {"m2acd": 2500, "td3": 3000, "darc": 2500, "ddpg": 3000}


@pytest.mark.slow
@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_learns_the_easy_reach(tmp_path, algo):
    cfg = TrainConfig(
        algo=algo, seed=0, total_steps=BUDGET[algo], num_envs=4, env_id=standin.FULL_ID,
        env_kwargs={"reward": "tsr", "max_target_distance_m": 0.1}, eval_interval=0, eval_episodes=200,
        checkpoint_interval=10**9, tensorboard=False,
    )
    res = train(cfg, tmp_path / algo, progress=False, export=False)
    assert res.final["success_rate"] >= 0.9, res.final
