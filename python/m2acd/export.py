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

:func:`load_policy` reads it back into a numpy :class:`Policy` implementing the same rule, and
refuses (``PolicyError``) a file for another robot, URDF or observation layout.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FORMAT = "m2acd-policy"
VERSION = 1
ACTING_RULES = ("m2acd-eq8", "darc", "actor")
_NEEDED = {"m2acd-eq8": ("actor1", "actor2", "critic1", "critic2"), "darc": ("actor1", "actor2", "critic1", "critic2"),
           "actor": ("actor1",)}
_ACTS = {"relu": lambda x: np.maximum(x, 0.0), "tanh": np.tanh, "identity": lambda x: x}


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


@dataclass
class _Net:
    layers: list[tuple[np.ndarray, np.ndarray, str]]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        for w, b, act in self.layers:
            x = _ACTS[act](x @ w.T + b).astype(np.float32)
        return x


class Policy:
    """A loaded policy: :meth:`act` applies the normalization and the file's acting rule (numpy f32)."""

    def __init__(self, meta: dict, nets: dict[str, _Net]) -> None:
        self.meta = meta
        self.nets = nets
        self.algorithm: str = meta["algorithm"]
        self.acting: str = meta["acting"]
        self.observation_names: list[str] = meta["observation"]["names"]
        self.obs_dim: int = meta["observation"]["dim"]
        self.act_dim: int = meta["action"]["dim"]
        norm = meta["observation"]["normalization"]
        self.mean = np.asarray(norm["mean"], np.float32) if norm else np.zeros(self.obs_dim, np.float32)
        self.std = np.asarray(norm["std"], np.float32) if norm else np.ones(self.obs_dim, np.float32)
        self.low, self.high = float(meta["action"]["low"]), float(meta["action"]["high"])

    def _q(self, name: str, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        return self.nets[name](np.concatenate([s, a], axis=-1))[..., 0]

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Raw observations ``[n, obs_dim]`` (or ``[obs_dim]``) → actions ``[n, act_dim]`` (or ``[act_dim]``)."""
        o = np.asarray(obs, np.float32)
        single = o.ndim == 1
        o = o[None] if single else o
        if o.ndim != 2 or o.shape[1] != self.obs_dim:
            raise ValueError(f"observation must be [n, {self.obs_dim}], got {list(np.shape(obs))}")
        if not np.all(np.isfinite(o)):
            raise ValueError("observation contains NaN or infinity")
        s = ((o - self.mean) / self.std).astype(np.float32)
        a1 = self.nets["actor1"](s)
        if self.acting == "actor":
            a = a1
        else:
            a2 = self.nets["actor2"](s)
            if self.acting == "darc":
                pick1 = self._q("critic1", s, a1) >= self._q("critic2", s, a2)
            else:  # m2acd-eq8
                pick1 = self._q("critic1", s, a1) + self._q("critic2", s, a1) >= self._q("critic1", s, a2) + self._q(
                    "critic2", s, a2
                )
            a = np.where(pick1[:, None], a1, a2)
        a = np.clip(a, self.low, self.high).astype(np.float32)
        return a[0] if single else a


def load_policy(directory: str | Path, *, robot: str | None = None, observation_names: list[str] | None = None,
                urdf_sha256: str | None = None) -> Policy:
    """Load ``policy.json`` + ``policy.safetensors`` from ``directory``.

    If ``robot``, ``observation_names`` or ``urdf_sha256`` are given they must match the file,
    else :class:`PolicyError` says which differs. Structural problems (format, version, missing or
    mis-shaped tensors, unknown activation or acting rule) are :class:`PolicyError` too.
    """
    from safetensors import SafetensorError
    from safetensors.numpy import load_file

    d = Path(directory)
    jpath, tpath = d / "policy.json", d / "policy.safetensors"
    if not jpath.is_file() or not tpath.is_file():
        raise PolicyError(f"{d} has no policy.json + policy.safetensors")
    try:
        meta = json.loads(jpath.read_text())
    except ValueError as e:
        raise PolicyError(f"{jpath} is not valid JSON: {e}") from e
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
    try:
        tensors = load_file(str(tpath))
    except (SafetensorError, OSError, ValueError) as e:
        raise PolicyError(f"{tpath} cannot be read: {e}") from e
    nets: dict[str, _Net] = {}
    for name in _NEEDED[acting]:
        if name not in specs:
            raise PolicyError(f"acting rule {acting!r} needs network {name!r}")
    for name, spec in specs.items():
        in_dim = dim + act_dim if spec.get("input") == "obs+action" else dim
        layers = []
        for layer in spec["layers"]:
            w, b, act = tensors.get(layer["weight"]), tensors.get(layer["bias"]), layer["activation"]
            if w is None or b is None:
                raise PolicyError(f"{tpath} lacks tensor {layer['weight']} or {layer['bias']}")
            if act not in _ACTS:
                raise PolicyError(f"{name}: unknown activation {act!r}")
            if w.ndim != 2 or w.shape[1] != in_dim or b.shape != (w.shape[0],):
                raise PolicyError(f"{name}: layer {layer['weight']} has shape {w.shape}, expected [*, {in_dim}]")
            layers.append((w.astype(np.float32), b.astype(np.float32), act))
            in_dim = w.shape[0]
        out_dim = 1 if spec.get("input") == "obs+action" else act_dim
        if in_dim != out_dim:
            raise PolicyError(f"{name}: output dim {in_dim}, expected {out_dim}")
        nets[name] = _Net(layers)
    return Policy(meta, nets)
