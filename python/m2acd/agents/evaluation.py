"""Evaluation of a policy on held-out episodes of a (native) vector env.

Episode ``i`` of an evaluation is the episode that sub-env ``j`` starts after
``reset(seed=EVAL_SEED_BASE + b·M)`` (batch ``b`` of ``M`` sub-envs, ``i = b·M + j``), i.e. it is
defined by the seed ``EVAL_SEED_BASE + i`` alone. Training only ever resets with seeds below
``EVAL_SEED_BASE`` (see :func:`m2acd.agents.loop.train_reset_seed`), so the two never overlap.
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
    """Run ``episodes`` episodes with the noiseless ``act(obs [M, 26]) -> actions [M, 3]``.

    ``env`` is a vector env with NEXT_STEP autoreset (M = ``env.num_envs``); after a sub-env's
    episode ends its further steps are ignored until the batch is done.
    """
    if episodes <= 0:
        raise ValueError(f"episodes must be positive, got {episodes}")
    m = env.num_envs
    n_batches = -(-episodes // m)
    lens, succ, dist, rets = [], [], [], []
    t0 = time.perf_counter()
    for b in range(n_batches):
        obs, _ = env.reset(seed=seed_base + b * m)
        done = np.zeros(m, bool)
        ret = np.zeros(m)
        steps = np.zeros(m, int)
        ok = np.zeros(m, bool)
        final = np.zeros(m)
        while not done.all():
            obs, r, term, trunc, info = env.step(act(obs))
            live = ~done
            ret[live] += r[live]
            steps[live] += 1
            ended = live & (term | trunc)
            if ended.any():
                s = np.asarray(info.get("is_success", term), bool)
                ok[ended] = (s & term)[ended]
                final[ended] = np.linalg.norm(obs[ended][:, DELTA_SLICE], axis=1)
                done |= ended
        lens.append(steps)
        succ.append(ok)
        dist.append(final)
        rets.append(ret)
    wall = time.perf_counter() - t0
    lens_a, succ_a = np.concatenate(lens)[:episodes], np.concatenate(succ)[:episodes]
    dist_a, ret_a = np.concatenate(dist)[:episodes], np.concatenate(rets)[:episodes]
    return EvalResult(
        episodes=episodes,
        success_rate=float(succ_a.mean()),
        mean_steps_to_success=float(lens_a[succ_a].mean()) if succ_a.any() else 0.0,
        mean_final_distance_m=float(dist_a.mean()),
        max_final_distance_m=float(dist_a.max()),
        mean_return=float(ret_a.mean()),
        time_per_episode_s=wall / episodes,
    )
