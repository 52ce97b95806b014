"""train/: the PPO training loop end to end, and the committed policies against docs/results."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results" / "results.json"
MODES = ("healthy", "rotor_loss", "fault_injection")
CHECK_EPISODES = 10


def load_module(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"train_{name}", ROOT / "train" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_train_then_evaluate_smoke(tmp_path: Path) -> None:
    out = tmp_path / "model"
    subprocess.run(
        [sys.executable, "train/train.py", "--mode", "rotor_loss", "--timesteps", "2048", "--n-envs", "4",
         "--out", str(out), "--run-dir", str(tmp_path / "run"), "--tensorboard-log", str(tmp_path / "tb"),
         "--eval-freq", "1024", "--eval-episodes", "1", "--checkpoint-freq", "1024",
         "--no-progress-bar"],
        cwd=ROOT, check=True, timeout=120,
    )
    for name in ("model.zip", "vecnormalize.pkl", "best_model.zip", "training.json"):
        assert (out / name).exists(), name
    assert list((tmp_path / "run" / "checkpoints").glob("*.zip"))
    record = json.loads((out / "training.json").read_text())
    assert record["mode"] == "rotor_loss" and record["timesteps"] == 2048
    assert "train/train.py" in record["command"]

    res = tmp_path / "results"
    subprocess.run(
        [sys.executable, "train/evaluate.py", "--modes", "rotor_loss", "--model",
         f"rotor_loss={out / 'model.zip'}", "--episodes", "2", "--plot-episodes", "1", "--out", str(res)],
        cwd=ROOT, check=True, timeout=120,
    )
    data = json.loads((res / "results.json").read_text())
    assert data["seeds"] == [1000, 1001]
    assert [r["controller"] for r in data["rows"]] == ["ppo", "open_loop", "zero"]
    assert all([e["seed"] for e in r["episodes"]] == [1000, 1001] for r in data["rows"])
    assert data["rows"][0]["vecnormalize"] is not None
    assert (res / "results.md").exists() and (res / "trajectories_rotor_loss.png").exists()


def test_training_refuses_evaluation_seeds(tmp_path: Path) -> None:
    train = load_module("train")
    with pytest.raises(ValueError, match="reserved evaluation seeds"):
        train.check_seed_range(990, 16, "training")
    train.check_seed_range(0, 16, "training")
    train.check_seed_range(1100, 16, "training")


def test_episode_metrics_follow_the_protocol() -> None:
    import gymnasium as gym
    import numpy as np

    evaluate = load_module("evaluate")
    env = gym.make("QuadCone-v0", mode="rotor_loss")
    ep = evaluate.run_episode(env, evaluate.zero_policy, 1000)
    obs, info = env.reset(seed=1000)
    distances, ret, cos_tilt = [info["distance"]], 0.0, [obs[14]]
    while True:
        obs, r, term, trunc, info = env.step(np.zeros(8, dtype=np.float32))
        ret += r
        distances.append(info["distance"])
        cos_tilt.append(obs[14])
        if term or trunc:
            break
    assert ep.ret == pytest.approx(ret)
    assert ep.survived == (trunc and not term)
    assert ep.pos_rms == pytest.approx(float(np.sqrt(np.mean(np.square(distances)))))
    assert ep.max_tilt == pytest.approx(float(np.degrees(np.arccos(np.clip(min(cos_tilt), -1, 1)))),
                                        rel=1e-5)
    assert ep.success == (ep.survived and max(distances) <= 0.5)


def reported_success(mode: str) -> float:
    data = json.loads(RESULTS.read_text())
    rows = [r for r in data["rows"] if r["mode"] == mode and r["controller"] == "ppo"]
    assert len(rows) == 1, f"{RESULTS} has no single ppo row for {mode}"
    return float(rows[0]["success_rate"])


@pytest.mark.parametrize("mode", MODES)
def test_committed_model_matches_reported_success(mode: str) -> None:
    model = ROOT / "models" / mode / "model.zip"
    if not model.exists() or not RESULTS.exists():
        pytest.skip(f"no committed model or results for {mode}")
    evaluate = load_module("evaluate")
    seeds = list(range(evaluate.FIRST_SEED, evaluate.FIRST_SEED + CHECK_EPISODES))
    episodes, _ = evaluate.evaluate(mode, evaluate.PPOPolicy(model), seeds)
    success = evaluate.summarize(episodes)["success_rate"]
    assert success >= 0.8 * reported_success(mode)
