"""The training and evaluation CLIs reject bad input with a usage error that names the argument."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

# Each case runs a script in a new Python process (train.py loads torch first).
pytestmark = pytest.mark.slow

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
        ("evaluate.py", ["--suite", "--model", "robust="], "--model"),
        ("landing_misses.py", ["--model", "track=models/track/model.zip"], "--model"),
        ("tracking_tilt.py", ["--model", "models/track/model.zip"], "--model"),
        ("level_lqr.py", ["--episodes", "0"], "--episodes"),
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


@pytest.mark.parametrize("broken", ["model", "statistics"])
@pytest.mark.parametrize("script", ["evaluate.py", "evaluate.py --suite", "train.py"])
def test_a_corrupt_policy_or_statistics_file_is_one_error_line_naming_it(broken: str, script: str,
                                                                          tmp_path: Path) -> None:
    """A truncated policy file, or statistics that are not a pickle, give one usage-error line that names
    the file, not a traceback, wherever a policy is loaded."""
    src = ROOT / "models" / ("robust" if "--suite" in script else "rotor_loss")
    model, stats = tmp_path / "model.zip", tmp_path / "vecnormalize.pkl"
    model.write_bytes(src.joinpath("model.zip").read_bytes()[: 4000] if broken == "model"
                      else src.joinpath("model.zip").read_bytes())
    stats.write_bytes(b"not a pickle" if broken == "statistics" else src.joinpath("vecnormalize.pkl").read_bytes())
    # The record beside the policy names the env it reads (the robust policy's action history among it).
    (tmp_path / "training.json").write_bytes(src.joinpath("training.json").read_bytes())
    name, *extra = script.split()
    if name == "train.py":
        args = ["--mode", "rotor_loss", "--init-model", str(model), "--timesteps", "64", "--out", str(tmp_path / "o")]
    elif extra:
        args = [*extra, "--controllers", "robust", "--model", f"robust={model}", "--conditions", "defaults",
                "--patterns", "none", "--sweeps", "none", "--episodes", "1", "--out", str(tmp_path / "o")]
    else:
        args = ["--modes", "rotor_loss", "--controllers", "ppo", "--model", f"rotor_loss={model}", "--episodes", "1",
                "--out", str(tmp_path / "o")]
    out = subprocess.run([sys.executable, str(ROOT / "train" / name), *args], cwd=tmp_path, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr, out.stderr
    error = [line for line in out.stderr.splitlines() if "error:" in line]
    assert len(error) == 1 and str(model if broken == "model" else stats) in error[0], out.stderr
