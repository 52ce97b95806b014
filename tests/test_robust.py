"""The robust policy of QuadCone-v1 and what trains and measures it: train.py's env id and env_kwargs,
the action-rate penalty, the scenario rows of quadcone_gym.scenarios, the suite of train/evaluate.py and
the committed models/robust policy against its report (docs/robust_policy/results.json)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

# Imported, not importorskip'ed: a broken torch or stable-baselines3 install fails these tests.
import stable_baselines3  # noqa: F401
import torch  # noqa: F401

import quadcone_gym  # noqa: F401
from quadcone_gym import evaluation, scenarios
from quadcone_gym._cli import parse_env_kwargs
from quadcone_gym.evaluation import suite
from quadcone_gym.sb3 import ActionRatePenalty, QuadConeSB3VecEnv
from quadcone_gym.training import finished_run, hyperparams, ppo

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "models" / "robust" / "model.zip"
REPORT = ROOT / "docs" / "robust_policy" / "results.json"
#: Protocol seeds flown per fault pattern by the committed-policy test.
SEEDS_PER_PATTERN = 8


def config(**kwargs: object) -> dict[str, object]:
    return dict(QuadConeSB3VecEnv(1, preset="v1", **kwargs)._core.config())


# --- quadcone_gym.scenarios --------------------------------------------------------------------------

@pytest.mark.parametrize("family", scenarios.FAMILIES)
def test_a_fault_pattern_row_fails_exactly_its_family(family: str) -> None:
    """Over 40 resets, every episode's failed arms form a member of the family (the flags of the
    observation once the fault has struck), all at the first step or all mid-flight."""
    size = {"none": 0, "single": 1, "opposite": 2, "adjacent": 2, "triple": 3, "all": 4}[family]
    for at_start in (True, False):
        env = gym.make("QuadCone-v1", **scenarios.fault_pattern(family, at_start))
        members = set()
        for seed in range(40):
            obs, info = env.reset(seed=seed)
            flags = obs[34:38].copy()
            assert flags.sum() == (size if at_start else 0), (family, at_start, seed)
            sc = info["scenario"]
            failed = [k + 1 for k in np.flatnonzero(sc["fault_mask"])]
            assert len(failed) == size
            if size > 0:
                assert sc["fault_at_start"] == at_start
            if not at_start and size > 0:
                assert 1.0 <= sc["fault_time"] <= 5.0  # inside v1's fault_window
            if family == "opposite":
                assert failed in ([1, 3], [2, 4])
            if family == "adjacent":
                assert failed in ([1, 2], [2, 3], [3, 4], [1, 4])
            members.add(tuple(failed))
        if size in (1, 3):
            assert len(members) == 4, (family, members)  # every member is drawn


def test_conditions_put_each_part_at_its_bound_and_beyond() -> None:
    v1 = scenarios.preset_v1()
    lag = config(**scenarios.condition("lag"))
    assert lag["motor_tau_range"] == (v1["motor_tau_range"][1],) * 2
    assert lag["noise_position"] == 0 and lag["randomize_mass"] == 0 and lag["gust_max"] == 0
    assert config(**scenarios.condition("noise"))["motor_tau_range"] == (v1["motor_tau_range"][0],) * 2
    beyond = config(**scenarios.condition("all_x1.5"))
    assert beyond["motor_tau_range"][0] == pytest.approx(1.5 * v1["motor_tau_range"][1])
    assert beyond["noise_body_rates"] == pytest.approx(1.5 * v1["noise_body_rates"])
    assert beyond["gust_max"] == pytest.approx(1.5 * v1["gust_max"])
    # The model corner: heavier and weaker by 1.5 r, the action scaling that of the nominal vehicle.
    assert beyond["mass"] == pytest.approx(v1["mass"] * (1 + 1.5 * v1["randomize_mass"]))
    assert beyond["k_f"] == pytest.approx(v1["k_f"] * (1 - 1.5 * v1["randomize_k_f"]))
    assert beyond["rotor_rate_max"] == v1["rotor_rate_max"] and beyond["cone_rate_max"] == v1["cone_rate_max"]
    assert config(**scenarios.condition("ideal"))["motor_tau_range"] == (0.0, 0.0)
    assert config(**scenarios.condition("defaults")) == config()
    assert [c for c in scenarios.CONDITIONS if scenarios.beyond_training(c)] == \
        ["lag_x1.5", "noise_x1.5", "model_x1.5", "gusts_x1.5", "latency_x1.5", "all_x1.5", "ideal"]
    # Latency: 10 ms observation and 20 ms actuation delay at the bound, 1.5x beyond, drawn in the ranges.
    latency = config(**scenarios.condition("latency"))
    assert (latency["observation_delay"], latency["action_delay"], latency["noise_position"]) == (10, 20, 0)
    assert (beyond["observation_delay"], beyond["action_delay"]) == (15, 30)
    drawn = config(**scenarios.condition("latency_drawn"))
    assert drawn == config(observation_delay_range=[0.0, 0.01], action_delay_range=[0.0, 0.02])
    assert config(**scenarios.condition("lag"))["action_delay"] == 0
    with pytest.raises(ValueError, match="condition must be one of"):
        scenarios.condition("windy")
    with pytest.raises(ValueError, match="pattern must be one of"):
        scenarios.pattern("single/later")


# --- the action-rate penalty -------------------------------------------------------------------------

def test_action_rate_penalty_charges_the_change_of_the_clipped_action() -> None:
    """Over 5-step episodes (so that autoresets happen): the penalty is weight * mean |Δa| of the clipped
    actions, nothing on an episode's first step, and the env's own reward otherwise unchanged."""
    base = QuadConeSB3VecEnv(3, preset="v1", max_episode_steps=5, fault_window=(0.01, 0.04))
    base.seed(7)
    ref = QuadConeSB3VecEnv(3, preset="v1", max_episode_steps=5, fault_window=(0.01, 0.04))
    ref.seed(7)
    env = ActionRatePenalty(base, 0.5)
    env.reset()
    ref.reset()
    rng = np.random.default_rng(0)
    prev: np.ndarray | None = None
    first = np.ones(3, dtype=bool)
    ends = 0
    for t in range(17):
        a = rng.uniform(-1.5, 1.5, size=(3, 8)).astype(np.float32)
        _, r, done, infos = env.step(a)
        _, r_ref, done_ref, _ = ref.step(a)
        assert (done == done_ref).all()
        c = np.clip(a, -1, 1)
        change = np.where(first, 0.0, np.abs(c - (prev if prev is not None else c)).mean(axis=1))
        assert [i["action_rate"] for i in infos] == pytest.approx(change, abs=1e-6), t
        assert r == pytest.approx(r_ref - 0.5 * change, abs=1e-5), t
        prev, first = c, done.copy()
        ends += int(done.sum())
    assert ends >= 9  # every sub-env went through at least three autoresets
    with pytest.raises(ValueError, match="weight must be a finite number >= 0, got -1"):
        ActionRatePenalty(QuadConeSB3VecEnv(1), -1)


# --- train.py: env id and env_kwargs ------------------------------------------------------------------

def test_env_kwargs_come_from_the_yaml_then_mode_then_the_cli(tmp_path: Path) -> None:
    hp = tmp_path / "hp.yml"
    hp.write_text("QuadCone-v1:\n  env_kwargs:\n    failed_rotors: [1, 3]\n    gust_max: 0.2\n  n_timesteps: 10\n")
    env_id, entry = hyperparams.load_entry(hp)
    assert env_id == "QuadCone-v1" and entry["env_kwargs"] == {"failed_rotors": [1, 3], "gust_max": 0.2}
    kwargs, mode = ppo.env_settings(env_id, entry["env_kwargs"], "rotor_loss",
                                      parse_env_kwargs(["gust_max=0.3", "stuck_cones=[2]"]))
    assert mode == "rotor_loss"
    assert kwargs == {"failed_rotors": [1, 3], "gust_max": 0.3, "mode": "rotor_loss", "stuck_cones": [2]}
    venv = ppo.make_vec_env(env_id, kwargs, 2, 0).venv
    cfg = venv._core.config()
    assert (cfg["mode"], cfg["observation"], cfg["gust_max"], cfg["stuck_cones"]) == ("rotor_loss", "v1", 0.3, (2,))
    with pytest.raises(ValueError, match="expected key=value"):
        parse_env_kwargs(["gust_max"])
    two = tmp_path / "two.yml"
    two.write_text("QuadCone-v0: {n_timesteps: 1}\nQuadCone-v1: {n_timesteps: 1}\n")
    with pytest.raises(ValueError, match="choose one with --env"):
        hyperparams.load_entry(two)
    assert hyperparams.load_entry(two, "QuadCone-v0")[0] == "QuadCone-v0"


def test_the_robust_policy_trains_on_the_suites_latency_ranges() -> None:
    _, hp = hyperparams.load_entry(ROOT / "train" / "hyperparams" / "robust.yml")
    assert {k: tuple(hp["env_kwargs"][k]) for k in scenarios.LATENCY} == scenarios.LATENCY


def test_every_hyperparameter_file_names_its_mode() -> None:
    for path in sorted((ROOT / "train" / "hyperparams").glob("*.yml")):
        _, hp = hyperparams.load_entry(path)
        assert "mode" in hp["env_kwargs"], path.name


def test_vec_env_wrappers_are_read_as_rl_zoo3_reads_them() -> None:
    ((cls, kwargs),) = hyperparams.vec_env_wrappers([{"quadcone_gym.sb3.ActionRatePenalty": {"weight": 0.5}}])
    assert cls is ActionRatePenalty and kwargs == {"weight": 0.5}
    assert hyperparams.vec_env_wrappers("quadcone_gym.sb3.ActionRatePenalty") == [(ActionRatePenalty, {})]
    assert hyperparams.vec_env_wrappers(None) == []
    for bad, needle in (("quadcone_gym.sb3.QuadConeSB3VecEnv", "not a stable-baselines3 VecEnvWrapper"),
                        ("nowhere.Wrapper", "cannot import"), ([{"a.B": {}, "c.D": {}}], "one class name")):
        with pytest.raises(ValueError, match=needle):
            hyperparams.vec_env_wrappers(bad)
    venv = ppo.make_vec_env("QuadCone-v1", {}, 2, 0, hyperparams.vec_env_wrappers(
        [{"quadcone_gym.sb3.ActionRatePenalty": {"weight": 0.25}}])).venv
    assert isinstance(venv, ActionRatePenalty) and venv.weight == 0.25


@pytest.mark.slow
def test_bad_env_kwargs_are_usage_errors(tmp_path: Path) -> None:
    for extra, needle in ((["--env-kwargs", "gust_max=-1"], "gust_max"), (["--env-kwargs", "nonsense=1"], "nonsense"),
                          (["--env-kwargs", "gust_max"], "key=value")):
        r = subprocess.run([sys.executable, "train/train.py", "--hyperparams", "train/hyperparams/robust.yml",
                            "--out", str(tmp_path / "m"), *extra], cwd=ROOT, capture_output=True, text=True,
                           timeout=60)
        assert r.returncode == 2, r.stderr
        assert "--env-kwargs" in r.stderr and needle in r.stderr and "Traceback" not in r.stderr, r.stderr


@pytest.mark.slow
def test_v1_training_with_yaml_env_kwargs_then_the_suite_smoke(tmp_path: Path) -> None:
    """A few thousand steps on QuadCone-v1 with env_kwargs from the YAML and the CLI, then the suite
    loads the result."""
    hp = tmp_path / "hp.yml"
    hp.write_text((ROOT / "train" / "hyperparams" / "robust.yml").read_text().replace(
        "env_kwargs:\n", "env_kwargs:\n    gust_max: 0.25\n", 1))
    out = tmp_path / "model"
    subprocess.run(
        [sys.executable, "train/train.py", "--hyperparams", str(hp), "--timesteps", "2048", "--n-envs", "4",
         "--env-kwargs", "fault_at_start_probability=1.0", "--out", str(out), "--run-dir", str(tmp_path / "run"),
         "--tensorboard-log", "", "--eval-freq", "1024", "--eval-episodes", "1", "--no-progress-bar"],
        cwd=ROOT, check=True, timeout=180,
    )
    # The periodic evaluation runs on an env wrapped like the training env (the action-rate penalty between
    # the monitor and the normalisation), so that stable-baselines3 can sync their statistics.
    assert (tmp_path / "run" / "eval" / "evaluations.npz").is_file()
    record = json.loads((out / "training.json").read_text())
    assert record["env_id"] == "QuadCone-v1"
    assert record["env_kwargs"]["gust_max"] == 0.25 and record["env_kwargs"]["fault_at_start_probability"] == 1.0
    assert "quadcone_gym.sb3.ActionRatePenalty" in record["hyperparams"]["vec_env_wrapper"]
    res = tmp_path / "suite"
    subprocess.run(
        [sys.executable, "train/evaluate.py", "--suite", "--controllers", "robust", "open_loop", "--model",
         f"robust={out / 'model.zip'}", "--patterns", "none", "all/mid", "--conditions", "defaults", "lag_x1.5",
         "--sweeps", "lag", "--episodes", "2", "--out", str(res)],
        cwd=ROOT, check=True, timeout=300,
    )
    data = json.loads((res / "results.json").read_text())
    assert [(r["controller"], r["pattern"], r["condition"]) for r in data["rows"]] == [
        (c, p, k) for c in ("robust", "open_loop") for p in ("none", "all/mid") for k in ("defaults", "lag_x1.5")]
    assert all(r["episodes"]["seed"] == [1000, 1001] for r in data["rows"] if r["controller"] == "robust")
    assert all("episodes" not in r for r in data["rows"] if r["controller"] == "open_loop")
    assert data["rows"][1]["env_kwargs"]["motor_tau_range"][0] == pytest.approx(0.075)
    assert [len(s["points"]) for s in data["sweeps"]] == [6, 6]
    assert "| none |" in (res / "results.md").read_text()
    png = (res / "sweeps.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


# --- the committed robust policy ---------------------------------------------------------------------

@pytest.mark.parametrize("condition", ["defaults", "latency_drawn", "latency"])
@pytest.mark.slow
def test_the_robust_policy_flies_its_reported_success(condition: str) -> None:
    """A handful of protocol seeds per fault pattern at v1's defaults, with the loop latency drawn in its
    training ranges and at their bound (30 ms): the success is at least 80 % of the figure the report gives
    for that row (the row's keyword arguments are the suite's, the action history the policy's own)."""
    report = json.loads(REPORT.read_text())
    policy = suite.suite_policy("robust", {"robust": MODEL})
    seeds = list(range(1000, 1000 + SEEDS_PER_PATTERN))
    for pattern in scenarios.PATTERNS:
        row = next(r for r in report["rows"] if (r["controller"], r["pattern"], r["condition"]) ==
                   ("robust", pattern, condition))
        assert row["env_kwargs"] == {**scenarios.pattern(pattern), **scenarios.condition(condition),
                                     **suite.controller_kwargs("robust", {"robust": MODEL})}
        episodes, _ = evaluation.evaluate_batched(None, policy, seeds, env_id="QuadCone-v1",
                                                  env_kwargs=row["env_kwargs"])
        success = np.mean([e.success for e in episodes])
        assert success >= 0.8 * row["success_rate"], (pattern, success, row["success_rate"])


def test_seeds_script_takes_the_committed_run_only_for_its_own_hyperparameters(tmp_path: Path) -> None:
    record, hp = ROOT / "models" / "robust" / "training.json", ROOT / "train" / "hyperparams" / "robust.yml"
    assert finished_run(record, hp, None)["seed"] == 0
    assert finished_run(record, hp, 1024) is None  # another budget
    other = tmp_path / "robust.yml"
    other.write_text(hp.read_text().replace("gae_lambda: 0.95", "gae_lambda: 0.9"))
    assert finished_run(record, other, None) is None
    assert finished_run(tmp_path / "none" / "training.json", hp, None) is None


@pytest.mark.slow
def test_seeds_script_trains_measures_and_tabulates(tmp_path: Path) -> None:
    """train/seeds.py on a tiny budget: each seed trained and measured per fault pattern, the table with
    the median and the worst seed; a finished run is not trained again, unless its hyperparameters have
    changed since."""
    hp = tmp_path / "hp.yml"
    hp.write_text((ROOT / "train" / "hyperparams" / "robust.yml").read_text().replace("n_envs: 32", "n_envs: 4"))
    out = tmp_path / "seeds.md"
    cmd = [sys.executable, "train/seeds.py", "--hyperparams", str(hp), "--seeds", "3", "4", "--timesteps", "1024",
           "--runs", str(tmp_path / "runs"), "--committed", str(tmp_path / "none"), "--episodes", "1",
           "--out", str(out)]
    subprocess.run(cmd, cwd=ROOT, check=True, timeout=300, capture_output=True)
    text = out.read_text()
    assert "| pattern | seed 3 | seed 4 | median | worst |" in text
    assert sum(line.startswith("| ") and "/" in line.split("|")[1] for line in text.splitlines()) == 10
    data = json.loads(out.with_suffix(".json").read_text())
    assert [d["seed"] for d in data] == [3, 4] and all(len(d["success"]) == 11 for d in data)
    stamp = (tmp_path / "runs" / "seed_3" / "model.zip").stat().st_mtime_ns
    r = subprocess.run(cmd, cwd=ROOT, check=True, timeout=300, capture_output=True, text=True)
    assert "train.py" not in r.stdout  # both runs had finished: only measured again
    assert (tmp_path / "runs" / "seed_3" / "model.zip").stat().st_mtime_ns == stamp
    # A finished run of other hyperparameters is not reused: it is trained again.
    hp.write_text(hp.read_text().replace("gae_lambda: 0.95", "gae_lambda: 0.9"))
    r = subprocess.run([*cmd[:5], "3", *cmd[7:]], cwd=ROOT, check=True, timeout=300, capture_output=True, text=True)
    assert "train.py" in r.stdout and "--seed 3" in r.stdout
    assert (tmp_path / "runs" / "seed_3" / "model.zip").stat().st_mtime_ns != stamp


@pytest.mark.slow
def test_the_corner_screen_writes_its_rows(tmp_path: Path) -> None:
    """train/corner_screen.py: all with each part beyond its bound, all_x1.5 with each part and each pair back
    at it; 22 rows, each with its success and episode length."""
    out = tmp_path / "screen.md"
    r = subprocess.run([sys.executable, "train/corner_screen.py", "--episodes", "1", "--out", str(out)], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = [line.split(" | ") for line in out.read_text().splitlines() if line.startswith("| all")]
    assert len(rows) == 22
    assert [row[1] for row in rows[:2]] == ["none", "lag at x1.5"]
    assert rows[6][0] == "| all_x1.5" and rows[6][1] == "none" and rows[-1][1] == "gusts + latency at x1"
    assert all(0 < float(row[4].rstrip(" |")) <= 1000 for row in rows)
    bad = subprocess.run([sys.executable, "train/corner_screen.py", "--episodes", "0"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "--episodes must be at least 1" in bad.stderr
