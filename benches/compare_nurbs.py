"""Side-by-side timing of the NURBS crate's benchmarks against scipy and geomdl (issue 3).

Runs scipy's ``make_interp_spline`` / ``make_lsq_spline`` and geomdl's ``fitting`` on the same
data as ``benches/nurbs.rs`` (a 3-turn helix of radius 0.1 m with a deterministic 1 mm wobble),
and prints them next to the Rust criterion medians if ``cargo bench --bench nurbs`` has left
``<target>/criterion/.../new/estimates.json`` behind (target = $CARGO_TARGET_DIR or ./target).

    .venv/bin/python benches/compare_nurbs.py

Timings are the median of repeated runs (wall clock, one thread); geomdl is pure Python, so it
is only run where it finishes in reasonable time (n <= 100 for interpolation; 200 points and 20
control points for approximation): its dense pure-Python solves are O(n^3).
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

try:
    import scipy
    from scipy.interpolate import make_interp_spline, make_lsq_spline
except ImportError:  # pragma: no cover - reported, not fatal
    scipy = None
try:
    from geomdl import fitting as geomdl_fitting
except ImportError:  # pragma: no cover
    geomdl_fitting = None


def points(n: int) -> np.ndarray:
    """Same formula as ``points(n)`` in benches/nurbs.rs, metres in the ``base`` frame."""
    t = np.arange(n) / (n - 1) * 3.0 * 2.0 * np.pi
    w = 0.001 * np.sin(37.0 * t)
    return np.stack([(0.1 + w) * np.cos(t), (0.1 + w) * np.sin(t), 0.05 * t / (2.0 * np.pi) + w], axis=1)


def chord_params(p: np.ndarray) -> np.ndarray:
    """Chord-length parameters (NURBS Book Eq. 9.5, the paper's Eq. 24)."""
    d = np.linalg.norm(np.diff(p, axis=0), axis=1)
    u = np.concatenate([[0.0], np.cumsum(d)])
    return u / u[-1]


def averaged_knots(v: np.ndarray, p: int) -> np.ndarray:
    """Clamped averaged knots (NURBS Book Eq. 9.8) of parameters ``v``."""
    n = len(v) - 1
    inner = [v[j : j + p].sum() / p for j in range(1, n - p + 1)]
    return np.concatenate([np.zeros(p + 1), inner, np.ones(p + 1)])


def lsq_knots(u: np.ndarray, p: int, n_ctrl: int) -> np.ndarray:
    """The crate's approximation knots: averaged knots of n_ctrl virtual parameters u(i m / n)."""
    m = len(u) - 1
    n = n_ctrl - 1
    x = np.arange(n + 1) * m / n
    v = np.interp(x, np.arange(m + 1), u)
    v[-1] = 1.0
    return averaged_knots(v, p)


def median_ms(fn, min_time_s: float = 0.5, max_reps: int = 1000) -> float:
    fn()  # warm up
    times = []
    start = time.perf_counter()
    while len(times) < max_reps and (time.perf_counter() - start < min_time_s or len(times) < 5):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


def criterion_ms(*parts: str) -> float | None:
    root = Path(os.environ.get("CARGO_TARGET_DIR", "target")) / "criterion"
    f = root.joinpath(*parts, "new", "estimates.json")
    if not f.is_file():
        return None
    return json.loads(f.read_text())["median"]["point_estimate"] / 1e6


def fmt(v: float | None) -> str:
    return f"{'—':>10}" if v is None else f"{v:10.4f}"


def main() -> int:
    if scipy is None:
        print("scipy not installed: pip install -r benches/requirements.txt", file=sys.stderr)
        return 1
    rows = []
    for n in (11, 100, 1_000, 10_000):
        p = points(n)
        u = chord_params(p)
        sc = median_ms(lambda: make_interp_spline(u, p, k=3))
        # Check the scipy spline really interpolates (so the comparison is like for like).
        assert np.abs(make_interp_spline(u, p, k=3)(u) - p).max() < 1e-9
        gd = None
        if geomdl_fitting is not None and n <= 100:
            pl = p.tolist()
            gd = median_ms(lambda: geomdl_fitting.interpolate_curve(pl, 3), min_time_s=0.3, max_reps=20)
        rows.append((f"interpolate n={n}", criterion_ms("nurbs_interpolate", str(n)), sc, gd))

    c = make_interp_spline(chord_params(points(1_000)), points(1_000), k=3)
    us = np.linspace(0.0, 1.0, 10_000)
    rows.append(("evaluate 10,000 points", criterion_ms("nurbs_evaluate_10000", "points"), median_ms(lambda: c(us)), None))
    dc = c.derivative(1)
    rows.append(
        (
            "evaluate 10,000 points + 1st derivative",
            criterion_ms("nurbs_evaluate_10000", "points_and_first_derivatives"),
            median_ms(lambda: (c(us), dc(us))),
            None,
        )
    )

    p = points(10_000)
    u = chord_params(p)
    t = lsq_knots(u, 3, 1_000)
    sp = make_lsq_spline(u, p, t, k=3)
    assert np.isfinite(sp.c).all()
    gd = None
    if geomdl_fitting is not None:
        pl = points(200).tolist()
        gd = median_ms(lambda: geomdl_fitting.approximate_curve(pl, 3, ctrlpts_size=20), min_time_s=0.3, max_reps=10)
    rows.append(("approximate n=10,000 ctrl=1,000", criterion_ms("nurbs_approximate", "n10000_ctrl1000"), median_ms(lambda: make_lsq_spline(u, p, t, k=3)), None))
    rows.append(("approximate n=200 ctrl=20 (geomdl only)", None, None, gd))

    print(f"scipy {scipy.__version__}, numpy {np.__version__}, geomdl {'yes' if geomdl_fitting else 'not installed'}")
    print(f"{'case':45} {'rust ms':>10} {'scipy ms':>10} {'geomdl ms':>10}")
    for name, r, s, g in rows:
        print(f"{name:45} {fmt(r)} {fmt(s)} {fmt(g)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
