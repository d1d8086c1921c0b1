"""Draw a ROS 2 MCAP recording of `m2acd plan --mcap FILE` the way Foxglove's 3D panel shows it.

    python -m m2acd.plot_recording FILE.mcap [--png OUT.png] [--snapshots 6]

Reads the file back with `mcap` and `rosbags` (ROS 2 Jazzy typestore, `deserialize_cdr`) only,
so the picture shows what a ROS 2 tool gets from the file: the arm from `/tf_static` + `/tf`
(link origins joined, several instants of the trajectory, the last one solid), the
`/m2acd/markers` (TCP paths as their line strips, the target sphere, box obstacles) in the
`base_link` frame, and `/joint_states` over time. It is our own drawing, not a Foxglove
screenshot (that needs a browser with internet access).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np


def _matrix(tr) -> np.ndarray:
    x, y, z, w = tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = [tr.translation.x, tr.translation.y, tr.translation.z]
    return m


def read_recording(path: str | os.PathLike) -> dict[str, list[tuple[int, object]]]:
    """{topic: [(log_time_ns, message)]} of a ROS 2 MCAP file, decoded with rosbags."""
    try:
        from mcap.reader import make_reader
        from rosbags.typesys import Stores, get_typestore
    except ImportError as e:  # pragma: no cover - the test extras install both
        raise ValueError(f"reading ROS 2 recordings needs `mcap` and `rosbags` ({e})") from None
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path} does not exist (run `m2acd plan ... --mcap {path}`)")
    store = get_typestore(Stores.ROS2_JAZZY)
    out: dict[str, list[tuple[int, object]]] = {}
    with open(path, "rb") as f:
        try:
            reader = make_reader(f)
            profile = reader.get_header().profile
        except Exception as e:  # the reader's own errors (and struct's) for bytes that are not MCAP
            raise ValueError(f"{path} is not a readable MCAP file ({type(e).__name__}: {e})") from None
        if profile != "ros2":
            raise ValueError(f"{path} is not a ROS 2 recording (profile {profile!r})")
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            out.setdefault(channel.topic, []).append(
                (message.log_time, store.deserialize_cdr(message.data, schema.name))
            )
    return out


def link_origins(static, tf_msg, tip: str = "tcp") -> np.ndarray:
    """(n, 3) link origins from the base to `tip`, composed from /tf_static + one /tf message."""
    frames = {t.child_frame_id: (t.header.frame_id, _matrix(t.transform)) for t in static.transforms}
    frames.update({t.child_frame_id: (t.header.frame_id, _matrix(t.transform)) for t in tf_msg.transforms})
    chain, child = [], tip
    while child in frames:
        chain.append(child)
        child = frames[child][0]
    pts, T = [np.zeros(3)], np.eye(4)
    for link in reversed(chain):
        T = T @ frames[link][1]
        pts.append(T[:3, 3].copy())
    return np.array(pts)


def _box_edges(center, size, rot):
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * 0.5 * np.asarray(size)
    corners = corners @ rot.T + center
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    return [corners[[a, b]] for a, b in edges]


def plot_recording(mcap: str | os.PathLike, png: str | os.PathLike | None = None, snapshots: int = 6) -> Path:
    """Draws the recording (see the module docs); returns the PNG path (default: FILE.png)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = read_recording(mcap)
    for topic in ("/tf", "/tf_static", "/m2acd/markers", "/joint_states"):
        if topic not in data:
            raise ValueError(f"{mcap}: no {topic} messages")
    static = data["/tf_static"][0][1]
    tf = data["/tf"]
    markers = data["/m2acd/markers"][-1][1].markers
    fig = plt.figure(figsize=(12, 5.6))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    idx = np.unique(np.linspace(0, len(tf) - 1, max(2, snapshots)).round().astype(int))
    for k, i in enumerate(idx):
        p = link_origins(static, tf[i][1])
        last = k == len(idx) - 1
        ax.plot(*p.T, "-o", color="0.15" if last else "0.6", lw=3 if last else 1.5, ms=3, alpha=1 if last else 0.6,
                label="arm from /tf (last sample solid)" if last else None)
    for mk in markers:
        c = (mk.color.r, mk.color.g, mk.color.b)
        if mk.type == 4:  # LINE_STRIP
            pts = np.array([[q.x, q.y, q.z] for q in mk.points])
            ax.plot(*pts.T, color=c, lw=2, label=f"/m2acd/markers {mk.ns}")
        elif mk.type == 2:  # SPHERE
            ax.scatter([mk.pose.position.x], [mk.pose.position.y], [mk.pose.position.z], color=c, s=60,
                       label=f"/m2acd/markers {mk.ns}")
        elif mk.type == 1:  # CUBE
            o = mk.pose.orientation
            rot = _matrix(type("T", (), {"rotation": o, "translation": mk.pose.position})())[:3, :3]
            center = np.array([mk.pose.position.x, mk.pose.position.y, mk.pose.position.z])
            for e in _box_edges(center, [mk.scale.x, mk.scale.y, mk.scale.z], rot):
                ax.plot(*e.T, color=c, lw=1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title("3D: /tf + /tf_static + /m2acd/markers (frame base_link)")
    ax.view_init(elev=18, azim=-60)
    ax.set_box_aspect((1, 1, 1))
    lim = np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])
    mid, half = lim.mean(axis=1), (lim[:, 1] - lim[:, 0]).max() / 2
    ax.set_xlim3d(mid[0] - half, mid[0] + half)
    ax.set_ylim3d(mid[1] - half, mid[1] + half)
    ax.set_zlim3d(max(0.0, mid[2] - half), max(0.0, mid[2] - half) + 2 * half)
    ax.legend(loc="upper left", fontsize=7)
    ax2 = fig.add_subplot(1, 2, 2)
    js = data["/joint_states"]
    t = np.array([ns for ns, _ in js]) * 1e-9
    q = np.array([m.position for _, m in js])
    for j, name in enumerate(js[0][1].name):
        ax2.plot(t, q[:, j], label=name)
    ax2.set_xlabel("log time (s)")
    ax2.set_ylabel("position (rad)")
    ax2.set_title("/joint_states")
    ax2.legend(fontsize=7, ncol=2)
    ax2.grid(alpha=0.3)
    fig.suptitle(f"{Path(mcap).name}, read back with rosbags (drawn by m2acd.plot_recording, not Foxglove)", fontsize=10)
    fig.tight_layout()
    png = Path(png) if png is not None else Path(mcap).with_suffix(".png")
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m m2acd.plot_recording", description=__doc__.splitlines()[0])
    ap.add_argument("mcap")
    ap.add_argument("--png", default=None)
    ap.add_argument("--snapshots", type=int, default=6)
    args = ap.parse_args(argv)
    try:
        print(f"wrote {plot_recording(args.mcap, args.png, args.snapshots)}")
    except (ValueError, OSError) as e:
        ap.exit(2, f"m2acd.plot_recording: {e}\n")


if __name__ == "__main__":
    main()
