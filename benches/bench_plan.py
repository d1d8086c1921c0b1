"""Wall-clock of the whole `m2acd plan` process on the paper's Fig. 10 task (goal: <= 50 ms).

Runs the release binary (built with `cargo build --release --bin m2acd` if missing) N times and
prints a table: process wall time (start to exit, as a user sees it) and the pipeline's own
`planning_time_s` (policy load to trajectory, from `--json`). With `--mcap`, every run is
repeated with `--mcap FILE` (the ROS 2 recording, interleaved with the plain runs so that the
machine's load affects both alike) and the recording's overhead is printed as the difference of
the medians relative to the plain run. Usage:

    python benches/bench_plan.py [--runs 50] [--mcap]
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
    ap.add_argument("--mcap", action="store_true", help="also time runs with --mcap (ROS 2 recording)")
    ap.add_argument("--mcap-profile", default="ros2", choices=["ros2", "json"])
    args = ap.parse_args()
    target_dir = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    binary = target_dir / "release" / "m2acd"
    subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "m2acd"], cwd=ROOT, check=True)
    wall, internal, wall_mcap, mcap_bytes = [], [], [], 0
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [str(binary), "plan", "--start", *START, "--target", *TARGET, "--out", tmp, "--json"]
        mcap = Path(tmp) / "plan.mcap"
        cmd_mcap = [*cmd, "--mcap", str(mcap), "--mcap-profile", args.mcap_profile]
        subprocess.run(cmd, check=True, capture_output=True)  # warm the page cache
        for _ in range(args.runs):
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, check=True, capture_output=True, text=True)
            wall.append(time.perf_counter() - t0)
            internal.append(json.loads(proc.stdout)["planning_time_s"])
            if args.mcap:
                t0 = time.perf_counter()
                subprocess.run(cmd_mcap, check=True, capture_output=True)
                wall_mcap.append(time.perf_counter() - t0)
                mcap_bytes = mcap.stat().st_size
    q = lambda xs, p: sorted(xs)[min(len(xs) - 1, int(p * len(xs)))]  # noqa: E731
    print(f"m2acd plan, paper Fig. 10 task, {args.runs} runs (release build)")
    print(f"{'measure':<40}{'median ms':>12}{'p95 ms':>10}{'min ms':>10}")
    rows = [("process wall (spawn to exit)", wall), ("pipeline planning_time_s", internal)]
    if args.mcap:
        rows.append((f"process wall with --mcap ({args.mcap_profile})", wall_mcap))
    for name, xs in rows:
        print(f"{name:<40}{statistics.median(xs) * 1e3:>12.1f}{q(xs, 0.95) * 1e3:>10.1f}{min(xs) * 1e3:>10.1f}")
    if args.mcap:
        d_med = statistics.median(wall_mcap) - statistics.median(wall)
        d_min = min(wall_mcap) - min(wall)
        print(
            f"recording overhead: median {d_med * 1e3:+.1f} ms ({d_med / statistics.median(wall):+.1%} of the plain"
            f" run), min {d_min * 1e3:+.1f} ms ({d_min / min(wall):+.1%}); file {mcap_bytes / 1024:.0f} KiB"
        )


if __name__ == "__main__":
    main()
