"""Our collision model (``m2acd.CollisionModel``) against pybullet on the MotionBenchMaker scenes.

For every scene of ``tests/data/mbm`` (7 families x 15 problems) and ``--configs`` random joint
configurations each, both say whether the spherized Panda touches an obstacle (robot-scene
contacts; self contacts are not compared, pybullet has no SRDF). A disagreement counts as
*borderline* when pybullet's own closest robot-obstacle distance is within 1 mm of contact.

    .venv/bin/python benches/compare_collision.py [--configs 200]

The URDF's ``<visual>`` elements (meshes that are not shipped) are stripped for pybullet.
"""

from __future__ import annotations

import argparse
import re
import tempfile
import time
from pathlib import Path

import numpy as np

import m2acd

ROOT = Path(__file__).resolve().parents[1]
MBM = ROOT / "tests" / "data" / "mbm"


def pybullet_world(urdf_text: str):
    import pybullet as p

    client = p.connect(p.DIRECT)
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(re.sub(r"<visual>.*?</visual>", "", urdf_text, flags=re.S))
        path = f.name
    robot = p.loadURDF(path, useFixedBase=True, physicsClientId=client)
    arm = [i for i in range(p.getNumJoints(robot, physicsClientId=client))
           if p.getJointInfo(robot, i, physicsClientId=client)[2] == p.JOINT_REVOLUTE]
    return p, client, robot, arm


def add_scene(p, client, scene: m2acd.Scene) -> list[int]:
    import json

    bodies = []
    for o in json.loads(scene.to_json())["obstacles"]:
        pos, quat = o["position_m"], o["quaternion_xyzw"]
        if o["type"] == "box":
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[s / 2 for s in o["size_m"]], physicsClientId=client)
        elif o["type"] == "cylinder":
            shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=o["radius_m"], height=o["height_m"], physicsClientId=client)
        elif o["type"] == "sphere":
            shape = p.createCollisionShape(p.GEOM_SPHERE, radius=o["radius_m"], physicsClientId=client)
        else:
            raise ValueError(f"obstacle type {o['type']} not handled here")
        bodies.append(p.createMultiBody(0, shape, basePosition=pos, baseOrientation=quat, physicsClientId=client))
    return bodies


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", type=int, default=200, help="random configurations per scene")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    urdf = MBM / "robot" / "panda_spherized.urdf"
    srdf = MBM / "robot" / "panda.srdf"
    rng = np.random.default_rng(args.seed)
    rows = []
    t_ours = t_pb = 0.0
    for fam in sorted((MBM / "problems").iterdir()):
        n = agree = borderline = contacts = 0
        worst = 0.0
        for k in range(1, 16):
            scene = m2acd.Scene.from_file(fam / f"scene{k:04d}.yaml")
            model = m2acd.CollisionModel.from_urdf(urdf, scene, srdf=srdf)
            p, client, robot, arm = pybullet_world(urdf.read_text())
            obstacles = add_scene(p, client, scene)
            lo = np.array([p.getJointInfo(robot, i, physicsClientId=client)[8] for i in arm])
            hi = np.array([p.getJointInfo(robot, i, physicsClientId=client)[9] for i in arm])
            for _ in range(args.configs):
                q = rng.uniform(lo, hi)
                t0 = time.perf_counter()
                ours = model.contacts(q)["obstacle"]
                t1 = time.perf_counter()
                for i, v in zip(arm, q):
                    p.resetJointState(robot, i, v, physicsClientId=client)
                p.performCollisionDetection(physicsClientId=client)
                d = min(
                    (c[8] for b in obstacles for c in p.getClosestPoints(robot, b, 0.002, physicsClientId=client)),
                    default=np.inf,
                )
                t2 = time.perf_counter()
                t_ours += t1 - t0
                t_pb += t2 - t1
                theirs = d <= 0.0
                n += 1
                contacts += theirs
                if ours == theirs:
                    agree += 1
                elif abs(d) < 1e-3:
                    borderline += 1
                else:
                    worst = max(worst, abs(d))
            p.disconnect(physicsClientId=client)
        rows.append((fam.name, n, contacts, agree, borderline, n - agree - borderline, worst))
    print(f"| family | configurations | pybullet contacts | same verdict | differ within 1 mm | differ beyond 1 mm |")
    print("|---|---|---|---|---|---|")
    for name, n, c, a, b, x, w in rows:
        print(f"| {name} | {n} | {c} | {a} | {b} | {x}{f' (up to {w * 1000:.2f} mm)' if x else ''} |")
    total = sum(r[1] for r in rows)
    print(f"\nper check: ours {t_ours / total * 1e6:.1f} us (through Python), pybullet {t_pb / total * 1e6:.1f} us")


if __name__ == "__main__":
    main()
