"""The Ray Tune backend (local Ray, 2 CPUs, no dashboard): same curves as the local pool, a trial
killed mid-run resumes to exactly the uninterrupted curve, an ASHA sweep picks the known better
point, and a clear error without the ``distributed`` extra."""

from __future__ import annotations

import csv
import faulthandler
import json
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

from m2acd import compare, sweep
from m2acd.export import load_policy

KINEMATIC = "m2acd/SCR3ReachKinematic-v0"
#: small networks and an early start of learning, so that a few hundred steps include real
#: gradient steps (curves that could differ)
SMALL = {"hidden_sizes": [16, 16], "batch_size": 32, "learning_starts": 100}


def strip(evals: list[dict]) -> list[dict]:
    """An eval curve without its wall-clock fields."""
    return [{k: v for k, v in e.items() if "wall" not in k and "time" not in k} for e in evals]


def same_policy(a: str | Path, b: str | Path) -> None:
    """Both load, and their weights are the same bytes (bit-identical training)."""
    load_policy(a), load_policy(b)
    assert (Path(a) / "policy.safetensors").read_bytes() == (Path(b) / "policy.safetensors").read_bytes()


def test_ray_backend_without_the_extra_is_a_clear_error(tmp_path, monkeypatch, capsys):
    for mod in [m for m in sys.modules if m == "ray" or m.startswith("ray.")]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    assert compare.main(compare_args(tmp_path / "c", "ray")) == 2
    err = capsys.readouterr().err
    assert "pip install 'm2acd[distributed]'" in err and "Traceback" not in err
    space = tmp_path / "space.json"
    space.write_text(json.dumps({"gamma": {"choice": [0.9]}}))
    assert sweep.main(["--algo", "td3", "--space", str(space), "--budget", "1", "--out", str(tmp_path / "s")]) == 2
    assert "pip install 'm2acd[distributed]'" in capsys.readouterr().err
    assert not (tmp_path / "c").exists() and not (tmp_path / "s").exists()


@pytest.fixture(scope="module")
def ray_local():
    """One local Ray for the module: 2 CPUs, no dashboard, logs in a temporary directory."""
    ray = pytest.importorskip("ray")
    pytest.importorskip("ray.tune")
    # a hung Ray must fail the run, not block CI: dump the stacks and exit after 15 minutes
    faulthandler.dump_traceback_later(900, exit=True)
    tmp = tempfile.mkdtemp(prefix="ray-", dir="/tmp")  # short: Ray's socket paths are length-limited
    ray.init(num_cpus=2, include_dashboard=False, _temp_dir=tmp, logging_level="warning", log_to_driver=False)
    try:
        yield ray
    finally:
        ray.shutdown()
        faulthandler.cancel_dump_traceback_later()
        shutil.rmtree(tmp, ignore_errors=True)


def compare_args(out: Path, backend: str) -> list[str]:
    args = ["--algos", "td3", "--dense-for", "--seeds", "0", "1", "--steps", "360", "--num-envs", "2",
            "--eval-interval", "120", "--eval-episodes", "6", "--checkpoint-interval", "240", "--env-id", KINEMATIC,
            "--env-kwargs", json.dumps({"max_target_distance_m": 0.1}), "--backend", backend, "--out", str(out)]
    args += [f"--set={k}={json.dumps(v)}" for k, v in SMALL.items()]
    return args + (["--jobs", "1"] if backend == "local" else [])


@pytest.mark.slow
def test_compare_gives_the_same_curves_under_both_backends(tmp_path, ray_local, capsys):
    assert compare.main(compare_args(tmp_path / "local", "local")) == 0
    assert compare.main(compare_args(tmp_path / "ray", "ray")) == 0
    out = capsys.readouterr().out
    assert "  td3    tsr seed 0: " in out and "  td3    tsr seed 1: " in out  # one line per finished trial
    rows = {}
    for b in ("local", "ray"):
        with open(tmp_path / b / "curves.csv") as f:
            rows[b] = [{k: v for k, v in r.items() if k != "train_wall_s"} for r in csv.DictReader(f)]
    assert len(rows["local"]) == 2 * 3 and rows["local"] == rows["ray"]
    for seed in (0, 1):
        a, b = (tmp_path / x / "runs" / f"td3-tsr-s{seed}" for x in ("local", "ray"))
        assert strip(json.loads((a / "evals.json").read_text())) == strip(json.loads((b / "evals.json").read_text()))
        same_policy(a / "policy", b / "policy")
        ra, rb = (json.loads((d / "result.json").read_text()) for d in (a, b))
        assert ra["updates"] == rb["updates"] > 0 and ra["train_episode_returns"] == rb["train_episode_returns"]
    # the two seeds really differ, so equality above is not vacuous
    s0, s1 = (json.loads((tmp_path / "ray" / "runs" / f"td3-tsr-s{s}" / "result.json").read_text()) for s in (0, 1))
    assert s0["train_episode_returns"] != s1["train_episode_returns"]
    assert (tmp_path / "ray" / "table4.md").is_file() and (tmp_path / "ray" / "ray" / "m2acd-compare").is_dir()


@pytest.mark.slow
def test_a_killed_trial_resumes_to_the_uninterrupted_curve(tmp_path, ray_local):
    from m2acd import distributed as dist
    from m2acd.agents.loop import TrainConfig, train

    cfg = TrainConfig(algo="m2acd", seed=3, total_steps=600, num_envs=2, env_id=KINEMATIC,
                      env_kwargs={"max_target_distance_m": 0.1}, eval_interval=100, eval_episodes=6,
                      checkpoint_interval=300, tensorboard=False, overrides=dict(SMALL))
    full = train(cfg, tmp_path / "full", progress=False)
    marker = tmp_path / "killed-once"
    spec = dist.spec_for("m2acd-killed", cfg, tmp_path / "ray-run", fault_kill_marker=str(marker))
    lines = []
    outcomes = dist.run_trials([spec], experiment="kill-test", storage=tmp_path / "tune", max_failures=2,
                               on_done=lambda s, o: lines.append((s.name, o["status"])), verbose=0)
    assert outcomes["m2acd-killed"]["status"] == "finished" and lines == [("m2acd-killed", "finished")]
    assert marker.is_file()  # the worker really was SIGKILLed ...
    run = tmp_path / "ray-run"
    attempts = json.loads((run / "attempts.json").read_text())
    # ... after its checkpoint at 300 steps, and the second attempt started from it
    assert [a["resumed_from_env_steps"] for a in attempts] in ([0, 300], [0, 301])
    assert attempts[0]["pid"] != attempts[1]["pid"]
    res = json.loads((run / "result.json").read_text())
    assert strip(res["evals"]) == strip(full.evals) and len(res["evals"]) == 6
    assert res["updates"] == full.updates and res["train_episode_returns"] == full.train_episode_returns
    same_policy(full.policy_dir, run / "policy")


@pytest.mark.slow
def test_asha_sweep_picks_the_known_better_point(tmp_path, ray_local, capsys):
    """Fewer steps than learning_starts: both trials act with the same initial policy on the same
    held-out episodes and differ only by the timeout penalty, so 0 beats -20 on eval_return."""
    space = tmp_path / "space.json"
    space.write_text(json.dumps({"timeout_penalty": {"choice": [-20.0, 0.0]}}))
    out = tmp_path / "sweep"
    rc = sweep.main(["--algo", "td3", "--space", str(space), "--budget", "2", "--steps", "240", "--scheduler", "asha",
                     "--num-envs", "2", "--eval-interval", "60", "--eval-episodes", "8", "--checkpoint-interval", "120",
                     "--env-id", KINEMATIC, "--env-kwargs", json.dumps({"max_target_distance_m": 0.1}),
                     "--metric", "eval_return", "--no-tensorboard", "--out", str(out)])
    assert rc == 0
    printed = capsys.readouterr().out
    assert 'trial-001 {"timeout_penalty": 0.0}: finished' in printed
    best = json.loads((out / "best.json").read_text())
    assert best["env_kwargs"]["timeout_penalty"] == 0.0 and best["source"]["trial"] == "trial-001"
    with open(out / "trials.csv") as f:
        rows = {r["trial"]: r for r in csv.DictReader(f)}
    assert rows["trial-001"]["status"] == "finished" and rows["trial-001"]["best"] == "1"
    # ASHA stops the -20 trial at its first rung when it gets there second; either way it lost
    assert rows["trial-000"]["status"] in ("finished", "stopped") and rows["trial-000"]["best"] == "0"
    assert (out / "runs" / "trial-001" / "policy" / "policy.json").is_file()
    assert (out / "ray" / "m2acd-sweep").is_dir()  # Tune's own layout beside ours
    from m2acd.preset import load_preset

    assert load_preset(out / "best.json")["algo"] == "td3"
