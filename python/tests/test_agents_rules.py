"""Each update rule on tiny networks against an independent numpy reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from m2acd.agents import ALGORITHMS, M2ACDConfig, make_agent, make_config
from m2acd.agents.buffer import Batch, ReplayBuffer
from m2acd.agents.core import TorchBatch, soft_update

OBS, ACT, N = 5, 2, 7


def np_mlp(net: torch.nn.Sequential, x: np.ndarray) -> np.ndarray:
    """Reference forward pass: y = act(W·x + b) layer by layer in float64."""
    mods = list(net)
    for i, m in enumerate(mods):
        if isinstance(m, torch.nn.Linear):
            x = x @ m.weight.detach().double().numpy().T + m.bias.detach().double().numpy()
            nxt = type(mods[i + 1]).__name__
            x = {"ReLU": lambda v: np.maximum(v, 0), "Tanh": np.tanh, "Identity": lambda v: v}[nxt](x)
    return x


def np_q(net, s, a):
    return np_mlp(net, np.concatenate([s, a], 1))[:, 0]


def tiny(algo: str, **kw):
    cfg = make_config(algo, hidden_sizes=(4,), batch_size=N, buffer_size=64, learning_starts=1, **kw)
    agent = make_agent(algo, OBS, ACT, cfg, seed=3)
    # make targets differ from the online nets, so a test notices which one is used
    with torch.no_grad():
        for t in agent.targets.values():
            for p in t.parameters():
                p.add_(0.1 * torch.randn(p.shape, generator=torch.Generator().manual_seed(p.numel())))
    return agent


def batch(seed=0) -> tuple[TorchBatch, dict]:
    r = np.random.default_rng(seed)
    raw = dict(
        obs=r.normal(size=(N, OBS)), act=r.uniform(-1, 1, (N, ACT)), rew=r.normal(size=N),
        next_obs=r.normal(size=(N, OBS)), done=(r.uniform(size=N) < 0.3).astype(float),
    )
    t = TorchBatch(**{k: torch.tensor(v, dtype=torch.float32) for k, v in raw.items()})
    return t, {k: np.asarray(getattr(t, k), np.float64) for k in raw}


def test_soft_update_is_polyak_averaging():
    a, b = torch.nn.Linear(3, 2), torch.nn.Linear(3, 2)
    with torch.no_grad():
        a.weight.fill_(1.0), a.bias.fill_(-2.0), b.weight.fill_(3.0), b.bias.fill_(2.0)
    soft_update(b, a, 0.25)  # θ⁻ ← τθ + (1 − τ)θ⁻
    assert torch.allclose(b.weight, torch.full((2, 3), 0.25 * 1 + 0.75 * 3))
    assert torch.allclose(b.bias, torch.full((2,), 0.25 * -2 + 0.75 * 2))


def test_ddpg_target_and_critic_loss():
    ag = tiny("ddpg")
    b, x = batch()
    y = ag.td_target(b).detach().numpy()
    a2 = np_mlp(ag.targets["actor1"], x["next_obs"])
    ref = x["rew"] + ag.config.gamma * (1 - x["done"]) * np_q(ag.targets["critic1"], x["next_obs"], a2)
    np.testing.assert_allclose(y, ref, rtol=1e-5, atol=1e-6)
    q_before = np_q(ag.online["critic1"], x["obs"], x["act"])
    diag = ag.update(lambda n: Batch(*(v.numpy() for v in (b.obs, b.act, b.rew, b.next_obs, b.done))))
    assert math.isclose(float(diag["critic_loss"]), float(np.mean((q_before - ref) ** 2)), rel_tol=1e-5)


def test_td3_clipped_double_q_with_smoothing():
    ag = tiny("td3")
    b, x = batch(1)
    noise = torch.tensor(np.random.default_rng(5).normal(0, 1.0, (N, ACT)), dtype=torch.float32)
    y = ag.td_target(b, noise).detach().numpy()
    c = ag.config
    eps = np.clip(noise.double().numpy(), -c.target_noise_clip, c.target_noise_clip)
    a2 = np.clip(np_mlp(ag.targets["actor1"], x["next_obs"]) + eps, -1, 1)
    qmin = np.minimum(np_q(ag.targets["critic1"], x["next_obs"], a2), np_q(ag.targets["critic2"], x["next_obs"], a2))
    np.testing.assert_allclose(y, x["rew"] + c.gamma * (1 - x["done"]) * qmin, rtol=1e-5, atol=1e-6)


def test_td3_delays_the_actor():
    ag = tiny("td3", policy_delay=2)
    buf = ReplayBuffer(64, OBS, ACT)
    r = np.random.default_rng(0)
    buf.add(r.normal(size=(32, OBS)).astype(np.float32), r.uniform(-1, 1, (32, ACT)).astype(np.float32),
            r.normal(size=32).astype(np.float32), r.normal(size=(32, OBS)).astype(np.float32), np.zeros(32, np.float32))
    w0 = ag.online["actor1"][0].weight.clone()
    t0 = ag.targets["critic1"][0].weight.clone()
    ag.update(lambda n: buf.sample(r, n))
    assert torch.equal(ag.online["actor1"][0].weight, w0) and torch.equal(ag.targets["critic1"][0].weight, t0)
    ag.update(lambda n: buf.sample(r, n))
    assert not torch.equal(ag.online["actor1"][0].weight, w0) and not torch.equal(ag.targets["critic1"][0].weight, t0)


def test_darc_soft_target_value_and_regularized_loss():
    ag = tiny("darc", nu=0.2, critic_regularization=0.005)
    b, x = batch(2)
    noise = torch.tensor(np.random.default_rng(6).normal(0, 0.5, (N, ACT)), dtype=torch.float32)
    y = ag.target_value(b, noise).detach().numpy()
    c = ag.config
    eps = np.clip(noise.double().numpy(), -c.target_noise_clip, c.target_noise_clip)
    qk = []
    for k in (1, 2):
        ak = np.clip(np_mlp(ag.targets[f"actor{k}"], x["next_obs"]) + eps, -1, 1)  # one shared ε
        qk.append(np.minimum(np_q(ag.targets["critic1"], x["next_obs"], ak), np_q(ag.targets["critic2"], x["next_obs"], ak)))
    v = 0.2 * np.minimum(*qk) + 0.8 * np.maximum(*qk)
    ref = x["rew"] + c.gamma * (1 - x["done"]) * v
    np.testing.assert_allclose(y, ref, rtol=1e-5, atol=1e-6)
    loss, _ = ag.critic_loss(1, b, torch.tensor(ref, dtype=torch.float32))
    q1, q2 = np_q(ag.online["critic1"], x["obs"], x["act"]), np_q(ag.online["critic2"], x["obs"], x["act"])
    assert math.isclose(float(loss.detach()), float(np.mean((q1 - ref) ** 2) + 0.005 * np.mean((q1 - q2) ** 2)), rel_tol=1e-5)
    loss.backward()  # the regularizer holds Q_j fixed: no gradient reaches critic 2
    assert all(p.grad is None for p in ag.online["critic2"].parameters())


def test_darc_acts_with_the_actor_whose_own_critic_is_higher():
    ag = tiny("darc")
    s = np.random.default_rng(3).normal(size=(64, OBS))
    a1, a2 = np_mlp(ag.online["actor1"], s), np_mlp(ag.online["actor2"], s)
    pick1 = np_q(ag.online["critic1"], s, a1) >= np_q(ag.online["critic2"], s, a2)
    got = ag.policy(torch.tensor(s, dtype=torch.float32)).detach().numpy()
    np.testing.assert_allclose(got, np.where(pick1[:, None], a1, a2), atol=1e-6)


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_policy_loss_adds_the_action_penalty(algo):
    """``−mean Q(ŝ, μ(ŝ)) + λ_a·mean(μ(ŝ)²)`` against the numpy reference."""
    agent = tiny(algo, action_l2=0.7)
    b, r = batch(5)
    mu = np_mlp(agent.online["actor1"], r["obs"])
    ref = -np_q(agent.online["critic1"], r["obs"], mu).mean() + 0.7 * (mu**2).mean()
    loss = agent.policy_loss("actor1", "critic1", b.obs)
    assert math.isclose(float(loss.detach()), ref, rel_tol=1e-5, abs_tol=1e-6)
    without = tiny(algo, action_l2=0.0)
    assert math.isclose(float(without.policy_loss("actor1", "critic1", b.obs).detach()), ref - 0.7 * (mu**2).mean(),
                        rel_tol=1e-5, abs_tol=1e-6)


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_policy_loss_adds_the_caps_temporal_term(algo):
    """``… + λ_T·mean ‖μ(ŝ) − μ(ŝ')‖₂`` (CAPS) against the numpy reference, and a clear error
    without the next observations."""
    agent = tiny(algo, action_l2=0.0, caps_temporal=0.4)
    b, r = batch(6)
    mu, mu_next = np_mlp(agent.online["actor1"], r["obs"]), np_mlp(agent.online["actor1"], r["next_obs"])
    ref = -np_q(agent.online["critic1"], r["obs"], mu).mean() + 0.4 * np.linalg.norm(mu - mu_next, axis=1).mean()
    loss = agent.policy_loss("actor1", "critic1", b.obs, b.next_obs)
    assert math.isclose(float(loss.detach()), ref, rel_tol=1e-5, abs_tol=1e-6)
    with pytest.raises(ValueError, match="next observations"):
        agent.policy_loss("actor1", "critic1", b.obs)
    with pytest.raises(ValueError, match="caps_temporal"):
        tiny(algo, caps_temporal=-1.0)


def _fixed_sampler(raw: dict):
    keys = ("obs", "act", "rew", "next_obs", "done")
    return lambda n: Batch(*(raw[k][:n].astype(np.float32) for k in keys))


def _raw_batch(n: int, seed: int) -> dict:
    r = np.random.default_rng(seed)
    return dict(obs=r.normal(size=(n, OBS)), act=r.uniform(-1, 1, (n, ACT)), rew=r.normal(size=n),
                next_obs=r.normal(size=(n, OBS)), done=np.zeros(n))


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_every_update_passes_the_next_observations_to_the_caps_term(algo):
    """One ``update`` with ``caps_temporal > 0`` runs (each algorithm hands ``policy_loss`` its next
    observations) and moves actor 1 differently than the same update without the term."""
    def actor_after(caps: float) -> list[torch.Tensor]:
        delay = {"policy_delay": 1} if "policy_delay" in make_config(algo).to_dict() else {}
        ag = tiny(algo, caps_temporal=caps, **delay)
        ag.update(_fixed_sampler(_raw_batch(2 * N, 11)))
        return [p.detach().clone() for p in ag.online["actor1"].parameters()]

    with_caps, without = actor_after(0.5), actor_after(0.0)
    assert any(not torch.equal(a, b) for a, b in zip(with_caps, without))


def test_m2acd_caps_term_of_each_actor_uses_its_own_minibatch():
    """M2ACD stacks the two pairs' minibatches (Eq. 17): actor 1's step depends on the first half's
    next observations only, so changing the second half's leaves actor 1 as it was (and not
    actor 2)."""
    raw = _raw_batch(2 * N, 12)
    moved = {k: v.copy() for k, v in raw.items()}
    moved["next_obs"][N:] += 1.0

    def step(batch: dict):
        ag = tiny("m2acd", caps_temporal=2.0, policy_delay=1)
        ag.update(_fixed_sampler(batch))
        return {k: [p.detach().clone() for p in ag.online[k].parameters()] for k in ("actor1", "actor2")}

    a, b = step(raw), step(moved)
    assert all(torch.equal(x, y) for x, y in zip(a["actor1"], b["actor1"]))
    assert any(not torch.equal(x, y) for x, y in zip(a["actor2"], b["actor2"]))


def test_m2acd_eq6_identical_initialisation():
    ag = make_agent("m2acd", OBS, ACT, make_config("m2acd", hidden_sizes=(4,)), seed=0)
    for kind in ("actor", "critic"):
        for p1, p2 in zip(ag.online[f"{kind}1"].parameters(), ag.online[f"{kind}2"].parameters()):
            assert torch.equal(p1, p2)
        for p1, t1 in zip(ag.online[f"{kind}1"].parameters(), ag.targets[f"{kind}1"].parameters()):
            assert torch.equal(p1, t1)


def test_m2acd_eq10_11_13_target():
    ag = tiny("m2acd")
    b, x = batch(4)
    g = np.random.default_rng(7)
    n1 = torch.tensor(g.normal(0, 1, (N, ACT)), dtype=torch.float32)
    n2 = torch.tensor(g.normal(0, 1, (N, ACT)), dtype=torch.float32)
    y = ag.td_target(b, n1, n2).detach().numpy()
    c, s2 = ag.config, x["next_obs"]
    a1 = np.clip(np_mlp(ag.targets["actor1"], s2) + np.clip(n1.double().numpy(), -c.target_noise_clip, c.target_noise_clip), -1, 1)
    a2 = np.clip(np_mlp(ag.targets["actor2"], s2) + np.clip(n2.double().numpy(), -c.target_noise_clip, c.target_noise_clip), -1, 1)
    q1 = np.minimum(np_q(ag.targets["critic1"], s2, a1), np_q(ag.targets["critic1"], s2, a2))  # Eq. 11
    q2 = np.minimum(np_q(ag.targets["critic2"], s2, a1), np_q(ag.targets["critic2"], s2, a2))
    np.testing.assert_allclose(y, x["rew"] + c.gamma * (1 - x["done"]) * np.minimum(q1, q2), rtol=1e-5, atol=1e-6)


def test_m2acd_eq8_scores_each_action_by_both_critics():
    ag = tiny("m2acd")
    # make the two actors and critics differ
    g = torch.Generator().manual_seed(11)
    with torch.no_grad():
        for p in list(ag.online["actor2"].parameters()) + list(ag.online["critic2"].parameters()):
            p.copy_(torch.randn(p.shape, generator=g))
    s = np.random.default_rng(8).normal(size=(64, OBS))
    a1, a2 = np_mlp(ag.online["actor1"], s), np_mlp(ag.online["actor2"], s)
    qa = lambda a: np_q(ag.online["critic1"], s, a) + np_q(ag.online["critic2"], s, a)  # noqa: E731
    pick1 = qa(a1) >= qa(a2)
    assert 0 < pick1.sum() < 64  # both actors get chosen somewhere
    got = ag.policy(torch.tensor(s, dtype=torch.float32)).detach().numpy()
    np.testing.assert_allclose(got, np.where(pick1[:, None], a1, a2), atol=1e-6)
    # ties go to actor 1 (S₁ ≥ S₂)
    st = torch.tensor(s, dtype=torch.float32)
    same = ag.online["actor1"](st)
    assert torch.equal(ag.choose(st, same, same.clone()), same)


def test_m2acd_critic_losses_and_diverging_pairs():
    ag = tiny("m2acd", policy_delay=1)
    buf = ReplayBuffer(64, OBS, ACT)
    r = np.random.default_rng(0)
    buf.add(r.normal(size=(64, OBS)).astype(np.float32), r.uniform(-1, 1, (64, ACT)).astype(np.float32),
            r.normal(size=64).astype(np.float32), r.normal(size=(64, OBS)).astype(np.float32), np.zeros(64, np.float32))
    # Eq. 6 made both pairs equal; after one update on their own minibatches they differ
    seen = []
    diag = ag.update(lambda n: seen.append(buf.sample(r, n)) or seen[-1])
    assert len(seen) == 1 and len(seen[0].rew) == 2 * N
    assert not torch.equal(ag.online["critic1"][0].weight, ag.online["critic2"][0].weight)
    assert not torch.equal(ag.online["actor1"][0].weight, ag.online["actor2"][0].weight)
    assert float(diag["critic_loss"]) > 0


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_epsilon_greedy_is_shared_by_every_algorithm(algo):
    c = make_config(algo, epsilon_min=0.01, epsilon_decay_episodes=10)
    assert c.epsilon(0) == 1.0
    assert math.isclose(c.epsilon(10), 0.01 + 0.99 * math.exp(-1))
    assert c.epsilon(10_000) == pytest.approx(0.01)
    assert make_config(algo, epsilon_decay_episodes=0).epsilon(0) == 0.0
    # ε = 1: every collected action is uniform, whatever the algorithm's own rule would say
    # (the actors' tanh outputs of an untrained net stay near 0; uniform ones spread to ±1).
    from m2acd.agents import make_agent

    obs = np.zeros((4000, 26), np.float32)
    always = make_agent(algo, 26, 3, make_config(algo, epsilon_min=1.0, exploration_noise=0.0), seed=0)
    a = always.act_numpy(obs, explore=True, episodes=5)
    assert np.abs(a).max() > 0.99 and abs(float(np.mean(a))) < 0.05 and 0.3 < float(np.var(a)) < 0.37
    never = make_agent(algo, 26, 3, make_config(algo, epsilon_decay_episodes=0, exploration_noise=0.0), seed=0)
    np.testing.assert_array_equal(never.act_numpy(obs, explore=True), never.act_numpy(obs))


def test_paper_preset_is_table1():
    c = make_config("m2acd", "paper")
    assert (c.buffer_size, c.batch_size, c.actor_lr, c.critic_lr, c.target_update_interval) == (1000, 16, 1e-2, 1e-2, 100)
    assert (c.epsilon_min, c.epsilon_decay_episodes) == (1e-2, 10.0)
    assert make_config("td3", "paper").batch_size == 16


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_bad_hyperparameters_are_value_errors(algo):
    with pytest.raises(ValueError):
        make_config(algo, gamma=1.5)
    with pytest.raises(ValueError):
        make_config(algo, no_such_field=1)
    with pytest.raises(ValueError):
        make_config(algo, "nonsense")
    for bad in ({"delta_x": 0.0}, {"delta_x": float("nan")}, {"delta_x": "big"}, [0.03]):
        with pytest.raises(ValueError):
            make_config(algo, obs_fixed_scale=bad)
    with pytest.raises(ValueError):
        make_config(algo, action_l2=-1.0)


def test_normalizer_fits_statistics_except_fixed_scale_features():
    from m2acd.agents.core import ObsNormalizer

    obs = np.random.default_rng(0).normal(loc=[1.0, -2.0, 5.0], scale=[0.5, 3.0, 0.001], size=(4000, 3))
    norm = ObsNormalizer(3)
    norm.fit(obs, std_floor=0.01, fixed_scale={1: 0.02})
    assert norm.mean[0] == pytest.approx(1.0, abs=0.05) and norm.std[0] == pytest.approx(0.5, rel=0.05)
    assert float(norm.mean[1]) == 0.0 and norm.std[1] == pytest.approx(0.02)  # fixed: s / 0.02
    assert norm.std[2] == pytest.approx(0.01)  # floored
    x = torch.tensor([[1.0, 0.01, 5.0]])
    assert norm(x)[0, 1] == pytest.approx(0.5)


def test_buffer_ring_and_sampling():
    buf = ReplayBuffer(5, 2, 1)
    for k in range(3):
        v = np.full((3, 2), k, np.float32)
        buf.add(v, v[:, :1], np.full(3, k, np.float32), v, np.zeros(3, np.float32))
    assert len(buf) == 5 and buf.pos == 4
    assert sorted(buf.rew.tolist()) == [1, 1, 2, 2, 2]
    s1 = buf.sample(np.random.default_rng(1), 100)
    s2 = buf.sample(np.random.default_rng(1), 100)
    np.testing.assert_array_equal(s1.obs, s2.obs)
    assert set(s1.rew.tolist()) == {1.0, 2.0}
