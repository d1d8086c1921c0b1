"""Evaluation of a policy on held-out episodes of a (native) vector env.

The ``M`` sub-envs are reset once with ``seed = seed_base`` (sub-env ``j`` gets
``seed_base + j``) and each then plays ``ceil(episodes / M)`` consecutive episodes (its NEXT_STEP
autoresets draw them from its own seeded RNG); episode ``i = k·M + j`` is sub-env ``j``'s
``k``-th. The set is therefore fixed by ``(seed_base, M, episodes)``. Training only ever
resets with seeds below ``EVAL_SEED_BASE`` (see :func:`m2acd.agents.loop.train_reset_seed`), so
training and evaluation episodes come from different seeds. (Consecutive episodes per sub-env,
rather than one batch per reset, keep the sub-envs that finish early from burning resets.)
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

#: First evaluation episode seed; training seeds stay below it.
EVAL_SEED_BASE = 1 << 30
#: Where ``delta_x, delta_y, delta_z`` (target − tcp, m) sit in the 26-dim observation.
DELTA_SLICE = slice(20, 23)


@dataclass
class EvalResult:
    """Outcome of :func:`evaluate` over ``episodes`` held-out episodes."""

    episodes: int
    """Number of episodes."""
    success_rate: float
    """Fraction that terminated with ``info["is_success"]``."""
    mean_steps_to_success: float
    """Mean episode length of the successful episodes (NaN-free: 0 when none succeeded)."""
    mean_final_distance_m: float
    """Mean ‖target − tcp‖ at the end of the episode (m)."""
    max_final_distance_m: float
    """Largest final distance (m)."""
    mean_return: float
    """Mean undiscounted episode return."""
    time_per_episode_s: float
    """Wall-clock of the evaluation divided by ``episodes`` (s; vectorised, so amortised)."""

    def to_dict(self) -> dict:
        return asdict(self)


ActFn = Callable[[np.ndarray], np.ndarray]


def evaluate(act: ActFn, env, episodes: int, seed_base: int = EVAL_SEED_BASE) -> EvalResult:
    """Run ``episodes`` episodes with the noiseless ``act(obs [M, obs_dim]) -> actions [M, 3]``.

    ``env`` is a vector env with NEXT_STEP autoreset (M = ``env.num_envs``); each sub-env plays
    ``ceil(episodes / M)`` consecutive episodes, the first ``episodes`` (in order ``k·M + j``)
    are reported.
    """
    if episodes <= 0:
        raise ValueError(f"episodes must be positive, got {episodes}")
    m = env.num_envs
    quota = -(-episodes // m)
    lens = np.zeros((quota, m), int)
    succ = np.zeros((quota, m), bool)
    dist = np.zeros((quota, m))
    rets = np.zeros((quota, m))
    t0 = time.perf_counter()
    obs, _ = env.reset(seed=seed_base)
    count = np.zeros(m, int)
    ret = np.zeros(m)
    steps = np.zeros(m, int)
    resetting = np.zeros(m, bool)  # NEXT_STEP: the step after an episode end only resets
    while (count < quota).any():
        obs, r, term, trunc, info = env.step(act(obs))
        counting = ~resetting & (count < quota)
        ret[counting] += r[counting]
        steps[counting] += 1
        ended = counting & (term | trunc)
        if ended.any():
            s = np.asarray(info.get("is_success", term), bool) & term
            j = np.flatnonzero(ended)
            k = count[j]
            lens[k, j], succ[k, j], rets[k, j] = steps[j], s[j], ret[j]
            dist[k, j] = np.linalg.norm(obs[j][:, DELTA_SLICE], axis=1)
            count[j] += 1
            ret[j], steps[j] = 0.0, 0
        resetting = ~resetting & (term | trunc)
    wall = time.perf_counter() - t0
    lens_a, succ_a = lens.reshape(-1)[:episodes], succ.reshape(-1)[:episodes]
    dist_a, ret_a = dist.reshape(-1)[:episodes], rets.reshape(-1)[:episodes]
    return EvalResult(
        episodes=episodes,
        success_rate=float(succ_a.mean()),
        mean_steps_to_success=float(lens_a[succ_a].mean()) if succ_a.any() else 0.0,
        mean_final_distance_m=float(dist_a.mean()),
        max_final_distance_m=float(dist_a.max()),
        mean_return=float(ret_a.mean()),
        time_per_episode_s=wall / episodes,
    )
