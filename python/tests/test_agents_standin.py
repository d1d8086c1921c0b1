"""A pure-numpy stand-in of the reach env (same spaces and vector semantics), for fast agent tests.

A point (the "TCP") moves by ``0.02 m · clip(a, −1, 1)`` per step toward a target placed at a
distance in ``[min_target_distance_m, max_target_distance_m]`` from its start; success
(terminated) within 0.01 m, truncation after 100 steps. The observation is the real env's 26-dim
layout (q and qd are zeros here). ``PointReachVecEnv`` is its native vector version with
NEXT_STEP autoreset: sub-env ``i`` of ``reset(seed=s)`` draws from ``default_rng(s + i)``.
Registered as ``m2acd-test/PointReach-v0``; use the id ``test_agents_standin:m2acd-test/PointReach-v0``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

ENV_ID = "m2acd-test/PointReach-v0"
FULL_ID = f"test_agents_standin:{ENV_ID}"
STEP_M = 0.02
SUCCESS_M = 0.01
MAX_STEPS = 100
START_M = np.array([0.5448, 0.0229, 0.4706])
OBSERVATION_NAMES = (
    [f"q{i}" for i in range(1, 8)]
    + [f"qd{i}" for i in range(1, 8)]
    + ["tcp_x", "tcp_y", "tcp_z", "target_x", "target_y", "target_z", "delta_x", "delta_y", "delta_z"]
    + ["prev_action_x", "prev_action_y", "prev_action_z"]
)


ROBOT = "point"


def _potential(d: np.ndarray) -> np.ndarray:
    """The real env's TSR potential Φ(d) = ∫₀ᵈ ρ/0.005 + (1 − ρ)/0.02 (r_min 0.03, r_max 0.12)."""
    r_min, r_max, a, c = 0.03, 0.12, 1 / 0.02, 1 / 0.005
    span = r_max - r_min
    d = np.maximum(d, 0.0)
    near = np.where(d <= r_min, d,
                    np.where(d < r_max, r_min + (span**3 - (r_max - np.minimum(d, r_max)) ** 3) / (3 * span**2),
                             r_min + span / 3))
    return a * (d - near) + c * near


def _reward(kind: str, d: np.ndarray, d_prev: np.ndarray, success: np.ndarray, timeout: np.ndarray) -> np.ndarray:
    """Like the real env: TSR = Φ(d_prev) − Φ(d) with the two-stage gain, plus the terminals."""
    if kind == "dense":
        return (-d + 1.0 * success).astype(np.float32)
    if kind == "sparse":
        return np.where(success, 0.0, -1.0).astype(np.float32)
    return (_potential(d_prev) - _potential(d) + 1.0 * success - 0.5 * timeout).astype(np.float32)


class PointReachVecEnv(VectorEnv):
    """``num_envs`` point-reach tasks stepped together (NEXT_STEP autoreset)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, reward: str = "tsr", min_target_distance_m: float = 0.02,
                 max_target_distance_m: float = 0.1, render_mode=None) -> None:
        if reward not in ("tsr", "dense", "sparse"):
            raise ValueError(f"reward must be tsr|dense|sparse, got {reward!r}")
        self.num_envs = num_envs
        self.reward_kind = reward
        self.dist = (float(min_target_distance_m), float(max_target_distance_m))
        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, (26,), np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self.rngs = [np.random.default_rng(i) for i in range(num_envs)]
        self.tcp = np.zeros((num_envs, 3))
        self.target = np.zeros((num_envs, 3))
        self.prev = np.zeros((num_envs, 3))
        self.t = np.zeros(num_envs, int)
        self.needs_reset = np.zeros(num_envs, bool)

    def _reset_one(self, i: int) -> None:
        r = self.rngs[i]
        start = START_M + r.uniform(-0.05, 0.05, 3)
        u = r.normal(size=3)
        u /= np.linalg.norm(u)
        self.tcp[i] = start
        self.target[i] = start + u * r.uniform(*self.dist)
        self.prev[i] = 0.0
        self.t[i] = 0

    def _obs(self) -> np.ndarray:
        n = self.num_envs
        z = np.zeros((n, 14))
        return np.concatenate([z, self.tcp, self.target, self.target - self.tcp, self.prev], 1).astype(np.float32)

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self.rngs = [np.random.default_rng(seed + i) for i in range(self.num_envs)]
        for i in range(self.num_envs):
            self._reset_one(i)
        self.needs_reset[:] = False
        return self._obs(), {}

    def step(self, actions):
        a = np.clip(np.asarray(actions, np.float64).reshape(self.num_envs, 3), -1, 1)
        live = ~self.needs_reset
        d_prev = np.linalg.norm(self.target - self.tcp, axis=1)
        self.tcp[live] += STEP_M * a[live]
        self.prev[live] = a[live]
        self.t[live] += 1
        d = np.linalg.norm(self.target - self.tcp, axis=1)
        success = (d < SUCCESS_M) & live
        term = success.copy()
        trunc = (self.t >= MAX_STEPS) & live & ~term
        rew = np.where(live, _reward(self.reward_kind, d, d_prev, success, trunc), 0.0).astype(np.float32)
        for i in np.flatnonzero(~live):
            self._reset_one(i)
        obs = self._obs()
        self.needs_reset = term | trunc
        info = {"is_success": success, "_is_success": np.ones(self.num_envs, bool)}
        return obs, rew, term, trunc, info


class PointReachEnv(gym.Env):
    """The single-env version (a 1-env vector env underneath)."""

    metadata = {"render_modes": []}

    def __init__(self, **kwargs) -> None:
        self.vec = PointReachVecEnv(1, **kwargs)
        self.observation_space = self.vec.single_observation_space
        self.action_space = self.vec.single_action_space

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        obs, _ = self.vec.reset(seed=seed if seed is not None else int(self.np_random.integers(2**31)))
        return obs[0], {}

    def step(self, action):
        obs, r, te, tr, info = self.vec.step(np.asarray(action)[None])
        self.vec.needs_reset[:] = False
        return obs[0], float(r[0]), bool(te[0]), bool(tr[0]), {"is_success": bool(info["is_success"][0])}


if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point=PointReachEnv, vector_entry_point=PointReachVecEnv)


def test_standin_reaches_with_the_straight_line_policy():
    env = gym.make_vec(FULL_ID, num_envs=4, vectorization_mode="vector_entry_point")
    obs, _ = env.reset(seed=3)
    reached = np.zeros(4, bool)
    for _ in range(20):
        obs, r, te, tr, info = env.step(np.clip(obs[:, 20:23] / STEP_M, -1, 1))
        assert not tr.any()
        reached |= te & info["is_success"]
    assert reached.all()


def test_standin_autoreset_is_next_step_and_seeded():
    env = gym.make_vec(FULL_ID, num_envs=2, vectorization_mode="vector_entry_point")
    o1, _ = env.reset(seed=5)
    o2, _ = env.reset(seed=5)
    np.testing.assert_array_equal(o1, o2)
    obs = o1
    for _ in range(MAX_STEPS):
        obs, r, te, tr, _ = env.step(np.zeros((2, 3), np.float32))
    assert tr.all()
    obs2, r2, te2, tr2, _ = env.step(np.ones((2, 3), np.float32))
    assert (r2 == 0).all() and not te2.any() and not tr2.any()
    assert np.allclose(obs2[:, 23:], 0.0)  # prev_action cleared by the reset
