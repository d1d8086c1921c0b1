"""The training loop over a native vector env (Algorithm 1's outer loop), shared by all agents.

One iteration: every sub-env acts (uniform random during warm-up, then the agent's exploring
rule), the transitions of sub-envs that were not auto-resetting are stored (NEXT_STEP
autoreset: the step after a terminal one only resets and is not a transition), then
``updates_per_step`` gradient steps per stored transition are taken. Every ``eval_interval``
env steps the noiseless policy is evaluated on held-out episodes; every ``checkpoint_interval``
env steps the whole state (networks, targets, Adam, replay buffer, RNGs, counters) is saved
atomically and **all sub-envs are reset** with a seed derived from ``(seed, segment)``. That
reset happens whether or not anyone ever resumes, so a run resumed from a checkpoint continues
bit-for-bit like the uninterrupted run (the env's internal state never needs to be saved).

Env steps count stored transitions (summed over sub-envs).
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from m2acd.agents import ALGORITHMS, make_agent, make_config
from m2acd.agents.buffer import ReplayBuffer
from m2acd.agents.checkpoint import CheckpointError, has_checkpoint, load_checkpoint, save_checkpoint
from m2acd.agents.core import Agent, scale_action
from m2acd.agents.evaluation import EVAL_SEED_BASE, EvalResult, evaluate

DEFAULT_ENV_ID = "m2acd/SCR3Reach-v0"
CHECKPOINT_FORMAT = "m2acd-train-checkpoint-v1"


@dataclass
class TrainConfig:
    """What a training run is (everything but the agent's hyperparameters)."""

    algo: str = "m2acd"
    """``ddpg`` | ``td3`` | ``darc`` | ``m2acd``."""
    preset: str = "default"
    """Agent hyperparameter preset: ``default`` (tuned) or ``paper`` (Table 1)."""
    overrides: dict = field(default_factory=dict)
    """Agent config fields overriding the preset."""
    seed: int = 0
    """Seed of networks, exploration, minibatches and training episodes (0 ≤ seed < 2^20)."""
    total_steps: int = 5000
    """Env transitions to collect (summed over sub-envs)."""
    num_envs: int = 4
    """Sub-envs of the training vector env."""
    env_id: str = DEFAULT_ENV_ID
    """Gymnasium id (``module:id`` imports the module first)."""
    env_kwargs: dict = field(default_factory=dict)
    """Keyword arguments of the env (e.g. ``reward``, ``max_target_distance_m``)."""
    eval_interval: int = 1000
    """Env steps between evaluations (0: only at the end)."""
    eval_episodes: int = 200
    """Held-out episodes per evaluation."""
    eval_num_envs: int = 50
    """Sub-envs of the evaluation vector env."""
    checkpoint_interval: int = 2000
    """Env steps between checkpoints (each also resets all training sub-envs)."""
    torch_threads: int = 1
    """``torch.set_num_threads`` (1 is fastest for these small MLPs on 2 cores)."""
    log_interval: int = 250
    """Gradient steps between TensorBoard loss scalars."""
    tensorboard: bool = True
    """Write TensorBoard scalars under ``<run>/tb``."""

    def validate(self) -> None:
        """Raise ``ValueError`` for out-of-range settings."""
        if self.algo not in ALGORITHMS:
            raise ValueError(f"unknown algorithm {self.algo!r}; choose one of {sorted(ALGORITHMS)}")
        if not (0 <= self.seed < 1 << 20):
            raise ValueError(f"seed must be in [0, 2^20), got {self.seed}")
        for name in ("total_steps", "num_envs", "eval_episodes", "eval_num_envs", "checkpoint_interval", "torch_threads",
                     "log_interval"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.eval_interval < 0:
            raise ValueError("eval_interval must be >= 0")


@dataclass
class TrainResult:
    """What :func:`train` returns (also written to ``<run>/result.json``)."""

    env_steps: int
    episodes: int
    updates: int
    train_wall_s: float
    """Wall-clock spent outside evaluation (s)."""
    eval_wall_s: float
    evals: list[dict]
    """Every evaluation: ``{"env_steps", "train_wall_s", "train_episodes", **EvalResult}`` (its
    ``episodes`` are the evaluation's, ``train_episodes`` the training episodes ended so far)."""
    final: dict
    """The last evaluation."""
    policy_dir: str
    train_episode_returns: list[float]
    train_time_per_episode_s: float
    """Training wall-clock divided by finished training episodes."""


def train_reset_seed(seed: int, segment: int) -> int:
    """Seed of the training vector env's ``reset`` for ``segment`` (< EVAL_SEED_BASE − 2^16)."""
    s = np.random.SeedSequence([seed, segment, 0x5EED]).generate_state(1, np.uint32)[0]
    return int(s) % (EVAL_SEED_BASE - (1 << 16))


def make_vec_env(env_id: str, num_envs: int, env_kwargs: dict):
    """``gymnasium.make_vec`` with the native vector entry point; m2acd ids import ``m2acd.envs``."""
    import gymnasium as gym

    if not isinstance(env_kwargs, dict):
        raise ValueError(f"env kwargs: expected a JSON object, got {env_kwargs!r}")
    if env_id.startswith("m2acd/"):
        import m2acd.envs  # noqa: F401  (registers the ids)
    module, colon, key = env_id.rpartition(":")  # gymnasium's `module:EnvName-v0` imports `module`
    if colon:
        import importlib

        try:
            importlib.import_module(module)
        except ImportError as e:
            raise ValueError(f"env id {env_id!r}: cannot import {module!r} ({e})") from e
    spec = gym.registry.get(key if colon else env_id)
    if spec is None or spec.vector_entry_point is None:
        usable = sorted(k for k, v in gym.registry.items() if k.startswith("m2acd/") and v.vector_entry_point)
        why = "is not registered" if spec is None else "has no vector env (the training loop needs one)"
        raise ValueError(f"env id {env_id!r} {why}; the trainable ids: {', '.join(usable)}")
    try:
        return gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **env_kwargs)
    except TypeError as e:  # an env of another project, without the reach task's options
        raise ValueError(f"env id {env_id!r} does not take the kwargs {sorted(env_kwargs)}: {e}") from e


def eval_env_kwargs(env, env_kwargs: dict) -> dict:
    """The evaluation env's kwargs: the training env's, on the held-out scene-family split
    (``scene_split="test"``) when the env draws scene-family problems, so evaluation never
    sees a training problem."""
    base = getattr(env, "unwrapped", env)
    config = base.task_config() if hasattr(base, "task_config") else {}
    if config.get("scene_families"):
        return {**env_kwargs, "scene_split": "test"}
    return dict(env_kwargs)


def env_metadata(env_id: str, env_kwargs: dict, obs_dim: int, env=None) -> dict:
    """Observation names, robot name, URDF hash and task config of the env, for the export.

    ``env`` (the vector env built from ``env_id``/``env_kwargs``), when given, supplies the
    complete task config (``task_config()``), so defaults and the id's own kwargs are included.
    """
    base = getattr(env, "unwrapped", env)
    task_config = base.task_config() if base is not None and hasattr(base, "task_config") else dict(env_kwargs)
    if env_id.startswith("m2acd/"):
        import m2acd.envs as envs
        from m2acd.envs.robot import resolve_robot
        from m2acd.export import urdf_sha256

        # The robot the env simulates (its ``robot`` kwarg), not always the SCR3: a policy
        # trained on another robot must carry that robot's URDF hash, or the planner's
        # compatibility check would accept it for the SCR3.
        robot = getattr(base, "robot", None)
        if robot is None:
            robot, _ = resolve_robot(env_kwargs.get("robot", "scr3"), env_kwargs.get("ik_solver"))
        return {
            "observation_names": list(envs.observation_names(task_config)),
            "robot": robot.name,
            "urdf_sha256": urdf_sha256(robot.urdf_xml),
            "task_config": task_config,
        }
    import importlib

    import gymnasium as gym

    mod_name, _, bare = env_id.rpartition(":")
    mod = importlib.import_module(mod_name) if mod_name else None
    spec = gym.spec(bare)
    if mod is None and isinstance(spec.entry_point, str):
        mod = importlib.import_module(spec.entry_point.split(":")[0])
    names = list(getattr(mod, "OBSERVATION_NAMES", [f"obs{i}" for i in range(obs_dim)]))
    return {"observation_names": names, "robot": str(getattr(mod, "ROBOT", "unknown")), "urdf_sha256": "",
            "task_config": task_config}


def git_commit() -> str:
    """The current git HEAD (``"unknown"`` outside a checkout)."""
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True,
                              cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


class _Run:
    """The mutable state of one training run (everything a checkpoint holds)."""

    def __init__(self, cfg: TrainConfig, agent: Agent, obs_dim: int, act_dim: int) -> None:
        self.cfg = cfg
        self.agent = agent
        self.buffer = ReplayBuffer(agent.config.buffer_size, obs_dim, act_dim)
        self.rng = np.random.default_rng([cfg.seed, 0xB0FF])
        self.env_steps = 0
        self.episodes = 0
        self.segment = 0
        self.grad_budget = 0.0
        self.evals: list[dict] = []
        self.train_wall_s = 0.0
        self.eval_wall_s = 0.0
        self.returns: list[float] = []

    def state_dict(self) -> dict:
        buf = {k: (torch.from_numpy(v) if isinstance(v, np.ndarray) else v) for k, v in self.buffer.state_dict().items()}
        return {
            "format": CHECKPOINT_FORMAT,
            "train_config": dataclasses.asdict(self.cfg),
            "agent_config": self.agent.config.to_dict(),
            "agent": self.agent.state_dict(),
            "buffer": buf,
            "rng": json.dumps(self.rng.bit_generator.state),
            "env_steps": self.env_steps,
            "episodes": self.episodes,
            "segment": self.segment,
            "grad_budget": self.grad_budget,
            "evals": json.dumps(self.evals),
            "train_wall_s": self.train_wall_s,
            "eval_wall_s": self.eval_wall_s,
            "returns": json.dumps(self.returns),
        }

    def load_state_dict(self, s: dict) -> None:
        if s.get("format") != CHECKPOINT_FORMAT:
            raise CheckpointError(f"checkpoint format {s.get('format')!r}, expected {CHECKPOINT_FORMAT!r}")
        try:
            self.agent.load_state_dict(s["agent"])
            self.buffer.load_state_dict({k: (v.numpy() if isinstance(v, torch.Tensor) else v) for k, v in s["buffer"].items()})
            self.rng.bit_generator.state = json.loads(s["rng"])
            self.env_steps, self.episodes, self.segment = int(s["env_steps"]), int(s["episodes"]), int(s["segment"])
            self.grad_budget = float(s["grad_budget"])
            self.evals = json.loads(s["evals"])
            self.train_wall_s, self.eval_wall_s = float(s["train_wall_s"]), float(s["eval_wall_s"])
            self.returns = json.loads(s["returns"])
        except (KeyError, ValueError, RuntimeError, TypeError) as e:
            raise CheckpointError(f"checkpoint does not fit this run: {e}") from e


def _write_json(path: Path, obj) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=1) + "\n")
    os.replace(tmp, path)


def _mark_failed(path: Path, error: str) -> None:
    """Adds ``"status": "failed"`` and ``"error"`` to the run's ``run.json``."""
    try:
        meta = json.loads(path.read_text())
    except (OSError, ValueError):
        meta = {}
    meta.update(status="failed", error=error)
    _write_json(path, meta)


def train(cfg: TrainConfig | None, run_dir: str | Path, *, resume: bool = False, progress: bool = True,
          command: str = "", stop_after_steps: int | None = None, export: bool = True,
          on_report: Callable[[dict], None] | None = None) -> TrainResult:
    """Train (or, with ``resume``, continue) the run in ``run_dir`` and export its policy.

    With ``resume`` the run's stored config is used (``cfg`` may be ``None``; if given, only its
    ``total_steps`` is taken, to extend a run). ``stop_after_steps`` ends the loop early as a
    kill would (no final checkpoint or export) — for tests of :func:`train` resumption.
    ``on_report``, if given, is called after every loop iteration that evaluated or wrote a
    mid-run checkpoint, with ``{"env_steps", "eval": the new evaluation record or None,
    "checkpoint": whether <run>/checkpoint was just written}`` (how ``m2acd.distributed`` reports
    to Ray Tune); it only observes, so it cannot change the run.

    A run whose policy's actions stop being finite raises ``ValueError`` ("training diverged");
    its ``run.json`` then also holds ``"status": "failed"`` and that ``"error"`` (no policy is
    exported).
    """
    run = Path(run_dir)
    ckdir = run / "checkpoint"
    state = None
    if resume:
        state = load_checkpoint(ckdir)
        stored = TrainConfig(**state["train_config"])
        if cfg is not None:
            stored.total_steps = cfg.total_steps
        cfg = stored
        agent_cfg = ALGORITHMS[cfg.algo][1].from_dict(state["agent_config"])
    else:
        if cfg is None:
            raise ValueError("train() needs a TrainConfig unless resuming")
        if has_checkpoint(ckdir):
            raise ValueError(f"{run} already holds a run; use resume=True (--resume) or another directory")
        agent_cfg = make_config(cfg.algo, cfg.preset, **cfg.overrides)
    cfg.validate()
    torch.set_num_threads(cfg.torch_threads)
    # The envs first: an env id or env option they refuse leaves no run directory behind.
    env = make_vec_env(cfg.env_id, cfg.num_envs, cfg.env_kwargs)
    eval_env = make_vec_env(cfg.env_id, min(cfg.eval_num_envs, cfg.eval_episodes), eval_env_kwargs(env, cfg.env_kwargs))
    run.mkdir(parents=True, exist_ok=True)
    obs_space, act_space = env.single_observation_space, env.single_action_space
    obs_dim, act_dim = int(np.prod(obs_space.shape)), int(np.prod(act_space.shape))
    low, high = act_space.low.astype(np.float32), act_space.high.astype(np.float32)
    agent = make_agent(cfg.algo, obs_dim, act_dim, agent_cfg, cfg.seed)
    r = _Run(cfg, agent, obs_dim, act_dim)
    if state is not None:
        r.load_state_dict(state)
    else:
        _write_json(run / "run.json", {"train": dataclasses.asdict(cfg), "agent": agent_cfg.to_dict(), "command": command})

    writer = None
    if cfg.tensorboard:
        from torch.utils.tensorboard import SummaryWriter

        writer = SummaryWriter(str(run / "tb"))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=cfg.total_steps, initial=r.env_steps, unit="step", dynamic_ncols=True)

    buffer, rng, K = r.buffer, r.rng, cfg.num_envs

    def sample(n: int):
        return buffer.sample(rng, n)

    def do_eval() -> None:
        t0 = time.perf_counter()
        res: EvalResult = evaluate(lambda o: scale_action(agent.act_numpy(o), low, high), eval_env, cfg.eval_episodes)
        r.eval_wall_s += time.perf_counter() - t0
        # `episodes` is the evaluation's (EvalResult's); the training episodes so far are `train_episodes`.
        rec = {"env_steps": r.env_steps, "train_wall_s": r.train_wall_s, "train_episodes": r.episodes, **res.to_dict()}
        r.evals.append(rec)
        if writer:
            for k in ("success_rate", "mean_return", "mean_final_distance_m", "mean_steps_to_success"):
                writer.add_scalar(f"eval/{k}", rec[k], r.env_steps)
        _write_json(run / "evals.json", r.evals)

    obs, _ = env.reset(seed=train_reset_seed(cfg.seed, r.segment))
    autoreset = np.zeros(K, bool)
    ep_ret, ep_len = np.zeros(K), np.zeros(K, int)
    recent: deque[float] = deque(maxlen=20)
    diag: dict = {}
    learning_starts = agent_cfg.learning_starts
    meta = env_metadata(cfg.env_id, cfg.env_kwargs, obs_dim, env)
    names = meta["observation_names"]
    fixed_scale = {names.index(k): float(v) for k, v in agent_cfg.obs_fixed_scale.items() if k in names}
    t_last = time.perf_counter()
    while r.env_steps < cfg.total_steps:
        if stop_after_steps is not None and r.env_steps >= stop_after_steps:
            break
        if r.env_steps < learning_starts:
            a = rng.uniform(-1.0, 1.0, (K, act_dim)).astype(np.float32)
        else:
            a = agent.act_numpy(obs, explore=True, episodes=r.episodes)
            if not np.all(np.isfinite(a)):
                msg = (f"training diverged: the policy's actions are not finite after {agent.updates} "
                       f"updates ({r.env_steps} env steps); lower the learning rates or raise "
                       f"max_grad_norm")
                # The run directory says so too: it holds no policy, and resuming repeats this.
                _mark_failed(run / "run.json", msg)
                raise ValueError(msg)
        next_obs, rew, term, trunc, _info = env.step(scale_action(a, low, high))
        valid = ~autoreset
        n_new = int(valid.sum())
        buffer.add(obs[valid], a[valid], np.asarray(rew, np.float32)[valid], next_obs[valid],
                   np.asarray(term, np.float32)[valid])
        ep_ret[valid] += rew[valid]
        ep_len[valid] += 1
        ended = valid & (term | trunc)
        for i in np.flatnonzero(ended):
            recent.append(float(ep_ret[i]))
            r.returns.append(float(ep_ret[i]))
            if writer:
                writer.add_scalar("train/episode_return", ep_ret[i], r.env_steps)
            ep_ret[i], ep_len[i] = 0.0, 0
        r.episodes += int(ended.sum())
        autoreset = np.asarray(term | trunc, bool) & valid
        obs = next_obs
        before = r.env_steps
        r.env_steps += n_new
        if before < learning_starts <= r.env_steps and agent_cfg.normalize_obs:
            agent.normalizer.fit(buffer.obs[: len(buffer)], agent_cfg.obs_std_floor, fixed_scale)
        if r.env_steps >= learning_starts:
            r.grad_budget += n_new * agent_cfg.updates_per_step
            while r.grad_budget >= 1.0:
                diag = agent.update(sample)
                r.grad_budget -= 1.0
                if writer and agent.updates % cfg.log_interval == 0:
                    for k, v in diag.items():
                        writer.add_scalar(f"loss/{k}", float(v), r.env_steps)
        now = time.perf_counter()
        r.train_wall_s += now - t_last
        evaluated = checkpointed = False
        if cfg.eval_interval and before // cfg.eval_interval < r.env_steps // cfg.eval_interval:
            do_eval()
            evaluated = True
        if bar is not None:
            bar.update(n_new)
            post = {"sps": f"{r.env_steps / max(r.train_wall_s, 1e-9):.0f}"}
            if recent:
                post["ret"] = f"{np.mean(recent):.2f}"
            if r.evals:
                post["eval"] = f"{r.evals[-1]['success_rate']:.2f}"
            bar.set_postfix(post, refresh=False)
        if before // cfg.checkpoint_interval < r.env_steps // cfg.checkpoint_interval and r.env_steps < cfg.total_steps:
            r.segment += 1
            save_checkpoint(ckdir, r.state_dict(), r.env_steps)
            obs, _ = env.reset(seed=train_reset_seed(cfg.seed, r.segment))
            autoreset[:] = False
            ep_ret[:], ep_len[:] = 0.0, 0
            checkpointed = True
        if on_report is not None and (evaluated or checkpointed):
            on_report({"env_steps": r.env_steps, "eval": r.evals[-1] if evaluated else None,
                       "checkpoint": checkpointed})
        t_last = time.perf_counter()

    killed = stop_after_steps is not None and r.env_steps < cfg.total_steps
    policy_dir = run / "policy"
    if not killed:
        if not r.evals or r.evals[-1]["env_steps"] != r.env_steps:
            do_eval()
        r.segment += 1
        save_checkpoint(ckdir, r.state_dict(), r.env_steps)
        if export:
            from m2acd.export import export_policy

            export_policy(
                agent, policy_dir, observation_names=meta["observation_names"], robot=meta["robot"],
                urdf_sha256=meta["urdf_sha256"],
                env={"id": cfg.env_id, "kwargs": cfg.env_kwargs, "task_config": meta["task_config"]},
                training={"steps": r.env_steps, "seed": cfg.seed, "command": command, "commit": git_commit(),
                          "eval_success": r.evals[-1]["success_rate"], "eval_episodes": cfg.eval_episodes,
                          "updates": agent.updates, "preset": cfg.preset, "agent_config": agent_cfg.to_dict()},
                action_low=float(low.min()), action_high=float(high.max()),
            )
    if bar is not None:
        bar.close()
    if writer:
        writer.close()
    env.close()
    eval_env.close()
    result = TrainResult(
        env_steps=r.env_steps, episodes=r.episodes, updates=agent.updates, train_wall_s=r.train_wall_s,
        eval_wall_s=r.eval_wall_s, evals=r.evals, final=r.evals[-1] if r.evals else {}, policy_dir=str(policy_dir),
        train_episode_returns=r.returns, train_time_per_episode_s=r.train_wall_s / max(r.episodes, 1),
    )
    if not killed:
        _write_json(run / "result.json", dataclasses.asdict(result))
    result.agent = agent  # type: ignore[attr-defined]
    return result
