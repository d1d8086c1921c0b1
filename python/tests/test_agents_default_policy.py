"""The committed default policy (``policies/default``): the paper's Fig. 10 task and random episodes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

POLICY = Path(__file__).resolve().parents[2] / "policies" / "default"
FIG10_START_M = np.array([0.544768059, 0.022876087, 0.47057345])
FIG10_TARGET_M = np.array([0.646975827, 0.026603052, 0.04075532])


#: The reach task's home joints (m2acd-sim ``ReachTask``), whose tool-down orientation it keeps.
HOME_Q_RAD = np.array([0.0, 0.5, 0.0, 1.6, 0.0, np.pi - 2.1, 0.0])


def fig10_start_q(robot) -> np.ndarray:
    """Joint angles that put the TCP at the Fig. 10 start with the home tool orientation."""
    limits = robot.joint_limits
    lo, hi = limits() if callable(limits) else limits
    q0 = np.clip(HOME_Q_RAD, lo, hi)
    pose = np.array(robot.fk(q0))
    pose[:3, 3] = FIG10_START_M
    return np.asarray(robot.ik(pose, q0, position_tolerance_m=1e-7, rotation_tolerance_rad=1e-6).q)


def run_fig10(policy, mode: str) -> tuple[bool, int, float]:
    import m2acd
    from m2acd.envs import ReachEnv

    cfg = dict(policy.meta["env"]["kwargs"])
    cfg["mode"] = mode
    env = ReachEnv(**cfg)
    robot = getattr(m2acd, "Robot", None) or m2acd._native.Robot
    obs, _ = env.reset(options={"start_q_rad": fig10_start_q(robot.scr3()), "target_m": FIG10_TARGET_M})
    np.testing.assert_allclose(obs[14:17], FIG10_START_M, atol=1e-4)
    for t in range(1, 101):
        obs, _, term, trunc, info = env.step(policy.act(obs))
        if term or trunc:
            return bool(info["is_success"]), t, float(np.linalg.norm(obs[20:23]))
    return False, 100, float(np.linalg.norm(obs[20:23]))


@pytest.fixture(scope="module")
def policy():
    import m2acd
    from m2acd.envs import OBSERVATION_NAMES
    from m2acd.export import load_policy, urdf_sha256

    robot = (getattr(m2acd, "Robot", None) or m2acd._native.Robot).scr3()
    return load_policy(POLICY, robot="scr3", observation_names=list(OBSERVATION_NAMES),
                       urdf_sha256=urdf_sha256(robot.urdf_xml))


def test_default_policy_metadata(policy):
    meta = json.loads((POLICY / "policy.json").read_text())
    assert meta["algorithm"] == "m2acd" and meta["acting"] == "m2acd-eq8"
    assert meta["training"]["commit"] != "unknown"
    size = sum(f.stat().st_size for f in POLICY.iterdir())
    assert size <= 5 * 1024 * 1024


@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_default_policy_solves_the_fig10_task(policy, mode):
    ok, steps, dist = run_fig10(policy, mode)
    assert ok, f"{mode}: not reached after {steps} steps, {dist * 1000:.1f} mm left"


@pytest.mark.slow
def test_default_policy_succeeds_on_random_episodes(policy):
    from m2acd.evaluate import evaluate_policy

    res = evaluate_policy(POLICY, episodes=200, num_envs=50)
    assert res.success_rate >= 0.95, res
    # policy.json's own figure (measured at training time on other seeds) is honest: within
    # 5 points of what 200 held-out episodes measure here.
    claimed = json.loads((POLICY / "policy.json").read_text())["training"]["eval_success"]
    assert abs(claimed - res.success_rate) <= 0.05, (claimed, res)
