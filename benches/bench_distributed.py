"""Ray Tune backend benchmarks (issue 15): compare wall time vs the local pool; ASHA vs no early stop.

1. ``m2acd-compare`` of 4 short runs (TD3 and M2ACD × seeds 0, 1, TSR, Kinematic env), once with
   ``--backend local --jobs 2`` and once with ``--backend ray`` (a local Ray started by the
   command itself, so its start-up is included); wall time of each whole command, and whether
   the curves are identical.
2. ``m2acd-sweep`` of 16 trials of TD3 over the issue's space (``critic_lr`` log-uniform,
   ``batch_size`` choice, ``gamma`` uniform, ``hidden`` randint) with ``--scheduler asha`` and
   with ``--scheduler none`` (the same 16 sampled trials, run to the end); wall time, env steps
   trained, and the best trial of each.

Usage: ``.venv/bin/python benches/bench_distributed.py [--out target/bench_distributed] [--skip-compare]
[--skip-sweep]``. Prints a JSON summary and writes it to ``OUT/summary.json``.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

KINEMATIC = "m2acd/SCR3ReachKinematic-v0"
SPACE = {"critic_lr": {"loguniform": [1e-4, 1e-2]}, "batch_size": {"choice": [64, 128, 256]},
         "gamma": {"uniform": [0.9, 0.99]}, "hidden": {"randint": [64, 257]}}


def _bin(name: str) -> str:
    return str(Path(sys.executable).with_name(name))


def _timed(cmd: list[str], log: Path) -> float:
    t0 = time.perf_counter()
    with open(log, "w") as f:
        rc = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT).returncode
    dt = time.perf_counter() - t0
    if rc != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({rc}); see {log}")
    return dt


def _load() -> str:
    return open("/proc/loadavg").read().split()[0] if os.path.exists("/proc/loadavg") else "?"


def bench_compare(out: Path, steps: int) -> dict:
    res = {}
    for backend in ("local", "ray"):
        d = out / f"compare-{backend}"
        shutil.rmtree(d, ignore_errors=True)
        cmd = [_bin("m2acd-compare"), "--algos", "td3", "m2acd", "--dense-for", "--seeds", "0", "1", "--steps",
               str(steps), "--num-envs", "4", "--eval-interval", "500", "--eval-episodes", "100", "--env-id", KINEMATIC,
               "--backend", backend, "--out", str(d)] + (["--jobs", "2"] if backend == "local" else [])
        load0 = _load()
        res[backend] = {"wall_s": round(_timed(cmd, out / f"compare-{backend}.log"), 1), "load_before": load0,
                        "load_after": _load(), "command": " ".join(cmd[1:])}
    curves = {}
    for backend in ("local", "ray"):
        with open(out / f"compare-{backend}" / "curves.csv") as f:
            curves[backend] = [{k: v for k, v in r.items() if k != "train_wall_s"} for r in csv.DictReader(f)]
    res["curves_identical"] = curves["local"] == curves["ray"]
    res["ray_over_local"] = round(res["ray"]["wall_s"] / res["local"]["wall_s"], 3)
    return res


def bench_sweep(out: Path, steps: int, budget: int) -> dict:
    space = out / "space.json"
    space.write_text(json.dumps(SPACE))
    res = {}
    for sched in ("asha", "none"):
        d = out / f"sweep-{sched}"
        shutil.rmtree(d, ignore_errors=True)
        cmd = [_bin("m2acd-sweep"), "--algo", "td3", "--space", str(space), "--budget", str(budget), "--steps",
               str(steps), "--scheduler", sched, "--env-id", KINEMATIC, "--env-kwargs",
               json.dumps({"max_target_distance_m": 0.1}), "--eval-interval", "500", "--eval-episodes", "100",
               "--checkpoint-interval", "1000", "--no-tensorboard", "--out", str(d)]
        load0 = _load()
        wall = _timed(cmd, out / f"sweep-{sched}.log")
        with open(d / "trials.csv") as f:
            rows = list(csv.DictReader(f))
        best = json.loads((d / "best.json").read_text())
        res[sched] = {"wall_s": round(wall, 1), "load_before": load0, "load_after": _load(),
                      "env_steps_trained": sum(int(r["env_steps"]) for r in rows),
                      "stopped": sum(r["status"] == "stopped" for r in rows),
                      "best": best["source"], "command": " ".join(cmd[1:]),
                      "final_success": {r["trial"]: r["eval_success"] for r in rows if r["status"] == "finished"}}
    res["asha_over_none"] = round(res["asha"]["wall_s"] / res["none"]["wall_s"], 3)
    return res


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default="target/bench_distributed")
    p.add_argument("--compare-steps", type=int, default=2000)
    p.add_argument("--sweep-steps", type=int, default=2000)
    p.add_argument("--budget", type=int, default=16)
    p.add_argument("--skip-compare", action="store_true")
    p.add_argument("--skip-sweep", action="store_true")
    args = p.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary: dict = {"started": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()), "cpus": os.cpu_count()}
    if not args.skip_compare:
        summary["compare"] = bench_compare(out, args.compare_steps)
        print(json.dumps(summary["compare"], indent=1), flush=True)
    if not args.skip_sweep:
        summary["sweep"] = bench_sweep(out, args.sweep_steps, args.budget)
        print(json.dumps(summary["sweep"], indent=1), flush=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
