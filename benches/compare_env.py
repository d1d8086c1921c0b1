"""Our reach env beside panda-gym's PandaReach-v3 (issue 4 / issue 5): task definition,
single-env throughput, a straight-line scripted policy's success, and seeding behaviour.

PandaReach-v3 (PyBullet): Franka Panda, action = end-effector displacement × 0.05 m, 0.04 s
per step (20 × 2 ms), success within 0.05 m, goal-conditioned dict observation, 50 steps.
Ours (rapier3d): SIASUN SCR3, action × ``max_step_m`` (0.02 m), 0.016 s per step, success within
0.01 m, flat 26-dim observation, 100 steps; dynamic and kinematic modes.

Seeding: panda-gym 3.0.7 reseeds its goal sampler from fresh entropy on an unseeded ``reset()``
(its issue #94), so two instances reset with the same seed diverge after the first episode;
ours continue a seeded per-env stream. The script shows both.

    pip install -r benches/requirements.txt   # panda-gym (pulls pybullet)
    .venv/bin/python benches/compare_env.py [--seconds 3] [--episodes 20]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import m2acd.envs  # noqa: F401

OURS = {"SCR3Reach-v0 (dynamic)": "m2acd/SCR3Reach-v0", "SCR3ReachKinematic-v0": "m2acd/SCR3ReachKinematic-v0"}


def _flat(obs):
    return obs if not isinstance(obs, dict) else obs


def _delta(obs) -> np.ndarray:
    """target − tcp in metres."""
    if isinstance(obs, dict):
        return obs["desired_goal"] - obs["achieved_goal"]
    return obs[20:23]


def steps_per_second(env, seconds: float) -> float:
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        _, _, te, tr, _ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        n += 1
        if te or tr:
            env.reset()
    return n / (time.perf_counter() - t0)


def scripted(env, step_m: float, episodes: int) -> tuple[float, float]:
    """Success rate and mean steps of ``a = clip(delta / step_m, −1, 1)``."""
    ok, steps = 0, []
    for ep in range(episodes):
        obs, _ = env.reset(seed=1000 + ep)
        for k in range(1, 1000):
            obs, _, te, tr, info = env.step(np.clip(_delta(obs) / step_m, -1, 1).astype(np.float32))
            if te or tr:
                break
        success = bool(info.get("is_success", False))
        ok += success
        if success:
            steps.append(k)
    return ok / episodes, float(np.mean(steps)) if steps else float("nan")


def reseed_drift(make) -> bool:
    """Whether two instances, reset with seed 0 and then twice unseeded, still agree."""
    a, b = make(), make()
    a.reset(seed=0)
    b.reset(seed=0)
    for _ in range(2):
        oa, _ = a.reset()
        ob, _ = b.reset()
    fa = np.concatenate([np.ravel(v) for v in (oa.values() if isinstance(oa, dict) else [oa])])
    fb = np.concatenate([np.ravel(v) for v in (ob.values() if isinstance(ob, dict) else [ob])])
    return bool(np.array_equal(fa, fb))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--episodes", type=int, default=20)
    args = p.parse_args()
    rows = []
    try:
        import panda_gym  # noqa: F401

        rows.append(("PandaReach-v3 (PyBullet)", lambda: gym.make("PandaReach-v3"), 0.05))
    except ImportError as e:  # make bench installs it; say so rather than fail the other rows
        print(f"panda-gym not installed ({e}); `pip install -r benches/requirements.txt`")
    for name, env_id in OURS.items():
        rows.append((name, (lambda i=env_id: gym.make(i)), 0.02))
    print("| env | obs | step s | success radius m | random-action steps/s | scripted success | mean steps | unseeded resets reproducible |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, make, step_m in rows:
        env = make()
        u = env.unwrapped
        if hasattr(u, "task_config"):
            cfg = u.task_config()
            obs_desc, dt, radius = "Box(26)", cfg["control_period_s"], cfg["success_radius_m"]
        else:
            obs_desc = "Dict(6 + 3 + 3)"
            dt = u.sim.timestep * u.sim.n_substeps
            radius = u.task.distance_threshold
        sps = steps_per_second(env, args.seconds)
        rate, mean_steps = scripted(env, step_m, args.episodes)
        same = reseed_drift(make)
        print(f"| {name} | {obs_desc} | {dt:.3f} | {radius} | {sps:,.0f} | {rate:.0%} | {mean_steps:.1f} | {'yes' if same else 'no'} |", flush=True)
        env.close()


if __name__ == "__main__":
    main()
