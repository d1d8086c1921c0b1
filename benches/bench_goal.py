"""Other people's agents: stable-baselines3's TD3 (+ HER on the goal-conditioned variant) beside
our M2ACD, on the same task and the same held-out episodes.

Runs, per seed:

* ``sb3-td3-her`` — SB3 TD3 with ``HerReplayBuffer`` (future strategy, 4 goals) on
  ``m2acd/SCR3ReachGoalKinematic-v0`` (sparse reward, order-1 observations), the ``--preset``'s
  TD3 settings plus N(0, σ²) action noise; the goal
  env's defaults (``clip_to_workspace`` on) unless ``--no-workspace-clip``;
* ``sb3-td3`` — SB3 TD3 on the goal variant without HER (dense reward), to separate the
  scaling from the relabelling;
* ``m2acd`` — our M2ACD with its defaults on ``m2acd/SCR3ReachKinematic-v0`` (TSR).

Presets for the SB3 runs (``--preset``; ``--td3 KEY=VALUE`` overrides single values, for probes):

* ``sb3`` (default): SB3's own TD3 defaults — learning rate 1e-3, batch 256, γ 0.99, τ 0.005,
  100 learning starts, 400×300 networks — with σ = 0.1; training episodes of the env's 100 steps.
* ``zoo``: rl-baselines3-zoo's convention for goal-conditioned reach with HER.
  ``hyperparams/tqc.yml``, ``PandaReach-v1`` and ``FetchReach-v1`` (TQC there, its
  values used for TD3 here): γ 0.95, learning rate 1e-3,
  batch 256, 1,000 learning starts, ``net_arch=[64, 64]``, HER future / 4. τ 0.05 from the same
  file's ``her-defaults`` (``FetchPush-v1``, ``PandaPush-v1``: batch 2048, γ 0.95, τ 0.05,
  512×512×512; only τ taken, the reach entries leave it at SB3's 0.005). σ = 0.1 (the zoo's TD3
  entries' usual ``noise_std``). Training episodes of **50** steps: panda-gym registers
  ``PandaReach`` with ``max_episode_steps=50``. The evaluation keeps the env's 100-step episodes.

Every ``--eval-interval`` env steps each is evaluated on ``--eval-episodes`` held-out episodes
(seeds ``EVAL_SEED_BASE + i``, the same task for all: the goal env wraps the plain one; success =
terminated with ``is_success``, the 1 cm radius), which also prints the episodes' median final
TCP–target distance. Goal of the issue: SB3 reaches ≥ 90 % within 20,000 steps on the goal variant
(met with ``--preset zoo`` and the goal env's workspace clip, BENCHMARKS.md, issue 14).

    .venv/bin/python benches/bench_goal.py [--steps 20000] [--seeds 0] [--eval-interval 2000]
        [--eval-episodes 100] [--jobs 2] [--runs sb3-td3-her sb3-td3 m2acd] [--out target/bench_goal]
        [--preset sb3|zoo] [--td3 KEY=VALUE ...] [--train-max-steps N] [--no-workspace-clip]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "python"))

GOAL_ID = "m2acd/SCR3ReachGoalKinematic-v0"
PLAIN_ID = "m2acd/SCR3ReachKinematic-v0"

#: TD3 settings of the SB3 runs (the module docstring says where each value comes from).
#: ``sb3``: SB3's own defaults (the first 2026-12-20 runs). ``zoo``: rl-baselines3-zoo's
#: goal-conditioned reach convention. ``noise_std``: the N(0, σ²) action noise; ``net_arch``: actor
#: and critic hidden layers.
PRESETS: dict[str, dict] = {
    "sb3": dict(learning_rate=1e-3, batch_size=256, gamma=0.99, tau=0.005, learning_starts=100,
                net_arch=[400, 300], noise_std=0.1),
    "zoo": dict(learning_rate=1e-3, batch_size=256, gamma=0.95, tau=0.05, learning_starts=1000,
                net_arch=[64, 64], noise_std=0.1),
}
#: Episode length of each preset's training env (``None``: the env's own, 100 steps).
TRAIN_MAX_STEPS = {"sb3": None, "zoo": 50}


def _eval_sb3(model, episodes: int, clip: bool = True) -> tuple[float, float]:
    """Success rate on the held-out episodes, and the median TCP–target distance (m) at their end
    (a diagnostic: near misses vs. lost episodes)."""
    import gymnasium as gym
    import numpy as np

    from m2acd.agents.evaluation import EVAL_SEED_BASE

    env = gym.make(GOAL_ID, clip_to_workspace=clip)
    wins, final = 0, []
    for i in range(episodes):
        obs, _ = env.reset(seed=EVAL_SEED_BASE + i)
        while True:
            obs, _, term, trunc, info = env.step(model.predict(obs, deterministic=True)[0])
            if term or trunc:
                wins += bool(info["is_success"]) and term
                final.append(float(info["distance_m"]))
                break
    env.close()
    return wins / episodes, float(np.median(final))


def sb3(job: dict) -> dict:
    import gymnasium as gym
    import numpy as np
    import torch
    from stable_baselines3 import TD3, HerReplayBuffer
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise

    import m2acd  # noqa: F401  (registers the ids)

    torch.set_num_threads(1)
    her = job["run"] == "sb3-td3-her"
    # training env only: the evaluation (``_eval_sb3``) keeps the registered env's 100 steps
    train_kw = {"max_steps": job["train_max_steps"]} if job["train_max_steps"] else {}
    env = gym.make(GOAL_ID, reward_type="sparse" if her else "dense", clip_to_workspace=job["clip"], **train_kw)
    evals: list[dict] = []
    clock = {"train": 0.0, "t0": time.perf_counter()}

    class Eval(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % job["eval_interval"] == 0:
                clock["train"] += time.perf_counter() - clock["t0"]
                rate, dist = _eval_sb3(self.model, job["eval_episodes"], job["clip"])
                evals.append({"env_steps": self.num_timesteps, "train_wall_s": clock["train"],
                              "success_rate": rate, "median_final_distance_m": dist})
                # one line per evaluation, so that a run cut short by a timeout still reports its curve
                print(f"  {job['run']} seed {job['seed']}: {rate:.2f} at {self.num_timesteps} env steps "
                      f"(median final distance {100 * dist:.1f} cm), train {clock['train']:.0f} s", flush=True)
                clock["t0"] = time.perf_counter()
            return True

    kw = dict(replay_buffer_class=HerReplayBuffer,
              replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future")) if her else {}
    td3 = sb3_kwargs(job["preset"], job["td3"])
    noise = td3.pop("noise_std")
    if "net_arch" in td3:
        td3["policy_kwargs"] = dict(net_arch=td3.pop("net_arch"))
    model = TD3("MultiInputPolicy", env, seed=job["seed"], verbose=0, device="cpu",
                action_noise=NormalActionNoise(np.zeros(3), noise * np.ones(3)), **td3, **kw)
    model.learn(total_timesteps=job["steps"], callback=Eval())
    env.close()
    return {"run": job["run"], "seed": job["seed"], "preset": job["preset"], "td3": sb3_kwargs(job["preset"], job["td3"]),
            "train_max_steps": job["train_max_steps"], "clip_to_workspace": job["clip"], "evals": evals}


def sb3_kwargs(preset: str, overrides: dict) -> dict:
    """TD3 keyword arguments of ``preset`` with ``overrides`` on top (``noise_std``: the N(0, σ²)
    action noise; ``net_arch``: actor and critic hidden layers)."""
    kw = dict(PRESETS[preset])
    unknown = set(overrides) - set(PRESETS["zoo"]) - {"train_freq", "gradient_steps", "policy_delay",
                                                      "target_policy_noise", "target_noise_clip", "buffer_size"}
    if unknown:
        raise SystemExit(f"--td3: unknown keys {sorted(unknown)}")
    kw.update(overrides)
    return kw


def _override(text: str) -> tuple[str, object]:
    import ast

    key, _, value = text.partition("=")
    return key, ast.literal_eval(value)


def ours(job: dict) -> dict:
    import torch

    from m2acd.agents.loop import TrainConfig, train

    torch.set_num_threads(1)
    cfg = TrainConfig(algo="m2acd", seed=job["seed"], total_steps=job["steps"], num_envs=4, env_id=PLAIN_ID,
                      env_kwargs={"reward": "tsr"}, eval_interval=job["eval_interval"],
                      eval_episodes=job["eval_episodes"], checkpoint_interval=10**9, tensorboard=False)
    evals = train(cfg, Path(job["out"]) / f"m2acd-s{job['seed']}", progress=False, export=False).evals
    return {"run": "m2acd", "seed": job["seed"],
            "evals": [{"env_steps": e["env_steps"], "train_wall_s": e["train_wall_s"],
                       "success_rate": e["success_rate"]} for e in evals]}


def _job(job: dict) -> dict:
    return ours(job) if job["run"] == "m2acd" else sb3(job)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--runs", nargs="+", default=["sb3-td3-her", "sb3-td3", "m2acd"])
    p.add_argument("--seeds", nargs="+", type=int, default=[0])
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--eval-interval", type=int, default=2000)
    p.add_argument("--eval-episodes", type=int, default=100)
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--out", default="target/bench_goal")
    p.add_argument("--preset", choices=sorted(PRESETS), default="sb3", help="TD3 settings of the SB3 runs")
    p.add_argument("--td3", nargs="*", type=_override, default=[], metavar="KEY=VALUE",
                   help="override one preset value, e.g. gamma=0.98 net_arch=[64,64] (probes)")
    p.add_argument("--train-max-steps", type=int, default=None,
                   help="episode length of the SB3 training env (default: the preset's, zoo 50, sb3 the "
                        "env's 100; evaluation keeps the env's 100)")
    p.add_argument("--no-workspace-clip", action="store_true",
                   help="the goal env with clip_to_workspace=False, as before the clip (training and evaluation)")
    a = p.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    td3 = dict(a.td3)
    sb3_kwargs(a.preset, td3)  # fail early on a bad key
    jobs = [dict(run=r, seed=s, steps=a.steps, eval_interval=a.eval_interval, eval_episodes=a.eval_episodes,
                 out=str(out), preset=a.preset, td3=td3, train_max_steps=a.train_max_steps or TRAIN_MAX_STEPS[a.preset],
                 clip=not a.no_workspace_clip)
            for r in a.runs for s in a.seeds]
    import multiprocessing as mp

    results = []
    with ProcessPoolExecutor(a.jobs, mp_context=mp.get_context("spawn")) as pool:
        for r in pool.map(_job, jobs):
            first90 = next((e["env_steps"] for e in r["evals"] if e["success_rate"] >= 0.9), None)
            r["steps_to_90"] = first90
            print(f"{r['run']:>12} seed {r['seed']}: " + " ".join(f"{e['success_rate']:.2f}" for e in r["evals"])
                  + f"; 90 % at {first90}; train {r['evals'][-1]['train_wall_s']:.0f} s", flush=True)
            results.append(r)
    (out / "bench_goal.json").write_text(json.dumps(results, indent=1))
    print("\n| Run | Seed | Eval success every %d env steps | Env steps to 90 %% | Train wall s |" % a.eval_interval)
    print("|---|---|---|---|---|")
    for r in results:
        print(f"| {r['run']} | {r['seed']} | " + " / ".join(f"{e['success_rate']:.2f}" for e in r["evals"])
              + f" | {r['steps_to_90'] or 'never'} | {r['evals'][-1]['train_wall_s']:.0f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
