"""The equal tuning budget as one Markdown table: every algorithm's ``m2acd-sweep`` grid beside its
shared-default runs.

Reads ``<sweeps>/<algo>-s<seed>/`` (``m2acd-sweep --backend local`` folders: ``sweep.json`` and
``runs/trial-NNN/result.json``) and, for the default configuration, ``<defaults>/<algo>-tsr-s<seed>/``
(``benches/bench_ablations.py`` runs of the same env, steps and seed). Evaluations are read at the
sweep's interval: a default run evaluated every 500 steps contributes its evaluations at the
first env step ≥ 1,000, 2,000, … — the same training states a 1,000-interval run evaluates
(evaluation draws no training randomness).

    .venv/bin/python benches/tuning_table.py --sweeps target/tune --defaults \
        target/bench_ablations/default/tsr/runs [--algos m2acd td3 darc ddpg] [--seeds 0 1 2]

Per (algorithm, configuration; the knobs are the sweep's space): env steps to the first ≥ 95 %
evaluation per seed, success at the last evaluation per seed, and the mean of all evaluations (area
under the curve), with medians over the seeds found. The row marked ``best`` has the highest median
final success (ties: the median mean of evaluations); the default row counts only seeds that also
have a sweep, so every row of an algorithm has the same seeds.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path


def at_interval(evals: list[dict], interval: int) -> list[dict]:
    """The evaluations a run evaluated every ``interval`` env steps would make."""
    out, k = [], 1
    for e in evals:
        if e["env_steps"] >= k * interval:
            out.append(e)
            k = e["env_steps"] // interval + 1
    return out


def row_stats(curves: dict[int, list[dict]]) -> dict:
    s95, fin, auc = {}, {}, {}
    for seed, ev in curves.items():
        s95[seed] = next((e["env_steps"] for e in ev if e["success_rate"] >= 0.95), None)
        fin[seed] = ev[-1]["success_rate"]
        auc[seed] = statistics.mean(e["success_rate"] for e in ev)
    return {"s95": s95, "final": fin, "auc": auc}


def _med95(xs):
    m = statistics.median([x if x is not None else float("inf") for x in xs])
    return "never" if m == float("inf") else f"{m:.0f}"


DEFAULT = "default"


def collect(sweeps: Path, defaults: Path, algo: str, seeds: list[int]) -> tuple[list[str], dict]:
    """(the sweep's knobs, configuration → seed → evaluations); the default configuration's key
    is :data:`DEFAULT`, a trial's the tuple of its values in knob order."""
    knobs: list[str] = []
    rows: dict = {}
    for seed in seeds:
        sw = sweeps / f"{algo}-s{seed}"
        if not (sw / "sweep.json").is_file():
            continue
        spec = json.loads((sw / "sweep.json").read_text())
        knobs = list(spec["space"])
        for t in spec["trials"]:
            res = sw / "runs" / t["name"] / "result.json"
            if res.is_file():
                key = tuple(t["values"][k] for k in knobs)
                rows.setdefault(key, {})[seed] = json.loads(res.read_text())["evals"]
        d = defaults / f"{algo}-tsr-s{seed}" / "result.json"
        if d.is_file():
            rows.setdefault(DEFAULT, {})[seed] = at_interval(json.loads(d.read_text())["evals"], spec["eval_interval"])
    return knobs, rows


def best_of(stats: dict):
    """The configuration with the highest median final success (ties: median mean of evaluations)."""
    return max(stats, key=lambda k: (statistics.median(stats[k]["final"].values()),
                                     statistics.median(stats[k]["auc"].values())))


def table(sweeps: Path, defaults: Path, algos: list[str], seeds: list[int]) -> list[str]:
    lines: list[str] = []
    for algo in algos:
        knobs, rows = collect(sweeps, defaults, algo, seeds)
        stats = {k: row_stats(v) for k, v in rows.items()}
        if not stats:
            continue
        if not lines:
            lines = ["| Algorithm | " + " | ".join(knobs) + " | Seeds | Steps to 95 % per seed (median) "
                     "| Final per seed (median) | Mean of evals (median) |",
                     "|---|" + "---|" * (len(knobs) + 4)]
        best = best_of(stats)
        for k in sorted(stats, key=lambda k: (k != DEFAULT, str(k))):
            st = stats[k]
            seeds_found = sorted(st["final"])
            vals = ["(shared defaults)"] * len(knobs) if k == DEFAULT else [f"{v:g}" for v in k]
            s95 = " / ".join("—" if st["s95"][s] is None else str(st["s95"][s]) for s in seeds_found)
            fin = " / ".join(f"{st['final'][s]:.2f}" for s in seeds_found)
            mark = " **best**" if k == best else ""
            lines.append(f"| {algo}{mark} | {' | '.join(vals)} | {' '.join(map(str, seeds_found))} "
                         f"| {s95} ({_med95(st['s95'].values())}) "
                         f"| {fin} ({statistics.median(st['final'].values()):.2f}) "
                         f"| {statistics.median(st['auc'].values()):.3f} |")
    return lines


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--sweeps", default="target/tune")
    p.add_argument("--defaults", default="target/bench_ablations/default/tsr/runs")
    p.add_argument("--algos", nargs="+", default=["m2acd", "td3", "darc", "ddpg"])
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    a = p.parse_args()
    print("\n".join(table(Path(a.sweeps), Path(a.defaults), a.algos, a.seeds)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
