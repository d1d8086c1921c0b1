"""Learning is real: every algorithm reaches ≥ 90 % eval success on the easy reach config.

The real env (``m2acd/SCR3ReachKinematic-v0``, the rapier world with joints set directly) with
targets within 0.1 m of the start; 200 held-out evaluation episodes at the end of training.
"""

from __future__ import annotations

import pytest

from m2acd.agents import ALGORITHMS
from m2acd.agents.loop import TrainConfig, train

EASY = {"reward": "tsr", "max_target_distance_m": 0.1}
#: env steps per algorithm on the easy config
BUDGET = {"m2acd": 3000, "td3": 5000, "darc": 3000, "ddpg": 7000}


@pytest.mark.slow
@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_learns_the_easy_reach(tmp_path, algo):
    cfg = TrainConfig(
        algo=algo, seed=0, total_steps=BUDGET[algo], num_envs=4, env_id="m2acd/SCR3ReachKinematic-v0",
        env_kwargs=EASY, eval_interval=0, eval_episodes=200, eval_num_envs=50, checkpoint_interval=10**9,
        tensorboard=False,
    )
    res = train(cfg, tmp_path / algo, progress=False, export=False)
    assert res.final["success_rate"] >= 0.9, res.final
