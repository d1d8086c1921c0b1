"""Policy export: ``policy.safetensors`` + ``policy.json``, the contract with the Rust planner.

Format ``m2acd-policy`` version 1 (see the project's policy contract):

* ``policy.safetensors`` — f32 tensors ``<net>.<layer>.weight`` (``[out, in]``, PyTorch
  ``nn.Linear`` layout) and ``<net>.<layer>.bias``; a layer computes ``y = act(W·x + b)``.
* ``policy.json`` — algorithm, robot and SHA-256 of its URDF text, observation names/dim and
  the fixed normalization ``ŝ = (s − mean) / std`` (or ``null``), action dim and bounds, the
  layer list of every network (actors take ``ŝ``, critics ``concat(ŝ, a)``), the acting rule,
  the env id/kwargs/task config and the training record.

Acting rules (noiseless): ``actor``: ``a = μ₁(ŝ)``; ``darc``: ``a₁`` if
``Q₁(ŝ, a₁) ≥ Q₂(ŝ, a₂)`` else ``a₂``; ``m2acd-eq8`` (paper Eq. 8): ``a₁`` if
``Q₁(ŝ,a₁) + Q₂(ŝ,a₁) ≥ Q₁(ŝ,a₂) + Q₂(ŝ,a₂)`` else ``a₂``, with ``a_i = μ_i(ŝ)``.

:func:`load_policy` reads it back into a :class:`Policy` that acts through the native planner's
implementation of the same rule (``m2acd.Policy``), and refuses (``PolicyError``) a file for
another robot, URDF or observation layout, or one the native loader finds malformed.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

FORMAT = "m2acd-policy"
VERSION = 1
ACTING_RULES = ("m2acd-eq8", "darc", "actor")
_NEEDED = {"m2acd-eq8": ("actor1", "actor2", "critic1", "critic2"), "darc": ("actor1", "actor2", "critic1", "critic2"),
           "actor": ("actor1",)}


class PolicyError(ValueError):
    """A policy file that is malformed or does not fit the robot / observation layout asked for."""


def urdf_sha256(urdf_text: str) -> str:
    """Hex SHA-256 of the URDF text encoded as UTF-8."""
    return hashlib.sha256(urdf_text.encode("utf-8")).hexdigest()


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def export_policy(agent, out_dir: str | Path, *, observation_names: list[str], robot: str, urdf_sha256: str,
                  env: dict, training: dict, action_low: float = -1.0, action_high: float = 1.0) -> Path:
    """Write ``agent``'s online networks and metadata to ``out_dir`` (atomically); returns the dir.

    ``env`` is ``{"id", "kwargs", "task_config"}``; ``training`` is the training record
    (``steps``, ``seed``, ``command``, ``commit``, ``eval_success``, ``eval_episodes``).
    """
    import torch
    from safetensors.torch import save as st_save

    from m2acd.agents.networks import layer_spec

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if len(observation_names) != agent.obs_dim:
        raise PolicyError(f"{len(observation_names)} observation names for a {agent.obs_dim}-dim observation")
    tensors: dict[str, torch.Tensor] = {}
    nets: dict[str, dict] = {}
    for name, net in agent.exported_networks().items():
        for k, v in net.state_dict().items():
            tensors[f"{name}.{k}"] = v.detach().to(torch.float32).contiguous().clone()
        nets[name] = {"input": "obs+action" if name.startswith("critic") else "obs", "layers": layer_spec(name, net)}
    norm = None
    if agent.config.normalize_obs and bool(agent.normalizer.fitted):
        norm = {"mean": agent.normalizer.mean.tolist(), "std": agent.normalizer.std.tolist()}
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "algorithm": agent.name,
        "robot": robot,
        "urdf_sha256": urdf_sha256,
        "observation": {"names": list(observation_names), "dim": agent.obs_dim, "normalization": norm},
        "action": {"dim": agent.act_dim, "low": float(action_low), "high": float(action_high)},
        "networks": nets,
        "acting": agent.acting,
        "env": env,
        "training": training,
    }
    _atomic_write(out / "policy.safetensors", st_save(tensors, metadata={"format": FORMAT}))
    _atomic_write(out / "policy.json", (json.dumps(meta, indent=1) + "\n").encode())
    return out


class Policy:
    """A loaded policy: :meth:`act` applies the normalization and the file's acting rule.

    A thin wrapper over the native ``m2acd.Policy`` (``m2acd-planner``), so Python and the Rust
    planner act with one implementation; ``meta`` is the parsed ``policy.json``.
    """

    def __init__(self, meta: dict, native) -> None:
        self.meta = meta
        self._native = native
        self.algorithm: str = meta["algorithm"]
        self.acting: str = meta["acting"]
        self.observation_names: list[str] = meta["observation"]["names"]
        self.obs_dim: int = meta["observation"]["dim"]
        self.act_dim: int = meta["action"]["dim"]
        self.low, self.high = float(meta["action"]["low"]), float(meta["action"]["high"])

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Raw observations ``[n, obs_dim]`` (or ``[obs_dim]``) → actions ``[n, act_dim]`` (or ``[act_dim]``)."""
        o = np.asarray(obs, np.float32)
        single = o.ndim == 1
        o = o[None] if single else o
        if o.ndim != 2 or o.shape[1] != self.obs_dim:
            raise ValueError(f"observation must be [n, {self.obs_dim}], got {list(np.shape(obs))}")
        if not np.all(np.isfinite(o)):
            raise ValueError("observation contains NaN or infinity")
        a = np.asarray(self._native.act(o), np.float32)
        return a[0] if single else a


def load_policy(directory: str | Path, *, robot: str | None = None, observation_names: list[str] | None = None,
                urdf_sha256: str | None = None) -> Policy:
    """Load ``policy.json`` + ``policy.safetensors`` from ``directory``.

    If ``robot``, ``observation_names`` or ``urdf_sha256`` are given they must match the file,
    else :class:`PolicyError` says which differs. Structural problems (format, version, missing or
    mis-shaped tensors, unknown activation or acting rule) are :class:`PolicyError` too.
    """
    d = Path(directory)
    jpath, tpath = d / "policy.json", d / "policy.safetensors"
    if not jpath.is_file() or not tpath.is_file():
        raise PolicyError(f"{d} has no policy.json + policy.safetensors")
    try:
        meta = json.loads(jpath.read_text())
    except ValueError as e:
        raise PolicyError(f"{jpath} is not valid JSON: {e}") from e
    if not isinstance(meta, dict):
        raise PolicyError(f"{jpath}: expected a JSON object, got {type(meta).__name__}")
    if meta.get("format") != FORMAT or meta.get("version") != VERSION:
        raise PolicyError(f"{jpath}: format {meta.get('format')!r} v{meta.get('version')!r}, expected {FORMAT!r} v{VERSION}")
    if robot is not None and meta.get("robot") != robot:
        raise PolicyError(f"policy is for robot {meta.get('robot')!r}, not {robot!r}")
    if urdf_sha256 is not None and meta.get("urdf_sha256") != urdf_sha256:
        raise PolicyError(f"policy was trained on a different URDF (sha256 {meta.get('urdf_sha256')} != {urdf_sha256})")
    try:
        names, dim = meta["observation"]["names"], int(meta["observation"]["dim"])
        act_dim = int(meta["action"]["dim"])
        acting, specs = meta["acting"], meta["networks"]
    except (KeyError, TypeError, ValueError) as e:
        raise PolicyError(f"{jpath} lacks a required field: {e}") from e
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise PolicyError(f"{jpath}: observation.names must be a list of strings")
    if len(names) != dim:
        raise PolicyError(f"{jpath}: {len(names)} observation names for dim {dim}")
    if observation_names is not None and list(observation_names) != list(names):
        diff = [f"{i}: {a!r} vs {b!r}" for i, (a, b) in enumerate(zip(names, observation_names)) if a != b]
        raise PolicyError(
            f"policy observation layout differs from the env's ({len(names)} vs {len(observation_names)} names; "
            f"first differences {diff[:3]})"
        )
    if acting not in ACTING_RULES:
        raise PolicyError(f"unknown acting rule {acting!r}; expected one of {ACTING_RULES}")
    for name in _NEEDED[acting]:
        if name not in specs:
            raise PolicyError(f"acting rule {acting!r} needs network {name!r}")
    from m2acd import _native

    try:
        native = _native.Policy.load(str(d))
    except (OSError, ValueError) as e:
        raise PolicyError(f"{d}: {e}") from e
    return Policy(meta, native)
