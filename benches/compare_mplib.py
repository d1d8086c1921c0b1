"""MotionBenchMaker against mplib (OMPL RRT-Connect + FCL, C++), issue 12.

Our ``m2acd bench-mbm --json --out DIR`` runs first; then this script's two steps, in two
virtual environments (mplib 0.2.1 needs numpy < 2, so it gets its own):

1. ``plan`` runs in the mplib venv. For every problem under DIR (``sceneNNNN.yaml`` +
   ``requestNNNN.yaml``), the MoveIt scene's boxes, cylinders and spheres become FCL objects,
   and mplib's OMPL RRT-Connect plans in joint space from the request's start state to its
   joint goal with the settings of ``mplib.Planner.plan_qpos``: 1 s time limit, RRT range
   0.1, OMPL's path simplification (``simplifyMax``) on, OMPL's default motion check
   resolution (1 % of each joint's range, see ``ompl_points_free``). It calls
   ``Planner.planner.plan`` (what ``plan_qpos`` calls before its TOPP-RA time
   parametrisation) without simplification, then
   ``simplify_path`` on the result, so that search and simplification are timed apart and the
   waypoints come before time parametrisation. Then, outside the timings, every returned path
   is re-checked with mplib's own FCL world every 0.005 rad, and so is our path of the same
   problem (``--check-ours DIR``). One JSON line per problem.

2. ``report`` runs in our venv. It re-checks every mplib path with our collision model
   (``m2acd.CollisionModel``, same URDF and SRDF): each segment cut so that no joint moves
   more than 0.005 rad between checked configurations, all checked with ``are_valid``; the
   depth of the deepest failing configuration comes from ``min_distances``. Our own paths
   (``--ours``: bench-mbm's JSON lines) are re-checked the same way. Prints a Markdown table
   of both, per family.

Commands (repository root, one core; ``make develop`` builds the Python module; ``nice -n -10``
only where the box is shared)::

    python3 -m venv /work/venv-mplib
    /work/venv-mplib/bin/pip install "mplib==0.2.1" "numpy<2" pyyaml
    cargo build --release -p m2acd && make develop
    mkdir -p out
    nice -n -10 taskset -c 1 target/release/m2acd bench-mbm tests/data/mbm/problems \
        --robot tests/data/mbm/robot/panda_spherized.urdf \
        --srdf tests/data/mbm/robot/panda.srdf --json --out out/m2acd > out/m2acd.jsonl
    nice -n -10 taskset -c 1 env OMP_NUM_THREADS=1 /work/venv-mplib/bin/python \
        benches/compare_mplib.py plan tests/data/mbm/problems --check-ours out/m2acd \
        --out out/mplib.jsonl
    PYTHONPATH=python .venv/bin/python benches/compare_mplib.py \
        report out/mplib.jsonl --ours out/m2acd.jsonl --details out/compare_mplib.jsonl

OMPL's random seed is not exposed by mplib: its runs differ from one call to the next.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
MBM = ROOT / "tests/data/mbm"
URDF = MBM / "robot/panda_spherized.urdf"
SRDF = MBM / "robot/panda.srdf"
ARM_JOINTS = [f"panda_joint{i}" for i in range(1, 8)]
STEP_RAD = 0.005


def problems(root: Path):
    """(family, index, scene, request) of every problem under ``root``, sorted like bench-mbm."""
    found = []
    for scene in sorted(root.rglob("scene*.yaml")):
        index = scene.stem[len("scene"):]
        request = scene.with_name(f"request{index}.yaml")
        family = scene.parent.name.removesuffix("_panda")
        found.append((family, index, scene, request))
    return found


def densify(path: np.ndarray, step: float = STEP_RAD) -> np.ndarray:
    """Every segment of ``path`` cut so that no joint moves more than ``step`` per cut."""
    out = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, math.ceil(np.max(np.abs(b - a)) / step))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + (b - a) * t)
    return np.concatenate(out)


def quantile(values, q):
    """Nearest-rank quantile, as bench-mbm computes it; NaN for no values."""
    v = sorted(values)
    if not v:
        return float("nan")
    k = min(max(math.ceil(q * len(v)), 1), len(v)) - 1
    return v[k]


# ----------------------------------------------------------------------------- mplib side


def _identity(transform) -> bool:
    return np.allclose(transform.get("translation", [0, 0, 0]), 0) and np.allclose(
        np.abs(transform.get("rotation", [0, 0, 0, 1])), [0, 0, 0, 1]
    )


def mplib_objects(scene_file: Path):
    """The scene's collision objects as mplib ``FCLObject``s (poses in ``panda_link0``)."""
    import yaml
    from mplib.collision_detection import fcl
    from mplib.pymp import Pose

    doc = yaml.safe_load(scene_file.read_text())
    # The robot stands at the world origin in every MBM scene; refuse anything else.
    joints = doc.get("robot_state", {}).get("multi_dof_joint_state", {}) or {}
    for t in joints.get("transforms", []):
        assert _identity(t), f"{scene_file}: robot base not at the world origin"
    for f in doc.get("fixed_frame_transforms", []) or []:
        assert _identity(f.get("transform", {})), f"{scene_file}: non-identity frame {f}"

    def pose(p) -> Pose:
        x, y, z, w = p.get("orientation", [0, 0, 0, 1])  # MoveIt: x, y, z, w
        return Pose(np.array(p.get("position", [0, 0, 0]), float), np.array([w, x, y, z], float))

    objects = []
    for obj in doc["world"]["collision_objects"]:
        assert not obj.get("meshes"), f"{scene_file}: meshes are not handled"
        base = pose(obj["pose"]) if "pose" in obj else Pose()  # newer MoveIt: object pose
        shapes, poses = [], []
        for prim, p in zip(obj["primitives"], obj["primitive_poses"], strict=True):
            d = prim["dimensions"]
            if prim["type"] == "box":
                geom = fcl.Box(*d)
            elif prim["type"] == "cylinder":  # MoveIt: [height, radius], axis z, centred
                geom = fcl.Cylinder(d[1], d[0])
            elif prim["type"] == "sphere":
                geom = fcl.Sphere(d[0])
            else:
                raise ValueError(f"{scene_file}: primitive {prim['type']} not handled")
            shapes.append(fcl.CollisionObject(geom))
            poses.append(pose(p))
        objects.append(fcl.FCLObject(obj["id"], base, shapes, poses))
    return objects


def arm_positions(joint_state: dict) -> np.ndarray:
    by_name = dict(zip(joint_state["name"], joint_state["position"]))
    return np.array([by_name[j] for j in ARM_JOINTS], float)


def goal_positions(request: dict) -> np.ndarray:
    (goal,) = request["goal_constraints"]
    by_name = {c["joint_name"]: c["position"] for c in goal["joint_constraints"]}
    return np.array([by_name[j] for j in ARM_JOINTS], float)


def mplib_free(planner, path: np.ndarray) -> tuple[bool, int]:
    """mplib's own verdict on ``path`` checked every 0.005 rad: (free, configurations checked)."""
    world = planner.planning_world
    dense = densify(path)
    for q in dense:
        world.set_qpos_all(q)
        if world.is_state_colliding():
            return False, len(dense)
    return True, len(dense)


def ompl_points_free(planner, path: np.ndarray) -> bool:
    """Whether every configuration OMPL's motion validator checks on ``path`` is free.

    mplib's state space is a compound of one-joint spaces, and ``CompoundStateSpace::
    validSegmentCount`` is the largest of theirs: a segment is checked at ``n`` evenly spaced
    configurations, ``n = max_j ceil(|dq_j| / (1 % of joint j's range))``. True on a path
    that fails the 0.005 rad re-check says the collision lies between those configurations.
    """
    span = 0.01 * (planner.joint_limits[:, 1] - planner.joint_limits[:, 0])
    world = planner.planning_world
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.max(np.ceil(np.abs(b - a) / span))))
        for k in range(1, n + 1):
            world.set_qpos_all(a + (b - a) * k / n)
            if world.is_state_colliding():
                return False
    return True


def run_plan(args) -> None:
    import mplib
    import yaml

    out = open(args.out, "w") if args.out else sys.stdout
    for family, index, scene, request in problems(Path(args.dir)):
        req = yaml.safe_load(request.read_text())
        start, goal = arm_positions(req["start_state"]["joint_state"]), goal_positions(req)
        planner = mplib.Planner(
            str(URDF), "panda_link8", srdf=str(SRDF), objects=mplib_objects(scene)
        )
        world = planner.planning_world
        world.set_qpos_all(start)
        start_free = not world.is_state_colliding()
        world.set_qpos_all(goal)
        goal_free = not world.is_state_colliding()
        planner.robot.set_qpos(start, True)

        t0, c0 = time.perf_counter(), time.thread_time()
        status, raw = planner.planner.plan(
            start, [goal], time=args.time_limit, range=args.rrt_range, simplify=False
        )
        t1, c1 = time.perf_counter(), time.thread_time()
        line = {
            "family": family,
            "index": index,
            "scene": str(scene),
            "status": status,
            "success": status == "Exact solution",
            "planning_time_s": t1 - t0,
            "planning_cpu_s": c1 - c0,  # below the wall time when the machine is loaded
            "start_free_mplib": start_free,
            "goal_free_mplib": goal_free,
        }
        if line["success"]:
            t2 = time.perf_counter()
            path = planner.planner.simplify_path(raw)
            line["simplify_time_s"] = time.perf_counter() - t2
            line["raw_waypoints"] = len(raw)
            line["waypoints"] = len(path)
            line["path_rad"] = path.tolist()
            line["raw_path_rad"] = raw.tolist()
            line["mplib_recheck_free"], line["recheck_configurations"] = mplib_free(planner, path)
            line["mplib_raw_recheck_free"], _ = mplib_free(planner, raw)
            line["ompl_points_free"] = ompl_points_free(planner, path)
        ours = Path(args.check_ours or "/nonexistent") / family / index / "joint_path.csv"
        if ours.is_file():
            path = np.loadtxt(ours, delimiter=",", skiprows=1, ndmin=2)
            line["m2acd_path_free_mplib"], _ = mplib_free(planner, path)
        print(json.dumps(line), file=out, flush=True)
        if args.out:
            print(f"{family} {index}: {status} {t1 - t0:.3f} s", file=sys.stderr)


# ------------------------------------------------------------------------------- our side


def our_recheck(model, path: np.ndarray) -> tuple[bool, float, str]:
    """(free at every 0.005 rad, deepest penetration m (0 if free), the pair at that depth)."""
    dense = densify(np.asarray(path, float))
    ok = model.are_valid(dense)
    if ok.all():
        return True, 0.0, ""
    bad = dense[~ok]
    d = model.min_distances(bad)
    k = int(np.argmin(d))
    _, a, b = model.min_distance(bad[k])
    return False, max(0.0, -float(d[k])), f"{a}/{b}"


def summarize(rows):
    """Per-family and overall rows of the table from per-problem records."""
    families = {}
    for r in rows:
        families.setdefault(r["family"], []).append(r)
    families["all"] = list(rows)
    table = []
    for fam, rs in families.items():
        solved = [r for r in rs if r["success"]]
        checked = [r for r in solved if "recheck_free" in r]
        table.append({
            "family": fam,
            "problems": len(rs),
            "solved_pct": 100.0 * len(solved) / len(rs),
            "plan_med_ms": 1e3 * quantile([r["planning_time_s"] for r in solved], 0.5),
            "plan_p95_ms": 1e3 * quantile([r["planning_time_s"] for r in solved], 0.95),
            "simp_med_ms": 1e3 * quantile([r["simplify_time_s"] for r in solved], 0.5),
            "total_med_ms": 1e3 * quantile(
                [r["planning_time_s"] + r["simplify_time_s"] for r in solved], 0.5
            ),
            "pass": sum(r["recheck_free"] for r in checked),
            "checked": len(checked),
            "deepest_mm": 1e3 * max([r["penetration_m"] for r in checked], default=0.0),
        })
    return table


def run_report(args) -> None:
    import m2acd

    mp = [json.loads(s) for s in Path(args.mplib_jsonl).read_text().splitlines() if s.strip()]
    models = {}

    def model_for(scene: str):
        if scene not in models:
            models[scene] = m2acd.CollisionModel.from_urdf(
                str(URDF), m2acd.Scene.from_file(scene), srdf=str(SRDF), padding_m=0.0
            )
        return models[scene]

    for r in mp:
        if r["success"]:
            model = model_for(r["scene"])
            assert model.joint_names == ARM_JOINTS, model.joint_names
            r["recheck_free"], r["penetration_m"], r["pair"] = our_recheck(model, r["path_rad"])
            r["raw_recheck_free"], r["raw_penetration_m"], _ = our_recheck(model, r["raw_path_rad"])

    ours = []
    if args.ours:
        lines = [json.loads(s) for s in Path(args.ours).read_text().splitlines() if s.strip()]
        ours = [r for r in lines if not r.get("summary")]
        scenes = {(r["family"], r["index"]): r["scene"] for r in mp}
        for r in ours:
            if r["success"]:
                path = np.loadtxt(r["joint_path"], delimiter=",", skiprows=1, ndmin=2)
                model = model_for(scenes[r["family"], r["index"]])
                r["recheck_free"], r["penetration_m"], r["pair"] = our_recheck(model, path)

    if args.details:
        with open(args.details, "w") as f:
            for planner, rows in (("mplib", mp), ("m2acd", ours)):
                for r in rows:
                    keep = {k: v for k, v in r.items() if not k.endswith("path_rad")}
                    print(json.dumps({"bench": planner, **keep}), file=f)

    print("| family | planner | problems | solved % | planning median ms | planning p95 ms "
          "| simplification median ms | search + simplification median ms "
          "| paths passing the 0.005 rad re-check | deepest penetration mm |")
    print("|---" * 10 + "|")
    tables = [("mplib", summarize(mp))] + ([("m2acd", summarize(ours))] if ours else [])
    for i in range(len(tables[0][1])):
        for planner, t in tables:
            row = t[i]
            share = 100.0 * row["pass"] / row["checked"] if row["checked"] else float("nan")
            print(f"| {row['family'] if planner == 'mplib' else ''} | {planner} "
                  f"| {row['problems']} | {row['solved_pct']:.1f} | {row['plan_med_ms']:.1f} "
                  f"| {row['plan_p95_ms']:.1f} | {row['simp_med_ms']:.1f} "
                  f"| {row['total_med_ms']:.1f} | {row['pass']}/{row['checked']} ({share:.0f} %) "
                  f"| {row['deepest_mm']:.1f} |")

    solved = [r for r in mp if r["success"]]
    if solved:
        own = sum(r["mplib_recheck_free"] for r in solved)
        raw = sum(r["raw_recheck_free"] for r in solved)
        agree = sum(r["mplib_recheck_free"] == r["recheck_free"] for r in solved)
        between = sum(r["ompl_points_free"] for r in solved if not r["mplib_recheck_free"])
        unfree = sum(not (r["start_free_mplib"] and r["goal_free_mplib"]) for r in mp)
        print(f"\nmplib: {own}/{len(solved)} simplified paths pass mplib's own FCL re-check at "
              f"0.005 rad (our verdict agrees on {agree}; of the failing ones, {between} are "
              f"free at every configuration OMPL's motion validator checks); "
              f"{raw}/{len(solved)} raw (unsimplified) RRT-Connect paths pass ours; {unfree} "
              f"problems with a start or goal in collision for mplib; median "
              f"{quantile([r['waypoints'] for r in solved], 0.5)} waypoints "
              f"(raw {quantile([r['raw_waypoints'] for r in solved], 0.5)}).")
        if all("planning_cpu_s" in r for r in mp):
            cpu = sum(r["planning_cpu_s"] for r in mp) / sum(r["planning_time_s"] for r in mp)
            print(f"mplib search: CPU time {100 * cpu:.0f} % of wall time (100 % on an idle core).")
    theirs = [r["m2acd_path_free_mplib"] for r in mp if "m2acd_path_free_mplib" in r]
    if theirs:
        print(f"m2acd: {sum(theirs)}/{len(theirs)} of our paths pass mplib's FCL re-check at "
              "0.005 rad.")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd")
    p = sub.add_parser("plan", help="plan every problem with mplib (mplib venv)")
    p.add_argument("dir", nargs="?", default=str(MBM / "problems"))
    p.add_argument("--time-limit", type=float, default=1.0)
    p.add_argument("--rrt-range", type=float, default=0.1, help="plan_qpos's default")
    p.add_argument("--out", help="JSON lines file (default stdout)")
    p.add_argument("--check-ours", help="bench-mbm --out folder: check its paths with FCL too")
    r = sub.add_parser("report", help="re-check both planners' paths, print the table (our venv)")
    r.add_argument("mplib_jsonl")
    r.add_argument("--ours", help="bench-mbm --json output (its joint_path files must exist)")
    r.add_argument("--details", help="write the per-problem records (without paths) here")
    args = ap.parse_args()
    if args.cmd is None:  # `make bench` runs every script bare, in our venv: mplib is not there
        print("compare_mplib: skipped, it needs mplib's own venv; the commands are in its "
              "docstring (python benches/compare_mplib.py -h for the steps)")
        return
    run_plan(args) if args.cmd == "plan" else run_report(args)


if __name__ == "__main__":
    main()
