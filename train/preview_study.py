"""How far ahead should QuadConeTrack-v1's observation preview the reference? The measurement behind
docs/tracking.md's choice of ``reference_preview``.

    python train/preview_study.py     # trains what is missing, writes docs/tracking/preview.md and refills
                                      # docs/tracking.md's copy

Each candidate (`CANDIDATES`: the preview instants) is trained by the tracking policy's own recipe, with only
the preview changed: the hover policy ``models/robust`` widened to the tracking observation with that preview
(``python -m quadcone_gym.training.widen ... --env-kwargs reference_preview=[...]``), then ``train/train.py``
with ``train/hyperparams/track.yml``, the same keyword, training seed 0 and the file's full budget. Every
policy then flies every fault pattern on development reset seeds 20000-20019 (never the protocol's), at v1's
defaults and with the loop latency drawn (``train/evaluate.py --suite``). The table has, per candidate and
condition, the mean success over the 11 fault patterns, the mean ``track_rms`` and the mean ``track_tilt``.

Runs go under ``--runs`` (default ``runs/preview``), one folder per candidate. A candidate whose training or
evaluation is done is not run again, and an interrupted training is resumed (``train.py --resume``): the study
continues where it stopped.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

from quadcone_gym.evaluation.report import write_quoted

ROOT = Path(__file__).resolve().parents[1]
HYPERPARAMS = Path("train/hyperparams/track.yml")
HOVER = Path("models/robust/model.zip")
#: The preview instants compared [s]: none, one, the default two, four.
CANDIDATES: dict[str, list[float]] = {"none": [], "0.5": [0.5], "0.5, 1": [0.5, 1.0],
                                      "0.25, 0.5, 1, 1.5": [0.25, 0.5, 1.0, 1.5]}
CONDITIONS = ("defaults", "latency_drawn")
FIRST_SEED, EPISODES = 20000, 20
DEFAULT_OUT = Path("docs/tracking/preview.md")


def run(cmd: list[str]) -> None:
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, cwd=ROOT, check=True)


def candidate_dir(name: str, runs: Path) -> Path:
    """The candidate's folder under ``runs``."""
    return runs / name.replace(", ", "_")


def train(name: str, preview: list[float], runs: Path) -> Path:
    """The candidate's trained policy, trained (or resumed) when it is not there yet."""
    folder = candidate_dir(name, runs)
    keyword = f"reference_preview={json.dumps(preview)}"
    init, out = folder / "init", folder / "track"
    if not (init / "model.zip").is_file():
        run([sys.executable, "-m", "quadcone_gym.training.widen", str(HOVER), str(init), "--env-id",
             "QuadConeTrack-v1", "--env-kwargs", keyword])
    record = out / "training.json"
    status = json.loads(record.read_text()).get("status") if record.is_file() else None
    if status is None:
        run([sys.executable, "train/train.py", "--hyperparams", str(HYPERPARAMS), "--init-model",
             str(init / "model.zip"), "--env-kwargs", keyword, "--full-budget", "--seed", "0", "--out", str(out),
             "--run-dir", str(folder / "logs"), "--checkpoint-freq", "500000", "--eval-freq", "0",
             "--tensorboard-log", "", "--no-progress-bar"])
    elif status != "finished":
        run([sys.executable, "train/train.py", "--resume", str(out), "--no-progress-bar"])
    return out / "model.zip"


def evaluate(name: str, model: Path, runs: Path) -> dict[str, Any]:
    out = candidate_dir(name, runs) / "eval"
    if not (out / "results.json").is_file():
        run([sys.executable, "train/evaluate.py", "--suite", "--env-id", "QuadConeTrack-v1", "--controllers", "track",
             "--model", f"track={model}", "--conditions", *CONDITIONS, "--sweeps", "none", "--episodes",
             str(EPISODES), "--first-seed", str(FIRST_SEED), "--out", str(out)])
    return dict(json.loads((out / "results.json").read_text()))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=Path, default=Path("runs/preview"))
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    lines = ["Command: `python train/preview_study.py`.", "",
             f"Tracking policies trained by `models/track`'s recipe with each preview (`reference_preview`, the "
             f"instants τ of r(t + τ) − r(t) in the observation), development reset seeds "
             f"{FIRST_SEED}-{FIRST_SEED + EPISODES - 1} per fault pattern: mean over the 11 patterns of success [%], "
             "`track_rms` [m] and `track_tilt` [deg], and the worst pattern's success.", "",
             "| preview [s] | observation | " + " | ".join(
                 f"{c}: success (worst) | {c}: track_rms | {c}: track_tilt" for c in CONDITIONS) + " | training [s] |",
             "|---" * (3 + 3 * len(CONDITIONS)) + "|"]
    for name, preview in CANDIDATES.items():
        model = train(name, preview, args.runs)
        result = evaluate(name, model, args.runs)
        record = json.loads((model.parent / "training.json").read_text())
        cells = []
        for condition in CONDITIONS:
            rows = [r for r in result["rows"] if r["condition"] == condition]
            success = [100 * r["success_rate"] for r in rows]
            cells += [f"{np.mean(success):.1f} ({min(success):.0f})",
                      f"{np.mean([r['pos_rms_mean'] for r in rows]):.3f}",
                      f"{np.mean([r['track_tilt_mean'] for r in rows]):.1f}"]
        lines.append(f"| {name} | {_observation_size(record['env_kwargs'])} | " + " | ".join(cells)
                     + f" | {record['segments'][-1]['wall_time_s']:.0f} |")
    write_quoted(lines, args.out, DEFAULT_OUT, ROOT / "docs" / "tracking.md")
    print("\n".join(lines))
    return 0


def _observation_size(env_kwargs: dict[str, Any]) -> int:
    """The length of the observation the policy was trained on (its training.json's keywords)."""
    import gymnasium as gym

    import quadcone_gym  # noqa: F401  (registers the envs)

    env = gym.make("QuadConeTrack-v1", **env_kwargs)
    return int(np.prod(env.observation_space.shape or (0,)))


if __name__ == "__main__":
    raise SystemExit(main())
