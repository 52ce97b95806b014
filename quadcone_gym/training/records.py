"""A training run's record, ``training.json`` in its ``--out`` (`RunRecord`, written by ``train/train.py``), and
what reads it: whether a folder holds a run (`existing_run`, `run_files`), and whether a run is a finished one
of a hyperparameter file's current values and a budget (`finished_run`, as ``train/seeds.py`` reuses runs).

Light to import (no torch, stable-baselines3 or yaml at import time).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .. import artifacts
from ..artifacts import read_record
from .hyperparams import hyperparams_record, load_entry

__all__ = ["RUN_FILES", "RunRecord", "default_run_dir", "existing_run", "finished_run", "read_record", "run_files"]

#: The files of a run in its --out directory (checkpoints and the evaluation log are under --run-dir).
RUN_FILES = ("training.json", "model.zip", "vecnormalize.pkl", "best_model.zip", "best_vecnormalize.pkl")


class RunRecord:
    """``training.json`` of a run: kept in memory and rewritten atomically whenever it changes."""

    def __init__(self, path: Path, data: dict[str, Any]) -> None:
        self.path = path
        self.data = data

    @property
    def segment(self) -> dict[str, Any]:
        segment: dict[str, Any] = self.data["segments"][-1]
        return segment

    def update(self, **fields: Any) -> None:
        self.data.update(fields)
        wall = sum(float(s.get("wall_time_s") or 0.0) for s in self.data["segments"])
        self.data["wall_time_s"] = round(wall, 1)
        self.data["total_wall_time_s"] = round(float(self.data.get("prior_wall_time_s", 0.0)) + wall, 1)
        artifacts.atomic_write_json(self.path, self.data)


def finished_run(record: Path, hp: Path, timesteps: int | None, status: str = "finished") -> dict[str, Any] | None:
    """The record of a finished run (or of another ``status``) of ``hp``'s current hyperparameters and this
    budget under ``record``, or None (no run, an unfinished one, or one of other hyperparameters or another
    budget: trained again)."""
    if not record.is_file():
        return None
    done = dict(json.loads(record.read_text()))
    _, entry = load_entry(hp)
    budget = timesteps or int(entry["n_timesteps"])
    if (done.get("status") != status or done.get("hyperparams") != hyperparams_record(entry)
            or done.get("timesteps") != budget):
        return None
    return done


def default_run_dir(out: Path) -> Path:
    """Checkpoints and logs of a run: inside ``out`` when it is under ``runs/``, else ``runs/<name>``."""
    if "runs" in out.resolve().parts:
        return out
    return Path("runs") / out.name


def run_files(out: Path, run_dir: Path) -> list[Path]:
    """The files of a run in ``out`` (`RUN_FILES`) and under ``run_dir`` (checkpoints, the evaluation log):
    what a new run there would replace."""
    found = [out / name for name in RUN_FILES if (out / name).is_file()]
    checkpoints = run_dir / "checkpoints"
    if checkpoints.is_dir():
        found += sorted(p for p in checkpoints.iterdir()
                        if p.is_file() and p.suffix in (".zip", ".pkl") and p.stem.endswith("_steps"))
    log = run_dir / "eval" / "evaluations.npz"
    if log.is_file():
        found.append(log)
    return found


def existing_run(out: Path, run_dir: Path) -> str | None:
    """Why a new run may not write into ``out`` and ``run_dir`` (the run there, its status, and what to do
    instead), or None when they hold no run."""
    files = run_files(out, run_dir)
    if not files:
        return None
    replace = "pass --overwrite to replace it"
    record_path = out / "training.json"
    if record_path in files:
        try:
            record = read_record(record_path)
        except artifacts.ArtifactError:
            return f"--out {out} holds a run whose {record_path} is unreadable; choose another --out, or {replace}"
        status = str(record.get("status", "of unknown status"))
        steps = f"{record.get('num_timesteps_model')} of {record.get('target_timesteps', record.get('timesteps'))}"
        if status != "finished" and "argv" in record:
            return (f"--out {out} holds a run, {status} at {steps} steps (resumable): continue it with "
                    f"--resume {out}, or {replace}")
        return (f"--out {out} holds a run, {status} at {steps} steps; choose another --out (--init-model "
                f"{out / 'model.zip'} fine-tunes it), or {replace}")
    where = "--out" if files[0].parent == out else "--run-dir"
    names = ", ".join(str(f) for f in files[:3]) + (f" and {len(files) - 3} more" if len(files) > 3 else "")
    return f"{where} holds files of another run ({names}); choose another --out or --run-dir, or {replace}"
