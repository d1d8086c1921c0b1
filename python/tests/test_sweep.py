"""m2acd-sweep without Ray: the space file, trial sampling, presets, m2acd-train --config, the local
backend and re-reporting a finished sweep from our own folder layout."""

from __future__ import annotations

import json
import shutil

import pytest

import test_agents_standin as standin
from m2acd import sweep
from m2acd.preset import load_preset, make_preset, write_preset

ISSUE_SPACE = {"critic_lr": {"loguniform": [1e-4, 1e-2]}, "batch_size": {"choice": [64, 128, 256]},
               "gamma": {"uniform": [0.9, 0.99]}, "hidden": {"randint": [64, 257]}}


def test_the_issue_space_samples_deterministically_within_bounds():
    dims = sweep.parse_space(ISSUE_SPACE, "td3")
    a = sweep.sample_trials(dims, 16, seed=3)
    assert a == sweep.sample_trials(dims, 16, seed=3)
    assert a != sweep.sample_trials(dims, 16, seed=4)
    for v in a:
        assert 1e-4 <= v["critic_lr"] <= 1e-2 and v["batch_size"] in (64, 128, 256)
        assert 0.9 <= v["gamma"] <= 0.99 and 64 <= v["hidden"] < 257 and isinstance(v["hidden"], int)
    agent, env = sweep.split_values(a[0], dims, "td3", "default")
    assert agent["hidden_sizes"] == [a[0]["hidden"]] * 2 and "hidden" not in agent and env == {}
    # log-uniform: about half the draws below the geometric middle 1e-3
    many = sweep.sample_trials(dims, 400, seed=0)
    below = sum(v["critic_lr"] < 1e-3 for v in many)
    assert 140 < below < 260


def test_a_task_option_goes_to_the_env_and_a_choice_space_is_a_grid():
    dims = sweep.parse_space({"success_radius_m": {"choice": [0.01, 0.02]}, "gamma": {"choice": [0.8, 0.9]}}, "m2acd")
    grid = sweep.sample_trials(dims, 4)
    assert grid == [{"success_radius_m": r, "gamma": g} for r in (0.01, 0.02) for g in (0.8, 0.9)]
    agent, env = sweep.split_values(grid[1], dims, "m2acd", "default")
    assert agent == {"gamma": 0.9} and env == {"success_radius_m": 0.01}
    sub = sweep.sample_trials(dims, 2, seed=1)
    assert len(sub) == 2 and len({json.dumps(s) for s in sub}) == 2 and all(s in grid for s in sub)
    with pytest.raises(ValueError, match="4 points"):
        sweep.sample_trials(dims, 5)


@pytest.mark.parametrize("space, message", [
    ({"critic_lrr": {"uniform": [0.1, 0.2]}}, "unknown field 'critic_lrr'"),
    ({"gamma": {"normal": [0.9, 0.1]}}, "unknown distribution 'normal'"),
    ({"gamma": {"uniform": [0.99, 0.9]}}, "low < high"),
    ({"gamma": {"uniform": [0.9]}}, "low < high"),
    ({"gamma": {"uniform": [0.9, 0.99], "choice": [0.9]}}, "one distribution"),
    ({"batch_size": {"uniform": [32, 256]}}, "integer field"),
    ({"critic_lr": {"loguniform": [0, 1e-2]}}, "0 < low"),
    ({"critic_lr": {"randint": [1, 3]}}, None),  # ints into a float field are fine
    ({"batch_size": {"randint": [32.5, 256]}}, "integer bounds"),
    ({"normalize_obs": {"uniform": [0, 1]}}, "not numeric"),
    ({"gamma": {"choice": []}}, "non-empty list"),
    ({}, "non-empty JSON object"),
    ([1, 2], "non-empty JSON object"),
])
def test_bad_spaces_are_clear_errors(space, message):
    if message is None:
        sweep.parse_space(space, "td3")
        return
    with pytest.raises(ValueError, match=message):
        sweep.parse_space(space, "td3")


def test_cli_refuses_bad_input_before_anything_runs(tmp_path, capsys):
    bad = tmp_path / "space.json"
    out = tmp_path / "sweep"
    base = ["--algo", "td3", "--space", str(bad), "--budget", "2", "--out", str(out), "--backend", "local",
            "--scheduler", "none"]
    bad.write_text(json.dumps({"critic_lr": {"gauss": [1, 2]}}))
    assert sweep.main(base) == 2
    assert "unknown distribution 'gauss'" in capsys.readouterr().err
    bad.write_text("{not json")
    assert sweep.main(base) == 2
    assert "not JSON" in capsys.readouterr().err
    # a value the agent config itself refuses is caught when the trials are validated
    bad.write_text(json.dumps({"gamma": {"choice": [0.9, 1.5]}}))
    assert sweep.main(base) == 2
    assert "gamma must be in [0, 1)" in capsys.readouterr().err
    bad.write_text(json.dumps({"gamma": {"choice": [0.9]}}))
    assert sweep.main(base[:-2] + ["--scheduler", "asha"]) == 2
    assert "use --scheduler none" in capsys.readouterr().err
    bad.write_text(json.dumps({"gamma": {"choice": [0.9]}}))
    assert sweep.main(base + ["--grace-period", "5000"]) == 2
    assert "--grace-period must be in [1, --steps" in capsys.readouterr().err
    assert sweep.main(["--algo", "td3"]) == 2
    assert "--space, --out required" in capsys.readouterr().err
    assert not out.exists()


def test_preset_round_trip_and_train_config(tmp_path):
    p = write_preset(tmp_path / "best.json", make_preset("td3", {"gamma": 0.8, "hidden_sizes": [16, 16],
                                                                  "batch_size": 32, "learning_starts": 60},
                                                         {"reward": "dense", "max_target_distance_m": 0.05},
                                                         env_id=standin.FULL_ID))
    assert load_preset(p)["agent"]["gamma"] == 0.8
    from m2acd import train as tr

    out = tmp_path / "run"
    rc = tr.main(["--config", str(p), "--set", "batch_size=16", "--steps", "80", "--num-envs", "2",
                  "--eval-interval", "0", "--eval-episodes", "2", "--eval-num-envs", "2", "--no-progress",
                  "--no-tensorboard", "--out", str(out)])
    assert rc == 0
    run = json.loads((out / "run.json").read_text())
    assert run["train"]["algo"] == "td3" and run["train"]["env_id"] == standin.FULL_ID
    assert run["agent"]["gamma"] == 0.8 and run["agent"]["batch_size"] == 16  # --set wins over the preset
    assert run["train"]["env_kwargs"] == {"reward": "dense", "max_target_distance_m": 0.05}
    assert tr.main(["--config", str(p), "--algo", "ddpg", "--out", str(tmp_path / "x")]) == 2
    (tmp_path / "junk.json").write_text(json.dumps({"format": "something-else"}))
    assert tr.main(["--config", str(tmp_path / "junk.json"), "--out", str(tmp_path / "y")]) == 2
    assert tr.main(["--config", str(tmp_path / "missing.json"), "--out", str(tmp_path / "z")]) == 2


KINEMATIC = "m2acd/SCR3ReachKinematic-v0"


@pytest.mark.slow
def test_local_sweep_picks_the_known_better_point_and_re_reports_without_ray(tmp_path, capsys):
    """Both trials train fewer steps than learning_starts, so they act with the same initial policy
    on the same episodes; they differ only in the timeout penalty (0 vs -20), which therefore
    lowers the held-out return of the second by 20 per timed-out episode: the sweep (metric
    eval_return) must pick 0."""
    space = tmp_path / "space.json"
    out = tmp_path / "sweep"
    common = ["--algo", "ddpg", "--space", str(space), "--budget", "2", "--steps", "120", "--backend", "local",
              "--scheduler", "none", "--jobs", "1", "--num-envs", "2", "--eval-interval", "60", "--eval-episodes", "8",
              "--checkpoint-interval", "60", "--no-tensorboard", "--out", str(out)]
    kin = ["--env-id", KINEMATIC, "--env-kwargs", json.dumps({"max_target_distance_m": 0.1})]
    # a task option the env refuses (here: a success radius above the minimal target distance) and
    # one the stand-in env does not take at all are errors before anything runs
    space.write_text(json.dumps({"success_radius_m": {"choice": [0.3, 0.001]}}))
    assert sweep.main(common + kin) == 2
    assert "min_target_distance_m must be >= success_radius_m" in capsys.readouterr().err and not out.exists()
    space.write_text(json.dumps({"timeout_penalty": {"choice": [0.0, -20.0]}}))
    assert sweep.main(common + ["--env-id", standin.FULL_ID]) == 2
    assert "timeout_penalty" in capsys.readouterr().err and not out.exists()
    args = common + kin + ["--metric", "eval_return"]
    assert sweep.main(args) == 0
    best = load_preset(out / "best.json")
    assert best["env_kwargs"]["timeout_penalty"] == 0.0 and best["algo"] == "ddpg"
    assert best["env_kwargs"]["max_target_distance_m"] == 0.1 and best["env_id"] == KINEMATIC
    assert best["source"]["trial"] == "trial-000"
    r0, r1 = (json.loads((out / "runs" / f"trial-00{i}" / "result.json").read_text())["final"] for i in (0, 1))
    timeouts = 8 * (1 - r0["success_rate"])
    assert timeouts > 0 and r0["mean_return"] - r1["mean_return"] == pytest.approx(20 * timeouts / 8)
    first = (out / "trials.csv").read_text()
    assert first.count("finished") == 2
    (out / "best.json").unlink()
    (out / "trials.csv").unlink()
    assert sweep.main(["--report", str(out)]) == 0
    assert (out / "trials.csv").read_text() == first and load_preset(out / "best.json") == best
    shutil.rmtree(out / "runs" / "trial-000")
    assert sweep.main(["--report", str(out)]) == 0
    assert load_preset(out / "best.json")["source"]["trial"] == "trial-001"  # the only finished one left
    assert sweep.main(["--report", str(tmp_path / "nothing")]) == 2
    # the same directory with another space is refused
    space.write_text(json.dumps({"timeout_penalty": {"choice": [0.0, -10.0]}}))
    assert sweep.main(args) == 2
    assert "holds another sweep" in capsys.readouterr().err
