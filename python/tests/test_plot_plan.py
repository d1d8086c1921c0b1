"""`python -m m2acd.plot_plan` draws a real PNG from plan output files and refuses missing ones."""

import numpy as np
import pytest

from m2acd.plot_plan import plot_plan


def _write(path, header, rows):
    np.savetxt(path, rows, delimiter=",", header=",".join(header), comments="")


def test_plot_plan_writes_a_png(tmp_path):
    t = np.linspace(0.0, 1.0, 20)
    raw = np.stack([np.arange(20), t, 0.5 + 0.1 * t, 0.01 * np.sin(9 * t), 0.4 - 0.3 * t], axis=1)
    _write(tmp_path / "tcp_raw.csv", ["step", "time_s", "x_m", "y_m", "z_m"], raw)
    smooth = np.concatenate([raw[:, 1:5], np.zeros((20, 6))], axis=1)
    _write(
        tmp_path / "tcp_smoothed.csv",
        ["time_s", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "ax_m_s2", "ay_m_s2", "az_m_s2"],
        smooth,
    )
    joints = np.concatenate([t[:, None], np.tile(t[:, None], 14)], axis=1)
    names = ["time_s"] + [f"q{j}_rad" for j in range(1, 8)] + [f"qd{j}_rad_s" for j in range(1, 8)]
    _write(tmp_path / "joint_trajectory.csv", names, joints)
    png = plot_plan(tmp_path)
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_plot_plan_names_the_missing_file(tmp_path):
    with pytest.raises(ValueError, match="tcp_raw.csv"):
        plot_plan(tmp_path)
