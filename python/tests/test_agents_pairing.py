"""Which network trains against which: M2ACD's actor i against critic i (Eq. 17), DARC's actor i
against critic i and its critics regularised toward each other (DARC Eq. 10).

Method: two deep copies of an agent see the same minibatches and the same noise; in one copy an
*online* critic is perturbed (its target is not, so the TD targets stay equal). A network whose
update does not read that critic ends bit-identical in both copies; one that does, differs.
"""

from __future__ import annotations

import copy

import numpy as np
import torch

from m2acd.agents.buffer import Batch
from m2acd.agents.darc import DARC, DARCConfig
from m2acd.agents.m2acd import M2ACD, M2ACDConfig

OBS, ACT = 26, 3


def sampler(seed: int):
    rng = np.random.default_rng(seed)

    def sample(n: int) -> Batch:
        f = np.float32
        return Batch(rng.normal(size=(n, OBS)).astype(f), rng.uniform(-1, 1, (n, ACT)).astype(f),
                     rng.normal(size=n).astype(f), rng.normal(size=(n, OBS)).astype(f), np.zeros(n, f))

    return sample


def perturbed(agent, critic: str):
    other = copy.deepcopy(agent)
    with torch.no_grad():
        for p in other.online[critic].parameters():
            p.add_(0.5 * torch.randn_like(p))
    return other


def params(agent, net: str) -> torch.Tensor:
    return torch.cat([p.detach().flatten() for p in agent.online[net].parameters()])


def one_update(agent) -> None:
    agent.update(sampler(3))


def _check(agent, critic: str, same: list[str], differ: list[str]) -> None:
    a, b = copy.deepcopy(agent), perturbed(agent, critic)
    one_update(a)
    one_update(b)
    for net in same:
        assert torch.equal(params(a, net), params(b, net)), f"{net} read {critic}"
    for net in differ:
        assert not torch.equal(params(a, net), params(b, net)), f"{net} did not read {critic}"


def test_m2acd_actor_i_is_trained_against_critic_i():
    cfg = M2ACDConfig(batch_size=32, policy_delay=1, max_grad_norm=0.0)
    agent = M2ACD(OBS, ACT, cfg, seed=0)
    # The two pairs start identical (Eq. 6): train them apart first, so that "differs" is not
    # an accident of symmetric initialisation.
    for _ in range(3):
        one_update(agent)
    _check(agent, "critic2", same=["actor1", "critic1"], differ=["actor2"])
    _check(agent, "critic1", same=["actor2", "critic2"], differ=["actor1"])


def test_darc_pairs_and_cross_regularisation():
    # Without the regulariser pair i reads only critic i (and the shared targets, which the long
    # target_update_interval keeps equal within the step: pair 1 would otherwise soft-update them
    # before pair 2 reads them).
    plain = DARC(OBS, ACT, DARCConfig(batch_size=32, critic_regularization=0.0, target_update_interval=10**6), seed=0)
    _check(plain, "critic2", same=["actor1", "critic1"], differ=["actor2"])
    _check(plain, "critic1", same=["actor2"], differ=["actor1"])
    # With it, critic i's loss reads critic j (Eq. 10), so critic 1 and through it actor 1 move
    # when critic 2 is perturbed; critic j is held fixed (no gradient reaches it).
    reg = DARC(OBS, ACT, DARCConfig(batch_size=32, critic_regularization=0.5, target_update_interval=10**6), seed=0)
    _check(reg, "critic2", same=[], differ=["critic1", "actor1", "actor2"])
    b = reg.to_torch(sampler(5)(16))
    y = reg.target_value(b, torch.zeros_like(b.act))
    for net in reg.online.values():
        net.zero_grad(set_to_none=True)
    loss, q1 = reg.critic_loss(1, b, y)
    loss.backward()
    assert all(p.grad is None for p in reg.online["critic2"].parameters())
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in reg.online["critic1"].parameters())
    q2 = reg.q("critic2", b.obs, b.act).detach()
    expected = ((q1.detach() - y) ** 2).mean() + 0.5 * ((q1.detach() - q2) ** 2).mean()
    assert torch.allclose(loss.detach(), expected, rtol=1e-6, atol=1e-7)
