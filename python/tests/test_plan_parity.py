"""The Rust planner's rollout of a policy agrees with the Python rollout of the same policy.

`m2acd replay --seed N` (Rust: safetensors + our own MLP forward pass, acting by Eq. 8) and
`ReachEnv(config=<the policy's task config>).reset(seed=N)` driven by
`m2acd.export.load_policy(...).act` (numpy) must give the same success and TCP positions
within 1e-4 m at every step, since both run the same simulator on the same episode.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from m2acd.envs import ReachEnv
from m2acd.export import load_policy

ROOT = Path(__file__).resolve().parents[2]
POLICY = ROOT / "policies" / "default"


def _binary() -> Path:
    """The `m2acd` binary of this checkout (built with cargo if needed)."""
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.fail("cargo is needed to build the m2acd binary for the parity test")
    subprocess.run([cargo, "build", "--quiet", "--bin", "m2acd"], cwd=ROOT, check=True)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "debug" / "m2acd"


def _python_rollout(seed: int):
    meta = json.loads((POLICY / "policy.json").read_text())
    policy = load_policy(POLICY)
    env = ReachEnv(config=meta["env"]["task_config"])
    obs, _ = env.reset(seed=seed)
    tcp = [env.task.tcp_position_m]
    success = False
    for _ in range(meta["env"]["task_config"]["max_steps"]):
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        tcp.append(env.task.tcp_position_m)
        success = bool(info["is_success"])
        if terminated or truncated:
            break
    return np.asarray(tcp, dtype=np.float64), success


@pytest.mark.parametrize("seed", [0, 3, 11])
def test_rust_and_python_rollouts_agree(tmp_path, seed):
    out = tmp_path / "out"
    proc = subprocess.run(
        [str(_binary()), "replay", "--seed", str(seed), "--out", str(out), "--format", "json", "--json"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    raw = json.loads((out / "tcp_raw.json").read_text())
    rust_tcp = np.stack([raw["x_m"], raw["y_m"], raw["z_m"]], axis=1)

    py_tcp, py_success = _python_rollout(seed)

    assert summary["success"] == py_success
    assert summary["steps"] == len(py_tcp) - 1
    assert rust_tcp.shape == py_tcp.shape
    np.testing.assert_allclose(rust_tcp, py_tcp, rtol=0, atol=1e-4)
