"""Reward ablations and presets: which part of the result is the reward, which the algorithm.

Every (algorithm, reward variant, seed) is trained with ``m2acd.compare.run_one`` (the same
training and held-out evaluation as ``m2acd-compare`` and ``benches/bench_agents.py``) and
reported as medians: env steps to the first ≥ 95 % evaluation, final success, training
wall-clock, training time per episode (the paper's Table 4 column) and "mutation" (a drop of
more than 10 points after first reaching 100 %; ``n/a`` when no evaluation reached 100 %).

Reward variants (``--rewards``):

* ``tsr`` — the two-stage potential (``crates/sim/src/reward.rs``), the default;
* ``approach_only`` — the same potential with ρ ≡ 0 (one stage, 1 per 2 cm of progress);
* ``close_only`` — ρ ≡ 1 (one stage, 1 per 5 mm of progress);
* ``dense`` — ``−d / 1 m`` as in the paper's "without TSR" ablation (0.02 per full step);
* ``dense_scaled`` — ``−d / 0.02 m``: the dense reward with TSR's per-step change (±1 per full
  step), so that "TSR vs dense" does not compare reward scales;
* ``sparse`` — 0 on success, −1 otherwise.

``--preset default`` (tuned defaults, shared by all four algorithms, ε-greedy included) or
``--preset paper`` (Table 1 for all four).

    .venv/bin/python benches/bench_ablations.py [--algos m2acd td3] [--rewards tsr dense ...]
        [--seeds 0 1] [--steps 5000] [--preset default] [--env-id m2acd/SCR3ReachKinematic-v0]
        [--jobs 2] [--out target/bench_ablations]

Writes ``<out>/<preset>/<reward>/runs/...`` and ``<out>/<preset>/ablations.json`` and prints a
Markdown table (copied into BENCHMARKS.md). Finished runs are reused.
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

#: variant → (the env's ``reward`` kind, extra reward coefficients)
VARIANTS: dict[str, tuple[str, dict]] = {
    "tsr": ("tsr", {}),
    "approach_only": ("approach_only", {}),
    "close_only": ("close_only", {}),
    "dense": ("dense", {}),
    "dense_scaled": ("dense", {"dense_scale_m": 0.02}),
    "sparse": ("sparse", {}),
}


def _job(job: dict) -> dict:
    from m2acd.compare import run_one

    r = run_one(job)
    r["variant"] = job["variant"]
    return r


def _fmt(x, spec=".3f"):
    return "—" if x is None else format(x, spec)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--algos", nargs="+", default=["m2acd", "td3", "darc", "ddpg"])
    p.add_argument("--rewards", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    p.add_argument("--steps", type=int, default=5000)
    p.add_argument("--num-envs", type=int, default=4)
    p.add_argument("--eval-interval", type=int, default=500)
    p.add_argument("--eval-episodes", type=int, default=200)
    p.add_argument("--preset", default="default", choices=["default", "paper"])
    p.add_argument("--env-id", default="m2acd/SCR3Reach-v0")
    p.add_argument("--env-kwargs", type=json.loads, default={})
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--out", default="target/bench_ablations")
    a = p.parse_args()
    out = Path(a.out) / a.preset
    jobs = []
    for v in a.rewards:
        kind, extra = VARIANTS[v]
        for al in a.algos:
            for s in a.seeds:
                jobs.append(dict(algo=al, reward=kind, variant=v, seed=s, steps=a.steps, num_envs=a.num_envs,
                                 env_id=a.env_id, env_kwargs={**a.env_kwargs, **extra}, preset=a.preset,
                                 eval_interval=a.eval_interval, eval_episodes=a.eval_episodes, out=str(out / v)))
    t0 = time.perf_counter()
    results = []
    import multiprocessing as mp

    with ProcessPoolExecutor(a.jobs, mp_context=mp.get_context("spawn")) as pool:
        for r in pool.map(_job, jobs):
            print(f"{r['algo']:>6} {r['variant']:>13} seed {r['seed']}: 95% at {r['steps_to_95']}, final "
                  f"{r['final_success']:.3f}, train {r['train_wall_s']:.1f} s, "
                  f"{r['time_per_episode_s']:.3f} s/episode", flush=True)
            results.append(r)
    out.mkdir(parents=True, exist_ok=True)
    (out / "ablations.json").write_text(json.dumps(results, indent=1))
    print(f"\n{len(jobs)} runs in {time.perf_counter() - t0:.0f} s with {a.jobs} parallel jobs; preset {a.preset}, "
          f"env {a.env_id} {json.dumps(a.env_kwargs)}, {a.steps} env steps, eval {a.eval_episodes} episodes every "
          f"{a.eval_interval}\n")
    print("| Algorithm | Reward | Seeds | Env steps to 95 % (median; never) | Final success (median, min) "
          "| Train wall s (median) | s per training episode (median) | Reached 100 % / mutation (runs) |")
    print("|---|---|---|---|---|---|---|---|")
    groups: dict = {}
    for r in results:
        groups.setdefault((r["algo"], r["variant"]), []).append(r)
    for (al, v), rs in groups.items():
        s95 = [r["steps_to_95"] if r["steps_to_95"] is not None else float("inf") for r in rs]
        never = sum(x == float("inf") for x in s95)
        med95 = statistics.median(s95)  # a run that never got there counts as +inf
        med95 = "never" if med95 == float("inf") else f"{med95:.0f}"
        fin = [r["final_success"] for r in rs]
        reached = sum(r["mutation"] is not None for r in rs)
        muts = sum(1 for r in rs if r["mutation"])
        print(f"| {al} | {v} | {len(rs)} | {med95}; {never} never | {statistics.median(fin):.3f}, {min(fin):.3f} "
              f"| {statistics.median(r['train_wall_s'] for r in rs):.1f} "
              f"| {_fmt(statistics.median(r['time_per_episode_s'] for r in rs))} | {reached} / {muts} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
