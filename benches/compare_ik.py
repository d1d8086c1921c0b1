"""Side-by-side IK comparison with roboticstoolbox-python's C++ Levenberg-Marquardt (`ik_LM`).

Runs `cargo run --release --example ik_table -- --poses-out FILE` (our table, and the 10,000
random reachable Panda poses it solves), then solves the same poses with `ik_LM` from the same
fixed seed configuration, on the same chain (our `crates/kinematics/robots/panda.urdf`, base
`panda_link0`, tip `panda_link8`), at the same tolerance (1e-6; `ik_LM` uses it on the norm
of its weighted 6-D error), with its own random restarts (`slimit`). Prints success %, median
and p95 µs per solve and the max position / rotation error measured with our own formulas.

Usage: .venv/bin/python benches/compare_ik.py [--poses FILE] [--n N]
Needs roboticstoolbox-python (benches/requirements.txt, installed by `make bench`).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
PANDA_READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def quat_to_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotation_angle(r: np.ndarray) -> float:
    c = (np.trace(r) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=Path, help="CSV written by ik_table --poses-out")
    ap.add_argument("--n", type=int, default=10_000, help="number of poses to solve")
    ap.add_argument("--tol", type=float, default=1e-6)
    args = ap.parse_args()

    try:
        import roboticstoolbox as rtb
    except ImportError:
        print("roboticstoolbox-python is not installed: pip install -r benches/requirements.txt", file=sys.stderr)
        return 2

    poses = args.poses
    if poses is None:
        poses = Path(tempfile.mkdtemp()) / "panda_poses.csv"
        print("== cargo run --release --example ik_table", flush=True)
        subprocess.run(
            ["cargo", "run", "--release", "--quiet", "--example", "ik_table", "--", "--poses-out", str(poses)],
            cwd=ROOT,
            check=True,
        )
    data = np.loadtxt(poses, delimiter=",", skiprows=1)[: args.n]

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        robot = rtb.Robot.URDF(str(ROOT / "crates/kinematics/robots/panda.urdf"))
    end = "panda_link8"
    times_us, ok, maxp, maxr = [], 0, 0.0, 0.0
    for row in data:
        q_true, p, quat = row[:7], row[7:10], row[10:14]
        tep = np.eye(4)
        tep[:3, :3] = quat_to_matrix(*quat)
        tep[:3, 3] = p
        t0 = time.perf_counter()
        sol = robot.ik_LM(tep, end=end, q0=PANDA_READY, tol=args.tol, ilimit=30, slimit=100, joint_limits=True)
        times_us.append((time.perf_counter() - t0) * 1e6)
        q, success = sol.q, sol.success
        if success:
            t = robot.fkine(q, end=end).A
            pe = float(np.linalg.norm(t[:3, 3] - p))
            re = rotation_angle(tep[:3, :3] @ t[:3, :3].T)
            maxp, maxr = max(maxp, pe), max(maxr, re)
            ok += 1
        _ = q_true
    times = np.array(times_us)
    n = len(data)
    print(f"\nroboticstoolbox-python {rtb.__version__} ik_LM (C++), Panda, {n} poses, tol {args.tol:g}, fixed seed, slimit 100:")
    print("| robot / solver / tolerance | success | median µs | p95 µs | max pos. err. (m) | max rot. err. (rad) |")
    print("|---|---|---|---|---|---|")
    print(
        f"| Panda / rtb ik_LM / {args.tol:.0e} | {100.0 * ok / n:.2f} % | {np.median(times):.1f} | "
        f"{np.percentile(times, 95):.1f} | {maxp:.1e} | {maxr:.1e} |"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
