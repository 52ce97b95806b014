"""The hyperparameter search of the benchmark, on development seeds only (EVALUATION.md: hyperparameters are
chosen on development seeds, and the search is reported).

Each candidate of `CANDIDATES` sets the searched keys over the task's committed file; it trains one cell with
the search's own training seed (`SEARCH_SEED`, none of the benchmark's) and the task's budget, and is scored by
its learning curve alone (`score`: the mean development success of the last `SCORE_POINTS` curve points, then
the mean return there): the policy never flies a protocol seed (`runner.run_cell` with ``development_only``).
`write_search_report` writes ``docs/benchmark_search.md`` from the records; the committed file of each
algorithm and task must hold its chosen candidate's values (``tests/test_benchmark.py``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .. import artifacts
from ..training.hyperparams import read_yaml
from .cells import HYPERPARAMS_DIR, TASKS, Cell

__all__ = ["CANDIDATES", "SCORE_POINTS", "SEARCH_SEED", "candidate_file", "chosen", "record_path", "run_search",
           "score", "search_records", "write_search_report"]

#: The searched values per algorithm: each candidate's name and the keys it sets over the committed file.
CANDIDATES: dict[str, dict[str, dict[str, Any]]] = {
    "ppo": {"lr_1e-3": {"learning_rate": 1.0e-3}, "lr_3e-4": {"learning_rate": 3.0e-4}},
    "sac": {"lr_3e-4": {"learning_rate": 3.0e-4}, "lr_1e-3": {"learning_rate": 1.0e-3}},
    "td3": {"lr_1e-3": {"learning_rate": 1.0e-3}, "lr_3e-4": {"learning_rate": 3.0e-4}},
    "tqc": {"lr_3e-4": {"learning_rate": 3.0e-4}, "lr_1e-3": {"learning_rate": 1.0e-3}},
    "ppo_lstm": {"lr_3e-4": {"learning_rate": 3.0e-4}, "lr_1e-3": {"learning_rate": 1.0e-3}},
}
#: The search's training seed (sub-envs 2000..2063: clear of the protocol's seeds and of the benchmark's).
SEARCH_SEED = 2000
SCORE_POINTS = 3


def candidate_file(task: str, algorithm: str, name: str, directory: Path,
                   hyperparams_dir: Path = HYPERPARAMS_DIR) -> Path:
    """Writes the candidate's file (the committed file's entry with the candidate's keys) under
    ``directory`` and returns its path."""
    import yaml

    base = Cell(task, algorithm, SEARCH_SEED).hyperparams_path(hyperparams_dir)
    data = read_yaml(base)
    (env_id, entry), = data.items()
    entry = {**entry, **CANDIDATES[algorithm][name]}
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / base.name
    header = f"# Search candidate {name} of {algorithm} on {task}: {base.name} with {CANDIDATES[algorithm][name]}.\n"
    artifacts.atomic_write_text(path, header + yaml.safe_dump({env_id: entry}, sort_keys=False))
    return path


def record_path(records: Path, task: str, algorithm: str, name: str) -> Path:
    """Where candidate ``name``'s record is: ``records/<task>/<algo>/<name>.json``."""
    return records / task / algorithm / f"{name}.json"


def run_search(root: Path, records: Path, tasks: tuple[str, ...], algorithms: tuple[str, ...], *,
               hyperparams_dir: Path = HYPERPARAMS_DIR, log: Any = print, **run_kwargs: Any) -> None:
    """Trains every candidate of ``algorithms`` on ``tasks`` that has no record yet (resuming an interrupted
    one); work files under ``root/<task>/<algo>/<candidate>`` (its file in ``hp/``, its training in
    ``work/``), records at `record_path`."""
    from .runner import run_cell

    for task in tasks:
        for algorithm in algorithms:
            for name in CANDIDATES[algorithm]:
                base = root / task / algorithm / name
                candidate_file(task, algorithm, name, base / "hp", hyperparams_dir)
                cell = Cell(task, algorithm, SEARCH_SEED)
                log(f"search {cell.id} {name}")
                state = run_cell(cell, records, root, hyperparams_dir=base / "hp", development_only=True, log=log,
                                 record=record_path(records, task, algorithm, name), work=base / "work",
                                 **run_kwargs)
                if state != "finished":
                    log(f"search {cell.id} {name}: {'done before' if state == 'done' else 'busy elsewhere'}; skipped")


def score(record: dict[str, Any]) -> tuple[float, float]:
    """A candidate's score: the mean development success of its last `SCORE_POINTS` curve points, then the
    mean return there."""
    tail = record["curve"][-SCORE_POINTS:]
    return (sum(p["success_rate"] for p in tail) / len(tail), sum(p["return_mean"] for p in tail) / len(tail))


def search_records(records: Path) -> dict[str, dict[str, dict[str, dict[str, Any]]]]:
    """The search's records: task -> algorithm -> candidate -> record."""
    found: dict[str, dict[str, dict[str, dict[str, Any]]]] = {}
    for task in TASKS:
        for algorithm, names in CANDIDATES.items():
            for name in names:
                path = record_path(records, task, algorithm, name)
                if path.is_file():
                    found.setdefault(task, {}).setdefault(algorithm, {})[name] = json.loads(path.read_text())
    return found


def chosen(candidates: dict[str, dict[str, Any]]) -> str:
    """The best-scoring candidate (the first listed on a tie)."""
    return max(candidates, key=lambda n: score(candidates[n]))


def _load(record: dict[str, Any]) -> str:
    """The range of the 1-minute load average at a record's checkpoints ("-" where it was not recorded)."""
    loads = [seg[k] for seg in record["segments"] for k in ("load_average_start", "load_average") if k in seg]
    return f"{min(loads):.1f}-{max(loads):.1f}" if loads else "-"


def write_search_report(records: Path, doc: Path) -> str:
    """Writes ``doc`` from the search's records and returns it."""
    out = ["# Benchmark: the hyperparameter search", "",
           "<!-- Generated by `python train/benchmark.py --search --report` from the records under "
           "docs/benchmark/search/; do not edit. -->", "",
           "Each algorithm's file in `train/hyperparams/benchmark/` starts from settings common for it (rl-zoo3's "
           "continuous-control entries; PPO's from the project's own files), with the same network width for the "
           "off-policy algorithms. The search then tries the candidates below, each over the committed file, with "
           f"one training seed ({SEARCH_SEED}, none of the benchmark's) and the task's budget. A candidate is scored "
           f"on its learning curve alone, on development reset seeds: the mean success of its last {SCORE_POINTS} "
           "curve points, then their mean return. The policy never flies a protocol seed. The chosen candidate is "
           "the committed file's. Wall times are of the training alone; the load is the 1-minute load average at "
           "the candidate's checkpoints (near 2: two runs shared the two cores). Command: `python "
           "train/benchmark.py --search --tasks TASK --algorithms ALGOS`.", ""]
    found = search_records(records)
    for task, algorithms in found.items():
        t = TASKS[task]
        first = next(iter(next(iter(algorithms.values())).values()))
        first_seed, n_seeds = first["curve_seeds"]
        out += [f"## {task}", "", f"`{t.env_id}` with `{t.env_kwargs}`, {first['budget']:,} env steps per run; curve: "
                f"{n_seeds} development seeds from {first_seed} at {len(first['curve'])} points.", "",
                "| algorithm | candidate | values | development success per curve point | score | wall time (s) | "
                "load | chosen |", "|---|---|---|---|---|---|---|---|"]
        for algorithm, candidates in algorithms.items():
            best = chosen(candidates)
            for name, r in candidates.items():
                curve = " ".join(f"{p['success_rate']:.2f}" for p in r["curve"])
                s, ret = score(r)
                out.append(f"| {algorithm} | {name} | `{CANDIDATES[algorithm][name]}` | {curve} | {s:.3f} "
                           f"(return {ret:.0f}) | {r['wall_time_s']:.0f} | {_load(r)} | "
                           f"{'yes' if name == best else ''} |")
        out.append("")
    text = "\n".join(out).rstrip("\n") + "\n"
    artifacts.atomic_write_text(doc, text)
    return text
