"""Hyperparameter preset files: what ``m2acd-sweep`` writes and ``m2acd-train --config`` reads.

A preset is one JSON object::

    {"format": "m2acd-preset", "version": 1, "algo": "td3", "preset": "default",
     "agent": {"critic_lr": 0.003, "batch_size": 256},          # AgentConfig field overrides
     "env_id": "m2acd/SCR3ReachKinematic-v0",                   # optional
     "env_kwargs": {"reward": "tsr", "success_radius_m": 0.01},  # TaskConfig / reward options
     "source": {...}}                                            # free-form provenance

Only ``format``, ``version`` and ``algo`` are required. Reading one needs neither torch nor Ray.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

PRESET_FORMAT = "m2acd-preset"
PRESET_VERSION = 1
_KEYS = {"format", "version", "algo", "preset", "agent", "env_id", "env_kwargs", "source"}


def make_preset(algo: str, agent: dict, env_kwargs: dict, *, preset: str = "default", env_id: str | None = None,
                source: dict | None = None) -> dict:
    """A preset dict (see the module docstring) for ``algo`` with agent overrides ``agent``."""
    out = {"format": PRESET_FORMAT, "version": PRESET_VERSION, "algo": algo, "preset": preset,
           "agent": dict(agent), "env_kwargs": dict(env_kwargs)}
    if env_id is not None:
        out["env_id"] = env_id
    if source is not None:
        out["source"] = source
    return out


def write_preset(path: str | Path, preset: dict) -> Path:
    """Write ``preset`` as JSON to ``path`` atomically (temporary name, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(preset, indent=1) + "\n")
    os.replace(tmp, path)
    return path


def load_preset(path: str | Path) -> dict:
    """Read and check a preset file; ``ValueError`` naming the file for anything malformed."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except OSError as e:
        raise ValueError(f"cannot read preset {path}: {e.strerror or e}") from None
    except ValueError as e:
        raise ValueError(f"preset {path} is not JSON: {e}") from None
    if not isinstance(data, dict) or data.get("format") != PRESET_FORMAT:
        raise ValueError(f"{path} is not an m2acd preset (expected \"format\": \"{PRESET_FORMAT}\")")
    if data.get("version") != PRESET_VERSION:
        raise ValueError(f"preset {path}: version {data.get('version')!r}, this m2acd reads {PRESET_VERSION}")
    unknown = set(data) - _KEYS
    if unknown:
        raise ValueError(f"preset {path}: unknown keys {sorted(unknown)}")
    if not isinstance(data.get("algo"), str):
        raise ValueError(f"preset {path}: \"algo\" must be a string")
    for key in ("agent", "env_kwargs"):
        if not isinstance(data.setdefault(key, {}), dict):
            raise ValueError(f"preset {path}: \"{key}\" must be an object")
    data.setdefault("preset", "default")
    return data
