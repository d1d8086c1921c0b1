"""Training runs: determinism, resume after a kill, corrupt checkpoints, policy export/load, CLIs."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch

import test_agents_standin as standin
from m2acd.agents import ALGORITHMS
from m2acd.agents.checkpoint import CheckpointError
from m2acd.agents.core import DELTA_SCALE_M
from m2acd.agents.loop import TrainConfig, train
from m2acd.export import PolicyError, load_policy

SMALL = {"hidden_sizes": [16, 16], "batch_size": 32, "learning_starts": 100}


def cfg(algo="m2acd", steps=600, **kw) -> TrainConfig:
    base = dict(algo=algo, total_steps=steps, num_envs=3, env_id=standin.FULL_ID, env_kwargs={"reward": "tsr"},
                eval_interval=300, eval_episodes=6, eval_num_envs=3, checkpoint_interval=200, tensorboard=False,
                overrides=dict(SMALL))
    base.update(kw)
    return TrainConfig(**base)


def weights(agent) -> dict[str, torch.Tensor]:
    out = {}
    for group in ("online", "targets"):
        for n, m in getattr(agent, group).items():
            for k, v in m.state_dict().items():
                out[f"{group}.{n}.{k}"] = v
    return out


def assert_same(a, b):
    wa, wb = weights(a), weights(b)
    assert wa.keys() == wb.keys()
    for k in wa:
        assert torch.equal(wa[k], wb[k]), k


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_same_seed_gives_bit_identical_weights(tmp_path, algo):
    r1 = train(cfg(algo, 300, eval_interval=150), tmp_path / "a", progress=False, export=False)
    r2 = train(cfg(algo, 300, eval_interval=150), tmp_path / "b", progress=False, export=False)
    assert_same(r1.agent, r2.agent)
    assert [e["mean_return"] for e in r1.evals] == [e["mean_return"] for e in r2.evals]
    if algo == "m2acd":
        r3 = train(cfg(algo, 300, seed=1), tmp_path / "c", progress=False, export=False)
        w1, w3 = weights(r1.agent), weights(r3.agent)
        assert not torch.equal(w1["online.actor1.0.weight"], w3["online.actor1.0.weight"])


@pytest.mark.parametrize("algo", ["m2acd", "darc"])
def test_resume_after_kill_matches_uninterrupted_run(tmp_path, algo):
    full = train(cfg(algo, 500), tmp_path / "full", progress=False)
    # "killed" at 470 steps: its last checkpoint is the one written at 400 steps
    killed = train(cfg(algo, 500), tmp_path / "cut", progress=False, stop_after_steps=470)
    assert killed.env_steps >= 470 and not (tmp_path / "cut" / "policy").exists()
    resumed = train(None, tmp_path / "cut", resume=True, progress=False)
    assert resumed.env_steps == full.env_steps and resumed.updates == full.updates
    assert_same(full.agent, resumed.agent)
    strip = lambda evals: [{k: v for k, v in e.items() if "wall" not in k and "time" not in k} for e in evals]  # noqa: E731
    assert strip(resumed.evals) == strip(full.evals)
    # and the exported policies act identically
    obs = np.random.default_rng(0).normal(size=(16, 26)).astype(np.float32)
    np.testing.assert_array_equal(load_policy(full.policy_dir).act(obs), load_policy(resumed.policy_dir).act(obs))


def test_resume_by_cli_after_a_real_kill(tmp_path):
    """A subprocess SIGKILLed mid-run is resumed with ``m2acd-train --resume`` to the same weights."""
    import os
    import signal
    import subprocess
    import sys
    import time

    args = ["--algo", "td3", "--steps", "600", "--num-envs", "3", "--env-id", standin.FULL_ID, "--eval-interval", "300",
            "--eval-episodes", "6", "--eval-num-envs", "3", "--checkpoint-interval", "150", "--no-progress",
            "--no-tensorboard"] + [f"--set={k}={json.dumps(v)}" for k, v in SMALL.items()]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(standin.__file__).rsplit("/", 1)[0], *os.sys.path]))
    full = subprocess.run([sys.executable, "-m", "m2acd.train", *args, "--out", str(tmp_path / "full")], env=env,
                          capture_output=True, text=True, timeout=300)
    assert full.returncode == 0, full.stderr
    proc = subprocess.Popen([sys.executable, "-m", "m2acd.train", *args, "--out", str(tmp_path / "cut")], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    manifest = tmp_path / "cut" / "checkpoint" / "checkpoint.json"
    deadline = time.time() + 240
    while time.time() < deadline and proc.poll() is None:
        if manifest.is_file() and json.loads(manifest.read_text())["env_steps"] >= 300:
            break
        time.sleep(0.05)
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
    proc.wait()
    res = subprocess.run([sys.executable, "-m", "m2acd.train", "--resume", str(tmp_path / "cut"), "--no-progress"],
                         env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    # Bit-identical weights: the exported tensors are the same bytes.
    a = (tmp_path / "full" / "policy" / "policy.safetensors").read_bytes()
    b = (tmp_path / "cut" / "policy" / "policy.safetensors").read_bytes()
    assert a == b
    load_policy(tmp_path / "cut" / "policy")


def test_corrupt_checkpoint_is_a_clear_error(tmp_path):
    train(cfg("ddpg", 300), tmp_path / "r", progress=False, stop_after_steps=250)
    ck = tmp_path / "r" / "checkpoint"
    (pt,) = ck.glob("ckpt-*.pt")
    backup = pt.read_bytes()
    data = bytearray(backup)
    data[len(data) // 2] ^= 0xFF
    pt.write_bytes(bytes(data))
    with pytest.raises(CheckpointError, match="corrupt"):
        train(None, tmp_path / "r", resume=True, progress=False)
    pt.write_bytes(backup[: len(backup) // 3])
    with pytest.raises(CheckpointError, match="corrupt"):
        train(None, tmp_path / "r", resume=True, progress=False)
    (ck / "checkpoint.json").write_text("{not json")
    with pytest.raises(CheckpointError, match="manifest"):
        train(None, tmp_path / "r", resume=True, progress=False)
    with pytest.raises(CheckpointError, match="no checkpoint"):
        train(None, tmp_path / "nothing", resume=True, progress=False)
    with pytest.raises(ValueError, match="already holds a run"):
        train(cfg("ddpg", 300), tmp_path / "r", progress=False)


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_exported_policy_acts_like_the_agent(tmp_path, algo):
    res = train(cfg(algo, 300, eval_interval=0), tmp_path / "r", progress=False)
    meta = json.loads((tmp_path / "r" / "policy" / "policy.json").read_text())
    assert meta["format"] == "m2acd-policy" and meta["version"] == 1 and meta["algorithm"] == algo
    assert meta["acting"] == {"m2acd": "m2acd-eq8", "darc": "darc"}.get(algo, "actor")
    assert meta["observation"]["names"] == standin.OBSERVATION_NAMES and meta["observation"]["dim"] == 26
    norm, names = meta["observation"]["normalization"], meta["observation"]["names"]
    assert len(norm["std"]) == 26
    for k, scale in DELTA_SCALE_M.items():  # AgentConfig.obs_fixed_scale: fixed, not fitted
        assert norm["mean"][names.index(k)] == 0.0 and norm["std"][names.index(k)] == pytest.approx(scale)
    layers = meta["networks"]["actor1"]["layers"]
    assert [x["activation"] for x in layers] == ["relu", "relu", "tanh"] and layers[0]["weight"] == "actor1.0.weight"
    assert meta["networks"]["critic1"]["input"] == "obs+action"
    assert meta["networks"]["critic1"]["layers"][-1]["activation"] == "identity"
    assert meta["training"]["steps"] == res.env_steps and meta["training"]["seed"] == 0
    pol = load_policy(res.policy_dir, robot="point", observation_names=standin.OBSERVATION_NAMES)
    obs = np.random.default_rng(1).normal(size=(64, 26)).astype(np.float32) * 0.3
    obs[:, 14:23] += 0.4
    # The native (Rust, f32) forward pass against torch's: f32 sums in another order.
    np.testing.assert_allclose(pol.act(obs), res.agent.act_numpy(obs), atol=2e-5)
    assert pol.act(obs[0]).shape == (3,)


def test_policy_for_another_robot_or_layout_is_refused(tmp_path):
    res = train(cfg("m2acd", 200, eval_interval=0), tmp_path / "r", progress=False)
    with pytest.raises(PolicyError, match="robot"):
        load_policy(res.policy_dir, robot="scr3")
    names = list(standin.OBSERVATION_NAMES)
    names[3], names[4] = names[4], names[3]
    with pytest.raises(PolicyError, match="layout"):
        load_policy(res.policy_dir, observation_names=names)
    with pytest.raises(PolicyError, match="URDF"):
        load_policy(res.policy_dir, urdf_sha256="0" * 64)
    bad = tmp_path / "bad"
    shutil.copytree(res.policy_dir, bad)
    (bad / "policy.safetensors").write_bytes(b"garbage")
    with pytest.raises(PolicyError):
        load_policy(bad)
    meta = json.loads((bad / "policy.json").read_text())
    meta["networks"]["actor1"]["layers"][0]["weight"] = "critic1.0.weight"
    shutil.copy(res.policy_dir + "/policy.safetensors", bad / "policy.safetensors")
    (bad / "policy.json").write_text(json.dumps(meta))
    with pytest.raises(PolicyError, match="actor1 maps 29 -> 3, expected 26 -> 3"):
        load_policy(bad)
    with pytest.raises(ValueError):
        load_policy(res.policy_dir).act(np.zeros((2, 25), np.float32))


def test_eval_cli_reports_on_held_out_seeds(tmp_path, capsys):
    from m2acd import evaluate as ev

    train(cfg("td3", 300, eval_interval=0), tmp_path / "r", progress=False)
    # Near targets, so that the short-trained policy solves some episodes and fails others.
    kw = {"min_target_distance_m": 0.02, "max_target_distance_m": 0.06}
    assert ev.main([str(tmp_path / "r"), "--episodes", "8", "--num-envs", "8", "--env-kwargs", json.dumps(kw),
                    "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["episodes"] == 8 and out["time_per_episode_s"] > 0
    # The same 8 held-out episodes played here, one env per seed (sub-env j of reset(seed=s) is
    # the single env reset with s + j), with the policy loaded from disk.
    pol = load_policy(tmp_path / "r" / "policy")
    successes = 0
    for j in range(8):
        env = standin.PointReachVecEnv(1, reward="tsr", **kw)
        obs, _ = env.reset(seed=ev.TEST_SEED_BASE + j)
        for _ in range(standin.MAX_STEPS + 1):
            obs, _, term, trunc, info = env.step(np.asarray(pol.act(obs), np.float32))
            if term[0] or trunc[0]:
                successes += int(term[0])
                break
    assert out["success_rate"] == successes / 8, (out, successes)
    assert ev.main([str(tmp_path / "missing")]) == 2


def test_train_cli_rejects_bad_input(tmp_path, capsys):
    from m2acd import train as tr

    assert tr.main(["--steps", "10"]) == 2
    assert tr.main(["--out", str(tmp_path / "x"), "--set", "gamma=2", "--env-id", standin.FULL_ID]) == 2
    assert "gamma" in capsys.readouterr().err
    assert tr.main(["--resume", str(tmp_path / "none")]) == 2


def test_training_evaluation_and_test_seeds_are_disjoint():
    from m2acd.agents.evaluation import EVAL_SEED_BASE
    from m2acd.agents.loop import train_reset_seed
    from m2acd.evaluate import TEST_SEED_BASE

    seeds = {train_reset_seed(s, k) for s in range(20) for k in range(50)}
    assert len(seeds) == 1000  # distinct per (seed, segment)
    assert max(seeds) + 1024 < EVAL_SEED_BASE  # sub-env i resets with seed + i
    assert EVAL_SEED_BASE + (1 << 20) <= TEST_SEED_BASE
