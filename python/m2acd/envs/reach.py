"""``ReachEnv``: the paper's reach task (Rust ``m2acd_sim::ReachTask``) as a ``gymnasium.Env``."""

from __future__ import annotations

import copy
import json
import os
from typing import Any, Mapping, Optional, Union

import gymnasium as gym
import numpy as np

from m2acd import Robot, _native
from m2acd.envs.config import make_task_config
from m2acd.envs.robot import resolve_robot
from m2acd.envs.spaces import action_space, observation_space

_U64 = 1 << 64


class ReachEnv(gym.Env):
    """Move the TCP of a 7-axis arm to a target (paper: SCR3 picking, Fig. 10).

    Action (3,) float32 in [−1, 1]: the TCP displacement in ``base`` (× ``max_step_m`` per
    axis, default 0.02 m); IK (the SCR3 decoupled solver by default) turns it into joint
    targets, which the rapier simulation follows (``mode="dynamic"``) or which are set directly
    (``mode="kinematic"``). Observation (26,) float32, laid out as ``OBSERVATION_NAMES``; with
    ``obstacle_observation`` (the obstacle envs ``m2acd/SCR3ReachObstacles(-Kinematic)-v0``,
    ``config="obstacles"``) (42,), ``OBSERVATION_NAMES + OBSTACLE_OBSERVATION_NAMES``.
    Reward: the paper's two-stage reward TSR (Eq. 12, 20–22, as a potential difference;
    ``reward="tsr"``) or the ablations ``"approach_only"`` / ``"close_only"`` (one stage) and
    ``"dense"`` / ``"sparse"`` (see ``crates/sim/src/reward.rs``). Episodes terminate on success (TCP within
    ``success_radius_m``, ``info["is_success"]``) or on leaving the workspace, and truncate
    after ``max_steps``.

    Keyword arguments: every task option (see ``m2acd.envs.make_task_config``: ``reward``,
    the TSR coefficients ``r_min_m``, ``r_max_m``, ``approach_scale_m``, ``close_scale_m``,
    ``success_bonus``, ``workspace_penalty``, ``timeout_penalty``, ``collision_penalty``,
    ``dense_scale_m``, the optional clearance term ``clearance_weight`` (default 0: off) and
    ``clearance_margin_m``, the optional detour term ``detour_weight`` (default 0: off) and
    its lattice ``detour_*``; ``mode``, ``max_steps``, ``success_radius_m``,
    ``min_target_distance_m``, ``max_target_distance_m``, ``max_step_m``, …), plus
    ``robot`` (``"scr3"``, ``"panda"`` or an ``m2acd.Robot``), ``ik_solver``
    (``"auto"``, the default, | ``"decoupled"`` | ``"newton-mp"``), ``config`` (a full config
    dict/JSON to start from) and
    ``render_mode`` (``None`` or ``"rgb_array"``).

    Seeding follows gymnasium: ``reset(seed=s)`` reproduces the episode exactly (the Rust
    episode RNG is seeded with ``s``); ``reset()`` continues the env's episode stream (the same
    stream the native vector env's autoreset uses). ``reset(options={"start_q_rad": q,
    "target_m": p})`` starts a chosen episode. ``record_mcap(path)`` saves the episode to MCAP
    (a ROS 2 bag; ``profile="json"`` for the older Foxglove JSON channels).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 60}

    def __init__(
        self,
        render_mode: Optional[str] = None,
        *,
        robot: Union[str, Robot] = "scr3",
        ik_solver: Optional[str] = None,
        config: Optional[Union[dict, str]] = None,
        **options: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._config = make_task_config(config, **options)
        self.robot, self.ik_solver = resolve_robot(robot, ik_solver)
        self._task = _native.ReachTask(json.dumps(self._config), self.robot, self.ik_solver)
        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / self._config["control_period_s"])))
        self.action_space = action_space()
        self.observation_space = observation_space(self.robot, self._config)
        self._started = False
        self._ended = False
        self._renderer = None
        self._recorder = None
        self._record_pending: Optional[str] = None
        self._record_profile = "ros2"

    # --- gymnasium API --------------------------------------------------------------------

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        if seed is not None and (
            isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < _U64
        ):
            raise ValueError(f"seed: expected None or an integer in [0, 2**64), got {seed!r}")
        super().reset(seed=None if seed is None else int(seed))
        self._finish_recording()
        options = options or {}
        unknown = set(options) - {"start_q_rad", "target_m", "scene", "problem"}
        if unknown:
            raise ValueError(
                f"options: unknown keys {sorted(unknown)} (known: start_q_rad, target_m, scene, problem)"
            )
        if "problem" in options:
            if set(options) != {"problem"}:
                raise ValueError("options: 'problem' goes alone (it holds its scene, start and target)")
            family, pseed = _problem_key(options["problem"])
            obs = self._task.reset_to_problem(family, pseed)
        elif "start_q_rad" in options or "target_m" in options:
            if not ("start_q_rad" in options and "target_m" in options):
                raise ValueError("options: give both start_q_rad and target_m")
            if "scene" in options:
                self._task.set_scene(as_scene(options["scene"]))
            obs = self._task.reset_to(options["start_q_rad"], options["target_m"])
        elif "scene" in options:
            s = int(seed) if seed is not None else int(self.np_random.integers(0, 2**63))
            obs = self._task.reset_in_scene(as_scene(options["scene"]), s)
        elif seed is not None:
            obs = self._task.reset(int(seed))
        elif not self._started:
            obs = self._task.reset(int(self.np_random.integers(0, 2**63)))
        else:
            obs = self._task.reset_next()
        self._started = True
        self._ended = False
        if self._record_pending is not None:
            self._start_recording(self._record_pending)
        return obs, self._reset_info()

    def step(self, action):
        if not self._started:
            raise gym.error.ResetNeeded("step() before reset(): call reset() first")
        if self._ended:
            raise gym.error.ResetNeeded("step() after the episode ended: call reset() first")
        obs, reward, terminated, truncated, info = self._task.step(action)
        self._ended = bool(terminated or truncated)
        if self._recorder is not None:
            self._recorder.record(self._task, reward, action)
            if terminated or truncated:
                self._finish_recording()
        return obs, reward, terminated, truncated, info

    def render(self):
        """An (H, W, 3) uint8 frame (``render_mode="rgb_array"``), else None."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from m2acd.envs.render import ArmRenderer

            self._renderer = ArmRenderer(self._config["workspace"], self._config["success_radius_m"])
        return self._renderer.render(
            self._task.link_poses(), self._task.tcp_position_m, self._task.target_m, self._task.episode_step
        )

    def close(self):
        self._finish_recording()
        self._record_pending = None
        self._renderer = None

    # --- m2acd extras ---------------------------------------------------------------------

    def task_config(self) -> dict:
        """The complete task configuration (the JSON of the Rust ``TaskConfig``) as a dict."""
        return copy.deepcopy(self._config)

    @property
    def task(self):
        """The native ``ReachTask`` (TCP, target, joints, link poses of the current state)."""
        return self._task

    def record_mcap(self, path: Union[str, os.PathLike], profile: str = "ros2") -> None:
        """Records the episode to an MCAP file at ``path``.

        ``profile="ros2"`` (default): a ROS 2 bag (CDR; ``ros2 bag``, ``rosbags``, Foxglove):
        ``/robot_description`` (URDF), ``/joint_states``, ``/tf``, ``/tf_static`` and
        ``/m2acd/markers`` (obstacles, target, TCP path), stamped with simulation time.
        ``profile="json"``: Foxglove JSON channels ``/tf``, ``/tcp``, ``/target``,
        ``/joint_states``, ``/step`` (reward, action, flags).

        During an episode, records from the current step on; before the first ``reset()`` or
        after the episode ended, records the next episode from its reset. The file is complete
        (written to ``path.tmp``, then renamed) when the episode terminates or truncates, at the
        next ``reset()`` or at ``close()``.
        """
        if profile not in ("ros2", "json"):
            raise ValueError(f"profile: expected 'ros2' or 'json', got {profile!r}")
        self._finish_recording()
        self._record_profile = profile
        path = os.fspath(path)
        if self._started and not self._task.is_done:
            self._start_recording(path)
        else:
            self._record_pending = path

    # --- internals ------------------------------------------------------------------------

    def _reset_info(self) -> dict:
        info = {"is_success": False, "distance_m": self._task.distance_m}
        problem = self._task.problem_json
        if problem is not None:
            p = json.loads(problem)["problem"]
            info["family"], info["problem_seed"] = p["family"], p["seed"]
        return info

    def _start_recording(self, path: str) -> None:
        self._record_pending = None
        self._recorder = _native.McapRecorder(path, self._record_profile, self._task)
        self._recorder.record(self._task, 0.0, None)

    def _finish_recording(self) -> None:
        if self._recorder is not None:
            rec, self._recorder = self._recorder, None
            rec.finish()


def as_scene(scene: Any) -> "_native.Scene":
    """A ``reset`` option's scene: an ``m2acd.Scene``, a dict of our JSON scene format
    (``{"obstacles": [...]}``), or the path of a scene file (JSON or MoveIt YAML)."""
    from m2acd import Scene

    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, Mapping):
        if "obstacles" not in scene:
            raise ValueError("options['scene']: a dict needs 'obstacles'")
        return Scene(obstacles=scene["obstacles"])
    if isinstance(scene, (str, os.PathLike)):
        return Scene.from_file(os.fspath(scene))
    raise ValueError(f"options['scene']: expected an m2acd.Scene, a dict or a path, got {type(scene).__name__}")


def _problem_key(problem: Any) -> tuple[str, int]:
    """``{"family": name, "seed": n}`` (or a ``generate_problem`` dict) -> (family, seed)."""
    if not isinstance(problem, Mapping) or "family" not in problem or "seed" not in problem:
        raise ValueError("options['problem']: expected {'family': name, 'seed': n}")
    seed = problem["seed"]
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < _U64:
        raise ValueError(f"options['problem']['seed']: expected an integer in [0, 2**64), got {seed!r}")
    return str(problem["family"]), int(seed)
