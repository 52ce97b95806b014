"""What the benchmark runs: its tasks, algorithms and training seeds, and a cell's files.

A cell is one training run: an algorithm (rl-zoo3's name, `ALGORITHM_NAMES`) on a task (`TASKS`) with one
training seed (`SEEDS`). Every algorithm on a task trains for the task's ``budget`` env steps on the task's env
keywords (EVALUATION.md: the same budget and keywords for all), with the hyperparameters of
``train/hyperparams/benchmark/<algo>_<task>.yml``, an rl-zoo3 file whose one entry is the task's env id, its
``env_kwargs`` the task's and its ``n_timesteps`` the budget (`hyperparams_entry` checks all three).

Light to import: no torch, stable-baselines3 or rliable.
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..protocol import FIRST_DEVELOPMENT_SEED, check_seed_range
from ..training.hyperparams import ALGORITHMS, load_entry

__all__ = ["ALGORITHM_NAMES", "HYPERPARAMS_DIR", "SEEDS", "TASKS", "Cell", "Task", "cells", "hyperparams_entry",
           "parse_seeds", "select"]

#: The repository's benchmark hyperparameter files.
HYPERPARAMS_DIR = Path(__file__).resolve().parents[2] / "train" / "hyperparams" / "benchmark"
#: rl-zoo3's names, in the order the tables list them.
ALGORITHM_NAMES: tuple[str, ...] = tuple(ALGORITHMS)
#: The training seeds (sub-env i of a run is reset with seed + i; none meets the protocol's 1000-1099).
SEEDS: tuple[int, ...] = (0, 100, 200, 300, 400)


@dataclass(frozen=True)
class Task:
    """A benchmark task: ``env_id`` with ``env_kwargs``, trained for ``budget`` env steps by every algorithm.

    The learning curve evaluates the policy at ``curve_points`` evenly spaced step counts on
    ``curve_episodes`` development seeds (from ``curve_seed``), in the training env's keywords. The final
    policy flies the protocol's seeds in the keywords of each of ``final_rows`` (name -> keywords over
    ``env_kwargs``; the cell's ``success_rate`` is their mean), and with ``suite`` the robustness suite's
    defaults, all and all_x1.5 columns on ``QuadCone-v1`` (``suite_kwargs`` over each row's)."""

    name: str
    env_id: str
    env_kwargs: dict[str, Any]
    budget: int
    description: str
    final_rows: dict[str, dict[str, Any]]
    curve_points: int = 10
    curve_episodes: int = 50
    curve_seed: int = FIRST_DEVELOPMENT_SEED
    suite_kwargs: dict[str, Any] = field(default_factory=dict)


def _v1_rows() -> dict[str, dict[str, Any]]:
    from .. import scenarios

    return {name: scenarios.pattern(name) for name in scenarios.PATTERNS}


TASKS: dict[str, Task] = {
    "v0_rotor_loss": Task(
        name="v0_rotor_loss", env_id="QuadCone-v0", env_kwargs={"mode": "rotor_loss"}, budget=300_000,
        description="QuadCone-v0, mode rotor_loss: the paper's fault hover, all four rotor motors dead from the "
                    "first step",
        final_rows={"rotor_loss": {}}, suite_kwargs={"observation": "v0"}),
    "v1_hover": Task(
        name="v1_hover", env_id="QuadCone-v1", env_kwargs={}, budget=500_000,
        description="QuadCone-v1 with its defaults: every fault pattern, at the start or mid-flight, with motor "
                    "lag, sensor noise, model randomisation and gusts",
        final_rows=_v1_rows()),
}


@dataclass(frozen=True, order=True)
class Cell:
    """One training run of the benchmark: ``algorithm`` on ``task`` with training seed ``seed``."""

    task: str
    algorithm: str
    seed: int

    @property
    def id(self) -> str:
        return f"{self.algorithm}/{self.task}/{self.seed}"

    def result_path(self, results: Path) -> Path:
        """The cell's record once it has finished (committed)."""
        return results / "cells" / self.task / f"{self.algorithm}_seed{self.seed}.json"

    def work_dir(self, runs: Path) -> Path:
        """Where the cell's checkpoints and final policy are kept (not committed)."""
        return runs / self.task / self.algorithm / f"seed{self.seed}"

    def hyperparams_path(self, directory: Path = HYPERPARAMS_DIR) -> Path:
        return directory / f"{self.algorithm}_{self.task}.yml"


def parse_seeds(text: str) -> tuple[int, ...]:
    """``--seeds``: a comma-separated list of training seeds (each >= 0, clear of the protocol's seeds for
    32 sub-envs); ValueError naming the one refused."""
    seeds = []
    for part in text.split(","):
        try:
            seed = int(part)
        except ValueError:
            raise ValueError(f"--seeds: expected comma-separated integers, got {part!r}") from None
        if seed < 0:
            raise ValueError(f"--seeds: a seed must be >= 0, got {seed}")
        check_seed_range(seed, 32, "training")
        seeds.append(seed)
    return tuple(dict.fromkeys(seeds))


def cells(algorithms: tuple[str, ...] = ALGORITHM_NAMES, tasks: tuple[str, ...] = tuple(TASKS),
          seeds: tuple[int, ...] = SEEDS) -> list[Cell]:
    """Every cell of ``algorithms`` x ``tasks`` x ``seeds``, seed by seed: an interrupted suite then has the
    same seeds done for every algorithm."""
    for name in algorithms:
        if name not in ALGORITHMS:
            raise ValueError(f"algorithm must be one of {', '.join(ALGORITHMS)}, got {name!r}")
    for name in tasks:
        if name not in TASKS:
            raise ValueError(f"task must be one of {', '.join(TASKS)}, got {name!r}")
    return [Cell(t, a, s) for s in seeds for t in tasks for a in algorithms]


def select(all_cells: list[Cell], patterns: list[str] | None) -> list[Cell]:
    """The cells whose id (``algo/task/seed``) matches one of the shell-style ``patterns`` (``--cells``, e.g.
    ``sac/*/*`` or ``*/v0_rotor_loss/0``); all of them for None. ValueError for a pattern that matches none."""
    if not patterns:
        return list(all_cells)
    for pattern in patterns:
        if not any(fnmatch.fnmatchcase(c.id, pattern) for c in all_cells):
            raise ValueError(f"--cells: {pattern!r} matches no cell (ids are algorithm/task/seed, e.g. "
                             f"{all_cells[0].id if all_cells else 'ppo/v0_rotor_loss/0'})")
    return [c for c in all_cells if any(fnmatch.fnmatchcase(c.id, p) for p in patterns)]


def hyperparams_entry(cell: Cell, directory: Path = HYPERPARAMS_DIR,
                      budget: int | None = None) -> tuple[Path, dict[str, Any]]:
    """The cell's hyperparameter file and entry. ValueError unless its env id and ``env_kwargs`` are the
    task's and its ``n_timesteps`` the task's budget (or ``budget``, given)."""
    task = TASKS[cell.task]
    path = cell.hyperparams_path(directory)
    if not path.is_file():
        raise ValueError(f"no hyperparameter file {path} for {cell.algorithm} on {cell.task}")
    env_id, hp = load_entry(path)
    want = task.budget if budget is None else budget
    if env_id != task.env_id:
        raise ValueError(f"{path}: the entry is {env_id}; task {cell.task} trains {task.env_id}")
    if hp["env_kwargs"] != task.env_kwargs:
        raise ValueError(f"{path}: env_kwargs {hp['env_kwargs']} are not task {cell.task}'s {task.env_kwargs}")
    if hp.get("n_timesteps") != want:
        raise ValueError(f"{path}: n_timesteps {hp.get('n_timesteps')} is not the task's budget {want}")
    return path, hp
