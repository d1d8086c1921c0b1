"""Plot the output of `m2acd plan` / `m2acd replay`: the policy's raw TCP path against its NURBS
smoothing (in the style of the paper's Fig. 12-13), plus the joint trajectory.

    python -m m2acd.plot_plan OUT_DIR [--png FILE]

`OUT_DIR` holds `tcp_raw.csv`, `tcp_smoothed.csv` and `joint_trajectory.csv` (the csv format of
`m2acd plan --out OUT_DIR`). Writes `OUT_DIR/plan.png` unless `--png` says otherwise.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import numpy as np


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    if not path.exists():
        raise ValueError(f"{path} does not exist (run `m2acd plan --out {path.parent}` with --format csv)")
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(header):
        raise ValueError(f"{path}: {data.shape[1]} columns but {len(header)} names in the header")
    return {name: data[:, i] for i, name in enumerate(header)}


def plot_plan(out_dir: str | os.PathLike, png: str | os.PathLike | None = None) -> Path:
    """Draws the raw vs smoothed TCP path (three views) and the joint angles; returns the PNG path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    raw = _read_csv(out_dir / "tcp_raw.csv")
    smooth = _read_csv(out_dir / "tcp_smoothed.csv")
    joints = _read_csv(out_dir / "joint_trajectory.csv")
    png = Path(png) if png is not None else out_dir / "plan.png"

    fig = plt.figure(figsize=(13, 7.5))
    ax3 = fig.add_subplot(2, 3, (1, 4), projection="3d")
    ax3.plot(raw["x_m"], raw["y_m"], raw["z_m"], "o-", ms=3, lw=1, color="tab:red", label="policy (raw)")
    ax3.plot(smooth["x_m"], smooth["y_m"], smooth["z_m"], "-", lw=2, color="tab:blue", label="NURBS smoothed")
    ax3.scatter(*[raw[k][:1] for k in ("x_m", "y_m", "z_m")], color="k", s=30, label="start")
    ax3.scatter(*[smooth[k][-1:] for k in ("x_m", "y_m", "z_m")], color="tab:green", s=40, label="target")
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax3.set_title("TCP path, base frame")
    ax3.legend(loc="upper left", fontsize=8)
    for col, (a, b) in enumerate([("x_m", "z_m"), ("y_m", "z_m")]):
        ax = fig.add_subplot(2, 3, 2 + col)
        ax.plot(raw[a], raw[b], "o-", ms=3, lw=1, color="tab:red", label="raw")
        ax.plot(smooth[a], smooth[b], "-", lw=2, color="tab:blue", label="smoothed")
        ax.set_xlabel(a.replace("_m", " (m)"))
        ax.set_ylabel(b.replace("_m", " (m)"))
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    ax = fig.add_subplot(2, 3, 5)
    speed = np.linalg.norm(np.stack([smooth["vx_m_s"], smooth["vy_m_s"], smooth["vz_m_s"]]), axis=0)
    ax.plot(smooth["time_s"], speed, color="tab:blue")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("TCP speed (m/s)")
    ax.grid(alpha=0.3)
    ax = fig.add_subplot(2, 3, 6)
    for j in range(1, 8):
        ax.plot(joints["time_s"], joints[f"q{j}_rad"], label=f"q{j}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("joint angle (rad)")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=png.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=90)
        os.chmod(tmp, 0o644)
        os.replace(tmp, png)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)
    return png


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m m2acd.plot_plan", description=__doc__.splitlines()[0])
    ap.add_argument("out_dir")
    ap.add_argument("--png", default=None)
    args = ap.parse_args(argv)
    try:
        print(plot_plan(args.out_dir, args.png))
    except (ValueError, OSError) as e:  # bad CSVs; a --png that is a directory, a missing folder
        ap.exit(2, f"m2acd.plot_plan: {e}\n")
    except KeyError as e:
        ap.exit(2, f"m2acd.plot_plan: {args.out_dir}: a CSV lacks the column {e} (a folder of m2acd plan?)\n")


if __name__ == "__main__":
    main()
