"""What the four off-policy actor-critic agents share.

* :class:`AgentConfig` — the hyperparameters common to DDPG, TD3, DARC and M2ACD, with their
  defaults (each algorithm extends it by its own dataclass).
* :class:`ObsNormalizer` — the fixed affine observation map ``ŝ = (s − mean) / std`` applied
  before every network (and stored in the exported policy).
* :class:`Agent` — the base class: networks, target copies, Adam optimizers, the Polyak soft
  update ``θ⁻ ← τ·θ + (1 − τ)·θ⁻``, Gaussian exploration noise, minibatch conversion, state
  dicts for checkpoints. Each algorithm module implements only what its paper defines:
  :meth:`Agent.policy` (the noiseless acting rule), :meth:`Agent.explore` and :meth:`Agent.update`.

Actions are always in ``[-1, 1]^m`` inside the agents (tanh actors); :func:`scale_action`
maps them onto an environment's Box bounds.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import math
import numbers
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from m2acd.agents.buffer import Batch
from m2acd.agents.networks import q_value

#: The default :attr:`AgentConfig.obs_fixed_scale`: the target − TCP offset in units of the
#: maximal Cartesian step (the reach task's default ``max_step_m``, 0.02 m).
DELTA_SCALE_M: dict[str, float] = {"delta_x": 0.02, "delta_y": 0.02, "delta_z": 0.02}


#: The largest replay buffer :meth:`AgentConfig.validate` accepts (transitions; about 3.5 GB of
#: float32 transitions of the obstacle env): a larger one is a typo, not a plan, and failed
#: with numpy's allocation error of hundreds of TiB.
MAX_BUFFER_SIZE = 10_000_000


@dataclass
class AgentConfig:
    """Hyperparameters shared by all four algorithms (defaults tuned for the SCR3 reach task)."""

    hidden_sizes: tuple[int, ...] = (64, 64)
    """Hidden layer widths of every actor and critic MLP (ReLU)."""
    actor_lr: float = 1e-3
    """Adam learning rate β of the actors (Eq. 17)."""
    critic_lr: float = 1e-3
    """Adam learning rate α of the critics (Eq. 16)."""
    gamma: float = 0.9
    """Discount factor γ of the TD target (Eq. 13). Episodes are at most ``max_steps`` long
    (100 by default, 200 for the obstacle ids)."""
    tau: float = 0.005
    """Soft target update rate τ (Eq. 18–19): ``θ⁻ ← τ·θ + (1 − τ)·θ⁻``."""
    target_update_interval: int = 1
    """Gradient steps between soft target updates (the paper's "network update rate")."""
    batch_size: int = 128
    """Minibatch size N of the losses (Eq. 15)."""
    buffer_size: int = 100_000
    """Replay buffer capacity (transitions)."""
    learning_starts: int = 500
    """Env transitions collected with uniform random actions before learning starts; the
    observation normalizer is frozen from them."""
    updates_per_step: float = 1.0
    """Gradient steps per collected env transition (update-to-data ratio)."""
    exploration_noise: float = 0.1
    """Std of the Gaussian action noise ξ added while collecting data (action units, [-1, 1])."""
    epsilon_min: float = 0.01
    """ε-greedy exploration, shared by every algorithm (applied by :meth:`Agent.act_numpy` on top
    of each algorithm's own :meth:`Agent.explore`): with probability ``ε_k`` a collected action is
    uniform in ``[-1, 1]^m``, ``ε_k = ε_min + (1 − ε_min)·exp(−k / epsilon_decay_episodes)`` after
    ``k`` finished episodes. ``ε_min`` is the paper's "exploration rate" (Table 1: 1e-2). The
    paper gives ε-greedy to M2ACD; it is one option here so that every algorithm explores alike."""
    epsilon_decay_episodes: float = 10.0
    """EpsilonDecay of the ε schedule, in finished episodes (Table 1: 10); 0 disables ε-greedy."""
    normalize_obs: bool = True
    """Normalize observations by the mean/std of the warm-up transitions (frozen afterwards)."""
    obs_std_floor: float = 1e-2
    """Lower bound of a normalizer std (constant features are not blown up)."""
    obs_fixed_scale: dict[str, float] = field(default_factory=lambda: dict(DELTA_SCALE_M))
    """Observation features (by the env's observation names) normalized by a fixed scale instead
    of the warm-up statistics: ``ŝ_j = s_j / scale_j`` (mean 0). The default measures the
    target − TCP offset (``delta_x/y/z``, metres) in maximal steps (0.02 m) where the warm-up std
    would be ~0.2 m, so the millimetre corrections that decide success inside the 1 cm radius are
    visible to the networks (on the full reach task this cut M2ACD's env steps to 95 % success
    from > 5,000 to ~3,000; BENCHMARKS.md). Names the env does not have are ignored; ``{}``
    disables it."""
    max_grad_norm: float = 0.0
    """Clip gradient norms to this value before each Adam step; 0 disables clipping."""
    action_l2: float = 0.3
    """Weight λ_a of the actor's action penalty ``λ_a·mean(μ(ŝ)²)`` added to every actor loss
    (:meth:`Agent.policy_loss`); keeps the tanh outputs off saturation early in training, where
    their gradient vanishes (the ``action_l2`` of OpenAI baselines' HER-DDPG). 0 disables it (the
    ``paper`` preset: Eq. 17 alone)."""
    caps_temporal: float = 0.0
    """Weight λ_T of the temporal smoothness term of CAPS (Mysore et al., "Regularizing action
    policies for smooth control with reinforcement learning", ICRA 2021, Eq. 4):
    ``λ_T·mean ‖μ(ŝ) − μ(ŝ')‖₂`` over the minibatch's transitions ``(s, s')``, added to every actor
    loss (:meth:`Agent.policy_loss`): consecutive states ask for nearby actions, so the rollout's
    path jitters less. 0 (default) disables it; the term is not in the paper of this project."""

    def validate(self) -> None:
        """Raise ``ValueError`` for a hyperparameter of the wrong type (a ``float`` field that is
        not a finite number, an ``int`` field that is not a whole number, a ``bool`` that is not
        ``True``/``False``, ...) or out of its range. A whole number given as a float for an
        ``int`` field (``1e5``) is taken as that integer."""
        self._check_types()
        checks = [
            (len(self.hidden_sizes) > 0 and all(int(h) > 0 for h in self.hidden_sizes), "hidden_sizes must be positive"),
            (self.actor_lr > 0 and self.critic_lr > 0, "learning rates must be > 0"),
            (0.0 <= self.gamma < 1.0, "gamma must be in [0, 1)"),
            (0.0 < self.tau <= 1.0, "tau must be in (0, 1]"),
            (self.target_update_interval >= 1, "target_update_interval must be >= 1"),
            (self.batch_size >= 1, "batch_size must be >= 1"),
            (self.buffer_size >= self.batch_size, "buffer_size must be >= batch_size"),
            (self.buffer_size <= MAX_BUFFER_SIZE, f"buffer_size must be <= {MAX_BUFFER_SIZE:,} transitions"),
            (self.learning_starts >= 1, "learning_starts must be >= 1"),
            (self.updates_per_step > 0, "updates_per_step must be > 0"),
            (self.exploration_noise >= 0, "exploration_noise must be >= 0"),
            (0.0 <= self.epsilon_min <= 1.0, "epsilon_min must be in [0, 1]"),
            (self.epsilon_decay_episodes >= 0, "epsilon_decay_episodes must be >= 0"),
            (self.obs_std_floor > 0, "obs_std_floor must be > 0"),
            (isinstance(self.obs_fixed_scale, dict)
             and all(isinstance(v, (int, float)) and math.isfinite(v) and v > 0 for v in self.obs_fixed_scale.values()),
             "obs_fixed_scale values must be finite and > 0"),
            (self.max_grad_norm >= 0, "max_grad_norm must be >= 0"),
            (self.action_l2 >= 0, "action_l2 must be >= 0"),
            (math.isfinite(self.caps_temporal) and self.caps_temporal >= 0, "caps_temporal must be finite and >= 0"),
        ]
        for ok, msg in checks:
            if not ok:
                raise ValueError(f"{type(self).__name__}: {msg}")

    def _check_types(self) -> None:
        name = type(self).__name__
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            kind = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
            bad = None
            if kind == "float":
                if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
                    bad = "a finite number"
            elif kind == "int":
                if isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) \
                        and float(v).is_integer():
                    object.__setattr__(self, f.name, int(v))
                else:
                    bad = "a whole number"
            elif kind == "bool":
                if not isinstance(v, (bool, np.bool_)):
                    bad = "true or false"
            elif kind.startswith("tuple[int"):
                if not isinstance(v, (tuple, list)) or not all(
                    isinstance(h, numbers.Integral) and not isinstance(h, bool) for h in v
                ):
                    bad = "a list of whole numbers"
                else:
                    object.__setattr__(self, f.name, tuple(int(h) for h in v))
            elif kind.startswith("dict"):
                if not isinstance(v, dict):
                    bad = "an object (dict)"
            if bad:
                raise ValueError(f"{name}: {f.name} must be {bad}, got {v!r}")

    def epsilon(self, episodes: int) -> float:
        """``ε_k = ε_min + (1 − ε_min)·exp(−k / EpsilonDecay)`` after ``k`` finished episodes (0 when
        ``epsilon_decay_episodes`` is 0)."""
        if self.epsilon_decay_episodes == 0:
            return 0.0
        return self.epsilon_min + (1.0 - self.epsilon_min) * math.exp(-episodes / self.epsilon_decay_episodes)

    def to_dict(self) -> dict:
        """JSON-able field values."""
        d = dataclasses.asdict(self)
        d["hidden_sizes"] = list(self.hidden_sizes)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> AgentConfig:
        """Inverse of :meth:`to_dict`; unknown keys are an error."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise ValueError(f"{cls.__name__}: unknown hyperparameters {sorted(unknown)}")
        cfg = cls(**d)  # `validate` checks the types (`hidden_sizes` as a list becomes a tuple)
        cfg.validate()
        return cfg


class ObsNormalizer(nn.Module):
    """The fixed affine map ``ŝ = (s − mean) / std`` (identity until :meth:`fit`)."""

    def __init__(self, obs_dim: int) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(obs_dim))
        self.register_buffer("std", torch.ones(obs_dim))
        self.register_buffer("fitted", torch.zeros((), dtype=torch.bool))

    def fit(self, obs: np.ndarray, std_floor: float, fixed_scale: dict[int, float] | None = None) -> None:
        """Set mean/std from samples ``obs [n, obs_dim]``: ``std = max(std(obs), std_floor)``;
        features ``j`` in ``fixed_scale`` get ``mean = 0``, ``std = fixed_scale[j]`` instead."""
        obs64 = np.asarray(obs, np.float64)
        if obs64.ndim != 2 or len(obs64) == 0 or not np.all(np.isfinite(obs64)):
            raise ValueError("ObsNormalizer.fit needs a finite, non-empty [n, obs_dim] array")
        mean, std = obs64.mean(0), np.maximum(obs64.std(0), std_floor)
        for j, scale in (fixed_scale or {}).items():
            mean[j], std[j] = 0.0, scale
        self.mean.copy_(torch.from_numpy(mean.astype(np.float32)))
        self.std.copy_(torch.from_numpy(std.astype(np.float32)))
        self.fitted.fill_(True)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return (obs - self.mean) / self.std


@contextlib.contextmanager
def seeded(seed: int) -> Iterator[None]:
    """Run a block with the global torch RNG seeded to ``seed``, restoring it afterwards.

    Used for network initialisation, so an agent's initial weights depend only on its seed.
    """
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        yield


def soft_update(target: nn.Module, online: nn.Module, tau: float) -> None:
    """Polyak averaging (Eq. 18–19): ``θ⁻ ← τ·θ + (1 − τ)·θ⁻`` for every parameter, in place."""
    with torch.no_grad():
        tp = list(target.parameters())
        op = list(online.parameters())
        torch._foreach_lerp_(tp, op, tau)


def scale_action(action: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Map an action in ``[-1, 1]`` to the Box ``[low, high]``: ``low + (a + 1)·(high − low)/2``."""
    return low + (np.clip(action, -1.0, 1.0) + 1.0) * 0.5 * (high - low)


@dataclass
class TorchBatch:
    """A minibatch as torch tensors, observations already normalized (ŝ)."""

    obs: torch.Tensor
    act: torch.Tensor
    rew: torch.Tensor
    next_obs: torch.Tensor
    done: torch.Tensor


#: ``sample(n)`` draws a minibatch of ``n`` transitions (the loop binds buffer and RNG).
Sampler = Callable[[int], Batch]


class Agent:
    """Base class of the off-policy agents (one instance = online + target networks + optimizers).

    Subclasses build their networks in ``__init__`` via :meth:`_add_network` and implement
    :meth:`policy`, :meth:`explore` and :meth:`update`.
    """

    #: Algorithm name (``"ddpg"``, ``"td3"``, ``"darc"``, ``"m2acd"``).
    name: str = "base"
    #: Acting rule written into the exported policy (``"actor"``, ``"darc"``, ``"m2acd-eq8"``).
    acting: str = "actor"

    def __init__(self, obs_dim: int, act_dim: int, config: AgentConfig, seed: int) -> None:
        config.validate()
        self.obs_dim, self.act_dim, self.config, self.seed = obs_dim, act_dim, config, seed
        self.normalizer = ObsNormalizer(obs_dim)
        self.gen = torch.Generator().manual_seed(int(seed) + 1)
        """Torch RNG for exploration and target-policy noise (checkpointed)."""
        self.online: dict[str, nn.Module] = {}
        self.targets: dict[str, nn.Module] = {}
        self.optimizers: dict[str, torch.optim.Optimizer] = {}
        self._pairs: dict[str, tuple[list[torch.Tensor], list[torch.Tensor]]] = {}
        self.updates = 0
        """Gradient steps taken so far."""

    # -- construction helpers -------------------------------------------------------------
    def _add_network(self, name: str, net: nn.Module, target: bool = True) -> nn.Module:
        """Register an online network (and a deep-copied target, θ⁻ = θ, if ``target``)."""
        self.online[name] = net
        if target:
            t = copy.deepcopy(net)
            for p in t.parameters():
                p.requires_grad_(False)
            self.targets[name] = t
            self._pairs[name] = (list(t.parameters()), list(net.parameters()))
        return net

    def soft_update_target(self, name: str) -> None:
        """Eq. 18–19 for one network: ``θ⁻ ← τ·θ + (1 − τ)·θ⁻`` (cached parameter lists)."""
        tp, op = self._pairs[name]
        with torch.no_grad():
            torch._foreach_lerp_(tp, op, self.config.tau)

    def _add_optimizer(self, name: str, nets: list[str], lr: float) -> torch.optim.Optimizer:
        """One Adam over the parameters of ``nets`` (the fused implementation: one kernel per step)."""
        params = [p for n in nets for p in self.online[n].parameters()]
        try:
            opt = torch.optim.Adam(params, lr=lr, fused=True)
        except (RuntimeError, TypeError):
            opt = torch.optim.Adam(params, lr=lr, foreach=True)
        self.optimizers[name] = opt
        return opt

    # -- what subclasses define ------------------------------------------------------------
    def policy(self, obs_n: torch.Tensor) -> torch.Tensor:
        """The noiseless acting rule on normalized observations ``[n, obs_dim]`` → ``[n, act_dim]``."""
        raise NotImplementedError

    def explore(self, obs_n: torch.Tensor, episodes: int) -> torch.Tensor:
        """The data-collecting action (with exploration); ``episodes`` = episodes finished so far."""
        raise NotImplementedError

    def update(self, sample: Sampler) -> dict[str, torch.Tensor]:
        """One gradient step; returns detached diagnostics (losses, mean Q)."""
        raise NotImplementedError

    # -- shared machinery ------------------------------------------------------------------
    def gaussian(self, shape: tuple[int, ...] | torch.Size, std: float) -> torch.Tensor:
        """``N(0, std²)`` noise from the agent's own generator."""
        return torch.randn(shape, generator=self.gen) * std

    def noisy(self, action: torch.Tensor) -> torch.Tensor:
        """``clip(a + ξ, −1, 1)``, ``ξ ~ N(0, exploration_noise²)`` (Eq. 7's ξ)."""
        if self.config.exploration_noise == 0:
            return action
        return (action + self.gaussian(action.shape, self.config.exploration_noise)).clamp(-1.0, 1.0)

    def epsilon_greedy(self, a: torch.Tensor, episodes: int) -> torch.Tensor:
        """Rows of ``a`` replaced, with probability ``ε_k`` (:meth:`AgentConfig.epsilon`), by
        uniform actions in ``[-1, 1]^m`` (the agent's own generator)."""
        eps = self.config.epsilon(episodes)
        if eps <= 0:
            return a
        n, m = a.shape
        random_rows = torch.rand(n, generator=self.gen) < eps
        uniform = torch.rand((n, m), generator=self.gen) * 2.0 - 1.0
        return torch.where(random_rows.unsqueeze(-1), uniform, a)

    def to_torch(self, batch: Batch) -> TorchBatch:
        """Convert a raw numpy minibatch, normalizing both observations."""
        norm = self.normalizer
        return TorchBatch(
            norm(torch.from_numpy(batch.obs)),
            torch.from_numpy(batch.act),
            torch.from_numpy(batch.rew),
            norm(torch.from_numpy(batch.next_obs)),
            torch.from_numpy(batch.done),
        )

    def step(self, opt_name: str, loss: torch.Tensor) -> None:
        """zero_grad → backward → (clip) → Adam step of one optimizer."""
        opt = self.optimizers[opt_name]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        if self.config.max_grad_norm > 0:
            params = [p for g in opt.param_groups for p in g["params"]]
            nn.utils.clip_grad_norm_(params, self.config.max_grad_norm)
        opt.step()

    def maybe_update_targets(self, names: list[str] | None = None) -> bool:
        """Soft-update the targets of ``names`` (all by default) every ``target_update_interval``
        gradient steps (Eq. 18–19); returns whether it did."""
        if self.updates % self.config.target_update_interval != 0:
            return False
        for n in names if names is not None else list(self.targets):
            self.soft_update_target(n)
        return True

    def policy_loss(
        self, actor: str, critic: str, obs_n: torch.Tensor, next_obs_n: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Deterministic policy-gradient loss of one actor against one critic:
        ``−mean Q(ŝ, μ(ŝ)) + action_l2·mean(μ(ŝ)²)`` (DDPG's actor update; the penalty is 0 by default
        in the paper presets), plus ``caps_temporal·mean ‖μ(ŝ) − μ(ŝ')‖₂`` when that weight is > 0
        (``next_obs_n``: the transitions' normalized next observations, required then)."""
        a = self.online[actor](obs_n)
        loss = -self.q(critic, obs_n, a).mean()
        if self.config.action_l2 > 0:
            loss = loss + self.config.action_l2 * a.pow(2).mean()
        if self.config.caps_temporal > 0:
            if next_obs_n is None:
                raise ValueError("policy_loss: caps_temporal > 0 needs the next observations")
            a_next = self.online[actor](next_obs_n)
            loss = loss + self.config.caps_temporal * (a - a_next).norm(dim=-1).mean()
        return loss

    def q(self, net: str, obs_n: torch.Tensor, act: torch.Tensor, target: bool = False) -> torch.Tensor:
        """``Q(ŝ, a)`` of online (or target) critic ``net`` as ``[n]``."""
        return q_value((self.targets if target else self.online)[net], obs_n, act)

    @torch.no_grad()
    def act_numpy(self, obs: np.ndarray, explore: bool = False, episodes: int = 0) -> np.ndarray:
        """Raw observations ``[n, obs_dim]`` → actions ``[n, act_dim]`` in ``[-1, 1]`` (float32)."""
        obs_n = self.normalizer(torch.as_tensor(np.asarray(obs, np.float32)))
        if explore:
            a = self.epsilon_greedy(self.explore(obs_n, episodes), episodes)
        else:
            a = self.policy(obs_n)
        return a.numpy().astype(np.float32, copy=False)

    def exported_networks(self) -> dict[str, nn.Sequential]:
        """The online networks the exported policy needs, by export name."""
        return {n: m for n, m in self.online.items()}  # type: ignore[misc]

    def state_dict(self) -> dict:
        """Everything needed to continue training bit-for-bit (weights, targets, Adam, RNG)."""
        return {
            "online": {n: m.state_dict() for n, m in self.online.items()},
            "targets": {n: m.state_dict() for n, m in self.targets.items()},
            "optimizers": {n: o.state_dict() for n, o in self.optimizers.items()},
            "normalizer": self.normalizer.state_dict(),
            "gen": self.gen.get_state(),
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict) -> None:
        """Restore :meth:`state_dict` output."""
        for n, m in self.online.items():
            m.load_state_dict(state["online"][n])
        for n, m in self.targets.items():
            m.load_state_dict(state["targets"][n])
        for n, o in self.optimizers.items():
            o.load_state_dict(state["optimizers"][n])
        self.normalizer.load_state_dict(state["normalizer"])
        self.gen.set_state(state["gen"])
        self.updates = int(state["updates"])


def config_field_docs(cls: type) -> dict[str, str]:
    """Field name → its docstring (the string literal after the field), for ``--help`` texts."""
    import ast
    import inspect

    out: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        try:
            tree = ast.parse(inspect.getsource(klass))
        except (OSError, TypeError):
            continue
        body = tree.body[0].body  # type: ignore[attr-defined]
        for a, b in zip(body, body[1:]):
            if isinstance(a, ast.AnnAssign) and isinstance(b, ast.Expr) and isinstance(b.value, ast.Constant):
                out[a.target.id] = str(b.value.value)  # type: ignore[attr-defined]
    return out


__all__ = [
    "Agent",
    "AgentConfig",
    "ObsNormalizer",
    "Sampler",
    "TorchBatch",
    "config_field_docs",
    "scale_action",
    "seeded",
    "soft_update",
]
