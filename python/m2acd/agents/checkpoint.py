"""Atomic, verified training checkpoints.

A checkpoint is ``ckpt-<env_steps, 10 digits>.pt`` (``ckpt-0000002000.pt``: a ``torch.save``
of tensors and plain Python values, loaded with ``weights_only=True``) plus the manifest
``checkpoint.json`` naming it with its SHA-256. Both are written to a temporary name, fsynced and renamed, the manifest last, so a run
killed at any instant leaves either the previous or the new checkpoint intact. A file whose hash,
zip structure or content does not match is reported as :class:`CheckpointError`.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import torch

MANIFEST = "checkpoint.json"


class CheckpointError(ValueError):
    """A missing, corrupt or incompatible checkpoint."""


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via ``path.tmp`` + fsync + rename."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def save_checkpoint(directory: Path, state: dict, env_steps: int) -> Path:
    """Write ``state`` as the run's latest checkpoint; older checkpoint files are removed."""
    directory.mkdir(parents=True, exist_ok=True)
    name = f"ckpt-{env_steps:010d}.pt"
    path = directory / name
    tmp = path.with_name(name + ".tmp")
    with open(tmp, "wb") as f:
        torch.save(state, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    manifest = {"file": name, "sha256": _sha256(path), "env_steps": env_steps}
    atomic_write_bytes(directory / MANIFEST, json.dumps(manifest, indent=1).encode())
    for old in directory.glob("ckpt-*.pt"):
        if old.name != name:
            old.unlink(missing_ok=True)
    return path


def has_checkpoint(directory: Path) -> bool:
    """Whether ``directory`` holds a checkpoint manifest."""
    return (directory / MANIFEST).is_file()


def load_checkpoint(directory: Path) -> dict:
    """The state saved by :func:`save_checkpoint`; :class:`CheckpointError` if anything is off."""
    mpath = directory / MANIFEST
    if not mpath.is_file():
        raise CheckpointError(f"no checkpoint in {directory} (missing {MANIFEST})")
    try:
        manifest = json.loads(mpath.read_text())
        path = directory / manifest["file"]
        expected = manifest["sha256"]
    except (ValueError, KeyError, TypeError) as e:
        raise CheckpointError(f"checkpoint manifest {mpath} is corrupt: {e}") from e
    if not path.is_file():
        raise CheckpointError(f"checkpoint file {path} named by {mpath} is missing")
    actual = _sha256(path)
    if actual != expected:
        raise CheckpointError(f"checkpoint {path} is corrupt: sha256 {actual} != {expected} in {MANIFEST}")
    try:
        state = torch.load(path, weights_only=True)
    except Exception as e:  # noqa: BLE001 - any unpickling failure is a corrupt file
        raise CheckpointError(f"checkpoint {path} cannot be read: {e}") from e
    if not isinstance(state, dict) or "format" not in state:
        raise CheckpointError(f"checkpoint {path} is not an m2acd training checkpoint")
    return state
