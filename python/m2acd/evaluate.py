"""``m2acd-eval``: evaluate an exported policy on held-out episodes.

``m2acd-eval runs/NAME --episodes 200`` loads ``runs/NAME/policy`` (or a policy directory
itself), rebuilds the env it was trained on (id and kwargs from ``policy.json``, optionally
changed by ``--env-kwargs``) and reports success rate, mean steps to success, final distance and
mean time per episode. Its episodes use seeds from :data:`TEST_SEED_BASE`, disjoint from both the
training episodes and the evaluations during training.
"""

from __future__ import annotations

import argparse
import json
import sys

from m2acd._cli import USER_ERRORS, json_object
from pathlib import Path

from m2acd.agents.core import scale_action
from m2acd.agents.evaluation import EVAL_SEED_BASE, EvalResult, evaluate

#: First seed of ``m2acd-eval`` episodes (training-time evaluations use EVAL_SEED_BASE + i, i < 2^20).
TEST_SEED_BASE = EVAL_SEED_BASE + (1 << 20)


def policy_dir(path: str | Path) -> Path:
    """``path`` itself if it holds ``policy.json``, else ``path/policy``."""
    p = Path(path)
    return p if (p / "policy.json").is_file() else p / "policy"


def evaluate_policy(path: str | Path, episodes: int = 200, num_envs: int = 50, env_kwargs: dict | None = None,
                    seed_base: int = TEST_SEED_BASE) -> EvalResult:
    """Evaluate the policy at ``path`` (run or policy dir) on ``episodes`` held-out episodes
    (for scene-family envs, problems of the held-out ``scene_split="test"``)."""
    from m2acd.agents.loop import env_metadata, eval_env_kwargs, make_vec_env
    from m2acd.export import load_policy

    for name, value in (("episodes", episodes), ("num_envs", num_envs)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name}: expected an integer >= 1, got {value!r}")
    pdir = policy_dir(path)
    file = pdir / "policy.json"
    if not file.is_file():
        raise ValueError(f"no policy in {path} (looked for {file})")
    try:
        meta = json.loads(file.read_text())
        env_id = meta["env"]["id"]
        kwargs = {**meta["env"]["kwargs"], **(env_kwargs or {})}
    except (ValueError, KeyError, TypeError) as e:
        raise ValueError(f"{file}: not an m2acd policy description ({type(e).__name__}: {e})") from e
    env = make_vec_env(env_id, min(num_envs, episodes), kwargs)
    if "scene_split" not in kwargs and eval_env_kwargs(env, kwargs) != kwargs:
        # Scene-family envs are evaluated on the held-out problems.
        env.close()
        kwargs = eval_env_kwargs(env, kwargs)
        env = make_vec_env(env_id, min(num_envs, episodes), kwargs)
    em = env_metadata(env_id, kwargs, meta["observation"]["dim"], env)
    pol = load_policy(pdir, robot=em["robot"], observation_names=em["observation_names"],
                      urdf_sha256=em["urdf_sha256"] or None)
    low, high = env.single_action_space.low, env.single_action_space.high
    try:
        return evaluate(lambda o: scale_action(pol.act(o), low, high), env, episodes, seed_base)
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="m2acd-eval", description=__doc__.split("\n")[0])
    p.add_argument("run", help="run directory (with policy/) or policy directory")
    p.add_argument("--episodes", type=int, default=200)
    p.add_argument("--num-envs", type=int, default=50)
    p.add_argument("--env-kwargs", type=json_object, default={}, metavar="JSON")
    p.add_argument("--json", action="store_true", help="print the result as JSON only")
    args = p.parse_args(argv)
    try:
        res = evaluate_policy(args.run, args.episodes, args.num_envs, args.env_kwargs)
    except USER_ERRORS as e:
        print(f"m2acd-eval: error: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(res.to_dict()))
    else:
        print(f"episodes               {res.episodes}")
        print(f"success rate           {res.success_rate:.3f}")
        print(f"mean steps to success  {res.mean_steps_to_success:.1f}")
        print(f"final distance (mean)  {res.mean_final_distance_m * 1000:.2f} mm (max {res.max_final_distance_m * 1000:.2f} mm)")
        print(f"mean return            {res.mean_return:.3f}")
        print(f"time per episode       {res.time_per_episode_s * 1000:.2f} ms (vectorised)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
