"""The goal-conditioned reach env (the panda-gym / gymnasium-robotics convention).

``ReachGoalEnv`` wraps :class:`m2acd.envs.ReachEnv` (same task, same simulation, same seeds) and
presents it the way goal-conditioned agents expect, so that stable-baselines3's
``HerReplayBuffer`` works unchanged:

* observation ``Dict(observation, achieved_goal, desired_goal)``;
* ``compute_reward(achieved_goal, desired_goal, info)``, vectorised over any leading axes, and
  the reward returned by ``step`` is exactly ``compute_reward`` of the step's goals;
* every entry scaled to order 1 (below).

Scaling (all float32):

* ``achieved_goal`` = ``(tcp − c) / s``, ``desired_goal`` = ``(target − c) / s`` with ``c`` the
  centre of the task's ``sampling_region`` and ``s`` = :data:`GOAL_SCALE_M` (0.25 m): the region
  is 0.4 × 0.7 × 0.51 m, so goals lie within about ±1.4;
* ``observation`` (20,) = joint angles / π (7), joint speeds / the robot's velocity limits (7),
  the TCP as ``achieved_goal`` (3) and the previous action (3, already in [−1, 1]).

Reward (``reward_type``): ``"sparse"`` (default, panda-gym's): ``−1`` while the TCP is farther
than ``success_radius_m`` from the goal, ``0`` within; ``"dense"``: ``−distance / max_step_m``
(the distance in maximal steps). Terminal penalties of the wrapped env (workspace, collision,
timeout) are not part of it: ``compute_reward`` may only depend on the goals. Episodes still
terminate on success or on leaving the workspace and truncate after ``max_steps``.

Workspace (``clip_to_workspace``, default ``True``): the commanded TCP position (TCP + action ×
``max_step_m``) is clipped to the task's ``workspace`` shrunk by :data:`WORKSPACE_MARGIN_M`
before the step, so a policy cannot leave the workspace (panda-gym's convention: its
``Panda`` clips the end-effector target's height at the table). Without it a goal-conditioned
agent learns to end far-goal episodes by leaving the workspace: the goal reward has no terminal
penalty, so one −1 and a termination is worth more than the −1 per step of reaching the goal
(measured with SB3 TD3 + HER: most failed evaluation episodes left the workspace through the
table, BENCHMARKS.md, issue 14). The action the wrapped env receives (and the observation's
previous action) is the clipped one; away from the boundary it is the agent's action unchanged.
``clip_to_workspace=False`` passes actions through as before.

Registered as ``m2acd/SCR3ReachGoal-v0`` (Dynamic) and ``m2acd/SCR3ReachGoalKinematic-v0``.
"""

from __future__ import annotations

from typing import Any, Optional

import gymnasium as gym
import numpy as np

from m2acd.envs.reach import ReachEnv

#: Length that maps goals to order 1 (metres per unit).
GOAL_SCALE_M = 0.25
GOAL_OBS_DIM = 20
#: Distance the clipped TCP target keeps from the workspace's faces (``clip_to_workspace``).
WORKSPACE_MARGIN_M = 0.01


class ReachGoalEnv(gym.Env):
    """Goal-conditioned view of :class:`ReachEnv` (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, reward_type: str = "sparse", render_mode: Optional[str] = None, *,
                 clip_to_workspace: bool = True, **options: Any) -> None:
        if reward_type not in ("sparse", "dense"):
            raise ValueError(f"reward_type: expected 'sparse' or 'dense', got {reward_type!r}")
        if "reward" in options:
            raise ValueError("reward: the goal env's reward is reward_type ('sparse' or 'dense')")
        self.reward_type = reward_type
        self.clip_to_workspace = bool(clip_to_workspace)
        self.env = ReachEnv(render_mode=render_mode, **options)
        self.render_mode = render_mode
        self.metadata = dict(self.metadata, render_fps=self.env.metadata["render_fps"])
        cfg = self.env.task_config()
        region = cfg["sampling_region"]
        self.goal_center_m = 0.5 * (np.asarray(region["min_m"], float) + np.asarray(region["max_m"], float))
        self.success_radius_m = float(cfg["success_radius_m"])
        self.max_step_m = float(cfg["max_step_m"])
        self._vel = np.asarray(self.env.robot.velocity_limits, float)
        self._clip_lo = np.asarray(cfg["workspace"]["min_m"], float) + WORKSPACE_MARGIN_M
        self._clip_hi = np.asarray(cfg["workspace"]["max_m"], float) - WORKSPACE_MARGIN_M
        self._tcp_m: Optional[np.ndarray] = None
        ws_lo = (np.asarray(cfg["workspace"]["min_m"], float) - 1.0 - self.goal_center_m) / GOAL_SCALE_M
        ws_hi = (np.asarray(cfg["workspace"]["max_m"], float) + 1.0 - self.goal_center_m) / GOAL_SCALE_M
        goal = gym.spaces.Box(ws_lo.astype(np.float32), ws_hi.astype(np.float32), (3,), np.float32)
        bound = np.concatenate([np.full(7, 4.0), np.full(7, 50.0), np.maximum(-ws_lo, ws_hi), np.ones(3)])
        self.observation_space = gym.spaces.Dict({
            "observation": gym.spaces.Box(-bound.astype(np.float32), bound.astype(np.float32), (GOAL_OBS_DIM,),
                                          np.float32),
            "achieved_goal": goal,
            "desired_goal": goal,
        })
        self.action_space = self.env.action_space

    def task_config(self) -> dict:
        return self.env.task_config()

    def _goal(self, p_m: np.ndarray) -> np.ndarray:
        return ((np.asarray(p_m, float) - self.goal_center_m) / GOAL_SCALE_M).astype(np.float32)

    def _obs(self, raw: np.ndarray) -> dict[str, np.ndarray]:
        raw = np.asarray(raw, np.float64)
        self._tcp_m = raw[14:17].copy()
        achieved = self._goal(raw[14:17])
        obs = np.concatenate([raw[0:7] / np.pi, raw[7:14] / self._vel, achieved, raw[23:26]]).astype(np.float32)
        return {"observation": obs, "achieved_goal": achieved, "desired_goal": self._goal(raw[17:20])}

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray | float:
        """Reward of reaching ``achieved_goal`` when ``desired_goal`` is wanted (any leading axes)."""
        d = np.linalg.norm(np.asarray(achieved_goal, np.float64) - np.asarray(desired_goal, np.float64), axis=-1)
        d *= GOAL_SCALE_M
        if self.reward_type == "sparse":
            r = -(d > self.success_radius_m).astype(np.float32)
        else:
            r = (-d / self.max_step_m).astype(np.float32)
        return float(r) if np.ndim(r) == 0 else r

    def compute_terminated(self, achieved_goal, desired_goal, info) -> bool:
        d = float(np.linalg.norm(np.asarray(achieved_goal, float) - np.asarray(desired_goal, float))) * GOAL_SCALE_M
        return d <= self.success_radius_m

    def compute_truncated(self, achieved_goal, desired_goal, info) -> bool:
        return False

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        raw, info = self.env.reset(seed=seed, options=options)
        return self._obs(raw), info

    def clipped_action(self, action) -> np.ndarray:
        """The action the wrapped env receives: ``action`` (clipped to [−1, 1]) with the TCP target
        it commands kept inside the shrunk workspace (``clip_to_workspace``)."""
        a = np.clip(np.asarray(action, np.float64).reshape(3), -1.0, 1.0)
        if not self.clip_to_workspace or self._tcp_m is None:
            return a.astype(np.float32)
        target = np.clip(self._tcp_m + a * self.max_step_m, self._clip_lo, self._clip_hi)
        return np.clip((target - self._tcp_m) / self.max_step_m, -1.0, 1.0).astype(np.float32)

    def step(self, action):
        raw, _, terminated, truncated, info = self.env.step(self.clipped_action(action))
        obs = self._obs(raw)
        reward = self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
        return obs, float(reward), terminated, truncated, info

    def render(self):
        return self.env.render()

    def close(self):
        self.env.close()
