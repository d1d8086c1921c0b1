"""`pip wheel .` builds a wheel; installed into a fresh venv, `import m2acd` works and an env
steps.

The wheel is built with the workspace dev profile (optimised, see Cargo.toml) and
``--no-build-isolation`` in the same cargo target directory as ``cargo test`` / ``maturin
develop``, so it relinks the already-built crates instead of adding a second release build of
rapier to ``make test``. numpy and gymnasium come from the package index into the fresh venv.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

SMOKE = textwrap.dedent(
    """
    import gymnasium as gym, numpy as np
    import m2acd, m2acd.envs, m2acd.nurbs
    r = m2acd.Robot.scr3()
    t = r.fk(np.full(7, 0.2))
    assert np.allclose(r.fk(r.ik(t, np.zeros(7)).q), t, atol=1e-8)
    env = gym.make("m2acd/SCR3ReachKinematic-v0")
    obs, _ = env.reset(seed=0)
    obs2, rew, te, tr, info = env.step(np.zeros(3, np.float32))
    assert obs2.shape == (26,) and np.isfinite(rew)
    vec = gym.make_vec("m2acd/SCR3Reach-v0", num_envs=2, vectorization_mode="vector_entry_point")
    vec.reset(seed=1)
    vec.step(np.zeros((2, 3), np.float32))
    print("wheel ok", m2acd.__version__, m2acd.__file__)
    """
)


@pytest.mark.slow
def test_pip_wheel_installs_into_a_fresh_venv(tmp_path):
    env = dict(os.environ)
    env["MATURIN_PEP517_ARGS"] = "--profile dev"
    env.pop("VIRTUAL_ENV", None)
    # the build backend runs the `maturin` binary of this interpreter's environment
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    wheels = tmp_path / "wheels"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-build-isolation", "--no-deps", "-q", "-w", str(wheels)],
        check=True,
        cwd=ROOT,
        env=env,
    )
    (wheel,) = wheels.glob("m2acd-*.whl")
    assert "abi3" in wheel.name
    venv = tmp_path / "fresh"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", str(wheel)], check=True, env=env)
    out = subprocess.run(
        [str(py), "-c", SMOKE], check=True, capture_output=True, text=True, cwd=tmp_path, env=env
    )
    assert "wheel ok 0.1.0" in out.stdout
    assert str(venv) in out.stdout  # the installed copy, not the source tree
