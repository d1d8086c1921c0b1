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
- ``m2acd.nurbs``: NURBS interpolation, approximation, key points, resampling and metrics.
- ``m2acd.envs``: the gymnasium reach environments (``m2acd/SCR3Reach-v0``,
  ``m2acd/SCR3ReachKinematic-v0``) and the native vector env.
"""

from m2acd._native import (
    CollisionModel,
    IkBatchResult,
    IkError,
    IkResult,
    Policy,
    Robot,
    Scene,
    __version__,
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
]
