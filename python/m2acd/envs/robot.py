"""The ``robot`` and ``ik_solver`` keyword arguments of the envs."""

from __future__ import annotations

from typing import Optional, Union

from m2acd import Robot


def resolve_robot(robot: Union[str, Robot], ik_solver: Optional[str]) -> tuple[Robot, str]:
    """``"scr3"`` / ``"panda"`` / an ``m2acd.Robot`` -> ``(Robot, ik solver name)``.

    The default IK is ``"auto"``: the native side (``m2acd_kinematics::SolverKind``, the one
    place a solver is chosen) picks the SCR3 decoupled solver for the SCR3 and Newton-MP
    otherwise.
    """
    if isinstance(robot, str):
        makers = {"scr3": Robot.scr3, "panda": Robot.panda}
        if robot not in makers:
            raise ValueError(f"robot: expected 'scr3', 'panda' or an m2acd.Robot, got {robot!r}")
        robot = makers[robot]()
    elif not isinstance(robot, Robot):
        raise ValueError(f"robot: expected 'scr3', 'panda' or an m2acd.Robot, got {type(robot).__name__}")
    if ik_solver is None:
        ik_solver = "auto"
    return robot, ik_solver
