"""``ReachVectorEnv``: the Rust ``VecEnv`` as a native ``gymnasium.vector.VectorEnv``.

``gymnasium.make_vec("m2acd/SCR3Reach-v0", num_envs=N, vectorization_mode="vector_entry_point")``
returns one. The sub-envs step in parallel on Rust threads with the GIL released; autoreset is
gymnasium's NEXT_STEP (``metadata["autoreset_mode"]``): the step after a sub-env's episode ends
resets it from its own episode stream, ignores its action and returns reward 0 and both flags
false. Every step returns fresh arrays.

Seeding: ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i`` (a list of seeds gives one per
sub-env), so the vector env reproduces ``N`` single ``ReachEnv``\\ s reset with those seeds,
step for step — including their later episodes, since a single env's unseeded ``reset()``
continues the same per-env stream as autoreset. ``reset()`` without a seed draws the seeds from
the vector env's own ``np_random``.
"""

from __future__ import annotations

import copy
import json
from typing import Any, Optional, Sequence, Union

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from m2acd import Robot, _native
from m2acd.envs.config import make_task_config
from m2acd.envs.robot import resolve_robot
from m2acd.envs.spaces import action_space, observation_space

_U64 = 1 << 64
INFO_KEYS = (
    "is_success",
    "distance_m",
    "collided",
    "swept_collision",
    "left_workspace",
    "ik_failed",
    "safety_filtered",
    "episode_step",
    "autoreset",
)


class ReachVectorEnv(VectorEnv):
    """``num_envs`` reach tasks (see ``ReachEnv`` for the task and its keyword arguments).

    ``step`` returns ``(obs (N, 26) float32 — (N, 42) for the obstacle ids —, rewards (N,)
    float32, terminated (N,) bool, truncated (N,) bool, info)``; ``info`` holds (N,) arrays
    ``is_success``, ``distance_m``, ``collided``, ``swept_collision``, ``left_workspace``,
    ``ik_failed``, ``safety_filtered``, ``episode_step`` and ``autoreset``, each with
    gymnasium's ``_<key>`` mask. ``max_episode_steps`` (passed by ``gymnasium.make_vec``) is an
    alias of ``max_steps``.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        render_mode: Optional[str] = None,
        *,
        robot: Union[str, Robot] = "scr3",
        ik_solver: Optional[str] = None,
        config: Optional[Union[dict, str]] = None,
        max_episode_steps: Optional[int] = None,
        **options: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode: the vector env does not render, got {render_mode!r}")
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
        if max_episode_steps is not None:
            options.setdefault("max_steps", max_episode_steps)
        self.num_envs = int(num_envs)
        self.render_mode = None
        self._config = make_task_config(config, **options)
        self.robot, self.ik_solver = resolve_robot(robot, ik_solver)
        self._vec = _native.VecEnv(json.dumps(self._config), self.num_envs, self.robot, self.ik_solver)
        self.single_action_space = action_space()
        self.single_observation_space = observation_space(self.robot, self._config)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._np_random = None
        self._np_random_seed = None
        self._started = False

    def reset(self, *, seed: Optional[Union[int, Sequence[Optional[int]]]] = None, options: Optional[dict] = None):
        if options:
            raise ValueError(f"options: the vector env takes no reset options, got {sorted(options)}")
        n = self.num_envs
        if seed is None:
            seeds: list[Optional[int]] = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            if not 0 <= int(seed) < _U64:
                raise ValueError(f"seed: expected an integer in [0, 2**64), got {seed!r}")
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
            seeds = [int(seed) + i for i in range(n)]
        else:
            if isinstance(seed, (str, bytes, float, bool)) or not hasattr(seed, "__len__"):
                raise ValueError(f"seed: expected None, an integer or {n} seeds, got {seed!r}")
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed: expected an int or {n} seeds, got {len(seeds)}")
        if any(s is None for s in seeds):
            rng = self.np_random
            seeds = [int(rng.integers(0, 2**63)) if s is None else s for s in seeds]
        for i, s in enumerate(seeds):
            if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or not 0 <= int(s) < _U64:
                raise ValueError(f"seed[{i}]: expected an integer in [0, 2**64), got {s!r}")
        obs = self._vec.reset([int(s) for s in seeds])
        self._started = True
        return obs, {}

    def step(self, actions):
        if not self._started:
            # (Each sub-env resets itself after its episode ends: `AutoresetMode.NEXT_STEP`.)
            raise gym.error.ResetNeeded("step() before reset(): call reset() first")
        obs, rewards, terminated, truncated, info = self._vec.step(actions)
        for key in INFO_KEYS:
            info["_" + key] = np.ones(self.num_envs, dtype=bool)
        return obs, rewards, terminated, truncated, info

    def task_config(self) -> dict:
        """The complete task configuration (the JSON of the Rust ``TaskConfig``) as a dict."""
        return copy.deepcopy(self._config)

    def link_poses(self, index: int) -> np.ndarray:
        """(L, 4, 4) link poses (``base`` frame) of sub-env ``index``."""
        return self._vec.link_poses(index)

    def close_extras(self, **kwargs: Any) -> None:
        self._vec = None
