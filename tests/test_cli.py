"""The training and evaluation CLIs reject bad input with a usage error that names the argument."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    ("script", "args", "named"),
    [
        ("train.py", ["--mode", "bogus"], "--mode"),
        ("train.py", ["--timesteps", "-5"], "--timesteps"),
        ("train.py", ["--timesteps", "many"], "--timesteps"),
        ("train.py", ["--n-envs", "0"], "--n-envs"),
        ("train.py", ["--torch-threads", "0"], "--torch-threads"),
        ("train.py", ["--eval-freq", "-1"], "--eval-freq"),
        ("train.py", ["--seed", "1000"], "--seed"),
        ("train.py", ["--seed", "-3"], "--seed"),
        ("train.py", ["--init-model", "/nonexistent/model.zip"], "--init-model"),
        ("train.py", ["--hyperparams", "/nonexistent.yml"], "--hyperparams"),
        ("evaluate.py", ["--modes", "bogus"], "--modes"),
        ("evaluate.py", ["--episodes", "0"], "--episodes"),
        ("evaluate.py", ["--episodes", "101"], "--episodes"),
        ("evaluate.py", ["--model", "nonsense"], "--model"),
        ("evaluate.py", ["--model", "healthy=/nonexistent.zip", "--modes", "healthy"], "--model"),
        ("evaluate.py", ["--models-dir", "/nonexistent", "--modes", "healthy"], "--models-dir"),
        ("quickstart.py", ["--timesteps", "0"], "--timesteps"),
        ("quickstart.py", ["--episodes", "500"], "--episodes"),
    ],
)
def test_bad_arguments_are_usage_errors_naming_the_argument(script: str, args: list[str], named: str,
                                                            tmp_path: Path) -> None:
    out = subprocess.run([sys.executable, str(ROOT / "train" / script), *args, "--out", str(tmp_path / "o")],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    assert named in out.stderr and "Traceback" not in out.stderr, out.stderr
