"""Cost of the ROS 2 recording: `m2acd plan` (the README example) without and with `--mcap`.

For each binary given (default: the release build, `cargo build --release --bin m2acd`), runs
the plain command and the one with `--mcap FILE`, all commands interleaved in rotating order so
that the machine's load affects each alike, and prints the medians of the spawn-to-exit wall
time and of the child's CPU time (user + sys, from `wait4`) and the recording's overhead
relative to the plain run of the same binary. Usage (BENCHMARKS.md, issue 16):

    python benches/bench_mcap_overhead.py [--runs 50] [BINARY ...]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
START = ["0.544768059", "0.022876087", "0.47057345"]
TARGET = ["0.646975827", "0.026603052", "0.04075532"]


def _run(cmd: list[str]) -> tuple[float, float]:
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    if status != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({status})")
    return wall, usage.ru_utime + usage.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("binaries", nargs="*")
    args = ap.parse_args()
    if not args.binaries:
        subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "m2acd"], cwd=ROOT, check=True)
        args.binaries = [str(Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / "m2acd")]
    wall: dict[str, list[float]] = {}
    cpu: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        cfgs = []
        for k, b in enumerate(args.binaries):
            base = [b, "plan", "--start", *START, "--target", *TARGET, "--out", f"{tmp}/o"]
            cfgs.append((f"{k}:{b} plain", base))
            cfgs.append((f"{k}:{b} --mcap", [*base, "--mcap", f"{tmp}/p.mcap"]))
        for _, c in cfgs:
            _run(c)  # warm the page cache
        for r in range(args.runs):
            k = r % len(cfgs)
            for name, c in cfgs[k:] + cfgs[:k]:
                w, u = _run(c)
                wall.setdefault(name, []).append(w)
                cpu.setdefault(name, []).append(u)
    med = statistics.median
    print(f"{args.runs} interleaved rounds; load average {os.getloadavg()[0]:.2f}")
    print(f"{'command':<60}{'wall med ms':>12}{'cpu med ms':>12}")
    for name in wall:
        print(f"{name:<60}{med(wall[name]) * 1e3:>12.2f}{med(cpu[name]) * 1e3:>12.2f}")
    for k, b in enumerate(args.binaries):
        p, m = f"{k}:{b} plain", f"{k}:{b} --mcap"
        dw = med(wall[m]) / med(wall[p]) - 1
        dc = med(cpu[m]) / med(cpu[p]) - 1
        print(f"{b}: recording overhead, wall median {dw:+.1%}, cpu median {dc:+.1%}")


if __name__ == "__main__":
    main()
