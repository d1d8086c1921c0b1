"""Python-side env throughput (issue 5): env steps per second of

- the single ``ReachEnv`` (``gymnasium.Env``, one step per Python call),
- the native vector env ``ReachVectorEnv`` (``gymnasium.make_vec(..., "vector_entry_point")``)
  at N = 16 and 64,
- the bare binding ``m2acd._native.VecEnv.step`` at the same N (no gymnasium layer),

for the dynamic (rapier) and kinematic modes. Compare the vector env with the Rust-only
``VecEnv`` figure of the simulator's criterion benchmark (BENCHMARKS.md): the goal is ≥ 80 % of
it at N = 64. Actions are seeded uniform random in [−1, 1]; autoresets are included.

    .venv/bin/python benches/bench_python_env.py [--seconds 3] [--modes dynamic,kinematic]
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np

import m2acd.envs  # noqa: F401  (registers the ids)
from m2acd import _native
from m2acd.envs import ReachEnv

IDS = {"dynamic": "m2acd/SCR3Reach-v0", "kinematic": "m2acd/SCR3ReachKinematic-v0"}


def _timed(step, n_per_call: int, seconds: float) -> float:
    """Env steps per second of ``step()`` (``n_per_call`` env steps each) over ``seconds``."""
    for _ in range(3):
        step()
    calls, t0 = 0, time.perf_counter()
    while True:
        step()
        calls += 1
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return calls * n_per_call / dt


def bench_single(mode: str, seconds: float) -> float:
    env = ReachEnv(mode=mode)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (4096, 3)).astype(np.float32)
    k = [0]

    def step():
        _, _, te, tr, _ = env.step(acts[k[0] % 4096])
        k[0] += 1
        if te or tr:
            env.reset()

    return _timed(step, 1, seconds)


def bench_vector(mode: str, n: int, seconds: float) -> float:
    env = gym.make_vec(IDS[mode], num_envs=n, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-1, 1, (64, n, 3)).astype(np.float32)
    k = [0]

    def step():
        env.step(acts[k[0] % 64])
        k[0] += 1

    return _timed(step, n, seconds)


def bench_native(mode: str, n: int, seconds: float) -> float:
    cfg = m2acd.envs.make_task_config(mode=mode)
    vec = _native.VecEnv(json.dumps(cfg), n)
    vec.reset(list(range(n)))
    acts = np.random.default_rng(0).uniform(-1, 1, (64, n, 3)).astype(np.float32)
    k = [0]

    def step():
        vec.step(acts[k[0] % 64])
        k[0] += 1

    return _timed(step, n, seconds)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=3.0, help="measuring time per figure")
    p.add_argument("--modes", default="dynamic,kinematic")
    args = p.parse_args()
    print("| mode | env | N | env steps/s | vs native VecEnv binding |")
    print("| --- | --- | --- | --- | --- |")
    for mode in args.modes.split(","):
        single = bench_single(mode, args.seconds)
        print(f"| {mode} | ReachEnv (single) | 1 | {single:,.0f} | |", flush=True)
        for n in (16, 64):
            native = bench_native(mode, n, args.seconds)
            vec = bench_vector(mode, n, args.seconds)
            print(f"| {mode} | _native.VecEnv | {n} | {native:,.0f} | 100 % |", flush=True)
            print(f"| {mode} | ReachVectorEnv (make_vec) | {n} | {vec:,.0f} | {100 * vec / native:.0f} % |", flush=True)


if __name__ == "__main__":
    main()
