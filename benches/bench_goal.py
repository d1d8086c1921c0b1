"""Other people's agents: stable-baselines3's TD3 (+ HER on the goal-conditioned variant) beside
our M2ACD, on the same task and the same held-out episodes.

Runs, per seed:

* ``sb3-td3-her`` — SB3 TD3 with ``HerReplayBuffer`` (future strategy, 4 goals) on
  ``m2acd/SCR3ReachGoalKinematic-v0`` (sparse reward, order-1 observations), its defaults
  otherwise plus N(0, 0.1²) action noise;
* ``sb3-td3`` — SB3 TD3 on the goal variant without HER (dense reward), to separate the
  scaling from the relabelling;
* ``m2acd`` — our M2ACD with its defaults on ``m2acd/SCR3ReachKinematic-v0`` (TSR).

Every ``--eval-interval`` env steps each is evaluated on ``--eval-episodes`` held-out episodes
(seeds ``EVAL_SEED_BASE + i``, the same task for all: the goal env wraps the plain one).
Goal of the issue: SB3 reaches ≥ 90 % within 20,000 steps on the goal variant.

    .venv/bin/python benches/bench_goal.py [--steps 20000] [--seeds 0] [--eval-interval 2000]
        [--eval-episodes 100] [--jobs 2] [--runs sb3-td3-her sb3-td3 m2acd] [--out target/bench_goal]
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


def _eval_sb3(model, episodes: int) -> float:
    import gymnasium as gym

    from m2acd.agents.evaluation import EVAL_SEED_BASE

    env = gym.make(GOAL_ID)
    wins = 0
    for i in range(episodes):
        obs, _ = env.reset(seed=EVAL_SEED_BASE + i)
        while True:
            obs, _, term, trunc, info = env.step(model.predict(obs, deterministic=True)[0])
            if term or trunc:
                wins += bool(info["is_success"]) and term
                break
    env.close()
    return wins / episodes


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
    env = gym.make(GOAL_ID, reward_type="sparse" if her else "dense")
    evals: list[dict] = []
    clock = {"train": 0.0, "t0": time.perf_counter()}

    class Eval(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % job["eval_interval"] == 0:
                clock["train"] += time.perf_counter() - clock["t0"]
                evals.append({"env_steps": self.num_timesteps, "train_wall_s": clock["train"],
                              "success_rate": _eval_sb3(self.model, job["eval_episodes"])})
                # one line per evaluation, so that a run cut short by a timeout still reports its curve
                print(f"  {job['run']} seed {job['seed']}: {evals[-1]['success_rate']:.2f} at {self.num_timesteps} "
                      f"env steps, train {clock['train']:.0f} s", flush=True)
                clock["t0"] = time.perf_counter()
            return True

    kw = dict(replay_buffer_class=HerReplayBuffer,
              replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future")) if her else {}
    model = TD3("MultiInputPolicy", env, seed=job["seed"], verbose=0, device="cpu",
                action_noise=NormalActionNoise(np.zeros(3), 0.1 * np.ones(3)), **kw)
    model.learn(total_timesteps=job["steps"], callback=Eval())
    env.close()
    return {"run": job["run"], "seed": job["seed"], "evals": evals}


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
    a = p.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [dict(run=r, seed=s, steps=a.steps, eval_interval=a.eval_interval, eval_episodes=a.eval_episodes,
                 out=str(out)) for r in a.runs for s in a.seeds]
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
