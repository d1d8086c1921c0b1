"""DARC — Double Actors Regularized Critics (Lyu, Ma, Li & Lu, AAAI 2022), two actors, two critics.

Follows the paper and its reference code (``dmksjfl/DARC``, ``DARC.py``):

* acting (reference ``select_action``): ``a₁ = μ₁(ŝ)``, ``a₂ = μ₂(ŝ)``; take ``a₁`` if
  ``Q₁(ŝ, a₁) ≥ Q₂(ŝ, a₂)`` else ``a₂``; while collecting, Gaussian noise ξ is added to the
  chosen action.
* one gradient step = the pair update of ``i = 1`` then ``i = 2`` (the reference's "cross update
  scheme"), each on its own minibatch:

  - target actions with one shared clipped noise: ``a'_k = clip(μ'_k(ŝ') + clip(ε, −c, c))``;
  - per action the min over both target critics (DARC Eq. 7):
    ``Q̂_k = min(Q'₁(ŝ', a'_k), Q'₂(ŝ', a'_k))``;
  - the soft target value (DARC Eq. 8): ``V̂ = ν·min(Q̂₁, Q̂₂) + (1 − ν)·max(Q̂₁, Q̂₂)``,
    ``y = r + γ·(1 − d)·V̂``;
  - the regularized critic loss (DARC Eq. 10):
    ``L_i = mean((Q_i − y)²) + λ·mean((Q_i − Q_j)²)``, ``Q_j`` held fixed (j ≠ i);
  - actor ``i`` ascends ``mean Q_i(ŝ, μ_i(ŝ))`` (no policy delay);
  - soft updates of pair ``i``'s targets ``θ⁻ ← τ·θ + (1 − τ)·θ⁻``.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from m2acd.agents import networks
from m2acd.agents.core import Agent, AgentConfig, Sampler, TorchBatch, seeded


@dataclass
class DARCConfig(AgentConfig):
    """DARC hyperparameters: the shared fields plus the DARC-specific ones below."""

    nu: float = 0.1
    """Weight ν of the min in the soft target value (reference ``q_weight``, 0.1–0.2)."""
    critic_regularization: float = 0.005
    """Weight λ of the critic regularizer ``(Q_i − Q_j)²`` (reference ``regularization_weight``)."""
    target_noise: float = 0.2
    """Std of the target policy smoothing noise ε."""
    target_noise_clip: float = 0.5
    """Clip c of the target policy smoothing noise."""

    def validate(self) -> None:
        super().validate()
        if not (0.0 <= self.nu <= 1.0) or self.critic_regularization < 0:
            raise ValueError("DARCConfig: nu must be in [0, 1], critic_regularization >= 0")
        if self.target_noise < 0 or self.target_noise_clip < 0:
            raise ValueError("DARCConfig: target_noise and target_noise_clip must be >= 0")


class DARC(Agent):
    """Actors ``μ₁, μ₂`` (``actor1``, ``actor2``), critics ``Q₁, Q₂`` (``critic1``, ``critic2``).

    Independently initialised (as in the reference code).
    """

    name = "darc"
    acting = "darc"

    def __init__(self, obs_dim: int, act_dim: int, config: DARCConfig, seed: int) -> None:
        super().__init__(obs_dim, act_dim, config, seed)
        h = config.hidden_sizes
        with seeded(seed):
            for i in (1, 2):
                self._add_network(f"actor{i}", networks.actor(obs_dim, act_dim, h))
                self._add_network(f"critic{i}", networks.critic(obs_dim, act_dim, h))
        for i in (1, 2):
            self._add_optimizer(f"actor{i}", [f"actor{i}"], config.actor_lr)
            self._add_optimizer(f"critic{i}", [f"critic{i}"], config.critic_lr)

    def policy(self, obs_n: torch.Tensor) -> torch.Tensor:
        """``a₁`` where ``Q₁(ŝ, a₁) ≥ Q₂(ŝ, a₂)``, else ``a₂``."""
        a1, a2 = self.online["actor1"](obs_n), self.online["actor2"](obs_n)
        pick1 = self.q("critic1", obs_n, a1) >= self.q("critic2", obs_n, a2)
        return torch.where(pick1.unsqueeze(-1), a1, a2)

    def explore(self, obs_n: torch.Tensor, episodes: int) -> torch.Tensor:
        """The chosen action plus Gaussian noise ξ, clipped to ``[-1, 1]``."""
        return self.noisy(self.policy(obs_n))

    def target_value(self, b: TorchBatch, noise: torch.Tensor) -> torch.Tensor:
        """``y = r + γ(1 − d)·V̂`` (DARC Eq. 7–8) for a given raw smoothing noise ``ε [n, m]``."""
        c: DARCConfig = self.config  # type: ignore[assignment]
        eps = noise.clamp(-c.target_noise_clip, c.target_noise_clip)
        q_hat = []
        for k in (1, 2):
            a_k = (self.targets[f"actor{k}"](b.next_obs) + eps).clamp(-1.0, 1.0)
            q_hat.append(
                torch.min(self.q("critic1", b.next_obs, a_k, target=True), self.q("critic2", b.next_obs, a_k, target=True))
            )
        v = c.nu * torch.min(q_hat[0], q_hat[1]) + (1.0 - c.nu) * torch.max(q_hat[0], q_hat[1])
        return b.rew + c.gamma * (1.0 - b.done) * v

    def critic_loss(self, i: int, b: TorchBatch, y: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``L_i = mean((Q_i − y)²) + λ·mean((Q_i − Q_j)²)`` with ``Q_j`` detached; returns (L_i, Q_i)."""
        c: DARCConfig = self.config  # type: ignore[assignment]
        j = 3 - i
        qi = self.q(f"critic{i}", b.obs, b.act)
        with torch.no_grad():
            qj = self.q(f"critic{j}", b.obs, b.act)
        return ((qi - y) ** 2).mean() + c.critic_regularization * ((qi - qj) ** 2).mean(), qi

    def update(self, sample: Sampler) -> dict[str, torch.Tensor]:
        c: DARCConfig = self.config  # type: ignore[assignment]
        out: dict[str, torch.Tensor] = {}
        for i in (1, 2):
            b = self.to_torch(sample(c.batch_size))
            with torch.no_grad():
                y = self.target_value(b, self.gaussian(b.act.shape, c.target_noise))
            loss, qi = self.critic_loss(i, b, y)
            self.step(f"critic{i}", loss)
            actor_loss = self.policy_loss(f"actor{i}", f"critic{i}", b.obs, b.next_obs)
            self.step(f"actor{i}", actor_loss)
            if (self.updates + 1) % c.target_update_interval == 0:
                self.soft_update_target(f"critic{i}")
                self.soft_update_target(f"actor{i}")
            out[f"critic{i}_loss"], out[f"actor{i}_loss"] = loss.detach(), actor_loss.detach()
            out[f"q{i}"] = qi.detach().mean()
        self.updates += 1
        out["critic_loss"] = out["critic1_loss"] + out["critic2_loss"]
        out["actor_loss"] = out["actor1_loss"] + out["actor2_loss"]
        out["q"] = 0.5 * (out["q1"] + out["q2"])
        return out
