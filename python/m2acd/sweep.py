"""``m2acd-sweep``: a hyperparameter search of one algorithm, as Ray Tune trials (ASHA or none).

Example::

    m2acd-sweep --algo td3 --space space.json --budget 16 --steps 3000 --scheduler asha --out sweep/
    m2acd-train --config sweep/best.json --seed 1 --out runs/td3-tuned-s1     # train with the winner
    m2acd-sweep --report sweep/                                               # re-report, no Ray needed

The space file maps a field to a distribution; a field is any field of the algorithm's agent
config (``AgentConfig`` and its subclass: ``critic_lr``, ``batch_size``, ``gamma``, ...; ``hidden``
is the width of every hidden layer, keeping the preset's depth) or any task option of the env
(``TaskConfig`` fields and reward coefficients: ``success_radius_m``, ``max_step_m``,
``reward``, ...)::

    {"critic_lr": {"loguniform": [1e-4, 1e-2]}, "batch_size": {"choice": [64, 128, 256]},
     "gamma": {"uniform": [0.9, 0.99]}, "hidden": {"randint": [64, 257]}}

``randint`` excludes its upper end (as ``tune.randint``). The ``budget`` trials are drawn from a
seeded generator (``--search-seed``) before anything runs — a space of ``choice`` only is
enumerated as a grid instead — and every trial's full config is validated then, so an unknown
field, distribution or value is one error line and exit code 2. Each trial trains ``--steps``
env steps with the same ``--seed``, evaluated on held-out episodes every ``--eval-interval``
steps; ASHA (``--scheduler asha``) stops trials whose metric is in the lower part at a rung
(``--grace-period`` × ``--reduction-factor``^k env steps; the default first rung is a quarter of
the steps, but not before the first evaluation after ``learning_starts``). The best trial among those that ran
all the steps (highest last ``--metric``; ties: the mean over its last three evaluations, then the
lower trial number) is written as the preset ``DIR/best.json``.

``DIR`` gets ``sweep.json`` (the spec and the sampled trials), ``runs/trial-NNN/`` (a finished
trial's complete run directory, as ``m2acd-train`` writes it; a stopped one: ``evals.json`` and
``stopped.json``), ``trials.csv`` and ``sweep.md`` (one row per trial), ``best.json``, and
Tune's own layout under ``DIR/ray`` (or ``--storage``).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import itertools
import json
import math
import os
import statistics
import sys

from m2acd._cli import USER_ERRORS, json_object
from pathlib import Path

from m2acd.agents.loop import DEFAULT_ENV_ID
from m2acd.preset import make_preset, write_preset

DISTRIBUTIONS = ("loguniform", "uniform", "randint", "choice")
SPEC_FORMAT = "m2acd-sweep-v1"
HIDDEN_ALIAS = "hidden"


@dataclasses.dataclass(frozen=True)
class Dim:
    """One dimension of a search space."""

    field: str
    """The name in the space file."""
    kind: str
    """One of :data:`DISTRIBUTIONS`."""
    args: tuple
    """``(low, high)`` for the continuous ones and ``randint``; the options for ``choice``."""
    target: str
    """``"agent"`` (an agent config field) or ``"env"`` (a task option)."""


def _agent_defaults(algo: str, preset: str) -> dict:
    from m2acd.agents import make_config

    return make_config(algo, preset).to_dict()


def _task_defaults() -> dict:
    from m2acd.envs.config import REWARD_KEYS, TASK_KEYS, default_task_config

    d = default_task_config()
    out = {k: d[k] for k in TASK_KEYS}
    out.update({k: d["reward"][k] for k in REWARD_KEYS})
    out["reward"] = d["reward"]["kind"]
    return out


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def parse_space(space, algo: str, preset: str = "default") -> list[Dim]:
    """Check a space (the parsed JSON) for ``algo``; ``ValueError`` naming the field otherwise."""
    if not isinstance(space, dict) or not space:
        raise ValueError("the space must be a non-empty JSON object: {\"field\": {\"distribution\": [...]}, ...}")
    agent = _agent_defaults(algo, preset)
    task = _task_defaults()
    dims = []
    for name, dist in space.items():
        if name == HIDDEN_ALIAS:
            target, default = "agent", int(agent["hidden_sizes"][0])
        elif name in agent:
            target, default = "agent", agent[name]
        elif name in task:
            target, default = "env", task[name]
        else:
            raise ValueError(f"space: unknown field {name!r}: neither a field of the {algo} agent config "
                             f"({', '.join(sorted(agent))}, or {HIDDEN_ALIAS!r}) nor a task option "
                             f"({', '.join(sorted(task))})")
        if not (isinstance(dist, dict) and len(dist) == 1):
            raise ValueError(f"space: {name}: expected one distribution, e.g. {{\"uniform\": [0.9, 0.99]}}, got {dist!r}")
        (kind, args), = dist.items()
        if kind not in DISTRIBUTIONS:
            raise ValueError(f"space: {name}: unknown distribution {kind!r}; choose one of {', '.join(DISTRIBUTIONS)}")
        if kind == "choice":
            if not isinstance(args, list) or not args:
                raise ValueError(f"space: {name}: choice needs a non-empty list of values")
            dims.append(Dim(name, kind, tuple(args), target))
            continue
        if not (isinstance(args, list) and len(args) == 2 and all(_number(a) for a in args) and args[0] < args[1]):
            raise ValueError(f"space: {name}: {kind} needs [low, high] with finite numbers, low < high; got {args!r}")
        if isinstance(default, bool) or not _number(default):
            raise ValueError(f"space: {name} is not numeric (default {default!r}); use choice")
        if kind == "randint" and not all(isinstance(a, int) for a in args):
            raise ValueError(f"space: {name}: randint needs integer bounds [low, high) , got {args!r}")
        if kind in ("uniform", "loguniform") and isinstance(default, int):
            raise ValueError(f"space: {name} is an integer field; use randint or choice, not {kind}")
        if kind == "loguniform" and args[0] <= 0:
            raise ValueError(f"space: {name}: loguniform needs 0 < low, got {args!r}")
        dims.append(Dim(name, kind, tuple(args), target))
    return dims


def sample_trials(dims: list[Dim], budget: int, seed: int = 0) -> list[dict]:
    """``budget`` points (field -> value) of the space, the same for the same ``seed``.

    A space of ``choice`` dimensions only is a finite grid: its points in order (a seeded subset
    when ``budget`` is smaller; ``ValueError`` when it is larger).
    """
    import numpy as np

    if budget < 1:
        raise ValueError(f"--budget must be >= 1, got {budget}")
    rng = np.random.default_rng([seed, 0x5EE9])
    if all(d.kind == "choice" for d in dims):
        grid = [dict(zip([d.field for d in dims], p)) for p in itertools.product(*[d.args for d in dims])]
        if budget > len(grid):
            raise ValueError(f"the space has {len(grid)} points only (choices); use --budget {len(grid)} or less")
        if budget < len(grid):
            keep = sorted(int(i) for i in rng.choice(len(grid), budget, replace=False))
            grid = [grid[i] for i in keep]
        return grid
    out = []
    for _ in range(budget):
        values = {}
        for d in dims:
            if d.kind == "choice":
                values[d.field] = d.args[int(rng.integers(len(d.args)))]
            elif d.kind == "randint":
                values[d.field] = int(rng.integers(d.args[0], d.args[1]))
            elif d.kind == "uniform":
                values[d.field] = float(rng.uniform(d.args[0], d.args[1]))
            else:
                values[d.field] = float(math.exp(rng.uniform(math.log(d.args[0]), math.log(d.args[1]))))
        out.append(values)
    return out


def split_values(values: dict, dims: list[Dim], algo: str, preset: str) -> tuple[dict, dict]:
    """A trial's values as (agent config overrides, env kwargs); ``hidden`` becomes ``hidden_sizes``."""
    targets = {d.field: d.target for d in dims}
    agent, env = {}, {}
    for k, v in values.items():
        if k == HIDDEN_ALIAS:
            depth = len(_agent_defaults(algo, preset)["hidden_sizes"])
            agent["hidden_sizes"] = [int(v)] * depth
        elif targets[k] == "agent":
            agent[k] = v
        else:
            env[k] = v
    return agent, env


def _check_trial(i: int, values: dict, algo: str, preset: str, agent: dict, env_id: str, env_kwargs: dict) -> None:
    from m2acd.agents import make_config

    try:
        make_config(algo, preset, **agent)
        if env_id.startswith("m2acd/"):
            from m2acd.envs.config import make_task_config

            make_task_config(**env_kwargs)
        else:
            from m2acd.agents.loop import make_vec_env

            make_vec_env(env_id, 1, env_kwargs).close()
    except (ValueError, TypeError) as e:
        raise ValueError(f"trial {i} {values}: {e}") from None


def _metric_key(metric: str) -> tuple[str, str]:
    from m2acd.distributed import METRICS

    if metric not in METRICS:
        raise ValueError(f"unknown --metric {metric!r}; choose one of {', '.join(METRICS)}")
    return METRICS[metric]


def trial_name(i: int) -> str:
    """``trial-NNN``: the folder of trial ``i`` under ``DIR/runs``."""
    return f"trial-{i:03d}"


def build_spec(args) -> dict:
    """The sweep spec from the CLI arguments: parsed space, sampled and validated trials."""
    from m2acd.agents import ALGORITHMS

    if args.algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {args.algo!r}; choose one of {sorted(ALGORITHMS)}")
    _metric_key(args.metric)
    try:
        space = json.loads(Path(args.space).read_text())
    except OSError as e:
        raise ValueError(f"cannot read the space file {args.space}: {e.strerror or e}") from None
    except ValueError as e:
        raise ValueError(f"the space file {args.space} is not JSON: {e}") from None
    for name in ("steps", "num_envs", "eval_episodes", "eval_interval", "checkpoint_interval"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name.replace('_', '-')} must be >= 1")
    if args.checkpoint_interval % args.eval_interval:
        raise ValueError("--checkpoint-interval must be a multiple of --eval-interval (every report carries an "
                         "evaluation)")
    dims = parse_space(space, args.algo, args.preset)
    points = sample_trials(dims, args.budget, args.search_seed)
    trials = []
    for i, values in enumerate(points):
        agent, env = split_values(values, dims, args.algo, args.preset)
        env_kwargs = {**args.env_kwargs, "reward": args.reward, **env}
        _check_trial(i, values, args.algo, args.preset, agent, args.env_id, env_kwargs)
        trials.append({"name": trial_name(i), "values": values, "agent": agent, "env_kwargs": env_kwargs})
    return {
        "format": SPEC_FORMAT, "algo": args.algo, "preset": args.preset, "space": space, "budget": args.budget,
        "steps": args.steps, "seed": args.seed, "search_seed": args.search_seed, "metric": args.metric,
        "scheduler": args.scheduler, "env_id": args.env_id, "num_envs": args.num_envs,
        "eval_interval": args.eval_interval, "eval_episodes": args.eval_episodes,
        "checkpoint_interval": args.checkpoint_interval, "trials": trials,
    }


def trial_config(spec: dict, trial: dict, tensorboard: bool = True):
    """The :class:`~m2acd.agents.loop.TrainConfig` of one trial of ``spec``."""
    from m2acd.agents.loop import TrainConfig

    return TrainConfig(
        algo=spec["algo"], preset=spec["preset"], overrides=dict(trial["agent"]), seed=spec["seed"],
        total_steps=spec["steps"], num_envs=spec["num_envs"], env_id=spec["env_id"],
        env_kwargs=dict(trial["env_kwargs"]), eval_interval=spec["eval_interval"],
        eval_episodes=spec["eval_episodes"], checkpoint_interval=spec["checkpoint_interval"], tensorboard=tensorboard,
    )


def _write_json(path: Path, obj) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=1) + "\n")
    os.replace(tmp, path)


def _trial_state(out: Path, spec: dict, trial: dict) -> dict:
    """What our layout says about one trial: status, evals, env steps reached."""
    run = out / "runs" / trial["name"]
    evals: list = []
    status = "missing"
    if (run / "result.json").is_file():
        status, evals = "finished", json.loads((run / "result.json").read_text())["evals"]
    elif (run / "evals.json").is_file():
        evals = json.loads((run / "evals.json").read_text())
        status = "stopped" if (run / "stopped.json").is_file() else "unfinished"
    return {"status": status, "evals": evals, "env_steps": evals[-1]["env_steps"] if evals else 0}


def best_trial(spec: dict, states: dict[str, dict]) -> dict | None:
    """The best trial that ran all its steps (see the module docstring), or ``None``."""
    key, mode = _metric_key(spec["metric"])
    sign = 1.0 if mode == "max" else -1.0
    ranked = []
    for i, t in enumerate(spec["trials"]):
        st = states[t["name"]]
        if st["status"] != "finished" or not st["evals"]:
            continue
        vals = [e[key] for e in st["evals"]]
        ranked.append((-sign * vals[-1], -sign * statistics.mean(vals[-3:]), i))
    if not ranked:
        return None
    return spec["trials"][min(ranked)[2]]


def write_report(out: Path) -> dict | None:
    """``trials.csv``, ``sweep.md`` and ``best.json`` from our layout in ``out`` alone (no Ray).

    Returns the best trial (``None`` when no trial finished; ``best.json`` is then not written).
    """
    spec_path = out / "sweep.json"
    try:
        spec = json.loads(spec_path.read_text())
    except (OSError, ValueError) as e:
        raise ValueError(f"{out} holds no sweep ({spec_path}: {e})") from None
    if spec.get("format") != SPEC_FORMAT:
        raise ValueError(f"{spec_path} is not an m2acd sweep spec")
    key, mode = _metric_key(spec["metric"])
    states = {t["name"]: _trial_state(out, spec, t) for t in spec["trials"]}
    best = best_trial(spec, states)
    fields = sorted({k for t in spec["trials"] for k in t["values"]})
    tmp = out / "trials.csv.tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["trial", *fields, "status", "env_steps", spec["metric"], "best"])
        for t in spec["trials"]:
            st = states[t["name"]]
            last = st["evals"][-1][key] if st["evals"] else ""
            w.writerow([t["name"], *[json.dumps(t["values"].get(k)) for k in fields], st["status"], st["env_steps"],
                        last, int(best is not None and t["name"] == best["name"])])
    os.replace(tmp, out / "trials.csv")
    lines = [f"# Sweep of {spec['algo']}: {len(spec['trials'])} trials of {spec['steps']} env steps, "
             f"scheduler {spec['scheduler']}, metric {spec['metric']} ({mode})", "",
             "| trial | " + " | ".join(fields) + f" | status | env steps | {spec['metric']} |",
             "|---|" + "---|" * (len(fields) + 3)]
    for t in spec["trials"]:
        st = states[t["name"]]
        last = f"{st['evals'][-1][key]:.3f}" if st["evals"] else "—"
        mark = " **best**" if best is not None and t["name"] == best["name"] else ""
        vals = " | ".join(_fmt(t["values"].get(k)) for k in fields)
        lines.append(f"| {t['name']}{mark} | {vals} | {st['status']} | {st['env_steps']} | {last} |")
    total = sum(st["env_steps"] for st in states.values())
    lines += ["", f"env steps trained in all: {total} (of {len(spec['trials']) * spec['steps']} without early stopping)"]
    (out / "sweep.md.tmp").write_text("\n".join(lines) + "\n")
    os.replace(out / "sweep.md.tmp", out / "sweep.md")
    if best is not None:
        st = states[best["name"]]
        write_preset(out / "best.json", make_preset(
            spec["algo"], best["agent"], best["env_kwargs"], preset=spec["preset"], env_id=spec["env_id"],
            source={"sweep": str(out), "trial": best["name"], "values": best["values"], "metric": spec["metric"],
                    "value": st["evals"][-1][key], "env_steps": st["env_steps"], "seed": spec["seed"]}))
    return best


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return json.dumps(v)


def run_sweep(spec: dict, out: Path, *, backend: str, address: str | None, cpus_per_run: float, max_failures: int,
              storage: str | None, grace_period: int | None, reduction_factor: float, tensorboard: bool,
              jobs: int) -> None:
    """Run the trials of ``spec`` (already written to ``out/sweep.json``) into ``out/runs``."""
    names = {t["name"]: t for t in spec["trials"]}

    def line(name: str, status: str, evals: list) -> None:
        key, _ = _metric_key(spec["metric"])
        last = f"{evals[-1][key]:.3f} at {evals[-1]['env_steps']} steps" if evals else "no evaluation"
        print(f"{name} {json.dumps(names[name]['values'])}: {status}, {spec['metric']} {last}", flush=True)

    if backend == "local":
        from m2acd.compare import finished_result

        todo = []
        for t in spec["trials"]:
            cfg = trial_config(spec, t, tensorboard)
            run = out / "runs" / t["name"]
            if finished_result(run, cfg) is None:
                todo.append((t["name"], dataclasses.asdict(cfg), str(run)))
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max(1, jobs), mp_context=mp.get_context("spawn")) as pool:
            for name, evals in pool.map(_local_trial, todo):
                line(name, "finished", evals)
        return
    from m2acd import distributed as dist

    dist.require_ray()
    key, mode = _metric_key(spec["metric"])
    specs = []
    from m2acd.compare import finished_result

    for t in spec["trials"]:
        cfg = trial_config(spec, t, tensorboard)
        run = out / "runs" / t["name"]
        if finished_result(run, cfg) is None:
            specs.append(dist.spec_for(t["name"], cfg, run, params=t["values"]))
    if not specs:
        return
    with dist.ray_session(address):
        scheduler = None
        if spec["scheduler"] == "asha":
            from ray.tune.schedulers import ASHAScheduler

            # not before the first evaluation after learning starts: earlier ones only measure the
            # untrained initial policy, so ASHA would stop trials on noise
            starts = int(_agent_defaults(spec["algo"], spec["preset"])["learning_starts"])
            grace = grace_period or min(spec["steps"], max(spec["eval_interval"], spec["steps"] // 4,
                                                           starts + spec["eval_interval"]))
            scheduler = ASHAScheduler(time_attr="env_steps", max_t=spec["steps"], grace_period=grace,
                                      reduction_factor=reduction_factor)
        dist.run_trials(specs, experiment="m2acd-sweep", storage=storage or out / "ray", cpus_per_run=cpus_per_run,
                        max_failures=max_failures, scheduler=scheduler, metric=spec["metric"], mode=mode,
                        on_done=lambda s, o: line(s.name, o["status"], o["evals"]))


def _local_trial(job: tuple) -> tuple[str, list]:
    """Worker of the local backend: train one trial to the end."""
    import shutil

    from m2acd.agents.loop import TrainConfig, train

    name, cfg, run = job
    shutil.rmtree(run, ignore_errors=True)
    res = train(TrainConfig(**cfg), run, progress=False, command="m2acd-sweep --backend local")
    return name, res.evals


def parser() -> argparse.ArgumentParser:
    """The ``m2acd-sweep`` argument parser."""
    p = argparse.ArgumentParser(prog="m2acd-sweep", description=__doc__.split("\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--algo", help="ddpg | td3 | darc | m2acd")
    p.add_argument("--space", metavar="FILE.json", help="field -> distribution (see the module docs)")
    p.add_argument("--budget", type=int, default=16, help="number of trials")
    p.add_argument("--steps", type=int, default=3000, help="env steps per trial (ASHA: at most)")
    p.add_argument("--scheduler", choices=["asha", "none"], default="asha")
    p.add_argument("--metric", default="eval_success", help="eval_success | eval_return | eval_final_distance_m")
    p.add_argument("--backend", choices=["ray", "local"], default="ray")
    p.add_argument("--out", help="sweep directory")
    p.add_argument("--report", metavar="DIR", help="only rewrite the report and best.json of the sweep in DIR")
    p.add_argument("--preset", choices=["default", "paper"], default="default", help="base agent config")
    p.add_argument("--seed", type=int, default=0, help="training seed of every trial")
    p.add_argument("--search-seed", type=int, default=0, help="seed of the sampling of the trials")
    p.add_argument("--reward", choices=["tsr", "dense", "sparse"], default="tsr")
    p.add_argument("--env-id", default=DEFAULT_ENV_ID)
    p.add_argument("--env-kwargs", type=json_object, default={}, metavar="JSON")
    p.add_argument("--num-envs", type=int, default=4)
    p.add_argument("--eval-interval", type=int, default=500)
    p.add_argument("--eval-episodes", type=int, default=100)
    p.add_argument("--checkpoint-interval", type=int, default=1000)
    p.add_argument("--grace-period", type=int, default=None, help="ASHA: first rung in env steps (default: steps/4, at least learning_starts + eval interval)")
    p.add_argument("--reduction-factor", type=float, default=2.0, help="ASHA: rung spacing and kept fraction 1/rf")
    p.add_argument("--address", default=None, metavar="auto|HOST:PORT", help="ray: join this running cluster")
    p.add_argument("--cpus-per-run", type=float, default=1, help="ray: CPUs reserved per trial")
    p.add_argument("--max-failures", type=int, default=2, help="ray: restarts of a trial whose worker died")
    p.add_argument("--storage", default=None, metavar="PATH", help="ray: Tune's storage (default OUT/ray)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="local: parallel processes")
    p.add_argument("--no-tensorboard", action="store_true")
    return p


def main(argv: list[str] | None = None) -> int:
    """The ``m2acd-sweep`` command line."""
    args = parser().parse_args(argv)
    try:
        if args.report:
            best = write_report(Path(args.report))
            print((Path(args.report) / "sweep.md").read_text())
            print(f"best: {best['name']} {json.dumps(best['values'])} -> {Path(args.report) / 'best.json'}" if best
                  else "no trial finished: no best.json")
            return 0
        missing = [f"--{n}" for n in ("algo", "space", "out") if not getattr(args, n)]
        if missing:
            raise ValueError(f"{', '.join(missing)} required (or --report DIR)")
        if args.backend == "ray":
            from m2acd.distributed import require_ray

            require_ray()
        elif args.scheduler != "none":
            raise ValueError("--backend local runs every trial to the end: use --scheduler none (ASHA needs ray)")
        if args.cpus_per_run <= 0 or args.max_failures < 0 or args.reduction_factor <= 1:
            raise ValueError("--cpus-per-run must be > 0, --max-failures >= 0, --reduction-factor > 1")
        if args.grace_period is not None and not 0 < args.grace_period <= args.steps:
            raise ValueError(f"--grace-period must be in [1, --steps = {args.steps}], got {args.grace_period}")
        spec = json.loads(json.dumps(build_spec(args)))
        out = Path(args.out)
        old = out / "sweep.json"
        if old.is_file():
            prev = json.loads(old.read_text())
            if {k: v for k, v in prev.items() if k != "scheduler"} != {k: v for k, v in spec.items() if k != "scheduler"}:
                raise ValueError(f"{out} holds another sweep (different settings); use another --out or remove it")
        _write_json(old, spec)
        run_sweep(spec, out, backend=args.backend, address=args.address, cpus_per_run=args.cpus_per_run,
                  max_failures=args.max_failures, storage=args.storage, grace_period=args.grace_period,
                  reduction_factor=args.reduction_factor, tensorboard=not args.no_tensorboard, jobs=args.jobs)
        best = write_report(out)
    except USER_ERRORS as e:
        print(f"m2acd-sweep: error: {e}", file=sys.stderr)
        return 2
    print((out / "sweep.md").read_text())
    if best is None:
        print("m2acd-sweep: error: no trial ran all its steps; no best.json", file=sys.stderr)
        return 1
    print(f"best: {best['name']} {json.dumps(best['values'])} -> {out / 'best.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
