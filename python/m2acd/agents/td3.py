"""TD3 — Twin Delayed DDPG (Fujimoto, van Hoof & Meger, ICML 2018), one actor, two critics.

The three changes over DDPG, with the paper's equation numbers:

* target policy smoothing (Eq. 15): ``ã = clip(μ'(ŝ') + clip(ε, −c, c), −1, 1)``,
  ``ε ~ N(0, σ̃²)``;
* clipped double Q (Eq. 10): ``y = r + γ·(1 − d)·min(Q'₁(ŝ', ã), Q'₂(ŝ', ã))``; both critics
  regress onto the same ``y``: ``L = mean((Q₁ − y)²) + mean((Q₂ − y)²)``;
* delayed policy update (Alg. 1): every ``policy_delay`` critic steps the actor ascends
  ``mean Q₁(ŝ, μ(ŝ))`` and all targets are soft-updated, ``θ⁻ ← τ·θ + (1 − τ)·θ⁻``.

Acting: ``a = clip(μ(ŝ) + ξ, −1, 1)``, noiseless ``a = μ(ŝ)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from m2acd.agents import networks
from m2acd.agents.core import Agent, AgentConfig, Sampler, TorchBatch, seeded


@dataclass
class TD3Config(AgentConfig):
    """TD3 hyperparameters: the shared fields plus the TD3-specific ones below."""

    policy_delay: int = 2
    """Critic steps per actor (and target) update, d in TD3's Alg. 1."""
    target_noise: float = 0.2
    """Std σ̃ of the target policy smoothing noise (action units)."""
    target_noise_clip: float = 0.5
    """Clip c of the target policy smoothing noise."""

    def validate(self) -> None:
        super().validate()
        if self.policy_delay < 1 or self.target_noise < 0 or self.target_noise_clip < 0:
            raise ValueError("TD3Config: policy_delay >= 1, target_noise >= 0, target_noise_clip >= 0")


class TD3(Agent):
    """Actor ``μ`` (``actor1``), critics ``Q₁``, ``Q₂`` (``critic1``, ``critic2``)."""

    name = "td3"
    acting = "actor"

    def __init__(self, obs_dim: int, act_dim: int, config: TD3Config, seed: int) -> None:
        super().__init__(obs_dim, act_dim, config, seed)
        h = config.hidden_sizes
        with seeded(seed):
            self._add_network("actor1", networks.actor(obs_dim, act_dim, h))
            self._add_network("critic1", networks.critic(obs_dim, act_dim, h))
            self._add_network("critic2", networks.critic(obs_dim, act_dim, h))
        self._add_optimizer("actor", ["actor1"], config.actor_lr)
        self._add_optimizer("critic", ["critic1", "critic2"], config.critic_lr)
        self._last_actor_loss = torch.zeros(())

    def policy(self, obs_n: torch.Tensor) -> torch.Tensor:
        """``a = μ(ŝ)``."""
        return self.online["actor1"](obs_n)

    def explore(self, obs_n: torch.Tensor, episodes: int) -> torch.Tensor:
        """``a = clip(μ(ŝ) + ξ, −1, 1)``."""
        return self.noisy(self.policy(obs_n))

    def smoothed_target_action(self, actor: str, next_obs_n: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        """Eq. 15: ``clip(μ'(ŝ') + clip(ε, −c, c), −1, 1)`` for given raw noise ``ε``."""
        c = self.config
        eps = noise.clamp(-c.target_noise_clip, c.target_noise_clip)  # type: ignore[attr-defined]
        return (self.targets[actor](next_obs_n) + eps).clamp(-1.0, 1.0)

    def td_target(self, b: TorchBatch, noise: torch.Tensor) -> torch.Tensor:
        """Eq. 10 with Eq. 15's smoothed action: ``y = r + γ(1 − d)·min_k Q'_k(ŝ', ã)``."""
        a_next = self.smoothed_target_action("actor1", b.next_obs, noise)
        q_next = torch.min(
            self.q("critic1", b.next_obs, a_next, target=True), self.q("critic2", b.next_obs, a_next, target=True)
        )
        return b.rew + self.config.gamma * (1.0 - b.done) * q_next

    def update(self, sample: Sampler) -> dict[str, torch.Tensor]:
        c: TD3Config = self.config  # type: ignore[assignment]
        b = self.to_torch(sample(c.batch_size))
        with torch.no_grad():
            y = self.td_target(b, self.gaussian(b.act.shape, c.target_noise))
        q1, q2 = self.q("critic1", b.obs, b.act), self.q("critic2", b.obs, b.act)
        critic_loss = ((q1 - y) ** 2).mean() + ((q2 - y) ** 2).mean()
        self.step("critic", critic_loss)
        self.updates += 1
        if self.updates % c.policy_delay == 0:
            actor_loss = self.policy_loss("actor1", "critic1", b.obs, b.next_obs)
            self.step("actor", actor_loss)
            self._last_actor_loss = actor_loss.detach()
            if (self.updates // c.policy_delay) % c.target_update_interval == 0:
                for n in self.targets:
                    self.soft_update_target(n)
        return {"critic_loss": critic_loss.detach(), "actor_loss": self._last_actor_loss, "q": q1.detach().mean()}
