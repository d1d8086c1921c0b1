"""The reward's optional clearance term of the obstacle env (issue 13's ablation), from Python:
the keyword options, their validation, the info it reports, the training entry points."""

import gymnasium as gym
import numpy as np
import pytest

from m2acd.envs import make_task_config

KIN = "m2acd/SCR3ReachObstaclesKinematic-v0"


def _straight(obs):
    d = obs[20:23]
    return (d / max(0.02, np.abs(d).max())).astype(np.float32)


def test_defaults_are_off_and_the_options_reach_the_task():
    cfg = make_task_config("obstacles")
    assert cfg["reward"]["clearance_weight"] == 0.0 and cfg["reward"]["clearance_margin_m"] == 0.05
    on = make_task_config("obstacles", clearance_weight=0.1, clearance_margin_m=0.03)
    assert on["reward"]["clearance_weight"] == 0.1 and on["reward"]["clearance_margin_m"] == 0.03
    env = gym.make(KIN, clearance_weight=0.1)
    assert env.unwrapped.task_config()["reward"]["clearance_weight"] == 0.1


@pytest.mark.parametrize(
    "options, field",
    [
        ({"clearance_margin_m": -0.05}, "clearance_margin_m"),
        ({"clearance_margin_m": 0.0}, "clearance_margin_m"),
        ({"clearance_margin_m": float("nan")}, "clearance_margin_m"),
        ({"clearance_weight": float("nan")}, "clearance_weight"),
        ({"clearance_weight": -0.1}, "clearance_weight"),
        ({"clearance_weight": 0.1, "reward": "dense"}, "clearance_weight"),
    ],
)
def test_bad_values_are_rejected_naming_the_field(options, field):
    with pytest.raises(ValueError, match=field):
        make_task_config("obstacles", **options)


def test_the_term_is_reported_and_added_to_the_reward():
    w, m = 0.3, 0.05
    on = gym.make(KIN, clearance_weight=w, clearance_margin_m=m)
    off = gym.make(KIN)
    near = 0
    for seed in range(3):
        problem = {"problem": {"family": "wall", "seed": seed}}
        o_on, _ = on.reset(options=problem)
        o_off, _ = off.reset(options=problem)
        for _ in range(200):
            a = _straight(o_on)
            o_on, r_on, term, trunc, i_on = on.step(a)
            o_off, r_off, _, _, i_off = off.step(a)
            np.testing.assert_array_equal(o_on, o_off)
            assert "clearance_m" not in i_off and i_off["reward_terms"]["clearance"] == 0.0
            c, t = i_on["clearance_m"], i_on["reward_terms"]["clearance"]
            assert 0.0 <= c <= m
            assert t == pytest.approx(-w * max(0.0, 1.0 - c / m), abs=1e-12)
            assert i_on["reward_terms"]["total"] == i_off["reward_terms"]["total"] + t
            near += c < m
            if term or trunc:
                break
    assert near > 0, "the straight line to a wall's far side passes near it"


def test_train_and_compare_pass_the_option_through_env_kwargs():
    from m2acd.agents.loop import make_vec_env
    from m2acd.compare import job_config

    job = dict(algo="m2acd", reward="tsr", seed=0, steps=100, num_envs=2, env_id=KIN,
               env_kwargs={"clearance_weight": 0.2}, eval_interval=0, eval_episodes=1, out="unused")
    cfg = job_config(job)
    assert cfg.env_kwargs == {"clearance_weight": 0.2, "reward": "tsr"}
    venv = make_vec_env(KIN, 2, cfg.env_kwargs)
    try:
        venv.reset(seed=0)
        _, rewards, *_ = venv.step(np.zeros((2, 3), np.float32))
        assert np.all(np.isfinite(rewards))
        base = venv.unwrapped if hasattr(venv, "unwrapped") else venv
        if hasattr(base, "task_config"):
            assert base.task_config()["reward"]["clearance_weight"] == 0.2
    finally:
        venv.close()
