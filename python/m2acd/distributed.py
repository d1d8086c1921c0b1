"""Ray Tune as the distributed backend of ``m2acd-compare --backend ray`` and ``m2acd-sweep``.

Every training run is one Tune trial of the function trainable :func:`trainable`. It runs
:func:`m2acd.agents.loop.train` — the very loop of the local backend, with the same
:class:`~m2acd.agents.loop.TrainConfig` — in a scratch directory of whatever node Ray puts it
on, and calls ``tune.report`` after every evaluation (metrics: ``env_steps``, ``eval_success``,
``eval_return``, ``eval_final_distance_m``) and every mid-run checkpoint (a Tune checkpoint of
the run directory: ``checkpoint/``, ``run.json``, ``evals.json``). When a trial's worker dies,
Tune starts it again (``FailureConfig(max_failures)``) with its last reported checkpoint, and the
loop resumes from it bit for bit, as ``m2acd-train --resume`` does (every checkpoint resets all
sub-envs, so no env state is lost). A finished trial reports the whole run directory (policy,
``result.json``, TensorBoard logs) as its final checkpoint; the driver copies it into our own
layout (the trial's ``dest``), while Tune keeps its own under ``storage``.

Ray is optional (``pip install 'm2acd[distributed]'``); :func:`require_ray` turns its absence
into a :class:`RayUnavailableError` (a ``ValueError``) that says so. Nothing here imports Ray at
module level.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import shutil
import signal
import sys
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

INSTALL_HINT = "install the optional extra: pip install 'm2acd[distributed]' (Ray Tune, ray[tune])"

#: Tune metric name -> (key of an evaluation record, Tune mode).
METRICS: dict[str, tuple[str, str]] = {
    "eval_success": ("success_rate", "max"),
    "eval_return": ("mean_return", "max"),
    "eval_final_distance_m": ("mean_final_distance_m", "min"),
}


class RayUnavailableError(ValueError):
    """``--backend ray`` without Ray installed."""


def require_ray():
    """The ``ray`` module with ``ray.tune`` importable; :class:`RayUnavailableError` otherwise."""
    try:
        import ray
        import ray.tune  # noqa: F401
    except ImportError as e:
        raise RayUnavailableError(f"the Ray backend needs Ray Tune, which is not installed ({e}); {INSTALL_HINT}") from None
    return ray


@contextlib.contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None) -> Iterator[None]:
    """Ray for the duration of the ``with`` block.

    An already initialised Ray (a test fixture, a notebook) is used as it is and left running.
    Otherwise ``address`` (``"auto"`` or ``HOST:PORT``) joins a running cluster (``ray start
    --head`` / ``ray start --address=...``); without it a local instance with ``num_cpus`` CPUs
    (default: all of this machine's) and no dashboard is started. Whatever was started here is
    shut down at the end, also on errors.
    """
    ray = require_ray()
    if ray.is_initialized():
        yield
        return
    kwargs: dict = {"include_dashboard": False, "log_to_driver": True, "configure_logging": True,
                    "logging_level": "warning"}
    if address:
        if num_cpus is not None:
            raise ValueError("num_cpus is set by the cluster's `ray start`, not when joining it with --address")
        try:
            ray.init(address=address, **kwargs)
        except ConnectionError as e:
            raise ValueError(f"cannot join the Ray cluster at {address!r}: {e}") from None
    else:
        ray.init(num_cpus=num_cpus or os.cpu_count() or 1, **kwargs)
    try:
        yield
    finally:
        ray.shutdown()


@dataclass
class TrialSpec:
    """One training run for :func:`run_trials`."""

    name: str
    """Unique name (the Tune trial's ``name`` parameter and the progress line)."""
    train: dict
    """``dataclasses.asdict`` of its :class:`~m2acd.agents.loop.TrainConfig`."""
    dest: str
    """Our run directory: the finished run is copied there."""
    params: dict = field(default_factory=dict)
    """Shown with the trial (e.g. a sweep's sampled values); no effect on training."""
    fault_kill_marker: str | None = None
    """Fault injection for tests only: when set and the file does not exist yet, the trial
    creates it and SIGKILLs its own worker at its second evaluation after its first checkpoint."""


def _metrics(rec: dict | None, env_steps: int, finished: bool) -> dict:
    out: dict = {"env_steps": int(env_steps), "finished": finished}
    for name, (key, _mode) in METRICS.items():  # NaN before the first evaluation (Tune wants the keys)
        out[name] = float(rec[key]) if rec is not None else float("nan")
    if rec is not None:
        out["eval"] = dict(rec)
    return out


def trainable(config: dict, specs: dict | None = None) -> None:
    """The Tune function trainable of one :class:`TrialSpec` (``config["name"]`` picks it from ``specs``).

    Every start is logged in the run's ``attempts.json`` (``resumed_from_env_steps``: 0 for a
    fresh start, else the checkpoint Tune handed back after a failure).
    """
    from ray import tune

    from m2acd.agents.checkpoint import has_checkpoint
    from m2acd.agents.loop import TrainConfig, train

    spec: TrialSpec = (specs or {})[config["name"]]
    cfg = TrainConfig(**spec.train)
    work = Path(tempfile.mkdtemp(prefix=f"m2acd-{spec.name}-"))
    try:
        resume = False
        ckpt = tune.get_checkpoint()
        if ckpt is not None:  # a restart after a failure: continue from the last reported checkpoint
            ckpt.to_directory(str(work))
            resume = has_checkpoint(work / "checkpoint")
        attempts = json.loads((work / "attempts.json").read_text()) if (work / "attempts.json").is_file() else []
        start = json.loads((work / "checkpoint" / "checkpoint.json").read_text())["env_steps"] if resume else 0
        attempts.append({"resumed_from_env_steps": int(start), "pid": os.getpid()})
        _write_json(work / "attempts.json", attempts)
        last: dict = {"eval": None}
        fault = {"armed": False, "reports": 0}

        def report(ev: dict) -> None:
            if ev["eval"] is not None:
                last["eval"] = ev["eval"]
            if ev["env_steps"] >= cfg.total_steps:  # the final report below covers the last iteration
                return
            metrics = _metrics(last["eval"], ev["env_steps"], False)
            if ev["checkpoint"]:
                tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(str(work)))
                if spec.fault_kill_marker and not os.path.exists(spec.fault_kill_marker):
                    fault["armed"] = True
                return
            if fault["armed"]:
                # second report after the checkpoint: Tune has long registered it by then
                fault["reports"] += 1
                if fault["reports"] >= 2:
                    Path(spec.fault_kill_marker).touch()
                    os.kill(os.getpid(), signal.SIGKILL)
            tune.report(metrics)

        result = train(None if resume else cfg, work, resume=resume, progress=False,
                       command=f"m2acd distributed trial {spec.name}", on_report=report)
        tune.report(_metrics(result.final or None, result.env_steps, True),
                    checkpoint=tune.Checkpoint.from_directory(str(work)))
    finally:
        shutil.rmtree(work, ignore_errors=True)


def install_dir(src: str | Path, dest: str | Path) -> None:
    """Copy the directory ``src`` to ``dest`` via a temporary sibling and a rename."""
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = dest.with_name(f".{dest.name}.tmp-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(src, tmp)
    shutil.rmtree(dest, ignore_errors=True)
    os.replace(tmp, dest)


def _write_json(path: Path, obj) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=1) + "\n")
    os.replace(tmp, path)


def run_trials(specs: list[TrialSpec], *, experiment: str, storage: str | Path, cpus_per_run: float = 1,
               max_failures: int = 2, scheduler=None, metric: str | None = None, mode: str | None = None,
               on_done: Callable[[TrialSpec, dict], None] | None = None, verbose: int = 1) -> dict[str, dict]:
    """Run ``specs`` as Tune trials (inside :func:`ray_session`); returns name -> outcome.

    An outcome is ``{"status": "finished" | "stopped" | "error", "evals": [...], "error": str}``:
    ``finished`` trials are in their ``dest`` (the complete run directory); ``stopped`` ones (by
    the ``scheduler``, e.g. ASHA) get ``dest/evals.json`` with what they reported and
    ``dest/stopped.json``; ``error`` ones failed more than ``max_failures`` times.
    ``on_done(spec, outcome)`` is called as each trial ends (progress lines).
    """
    require_ray()
    from ray import tune

    if not specs:
        return {}
    by_name = {s.name: s for s in specs}
    if len(by_name) != len(specs):
        raise ValueError("trial names must be unique")
    outcomes: dict[str, dict] = {}

    class _Collector(tune.Callback):
        """Keeps each trial's reported evaluations and latest checkpoint; installs finished runs."""

        def __init__(self) -> None:
            self.evals: dict[str, dict[int, dict]] = {}
            self.ckpt: dict[str, object] = {}
            self.finished: dict[str, bool] = {}

        def on_trial_result(self, iteration, trials, trial, result, **info):
            name = trial.config["name"]
            rec = result.get("eval")
            if isinstance(rec, dict):
                self.evals.setdefault(name, {})[int(rec["env_steps"])] = rec
            self.finished[name] = bool(result.get("finished"))

        def on_checkpoint(self, iteration, trials, trial, checkpoint, **info):
            self.ckpt[trial.config["name"]] = checkpoint

        def _evals(self, name: str) -> list[dict]:
            return [v for _, v in sorted(self.evals.get(name, {}).items())]

        def on_trial_complete(self, iteration, trials, trial, **info):
            name = trial.config["name"]
            spec = by_name[name]
            evals = self._evals(name)
            if self.finished.get(name) and name in self.ckpt:
                with tempfile.TemporaryDirectory(prefix="m2acd-fetch-") as tmp:
                    self.ckpt[name].to_directory(tmp)
                    install_dir(tmp, spec.dest)
                out = {"status": "finished", "evals": evals}
            else:
                dest = Path(spec.dest)
                shutil.rmtree(dest, ignore_errors=True)
                _write_json(dest / "evals.json", evals)
                _write_json(dest / "stopped.json", {"env_steps": evals[-1]["env_steps"] if evals else 0,
                                                    "reason": "stopped early by the Tune scheduler"})
                out = {"status": "stopped", "evals": evals}
            outcomes[name] = out
            if on_done:
                on_done(spec, out)

        def on_trial_error(self, iteration, trials, trial, **info):
            name = trial.config["name"]
            out = {"status": "error", "evals": self._evals(name), "error": str(getattr(trial, "error_file", ""))}
            outcomes[name] = out
            if on_done:
                on_done(by_name[name], out)

    collector = _Collector()
    trainable_fn = tune.with_resources(tune.with_parameters(trainable, specs=by_name), {"cpu": cpus_per_run})
    tuner = tune.Tuner(
        trainable_fn,
        param_space={"name": tune.grid_search([s.name for s in specs])},
        tune_config=tune.TuneConfig(scheduler=scheduler, metric=metric, mode=mode, reuse_actors=False),
        run_config=tune.RunConfig(
            name=experiment, storage_path=str(storage) if "://" in str(storage) else str(Path(storage).resolve()),
            failure_config=tune.FailureConfig(max_failures=max_failures),
            checkpoint_config=tune.CheckpointConfig(num_to_keep=1),
            callbacks=[collector], verbose=verbose,
        ),
    )
    tuner.fit()
    for s in specs:  # anything the callbacks did not see (should not happen) counts as an error
        outcomes.setdefault(s.name, {"status": "error", "evals": [], "error": "no result from Tune"})
    return outcomes


def spec_for(name: str, cfg, dest: str | Path, **kw) -> TrialSpec:
    """A :class:`TrialSpec` for the :class:`~m2acd.agents.loop.TrainConfig` ``cfg``."""
    return TrialSpec(name=name, train=json.loads(json.dumps(dataclasses.asdict(cfg))), dest=str(dest), **kw)


def print_line(text: str) -> None:
    """One progress line on stdout, flushed (Tune's reporter writes in between)."""
    print(text, file=sys.stdout, flush=True)
