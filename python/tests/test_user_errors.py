"""User mistakes are clear errors, not hangs, tracebacks or silent successes (found by a
new-user review of the Python side): hyperparameters of the wrong type, env ids the loop
cannot train, JSON options that are not objects, stepping an env that was not reset, a start
in collision."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import m2acd.envs  # noqa: F401  (registers the ids)
from m2acd import train as train_cli
from m2acd.agents import make_config
from m2acd.agents.loop import make_vec_env

KIN = "m2acd/SCR3ReachKinematic-v0"


@pytest.mark.parametrize(
    "overrides, needle",
    [
        ({"updates_per_step": math.inf}, "updates_per_step must be a finite number"),  # hung
        ({"actor_lr": math.inf}, "actor_lr must be a finite number"),
        ({"gamma": "abc"}, "gamma must be a finite number"),
        ({"tau": None}, "tau must be a finite number"),
        ({"batch_size": 2.5}, "batch_size must be a whole number"),
        ({"hidden_sizes": 5}, "hidden_sizes must be a list of whole numbers"),
        ({"hidden_sizes": [1.5]}, "hidden_sizes must be a list of whole numbers"),  # truncated
        ({"normalize_obs": "no"}, "normalize_obs must be true or false"),  # was truthy
        ({"buffer_size": 10**13}, "buffer_size must be <="),  # a 946 TiB allocation
    ],
)
def test_hyperparameters_of_the_wrong_type_are_value_errors(overrides, needle):
    for algo in ("ddpg", "td3", "darc", "m2acd"):
        with pytest.raises(ValueError, match=needle):
            make_config(algo, **overrides)


def test_whole_numbers_as_floats_are_taken_as_integers():
    c = make_config("td3", buffer_size=1e5, hidden_sizes=[32, 32])
    assert c.buffer_size == 100_000 and isinstance(c.buffer_size, int)
    assert c.hidden_sizes == (32, 32)


@pytest.mark.parametrize("env_id", ["m2acd/Nope-v0", "m2acd/SCR3ReachGoalKinematic-v0", "CartPole-v1"])
def test_env_ids_the_loop_cannot_train_are_value_errors(env_id):
    with pytest.raises(ValueError, match=repr(env_id)):
        make_vec_env(env_id, 2, {"reward": "tsr"})


def test_train_cli_refuses_bad_input_in_one_line_and_leaves_no_run_dir(tmp_path, capsys):
    base = ["--no-progress", "--no-tensorboard", "--steps", "200", "--num-envs", "2"]
    out = tmp_path / "run"
    assert train_cli.main(base + ["--env-id", "m2acd/Nope-v0", "--out", str(out)]) == 2
    assert "is not registered" in capsys.readouterr().err
    assert not out.exists()
    afile = tmp_path / "afile"
    afile.write_text("")
    assert train_cli.main(base + ["--env-id", KIN, "--out", str(afile)]) == 2
    assert "File exists" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:  # argparse: exit 2, usage and one error line
        train_cli.main(base + ["--env-kwargs", "[1, 2]", "--out", str(out)])
    assert e.value.code == 2
    assert "expected a JSON object" in capsys.readouterr().err


def test_step_before_reset_and_after_the_end_raises():
    env = gym.make(KIN, max_steps=3).unwrapped  # without gymnasium's order-enforcing wrapper
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(3, np.float32))  # it "succeeded" with reward 1 before
    env.reset(seed=0)
    done = False
    while not done:
        _, _, te, tr, _ = env.step(np.zeros(3, np.float32))
        done = te or tr
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(3, np.float32))
    env.reset(seed=1)
    env.step(np.zeros(3, np.float32))
    vec = gym.make_vec(KIN, num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(gym.error.ResetNeeded):
        vec.step(np.zeros((2, 3), np.float32))
    vec.reset(seed=0)
    vec.step(np.zeros((2, 3), np.float32))


def test_a_given_start_in_collision_is_a_value_error_naming_the_obstacle():
    env = gym.make("m2acd/SCR3ReachObstaclesKinematic-v0").unwrapped
    env.reset(seed=0)
    q = np.asarray(env.task.joint_positions_rad, np.float64)
    tcp = np.asarray(env.task.tcp_position_m, np.float64)
    target = np.asarray(env.task.target_m, np.float64)
    scene = {"obstacles": [{"type": "sphere", "name": "ball", "radius_m": 0.05, "position_m": tcp.tolist()}]}
    with pytest.raises(ValueError, match="the start is in collision.*`ball`"):
        env.reset(options={"scene": scene, "start_q_rad": q, "target_m": target})


def test_resume_refuses_settings_it_would_ignore(tmp_path, capsys):
    # The run need not exist: the flags are refused first (they were ignored, exit 0).
    assert train_cli.main(["--resume", str(tmp_path / "run"), "--algo", "ddpg", "--seed", "5"]) == 2
    err = capsys.readouterr().err
    assert "--algo, --seed cannot change them" in err
    # Speed and logging flags were taken and silently ignored too.
    assert train_cli.main(["--resume", str(tmp_path / "run"), "--threads", "2", "--no-tensorboard"]) == 2
    assert "--threads, --no-tensorboard cannot change them" in capsys.readouterr().err


def test_train_help_shows_each_default_once():
    text = train_cli.parser().format_help()
    assert "(default: None)" not in text  # was "(default m2acd) (default: None)"
    assert "(default: m2acd, or the --config preset's)" in " ".join(text.split())


def test_load_policy_and_plan_take_what_a_user_has(tmp_path):
    from m2acd import export, plan
    from m2acd.export import PolicyError, load_policy

    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "policy.safetensors").write_bytes(b"")
    for text, needle in [("[1, 2]", "expected a JSON object"),
                         ('{"format": "m2acd-policy", "version": 1, "observation": {"names": 5, "dim": 1},'
                          ' "action": {"dim": 3}, "acting": "actor", "networks": {}}', "must be a list of strings")]:
        (bad / "policy.json").write_text(text)
        with pytest.raises(PolicyError, match=needle):
            load_policy(bad)
    # The embedded default policy as a directory, loaded by the export wrapper or given as a
    # path: `plan` takes all three ("'Policy' object is not an instance of 'Policy'" before).
    from pathlib import Path

    default = Path(__file__).resolve().parents[2] / "policies" / "default"
    start, target = [0.544768059, 0.022876087, 0.47057345], [0.646975827, 0.026603052, 0.04075532]
    reference = plan(start, target)
    for p in (load_policy(default), str(default), default):
        r = plan(start, target, policy=p)
        assert r["steps"] == reference["steps"] and np.array_equal(r["q_rad"], reference["q_rad"])
    with pytest.raises(TypeError, match="policy: expected m2acd.Policy"):
        plan(start, target, policy=5)
    assert isinstance(load_policy(default), export.Policy)


def test_a_scene_with_no_free_start_is_a_value_error():
    env = gym.make("m2acd/SCR3ReachObstaclesKinematic-v0").unwrapped
    wall = {"obstacles": [{"type": "box", "name": "block", "size_m": [2.0, 2.0, 2.0], "position_m": [0.5, 0.0, 0.3]}]}
    with pytest.raises(ValueError, match="no collision-free start and target"):  # a RuntimeError before
        env.reset(seed=0, options={"scene": wall})


def test_plot_tools_and_env_options_name_what_is_wrong(tmp_path, capsys):
    from m2acd import plot_plan, plot_recording
    from m2acd.envs.config import make_task_config

    not_mcap = tmp_path / "x.mcap"
    not_mcap.write_bytes(b"hi\n")
    with pytest.raises(SystemExit) as e:
        plot_recording.main([str(not_mcap)])
    assert e.value.code == 2 and "is not a readable MCAP file" in capsys.readouterr().err
    (tmp_path / "plan").mkdir()
    (tmp_path / "plan" / "tcp_raw.csv").write_text("time_s,y_m\n0,0\n")
    with pytest.raises(SystemExit) as e:
        plot_plan.main([str(tmp_path / "plan")])
    assert e.value.code == 2 and "m2acd.plot_plan" in capsys.readouterr().err
    with pytest.raises(ValueError, match="not JSON text.*a file"):
        make_task_config(str(tmp_path / "config.json"))  # a path, not JSON text
    env = gym.make(KIN).unwrapped
    missing = tmp_path / "no" / "such" / "ep.mcap"
    env.record_mcap(missing)
    with pytest.raises(OSError, match=str(missing)):
        env.reset(seed=0)


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5, "ab"])
def test_vector_env_bad_seeds_are_value_errors(seed):
    vec = gym.make_vec(KIN, num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="seed"):  # gymnasium's Error and a TypeError before
        vec.reset(seed=seed)


def test_a_scene_dict_with_nan_says_so():
    from m2acd import Scene

    with pytest.raises(ValueError, match="NaN or infinite"):  # "expected value at line 1 column 68" before
        Scene(obstacles=[{"type": "sphere", "radius_m": 0.05, "position_m": [math.nan, 0.0, 0.3]}])


def test_a_diverged_run_raises_and_its_run_json_says_so(tmp_path, monkeypatch):
    import json

    from m2acd.agents import loop

    made = loop.make_agent

    def nan_acting_agent(*args, **kwargs):
        agent = made(*args, **kwargs)
        act = agent.act_numpy

        def act_numpy(obs, explore=False, **kw):
            a = act(obs, explore=explore, **kw)
            return np.full_like(a, np.nan) if explore else a

        agent.act_numpy = act_numpy
        return agent

    monkeypatch.setattr(loop, "make_agent", nan_acting_agent)
    cfg = loop.TrainConfig(algo="td3", total_steps=200, num_envs=2, env_id=KIN, eval_interval=0,
                           eval_episodes=2, eval_num_envs=2, tensorboard=False,
                           overrides={"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16]})
    with pytest.raises(ValueError, match="training diverged: the policy's actions are not finite"):
        loop.train(cfg, tmp_path / "run", progress=False)
    meta = json.loads((tmp_path / "run" / "run.json").read_text())
    assert meta["status"] == "failed" and meta["error"].startswith("training diverged")
    assert meta["train"]["algo"] == "td3"  # the settings that diverged are still there
    assert not (tmp_path / "run" / "result.json").exists()


def test_each_evaluation_record_counts_its_own_and_the_training_episodes(tmp_path):
    from m2acd.agents import loop

    cfg = loop.TrainConfig(algo="td3", total_steps=120, num_envs=2, env_id=KIN, env_kwargs={"max_steps": 10},
                           eval_interval=60, eval_episodes=4, eval_num_envs=2, tensorboard=False,
                           overrides={"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16]})
    res = loop.train(cfg, tmp_path / "run", progress=False, export=False)
    assert [e["episodes"] for e in res.evals] == [4, 4]  # the evaluation's
    # The training's, ended so far: 60 and 120 steps of 2 sub-envs with 10-step episodes (the
    # training count was overwritten by the evaluation's before).
    assert [e["train_episodes"] for e in res.evals] == [6, len(res.train_episode_returns)]
    assert len(res.train_episode_returns) == 12


def test_a_huge_finite_action_is_clipped_like_any_other():
    import warnings

    single = gym.make(KIN).unwrapped
    vec = make_vec_env(KIN, 2, {})
    for huge in (1e300, -1e39):
        unit = np.float32(np.sign(huge))
        with warnings.catch_warnings():
            # It was numpy's "overflow encountered in cast", then "contains a non-finite value".
            warnings.simplefilter("error")
            runs = []
            for action in (np.array([huge, 0.0, 0.0]), np.array([unit, 0.0, 0.0], np.float32)):
                single.reset(seed=3)
                runs.append(single.step(action)[0])
                vec.reset(seed=3)
                runs.append(vec.step(np.tile(action, (2, 1)))[0])
        np.testing.assert_array_equal(runs[0], runs[2])
        np.testing.assert_array_equal(runs[1], runs[3])
    for bad in (np.inf, np.nan):
        single.reset(seed=3)
        with pytest.raises(ValueError, match="non-finite"):
            single.step(np.array([bad, 0.0, 0.0]))
