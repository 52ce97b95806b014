"""The README's main job: train a fault-tolerant hover policy on a short budget, then evaluate it.

    python train/quickstart.py [--timesteps N] [--out runs/quickstart]

Trains PPO in `rotor_loss` mode (all four rotor motors dead) with `train/train.py` and the hyperparameters
of `train/hyperparams/quickstart.yml` for their ``n_timesteps`` (the budget that
`bench/time_to_policy.py` shows is enough, with margin), without periodic evaluation, then runs
`train/evaluate.py` on it by the evaluation protocol (reset seeds 1000-1099) beside the paper's open-loop
inputs and zero action, and prints the fault-mode hover reward and success rate. The committed policies in
`models/` were trained with `train/train.py` on the full budgets of `train/hyperparams/<mode>.yml`. After
Ctrl-C during the training, `python train/train.py --resume runs/quickstart/model` finishes it (see
`train/train.py`); a second quickstart into the same ``--out`` is refused unless ``--overwrite`` is given.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from quadcone_gym.protocol import seed_span
from quadcone_gym.training.hyperparams import load_hyperparams

HERE = Path(__file__).resolve().parent
HYPERPARAMS = HERE / "hyperparams" / "quickstart.yml"


def default_budget() -> int:
    """The quickstart's budget: ``n_timesteps`` of its hyperparameter file."""
    return int(load_hyperparams(HYPERPARAMS, "QuadCone-v0")["n_timesteps"])


def run(cmd: list[str]) -> int:
    """Runs a step of the quickstart and returns its exit code. Ctrl-C reaches the child too (same
    terminal): wait for it, so that train.py can save the run instead of being killed mid-save."""
    proc = subprocess.Popen(cmd)
    while True:
        try:
            return proc.wait()
        except KeyboardInterrupt:
            continue


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    budget = default_budget()
    ap.add_argument("--timesteps", type=int, default=budget, help=f"training steps (default: {budget})")
    ap.add_argument("--episodes", type=int, default=100, help="evaluation episodes (default: 100)")
    ap.add_argument("--out", type=Path, default=Path("runs/quickstart"), help="output folder")
    ap.add_argument("--overwrite", action="store_true",
                    help="replace the run in <out>/model (train.py refuses a folder that holds one)")
    args = ap.parse_args(argv)
    if args.timesteps < 1:
        ap.error(f"--timesteps must be >= 1, got {args.timesteps}")
    if not 1 <= args.episodes <= 100:
        ap.error(f"--episodes must be in 1..100, got {args.episodes}")
    model_dir = args.out / "model"
    eval_dir = args.out / "evaluation"
    rc = run([sys.executable, str(HERE / "train.py"), "--mode", "rotor_loss", "--hyperparams", str(HYPERPARAMS),
              "--timesteps", str(args.timesteps), "--out", str(model_dir), "--tensorboard-log", "",
              "--eval-freq", "0", "--torch-threads", "2", *(["--overwrite"] if args.overwrite else [])])
    if rc == 2:  # a usage error, which train.py has reported (e.g. a run already in <out>/model)
        return rc
    if rc != 0:
        print(f"training stopped (exit code {rc}); finish it and evaluate it with\n"
              f"  python {HERE / 'train.py'} --resume {model_dir}\n"
              f"  python {HERE / 'evaluate.py'} --modes rotor_loss --model rotor_loss={model_dir / 'model.zip'}",
              file=sys.stderr)
        return rc
    rc = run([sys.executable, str(HERE / "evaluate.py"), "--modes", "rotor_loss", "--model",
              f"rotor_loss={model_dir / 'model.zip'}", "--episodes", str(args.episodes), "--out",
              str(eval_dir), "--plot-episodes", "0"])
    if rc != 0:
        return rc
    rows = json.loads((eval_dir / "results.json").read_text())["rows"]
    print(f"\nFault-mode (rotor_loss) hover, reset seeds {seed_span(n=args.episodes)}:")
    for row in rows:
        print(f"  {row['controller']:>10}: return {row['return_mean']:8.1f} ± {row['return_std']:6.1f}, "
              f"success {100 * row['success_rate']:5.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
