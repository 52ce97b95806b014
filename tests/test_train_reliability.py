"""train/train.py loses nothing: a run's folder is never overwritten without --overwrite."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

# Imported, not importorskip'ed: a broken torch or stable-baselines3 install fails these tests.
import stable_baselines3  # noqa: F401
from test_artifacts import TINY_YAML

ROOT = Path(__file__).resolve().parents[1]
TRAIN = ROOT / "train" / "train.py"

ROLLOUT = 4 * 64  # 4 envs x 64 steps
BUDGET = 24 * ROLLOUT


def tiny_yaml(directory: Path) -> Path:
    path = directory / "tiny.yml"
    path.write_text(TINY_YAML)
    return path


def train_command(out: Path, *extra: str, timesteps: int = BUDGET) -> list[str]:
    return [sys.executable, str(TRAIN), "--mode", "rotor_loss", "--hyperparams", str(tiny_yaml(out.parent)),
            "--timesteps", str(timesteps), "--out", str(out), "--run-dir", str(out), "--tensorboard-log", "",
            "--no-progress-bar", "--eval-episodes", "1", *extra]


def evaluations(out: Path) -> list[int]:
    """The step counts of the evaluation log (empty while it is missing or being written)."""
    try:
        with np.load(out / "eval" / "evaluations.npz") as log:
            return [int(t) for t in log["timesteps"]]
    except (OSError, ValueError, KeyError, EOFError):
        return []


def record(out: Path) -> dict[str, Any]:
    return dict(json.loads((out / "training.json").read_text()))


def latest_save(out: Path) -> int | None:
    try:
        save = record(out).get("latest_save")
    except (OSError, ValueError):
        return None
    return None if save is None else int(save["num_timesteps"])


def stop_when(proc: subprocess.Popen[bytes], sig: signal.Signals, ready: Any, timeout: float = 120.0) -> None:
    """Sends ``sig`` to the training as soon as ``ready()`` holds, and waits for it to end."""
    deadline = time.monotonic() + timeout
    while not ready():
        assert proc.poll() is None, f"training ended (rc {proc.returncode}) before it could be stopped"
        assert time.monotonic() < deadline, "training did not reach the point to stop at in time"
        time.sleep(0.01)
    proc.send_signal(sig)
    proc.communicate(timeout=120)


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """runs/a: a run stopped by SIGINT after its first checkpoint, `interrupted ... (resumable)`."""
    out = tmp_path_factory.mktemp("runs") / "a"
    proc = subprocess.Popen(train_command(out, "--checkpoint-freq", "1024", "--eval-freq", "1024"),
                            cwd=out.parent, stderr=subprocess.DEVNULL)
    stop_when(proc, signal.SIGINT, lambda: latest_save(out) is not None)
    assert proc.returncode == 130 and record(out)["status"] == "interrupted"
    return out


def snapshot(directory: Path) -> dict[str, bytes]:
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


# --- a run's folder is not overwritten (issue 23, item 1) ----------------------------------------------------


def test_out_holding_an_interrupted_run_is_refused_naming_it(interrupted: Path, tmp_path: Path) -> None:
    """The issue's case: cp -r runs/a runs/b; train.py --mode rotor_loss --out runs/b --timesteps 1000 went on
    and replaced the interrupted run's resume point with a finished run of 1000 steps."""
    b = tmp_path / "runs" / "b"
    shutil.copytree(interrupted, b)
    before = snapshot(b)
    r = subprocess.run([sys.executable, str(TRAIN), "--mode", "rotor_loss", "--out", str(b), "--timesteps", "1000",
                        "--eval-freq", "0", "--tensorboard-log", ""], cwd=tmp_path, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2, r.stderr
    (line,) = r.stderr.splitlines()
    assert f"--out {b} holds a run, interrupted at" in line and "(resumable)" in line, line
    assert f"--resume {b}" in line and "--overwrite" in line, line
    assert snapshot(b) == before  # training.json, model.zip, checkpoints and evaluations as they were


def test_out_holding_a_finished_run_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "run"
    subprocess.run(train_command(out, "--eval-freq", "0", timesteps=ROLLOUT), cwd=tmp_path, check=True, timeout=120,
                   capture_output=True)
    before = snapshot(out)
    r = subprocess.run(train_command(out, "--eval-freq", "0", timesteps=ROLLOUT), cwd=tmp_path, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    (line,) = r.stderr.splitlines()
    assert f"--out {out} holds a run, finished at {ROLLOUT} of {ROLLOUT} steps" in line and "--overwrite" in line
    assert "--resume" not in line
    assert snapshot(out) == before


def test_run_dir_holding_another_runs_checkpoints_is_refused(interrupted: Path, tmp_path: Path) -> None:
    """A new --out whose --run-dir (e.g. the default runs/<name> of an --out outside runs/) holds the
    checkpoints of another run."""
    run_dir = tmp_path / "shared"
    shutil.copytree(interrupted / "checkpoints", run_dir / "checkpoints")
    r = subprocess.run([*train_command(tmp_path / "new", timesteps=ROLLOUT), "--run-dir", str(run_dir)],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    (line,) = r.stderr.splitlines()
    assert "--run-dir holds files of another run" in line and str(run_dir / "checkpoints") in line, line
    assert not (tmp_path / "new").exists()


def test_overwrite_replaces_the_run(interrupted: Path, tmp_path: Path) -> None:
    b = tmp_path / "b"
    shutil.copytree(interrupted, b)
    old_checkpoints = sorted(p.name for p in (b / "checkpoints").iterdir())
    subprocess.run([*train_command(b, "--eval-freq", "0", "--checkpoint-freq", "0", timesteps=ROLLOUT),
                    "--overwrite"], cwd=tmp_path, check=True, timeout=120, capture_output=True)
    rec = record(b)
    assert rec["status"] == "finished" and rec["num_timesteps_model"] == ROLLOUT and len(rec["segments"]) == 1
    assert old_checkpoints and not list((b / "checkpoints").glob("*"))  # the old run's checkpoints are gone
    assert not (b / "eval" / "evaluations.npz").exists() and not (b / "best_model.zip").exists()
    assert "--overwrite" in rec["argv"]  # recorded with the run's arguments (a --resume does not repeat it)


def test_resume_of_a_run_started_with_overwrite_keeps_its_files(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = subprocess.Popen([*train_command(out, "--checkpoint-freq", "1024", "--eval-freq", "512"), "--overwrite"],
                            cwd=tmp_path, stderr=subprocess.DEVNULL)
    stop_when(proc, signal.SIGINT, lambda: latest_save(out) is not None and len(evaluations(out)) >= 2)
    kept = evaluations(out)
    checkpoints = sorted(p.name for p in (out / "checkpoints").iterdir())
    subprocess.run([sys.executable, str(TRAIN), "--resume", str(out), "--no-progress-bar"], cwd=tmp_path,
                   check=True, timeout=300, capture_output=True)
    assert evaluations(out)[: len(kept)] == kept
    assert set(checkpoints) <= {p.name for p in (out / "checkpoints").iterdir()}
