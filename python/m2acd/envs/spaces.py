"""The observation and action spaces of the reach envs.

Action: ``Box(−1, 1, (3,), float32)``, the normalised Cartesian TCP displacement (times
``max_step_m`` per axis). Observation: ``Box(low, high, (26,) or (42,), float32)`` with loose but finite
physical bounds (gymnasium's checker flags infinite ones): joint angles within the limits
± 0.2 rad (continuous joints ± 4π), joint speeds ± 50 rad/s, positions within the workspace
± 1 m, deltas within ± (the diagonal of the workspace grown by 1 m on every side + 2 m),
previous action within [−1, 1].
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from m2acd.envs.config import ACTION_DIM, OBS_DIM, OBSTACLE_OBSERVATION_NAMES

JOINT_MARGIN_RAD = 0.2
CONTINUOUS_BOUND_RAD = 4 * np.pi
JOINT_SPEED_BOUND_RAD_S = 50.0
POSITION_MARGIN_M = 1.0


def action_space() -> gym.spaces.Box:
    """``Box(−1, 1, (3,), float32)``."""
    return gym.spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)


def observation_space(robot: Any, config: dict) -> gym.spaces.Box:
    """The observation box for ``robot`` (an ``m2acd.Robot``) under task ``config``."""
    lo_q, hi_q = robot.joint_limits
    lo_q = np.where(np.isfinite(lo_q), lo_q - JOINT_MARGIN_RAD, -CONTINUOUS_BOUND_RAD)
    hi_q = np.where(np.isfinite(hi_q), hi_q + JOINT_MARGIN_RAD, CONTINUOUS_BOUND_RAD)
    ws_lo = np.asarray(config["workspace"]["min_m"], float) - POSITION_MARGIN_M
    ws_hi = np.asarray(config["workspace"]["max_m"], float) + POSITION_MARGIN_M
    delta = float(np.linalg.norm(ws_hi - ws_lo)) + 2.0
    low = np.concatenate([lo_q, np.full(7, -JOINT_SPEED_BOUND_RAD_S), ws_lo, ws_lo, np.full(3, -delta), -np.ones(3)])
    high = np.concatenate([hi_q, np.full(7, JOINT_SPEED_BOUND_RAD_S), ws_hi, ws_hi, np.full(3, delta), np.ones(3)])
    assert low.shape == (OBS_DIM,)
    if config.get("obstacle_observation"):
        # Vectors and clearances are within ±obstacle_range_m by construction.
        r = float(config["obstacle_range_m"])
        n = len(OBSTACLE_OBSERVATION_NAMES)
        low = np.concatenate([low, np.full(n, -r)])
        high = np.concatenate([high, np.full(n, r)])
    dim = low.shape[0]
    return gym.spaces.Box(low.astype(np.float32), high.astype(np.float32), (dim,), np.float32)
