"""train/: the PPO training loop end to end, and the committed policies against docs/results."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

# Imported, not importorskip'ed: a broken torch or stable-baselines3 install fails these tests.
import stable_baselines3  # noqa: F401
import torch  # noqa: F401

from quadcone_gym.evaluation import PPOPolicy, evaluate_mode, open_loop_policy, report, run_episode, zero_policy
from quadcone_gym.evaluation.cli import DEFAULT_TEMPLATE
from quadcone_gym.protocol import (
    check_seed_range,
    curriculum_seed,
    overlaps_protocol,
    protocol_seeds,
    runner_seeds,
    segment_seed,
)

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results" / "results.json"
MODES = ("healthy", "rotor_loss", "fault_injection")
CHECK_EPISODES = 10
TARGET = np.array([0.0, 0.0, 1.0])


@pytest.mark.slow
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
    table = [line for line in (res / "results.md").read_text().splitlines() if line.startswith("| rotor_loss |")]
    assert [line.split(" | ")[1] for line in table] == ["ppo", "open_loop", "zero"]
    for line, row in zip(table, data["rows"], strict=True):
        assert f"| {row['return_mean']:.1f} ± {row['return_std']:.1f} |" in line
        assert f"| {row['pos_rms_mean']:.3f} | {row['max_tilt_mean']:.1f} |" in line
    png = (res / "trajectories_rotor_loss.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_training_refuses_evaluation_seeds(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="reserved evaluation seeds"):
        check_seed_range(990, 16, "training")
    check_seed_range(0, 16, "training")
    check_seed_range(1100, 16, "training")


def test_derived_training_seeds_keep_their_values_and_avoid_the_protocol() -> None:
    # The seeds the committed runs used: a resumed segment's next block (past 1000-1099), a curriculum
    # phase's (1_000_000 per phase) and an RLlib runner's sub-envs (from 2**20).
    assert [segment_seed(0, 8, k) for k in range(3)] == [0, 8, 16]
    assert segment_seed(984, 8, 1) == 992 and segment_seed(984, 8, 2) == 1100 and segment_seed(992, 8, 1) == 1100
    assert curriculum_seed(0, 7) == 1_000_007 and curriculum_seed(2, 0) == 3_000_000
    assert runner_seeds(3, 4) == [2**20 + 12, 2**20 + 13, 2**20 + 14, 2**20 + 15]
    for seed in (0, 500, 984, 992, 1099, 5000):
        for k in range(4):
            assert not overlaps_protocol(segment_seed(seed, 8, k + 1), 8)
            assert not overlaps_protocol(curriculum_seed(k, seed))
        assert not any(overlaps_protocol(s) for s in runner_seeds(seed, 64))


def protocol_episode(env: gym.Env, policy: Any, seed: int) -> dict[str, Any]:
    """EVALUATION.md's per-episode record, from the raw state: distances from the position, tilt from the
    quaternion (cos tilt = 1 - 2(x² + y²)), the reset included."""
    obs, _ = env.reset(seed=seed)

    def look() -> tuple[float, float]:
        s = env.unwrapped.state()  # type: ignore[attr-defined]
        w, x, y, z = s[6:10] / np.linalg.norm(s[6:10])
        return float(np.linalg.norm(s[:3] - TARGET)), math.degrees(math.acos(min(1.0, 1 - 2 * (x * x + y * y))))

    d, t = look()
    distances, tilts = [d], [t]
    ret, steps = 0.0, 0
    while True:
        obs, r, terminated, truncated, _ = env.step(policy(obs, env))
        ret, steps = ret + float(r), steps + 1
        d, t = look()
        distances.append(d)
        tilts.append(t)
        if terminated or truncated:
            break
    survived = bool(truncated and not terminated)
    return {"ret": ret, "survived": survived, "success": survived and max(distances) <= 0.5, "steps": steps,
            "pos_rms": float(np.sqrt(np.mean(np.square(distances)))), "max_tilt": max(tilts),
            "max_distance": max(distances)}


@pytest.mark.parametrize(("controller", "succeeds"), [pytest.param("ppo", True, marks=pytest.mark.slow),
                                                      ("zero", False)])
def test_episode_metrics_follow_the_protocol(controller: str, succeeds: bool) -> None:
    # The committed rotor_loss policy hovers through the episode (success and survival branches);
    # the zero action drifts away and is terminated (the failure branches).
    policy = PPOPolicy(ROOT / "models" / "rotor_loss" / "model.zip") if controller == "ppo" else zero_policy
    env = gym.make("QuadCone-v0", mode="rotor_loss")
    ep = run_episode(env, policy, 1000)
    ref = protocol_episode(env, policy, 1000)
    assert ep.success is succeeds and ep.survived is succeeds
    assert ep.steps == ref["steps"] and (ep.steps == 1000) is succeeds
    assert ep.ret == pytest.approx(ref["ret"], rel=1e-12)
    assert ep.pos_rms == pytest.approx(ref["pos_rms"], rel=1e-12)
    assert ep.max_distance == pytest.approx(ref["max_distance"], rel=1e-12)
    assert ep.max_tilt == pytest.approx(ref["max_tilt"], abs=1e-4)  # from the float32 obs[14]
    assert (ep.survived, ep.success) == (ref["survived"], ref["success"])
    if not succeeds:
        assert ref["max_distance"] > 2.0


def committed_rows() -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = json.loads(RESULTS.read_text())["rows"]
    return rows


# The PPO rows fly the committed policies' networks through 10 episodes: seconds a row, marked slow.
@pytest.mark.parametrize("row", [pytest.param(r, marks=pytest.mark.slow) if r["controller"] == "ppo" else r
                                 for r in committed_rows()], ids=lambda r: f"{r['mode']}-{r['controller']}")
def test_committed_results_reproduce_episode_by_episode(row: dict[str, Any], monkeypatch: pytest.MonkeyPatch) -> None:
    # The first protocol episodes of every row of docs/results/results.json, flown again with the
    # committed model. Open-loop and zero rows reproduce bitwise on one machine; the PPO rows carry
    # float32 rounding of the network (MKL kernels differ between CPUs), which the closed loop grows to
    # a few 1e-2 in a 1000-step return (3e-5 relative), hence the relative bound on the return.
    monkeypatch.chdir(ROOT)  # the rows name their models relative to the repository
    policy = {"ppo": lambda: PPOPolicy(Path(row["model"])), "open_loop": lambda: open_loop_policy,
              "zero": lambda: zero_policy}[row["controller"]]()
    seeds = protocol_seeds(CHECK_EPISODES)
    episodes, _ = evaluate_mode(row["mode"], policy, seeds)
    for got, want in zip(episodes, row["episodes"][:CHECK_EPISODES], strict=True):
        where = f"{row['mode']} {row['controller']} seed {want['seed']}"
        assert got.seed == want["seed"]
        assert (got.success, got.survived, got.steps, got.fault_time) == \
            (want["success"], want["survived"], want["steps"], want["fault_time"]), where
        assert got.ret == pytest.approx(want["ret"], rel=1e-4, abs=1e-3), where
        for key in ("pos_rms", "max_distance", "max_tilt"):
            assert getattr(got, key) == pytest.approx(want[key], abs=1e-3), f"{where}: {key}"


def test_committed_rows_summarise_their_episodes() -> None:
    data = json.loads(RESULTS.read_text())
    assert data["seeds"] == [1000, 1099] and data["episodes"] == 100
    assert {(r["mode"], r["controller"]) for r in data["rows"]} == {(m, c) for m in MODES
                                                                      for c in ("ppo", "open_loop", "zero")}
    for r in data["rows"]:
        eps = r["episodes"]
        assert [e["seed"] for e in eps] == list(range(1000, 1100))
        rets = np.array([e["ret"] for e in eps])
        assert r["return_mean"] == pytest.approx(rets.mean(), rel=1e-12)
        assert r["return_std"] == pytest.approx(rets.std(), rel=1e-12)
        assert r["success_rate"] == np.mean([e["success"] for e in eps])
        assert r["survived_rate"] == np.mean([e["survived"] for e in eps])
        assert r["pos_rms_mean"] == pytest.approx(np.mean([e["pos_rms"] for e in eps]), rel=1e-12)
        assert r["max_tilt_mean"] == pytest.approx(np.mean([e["max_tilt"] for e in eps]), rel=1e-12)
        for e in eps:
            assert e["success"] == (e["survived"] and e["max_distance"] <= 0.5)
            assert e["survived"] == (e["steps"] == 1000)


def test_docs_quote_the_committed_results(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # The tables of the README, docs/results.md and docs/results/results.md, regenerated from
    # results.json with the evaluation's own table functions (quadcone_gym.evaluation.report): a hand edit or
    # a stale copy fails.
    monkeypatch.chdir(ROOT)  # models_table reads each row's training.json by its relative path
    data = json.loads(RESULTS.read_text())
    fix = "rerun python train/evaluate.py --report docs/results.md and copy its README table"

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    header = "| mode | controller | return (mean ± std) | success | pos_rms [m] | max_tilt [deg] |"
    block = re.search(re.escape(header) + r"\n(?:\|.*\|\n)+", readme)
    assert block, "README has no results table"
    assert block.group(0) == report.readme_table(data["rows"]), f"README's results table is stale: {fix}"

    written = tmp_path / "results.md"
    report.write_report(written, DEFAULT_TEMPLATE, data, tmp_path / "results")
    committed = (ROOT / "docs" / "results.md").read_text()
    assert written.read_text() == committed, f"docs/results.md is stale: {fix}"

    seeds = data["seeds"]
    table = (f"Generated by `{data['command']}`: {data['episodes']} episodes per row, reset seeds "
             f"{seeds[0]}-{seeds[1]}.\n\n" + report.markdown_table(data["rows"]))
    assert (ROOT / "docs" / "results" / "results.md").read_text() == table, f"docs/results/results.md is stale: {fix}"
