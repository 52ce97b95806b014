"""train/benchmark.py: the cells and their hyperparameter files, and a tiny suite end to end (2 algorithms x 2
training seeds x a few thousand steps), killed in the middle of a cell and resumed: the finished cells are not
rerun, the interrupted one continues from its checkpoint, the aggregate is rliable's on the recorded per-seed
figures, and the report regenerates byte for byte from the JSON files."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from quadcone_gym.benchmark import TASKS, cells, select
from quadcone_gym.benchmark.cells import HYPERPARAMS_DIR, Cell, hyperparams_entry, parse_seeds
from quadcone_gym.training.hyperparams import ALGORITHMS, algorithm_arguments, normalize_arguments

ROOT = Path(__file__).resolve().parents[1]
BENCHMARK = ROOT / "train" / "benchmark.py"


def test_every_cell_has_a_file_of_its_task_s_env_keywords_and_budget() -> None:
    for cell in cells(seeds=(0,)):
        path, hp = hyperparams_entry(cell)
        assert hp["n_timesteps"] == TASKS[cell.task].budget, path
    assert {p.name for p in HYPERPARAMS_DIR.glob("*.yml")} == {c.hyperparams_path().name for c in cells(seeds=(0,))}


def test_a_file_of_another_budget_or_mode_is_refused(tmp_path: Path) -> None:
    cell = Cell("v0_rotor_loss", "sac", 0)
    text = cell.hyperparams_path().read_text()
    (tmp_path / "sac_v0_rotor_loss.yml").write_text(text.replace("n_timesteps: 300000", "n_timesteps: 1000"))
    with pytest.raises(ValueError, match="n_timesteps 1000 is not the task's budget 300000"):
        hyperparams_entry(cell, tmp_path)
    assert hyperparams_entry(cell, tmp_path, budget=1000)[1]["n_timesteps"] == 1000
    (tmp_path / "sac_v0_rotor_loss.yml").write_text(text.replace("mode: rotor_loss", "mode: healthy"))
    with pytest.raises(ValueError, match="env_kwargs .*healthy.* are not task v0_rotor_loss's"):
        hyperparams_entry(cell, tmp_path)


@pytest.mark.parametrize("cell", cells(seeds=(0,)), ids=lambda c: c.id)
def test_every_file_builds_its_algorithm(cell: Cell) -> None:
    from quadcone_gym.benchmark.runner import update_to_data
    from quadcone_gym.training.hyperparams import algorithm_class, policy_class
    from quadcone_gym.training.ppo import make_vec_env

    _, hp = hyperparams_entry(cell)
    kwargs, normalize, _ = algorithm_arguments(cell.algorithm, hp, int(hp["n_envs"]), 8)
    assert normalize
    assert 0 < update_to_data(cell.algorithm, kwargs, int(hp["n_envs"])) <= 1
    kwargs = algorithm_arguments(cell.algorithm, hp, 2, 8)[0]  # PPO's minibatch fits the smaller rollout
    env = make_vec_env(TASKS[cell.task].env_id, hp["env_kwargs"], 2, 0)
    model = algorithm_class(cell.algorithm)(policy_class(hp["policy"]), env, **kwargs)
    assert model.__class__.__name__ == ALGORITHMS[cell.algorithm].rpartition(".")[2]
    if cell.algorithm == "td3":
        assert np.allclose(model.action_noise._sigma, 0.1)


def test_update_to_data_counts_gradient_steps_per_env_step() -> None:
    from quadcone_gym.benchmark.runner import update_to_data

    assert update_to_data("sac", {"train_freq": 1, "gradient_steps": 1}, 8) == 1 / 8
    assert update_to_data("tqc", {"train_freq": 2, "gradient_steps": 4}, 4) == 4 / 8
    # 64 x 64 = 4096 steps per rollout, 4 minibatches of 1024, 10 epochs.
    assert update_to_data("ppo", {"n_steps": 64, "batch_size": 1024, "n_epochs": 10}, 64) == 40 / 4096


def test_rl_zoo3_s_normalize_forms_are_read() -> None:
    assert normalize_arguments({"normalize": "dict(norm_obs=True, norm_reward=False)"}) == (
        True, {"norm_obs": True, "norm_reward": False})
    assert normalize_arguments({"normalize": {"norm_reward": False}}) == (True, {"norm_reward": False})
    assert normalize_arguments({"normalize": True, "normalize_kwargs": {"clip_obs": 5.0}}) == (True, {"clip_obs": 5.0})
    assert normalize_arguments({}) == (False, {})
    with pytest.raises(ValueError, match="normalize must be"):
        normalize_arguments({"normalize": 3})
    with pytest.raises(ValueError, match="normalize: cannot evaluate"):
        normalize_arguments({"normalize": "dict(norm_obs=Ture)"})


def test_noise_keys_need_each_other_and_a_known_type() -> None:
    hp = {"n_envs": 1, "policy": "MlpPolicy", "env_kwargs": {}}
    with pytest.raises(ValueError, match="noise_type must be one of normal, ornstein-uhlenbeck, got 'pink'"):
        algorithm_arguments("td3", {**hp, "noise_type": "pink", "noise_std": 0.1}, 1, 8)
    with pytest.raises(ValueError, match="noise_std must be a number > 0"):
        algorithm_arguments("td3", {**hp, "noise_type": "normal", "noise_std": -1}, 1, 8)
    with pytest.raises(ValueError, match="noise_std needs a noise_type"):
        algorithm_arguments("td3", {**hp, "noise_std": 0.1}, 1, 8)
    with pytest.raises(ValueError, match="unknown hyperparameter n_epochs .*SAC's"):
        algorithm_arguments("sac", {**hp, "n_epochs": 3}, 1, 8)
    with pytest.raises(ValueError, match="algorithm must be one of ppo, sac, td3, tqc, ppo_lstm, got 'dqn'"):
        algorithm_arguments("dqn", hp, 1, 8)


def test_cells_run_seed_by_seed_and_are_selected_by_pattern() -> None:
    all_cells = cells(("ppo", "sac"), ("v0_rotor_loss", "v1_hover"), (0, 100))
    assert [c.id for c in all_cells[:4]] == ["ppo/v0_rotor_loss/0", "sac/v0_rotor_loss/0", "ppo/v1_hover/0",
                                            "sac/v1_hover/0"]
    assert [c.id for c in select(all_cells, ["sac/*/100"])] == ["sac/v0_rotor_loss/100", "sac/v1_hover/100"]
    assert len(select(all_cells, None)) == 8
    with pytest.raises(ValueError, match="'a2c/\\*/\\*' matches no cell"):
        select(all_cells, ["a2c/*/*"])
    with pytest.raises(ValueError, match="overlap the reserved evaluation seeds"):
        parse_seeds("0,990")
    assert parse_seeds("0,100,0") == (0, 100)


@pytest.mark.parametrize(("args", "message"), [
    (["--algorithms", "ppo,dqn"], "--algorithms must be among ppo, sac, td3, tqc, ppo_lstm, got 'dqn'"),
    (["--cells", "ppo/v2/*"], "--cells: 'ppo/v2/\\*' matches no cell"),
    (["--seeds", "1050"], "--seeds|training seeds 1050..1081 overlap"),
    (["--budget", "0"], "expected an integer >= 1, got 0"),
    (["--conditions", "windy"], "--conditions: 'windy' is not one of"),
])
def test_bad_arguments_are_one_line_naming_them(args: list[str], message: str) -> None:
    r = subprocess.run([sys.executable, str(BENCHMARK), "--list", *args], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert re.search(message, r.stderr), r.stderr


# --- the tiny suite, end to end ---------------------------------------------------------------------------

BUDGET = 6144
PPO_TINY = """QuadCone-v0:
  env_kwargs:
    mode: rotor_loss
  n_envs: 8
  n_timesteps: 6144
  policy: MlpPolicy
  n_steps: 64
  batch_size: 256
  n_epochs: 2
  normalize: true
  policy_kwargs: "dict(net_arch=[32, 32])"
"""
SAC_TINY = """QuadCone-v0:
  env_kwargs:
    mode: rotor_loss
  n_envs: 4
  n_timesteps: 6144
  policy: MlpPolicy
  buffer_size: 10000
  learning_starts: 256
  batch_size: 64
  train_freq: 1
  gradient_steps: 2
  normalize: "dict(norm_obs=True, norm_reward=False)"
  policy_kwargs: "dict(net_arch=[32, 32])"
"""
REPS = 300
CURVE_REPS = 100


def suite_command(tmp: Path, *extra: str) -> list[str]:
    return [sys.executable, str(BENCHMARK), "--algorithms", "ppo,sac", "--tasks", "v0_rotor_loss", "--seeds", "0,100",
            "--hyperparams-dir", str(tmp / "hp"), "--results", str(tmp / "results"), "--runs", str(tmp / "runs"),
            "--doc", str(tmp / "benchmark.md"), "--budget", str(BUDGET), "--curve-points", "3", "--curve-episodes",
            "2", "--final-episodes", "2", "--conditions", "--reps", str(REPS), "--curve-reps", str(CURVE_REPS),
            *extra]


def read(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


@pytest.mark.slow
def test_a_tiny_suite_killed_mid_cell_resumes_and_aggregates_as_rliable_does(tmp_path: Path) -> None:
    from rliable import library, metrics

    (tmp_path / "hp").mkdir()
    (tmp_path / "hp" / "ppo_v0_rotor_loss.yml").write_text(PPO_TINY)
    (tmp_path / "hp" / "sac_v0_rotor_loss.yml").write_text(SAC_TINY)
    results, runs = tmp_path / "results", tmp_path / "runs"
    first = results / "cells" / "v0_rotor_loss" / "ppo_seed0.json"
    victim = runs / "v0_rotor_loss" / "sac" / "seed0" / "progress.json"
    proc = subprocess.Popen(suite_command(tmp_path), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)
    deadline = time.time() + 600
    while time.time() < deadline and proc.poll() is None:
        progress = read(victim)
        if progress is not None and len(progress["curve"]) == 1:
            os.killpg(proc.pid, signal.SIGKILL)  # in the middle of the second cell, after its first checkpoint
            break
        time.sleep(0.05)
    out1 = proc.communicate()[0]
    assert proc.returncode == -signal.SIGKILL, out1
    killed = read(victim)
    assert killed is not None and len(killed["curve"]) == 1, out1
    assert not (results / "cells" / "v0_rotor_loss" / "sac_seed0.json").exists()
    done_text, done_mtime = first.read_text(), first.stat().st_mtime_ns

    r = subprocess.run(suite_command(tmp_path), cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "ppo/v0_rotor_loss/0: done before; skipped" in r.stdout
    steps = killed["num_timesteps"]
    assert f"sac/v0_rotor_loss/0: resuming from {steps} of {BUDGET} steps" in r.stdout
    assert first.read_text() == done_text and first.stat().st_mtime_ns == done_mtime  # not rerun

    resumed = read(results / "cells" / "v0_rotor_loss" / "sac_seed0.json")
    assert [s["start_timesteps"] for s in resumed["segments"]] == [0, steps]
    assert resumed["segments"][0]["end_timesteps"] == steps
    assert all(seg["commit"] == resumed["versions"].get("commit") for seg in resumed["segments"])
    assert resumed["curve"][0] == killed["curve"][0]  # the curve goes on from the checkpoint's
    assert [p["steps"] for p in resumed["curve"]] == [BUDGET // 3, 2 * BUDGET // 3, BUDGET]
    assert resumed["num_timesteps"] == BUDGET and resumed["update_to_data"] == 2 / 4

    # The aggregate is rliable's on the per-seed figures of the records.
    agg = read(results / "aggregate.json")
    records = {(p.stem.split("_seed")[0], int(p.stem.split("_seed")[1])): read(p)
               for p in (results / "cells" / "v0_rotor_loss").glob("*.json")}
    assert sorted(records) == [("ppo", 0), ("ppo", 100), ("sac", 0), ("sac", 100)]
    for algo in ("ppo", "sac"):
        entry = agg["tasks"]["v0_rotor_loss"]["algorithms"][algo]
        assert entry["seeds"] == [0, 100]
        for metric in ("success_rate", "return_mean", "pos_rms_mean"):
            per_seed = [records[(algo, s)]["final"][metric] for s in (0, 100)]
            assert entry["final"][metric]["per_seed"] == per_seed
            np.random.seed(0)  # noqa: NPY002  (rliable's resampling draws from the global stream)
            point, interval = library.get_interval_estimates(
                {"x": np.array(per_seed).reshape(-1, 1)}, lambda x: np.array([metrics.aggregate_iqm(x)]),
                reps=REPS, random_state=np.random.RandomState(0))
            assert entry["final"][metric]["iqm"] == pytest.approx(point["x"][0], abs=1e-6)
            assert entry["final"][metric]["ci"] == pytest.approx(interval["x"][:, 0], abs=1e-6)

    # The report regenerates byte for byte from the JSON files.
    doc = tmp_path / "benchmark.md"
    text, aggregate_text = doc.read_text(), (results / "aggregate.json").read_text()
    assert "| sac | 2 |" in text and "ppo_v0_rotor_loss.yml" in text
    doc.unlink()
    r = subprocess.run(suite_command(tmp_path, "--report"), cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert doc.read_text() == text
    assert (results / "aggregate.json").read_text() == aggregate_text
    assert (results / "curves_v0_rotor_loss.png").is_file()


# --- the hyperparameter search ------------------------------------------------------------------------------

def test_a_candidate_is_scored_by_its_last_curve_points_alone() -> None:
    from quadcone_gym.benchmark.search import SCORE_POINTS, chosen, score

    def record(*success: float) -> dict[str, Any]:
        return {"curve": [{"success_rate": s, "return_mean": 100 * s} for s in success]}

    assert SCORE_POINTS == 3
    assert score(record(1.0, 0.0, 0.5, 0.5, 0.8)) == pytest.approx((0.6, 60.0))
    # An early peak does not win over a later plateau; a tie goes to the first listed.
    assert chosen({"early": record(1.0, 1.0, 0.2, 0.2, 0.2), "late": record(0.0, 0.0, 0.5, 0.5, 0.5)}) == "late"
    assert chosen({"a": record(0.5, 0.5, 0.5), "b": record(0.5, 0.5, 0.5)}) == "a"


def test_a_candidate_file_is_the_committed_one_with_the_candidate_s_values(tmp_path: Path) -> None:
    import yaml

    from quadcone_gym.benchmark.search import candidate_file

    path = candidate_file("v0_rotor_loss", "sac", "lr_1e-3", tmp_path)
    entry = yaml.safe_load(path.read_text())["QuadCone-v0"]
    committed = yaml.safe_load(Cell("v0_rotor_loss", "sac", 0).hyperparams_path().read_text())["QuadCone-v0"]
    assert entry == {**committed, "learning_rate": 1.0e-3}
    assert hyperparams_entry(Cell("v0_rotor_loss", "sac", 0), tmp_path)[1]["learning_rate"] == 1.0e-3


@pytest.mark.slow
def test_a_tiny_search_trains_every_candidate_on_development_seeds_and_reports_them(tmp_path: Path) -> None:
    from quadcone_gym.benchmark.search import (
        CANDIDATES,
        SEARCH_SEED,
        record_path,
        run_search,
        search_records,
        write_search_report,
    )

    (tmp_path / "hp").mkdir()
    (tmp_path / "hp" / "ppo_v0_rotor_loss.yml").write_text(PPO_TINY)
    records = tmp_path / "records"
    args = {"hyperparams_dir": tmp_path / "hp", "budget": BUDGET, "curve_points": 2, "curve_episodes": 2,
            "log": lambda m: None}
    run_search(tmp_path / "runs", records, ("v0_rotor_loss",), ("ppo",), **args)
    found = search_records(records)
    assert set(found["v0_rotor_loss"]["ppo"]) == set(CANDIDATES["ppo"])
    for name, values in CANDIDATES["ppo"].items():
        r = json.loads(record_path(records, "v0_rotor_loss", "ppo", name).read_text())
        assert r["development_only"] and r["final"] is None and r["seed"] == SEARCH_SEED
        assert r["hyperparams"]["learning_rate"] == values["learning_rate"] and len(r["curve"]) == 2
    # a second run finds every record and trains nothing
    before = {p: p.stat().st_mtime_ns for p in records.rglob("*.json")}
    run_search(tmp_path / "runs", records, ("v0_rotor_loss",), ("ppo",), **args)
    assert before == {p: p.stat().st_mtime_ns for p in records.rglob("*.json")}
    doc = tmp_path / "search.md"
    write_search_report(records, doc)
    assert all(name in doc.read_text() for name in CANDIDATES["ppo"])


def test_the_committed_files_hold_the_search_s_choice() -> None:
    from quadcone_gym.benchmark.search import CANDIDATES, chosen, search_records

    found = search_records(ROOT / "docs" / "benchmark" / "search")
    for task in TASKS:
        assert set(found.get(task, {})) == set(CANDIDATES), f"{task}'s search covers every algorithm"
    for task, algorithms in found.items():
        for algorithm, candidates in algorithms.items():
            assert set(candidates) == set(CANDIDATES[algorithm]), (task, algorithm)
    for cell in cells(seeds=(0,)):
        best = chosen(found[cell.task][cell.algorithm])
        _, hp = hyperparams_entry(cell)
        for key, value in CANDIDATES[cell.algorithm][best].items():
            assert hp[key] == value, f"{cell.id}: the search chose {best}"


def test_the_readme_quotes_the_committed_aggregate() -> None:
    from quadcone_gym.benchmark.report import readme_tables

    text = (ROOT / "README.md").read_text()
    block = re.search(r"<!-- begin docs/benchmark/summary.md -->\n(.*?)<!-- end docs/benchmark/summary.md -->", text,
                      re.S)
    agg = ROOT / "docs" / "benchmark" / "aggregate.json"
    assert block is not None and agg.is_file(), "the README quotes docs/benchmark/summary.md"
    # python train/benchmark.py --report --readme writes the summary and refills the README's copy.
    summary = (ROOT / "docs" / "benchmark" / "summary.md").read_text()
    assert summary == readme_tables(json.loads(agg.read_text()))
    assert block.group(1) == summary


def test_a_cell_another_live_run_holds_is_left_to_it_and_a_dead_run_s_is_taken_over(tmp_path: Path) -> None:
    from quadcone_gym.benchmark.runner import LOCK, _lock, run_cell

    cell = Cell("v0_rotor_loss", "ppo", 0)
    work = cell.work_dir(tmp_path / "runs")
    work.mkdir(parents=True)
    (work / LOCK).write_text(str(os.getpid()))  # a live owner
    assert run_cell(cell, tmp_path / "results", tmp_path / "runs") == "busy"
    assert not _lock(work)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (work / LOCK).write_text(dead.stdout.strip())  # an owner that has exited
    assert _lock(work)
    assert (work / LOCK).read_text() == str(os.getpid())


def test_a_record_names_the_commit_its_run_loaded() -> None:
    from quadcone_gym.benchmark import runner

    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    if head.returncode != 0:
        pytest.skip("not a git checkout")
    assert runner.LOADED_COMMIT == head.stdout.strip()
    assert runner._versions()["commit"] == runner.LOADED_COMMIT
    assert isinstance(runner.LOADED_DIRTY, bool)


def test_an_interval_does_not_depend_on_numpy_s_global_stream_and_leaves_it_as_it_was() -> None:
    pytest.importorskip("rliable")

    from quadcone_gym.benchmark.aggregate import iqm_interval

    scores = [0.36, 0.08, 0.38, 0.1, 0.56]  # five distinct seeds: the bootstrap's percentiles move with its draws
    found = set()
    for seed in (1, 5):  # numpy's legacy global stream, which rliable's resampling reads
        np.random.seed(seed)  # noqa: NPY002
        # each call finds the global stream where the last one left it
        found.update(iqm_interval(scores, 2000) for _ in range(3))
        after = np.random.randint(2**31)  # noqa: NPY002
        assert after == np.random.RandomState(seed).randint(2**31), "the caller's stream moved"
    assert len(found) == 1, found
