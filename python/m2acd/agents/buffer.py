"""The replay buffer ``B = {(s_t, a_t, r_t, s_{t+1}, d_t)}`` of Algorithm 1, step 4.

Preallocated numpy ring buffer: adding a batch of transitions from the vector env is a few
slice assignments, sampling a minibatch is one ``Generator.integers`` draw and one fancy-index per
field, never a Python loop over samples. ``d_t`` is the *terminated* flag only (a time-limit
truncation still bootstraps, y = r + γ·V(s')).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Batch:
    """A minibatch of raw (unnormalized) transitions, float32 numpy arrays with a leading batch axis."""

    obs: np.ndarray
    """``s_t``, shape ``[n, obs_dim]``."""
    act: np.ndarray
    """``a_t`` in ``[-1, 1]``, shape ``[n, act_dim]``."""
    rew: np.ndarray
    """``r_t``, shape ``[n]``."""
    next_obs: np.ndarray
    """``s_{t+1}``, shape ``[n, obs_dim]``."""
    done: np.ndarray
    """``d_t`` ∈ {0, 1} (1 = terminated, no bootstrap), shape ``[n]``."""


class ReplayBuffer:
    """A fixed-capacity FIFO replay buffer over float32 arrays.

    Once full, the oldest transitions are overwritten (ring). Sampling is uniform with replacement.
    """

    def __init__(self, capacity: int, obs_dim: int, act_dim: int) -> None:
        if capacity <= 0 or obs_dim <= 0 or act_dim <= 0:
            raise ValueError(f"capacity, obs_dim and act_dim must be positive, got {capacity}, {obs_dim}, {act_dim}")
        self.capacity = int(capacity)
        self.obs = np.zeros((capacity, obs_dim), np.float32)
        self.act = np.zeros((capacity, act_dim), np.float32)
        self.rew = np.zeros(capacity, np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), np.float32)
        self.done = np.zeros(capacity, np.float32)
        self.pos = 0
        """Index of the next write."""
        self.size = 0
        """Number of stored transitions (≤ capacity)."""

    def __len__(self) -> int:
        return self.size

    def add(self, obs: np.ndarray, act: np.ndarray, rew: np.ndarray, next_obs: np.ndarray, done: np.ndarray) -> None:
        """Append ``n`` transitions (leading axis ``n``; ``n`` may exceed the free space: it wraps)."""
        n = len(rew)
        if n == 0:
            return
        if not (len(obs) == len(act) == len(next_obs) == len(done) == n):
            raise ValueError("add(): all fields need the same leading length")
        if n > self.capacity:  # only the newest `capacity` survive anyway
            obs, act, rew, next_obs, done = (x[-self.capacity :] for x in (obs, act, rew, next_obs, done))
            n = self.capacity
        idx = (self.pos + np.arange(n)) % self.capacity
        self.obs[idx] = obs
        self.act[idx] = act
        self.rew[idx] = rew
        self.next_obs[idx] = next_obs
        self.done[idx] = done
        self.pos = int((self.pos + n) % self.capacity)
        self.size = int(min(self.size + n, self.capacity))

    def sample(self, rng: np.random.Generator, n: int) -> Batch:
        """``n`` transitions drawn uniformly with replacement using ``rng``."""
        if self.size == 0:
            raise ValueError("sample() from an empty replay buffer")
        i = rng.integers(0, self.size, size=n)
        return Batch(self.obs[i], self.act[i], self.rew[i], self.next_obs[i], self.done[i])

    def state_dict(self) -> dict:
        """The stored transitions (only the filled part) and the ring position."""
        s = self.size
        return {
            "capacity": self.capacity,
            "pos": self.pos,
            "size": s,
            "obs": self.obs[:s].copy(),
            "act": self.act[:s].copy(),
            "rew": self.rew[:s].copy(),
            "next_obs": self.next_obs[:s].copy(),
            "done": self.done[:s].copy(),
        }

    def load_state_dict(self, state: dict) -> None:
        """Restore :meth:`state_dict` output (capacity and shapes must match)."""
        if int(state["capacity"]) != self.capacity:
            raise ValueError(f"buffer capacity {state['capacity']} != configured {self.capacity}")
        s = int(state["size"])
        for name in ("obs", "act", "rew", "next_obs", "done"):
            arr = np.asarray(state[name], np.float32)
            dst = getattr(self, name)
            if arr.shape != (s, *dst.shape[1:]):
                raise ValueError(f"buffer field {name} has shape {arr.shape}, expected {(s, *dst.shape[1:])}")
            dst[:s] = arr
        self.size, self.pos = s, int(state["pos"])
