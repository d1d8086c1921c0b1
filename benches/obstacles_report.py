"""Figures, CSV and Markdown table of an ``m2acd-compare`` run on the obstacle env (issue 13).

    .venv/bin/python benches/obstacles_report.py [target/compare-obstacles] [--docs docs/agents]

Reads every finished ``<out>/runs/<algo>-tsr-s<seed>/result.json`` and writes
``obstacles_success.png`` / ``obstacles_return.png`` (held-out eval success and return vs env
steps, mean ± std over seeds), ``obstacles_summary.csv`` (one row per run: success at every
evaluation, final return, training wall and ms per env step) and prints the BENCHMARKS table.
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ORDER = ["m2acd", "darc", "td3", "ddpg"]


def load(out: Path, interval: int) -> dict[str, list[dict]]:
    runs: dict[str, list[dict]] = {}
    for f in sorted(out.glob("runs/*-tsr-s*/result.json")):
        algo, _, seed = f.parent.name.split("-")
        res = json.loads(f.read_text())
        evals = {int(round(e["env_steps"] / interval) * interval): e for e in res["evals"]}
        runs.setdefault(algo, []).append(dict(seed=int(seed[1:]), evals=evals, wall=res["train_wall_s"],
                                              steps=res["env_steps"], path=str(f)))
    return runs


def ms(xs):
    return f"{statistics.mean(xs):.2f} ± {statistics.pstdev(xs):.2f}" if len(xs) > 1 else f"{xs[0]:.2f}"


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("out", nargs="?", default="target/compare-obstacles")
    p.add_argument("--docs", default="docs/agents")
    p.add_argument("--interval", type=int, default=5000)
    p.add_argument("--at", type=int, nargs="+", default=[10000, 20000, 30000, 40000])
    a = p.parse_args()
    runs, docs = load(Path(a.out), a.interval), Path(a.docs)
    algos = [x for x in ORDER if x in runs]
    if not algos:
        # `make bench` runs every script here: without the runs (a fresh clone), say so and
        # leave the committed figures as they are.
        print(f"obstacles_report: no finished runs under {a.out}; run the m2acd-compare command "
              "in BENCHMARKS ('The four algorithms on the obstacle env') first")
        return
    for key, name, label in (("success_rate", "obstacles_success.png", "eval success rate (held-out split)"),
                             ("mean_return", "obstacles_return.png", "eval mean return (held-out split)")):
        fig, ax = plt.subplots(figsize=(7, 4.2))
        for algo in algos:
            steps = sorted(set.intersection(*(set(r["evals"]) for r in runs[algo])))
            v = np.array([[r["evals"][s][key] for s in steps] for r in runs[algo]])
            ax.plot(steps, v.mean(0), marker="o", ms=3, label=f"{algo.upper()} ({len(v)} seeds)")
            ax.fill_between(steps, v.mean(0) - v.std(0), v.mean(0) + v.std(0), alpha=0.2)
        ax.set_xlabel("env steps (4 sub-envs)")
        ax.set_ylabel(label)
        ax.set_title("SCR3ReachObstaclesKinematic-v0, TSR, mean ± std over seeds", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(docs / name, dpi=120)
        plt.close(fig)
    allsteps = sorted({s for rs in runs.values() for r in rs for s in r["evals"]})
    with open(docs / "obstacles_summary.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["algo", "seed"] + [f"success_{s}" for s in allsteps]
                   + ["final_mean_return", "train_wall_s", "env_steps", "ms_per_env_step"])
        for algo in algos:
            for r in sorted(runs[algo], key=lambda r: r["seed"]):
                last = r["evals"][max(r["evals"])]
                w.writerow([algo, r["seed"]] + [r["evals"].get(s, {}).get("success_rate", "") for s in allsteps]
                           + [round(last["mean_return"], 3), round(r["wall"], 1), r["steps"],
                              round(1000 * r["wall"] / r["steps"], 2)])
    head = "| Algorithm | seeds | " + " | ".join(f"success at {s // 1000}k" for s in a.at)
    print(head + " | final mean return | train wall s, mean (min–max) | ms per env step |")
    print("|---" * (len(a.at) + 5) + "|")
    for algo in algos:
        rs = sorted(runs[algo], key=lambda r: r["seed"])
        cells = []
        for s in a.at:
            v = [r["evals"][s]["success_rate"] for r in rs if s in r["evals"]]
            cells.append(f"{ms(v)} ({' / '.join(f'{x:.2f}' for x in v)})" if v else "—")
        walls = [r["wall"] for r in rs]
        rets = [r["evals"][max(r["evals"])]["mean_return"] for r in rs]
        print(f"| {algo.upper()} | {len(rs)} | " + " | ".join(cells)
              + f" | {ms(rets)} | {statistics.mean(walls):.0f} ({min(walls):.0f}–{max(walls):.0f})"
              + f" | {statistics.mean(1000 * r['wall'] / r['steps'] for r in rs):.2f} |")
    for algo in algos:
        for r in sorted(runs[algo], key=lambda r: r["seed"]):
            print(f"{algo} s{r['seed']}: " + " ".join(f"{r['evals'][s]['success_rate']:.2f}" for s in sorted(r["evals"]))
                  + f"  {r['path']}")


if __name__ == "__main__":
    main()
