"""m2acd: trajectory planning for 7-axis cobots (Newton-MP IK, M2ACD agents, NURBS smoothing).

The numerical core is Rust (``m2acd._native``); this package adds the gymnasium environments,
the PyTorch agents and the training tools.

- ``m2acd.Robot``: URDF chains (``Robot.scr3()``, ``Robot.panda()``, ``Robot.from_urdf``) with
  ``fk``, ``jacobian``, ``ik`` (Newton-MP or the SCR3 decoupled solver), ``ik_path`` and the
  batched ``fk_batch`` / ``ik_batch``. Float64; poses are (4, 4) homogeneous transforms
  base -> tip, lengths in metres, angles in radians.
- ``m2acd.IkError``: a ``ValueError`` raised when IK finds no solution; ``.best`` holds the best
  attempt (an ``IkResult``).
- ``m2acd.Scene``, ``m2acd.CollisionModel``: obstacles (our JSON, MoveIt ``PlanningScene``
  YAML) and the collision model of a robot among them (``is_valid``, ``min_distance``,
  ``motion_valid`` and batch forms).
- ``m2acd.Policy``, ``m2acd.plan``: trained policies and the planner of ``m2acd plan``.
- ``m2acd.motion_plan``: a collision-free joint path among a ``CollisionModel``'s obstacles
  (RRT-Connect, shortcuts, NURBS corner rounding), the planner of ``m2acd motion-plan``.
- ``m2acd.generate_problem``: reach problems among obstacles from the scene families
  (``SCENE_FAMILIES``), the episodes of ``m2acd/SCR3ReachObstacles(-Kinematic)-v0``.
- ``m2acd.nurbs``: NURBS interpolation, approximation, key points, resampling and metrics.
- ``m2acd.envs``: the gymnasium reach environments (``m2acd/SCR3Reach-v0``,
  ``m2acd/SCR3ReachKinematic-v0``, their goal-conditioned variants, and among obstacles
  ``m2acd/SCR3ReachObstacles-v0`` / ``m2acd/SCR3ReachObstaclesKinematic-v0``) and the native
  vector env.

``import m2acd`` registers the environment ids with gymnasium (as panda-gym and
gymnasium-robotics do), cheaply: the entry points are strings, so nothing of ``m2acd.envs`` is
imported before ``gym.make``. ``m2acd.nurbs`` is imported with the package; ``m2acd.envs`` on
first access.
"""

import gymnasium as _gym

from m2acd import nurbs
from m2acd._native import (
    CollisionModel,
    IkBatchResult,
    IkError,
    IkResult,
    Policy,
    Robot,
    Scene,
    SCENE_FAMILIES,
    TEST_SEED_OFFSET,
    __version__,
    motion_plan,
    plan,
)

__all__ = [
    "__version__",
    "Robot",
    "IkResult",
    "IkBatchResult",
    "IkError",
    "Scene",
    "CollisionModel",
    "Policy",
    "plan",
    "motion_plan",
    "generate_problem",
    "SCENE_FAMILIES",
    "TEST_SEED_OFFSET",
    "nurbs",
    "envs",
]


def generate_problem(family: str, seed: int = 0, *, test: bool = False) -> dict:
    """One reach problem among obstacles of a scene family (``SCENE_FAMILIES``: table_pick,
    wall, shelf, bin, cage, clutter) for the SCR3, as ``m2acd scene generate`` writes it.

    Returns ``{"scene": Scene, "family", "seed", "start_m", "target_m", "start_q_rad",
    "target_q_rad", "straight_line_free", "json": <the scene file's dict>}``. The same family
    and seed give the same problem; ``test=True`` adds ``TEST_SEED_OFFSET`` (the held-out
    split that training never draws). ``ValueError`` for an unknown family.
    """
    import json as _json

    from m2acd import _native

    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < TEST_SEED_OFFSET:
        raise ValueError(f"seed: expected an integer in [0, {TEST_SEED_OFFSET}), got {seed!r}")
    doc = _json.loads(_native.generate_problem_json(family, seed + (TEST_SEED_OFFSET if test else 0)))
    out = dict(doc["problem"])
    out["scene"] = Scene(obstacles=doc["obstacles"])
    out["json"] = doc
    return out

#: The registered ids: (entry point, vector entry point or None, fixed keyword arguments).
ENV_IDS = {
    "m2acd/SCR3Reach-v0": ("m2acd.envs.reach:ReachEnv", "m2acd.envs.vector:ReachVectorEnv", {}),
    "m2acd/SCR3ReachKinematic-v0": (
        "m2acd.envs.reach:ReachEnv",
        "m2acd.envs.vector:ReachVectorEnv",
        {"mode": "kinematic"},
    ),
    # Goal-conditioned (Dict observation, compute_reward; for HER): m2acd.envs.goal.
    "m2acd/SCR3ReachGoal-v0": ("m2acd.envs.goal:ReachGoalEnv", None, {}),
    "m2acd/SCR3ReachGoalKinematic-v0": ("m2acd.envs.goal:ReachGoalEnv", None, {"mode": "kinematic"}),
    # Among obstacles (issue 13): scene-family episodes, the obstacle encoding, motion checks.
    "m2acd/SCR3ReachObstacles-v0": (
        "m2acd.envs.reach:ReachEnv",
        "m2acd.envs.vector:ReachVectorEnv",
        {"config": "obstacles"},
    ),
    "m2acd/SCR3ReachObstaclesKinematic-v0": (
        "m2acd.envs.reach:ReachEnv",
        "m2acd.envs.vector:ReachVectorEnv",
        {"config": "obstacles", "mode": "kinematic"},
    ),
}

for _id, (_entry, _vector_entry, _kwargs) in ENV_IDS.items():
    if _id not in _gym.registry:
        _gym.register(_id, entry_point=_entry, vector_entry_point=_vector_entry, kwargs=_kwargs)


def __getattr__(name: str):
    # ``m2acd.envs`` without an explicit import (it pulls in the env classes, so only on use).
    if name == "envs":
        import importlib

        return importlib.import_module("m2acd.envs")
    raise AttributeError(f"module 'm2acd' has no attribute {name!r}")
