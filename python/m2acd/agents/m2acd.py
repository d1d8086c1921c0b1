"""M2ACD — the paper's Multi-Actor-Critic DDPG (Zhao et al., "M2ACD trajectory planning").

Two actors ``μ₁, μ₂`` and two critics ``Q₁, Q₂`` with target copies. Read top to bottom against
Algorithm 1 and Eq. 6–19 of the paper. Where the paper is ambiguous or self-contradictory we
chose the reading below and keep it (each marked *reading*):

Eq. 6 — initialisation: ``θ₁ = θ₂ = θ_rand``, ``w₁ = w₂ = w_rand`` and the targets are copies
    (``θ⁻ = θ``, ``w⁻ = w``). *Reading:* to let two identically initialised pairs become two
    "independent value estimation models" (the paper's own words), pair ``i`` is trained on its
    own minibatch (Eq. 14's ``ŷ_t`` is per transition, so each minibatch has its own targets).

Eq. 7–8 — acting: ``a_i = clip(μ_i(ŝ) + ξ_i, −1, 1)`` with independent ``ξ_i ~ N(0, σ²)``;
    ``S_i = Q₁(ŝ, a_i) + Q₂(ŝ, a_i)``; take ``a₁`` if ``S₁ ≥ S₂`` else ``a₂``. *Reading:* Eq. 7
    writes the target actor parameters ``θ⁻`` and Eq. 8 writes ``w₁`` for both critics; we act with
    the online actors (the text: "the Policy network is responsible for generating actions") and
    score with ``Q₁`` under ``w₁`` and ``Q₂`` under ``w₂``. Noiseless acting (the exported
    ``m2acd-eq8`` rule) is the same with ``ξ = 0``.

Exploration ("Experiment settings") — ε-greedy on top of Eq. 7–8: with probability ``ε_k`` the
    action is uniform in ``[-1, 1]^m``. *Reading:* the printed
    ``ε + (1 − ε)^(−Batch/EpsilonDecay)`` exceeds 1; we use the standard exponential schedule
    ``ε_k = ε_min + (1 − ε_min)·exp(−k / EpsilonDecay)`` with ``ε_min`` = the exploration rate
    (0.01) and ``k`` the number of finished episodes. The schedule is a shared option of every
    algorithm (:attr:`AgentConfig.epsilon_min`, applied by :meth:`Agent.act_numpy`), with the same
    default for all four, so that the comparison does not give exploration to M2ACD alone.

Eq. 10 — target actions: ``â'_k = clip(μ'_k(ŝ') + clip(ξ_k, −c, c), −1, 1)``, ``k = 1, 2``, with
    independent noises (``ξ_{1,t}``, ``ξ_{2,t}``).

Eq. 11 — each target critic is taken over both target actors' actions:
    ``Q̂'₁ = min(Q'₁(ŝ', â'₁), Q'₁(ŝ', â'₂))``, ``Q̂'₂ = min(Q'₂(ŝ', â'₁), Q'₂(ŝ', â'₂))``.

Eq. 13 — TD target: ``y = r + γ·(1 − d)·min(Q̂'₁, Q̂'₂)``. *Reading:* the printed ``r_t + R``
    counts the reward twice; ``R`` is the TSR reward of Eq. 22, which *is* the environment reward
    ``r_t`` when training with ``reward="tsr"``, so it is added once. ``(1 − d)`` stops the
    bootstrap at a terminal (success) transition.

Eq. 14–16 — critic losses ``L_i = mean((y − Q_i(ŝ, a))²)`` (Eq. 15 writes ``s_{t+1}`` and the
    target weights inside ``Q_i``; *reading:* the online critic at ``(s_t, a_t)``, as Eq. 14 and
    Eq. 16 say), minimised by Adam.

Eq. 17 — actor ``i`` ascends ``mean Q_i(ŝ, μ_i(ŝ))`` (its own critic), every ``policy_delay``
    critic steps (1 = every step, the paper's Algorithm 1). The tuned default subtracts the shared
    action penalty ``action_l2·mean(μ_i(ŝ)²)`` (:meth:`Agent.policy_loss`, as every algorithm here
    does); the ``paper`` preset sets it to 0. The optional CAPS term ``caps_temporal`` (default 0)
    compares each actor's actions on its own minibatch's ``s`` and ``s'``.

Table 3, "cross policy update" — *reading:* the critics' targets cross the two policies (Eq.
    10–11: every target critic is evaluated at both target actors' actions and the min kept),
    and acting crosses the critics (Eq. 8: each actor's action is scored by both critics). So
    each actor's update (Eq. 17) is shaped by the other actor through the shared pessimistic
    target. DARC, by contrast, takes the min over critics per action and mixes it with the max
    (ν), and regularizes the critics toward each other — M2ACD has no regularizer (Table 3).

Eq. 18–19 — soft target updates ``θ⁻ ← τ·θ + (1 − τ)·θ⁻``, ``w⁻ ← τ·w + (1 − τ)·w⁻``.
    *Reading:* the printed indices mix ``θ⁻_new`` with itself; we use the standard Polyak form,
    applied every ``target_update_interval`` gradient steps (Table 1's "network update rate";
    "at each fixed time interval, the parameters of the Target … networks are updated").

Presets: :meth:`M2ACDConfig.paper` is Table 1 (buffer 1000, batch 16, learning rate 1e-2,
network update rate 100, exploration rate 1e-2, epsilon decay 10); Table 1 gives no τ and the
text after Eq. 16 says the weights are "transferred to the target network", so the paper preset
copies (τ = 1) every 100 steps. :class:`M2ACDConfig` defaults are the tuned preset.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from m2acd.agents import networks
from m2acd.agents.core import Agent, AgentConfig, Sampler, TorchBatch, seeded


@dataclass
class M2ACDConfig(AgentConfig):
    """M2ACD hyperparameters: the shared fields plus the M2ACD-specific ones below."""

    policy_delay: int = 1
    """Critic steps per actor update (Eq. 17); the paper updates both every step (1)."""
    target_noise: float = 0.2
    """Std of the target action noise ξ_k of Eq. 10 (action units)."""
    target_noise_clip: float = 0.5
    """Clip c of the Eq. 10 noise."""
    def validate(self) -> None:
        super().validate()
        if self.policy_delay < 1 or self.target_noise < 0 or self.target_noise_clip < 0:
            raise ValueError("M2ACDConfig: policy_delay >= 1, target_noise >= 0, target_noise_clip >= 0")

    @classmethod
    def paper(cls) -> M2ACDConfig:
        """Table 1 of the paper (see the module docstring for τ)."""
        return cls(
            buffer_size=1000,
            batch_size=16,
            actor_lr=1e-2,
            critic_lr=1e-2,
            target_update_interval=100,
            tau=1.0,
            epsilon_min=1e-2,
            epsilon_decay_episodes=10.0,
            learning_starts=16,
            action_l2=0.0,  # Eq. 17 has no action penalty
        )


class M2ACD(Agent):
    """Actors ``μ₁, μ₂`` (``actor1``, ``actor2``), critics ``Q₁, Q₂`` (``critic1``, ``critic2``)."""

    name = "m2acd"
    acting = "m2acd-eq8"

    def __init__(self, obs_dim: int, act_dim: int, config: M2ACDConfig, seed: int) -> None:
        super().__init__(obs_dim, act_dim, config, seed)
        h = config.hidden_sizes
        # Eq. 6: θ₁ = θ₂ = θ_rand, w₁ = w₂ = w_rand; targets are copies (θ⁻ = θ, w⁻ = w).
        with seeded(seed):
            actor = networks.actor(obs_dim, act_dim, h)
            critic = networks.critic(obs_dim, act_dim, h)
        for i in (1, 2):
            a, q = networks.actor(obs_dim, act_dim, h), networks.critic(obs_dim, act_dim, h)
            a.load_state_dict(actor.state_dict())
            q.load_state_dict(critic.state_dict())
            self._add_network(f"actor{i}", a)
            self._add_network(f"critic{i}", q)
        # One Adam over both actors and one over both critics: the two losses of Eq. 15 (and the
        # two objectives of Eq. 17) touch disjoint parameters, so a summed loss and one fused step
        # is exactly two independent Adam updates.
        self._add_optimizer("actors", ["actor1", "actor2"], config.actor_lr)
        self._add_optimizer("critics", ["critic1", "critic2"], config.critic_lr)
        self._last_actor_loss = torch.zeros(())

    # -- Eq. 7–8: acting --------------------------------------------------------------------
    def choose(self, obs_n: torch.Tensor, a1: torch.Tensor, a2: torch.Tensor) -> torch.Tensor:
        """Eq. 8: ``S_i = Q₁(ŝ, a_i) + Q₂(ŝ, a_i)``; ``a₁`` where ``S₁ ≥ S₂``, else ``a₂``."""
        s1 = self.q("critic1", obs_n, a1) + self.q("critic2", obs_n, a1)
        s2 = self.q("critic1", obs_n, a2) + self.q("critic2", obs_n, a2)
        return torch.where((s1 >= s2).unsqueeze(-1), a1, a2)

    def policy(self, obs_n: torch.Tensor) -> torch.Tensor:
        """Eq. 7–8 without noise (the exported ``m2acd-eq8`` rule)."""
        return self.choose(obs_n, self.online["actor1"](obs_n), self.online["actor2"](obs_n))

    def explore(self, obs_n: torch.Tensor, episodes: int) -> torch.Tensor:
        """Eq. 7–8 with noisy actions ``a_i = clip(μ_i(ŝ) + ξ_i)`` (the shared ε-greedy is applied
        on top by :meth:`Agent.act_numpy`)."""
        a1 = self.noisy(self.online["actor1"](obs_n))  # Eq. 7, ξ₁
        a2 = self.noisy(self.online["actor2"](obs_n))  # Eq. 7, ξ₂
        return self.choose(obs_n, a1, a2)  # Eq. 8

    # -- Eq. 10–13: the TD target ------------------------------------------------------------
    def td_target(self, b: TorchBatch, noise1: torch.Tensor, noise2: torch.Tensor) -> torch.Tensor:
        """``y = r + γ(1 − d)·min(Q̂'₁, Q̂'₂)`` (Eq. 10, 11, 13) for given raw noises ``ξ₁, ξ₂``."""
        c: M2ACDConfig = self.config  # type: ignore[assignment]
        s2 = b.next_obs
        a1 = (self.targets["actor1"](s2) + noise1.clamp(-c.target_noise_clip, c.target_noise_clip)).clamp(-1, 1)
        a2 = (self.targets["actor2"](s2) + noise2.clamp(-c.target_noise_clip, c.target_noise_clip)).clamp(-1, 1)
        q1_hat = torch.min(self.q("critic1", s2, a1, target=True), self.q("critic1", s2, a2, target=True))  # Eq. 11
        q2_hat = torch.min(self.q("critic2", s2, a1, target=True), self.q("critic2", s2, a2, target=True))  # Eq. 11
        return b.rew + c.gamma * (1.0 - b.done) * torch.min(q1_hat, q2_hat)  # Eq. 13

    # -- one gradient step: Eq. 14–19 --------------------------------------------------------
    def update(self, sample: Sampler) -> dict[str, torch.Tensor]:
        c: M2ACDConfig = self.config  # type: ignore[assignment]
        n = c.batch_size
        # Pair i's own minibatch; both are stacked so the targets take one pass per network.
        b = self.to_torch(sample(2 * n))
        with torch.no_grad():
            shape = b.act.shape
            y = self.td_target(b, self.gaussian(shape, c.target_noise), self.gaussian(shape, c.target_noise))
        o1, o2 = b.obs[:n], b.obs[n:]
        q1 = self.q("critic1", o1, b.act[:n])
        q2 = self.q("critic2", o2, b.act[n:])
        loss1 = ((y[:n] - q1) ** 2).mean()  # Eq. 15
        loss2 = ((y[n:] - q2) ** 2).mean()
        self.step("critics", loss1 + loss2)  # Eq. 16 (Adam)
        self.updates += 1
        if self.updates % c.policy_delay == 0:
            # Eq. 17: actor i ascends its own critic on its own minibatch.
            s1, s2 = b.next_obs[:n], b.next_obs[n:]
            actor_loss = self.policy_loss("actor1", "critic1", o1, s1) + self.policy_loss("actor2", "critic2", o2, s2)
            self.step("actors", actor_loss)
            self._last_actor_loss = actor_loss.detach()
        self.maybe_update_targets()  # Eq. 18–19
        return {
            "critic_loss": (loss1 + loss2).detach(),
            "actor_loss": self._last_actor_loss,
            "q": 0.5 * (q1.detach().mean() + q2.detach().mean()),
        }
