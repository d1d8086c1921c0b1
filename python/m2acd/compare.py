"""``m2acd-compare``: train several algorithms × seeds × rewards and write the paper-style report.

``m2acd-compare --algos ddpg td3 darc m2acd --seeds 0 1 2 3 4 --steps N --out report/`` runs
every (algorithm, reward, seed) — TSR for all, plus dense for M2ACD (``--dense-for``) — in
parallel worker processes (``--backend local``: ``--jobs``, one per core by default, one torch
thread each) or as Ray Tune trials (``--backend ray``, on this machine or a cluster joined with
``--address``; :mod:`m2acd.distributed`). Both run the same training loop on the same configs,
so a run's curve is the same bit for bit under either. Each run lives in
``out/runs/<algo>-<reward>-s<seed>/`` (a finished one with the same settings is reused), and
``out`` gets:

* ``curves.csv`` — every evaluation: algo, reward, seed, env_steps, success_rate, mean_return, …
* ``summary.csv`` — per run: env steps to first ≥ 95 % eval success, final success, training
  wall-clock, time per training episode, and the *mutation of success rate* (paper Table 4):
  whether eval success ever drops by more than 10 points after first reaching 100 %
  (empty when it never reached 100 %).
* ``table4.md`` — per algorithm/reward medians over seeds, in the layout of Table 4.
* ``fig8_9_success.png`` / ``fig8_9_return.png`` — eval success and return vs env steps, mean ±
  std over seeds (Fig. 8–9); ``tsr_vs_dense.png`` — M2ACD with TSR vs dense reward (when M2ACD ran).
* ``fig12_13_smoothness.png`` — a few planned TCP paths of the first M2ACD policy, raw vs
  NURBS-smoothed (Fig. 12–13), when the NURBS engine is available in the Python module.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import os
import statistics
import sys

from m2acd._cli import USER_ERRORS, json_object
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from m2acd.agents import ALGORITHMS
from m2acd.agents.loop import DEFAULT_ENV_ID

#: ``tcp_x, tcp_y, tcp_z`` (m, base frame) in the 26-dim observation.
TCP_SLICE = slice(14, 17)


def steps_to(evals: list[dict], level: float) -> int | None:
    """Env steps of the first evaluation with success ≥ ``level`` (None if none)."""
    for e in evals:
        if e["success_rate"] >= level:
            return int(e["env_steps"])
    return None


def mutation(evals: list[dict], drop: float = 0.10) -> bool | None:
    """Table 4: after first reaching 100 % success, does it ever fall below 100 % − ``drop``?
    ``None`` when it never reached 100 %."""
    rates = [e["success_rate"] for e in evals]
    if 1.0 not in rates:
        return None
    first = rates.index(1.0)
    return any(r < 1.0 - drop for r in rates[first:])


def job_config(job: dict):
    """The :class:`~m2acd.agents.loop.TrainConfig` of one (algo, reward, seed) job dict."""
    from m2acd.agents.loop import TrainConfig

    return TrainConfig(
        algo=job["algo"], seed=job["seed"], total_steps=job["steps"], num_envs=job["num_envs"], env_id=job["env_id"],
        env_kwargs={**job["env_kwargs"], "reward": job["reward"]}, eval_interval=job["eval_interval"],
        eval_episodes=job["eval_episodes"], checkpoint_interval=job.get("checkpoint_interval") or max(job["steps"], 1),
        tensorboard=False, preset=job.get("preset", "default"), overrides=job.get("overrides", {}),
    )


def job_name(job: dict) -> str:
    """``<algo>-<reward>-s<seed>``: the run's folder under ``<out>/runs``."""
    return f"{job['algo']}-{job['reward']}-s{job['seed']}"


#: TrainConfig fields that do not change a run's curve (ignored when reusing a finished run).
_NOT_CURVE = ("tensorboard", "log_interval")


def finished_result(run_dir: Path, cfg) -> dict | None:
    """``result.json`` of the finished run in ``run_dir`` if it was trained with ``cfg``.

    ``None`` when there is no finished run; ``ValueError`` when there is one of another config
    (reusing it would mix curves of different settings in one report).
    """
    if not (run_dir / "result.json").is_file():
        return None
    want = json.loads(json.dumps(dataclasses.asdict(cfg)))
    try:
        have = json.loads((run_dir / "run.json").read_text())["train"]
    except (OSError, ValueError, KeyError):
        have = None
    if have is not None:
        diff = sorted(k for k in want if k not in _NOT_CURVE and have.get(k, want[k]) != want[k])
        if diff:
            raise ValueError(f"{run_dir} holds a finished run with other settings ({', '.join(diff)}: "
                             f"{[have.get(k) for k in diff]} vs {[want[k] for k in diff]}); use another --out or remove it")
    return json.loads((run_dir / "result.json").read_text())


def summarize(job: dict, run_dir: Path, res: dict) -> dict:
    """The report row of one finished run from its ``result.json`` dict ``res``."""
    evals = res["evals"]
    return {
        "algo": job["algo"], "reward": job["reward"], "seed": job["seed"], "run_dir": str(run_dir),
        "steps_to_95": steps_to(evals, 0.95), "steps_to_99": steps_to(evals, 0.99),
        "final_success": evals[-1]["success_rate"], "train_wall_s": res["train_wall_s"],
        "time_per_episode_s": res["train_time_per_episode_s"], "mutation": mutation(evals), "evals": evals,
    }


def run_one(job: dict) -> dict:
    """Train one (algo, reward, seed) run; returns its summary and eval curve (worker process)."""
    import torch

    from m2acd.agents.loop import train

    torch.set_num_threads(1)
    cfg = job_config(job)
    run_dir = Path(job["out"]) / "runs" / job_name(job)
    res = finished_result(run_dir, cfg)
    if res is None:  # not finished earlier (else: reuse)
        import shutil

        shutil.rmtree(run_dir, ignore_errors=True)
        r = train(cfg, run_dir, progress=False, command="m2acd-compare")
        res = json.loads((run_dir / "result.json").read_text())
        del r
    return summarize(job, run_dir, res)


def check_jobs(jobs: list[dict]) -> None:
    """``ValueError`` for any job whose training or agent config is invalid, or whose folder holds
    a finished run of other settings — before anything runs."""
    from m2acd.agents import make_config

    for job in jobs:
        cfg = job_config(job)
        cfg.validate()
        make_config(cfg.algo, cfg.preset, **cfg.overrides)
        finished_result(Path(job["out"]) / "runs" / job_name(job), cfg)


def _line(r: dict) -> str:
    return (f"{r['algo']:>5} {r['reward']:>6} seed {r['seed']}: 95% at {r['steps_to_95']}, final "
            f"{r['final_success']:.3f}, {r['train_wall_s']:.1f} s")


def run_ray(jobs: list[dict], *, address: str | None, cpus_per_run: float, max_failures: int,
            storage: str | None) -> list[dict]:
    """The jobs as Ray Tune trials (see :mod:`m2acd.distributed`); same rows as :func:`run_one`."""
    from m2acd import distributed as dist

    dist.require_ray()
    out = Path(jobs[0]["out"]) if jobs else Path(".")
    rows: dict[str, dict] = {}
    todo = []
    for job in jobs:
        run_dir = out / "runs" / job_name(job)
        cfg = job_config(job)
        res = finished_result(run_dir, cfg)
        if res is not None:
            rows[job_name(job)] = summarize(job, run_dir, res)
        else:
            todo.append(dist.spec_for(job_name(job), cfg, run_dir))
    by_name = {job_name(j): j for j in jobs}

    def done(spec, outcome):
        if outcome["status"] == "finished":
            res = json.loads((Path(spec.dest) / "result.json").read_text())
            rows[spec.name] = summarize(by_name[spec.name], Path(spec.dest), res)
            dist.print_line(_line(rows[spec.name]))
        else:
            dist.print_line(f"{spec.name}: {outcome['status']} {outcome.get('error', '')}".rstrip())

    if todo:
        with dist.ray_session(address):
            outcomes = dist.run_trials(todo, experiment="m2acd-compare", storage=storage or out / "ray",
                                       cpus_per_run=cpus_per_run, max_failures=max_failures, on_done=done)
        failed = [n for n, o in outcomes.items() if o["status"] != "finished"]
        if failed:
            raise RuntimeError(f"{len(failed)} run(s) did not finish under Ray: {', '.join(sorted(failed))} "
                               f"(Tune's logs are under {storage or out / 'ray'})")
    return [rows[job_name(j)] for j in jobs]


def _median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def write_report(results: list[dict], out: Path, eval_interval: int) -> None:
    """CSV files, Table 4 and the figures from finished runs."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "curves.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["algo", "reward", "seed", "env_steps", "success_rate", "mean_return", "mean_final_distance_m",
                    "train_wall_s"])
        for r in results:
            for e in r["evals"]:
                w.writerow([r["algo"], r["reward"], r["seed"], e["env_steps"], e["success_rate"], e["mean_return"],
                            e["mean_final_distance_m"], round(e["train_wall_s"], 3)])
    keys = ["algo", "reward", "seed", "steps_to_95", "steps_to_99", "final_success", "train_wall_s",
            "time_per_episode_s", "mutation"]
    with open(out / "summary.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for r in results:
            w.writerow(["" if r[k] is None else r[k] for k in keys])
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in results:
        groups.setdefault((r["algo"], r["reward"]), []).append(r)
    lines = ["| Algorithm | Reward | Seeds | Env steps to 95 % (median) | Final success (median) | Train wall (s, median) "
             "| Time (s/episode) | Mutation of success rate |", "|---|---|---|---|---|---|---|---|"]
    for (algo, reward), rs in sorted(groups.items()):
        muts = [r["mutation"] for r in rs]
        mut = "✓" if any(m is True for m in muts) else ("×" if any(m is False for m in muts) else "n/a (never 100 %)")
        never = sum(r["steps_to_95"] is None for r in rs)
        s95 = _median([r["steps_to_95"] for r in rs])
        lines.append(
            f"| {algo} | {reward} | {len(rs)} | {s95 if s95 is not None else 'never'}{f' ({never} never)' if never else ''} "
            f"| {_median([r['final_success'] for r in rs]):.3f} | {_median([r['train_wall_s'] for r in rs]):.1f} "
            f"| {_median([r['time_per_episode_s'] for r in rs]):.3f} | {mut} |"
        )
    (out / "table4.md").write_text("\n".join(lines) + "\n")
    _plots(groups, out, eval_interval)


def _curve(rs: list[dict], key: str, eval_interval: int):
    import numpy as np

    by_step: dict[int, list[float]] = {}
    for r in rs:
        for e in r["evals"]:
            step = int(round(e["env_steps"] / eval_interval) * eval_interval) if eval_interval else e["env_steps"]
            by_step.setdefault(step, []).append(e[key])
    steps = sorted(by_step)
    mean = np.array([np.mean(by_step[s]) for s in steps])
    std = np.array([np.std(by_step[s]) for s in steps])
    return np.array(steps), mean, std


def _plots(groups, out: Path, eval_interval: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for key, fname, ylabel in (("success_rate", "fig8_9_success.png", "eval success rate"),
                               ("mean_return", "fig8_9_return.png", "eval mean return")):
        fig, ax = plt.subplots(figsize=(7, 4.2))
        for (algo, reward), rs in sorted(groups.items()):
            if reward != "tsr":
                continue
            x, m, s = _curve(rs, key, eval_interval)
            ax.plot(x, m, label=algo.upper())
            ax.fill_between(x, m - s, m + s, alpha=0.2)
        ax.set_xlabel("env steps")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{ylabel} (TSR), mean ± std over seeds")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / fname, dpi=120)
        plt.close(fig)
    m2acd_groups = [(reward, rs) for (algo, reward), rs in sorted(groups.items()) if algo == "m2acd"]
    if not m2acd_groups:  # no M2ACD among the algorithms: no figure (an empty one before)
        return
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for reward, rs in m2acd_groups:
        x, m, s = _curve(rs, "success_rate", eval_interval)
        ax.plot(x, m, label=f"M2ACD, {reward}")
        ax.fill_between(x, m - s, m + s, alpha=0.2)
    ax.set_xlabel("env steps")
    ax.set_ylabel("eval success rate")
    ax.set_title("M2ACD: TSR vs dense reward (mean ± std over seeds)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "tsr_vs_dense.png", dpi=120)
    plt.close(fig)


def smoothness_figure(policy_dir: str, out: Path, n_paths: int = 4) -> str:
    """Fig. 12–13: a few planned TCP paths, raw vs NURBS; returns a status line."""
    import numpy as np

    from m2acd.agents.loop import make_vec_env
    from m2acd.evaluate import TEST_SEED_BASE
    from m2acd.export import load_policy

    try:
        from m2acd import nurbs

        if not hasattr(nurbs._native, "nurbs_smooth_keypoints"):
            raise ImportError("m2acd._native lacks the NURBS bindings")
    except ImportError as e:
        return f"skipped Fig. 12-13: no NURBS smoothing in the Python module ({e})"
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pol = load_policy(policy_dir)
    env = make_vec_env(pol.meta["env"]["id"], n_paths, pol.meta["env"]["kwargs"])
    obs, _ = env.reset(seed=TEST_SEED_BASE)
    paths = [[o[TCP_SLICE].copy()] for o in obs]
    done = np.zeros(n_paths, bool)
    while not done.all():
        obs, _, te, tr, _ = env.step(pol.act(obs))
        for i in np.flatnonzero(~done):
            paths[i].append(obs[i, TCP_SLICE].copy())  # NEXT_STEP: the ending step still returns the final obs
        done |= te | tr
    env.close()
    fig = plt.figure(figsize=(10, 8))
    metrics = []
    for i, p in enumerate(paths):
        raw = np.asarray(p, np.float64)
        curve = nurbs.smooth_keypoints(raw, 11)  # the paper's 11 critical points
        sm = np.asarray(curve.sample_by_arc_length(200))
        m = nurbs.compare_smoothness(raw, curve)
        metrics.append(m)
        ax = fig.add_subplot(2, 2, i + 1, projection="3d")
        ax.plot(*raw.T, "o-", ms=2, label="M2ACD without NURBS")
        ax.plot(*sm.T, "-", label="M2ACD with NURBS")
        g1 = m.get("g1_improvement_percent")
        ax.set_title(f"path {i + 1}: G1 {m['g1_raw']:.3f} -> {m['g1_smoothed']:.3f}"
                     + (f" ({g1:.0f} %)" if g1 is not None else ""), fontsize=8)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fig12_13_smoothness.png", dpi=110)
    plt.close(fig)
    (out / "smoothness.json").write_text(json.dumps(metrics, indent=1, default=float))
    return "wrote fig12_13_smoothness.png and smoothness.json"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="m2acd-compare", description=__doc__.split("\n")[0])
    p.add_argument("--algos", nargs="+", default=["ddpg", "td3", "darc", "m2acd"], choices=sorted(ALGORITHMS))
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    p.add_argument("--steps", type=int, default=5000)
    p.add_argument("--rewards", nargs="+", default=["tsr"], choices=["tsr", "dense", "sparse"],
                   help="rewards for every algorithm")
    p.add_argument("--dense-for", nargs="*", default=["m2acd"], choices=sorted(ALGORITHMS),
                   help="algorithms also run with the dense reward")
    p.add_argument("--num-envs", type=int, default=4)
    p.add_argument("--eval-interval", type=int, default=500)
    p.add_argument("--eval-episodes", type=int, default=200)
    p.add_argument("--env-id", default=DEFAULT_ENV_ID)
    p.add_argument("--env-kwargs", type=json_object, default={}, metavar="JSON")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override one agent hyperparameter of every run (JSON value), e.g. --set batch_size=256")
    p.add_argument("--checkpoint-interval", type=int, default=2000,
                   help="env steps between checkpoints (each resets the sub-envs; as m2acd-train); a Ray trial "
                        "whose worker dies resumes from its last one")
    p.add_argument("--backend", choices=["local", "ray"], default="local",
                   help="local: a pool of --jobs processes; ray: one Ray Tune trial per run")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel worker processes (local)")
    p.add_argument("--address", default=None, metavar="auto|HOST:PORT",
                   help="ray: join this running cluster (default: start a local Ray sized to this machine)")
    p.add_argument("--cpus-per-run", type=float, default=1, help="ray: CPUs reserved per trial (torch stays at 1 thread)")
    p.add_argument("--max-failures", type=int, default=2, help="ray: restarts of a trial whose worker died")
    p.add_argument("--storage", default=None, metavar="PATH",
                   help="ray: Tune's storage (default OUT/ray; on a cluster a path every node sees, e.g. NFS)")
    p.add_argument("--out", default="report")
    args = p.parse_args(argv)
    for name in ("steps", "num_envs", "eval_episodes", "jobs", "checkpoint_interval"):
        if getattr(args, name) < 1:
            print(f"m2acd-compare: error: --{name.replace('_', '-')} must be >= 1", file=sys.stderr)
            return 2
    if args.cpus_per_run <= 0 or args.max_failures < 0:
        print("m2acd-compare: error: --cpus-per-run must be > 0 and --max-failures >= 0", file=sys.stderr)
        return 2
    overrides = {}
    for item in args.set:
        key, sep, val = item.partition("=")
        if not sep:
            print(f"m2acd-compare: error: --set needs FIELD=VALUE, got {item!r}", file=sys.stderr)
            return 2
        try:
            overrides[key.strip()] = json.loads(val)
        except ValueError:
            overrides[key.strip()] = val
    out = Path(args.out)
    jobs = []
    for algo in args.algos:
        rewards = list(args.rewards) + (["dense"] if algo in args.dense_for and "dense" not in args.rewards else [])
        for reward in rewards:
            for seed in args.seeds:
                jobs.append(dict(algo=algo, reward=reward, seed=seed, steps=args.steps, num_envs=args.num_envs,
                                 env_id=args.env_id, env_kwargs=args.env_kwargs, eval_interval=args.eval_interval,
                                 eval_episodes=args.eval_episodes, checkpoint_interval=args.checkpoint_interval,
                                 overrides=overrides, out=str(out)))
    results = []
    try:
        check_jobs(jobs)
        if args.backend == "ray":
            results = run_ray(jobs, address=args.address, cpus_per_run=args.cpus_per_run,
                              max_failures=args.max_failures, storage=args.storage)
        elif args.jobs > 1:
            import multiprocessing as mp

            with ProcessPoolExecutor(args.jobs, mp_context=mp.get_context("spawn")) as pool:
                for r in pool.map(run_one, jobs):
                    print(_line(r), flush=True)
                    results.append(r)
        else:
            for j in jobs:
                results.append(run_one(j))
    except USER_ERRORS as e:  # bad settings, a reused run of other settings, Ray missing
        print(f"m2acd-compare: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:  # runs that failed under Ray
        print(f"m2acd-compare: error: {e}", file=sys.stderr)
        return 1
    write_report(results, out, args.eval_interval)
    m2 = [r for r in results if r["algo"] == "m2acd" and r["reward"] == "tsr"]
    if m2:
        print(smoothness_figure(str(Path(m2[0]["run_dir"]) / "policy"), out))
    print((out / "table4.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
