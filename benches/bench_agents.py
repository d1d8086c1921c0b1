"""Agents benchmark: env steps to 95 % eval success, final success and wall-clock on the reach env.

For every algorithm (DDPG, TD3, DARC, M2ACD) and reward (TSR, dense) over 5 seeds: the env steps
until the first evaluation (200 held-out episodes, every 500 env steps) reaches ≥ 95 % success,
the final success and the training wall-clock (evaluation time excluded), reported as medians.
Stable-baselines3's TD3 is run beside ours on the same env (single env, its defaults plus
N(0, 0.1²) action noise) and evaluated on the same held-out episodes.

    .venv/bin/python benches/bench_agents.py [--steps 5000] [--seeds 0 1 2 3 4] [--env-id ...]
        [--env-kwargs JSON] [--jobs 2] [--out target/bench_agents] [--no-sb3]

Writes ``<out>/bench_agents.json`` and prints a Markdown table (copied into BENCHMARKS.md).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "python"))


def sb3_td3(job: dict) -> dict:
    """SB3 TD3 on one env, evaluated every ``eval_interval`` steps on our held-out episodes."""
    import gymnasium as gym
    import numpy as np
    import torch
    from stable_baselines3 import TD3
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise

    from m2acd.agents.evaluation import evaluate
    from m2acd.agents.loop import make_vec_env

    torch.set_num_threads(1)
    if job["env_id"].startswith("m2acd/"):
        import m2acd.envs  # noqa: F401
    kwargs = {**job["env_kwargs"], "reward": job["reward"]}
    env = gym.make(job["env_id"], **kwargs)
    eval_env = make_vec_env(job["env_id"], 50, kwargs)
    evals: list[dict] = []
    clock = {"train": 0.0, "t0": time.perf_counter()}

    class Eval(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % job["eval_interval"] == 0:
                clock["train"] += time.perf_counter() - clock["t0"]
                res = evaluate(lambda o: self.model.predict(o, deterministic=True)[0], eval_env, job["eval_episodes"])
                evals.append({"env_steps": self.num_timesteps, "train_wall_s": clock["train"], **res.to_dict()})
                clock["t0"] = time.perf_counter()
            return True

    model = TD3("MlpPolicy", env, seed=job["seed"], verbose=0, device="cpu",
                action_noise=NormalActionNoise(np.zeros(3), 0.1 * np.ones(3)))
    model.learn(total_timesteps=job["steps"], callback=Eval())
    env.close()
    eval_env.close()
    from m2acd.compare import mutation, steps_to

    return {"algo": "sb3-td3", "reward": job["reward"], "seed": job["seed"], "steps_to_95": steps_to(evals, 0.95),
            "final_success": evals[-1]["success_rate"], "train_wall_s": evals[-1]["train_wall_s"],
            "mutation": mutation(evals), "evals": evals}


def update_cost_ms(algo: str, n: int = 300) -> float:
    """Mean wall-clock of one gradient step of ``algo`` (default config, 1 torch thread), ms."""
    import numpy as np
    import torch

    from m2acd.agents import make_agent, make_config
    from m2acd.agents.buffer import ReplayBuffer

    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(10_000, 26, 3)
    m = 5000
    buf.add(rng.normal(size=(m, 26)).astype(np.float32), rng.uniform(-1, 1, (m, 3)).astype(np.float32),
            rng.normal(size=m).astype(np.float32), rng.normal(size=(m, 26)).astype(np.float32), np.zeros(m, np.float32))
    agent = make_agent(algo, 26, 3, make_config(algo), 0)
    sample = lambda k: buf.sample(rng, k)  # noqa: E731
    for _ in range(30):
        agent.update(sample)
    t0 = time.perf_counter()
    for _ in range(n):
        agent.update(sample)
    return (time.perf_counter() - t0) / n * 1e3


def _job(job: dict) -> dict:
    if job["algo"] == "sb3-td3":
        return sb3_td3(job)
    from m2acd.compare import run_one

    return run_one(job)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--algos", nargs="+", default=["m2acd", "td3", "darc", "ddpg"])
    p.add_argument("--rewards", nargs="+", default=["tsr", "dense"])
    p.add_argument("--dense-for", nargs="+", default=None,
                   help="run the dense reward only for these algorithms (default: all)")
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    p.add_argument("--steps", type=int, default=5000)
    p.add_argument("--num-envs", type=int, default=4)
    p.add_argument("--eval-interval", type=int, default=500)
    p.add_argument("--eval-episodes", type=int, default=200)
    p.add_argument("--env-id", default="m2acd/SCR3Reach-v0")
    p.add_argument("--env-kwargs", type=json.loads, default={})
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--no-sb3", action="store_true")
    p.add_argument("--sb3-seeds", nargs="+", type=int, default=None, help="seeds of the SB3 runs (default: --seeds)")
    p.add_argument("--out", default="target/bench_agents")
    a = p.parse_args()
    out = Path(a.out)
    jobs = [dict(algo=al, reward=r, seed=s, steps=a.steps, num_envs=a.num_envs, env_id=a.env_id, env_kwargs=a.env_kwargs,
                 eval_interval=a.eval_interval, eval_episodes=a.eval_episodes, out=str(out))
            for al in a.algos for r in a.rewards for s in a.seeds
            if r != "dense" or a.dense_for is None or al in a.dense_for]
    if not a.no_sb3:
        jobs += [dict(algo="sb3-td3", reward="tsr", seed=s, steps=a.steps, env_id=a.env_id, env_kwargs=a.env_kwargs,
                      eval_interval=a.eval_interval, eval_episodes=a.eval_episodes)
                 for s in (a.sb3_seeds if a.sb3_seeds is not None else a.seeds)]
    print("| Algorithm | ms per gradient step (default config, 1 thread) |\n|---|---|")
    for al in a.algos:
        print(f"| {al} | {update_cost_ms(al):.2f} |", flush=True)
    t0 = time.perf_counter()
    results = []
    import multiprocessing as mp

    with ProcessPoolExecutor(a.jobs, mp_context=mp.get_context("spawn")) as pool:
        for r in pool.map(_job, jobs):
            print(f"{r['algo']:>8} {r['reward']:>5} seed {r['seed']}: 95% at {r['steps_to_95']}, final "
                  f"{r['final_success']:.3f}, train {r['train_wall_s']:.1f} s", flush=True)
            results.append(r)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_agents.json").write_text(json.dumps(results, indent=1))
    print(f"\n{len(jobs)} runs in {time.perf_counter() - t0:.0f} s with {a.jobs} parallel jobs; env {a.env_id} "
          f"{json.dumps(a.env_kwargs)}, {a.steps} env steps, eval {a.eval_episodes} episodes every {a.eval_interval}\n")
    print("| Algorithm | Reward | Env steps to 95 % (median; never) | Final success (median, min) "
          "| Train wall s (median) | Mutation (runs) |")
    print("|---|---|---|---|---|---|")
    groups: dict = {}
    for r in results:
        groups.setdefault((r["algo"], r["reward"]), []).append(r)
    for (al, rw), rs in groups.items():
        s95 = [r["steps_to_95"] if r["steps_to_95"] is not None else float("inf") for r in rs]
        never = sum(x == float("inf") for x in s95)
        med95 = statistics.median(s95)  # a run that never got there counts as +inf
        med95 = "never" if med95 == float("inf") else med95
        fin = [r["final_success"] for r in rs]
        muts = sum(1 for r in rs if r["mutation"])
        print(f"| {al} | {rw} | {med95}; {never} of {len(rs)} never | {statistics.median(fin):.3f}, {min(fin):.3f} "
              f"| {statistics.median(r['train_wall_s'] for r in rs):.1f} | {muts} of {len(rs)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
