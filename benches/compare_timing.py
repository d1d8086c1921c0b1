"""Time-optimal timing of joint paths: ``m2acd_planner::timing`` (copp TOPP-RA) against
``toppra`` on the same paths, limits and grids (issue 12).

    .venv/bin/python benches/compare_timing.py [--grid 1000] [--tolerance RAD] [--refine-rounds 1]
                                               [--repeats 20] [--toppra-repeats 5]

Paths (Panda, 7 joints, numpy ``default_rng``): 20 random paths of 5-15 waypoints drawn
uniformly within the URDF joint limits (seeds 0-19), and 5 RRT-like paths (seeds 100-104):
random walks of 20-40 steps of 0.25 rad in random directions, clipped to the limits. Limits:
the URDF velocity limits and the datasheet accelerations (``PANDA_MAX_ACCELERATION_RAD_S2``).

Ours: the ``timing_paths`` example (release build, run by this script through cargo) times
every path and returns its knots (the natural cubic spline over the cumulative chord length)
and its TOPP-RA grid. toppra gets exactly that path, ``SplineInterpolator(knots_s, knots_rad,
bc_type="natural")``, the same grid, ``JointVelocityConstraint`` and
``JointAccelerationConstraint``, and ``ParametrizeConstAccel`` (the same constant-``s̈``
integration as ours). Two toppra columns:

- *interp*: toppra's default "interpolation" discretisation of the acceleration constraint
  (imposed at both ends of every grid interval), which is what copp's TOPP-RA does: the
  like-for-like comparison.
- *colloc*: "collocation" (imposed at the grid points only), a little faster and a little
  further over the limits between grid points.

Neither toppra variant checks the limits between grid points; ours does and pays for it (the
``limit_stretch``, and the refinement round with ``--refine-rounds 1``), so ours is expected up
to a few 0.1 % slower than *interp* (a few 0.01 % with one round).

Speed: median wall time of ``--repeats`` calls of ``time_optimal`` (waypoints to samples every
16 ms, everything included) against the median of ``--toppra-repeats`` runs of toppra's
``SplineInterpolator`` + constraints + ``TOPPRA`` + ``compute_parameterization`` (interp),
i.e. toppra's solve without its output trajectory or sampling, which favours toppra. Both
single-threaded, in the same run; median wall time and mean thread CPU time
(``time.thread_time`` against ``/proc/thread-self/schedstat``), the latter less disturbed by
other load on a shared box.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

try:
    import toppra as ta
    import toppra.algorithm as talgo
    import toppra.constraint as tconstraint
except ImportError:  # pragma: no cover - reported, not fatal
    ta = None

ROOT = Path(__file__).resolve().parent.parent
V_MAX = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
A_MAX = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
PERIOD_S = 0.016


def random_path(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 16))
    return rng.uniform(LOWER, UPPER, size=(n, 7))


def rrt_like_path(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(20, 41))
    q = [rng.uniform(LOWER, UPPER)]
    for _ in range(n - 1):
        d = rng.normal(size=7)
        q.append(np.clip(q[-1] + 0.25 * d / np.linalg.norm(d), LOWER, UPPER))
    return np.array(q)


def run_ours(paths: list[np.ndarray], grid: int, tolerance: float | None, refine: int, repeats: int) -> list[dict]:
    request = {
        "refine_rounds": refine,
        "max_velocity_rad_s": V_MAX.tolist(),
        "max_acceleration_rad_s2": A_MAX.tolist(),
        "grid_intervals": grid,
        "polyline_tolerance_rad": tolerance,
        "repeats": repeats,
        "paths": [p.tolist() for p in paths],
    }
    cmd = ["cargo", "run", "--quiet", "--release", "-p", "m2acd-planner", "--example", "timing_paths"]
    out = subprocess.run(cmd, input=json.dumps(request), capture_output=True, text=True, cwd=ROOT, check=True)
    return json.loads(out.stdout)["results"]


def toppra_algorithm(knots_s, knots_rad, grid_s, scheme):
    path = ta.SplineInterpolator(knots_s, knots_rad, bc_type="natural")
    vel = tconstraint.JointVelocityConstraint(np.stack([-V_MAX, V_MAX], axis=1))
    acc = tconstraint.JointAccelerationConstraint(np.stack([-A_MAX, A_MAX], axis=1), discretization_scheme=scheme)
    return talgo.TOPPRA([vel, acc], path, gridpoints=grid_s, parametrizer="ParametrizeConstAccel")


def time_toppra(result: dict, scheme, repeats: int) -> tuple[float | None, float, float]:
    """toppra's duration (``compute_trajectory``) and the median time of building the path,
    constraints and algorithm and solving (``compute_parameterization``): its sampling is left
    out of the time, which favours toppra (``ParametrizeConstAccel`` samples in Python)."""
    knots_s = np.array(result["knots_s"])
    knots_rad = np.array(result["knots_rad"])
    grid_s = np.array(result["grid_s"])
    traj = toppra_algorithm(knots_s, knots_rad, grid_s, scheme).compute_trajectory(0.0, 0.0)
    duration = None if traj is None else traj.duration
    times = []
    c0 = time.thread_time()
    for _ in range(repeats):
        t0 = time.perf_counter()
        toppra_algorithm(knots_s, knots_rad, grid_s, scheme).compute_parameterization(0.0, 0.0)
        times.append(time.perf_counter() - t0)
    if not times:
        return duration, float("nan"), float("nan")
    return duration, statistics.median(times), (time.thread_time() - c0) / repeats


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=1000, help="TimingOptions::grid_intervals")
    ap.add_argument("--tolerance", type=float, default=None, help="TimingOptions::polyline_tolerance_rad")
    ap.add_argument("--refine-rounds", type=int, default=0, help="TimingOptions::refine_rounds (default 0, as the library)")
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--toppra-repeats", type=int, default=5)
    args = ap.parse_args()
    if ta is None:
        print("toppra is not installed (pip install -r benches/requirements.txt); nothing compared")
        return 0
    ta.setup_logging("WARNING")
    names = [f"random {s}" for s in range(20)] + [f"rrt-like {s}" for s in range(100, 105)]
    paths = [random_path(s) for s in range(20)] + [rrt_like_path(s) for s in range(100, 105)]
    ours = run_ours(paths, args.grid, args.tolerance, args.refine_rounds, args.repeats)
    colloc = tconstraint.DiscretizationType.Collocation
    interp = tconstraint.DiscretizationType.Interpolation
    print(f"toppra {importlib.metadata.version('toppra')}, numpy {np.__version__}; grid_intervals {args.grid}, "
          f"polyline tolerance {args.tolerance}, refine rounds {args.refine_rounds}; ours median of {args.repeats}, toppra of {args.toppra_repeats}")
    head = (f"{'path':<12} {'wp':>3} {'knots':>5} {'grid':>5} {'ours s':>8} {'colloc s':>8} {'d colloc':>9} "
            f"{'interp s':>8} {'d interp':>9} {'stretch':>8} {'dev rad':>7} {'ours ms':>8} {'toppra ms':>9} {'speed-up':>8} {'cpu ms':>7} {'toppra':>7} {'cpu x':>6}")
    print(head)
    rel_c, rel_i, speedups, speedups_cpu = [], [], [], []
    for name, p, r in zip(names, paths, ours):
        if "error" in r:
            print(f"{name:<12} ours failed: {r['error']}")
            continue
        d_i, t_i, c_i = time_toppra(r, interp, args.toppra_repeats)
        d_c, _, _ = time_toppra(r, colloc, 0)
        ours_d = r["duration_s"]
        rc = (ours_d - d_c) / d_c if d_c else float("nan")
        ri = (ours_d - d_i) / d_i if d_i else float("nan")
        sp = t_i / r["time_median_s"]
        sp_cpu = c_i / r["cpu_mean_s"] if r.get("cpu_mean_s") else float("nan")
        speedups_cpu.append(sp_cpu)
        rel_c.append(rc)
        rel_i.append(ri)
        speedups.append(sp)
        print(f"{name:<12} {len(p):>3} {len(r['knots_s']):>5} {len(r['grid_s']) - 1:>5} {ours_d:>8.4f} {d_c:>8.4f} "
              f"{100 * rc:>+8.3f}% {d_i:>8.4f} {100 * ri:>+8.3f}% {r['limit_stretch']:>8.5f} "
              f"{r['max_deviation_from_polyline_rad']:>7.3f} {1e3 * r['time_median_s']:>8.3f} {1e3 * t_i:>9.2f} {sp:>7.1f}x "
              f"{1e3 * (r.get('cpu_mean_s') or float('nan')):>7.3f} {1e3 * c_i:>7.2f} {sp_cpu:>5.1f}x")
    print(f"duration ours vs toppra colloc: mean {100 * np.mean(rel_c):+.3f}%, max |.| {100 * np.max(np.abs(rel_c)):.3f}%")
    print(f"duration ours vs toppra interp: mean {100 * np.mean(rel_i):+.3f}%, max |.| {100 * np.max(np.abs(rel_i)):.3f}%")
    print(f"speed-up, wall (toppra interp solve / ours): median {np.median(speedups):.1f}x, min {np.min(speedups):.1f}x")
    print(f"speed-up, thread CPU: median {np.nanmedian(speedups_cpu):.1f}x, min {np.nanmin(speedups_cpu):.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
