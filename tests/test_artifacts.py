"""A policy and its normalisation statistics are one artifact: named by one rule, refused when incomplete
or made for another env, written atomically; checkpoints evaluate exactly like the final model."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import pickle
import resource
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

# Imported, not importorskip'ed: a broken torch or stable-baselines3 install fails these tests.
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from quadcone_gym import artifacts
from quadcone_gym.evaluation import cli as evaluate_cli
from quadcone_gym.evaluation import vecnormalize_path
from quadcone_gym.sb3 import QuadConeSB3VecEnv
from quadcone_gym.training import ppo_cli
from quadcone_gym.training.records import RunRecord

ROOT = Path(__file__).resolve().parents[1]

#: Hyperparameters small enough for a training run of a few thousand steps in a second or two.
TINY_YAML = """\
QuadCone-v0:
  n_envs: 4
  n_timesteps: 4096
  policy: MlpPolicy
  n_steps: 64
  batch_size: 64
  gamma: 0.99
  learning_rate: 3.0e-4
  n_epochs: 2
  normalize: true
  policy_kwargs: "dict(net_arch=dict(pi=[32, 32], vf=[32, 32]))"
"""


def tiny_hyperparams(directory: Path) -> Path:
    path = directory / "tiny.yml"
    path.write_text(TINY_YAML)
    return path


def train_command(hp: Path, out: Path, timesteps: int, *extra: str) -> list[str]:
    return [sys.executable, str(ROOT / "train" / "train.py"), "--mode", "rotor_loss", "--hyperparams", str(hp),
            "--timesteps", str(timesteps), "--out", str(out), "--run-dir", str(out), "--tensorboard-log", "",
            "--no-progress-bar", *extra]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 1024-step rotor_loss run: checkpoints at 512 and 1024 steps (the end), a periodic evaluation."""
    d = tmp_path_factory.mktemp("tiny_run")
    out = d / "run"
    subprocess.run(train_command(tiny_hyperparams(d), out, 1024, "--checkpoint-freq", "512", "--eval-freq", "512",
                                 "--eval-episodes", "1"), cwd=d, check=True, timeout=300)
    return out


def evaluate_rows(tmp: Path, model: Path, *extra: str, episodes: int = 3) -> list[dict[str, Any]]:
    out = tmp / f"eval_{model.stem}_{len(extra)}"
    assert evaluate_cli.main(["--modes", "rotor_loss", "--controllers", "ppo", "--model", f"rotor_loss={model}",
                          "--episodes", str(episodes), "--plot-episodes", "0", "--out", str(out), *extra]) == 0
    rows: list[dict[str, Any]] = json.loads((out / "results.json").read_text())["rows"]
    return rows


def metrics(row: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in row.items() if k not in ("command", "model", "vecnormalize", "wall_time_s",
                                                      "training_command")}


def test_naming_rule() -> None:
    rule = artifacts.stats_path
    assert rule(Path("models/rotor_loss/model.zip")) == Path("models/rotor_loss/vecnormalize.pkl")
    assert rule("out/best_model.zip") == Path("out/best_vecnormalize.pkl")
    # The issue's checkpoint: stable-baselines3's CheckpointCallback names its statistics this way.
    assert rule("runs/quickstart/model/checkpoints/ppo_rotor_loss_299968_steps.zip") == \
        Path("runs/quickstart/model/checkpoints/ppo_rotor_loss_vecnormalize_299968_steps.pkl")
    assert rule("a/policy.zip") == Path("a/policy_vecnormalize.pkl")
    assert artifacts.checkpoint_path("c", "ppo_healthy", 512) == Path("c/ppo_healthy_512_steps.zip")
    assert artifacts.checkpoint_steps("c/ppo_healthy_512_steps.zip") == 512
    assert artifacts.checkpoint_steps("c/model.zip") is None
    assert vecnormalize_path(Path("x/model.zip")) == Path("x/vecnormalize.pkl")


@pytest.mark.slow
def test_committed_models_load_with_their_statistics() -> None:
    for mode in ("healthy", "rotor_loss", "fault_injection"):
        loaded = artifacts.load(ROOT / "models" / mode / "model.zip", QuadConeSB3VecEnv(1))
        assert loaded.stats_path == ROOT / "models" / mode / "vecnormalize.pkl"
        assert loaded.vecnormalize.training is False and loaded.vecnormalize.obs_rms.count > 1e6


#: SHA-256 of the entries of each committed policy file as committed before the files recorded the checksum of
#: their statistics (commit 92c84fa, ``git show 92c84fa:models/<name>/model.zip``): recording it must leave
#: the weights (policy.pth), the optimizer state and the data as they were. The robust policy was retrained
#: since (with the loop latency); its entries are those train.py wrote, the checksum beside them.
COMMITTED_ENTRIES = {
    "fault_injection": {
        "data": "f495d0fb55fc9936afae8d53628c00c454ac6707e1360597abacfe6d27b8ced4",
        "pytorch_variables.pth": "07c7431cf6005e7d8f367d79e995f63e2f9b981a37e3437b795d058f9af4308b",
        "policy.pth": "4e89640b5317e2aa7819f316158aed237372b797f9e2b1806657bddcf7235fca",
        "policy.optimizer.pth": "f5a42d48b6194604432d7af82dbbbe4e6c98b3f17c234fc7a05a4427dcef93ad",
    },
    "healthy": {
        "data": "913ce63b3633fe1eaa48a89f9aca12b57c6addbaab4075b797c23105cdc7569a",
        "pytorch_variables.pth": "07c7431cf6005e7d8f367d79e995f63e2f9b981a37e3437b795d058f9af4308b",
        "policy.pth": "89b01a4a063f615ffbef55fe8017c8556d7f84dacb7ead8b169af9fd3e6dd027",
        "policy.optimizer.pth": "8df1b292755d2be585ce12b177b0eab0f145e4ffc159e5a2915b79d160e2b506",
    },
    "robust": {
        "data": "b161a3f25d5d659a50ce1c1180856b7397b69b93d36d32b6f0f81812bde932a8",
        "pytorch_variables.pth": "07c7431cf6005e7d8f367d79e995f63e2f9b981a37e3437b795d058f9af4308b",
        "policy.pth": "89ed7a8a54d5f2fb43b438d969863f2b3d830a5d824477fc99c1557c6610f3c7",
        "policy.optimizer.pth": "63724bbb87f9cb3bc12d249dfde6bcaf3c494dfed7c54e97487e4e692bd979b7",
    },
    "rotor_loss": {
        "data": "52bc2dfc661a050fb23bd1007e56b14bdcd88bed2bd53f8a2fa56beae058f659",
        "pytorch_variables.pth": "07c7431cf6005e7d8f367d79e995f63e2f9b981a37e3437b795d058f9af4308b",
        "policy.pth": "0f81155289f9a8b35a9184dc7b456a00c76b7f472ae5d1d2b896523aa2f81af8",
        "policy.optimizer.pth": "42b46f1e14787a4de372ecd209512a0b41ca324b89d844cd8372ed31d69e0e27",
    },
}


def entries(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def without_fingerprint(src: Path, dst: Path) -> Path:
    """A copy of the policy file ``src`` without the record of its statistics (as stable-baselines3 saves one)."""
    with zipfile.ZipFile(dst, "w") as out:
        for name, data in entries(src).items():
            if name != artifacts.FINGERPRINT:
                out.writestr(name, data)
    return dst


@pytest.mark.parametrize("name", list(COMMITTED_ENTRIES))
def test_committed_models_record_their_statistics_with_their_weights_unchanged(name: str) -> None:
    model = ROOT / "models" / name / "model.zip"
    found = entries(model)
    assert found.pop(artifacts.FINGERPRINT).decode() == \
        hashlib.sha256((model.parent / "vecnormalize.pkl").read_bytes()).hexdigest()
    digests = {entry: hashlib.sha256(data).hexdigest() for entry, data in found.items()}
    assert {k: v for k, v in digests.items() if k in COMMITTED_ENTRIES[name]} == COMMITTED_ENTRIES[name]
    assert set(found) == {*COMMITTED_ENTRIES[name], "_stable_baselines3_version", "system_info.txt"}


@pytest.mark.parametrize("name", list(COMMITTED_ENTRIES))
def test_every_committed_model_refuses_statistics_not_its_own(name: str, tmp_path: Path) -> None:
    """The issue's case: models/rotor_loss/model.zip beside healthy's vecnormalize.pkl flew without complaint
    (return -11.8, 0 % success); every committed model now refuses another model's statistics."""
    names = list(COMMITTED_ENTRIES)
    other = names[(names.index(name) + 1) % len(names)] if name != "rotor_loss" else "healthy"
    shutil.copy(ROOT / "models" / name / "model.zip", tmp_path / "model.zip")
    shutil.copy(ROOT / "models" / other / "vecnormalize.pkl", tmp_path / "vecnormalize.pkl")
    env_id, env_kwargs = artifacts.trained_env(ROOT / "models" / name / "model.zip")  # the observation it reads
    venv = QuadConeSB3VecEnv(1, env_id=env_id, **env_kwargs)
    with pytest.raises(artifacts.StatisticsMismatchError, match=r"vecnormalize\.pkl is not the statistics file"):
        artifacts.load(tmp_path / "model.zip", venv)


def test_record_statistics_adds_the_checksum_and_keeps_every_entry(tmp_path: Path) -> None:
    src = ROOT / "models" / "healthy"
    model = without_fingerprint(src / "model.zip", tmp_path / "model.zip")
    shutil.copy(src / "vecnormalize.pkl", tmp_path / "vecnormalize.pkl")
    before = entries(model)
    r = subprocess.run([sys.executable, "-m", "quadcone_gym.artifacts", "record-statistics", str(model)], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    after = entries(model)
    digest = after.pop(artifacts.FINGERPRINT).decode()
    assert after == before and digest == hashlib.sha256((src / "vecnormalize.pkl").read_bytes()).hexdigest()
    assert f"sha256:{digest}" in r.stdout
    assert artifacts.record_statistics(model) == digest and entries(model)[artifacts.FINGERPRINT] == digest.encode()
    (tmp_path / "vecnormalize.pkl").write_bytes((ROOT / "models" / "rotor_loss" / "vecnormalize.pkl").read_bytes())
    with pytest.raises(artifacts.StatisticsMismatchError, match="already records statistics"):
        artifacts.record_statistics(model)
    r = subprocess.run([sys.executable, "-m", "quadcone_gym.artifacts", "record-statistics", str(model)], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1 and "already records" in r.stderr, r.stderr


@pytest.mark.slow
def test_checkpoint_and_final_model_with_the_same_weights_evaluate_identically(tiny_run: Path,
                                                                               tmp_path: Path) -> None:
    final = tiny_run / "model.zip"
    checkpoint = tiny_run / "checkpoints" / "ppo_rotor_loss_1024_steps.zip"
    # The last checkpoint is taken at the end of training: the final model's weights and statistics.
    a, b = PPO.load(final, device="cpu"), PPO.load(checkpoint, device="cpu")
    for (ka, va), (kb, vb) in zip(a.policy.state_dict().items(), b.policy.state_dict().items(), strict=True):
        assert ka == kb and torch.equal(va, vb), ka
    with open(tiny_run / "vecnormalize.pkl", "rb") as f, \
            open(tiny_run / "checkpoints" / "ppo_rotor_loss_vecnormalize_1024_steps.pkl", "rb") as g:
        sa, sb = pickle.load(f), pickle.load(g)
    assert np.array_equal(sa.obs_rms.mean, sb.obs_rms.mean) and sa.obs_rms.count == sb.obs_rms.count

    row_final, = evaluate_rows(tmp_path, final)
    row_checkpoint, = evaluate_rows(tmp_path, checkpoint)
    assert metrics(row_checkpoint) == metrics(row_final)
    assert row_checkpoint["vecnormalize"].endswith("ppo_rotor_loss_vecnormalize_1024_steps.pkl")
    assert row_final["vecnormalize"].endswith("vecnormalize.pkl")
    # Without its statistics the same policy flies differently: what the 0 % came from.
    row_raw, = evaluate_rows(tmp_path, checkpoint, "--no-normalization")
    assert row_raw["vecnormalize"] is None and "--no-normalization" in row_raw["command"]
    assert row_raw["episodes"] != row_checkpoint["episodes"]


@pytest.mark.slow
def test_checkpoint_without_its_statistics_is_refused_naming_the_file(
        tiny_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    lone = tmp_path / "ppo_rotor_loss_512_steps.zip"
    shutil.copy(tiny_run / "checkpoints" / lone.name, lone)
    expected = str(tmp_path / "ppo_rotor_loss_vecnormalize_512_steps.pkl")
    with pytest.raises(artifacts.MissingStatisticsError) as info:
        artifacts.load(lone, QuadConeSB3VecEnv(1))
    assert expected in str(info.value)

    with pytest.raises(SystemExit) as exit_info:
        evaluate_cli.main(["--modes", "rotor_loss", "--controllers", "ppo", "--model", f"rotor_loss={lone}",
                       "--episodes", "1", "--out", str(tmp_path / "e")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert expected in err and "--no-normalization" in err

    # Fine-tuning from it: an error naming the file, not fresh statistics.
    with pytest.raises(SystemExit) as exit_info:
        ppo_cli.main(["--mode", "rotor_loss", "--hyperparams", str(tiny_hyperparams(tmp_path)), "--init-model",
                    str(lone), "--out", str(tmp_path / "ft"), "--timesteps", "256", "--tensorboard-log", ""])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert expected in err and "--fresh-statistics" in err


@pytest.mark.slow
def test_fine_tuning_from_a_checkpoint_continues_its_statistics(tiny_run: Path, tmp_path: Path) -> None:
    checkpoint = tiny_run / "checkpoints" / "ppo_rotor_loss_512_steps.zip"
    with open(artifacts.stats_path(checkpoint), "rb") as f:
        before = pickle.load(f).obs_rms.count
    out = tmp_path / "ft"
    subprocess.run(train_command(tiny_hyperparams(tmp_path), out, 256, "--init-model", str(checkpoint),
                                 "--eval-freq", "0", "--checkpoint-freq", "0"),
                   cwd=tmp_path, check=True, timeout=300)
    with open(out / "vecnormalize.pkl", "rb") as f:
        after = pickle.load(f).obs_rms.count
    assert after == pytest.approx(before + 256 + 4)  # 256 steps and one reset of the 4 envs, added to them
    record = json.loads((out / "training.json").read_text())
    assert record["num_timesteps_model"] == 512 + 256 and record["status"] == "finished"


class WideObservations(gym.ObservationWrapper):  # type: ignore[type-arg]
    """QuadCone-v0 with one more observation entry, or fewer actions: an env of another version."""

    def __init__(self, obs_dim: int = 36, act_dim: int = 8) -> None:
        super().__init__(gym.make("QuadCone-v0", mode="rotor_loss"))
        if obs_dim != 35:
            self.observation_space = gym.spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (act_dim,), np.float32)
        self.obs_dim = obs_dim

    def observation(self, observation: Any) -> Any:
        return np.resize(observation, self.obs_dim).astype(np.float32)


@pytest.mark.parametrize(("obs_dim", "act_dim", "named"), [(36, 8, ("(36,)", "(35,)")), (35, 4, ("(4,)", "(8,)"))])
def test_policy_for_another_env_is_refused_with_both_shapes(obs_dim: int, act_dim: int, named: tuple[str, str],
                                                            tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    venv = VecNormalize(DummyVecEnv([lambda: WideObservations(obs_dim, act_dim)]))
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=16, device="cpu")
    path, stats = artifacts.save(model, tmp_path / "model.zip", venv)
    assert stats == tmp_path / "vecnormalize.pkl" and stats.is_file()
    with pytest.raises(artifacts.SpaceMismatchError) as info:
        artifacts.load(path, QuadConeSB3VecEnv(1))
    what = "observation" if obs_dim != 35 else "action"
    assert all(n in str(info.value) for n in named) and what in str(info.value), info.value

    with pytest.raises(SystemExit) as exit_info:
        evaluate_cli.main(["--modes", "rotor_loss", "--controllers", "ppo", "--model", f"rotor_loss={path}",
                       "--episodes", "1", "--out", str(tmp_path / "e")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert all(n in err for n in named), err

    with pytest.raises(SystemExit) as exit_info:
        ppo_cli.main(["--mode", "rotor_loss", "--hyperparams", str(tiny_hyperparams(tmp_path)), "--init-model",
                    str(path), "--out", str(tmp_path / "ft"), "--timesteps", "256", "--tensorboard-log", ""])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert all(n in err for n in named), err


def test_a_v0_model_on_a_v1_env_is_refused_with_both_shapes() -> None:
    v1 = QuadConeSB3VecEnv(1, preset="v1")
    v0 = QuadConeSB3VecEnv(1)
    assert v1.observation_space.shape != v0.observation_space.shape
    with pytest.raises(artifacts.SpaceMismatchError) as info:
        artifacts.load(ROOT / "models" / "rotor_loss" / "model.zip", v1)
    message = str(info.value)
    assert f"shape {v0.observation_space.shape}" in message and f"shape {v1.observation_space.shape}" in message


@pytest.mark.slow
def test_statistics_saved_with_another_policy_are_refused(tiny_run: Path, tmp_path: Path) -> None:
    # A kill between the two renames of a save, or a hand copy, can put foreign statistics beside a policy.
    shutil.copy(tiny_run / "checkpoints" / "ppo_rotor_loss_512_steps.zip", tmp_path / "model.zip")
    shutil.copy(tiny_run / "vecnormalize.pkl", tmp_path / "vecnormalize.pkl")
    with pytest.raises(artifacts.StatisticsMismatchError, match=r"vecnormalize\.pkl is not the statistics file"):
        artifacts.load(tmp_path / "model.zip", QuadConeSB3VecEnv(1))


def test_statistics_of_another_env_are_refused(tmp_path: Path) -> None:
    # A policy file without a fingerprint (as stable-baselines3 saves one), beside statistics of a 36-entry
    # observation.
    without_fingerprint(ROOT / "models" / "rotor_loss" / "model.zip", tmp_path / "model.zip")
    venv = VecNormalize(DummyVecEnv([lambda: WideObservations(36)]))
    (tmp_path / "vecnormalize.pkl").write_bytes(pickle.dumps(venv))
    with pytest.raises(artifacts.SpaceMismatchError, match=r"vecnormalize\.pkl.*\(36,\).*\(35,\)"):
        artifacts.load(tmp_path / "model.zip", QuadConeSB3VecEnv(1))


# --- atomic writes ---------------------------------------------------------------------------------------


@contextlib.contextmanager
def file_size_limit(limit: int) -> Iterator[None]:
    """Writes that would make any file larger than ``limit`` bytes fail (EFBIG), as on a full disk."""
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    previous = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # an error to raise, not a signal to die of
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
        signal.signal(signal.SIGXFSZ, previous)


def leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".tmp"))


@pytest.mark.slow
def test_failed_writes_leave_the_old_files_intact(tiny_run: Path, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("model.zip", "vecnormalize.pkl"):
        shutil.copy(tiny_run / name, tmp_path / name)
    record = RunRecord(tmp_path / "training.json", {"segments": [], "status": "running"})
    record.update()
    old = {name: (tmp_path / name).read_bytes() for name in ("model.zip", "vecnormalize.pkl", "training.json")}
    loaded = artifacts.load(tmp_path / "model.zip", QuadConeSB3VecEnv(4), training=True)
    loaded.vecnormalize.obs_rms.count += 1.0  # something new to save
    assert len(old["model.zip"]) > 20_000

    # A write that fails part way, for real: the file-size limit stops each write at 8 kB.
    with file_size_limit(8192):
        with pytest.raises(OSError, match="File too large"):
            artifacts.save(loaded.model, tmp_path / "model.zip", loaded.vecnormalize)
        with pytest.raises(OSError, match="File too large"):
            record.update(status="finished", notes=["x" * 100] * 100)
        with pytest.raises(OSError, match="File too large"):
            artifacts.atomic_write_text(tmp_path / "results.md", "new\n" * 5000)

    for name, content in old.items():
        assert (tmp_path / name).read_bytes() == content, name
    assert not (tmp_path / "results.md").exists()
    assert leftovers(tmp_path) == []
    artifacts.load(tmp_path / "model.zip", QuadConeSB3VecEnv(1))  # still the good pair

    # A failure after the statistics were written but before the policy's rename keeps the old pair too.
    calls: list[str] = []
    real_replace = os.replace

    def replace_then_fail(src: Any, dst: Any) -> None:
        calls.append(str(dst))
        if str(dst).endswith("model.zip"):
            raise OSError(5, "Input/output error")
        real_replace(src, dst)

    monkeypatch.setattr(artifacts.os, "replace", replace_then_fail)
    with pytest.raises(OSError, match="Input/output"):
        artifacts.save(loaded.model, tmp_path / "model.zip", loaded.vecnormalize)
    monkeypatch.undo()
    assert calls[0].endswith("vecnormalize.pkl")  # renamed first, then put back
    for name in ("model.zip", "vecnormalize.pkl"):
        assert (tmp_path / name).read_bytes() == old[name], name
    assert leftovers(tmp_path) == []


KILLED_WRITER = """
import os, sys, time
from quadcone_gym import artifacts
def slow_fsync(fd):
    print("writing", flush=True)
    time.sleep(60)
os.fsync = slow_fsync
artifacts.atomic_write_bytes(sys.argv[1], b"new" * 100000)
"""


def test_a_kill_during_a_write_leaves_the_previous_file(tmp_path: Path) -> None:
    target = tmp_path / "training.json"
    target.write_text('{"status": "finished"}\n')
    proc = subprocess.Popen([sys.executable, "-c", KILLED_WRITER, str(target)], stdout=subprocess.PIPE,
                            cwd=tmp_path, text=True)
    assert proc.stdout is not None
    assert proc.stdout.readline() == "writing\n"  # killed with the new content written, not yet renamed
    proc.kill()
    proc.wait(timeout=30)
    assert target.read_text() == '{"status": "finished"}\n'
    assert len(leftovers(tmp_path)) == 1  # the abandoned temporary file


# --- interruption and resume -----------------------------------------------------------------------------


def wait_for(predicate: Any, proc: subprocess.Popen[bytes], timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert proc.poll() is None, f"training ended (rc {proc.returncode}) before the first checkpoint"
        assert time.monotonic() < deadline, "no checkpoint in time"
        time.sleep(0.01)


def latest_save(out: Path) -> Any:
    path = out / "training.json"  # written atomically: complete whenever it exists
    return json.loads(path.read_text()).get("latest_save") if path.is_file() else None


def stats_count(path: Path) -> float:
    with open(path, "rb") as f:
        return float(pickle.load(f).obs_rms.count)


BUDGET = 12288
N_ENVS = 4


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=lambda s: s.name)
@pytest.mark.slow
def test_interrupted_training_resumes_to_its_budget(sig: signal.Signals, tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = subprocess.Popen(train_command(tiny_hyperparams(tmp_path), out, BUDGET, "--checkpoint-freq", "1024",
                                          "--eval-freq", "1024", "--eval-episodes", "1"),
                            cwd=tmp_path, stderr=subprocess.PIPE)
    wait_for(lambda: latest_save(out) is not None, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    record = json.loads((out / "training.json").read_text())
    saved = record["num_timesteps_model"]
    assert 1024 <= saved < BUDGET and saved % (64 * N_ENVS) == 0  # the state after an update
    best = record.get("best_model")
    if sig == signal.SIGKILL:
        assert proc.returncode == -sig
        assert record["status"] == "running"
        stats = artifacts.stats_path(out / record["latest_save"]["model"])
        assert stats.parent.name == "checkpoints"
    else:
        assert proc.returncode == 128 + sig, err.decode()
        assert record["status"] == "interrupted" and record["segments"][0]["signal"] == sig.name
        assert record["latest_save"] == {"model": "model.zip", "num_timesteps": saved}
        assert b"--resume" in err
        stats = out / "vecnormalize.pkl"
        assert PPO.load(out / "model.zip", device="cpu").num_timesteps == saved
    count = stats_count(stats)
    assert count == pytest.approx(1e-4 + saved + N_ENVS)  # every step's observations and the first reset's
    if sig == signal.SIGTERM:
        return  # resumes as SIGINT does

    subprocess.run([sys.executable, str(ROOT / "train" / "train.py"), "--resume", str(out), "--no-progress-bar"],
                   cwd=ROOT, check=True, timeout=300)
    record = json.loads((out / "training.json").read_text())
    assert record["status"] == "finished" and record["num_timesteps_model"] == BUDGET
    assert [s["status"] for s in record["segments"]] == ["killed" if sig == signal.SIGKILL else "interrupted",
                                                         "finished"]
    assert record["segments"][1]["start_timesteps"] == saved
    assert len(record["commands"]) == 2 and "--resume" in record["commands"][1]
    model = PPO.load(out / "model.zip", device="cpu")
    assert model.num_timesteps == BUDGET and model._total_timesteps == BUDGET  # the original schedule's end
    assert model._current_progress_remaining == 0.0
    # The statistics continued from the save's: its samples, then the resumed steps and their first reset.
    assert stats_count(out / "vecnormalize.pkl") == pytest.approx(count + (BUDGET - saved) + N_ENVS)
    assert (out / "checkpoints" / f"ppo_rotor_loss_{BUDGET}_steps.zip").is_file()
    # The periodic evaluation's log and best return carry on (a worse model never replaces the best).
    with np.load(out / "eval" / "evaluations.npz") as log:
        assert log["timesteps"][0] == 1024 and log["timesteps"][-1] > saved
    if best is not None:
        assert record["best_model"]["mean_reward"] >= best["mean_reward"]

    row, = evaluate_rows(tmp_path, out / "model.zip", episodes=2)
    assert row["vecnormalize"].endswith("vecnormalize.pkl") and len(row["episodes"]) == 2
    assert row["training_command"] == record["commands"]


@pytest.mark.slow
def test_resume_refuses_a_finished_run_and_other_settings(tiny_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        ppo_cli.main(["--resume", str(tiny_run)])
    assert "has finished (1024 steps)" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        ppo_cli.main(["--resume", str(tiny_run), "--timesteps", "5"])
    assert "--timesteps cannot be given beside it" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        ppo_cli.main(["--resume", str(tiny_run / "checkpoints")])
    assert f"no {tiny_run / 'checkpoints' / 'training.json'}" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        ppo_cli.main(["--fresh-statistics", "--out", str(tiny_run / "x")])
    assert "--fresh-statistics only applies to --init-model" in capsys.readouterr().err


@pytest.mark.slow
def test_ctrl_c_during_the_quickstart_saves_the_run(tmp_path: Path) -> None:
    # Ctrl-C in a terminal signals the whole foreground process group: the quickstart and its train.py.
    # The quickstart waits for train.py to save instead of killing it.
    proc = subprocess.Popen([sys.executable, str(ROOT / "train" / "quickstart.py"), "--timesteps", "40960",
                             "--episodes", "1", "--out", str(tmp_path / "qs")], cwd=tmp_path, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    out = tmp_path / "qs" / "model"
    wait_for(lambda: latest_save(out) is not None, proc)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err.decode()
    record = json.loads((out / "training.json").read_text())
    assert record["status"] == "interrupted" and record["latest_save"]["model"] == "model.zip"
    assert f"--resume {out}" in err.decode()
    artifacts.load(out / "model.zip", QuadConeSB3VecEnv(1))


def test_trained_env_reads_the_record_beside_the_policy(tmp_path: Path) -> None:
    from quadcone_gym.artifacts import trained_env

    assert trained_env(tmp_path / "model.zip") == ("QuadCone-v0", {})
    (tmp_path / "training.json").write_text(json.dumps({"mode": "rotor_loss"}))  # a record before env_id
    assert trained_env(tmp_path / "model.zip") == ("QuadCone-v0", {"mode": "rotor_loss"})
    (tmp_path / "training.json").write_text(json.dumps({"env_id": "QuadCone-v1", "mode": "healthy",
                                                        "env_kwargs": {"mode": "fault_injection", "gust_max": 0}}))
    expected = ("QuadCone-v1", {"mode": "fault_injection", "gust_max": 0})
    assert trained_env(tmp_path / "model.zip") == expected
    assert trained_env(tmp_path / "checkpoints" / "ppo_x_8192_steps.zip") == expected
    assert trained_env(ROOT / "models" / "robust" / "model.zip") == (
        "QuadCone-v1", {"mode": "fault_injection", "action_delay_range": [0.0, 0.02],
                        "observation_delay_range": [0.0, 0.01], "action_history": 4})
