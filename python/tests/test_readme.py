"""The README's Python blocks run verbatim, each in a fresh interpreter, from outside the checkout
(as a new user would run them after ``pip install``); and the front door they rely on."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"
BLOCKS = re.findall(r"^```python\n(.*?)^```", README.read_text(), flags=re.S | re.M)


def _run(code: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in __import__("os").environ.items() if k not in ("PYTHONPATH", "PYTHONSTARTUP")}
    return subprocess.run([sys.executable, "-I", "-c", code], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=300)


def test_readme_has_python_blocks():
    assert len(BLOCKS) >= 1


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_python_block_runs_verbatim(index, tmp_path):
    r = _run(BLOCKS[index], tmp_path)
    assert r.returncode == 0, f"README block {index} failed:\n{BLOCKS[index]}\n--- stderr ---\n{r.stderr}"


def test_import_m2acd_registers_the_envs_and_exposes_nurbs(tmp_path):
    code = (
        "import sys, gymnasium as gym, m2acd\n"
        "assert 'm2acd.envs' not in sys.modules, 'registration must not import the envs'\n"
        "assert hasattr(m2acd.nurbs, 'approximate')\n"
        "env = gym.make('m2acd/SCR3ReachKinematic-v0')\n"
        "obs, _ = env.reset(seed=0)\n"
        "assert obs.shape == (26,)\n"
        "assert m2acd.envs.ENV_ID == 'm2acd/SCR3Reach-v0'\n"
    )
    r = _run(code, tmp_path)
    assert r.returncode == 0, r.stderr
