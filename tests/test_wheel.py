"""The wheel for users without Rust: ``maturin build --release`` gives an abi3 manylinux wheel, which installs
into a new virtual environment with no Rust toolchain on PATH and flies an episode there."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import venv
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # maturin build --release, then a pip install into a new venv

ROOT = Path(__file__).resolve().parents[1]
EPISODE = """
import sys, gymnasium as gym, numpy as np, quadcone_gym
assert "site-packages" in quadcone_gym.__file__, quadcone_gym.__file__
env = gym.make("QuadCone-v1")
obs, info = env.reset(seed=1000)
steps, done = 0, False
while not done:
    obs, reward, terminated, truncated, info = env.step(np.zeros(8, dtype=np.float32))
    assert np.isfinite(obs).all() and np.isfinite(reward)
    steps, done = steps + 1, terminated or truncated
print(quadcone_gym.__version__, steps, quadcone_gym.__file__)
"""


def without_rust(environ: dict[str, str]) -> dict[str, str]:
    """``environ`` with every PATH entry that holds cargo or rustc removed, and rustup's variables unset."""
    keep = [d for d in environ.get("PATH", "").split(os.pathsep)
            if d and not any((Path(d) / tool).exists() for tool in ("cargo", "rustc", "rustup"))]
    env = {k: v for k, v in environ.items() if k not in ("CARGO_HOME", "RUSTUP_HOME", "RUSTUP_TOOLCHAIN")}
    env["PATH"] = os.pathsep.join(keep)
    return env


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    maturin = shutil.which("maturin")
    if maturin is None:
        pytest.skip("maturin is not installed (it is in the test extra)")
    out = tmp_path_factory.mktemp("wheels")
    subprocess.run([maturin, "build", "--release", "--out", str(out)], cwd=ROOT, check=True, capture_output=True,
                   timeout=900)
    (path,) = out.glob("*.whl")
    return path


def test_wheel_is_abi3_manylinux(wheel: Path) -> None:
    # quadcone_gym-<version>-cp310-abi3-manylinux_<glibc>_x86_64.whl: one wheel for every CPython >= 3.10.
    assert re.fullmatch(r"quadcone_gym-[\d.]+-cp310-abi3-manylinux_\d+_\d+_\w+\.whl", wheel.name), wheel.name


def test_wheel_installs_and_runs_without_rust(wheel: Path, tmp_path: Path) -> None:
    env = without_rust(dict(os.environ))
    assert all(shutil.which(tool, path=env["PATH"]) is None for tool in ("cargo", "rustc", "rustup"))
    target = tmp_path / "venv"
    venv.create(target, with_pip=True)
    python = target / "bin" / "python"
    env.pop("VIRTUAL_ENV", None)
    env.pop("PYTHONPATH", None)
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    # --only-binary: pip must not fall back to building anything from source (it could not, without Rust).
    subprocess.run([str(python), "-m", "pip", "install", "--only-binary", ":all:", str(wheel)], env=env,
                   check=True, capture_output=True, timeout=600)
    run = subprocess.run([str(python), "-c", EPISODE], env=env, cwd=tmp_path, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    version, steps, where = run.stdout.split()
    assert int(steps) >= 1 and str(target) in where
    assert version == subprocess.run([sys.executable, "-c", "import quadcone_gym; print(quadcone_gym.__version__)"],
                                     capture_output=True, text=True, check=True).stdout.strip()
