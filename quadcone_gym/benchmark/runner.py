"""Training one benchmark cell, resumably, and evaluating its final policy.

A cell trains in one ``learn`` call over the task's budget. At the first rollout boundary at or after each of
the task's curve points (after an update: the weights, the normalisation statistics, the replay buffer and the
step count are one consistent state) `CurveCallback` evaluates the policy on development seeds and writes a
checkpoint: ``ckpt_<steps>.zip`` with its statistics and, for an off-policy algorithm, its replay buffer, then
``progress.json`` (atomically, last), which names it and holds the curve so far. A cell whose ``progress.json``
exists resumes from that checkpoint (its learning-rate schedule continues, since ``learn`` runs to the same
total); the steps trained since are lost and trained again. A finished cell's record is written once, after
its final evaluation on the protocol's seeds; a cell with a record is never rerun.

Needs torch and stable-baselines3, and sb3-contrib for TQC and RecurrentPPO (the ``benchmark`` extra).
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import quadcone_gym

from .. import artifacts
from ..evaluation.policies import SB3Policy
from ..evaluation.report import display_path
from ..protocol import protocol_seeds, segment_seed
from ..training.hyperparams import (
    OFF_POLICY,
    algorithm_arguments,
    algorithm_class,
    hyperparams_record,
    integer_hyperparam,
    policy_class,
    vec_env_wrappers,
)
from .cells import HYPERPARAMS_DIR, Cell, Task, hyperparams_entry

__all__ = ["SUITE_CONDITIONS", "curve_callback", "evaluate_final", "final_seeds", "run_cell",
           "update_to_data"]

#: The robustness suite's columns every final policy flies (EVALUATION.md, "Robustness rows").
SUITE_CONDITIONS = ("defaults", "all", "all_x1.5")
PROGRESS = "progress.json"
LOCK = ".lock"


def _row_summary(summary: dict[str, float]) -> dict[str, float]:
    return {k: round(float(summary[k]), 6) for k in ("success_rate", "return_mean", "pos_rms_mean",
                                                     "max_tilt_mean")}


def _evaluate(model: Any, vecnormalize: Any, env_id: str, seeds: list[int], kwargs: dict[str, Any]) -> dict[str, float]:
    from ..evaluation import evaluate

    return _row_summary(evaluate(SB3Policy(model, vecnormalize), env_id, seeds, **kwargs).summary)


def _mean_of(rows: dict[str, dict[str, float]]) -> dict[str, float]:
    return {k: round(float(np.mean([r[k] for r in rows.values()])), 6)
            for k in ("success_rate", "return_mean", "pos_rms_mean", "max_tilt_mean")}


def final_seeds(episodes: int | None = None) -> list[int]:
    """The protocol seeds a final policy flies: the first ``episodes`` of them, default all 100."""
    return protocol_seeds(episodes) if episodes is not None else protocol_seeds()


def evaluate_final(model: Any, vecnormalize: Any, task: Task, seeds: list[int],
                   conditions: tuple[str, ...] = SUITE_CONDITIONS) -> tuple[dict[str, Any], dict[str, Any]]:
    """The final policy by the protocol: each of the task's rows on ``seeds`` (`final_seeds`) and their mean;
    and each suite condition of ``conditions`` on ``QuadCone-v1``, every fault pattern (a row reused where
    the task's row is the same episodes)."""
    from .. import scenarios

    rows = {name: _evaluate(model, vecnormalize, task.env_id, seeds, {**task.env_kwargs, **kw})
            for name, kw in task.final_rows.items()}
    final = {"rows": rows, **_mean_of(rows)}
    suite: dict[str, Any] = {}
    for condition in conditions:
        columns = {}
        for pattern in scenarios.PATTERNS:
            kwargs = {**scenarios.pattern(pattern), **scenarios.condition(condition), **task.suite_kwargs}
            reuse = (task.env_id == "QuadCone-v1" and pattern in rows
                     and {**task.env_kwargs, **task.final_rows[pattern]} == kwargs)
            columns[pattern] = (rows[pattern] if reuse
                                else _evaluate(model, vecnormalize, "QuadCone-v1", seeds, kwargs))["success_rate"]
        suite[condition] = {"rows": columns, "success_rate": round(float(np.mean(list(columns.values()))), 6)}
    return final, suite


def update_to_data(algorithm: str, kwargs: dict[str, Any], n_envs: int) -> float:
    """Gradient steps per env step: an off-policy algorithm's ``gradient_steps`` per ``train_freq`` steps of
    every env; PPO's epochs times minibatches per rollout of ``n_steps`` x ``n_envs``."""
    if algorithm in OFF_POLICY:
        return float(kwargs.get("gradient_steps", 1)) / (float(kwargs.get("train_freq", 1)) * n_envs)
    rollout = int(kwargs.get("n_steps", 2048)) * n_envs
    minibatches = -(-rollout // int(kwargs.get("batch_size", 64)))
    return float(kwargs.get("n_epochs", 10)) * minibatches / rollout


def curve_callback(points: list[int], on_point: Any) -> Any:
    """A stable-baselines3 callback that calls ``on_point(steps)`` at the first rollout boundary at or after
    each step count of ``points`` (and at ``due()``, after ``learn``)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class CurveCallback(BaseCallback):

        def __init__(self, points: list[int], on_point: Any) -> None:
            super().__init__()
            self.points = points
            self.on_point = on_point

        def _on_rollout_start(self) -> None:
            self.due()

        def due(self) -> None:
            while self.points and self.model.num_timesteps >= self.points[0]:
                self.points.pop(0)
                self.on_point(int(self.model.num_timesteps))

        def _on_step(self) -> bool:
            return True

    return CurveCallback(points, on_point)


def _checkpoint_files(work: Path, name: str) -> list[Path]:
    model = work / f"{name}.zip"
    return [model, artifacts.stats_path(model), work / f"{name}_buffer.pkl"]


def run_cell(cell: Cell, results: Path, runs: Path, *, hyperparams_dir: Path = HYPERPARAMS_DIR,
             budget: int | None = None, curve_points: int | None = None, curve_episodes: int | None = None,
             final_episodes: int | None = None, conditions: tuple[str, ...] = SUITE_CONDITIONS,
             device: str = "cpu", torch_threads: int = 1, development_only: bool = False, command: str = "",
             log: Any = print, record: Path | None = None, work: Path | None = None) -> str:
    """Trains ``cell`` (or resumes it), evaluates it and writes its record ``cell.result_path(results)`` (or
    ``record``), with its work files in ``cell.work_dir(runs)`` (or ``work``).
    Returns ``"done"`` when the record existed (nothing is run), else ``"finished"``. ``budget``,
    ``curve_points``, ``curve_episodes`` and ``final_episodes`` override the task's (a short suite; they are
    recorded). With ``development_only`` (the hyperparameter search) the policy never flies a protocol seed:
    the record has the learning curve alone. Returns ``"busy"`` when another live process is training the
    cell (its ``.lock``): several runs of the same command share the cells, one per core.
    """

    out = cell.result_path(results) if record is None else record
    if out.is_file():
        return "done"
    work = cell.work_dir(runs) if work is None else work
    work.mkdir(parents=True, exist_ok=True)
    if not _lock(work):
        return "busy"
    try:
        return _train(cell, out, work, hyperparams_dir=hyperparams_dir, budget=budget, curve_points=curve_points,
                      curve_episodes=curve_episodes, final_episodes=final_episodes, conditions=conditions,
                      device=device, torch_threads=torch_threads, development_only=development_only,
                      command=command, log=log)
    finally:
        (work / LOCK).unlink(missing_ok=True)


def _lock(work: Path) -> bool:
    """Takes the cell's lock (``.lock``, the owner's pid): False while another live process holds it, so that
    several runs of the benchmark (one per core) share the cells; a dead owner's lock is taken over."""
    path = work / LOCK
    for _ in range(2):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                owner = int(path.read_text() or "0")
                os.kill(owner, 0)
                return False  # alive
            except ProcessLookupError:
                path.unlink(missing_ok=True)  # its owner was killed: resume the cell here
                continue
            except (ValueError, OSError):
                return False  # being written, or not ours to signal
        with os.fdopen(fd, "w") as f:
            f.write(str(os.getpid()))
        return True
    return False


def _train(cell: Cell, out: Path, work: Path, *, hyperparams_dir: Path, budget: int | None,
           curve_points: int | None, curve_episodes: int | None, final_episodes: int | None,
           conditions: tuple[str, ...], device: str, torch_threads: int, development_only: bool, command: str,
           log: Any) -> str:
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    from ..training.ppo import make_vec_env
    from .cells import TASKS

    task = TASKS[cell.task]
    total = task.budget if budget is None else int(budget)
    points_n = task.curve_points if curve_points is None else int(curve_points)
    n_curve = task.curve_episodes if curve_episodes is None else int(curve_episodes)
    hp_path, hp = hyperparams_entry(cell, hyperparams_dir, total)
    n_envs = integer_hyperparam(hp, "n_envs", 8)
    cls = algorithm_class(cell.algorithm)
    wrappers = vec_env_wrappers(hp.get("vec_env_wrapper"))
    kwargs, normalize, norm_kwargs = algorithm_arguments(cell.algorithm, hp, n_envs, 8)
    gamma = float(kwargs.get("gamma", 0.99))
    torch.set_num_threads(torch_threads)
    progress_path = work / PROGRESS
    hp_record = hyperparams_record(hp)
    progress: dict[str, Any]
    if progress_path.is_file():
        progress = artifacts.read_record(progress_path)
        if progress["hyperparams"] != hp_record or progress["budget"] != total:
            raise ValueError(f"{hp_path} or the budget has changed since {cell.id} started ({progress_path}); "
                             "restore it, or delete that folder to start the cell anew")
    else:
        progress = {"cell": cell.id, "budget": total, "hyperparams_file": str(hp_path), "hyperparams": hp_record,
                    "checkpoint": None, "num_timesteps": 0, "curve": [], "wall_time_s": 0.0,
                    "evaluation_time_s": 0.0, "segments": []}
    segment = len(progress["segments"])
    env_seed = segment_seed(cell.seed, n_envs, segment)
    env: Any = make_vec_env(task.env_id, task.env_kwargs, n_envs, env_seed, wrappers)
    ckpt = progress["checkpoint"]
    if ckpt is not None:
        model_path = work / f"{ckpt}.zip"
        if normalize:
            env = VecNormalize.load(str(artifacts.stats_path(model_path)), env)
            env.training = True
        model = cls.load(model_path, env=env, device=device)
        model.set_random_seed(env_seed)
        if cell.algorithm in OFF_POLICY:
            model.load_replay_buffer(work / f"{ckpt}_buffer.pkl")
        log(f"{cell.id}: resuming from {model.num_timesteps} of {total} steps")
    else:
        if normalize:
            env = VecNormalize(env, gamma=gamma, **norm_kwargs)
        policy = policy_class(hp.get("policy"))
        model = cls(policy, env, seed=env_seed, device=device, verbose=0, **kwargs)
    start_steps = int(model.num_timesteps)
    progress["segments"].append({"command": command, "start_timesteps": start_steps, "end_timesteps": start_steps,
                                 "wall_time_s": 0.0, "load_average_start": round(os.getloadavg()[0], 2),
                                 "commit": LOADED_COMMIT, "dirty": LOADED_DIRTY})
    curve_seeds = list(range(task.curve_seed, task.curve_seed + n_curve))
    points = [total * k // points_n for k in range(1, points_n + 1)]
    points = [p for p in points if p > start_steps]
    clock = {"start": time.time()}

    def on_point(steps: int) -> None:
        if progress["curve"] and progress["curve"][-1]["steps"] == steps:
            # A rollout longer than the curve's interval passed two points: the same policy, the same row.
            progress["curve"].append(dict(progress["curve"][-1]))
            artifacts.atomic_write_json(progress_path, progress)
            return
        began = time.time()
        vn = model.get_vec_normalize_env()
        row = _evaluate(model, vn, task.env_id, curve_seeds, task.env_kwargs)
        evaluated = time.time()
        name = f"ckpt_{steps}"
        old = progress["checkpoint"]
        artifacts.save(model, work / f"{name}.zip", vn)
        if cell.algorithm in OFF_POLICY:
            model.save_replay_buffer(work / f"{name}_buffer.pkl")
        trained = began - clock["start"]
        progress["wall_time_s"] = round(progress["wall_time_s"] + trained, 2)
        progress["evaluation_time_s"] = round(progress["evaluation_time_s"] + evaluated - began, 2)
        progress["curve"].append({"steps": steps, **row})
        progress["checkpoint"] = name
        progress["num_timesteps"] = steps
        progress["segments"][-1].update(end_timesteps=steps,
                                        wall_time_s=round(progress["segments"][-1]["wall_time_s"] + trained, 2),
                                        load_average=round(os.getloadavg()[0], 2))
        artifacts.atomic_write_json(progress_path, progress)
        if old is not None and old != name:
            for p in _checkpoint_files(work, old):
                p.unlink(missing_ok=True)
        clock["start"] = time.time()
        log(f"{cell.id}: {steps} steps, development success {row['success_rate']:.2f}, "
            f"return {row['return_mean']:.1f} ({progress['wall_time_s']:.0f} s of training)")

    callback = curve_callback(points, on_point)
    if model.num_timesteps < total:
        model.learn(total_timesteps=total - model.num_timesteps, callback=callback, reset_num_timesteps=False,
                    progress_bar=False)
    callback.due()
    began = time.time()
    vn = model.get_vec_normalize_env()
    seeds = final_seeds(final_episodes)
    final, suite = (None, {}) if development_only else evaluate_final(model, vn, task, seeds, conditions)
    artifacts.save(model, work / "model.zip", vn)
    if progress["checkpoint"] is not None:  # model.zip is the final policy; the record marks the cell done
        for p in _checkpoint_files(work, progress["checkpoint"]):
            p.unlink(missing_ok=True)
    record = {
        "cell": cell.id,
        "algorithm": cell.algorithm,
        "algorithm_class": f"{cls.__module__.split('.')[0]}.{cls.__name__}",
        "task": {"name": task.name, "env_id": task.env_id, "env_kwargs": task.env_kwargs},
        "seed": cell.seed,
        "budget": total,
        "num_timesteps": int(model.num_timesteps),
        "n_envs": n_envs,
        "update_to_data": round(update_to_data(cell.algorithm, kwargs, n_envs), 6),
        "hyperparams_file": display_path(hp_path.resolve()),
        "hyperparams": hp_record,
        "curve_seeds": [task.curve_seed, n_curve],
        "curve": progress["curve"],
        "development_only": development_only,
        "final_seeds": [] if development_only else [seeds[0], len(seeds)],
        "final": final,
        "success_rate": None if final is None else final["success_rate"],
        "suite": suite,
        "wall_time_s": progress["wall_time_s"],
        "evaluation_time_s": round(progress["evaluation_time_s"] + time.time() - began, 2),
        "segments": progress["segments"],
        "command": command,
        "machine": {"cpu_count": os.cpu_count(), "platform": platform.platform(),
                    "torch_threads": torch_threads},
        "versions": _versions(),
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    artifacts.atomic_write_json(out, record)
    figure = ("development seeds only" if final is None else f"protocol success {final['success_rate']:.3f}")
    log(f"{cell.id}: finished; {figure}, {record['wall_time_s']:.0f} s of training")
    return "finished"


def _git(*args: str) -> str | None:
    """A git command's output in the source checkout this package was imported from (None without one)."""
    try:
        out = subprocess.run(["git", *args], cwd=Path(quadcone_gym.__file__).parent, capture_output=True,
                             text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


#: Taken when the runner is imported, not when a record is written: a run of several hours trains with the code
#: it loaded, whatever is committed meanwhile. Each training segment records both (a resumed cell may have
#: trained on several); ``dirty``: tracked files differed from that commit.
LOADED_COMMIT = _git("rev-parse", "HEAD")
LOADED_DIRTY = None if LOADED_COMMIT is None else bool(_git("status", "--porcelain", "--untracked-files=no"))


def _versions() -> dict[str, str]:
    import importlib.metadata as md

    names = {"quadcone_gym": "quadcone-gym", "stable_baselines3": "stable-baselines3", "sb3_contrib": "sb3-contrib",
             "torch": "torch", "numpy": "numpy"}
    found = {}
    for key, dist in names.items():
        try:
            found[key] = md.version(dist)
        except md.PackageNotFoundError:
            continue
    found["quadcone_gym"] = quadcone_gym.__version__
    found["python"] = sys.version.split()[0]
    if LOADED_COMMIT is not None:
        found["commit"] = LOADED_COMMIT
    return found
