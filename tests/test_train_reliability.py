"""train/train.py loses nothing and records what it does: a run's folder is never overwritten without
--overwrite, the budget is what PPO trains (whole rollouts), and the periodic evaluation runs between updates
on one schedule that a resumed run keeps."""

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

# Every test runs train.py, most of them more than once.
pytestmark = pytest.mark.slow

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


def schedule(start: int, freq: int, end: int, rollout: int = ROLLOUT) -> list[int]:
    """The evaluations of a run from ``start`` to ``end``: at the first update boundary (a multiple of the
    rollout) at or after each multiple of ``freq`` from the start, and at the end when one is due there."""
    due, out = start + freq, []
    for boundary in range(start + rollout, end + 1, rollout):
        if boundary >= due:
            out.append(boundary)
            due = start + ((boundary - start) // freq + 1) * freq
    return out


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


# --- the budget and the evaluation schedule (issue 23, item 10) ----------------------------------------------


def test_timesteps_are_rounded_up_to_whole_rollouts_with_one_evaluation_per_due_update(tmp_path: Path) -> None:
    """The issue's case: --timesteps 1000 with rotor_loss's 16 envs x 512 steps trained 8192 steps and ran 42
    evaluations, 12 calls of env.step (192 steps) apart, all but one of the same policy within the one rollout.
    Now the budget is the rollout it needs, recorded as such, and the policy is evaluated after its update."""
    out = tmp_path / "runs" / "rl"
    r = subprocess.run([sys.executable, str(TRAIN), "--mode", "rotor_loss", "--timesteps", "1000", "--out", str(out),
                        "--tensorboard-log", "", "--no-progress-bar", "--eval-episodes", "1"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rec = record(out)
    assert rec["timesteps"] == 1000 and rec["rollout_timesteps"] == 16 * 512
    assert rec["target_timesteps"] == rec["num_timesteps_model"] == 8192
    assert evaluations(out) == [8192]
    assert [p.name for p in sorted((out / "checkpoints").glob("*.zip"))] == ["ppo_rotor_loss_8192_steps.zip"]
    assert "trained 8192 steps" in r.stdout
    help_text = subprocess.run([sys.executable, str(TRAIN), "--help"], capture_output=True, text=True,
                               timeout=120).stdout
    assert "rounded up to whole rollouts" in " ".join(help_text.split())


@pytest.mark.parametrize("eval_freq", [ROLLOUT, 300])
def test_schedule_of_an_uninterrupted_run(eval_freq: int, tmp_path: Path) -> None:
    out = tmp_path / "run"
    subprocess.run(train_command(out, "--eval-freq", str(eval_freq), "--checkpoint-freq", "0",
                                 timesteps=8 * ROLLOUT - 100), cwd=tmp_path, check=True, timeout=300,
                   capture_output=True)
    assert record(out)["target_timesteps"] == 8 * ROLLOUT
    assert evaluations(out) == schedule(0, eval_freq, 8 * ROLLOUT)


@pytest.mark.parametrize(("sig", "eval_freq"), [(signal.SIGKILL, ROLLOUT), (signal.SIGKILL, 300), (signal.SIGINT, 300)],
                         ids=["SIGKILL-every-rollout", "SIGKILL-every-300", "SIGINT-every-300"])
def test_a_resumed_run_keeps_the_evaluations_of_its_kept_steps_on_the_original_schedule(
        sig: signal.Signals, eval_freq: int, tmp_path: Path) -> None:
    """Killed after a checkpoint and after some evaluations past it (whose steps the resumed run drops), or
    interrupted mid-rollout; evaluated every rollout, or every 300 steps (not a multiple of the rollout). The
    issue's log after a resume kept the dropped steps' evaluations and moved the schedule (..., 16000, 20000,
    20384, 24384)."""
    out = tmp_path / "run"
    proc = subprocess.Popen(train_command(out, "--eval-freq", str(eval_freq), "--checkpoint-freq", "2048"),
                            cwd=tmp_path, stderr=subprocess.DEVNULL)

    def ready() -> bool:
        saved = latest_save(out)
        return saved is not None and any(t > saved for t in evaluations(out)) if sig == signal.SIGKILL \
            else saved is not None and len(evaluations(out)) >= 3

    stop_when(proc, sig, ready)
    saved = latest_save(out)
    assert saved is not None and saved < BUDGET
    if sig == signal.SIGKILL:
        assert any(t > saved for t in evaluations(out))  # evaluations of steps the resumed run drops
    subprocess.run([sys.executable, str(TRAIN), "--resume", str(out), "--no-progress-bar"], cwd=tmp_path,
                   check=True, timeout=300, capture_output=True)
    assert record(out)["num_timesteps_model"] == BUDGET
    assert evaluations(out) == schedule(0, eval_freq, BUDGET)
    with np.load(out / "eval" / "evaluations.npz") as log:
        assert log["results"].shape == log["ep_lengths"].shape == (len(schedule(0, eval_freq, BUDGET)), 1)


TINY_TQC_YAML = """\
QuadCone-v0:
  env_kwargs: {mode: rotor_loss}
  n_envs: 2
  n_timesteps: 2000
  policy: MlpPolicy
  learning_rate: 1.0e-3
  buffer_size: 10000
  learning_starts: 100
  batch_size: 32
  train_freq: 1
  gradient_steps: 1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=[16, 16], n_critics=2, n_quantiles=5)"
"""


def test_an_off_policy_run_killed_after_a_checkpoint_resumes_with_its_replay_buffer(tmp_path: Path) -> None:
    """--algo tqc: the checkpoint keeps the replay buffer beside it, the resumed run continues with every
    transition collected up to that checkpoint, and the finished policy flies through PPOPolicy (its algorithm
    read from the file) with SB3's own deterministic actions."""
    from quadcone_gym.evaluation import PPOPolicy
    from quadcone_gym.sb3 import QuadConeSB3VecEnv

    hp = tmp_path / "tqc.yml"
    hp.write_text(TINY_TQC_YAML)
    out = tmp_path / "run"
    command = [sys.executable, str(TRAIN), "--algo", "tqc", "--hyperparams", str(hp), "--timesteps", "2000",
               "--out", str(out), "--run-dir", str(out), "--tensorboard-log", "", "--no-progress-bar",
               "--eval-freq", "0", "--checkpoint-freq", "500"]
    proc = subprocess.Popen(command, cwd=tmp_path, stderr=subprocess.DEVNULL)
    stop_when(proc, signal.SIGKILL, lambda: (latest_save(out) or 0) >= 1000)
    saved = latest_save(out)
    assert saved is not None and saved < 2000
    checkpoint = out / record(out)["latest_save"]["model"]
    assert checkpoint.with_name(f"{checkpoint.stem}_replay_buffer.pkl").is_file()
    assert len(list(out.rglob("*_replay_buffer.pkl"))) == 1  # only the latest save's
    r = subprocess.run([sys.executable, str(TRAIN), "--resume", str(out), "--no-progress-bar"], cwd=tmp_path,
                       timeout=300, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-3000:]
    data = record(out)
    assert data["algorithm"] == "tqc" and data["status"] == "finished"
    assert data["num_timesteps_model"] == 2000
    assert [s["status"] for s in data["segments"]] == ["killed", "finished"]
    assert data["segments"][1]["replay_buffer"] == saved  # one transition per env step up to the checkpoint
    assert not list(out.rglob("*_replay_buffer.pkl"))  # a finished run keeps none
    policy = PPOPolicy(out / "model.zip", env_kwargs={"mode": "rotor_loss"})
    assert type(policy.model).__name__ == "TQC"
    env = QuadConeSB3VecEnv(3, mode="rotor_loss")
    env.seed(7)
    obs = env.reset()
    expected, _ = policy.model.predict(policy.vecnormalize.normalize_obs(obs), deterministic=True)
    np.testing.assert_allclose(policy.actions(obs), expected, atol=1e-5)
