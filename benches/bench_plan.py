"""Wall-clock of the whole `m2acd plan` process on the paper's Fig. 10 task (goal: <= 50 ms).

Runs the release binary (built with `cargo build --release --bin m2acd` if missing) N times and
prints a table: process wall time (start to exit, as a user sees it) and the pipeline's own
`planning_time_s` (policy load to trajectory, from `--json`). Usage:

    python benches/bench_plan.py [--runs 50]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
START = ["0.544768059", "0.022876087", "0.47057345"]
TARGET = ["0.646975827", "0.026603052", "0.04075532"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50)
    args = ap.parse_args()
    target_dir = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    binary = target_dir / "release" / "m2acd"
    subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "m2acd"], cwd=ROOT, check=True)
    wall, internal = [], []
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [str(binary), "plan", "--start", *START, "--target", *TARGET, "--out", tmp, "--json"]
        subprocess.run(cmd, check=True, capture_output=True)  # warm the page cache
        for _ in range(args.runs):
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, check=True, capture_output=True, text=True)
            wall.append(time.perf_counter() - t0)
            internal.append(json.loads(proc.stdout)["planning_time_s"])
    q = lambda xs, p: sorted(xs)[min(len(xs) - 1, int(p * len(xs)))]  # noqa: E731
    print(f"m2acd plan, paper Fig. 10 task, {args.runs} runs (release build)")
    print(f"{'measure':<34}{'median ms':>12}{'p95 ms':>10}{'min ms':>10}")
    for name, xs in [("process wall (spawn to exit)", wall), ("pipeline planning_time_s", internal)]:
        print(f"{name:<34}{statistics.median(xs) * 1e3:>12.1f}{q(xs, 0.95) * 1e3:>10.1f}{min(xs) * 1e3:>10.1f}")


if __name__ == "__main__":
    main()
