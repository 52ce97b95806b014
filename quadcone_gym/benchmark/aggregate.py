"""Aggregates over training seeds (EVALUATION.md, "Comparing algorithms"): for every task and algorithm, the
interquartile mean of each final figure and of the learning curve's success, with 95 % stratified bootstrap
confidence intervals, as rliable computes them (``rliable.library.get_interval_estimates`` with
``rliable.metrics.aggregate_iqm``), beside every seed's figure. Each estimate has its own
``numpy.random.RandomState(BOOTSTRAP_SEED)`` and numpy's global stream seeded with it (which rliable's
resampling reads), so the aggregate is a function of the recorded figures alone.

Needs rliable (the ``benchmark`` extra).
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .. import artifacts
from .cells import ALGORITHM_NAMES, TASKS

__all__ = ["BOOTSTRAP_SEED", "CURVE_REPS", "FINAL_METRICS", "REPS", "aggregate", "iqm_interval", "load_records",
           "write_aggregate"]

#: The final figures aggregated: the cell record's ``final`` entries (the means over the task's rows).
FINAL_METRICS = ("success_rate", "return_mean", "pos_rms_mean")
#: Bootstrap replications of the final figures' and of the curves' intervals.
REPS = 20_000
CURVE_REPS = 2_000
BOOTSTRAP_SEED = 0


def load_records(results: Path) -> list[dict[str, Any]]:
    """Every finished cell's record under ``results/cells``, in task, algorithm and seed order."""
    records = [json.loads(p.read_text()) for p in sorted((results / "cells").glob("*/*.json"))]
    searched = [r["cell"] for r in records if r.get("development_only")]
    if searched:
        raise ValueError(f"{results} holds records of the hyperparameter search ({', '.join(searched)}), which "
                         "never flew the protocol's seeds; keep them apart from the benchmark's")
    order = {name: i for i, name in enumerate(ALGORITHM_NAMES)}
    tasks = {name: i for i, name in enumerate(TASKS)}
    return sorted(records, key=lambda r: (tasks.get(r["task"]["name"], len(tasks)), order.get(r["algorithm"], 99),
                                          r["seed"]))


def iqm_interval(scores: Any, reps: int = REPS) -> tuple[float, float, float]:
    """The interquartile mean of ``scores`` (one per training seed) and its 95 % stratified bootstrap
    interval (rliable, one task)."""
    from rliable import library, metrics

    x = np.asarray(scores, dtype=np.float64).reshape(-1, 1)
    # rliable's StratifiedBootstrap draws its resampling indices from numpy's global stream
    # (np.random.choice in update_indices), not from the random_state it is given: the global stream is seeded
    # for the call, and the caller's state is restored after it.
    saved = np.random.get_state()  # noqa: NPY002 (the legacy global stream is what rliable reads)
    np.random.seed(BOOTSTRAP_SEED)  # noqa: NPY002
    try:
        with warnings.catch_warnings():  # arch warns that a RandomState will give way to a Generator
            warnings.simplefilter("ignore", FutureWarning)
            point, interval = library.get_interval_estimates(
                {"x": x}, lambda s: np.array([metrics.aggregate_iqm(s)]), reps=reps,
                random_state=np.random.RandomState(BOOTSTRAP_SEED))
    finally:
        np.random.set_state(saved)  # noqa: NPY002
    return float(point["x"][0]), float(interval["x"][0, 0]), float(interval["x"][1, 0])


def _estimate(scores: list[float], reps: int) -> dict[str, Any]:
    iqm, low, high = iqm_interval(scores, reps)
    return {"per_seed": scores, "iqm": round(iqm, 6), "ci": [round(low, 6), round(high, 6)]}


def aggregate(records: list[dict[str, Any]], reps: int = REPS, curve_reps: int = CURVE_REPS) -> dict[str, Any]:
    """Per task and algorithm: the seeds, each final figure's `_estimate`, the curve's success per point, the
    wall times. ValueError when the records of a task disagree on its budget (they are not one protocol)."""
    tasks: dict[str, Any] = {}
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    budgets: dict[str, set[int]] = {}
    for r in records:
        groups.setdefault((r["task"]["name"], r["algorithm"]), []).append(r)
        budgets.setdefault(r["task"]["name"], set()).add(r["budget"])
    for task, found in budgets.items():
        if len(found) > 1:
            raise ValueError(f"the records of task {task} have budgets {sorted(found)}: one budget per task")
    for (task, algorithm), rs in groups.items():
        entry = tasks.setdefault(task, {"env_id": rs[0]["task"]["env_id"], "env_kwargs": rs[0]["task"]["env_kwargs"],
                                        "budget": rs[0]["budget"], "algorithms": {}})
        points = min(len(r["curve"]) for r in rs)
        curve = []
        for k in range(points):
            est = _estimate([r["curve"][k]["success_rate"] for r in rs], curve_reps)
            curve.append({"steps": entry["budget"] * (k + 1) // points, **est})
        walls = [r["wall_time_s"] for r in rs]
        entry["algorithms"][algorithm] = {
            "seeds": [r["seed"] for r in rs],
            "final": {m: _estimate([r["final"][m] for r in rs], reps) for m in FINAL_METRICS},
            "suite": {c: _estimate([r["suite"][c]["success_rate"] for r in rs], reps)
                      for c in rs[0]["suite"] if all(c in r["suite"] for r in rs)},
            "curve": curve,
            "wall_time_s": {"per_seed": walls, "median": round(float(np.median(walls)), 1)},
            "update_to_data": rs[0]["update_to_data"],
            "hyperparams_file": rs[0]["hyperparams_file"],
        }
    return {"reps": reps, "curve_reps": curve_reps, "bootstrap_seed": BOOTSTRAP_SEED,
            "method": "rliable.library.get_interval_estimates(aggregate_iqm, percentile, 95 %)", "tasks": tasks}


def write_aggregate(results: Path, reps: int = REPS, curve_reps: int = CURVE_REPS) -> dict[str, Any]:
    """`aggregate` of the records under ``results``, written to ``results/aggregate.json``."""
    agg = aggregate(load_records(results), reps, curve_reps)
    artifacts.atomic_write_json(results / "aggregate.json", agg)
    return agg
