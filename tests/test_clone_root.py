"""From the clone's root, where the README leaves a user: the package imports and the figures command runs.

The source folder quadcone_gym/ shadows any installed copy there, so this holds only with the README's
editable install (``pip install -e``), which builds the Rust extension into the source folder
(quadcone_gym/_core.abi3.so, ignored by git)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run_at_root(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_the_package_imports_from_the_clone_root() -> None:
    r = run_at_root("-c", "import quadcone_gym, gymnasium as gym; gym.make('QuadCone-v1').reset(seed=0); "
                          "print(quadcone_gym.__file__)")
    assert r.returncode == 0, r.stderr
    assert Path(r.stdout.strip()).resolve() == ROOT / "quadcone_gym" / "__init__.py"


@pytest.mark.slow
def test_the_figures_command_runs_from_the_clone_root(tmp_path: Path) -> None:
    r = run_at_root("-m", "quadcone_gym.paper", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "results.csv").is_file() and len(list(tmp_path.glob("fig*.png"))) == 6


def test_the_built_extension_is_not_tracked_by_git() -> None:
    ignored = subprocess.run(["git", "check-ignore", "-q", "quadcone_gym/_core.abi3.so"], cwd=ROOT)
    assert ignored.returncode == 0, "quadcone_gym/_core.abi3.so must be ignored by git"
