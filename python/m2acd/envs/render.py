"""``render_mode="rgb_array"``: a matplotlib (Agg, off-screen) drawing of the arm and target.

Two orthographic views of the ``base`` frame, side (x–z) and top (x–y): the chain of link
origins (from the kinematic model at the measured joints) as a polyline with joint markers,
the TCP, the target and its success sphere, the table top (z = 0) and the workspace box.
"""

from __future__ import annotations

import numpy as np


class ArmRenderer:
    """Draws frames of ``width × height`` pixels; keeps one figure for the env's lifetime."""

    def __init__(self, workspace: dict, success_radius_m: float, width: int = 640, height: int = 320) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.width, self.height = width, height
        dpi = 80
        self.fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        self.ax_side, self.ax_top = self.fig.subplots(1, 2)
        self.ws_lo = np.asarray(workspace["min_m"], float)
        self.ws_hi = np.asarray(workspace["max_m"], float)
        self.success_radius_m = success_radius_m

    def _view(self, ax, pts, tcp, target, i, j, title, table):
        ax.clear()
        ax.set_title(title, fontsize=9)
        lo, hi = self.ws_lo, self.ws_hi
        ax.add_patch(_rect(lo[i], lo[j], hi[i] - lo[i], hi[j] - lo[j], fill=False, ls="--", ec="0.6"))
        if table:
            ax.axhline(0.0, color="saddlebrown", lw=3)
        ax.plot(pts[:, i], pts[:, j], "-", color="tab:blue", lw=4, solid_capstyle="round")
        ax.plot(pts[:, i], pts[:, j], "o", color="navy", ms=4)
        ax.plot([tcp[i]], [tcp[j]], "o", color="tab:green", ms=7)
        ax.add_patch(_circle(target[i], target[j], max(self.success_radius_m, 0.01), color="tab:red", alpha=0.4))
        ax.plot([target[i]], [target[j]], "x", color="tab:red", ms=9, mew=2)
        ax.set_xlim(lo[i], hi[i])
        ax.set_ylim(min(lo[j], -0.05) if table else lo[j], hi[j])
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)

    def render(self, link_poses: np.ndarray, tcp_m: np.ndarray, target_m: np.ndarray, step: int) -> np.ndarray:
        """An (H, W, 3) uint8 frame of the arm at ``link_poses`` (L, 4, 4)."""
        pts = link_poses[:, :3, 3]
        self._view(self.ax_side, pts, tcp_m, target_m, 0, 2, f"side (x–z), step {step}", True)
        self._view(self.ax_top, pts, tcp_m, target_m, 0, 1, "top (x–y)", False)
        self.fig.tight_layout()
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


def _rect(x, y, w, h, **kw):
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), w, h, **kw)


def _circle(x, y, r, **kw):
    from matplotlib.patches import Circle

    return Circle((x, y), r, **kw)
