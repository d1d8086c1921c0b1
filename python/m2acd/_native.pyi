"""Type stubs of the native core ``m2acd._native`` (pyo3 bindings of the Rust crates).

Units: metres, radians, seconds. Kinematics is float64; poses are (4, 4) homogeneous transforms
base -> tip. Every function raises ``ValueError`` naming the argument for a wrong shape or a
non-finite value.
"""

from os import PathLike
from typing import Optional, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
F64 = npt.NDArray[np.float64]

class IkError(ValueError):
    """IK found no solution within tolerance.

    ``best``: the best attempt (``None`` for a path jump); ``index``: the failing path point
    (``None`` for a single target); ``joint``: the joint that would jump (path jumps only).
    """

    best: Optional[IkResult]
    index: Optional[int]
    joint: Optional[int]

class IkResult:
    """One IK solution with its diagnostics."""

    @property
    def q(self) -> F64:
        """Joint values (dof,), rad, within the joint limits."""
    @property
    def position_error_m(self) -> float:
        """‖p_target − p(q)‖, m."""
    @property
    def rotation_error_rad(self) -> float:
        """Angle of R_target R(q)ᵀ, rad."""
    @property
    def iterations(self) -> int:
        """Newton iterations over all attempts."""
    @property
    def restarts(self) -> int:
        """Random restarts used (0: solved from the seed)."""

class IkBatchResult:
    """``Robot.ik_batch`` results, one row per target (unsolved rows hold the best attempt)."""

    @property
    def q(self) -> F64:
        """(N, dof) joint values, rad."""
    @property
    def success(self) -> npt.NDArray[np.bool_]:
        """(N,) whether each target was solved within tolerance."""
    @property
    def position_error_m(self) -> F64:
        """(N,) position errors, m."""
    @property
    def rotation_error_rad(self) -> F64:
        """(N,) rotation errors, rad."""
    @property
    def iterations(self) -> npt.NDArray[np.uint64]:
        """(N,) Newton iterations."""
    @property
    def restarts(self) -> npt.NDArray[np.uint64]:
        """(N,) random restarts."""
    def __len__(self) -> int: ...

class Robot:
    """A serial chain (base link -> tip link) from URDF: FK, Jacobian, IK (Newton-MP, Eq. 2–5)."""

    @staticmethod
    def scr3() -> Robot:
        """The SIASUN SCR3 (7 revolute joints, base ``base_link``, tip ``tcp``)."""
    @staticmethod
    def panda() -> Robot:
        """The Franka Panda (7 revolute joints, base ``panda_link0``, tip ``panda_link8``)."""
    @staticmethod
    def from_urdf(path: Union[str, PathLike[str]], base_link: str, tip_link: str) -> Robot:
        """Reads a URDF file; ``OSError`` if unreadable, ``ValueError`` if invalid."""
    @staticmethod
    def from_urdf_string(xml: str, base_link: str, tip_link: str) -> Robot:
        """Parses URDF text."""
    @property
    def name(self) -> str:
        """The URDF ``<robot name>``."""
    @property
    def urdf_xml(self) -> str:
        """The URDF source text."""
    @property
    def dof(self) -> int:
        """Number of movable joints."""
    @property
    def joint_names(self) -> list[str]:
        """Movable joint names, base first."""
    @property
    def link_names(self) -> list[str]:
        """Links along the chain, base first, tip last."""
    @property
    def joint_limits(self) -> tuple[F64, F64]:
        """(lower, upper) joint limits, (dof,) each, rad."""
    @property
    def velocity_limits(self) -> F64:
        """(dof,) joint velocity limits, rad/s."""
    def within_limits(self, q: ArrayLike) -> bool:
        """Whether q (dof,) is within the joint limits (inclusive)."""
    def fk(self, q: ArrayLike) -> F64:
        """(4, 4) pose base -> tip at q (dof,)."""
    def fk_batch(self, qs: ArrayLike) -> F64:
        """(N, 4, 4) poses of qs (N, dof); releases the GIL."""
    def jacobian(self, q: ArrayLike) -> F64:
        """(6, dof) geometric Jacobian at the tip, base frame, rows [v; ω]."""
    def link_poses(self, q: ArrayLike) -> F64:
        """(L, 4, 4) poses base -> link of every entry of ``link_names``."""
    def ik(
        self,
        target: ArrayLike,
        seed: Optional[ArrayLike] = None,
        *,
        position_tolerance_m: float = 1e-9,
        rotation_tolerance_rad: float = 1e-9,
        max_restarts: Optional[int] = None,
        max_iterations: Optional[int] = None,
        solver: str = "newton-mp",
        position_only: bool = False,
        restart_seed: int = 0,
    ) -> IkResult:
        """IK of target (4, 4) from seed (dof,); ``solver`` is "newton-mp" or "decoupled".

        Raises ``IkError`` (with ``.best``) when unreachable.
        """
    def ik_path(
        self,
        targets: ArrayLike,
        seed: Optional[ArrayLike] = None,
        *,
        max_joint_step_rad: float = 0.5,
        position_tolerance_m: float = 1e-9,
        rotation_tolerance_rad: float = 1e-9,
        max_restarts: Optional[int] = None,
        max_iterations: Optional[int] = None,
        solver: str = "newton-mp",
        position_only: bool = False,
        restart_seed: int = 0,
    ) -> F64:
        """(N, dof) joints along targets (N, 4, 4); ``IkError`` with ``.index`` on failure."""
    def ik_batch(
        self,
        targets: ArrayLike,
        seeds: Optional[ArrayLike] = None,
        *,
        position_tolerance_m: float = 1e-9,
        rotation_tolerance_rad: float = 1e-9,
        max_restarts: Optional[int] = None,
        max_iterations: Optional[int] = None,
        solver: str = "newton-mp",
        position_only: bool = False,
        restart_seed: int = 0,
    ) -> IkBatchResult:
        """Independent IK of targets (N, 4, 4) from seeds ((N, dof), (dof,) or None); no raise."""

# --- NURBS (m2acd-nurbs), wrapped by m2acd.nurbs ---------------------------------------------

class NurbsCurve:
    """A clamped NURBS curve (NURBS Book Eq. 4.1) in D = 1..7 dimensions."""

    def __init__(self, degree: int, knots: ArrayLike, control_points: ArrayLike, weights: Optional[ArrayLike] = None) -> None: ...
    @property
    def degree(self) -> int: ...
    @property
    def dim(self) -> int: ...
    @property
    def knots(self) -> F64: ...
    @property
    def control_points(self) -> F64: ...
    @property
    def weights(self) -> F64: ...
    @property
    def domain(self) -> tuple[float, float]: ...
    def set_weight(self, i: int, w: float) -> None: ...
    def evaluate(self, u: ArrayLike) -> F64:
        """C(u): (D,) for a scalar u, (M, D) for u (M,)."""
    def derivative(self, u: ArrayLike, order: int = 1) -> F64:
        """d^k C/du^k, k = order in 0..=3."""
    def curvature(self, u: float) -> float: ...
    def g0_max_gap(self) -> float: ...
    def sample_by_arc_length(self, count: int) -> F64: ...
    def resample(self, period_s: float = 0.016, max_speed: float = 0.25, max_accel: float = 1.0) -> Resampled: ...

class Resampled:
    """A re-timed curve."""

    @property
    def time_s(self) -> F64: ...
    @property
    def u(self) -> F64: ...
    @property
    def position(self) -> F64: ...
    @property
    def velocity(self) -> F64: ...
    @property
    def acceleration(self) -> F64: ...
    @property
    def max_jerk(self) -> float: ...
    def __len__(self) -> int: ...

def nurbs_interpolate(points: ArrayLike, degree: int = 3, parametrization: str = "chord", end_tangents: Optional[ArrayLike] = None) -> NurbsCurve: ...
def nurbs_approximate(
    points: ArrayLike,
    degree: int = 3,
    control_points: Optional[int] = None,
    tolerance: Optional[float] = None,
    parametrization: str = "chord",
    smoothing: float = 0.0,
    floor: float = 1e-4,
) -> tuple[NurbsCurve, dict]: ...
def nurbs_keypoints(points: ArrayLike, k: int, turning_share: float = 0.3, turning_window: int = 2) -> npt.NDArray[np.int64]: ...
def nurbs_smooth_keypoints(points: ArrayLike, k: int = 11, degree: int = 3, parametrization: str = "chord") -> NurbsCurve: ...
def nurbs_polyline_metric(samples: ArrayLike, metric: str) -> float: ...
def nurbs_turning_angles(samples: ArrayLike) -> F64: ...
def nurbs_compare_smoothness(raw: ArrayLike, curve: NurbsCurve) -> dict: ...

# --- simulation (m2acd-sim), wrapped by m2acd.envs -----------------------------------------

OBSERVATION_NAMES: list[str]
OBS_DIM: int
ACTION_DIM: int

def default_task_config_json() -> str:
    """The default TaskConfig as JSON."""

def validate_task_config_json(config_json: str) -> str:
    """Validates a TaskConfig JSON (defaults fill missing fields); returns the complete JSON."""

class ReachTask:
    """One reach-task env (rapier simulation, IK, TSR reward)."""

    def __init__(self, config_json: str, robot: Optional[Robot] = None, ik_solver: str = "auto") -> None: ...
    @property
    def config_json(self) -> str: ...
    def reset(self, seed: int) -> npt.NDArray[np.float32]: ...
    def reset_next(self) -> npt.NDArray[np.float32]: ...
    def reset_to(self, start_q_rad: ArrayLike, target_m: ArrayLike) -> npt.NDArray[np.float32]: ...
    def step(self, action: ArrayLike) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict]: ...
    def observation(self) -> npt.NDArray[np.float32]: ...
    def last_info(self) -> dict: ...
    def link_poses(self) -> F64: ...
    @property
    def tcp_position_m(self) -> F64: ...
    @property
    def target_m(self) -> F64: ...
    @property
    def joint_positions_rad(self) -> F64: ...
    @property
    def joint_velocities_rad_s(self) -> F64: ...
    @property
    def link_names(self) -> list[str]: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def episode_step(self) -> int: ...
    @property
    def time_s(self) -> float: ...
    @property
    def distance_m(self) -> float: ...
    @property
    def is_done(self) -> bool: ...

class VecEnv:
    """N reach tasks stepped in parallel (GIL released), NEXT_STEP autoreset."""

    def __init__(self, config_json: str, num_envs: int, robot: Optional[Robot] = None, ik_solver: str = "auto") -> None: ...
    @property
    def num_envs(self) -> int: ...
    def reset(self, seeds: list[int]) -> npt.NDArray[np.float32]: ...
    def step(
        self, actions: ArrayLike
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.bool_], npt.NDArray[np.bool_], dict]: ...
    def link_poses(self, index: int) -> F64: ...

class McapRecorder:
    """One episode to MCAP (written to path.tmp, renamed by finish()): a ROS 2 bag
    (profile="ros2", needs the task) or the Foxglove JSON channels (profile="json")."""

    def __init__(
        self, path: Union[str, PathLike[str]], profile: str = "ros2", task: Optional[ReachTask] = None
    ) -> None: ...
    def record(self, task: ReachTask, reward: float = 0.0, action: Optional[ArrayLike] = None) -> None: ...
    def finish(self) -> str: ...
    @property
    def is_open(self) -> bool: ...

class Scene:
    """Static obstacles in the robot's ``base`` frame (our JSON format or MoveIt YAML)."""
    def __init__(self, obstacles: Optional[list[dict]] = None) -> None: ...
    @staticmethod
    def from_file(path: Union[str, PathLike]) -> Scene: ...
    def to_json(self) -> str: ...
    @property
    def names(self) -> list[str]: ...
    def __len__(self) -> int: ...

class CollisionModel:
    """The collision model of a robot in a scene (``m2acd-scene``)."""
    def __init__(self, robot: Robot, scene: Scene, srdf: Optional[Union[str, PathLike]] = None, padding_m: float = 0.0) -> None: ...
    @staticmethod
    def from_urdf(urdf_path: Union[str, PathLike], scene: Scene, srdf: Optional[Union[str, PathLike]] = None, padding_m: float = 0.0) -> CollisionModel: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def link_names(self) -> list[str]: ...
    @property
    def obstacle_names(self) -> list[str]: ...
    @property
    def self_pairs(self) -> list[tuple[str, str]]: ...
    def is_valid(self, q: ArrayLike) -> bool: ...
    def contacts(self, q: ArrayLike) -> dict[str, bool]: ...
    def min_distance(self, q: ArrayLike) -> tuple[float, str, str]: ...
    def motion_valid(self, q0: ArrayLike, q1: ArrayLike) -> bool: ...
    def are_valid(self, qs: ArrayLike) -> npt.NDArray[np.bool_]: ...
    def min_distances(self, qs: ArrayLike) -> F64: ...
    def motions_valid(self, q0s: ArrayLike, q1s: ArrayLike) -> npt.NDArray[np.bool_]: ...

class Policy:
    """A trained policy acting by its file's rule (``m2acd-planner``)."""
    @staticmethod
    def load(directory: Union[str, PathLike]) -> Policy: ...
    @staticmethod
    def default() -> Policy: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def act_dim(self) -> int: ...
    @property
    def algorithm(self) -> str: ...
    def act(self, obs: ArrayLike) -> npt.NDArray[np.float32]: ...

def plan(start: ArrayLike, target: ArrayLike, *, policy: Optional[Union[Policy, str, PathLike]] = None, start_rpy: Optional[ArrayLike] = None,
         smoothing: str = "keypoints", keypoints: int = 11, tolerance_m: float = 0.006, max_speed_m_s: float = 0.25,
         max_accel_m_s2: float = 1.0) -> dict: ...
