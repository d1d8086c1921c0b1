"""Task options (keyword arguments) -> the JSON task configuration of the Rust ``TaskConfig``.

Every field of ``m2acd_sim::TaskConfig`` is a keyword argument of the envs; the reward
coefficients of ``RewardConfig`` are keyword arguments too (flattened), and ``reward`` names
the reward function. The defaults, validation and the meaning of each field live in the Rust
crate (``m2acd-sim``); :func:`default_task_config` shows them.
"""

from __future__ import annotations

import copy
import json
import math
from typing import Any, Mapping, Optional, Union

import numpy as np

from m2acd import _native

OBSERVATION_NAMES: tuple[str, ...] = tuple(_native.OBSERVATION_NAMES)
"""Names of the 26 observation components, in order (q1..q7 [rad], qd1..qd7 [rad/s], tcp_x/y/z
[m, base], target_x/y/z [m, base], delta_x/y/z = target − tcp [m], prev_action_x/y/z [−1, 1])."""
OBS_DIM: int = int(_native.OBS_DIM)
OBSTACLE_OBSERVATION_NAMES: tuple[str, ...] = tuple(_native.OBSTACLE_OBSERVATION_NAMES)
"""Names of the 16 obstacle-encoding components appended with ``obstacle_observation``: for the
control points tcp, wrist, forearm (wrist–elbow midpoint) and elbow, ``near_<point>_x/y/z`` [m,
base] the vector to the nearest obstacle surface (the table left out), shortened to
``obstacle_range_m``, and ``clear_<point>`` [m] the signed distance clipped to
±``obstacle_range_m``."""


def observation_names(config: Mapping[str, Any]) -> tuple[str, ...]:
    """The observation names of a task configuration (26, or 42 with the obstacle encoding)."""
    return OBSERVATION_NAMES + (OBSTACLE_OBSERVATION_NAMES if config.get("obstacle_observation") else ())
ACTION_DIM: int = int(_native.ACTION_DIM)

_DEFAULT: dict[str, Any] = json.loads(_native.default_task_config_json())
TASK_KEYS: frozenset[str] = frozenset(k for k in _DEFAULT if k != "reward")
"""Top-level ``TaskConfig`` fields accepted as keyword arguments."""
REWARD_KEYS: frozenset[str] = frozenset(k for k in _DEFAULT["reward"] if k != "kind")
"""``RewardConfig`` coefficients accepted as keyword arguments (e.g. ``r_min_m``)."""


def default_task_config() -> dict[str, Any]:
    """The complete default task configuration (a fresh dict)."""
    return copy.deepcopy(_DEFAULT)


def _plain(name: str, value: Any) -> Any:
    """numpy scalars/arrays and tuples -> JSON-able Python values; refuses NaN/inf."""
    if isinstance(value, Mapping):
        return {str(k): _plain(f"{name}.{k}", v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(f"{name}[{i}]", v) for i, v in enumerate(value)]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{name}: expected a finite number, got {value}")
    return value


def _box(name: str, value: Any) -> Any:
    """An ``Aabb`` as a dict, or ``(min_m, max_m)``."""
    if isinstance(value, Mapping):
        return _plain(name, value)
    v = _plain(name, value)
    if not (isinstance(v, list) and len(v) == 2):
        raise ValueError(f"{name}: expected {{'min_m': [x, y, z], 'max_m': [x, y, z]}} or (min_m, max_m)")
    return {"min_m": v[0], "max_m": v[1]}


def _obstacles(value: Any) -> Any:
    """Box obstacles as dicts, or ``(center_m, half_extents_m)`` pairs."""
    out = []
    for i, o in enumerate(value):
        if isinstance(o, Mapping):
            out.append(_plain(f"obstacles[{i}]", o))
        else:
            v = _plain(f"obstacles[{i}]", o)
            if not (isinstance(v, list) and len(v) == 2):
                raise ValueError(f"obstacles[{i}]: expected {{'center_m': ..., 'half_extents_m': ...}} or a pair")
            out.append({"center_m": v[0], "half_extents_m": v[1]})
    return out


def _check_alone(name: str, change: dict) -> None:
    """Validates one string option on its own, so that a bad enum value names the option."""
    try:
        _native.validate_task_config_json(json.dumps(change))
    except ValueError as e:
        raise ValueError(f"{name}: {e}") from None


def make_task_config(config: Optional[Union[Mapping[str, Any], str]] = None, **options: Any) -> dict[str, Any]:
    """The complete, validated task configuration.

    Starts from the defaults, overlays ``config`` (a dict or JSON text in the ``TaskConfig``
    layout, missing fields keep their defaults; or ``"obstacles"``, the obstacle-aware task:
    every scene family, the obstacle encoding, motion checks, a collision ends the episode,
    200 steps), then the keyword options:

    - ``reward``: ``"tsr"`` (the paper's two-stage reward, default), ``"approach_only"``,
      ``"close_only"``, ``"dense"`` or ``"sparse"``, or a dict of ``RewardConfig`` fields;
    - any ``RewardConfig`` coefficient (``r_min_m``, ``r_max_m``, ``approach_scale_m``,
      ``close_scale_m``, ``success_bonus``, ``workspace_penalty``, ``timeout_penalty``,
      ``collision_penalty``, ``dense_scale_m``, and the optional clearance term
      ``clearance_weight`` (default 0: off, the reward is TSR's exactly) and
      ``clearance_margin_m`` (default 0.05 m): ``−clearance_weight · max(0, 1 − c /
      clearance_margin_m)`` per step, ``c`` the robot's clearance to the obstacles (the table
      left out) after the step, ``info["clearance_m"]``; TSR kinds only; and the optional detour
      term ``detour_weight`` (default 0: off, nothing is built) with its lattice
      ``detour_cell_m`` (0.03 m), ``detour_probe_radius_m`` (0.02 m), ``detour_probe_height_m``
      (0 m), ``detour_margin_m`` (0.25 m):
      ``detour_weight · (δ_prev − δ) / approach_scale_m`` per step, ``δ`` how much longer than
      the straight line the TCP's way to the target round the obstacles is (a lattice search
      per episode), ``info["reward_terms"]["detour"]``; TSR kinds only);
    - any ``TaskConfig`` field: ``mode`` (``"dynamic"`` | ``"kinematic"``), ``max_steps``,
      ``success_radius_m``, ``min_target_distance_m``, ``max_target_distance_m``,
      ``max_step_m``, ``control_period_s``, ``max_substep_s``, ``max_joint_speed_rad_s``,
      ``workspace`` / ``sampling_region`` (dict or ``(min_m, max_m)``), ``sampling_sector`` (a dict
      ``min_radius_m``, ``max_radius_m``, ``min_azimuth_rad``, ``max_azimuth_rad``, ``min_z_m``,
      ``max_z_m``: starts and targets drawn there instead, see ``TaskConfig``), ``obstacles`` (dicts or
      ``(center_m, half_extents_m)`` pairs), ``target_marker_radius_m``, ``gravity_m_s2``,
      ``motor`` (dict), ``terminate_on_collision``, ``max_sampling_attempts``,
      ``scene_families`` (names of ``m2acd.SCENE_FAMILIES``), ``scene_split`` (``"train"`` |
      ``"test"``: which seeds the families' problems are drawn from), ``obstacle_observation``,
      ``obstacle_range_m``, ``check_motion``, ``safety_filter`` (``None``, the default, or a dict
      ``margin_m``, ``gain``, ``active_m``, ``probe_m``, ``{}`` for the defaults 0.005 m, 0.5,
      0.06 m, 0.002 m: near an obstacle or the table the TCP step is projected so that no link
      closes its clearance faster than ``gain`` times its excess over the margin, and the arm
      slides along the surface; ``info["safety_filtered"]`` says when it changed the step; see
      ``crates/sim/src/safety.rs``).

    Raises ``ValueError`` naming the option for an unknown name or a bad value.
    """
    cfg = default_task_config()
    if isinstance(config, str) and config == "obstacles":
        # The obstacle-aware task of issue 13 (Rust ``TaskConfig::obstacles``); ``mode`` may be
        # overridden by the keyword options like any field.
        cfg = json.loads(_native.obstacle_task_config_json("dynamic"))
        config = None
    if config is not None:
        if isinstance(config, str):
            try:
                given = json.loads(config)
            except ValueError as e:
                raise ValueError(
                    f"config: not JSON text ({e}); give a dict, JSON text or \"obstacles\" (a file: "
                    f"config=open(path).read())"
                ) from e
        else:
            given = _plain("config", config)
        if not isinstance(given, dict):
            raise ValueError("config: expected a dict or a JSON object")
        for k, v in given.items():
            if k == "reward" and isinstance(v, dict):
                cfg["reward"].update(v)
            else:
                cfg[k] = v
    for name, value in options.items():
        if name == "reward":
            if isinstance(value, str):
                _check_alone(name, {"reward": {"kind": value}})
                cfg["reward"]["kind"] = value
            elif isinstance(value, Mapping):
                cfg["reward"].update(_plain("reward", value))
            else:
                raise ValueError(
                    f"reward: expected 'tsr', 'approach_only', 'close_only', 'dense', 'sparse' or a dict, got {value!r}"
                )
        elif name in REWARD_KEYS:
            cfg["reward"][name] = _plain(name, value)
        elif name in ("workspace", "sampling_region"):
            cfg[name] = _box(name, value)
        elif name == "obstacles":
            cfg[name] = _obstacles(value)
        elif name in TASK_KEYS:
            if isinstance(value, str):
                _check_alone(name, {name: value})
            cfg[name] = _plain(name, value)
        else:
            known = ", ".join(sorted(TASK_KEYS | REWARD_KEYS | {"reward"}))
            raise ValueError(f"{name}: unknown task option (known: {known})")
    try:
        text = json.dumps(cfg, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise ValueError(f"task config: {e}") from None
    return json.loads(_native.validate_task_config_json(text))
