"""``m2acd-train``: train DDPG / TD3 / DARC / M2ACD on the reach env and export the policy.

Example::

    m2acd-train --algo m2acd --seed 0 --steps 20000 --num-envs 4 --reward tsr --out runs/m2acd-s0
    m2acd-train --resume runs/m2acd-s0            # continue a killed run bit-for-bit
    m2acd-train --config sweep/best.json --seed 1 --out runs/tuned-s1   # a preset of m2acd-sweep

Progress (tqdm: steps/s, mean episode return, last eval success), TensorBoard scalars under
``<out>/tb``, checkpoints under ``<out>/checkpoint`` and, at the end, the policy in
``<out>/policy`` (``policy.json`` + ``policy.safetensors``) and ``<out>/result.json``.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys

from m2acd._cli import USER_ERRORS, json_object

from m2acd.agents import ALGORITHMS, PRESETS
from m2acd.agents.loop import DEFAULT_ENV_ID, TrainConfig, train


def _value(text: str):
    try:
        return json.loads(text)
    except ValueError:
        return text


class _DefaultsFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows a default, unless it is ``None`` (those options state theirs in their help)."""

    def _get_help_string(self, action):
        if action.default is None:
            return action.help or ""
        return super()._get_help_string(action)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="m2acd-train", description=__doc__.split("\n")[0],
                                formatter_class=_DefaultsFormatter)
    d = TrainConfig()
    p.add_argument("--config", default=None, metavar="FILE",
                   help="a preset JSON (as m2acd-sweep writes): algorithm, agent fields and env options; "
                        "--preset/--set/--env-id/--reward/--env-kwargs given here override it; --algo, if given, "
                        "must be the preset's")
    p.add_argument("--algo", choices=sorted(ALGORITHMS), default=None, help=f"(default: {d.algo}, or the --config preset's)")
    p.add_argument("--preset", choices=PRESETS, default=None,
                   help=f"agent hyperparameters: tuned default or Table 1 (default: {d.preset}, or the --config preset's)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override one agent hyperparameter (JSON value), e.g. --set gamma=0.9")
    p.add_argument("--seed", type=int, default=d.seed,
                   help="seed of the networks, exploration, minibatches and training episodes")
    p.add_argument("--steps", type=int, default=None, help=f"env steps (default: {d.total_steps}; with --resume, the run's own)")
    p.add_argument("--num-envs", type=int, default=d.num_envs, help="training sub-envs")
    p.add_argument("--reward", choices=("tsr", "dense", "sparse"), default=None, help="(default: the --config preset's, else tsr)")
    p.add_argument("--env-id", default=None, help=f"(default: {DEFAULT_ENV_ID}, or the --config preset's)")
    p.add_argument("--env-kwargs", type=json_object, default={}, metavar="JSON",
                   help='more env kwargs, e.g. \'{"max_target_distance_m": 0.1}\'')
    p.add_argument("--eval-interval", type=int, default=d.eval_interval,
                   help="env steps between evaluations (0: only at the end)")
    p.add_argument("--eval-episodes", type=int, default=d.eval_episodes,
                   help="held-out episodes per evaluation")
    p.add_argument("--eval-num-envs", type=int, default=d.eval_num_envs, help="evaluation sub-envs")
    p.add_argument("--checkpoint-interval", type=int, default=d.checkpoint_interval,
                   help="env steps between checkpoints")
    p.add_argument("--threads", type=int, default=d.torch_threads, help="torch threads")
    p.add_argument("--out", default=None, help="run directory (required unless --resume)")
    p.add_argument("--resume", default=None, metavar="RUN_DIR", help="continue the run in RUN_DIR")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-tensorboard", action="store_true", help="no TensorBoard event files")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser().parse_args(argv)
    command = "m2acd-train " + shlex.join(argv)
    try:
        if args.resume:
            # A resumed run continues with its own settings: other settings are refused, not ignored.
            defaults = parser().parse_args([])
            given = [f"--{k.replace('_', '-')}" for k in ("config", "algo", "preset", "set", "seed", "num_envs",
                                                        "reward", "env_id", "env_kwargs", "eval_interval",
                                                        "eval_episodes", "eval_num_envs", "checkpoint_interval",
                                                        "out", "threads", "no_tensorboard")
                     if getattr(args, k) != getattr(defaults, k)]
            if given:
                raise ValueError(f"--resume continues {args.resume} with its own settings; "
                                 f"{', '.join(given)} cannot change them (only --steps can)")
            cfg = None
            if args.steps is not None:
                cfg = TrainConfig(total_steps=args.steps)
            result = train(cfg, args.resume, resume=True, progress=not args.no_progress, command=command)
        else:
            if not args.out:
                raise ValueError("--out RUN_DIR is required (or --resume RUN_DIR)")
            preset = {"algo": TrainConfig().algo, "preset": TrainConfig().preset, "agent": {}, "env_kwargs": {}}
            if args.config:
                from m2acd.preset import load_preset

                preset = load_preset(args.config)
                if args.algo is not None and args.algo != preset["algo"]:
                    raise ValueError(f"--algo {args.algo} contradicts {args.config}, a preset for {preset['algo']}")
            algo = args.algo or preset["algo"]
            overrides = dict(preset["agent"])
            for item in args.set:
                key, sep, val = item.partition("=")
                if not sep:
                    raise ValueError(f"--set needs FIELD=VALUE, got {item!r}")
                overrides[key.strip()] = _value(val)
            env_kwargs = {"reward": "tsr", **preset["env_kwargs"], **({"reward": args.reward} if args.reward else {}),
                          **args.env_kwargs}
            cfg = TrainConfig(
                algo=algo, preset=args.preset or preset["preset"], overrides=overrides, seed=args.seed,
                total_steps=args.steps if args.steps is not None else TrainConfig().total_steps,
                num_envs=args.num_envs, env_id=args.env_id or preset.get("env_id") or DEFAULT_ENV_ID,
                env_kwargs=env_kwargs,
                eval_interval=args.eval_interval, eval_episodes=args.eval_episodes, eval_num_envs=args.eval_num_envs,
                checkpoint_interval=args.checkpoint_interval, torch_threads=args.threads,
                tensorboard=not args.no_tensorboard,
            )
            result = train(cfg, args.out, progress=not args.no_progress, command=command)
    except USER_ERRORS as e:  # includes CheckpointError and bad hyperparameters
        print(f"m2acd-train: error: {e}", file=sys.stderr)
        return 2
    f = result.final
    print(
        f"done: {result.env_steps} env steps, {result.updates} updates, train {result.train_wall_s:.1f} s "
        f"(+ eval {result.eval_wall_s:.1f} s); eval success {f.get('success_rate', float('nan')):.3f} "
        f"over {f.get('episodes', 0)} episodes; policy in {result.policy_dir}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
