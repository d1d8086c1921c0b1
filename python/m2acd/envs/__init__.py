"""Gymnasium environments of the paper's reach task, over the Rust simulation (``m2acd-sim``).

- :class:`ReachEnv` (``gymnasium.Env``) and :class:`ReachVectorEnv` (a native
  ``gymnasium.vector.VectorEnv`` backed by the Rust ``VecEnv``).
- Registered ids: ``m2acd/SCR3Reach-v0`` (dynamic rapier simulation) and
  ``m2acd/SCR3ReachKinematic-v0`` (``mode="kinematic"``: joints set directly, collision
  detection only; fast training). Both have a ``vector_entry_point``, so
  ``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` gives the
  native vector env.
- ``m2acd/SCR3ReachObstacles-v0`` / ``m2acd/SCR3ReachObstaclesKinematic-v0``: among obstacles
  (issue 13): every episode a problem of the scene families, the observation extended by the
  obstacle encoding (16 values; 42 in all), every step's motion checked, a collision ends the episode.
  The single env's ``reset(options={"scene": ...})`` takes any scene, ``{"problem": {"family",
  "seed"}}`` one generated problem (the vector env takes no reset options).
- :data:`OBSERVATION_NAMES`, :func:`make_task_config`, :func:`default_task_config`.
"""

from __future__ import annotations

from m2acd.envs.config import (
    ACTION_DIM,
    OBS_DIM,
    OBSERVATION_NAMES,
    OBSTACLE_OBSERVATION_NAMES,
    REWARD_KEYS,
    TASK_KEYS,
    default_task_config,
    make_task_config,
    observation_names,
)
from m2acd.envs.reach import ReachEnv
from m2acd.envs.goal import ReachGoalEnv
from m2acd.envs.vector import ReachVectorEnv

ENV_ID = "m2acd/SCR3Reach-v0"
KINEMATIC_ENV_ID = "m2acd/SCR3ReachKinematic-v0"
GOAL_ENV_ID = "m2acd/SCR3ReachGoal-v0"
GOAL_KINEMATIC_ENV_ID = "m2acd/SCR3ReachGoalKinematic-v0"
OBSTACLES_ENV_ID = "m2acd/SCR3ReachObstacles-v0"
OBSTACLES_KINEMATIC_ENV_ID = "m2acd/SCR3ReachObstaclesKinematic-v0"
ROBOT = "scr3"

__all__ = [
    "ReachEnv",
    "ReachVectorEnv",
    "OBSERVATION_NAMES",
    "OBS_DIM",
    "OBSTACLE_OBSERVATION_NAMES",
    "observation_names",
    "ACTION_DIM",
    "TASK_KEYS",
    "REWARD_KEYS",
    "make_task_config",
    "default_task_config",
    "ENV_ID",
    "KINEMATIC_ENV_ID",
    "GOAL_ENV_ID",
    "GOAL_KINEMATIC_ENV_ID",
    "OBSTACLES_ENV_ID",
    "OBSTACLES_KINEMATIC_ENV_ID",
    "ReachGoalEnv",
]

# The ids are registered by ``import m2acd`` (python/m2acd/__init__.py), which every import of
# this module runs first.
import m2acd as _m2acd  # noqa: E402

assert {ENV_ID, KINEMATIC_ENV_ID, GOAL_ENV_ID, GOAL_KINEMATIC_ENV_ID, OBSTACLES_ENV_ID,
        OBSTACLES_KINEMATIC_ENV_ID} <= set(_m2acd.ENV_IDS)
