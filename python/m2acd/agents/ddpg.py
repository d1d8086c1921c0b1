"""DDPG — Deep Deterministic Policy Gradient (Lillicrap et al., ICLR 2016), one actor, one critic.

Follows the "OurDDPG" variant of Fujimoto et al. (ICML 2018) used as the usual baseline:

* acting: ``a = clip(μ(ŝ) + ξ, −1, 1)``, ``ξ ~ N(0, σ²)``; noiseless: ``a = μ(ŝ)``;
* TD target: ``y = r + γ·(1 − d)·Q'(ŝ', μ'(ŝ'))`` (Lillicrap Eq. 5 / Alg. 1);
* critic loss: ``L = mean((Q(ŝ, a) − y)²)``;
* actor: maximise ``mean Q(ŝ, μ(ŝ))`` (deterministic policy gradient, Silver et al. 2014);
* soft targets: ``θ⁻ ← τ·θ + (1 − τ)·θ⁻`` every ``target_update_interval`` steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from m2acd.agents import networks
from m2acd.agents.core import Agent, AgentConfig, Sampler, TorchBatch, seeded


@dataclass
class DDPGConfig(AgentConfig):
    """DDPG hyperparameters: exactly the shared :class:`~m2acd.agents.core.AgentConfig` fields."""


class DDPG(Agent):
    """One actor ``μ`` (export name ``actor1``) and one critic ``Q`` (``critic1``)."""

    name = "ddpg"
    acting = "actor"

    def __init__(self, obs_dim: int, act_dim: int, config: DDPGConfig, seed: int) -> None:
        super().__init__(obs_dim, act_dim, config, seed)
        h = config.hidden_sizes
        with seeded(seed):
            self._add_network("actor1", networks.actor(obs_dim, act_dim, h))
            self._add_network("critic1", networks.critic(obs_dim, act_dim, h))
        self._add_optimizer("actor", ["actor1"], config.actor_lr)
        self._add_optimizer("critic", ["critic1"], config.critic_lr)

    def policy(self, obs_n: torch.Tensor) -> torch.Tensor:
        """``a = μ(ŝ)``."""
        return self.online["actor1"](obs_n)

    def explore(self, obs_n: torch.Tensor, episodes: int) -> torch.Tensor:
        """``a = clip(μ(ŝ) + ξ, −1, 1)``."""
        return self.noisy(self.policy(obs_n))

    def td_target(self, b: TorchBatch) -> torch.Tensor:
        """``y = r + γ·(1 − d)·Q'(ŝ', μ'(ŝ'))``."""
        next_a = self.targets["actor1"](b.next_obs)
        return b.rew + self.config.gamma * (1.0 - b.done) * self.q("critic1", b.next_obs, next_a, target=True)

    def update(self, sample: Sampler) -> dict[str, torch.Tensor]:
        c = self.config
        b = self.to_torch(sample(c.batch_size))
        with torch.no_grad():
            y = self.td_target(b)
        q = self.q("critic1", b.obs, b.act)
        critic_loss = ((q - y) ** 2).mean()
        self.step("critic", critic_loss)
        actor_loss = self.policy_loss("actor1", "critic1", b.obs, b.next_obs)
        self.step("actor", actor_loss)
        self.updates += 1
        self.maybe_update_targets()
        return {"critic_loss": critic_loss.detach(), "actor_loss": actor_loss.detach(), "q": q.detach().mean()}
