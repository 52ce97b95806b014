"""Which parts of the corner does a policy fail on? Every realism part at its training bound at once (the suite's
``all``), then with one part at a time 1.5 times beyond it; every part 1.5 times beyond (``all_x1.5``), then with
one part, and with each pair of parts, set back to its bound; flown on the development reset seeds over every
fault pattern.

    python train/corner_screen.py      # models/robust; writes docs/robust_policy/corner_screen.md
    python train/corner_screen.py --model runs/wide15/model.zip --episodes 10 --out runs/corner_screen.md

Per row: the corner and the parts changed, the mean success over the fault patterns (`quadcone_gym.scenarios.PATTERNS`),
the worst pattern's, and the mean length of the episodes [control steps] (1000: the whole 10 s). Development
seeds only (20000 and up), never the protocol's.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path
from typing import Any

import numpy as np

from quadcone_gym import scenarios
from quadcone_gym.evaluation.policies import load_policy
from quadcone_gym.evaluation.report import write_quoted
from quadcone_gym.evaluation.runner import evaluate_batched
from quadcone_gym.evaluation.suite import SUITE_MODELS, controller_kwargs

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUT = Path("docs/robust_policy/corner_screen.md")
FIRST_SEED = 20000


def screens() -> list[tuple[str, str, tuple[str, ...]]]:
    """The rows: (the corner, the scale its changed parts are set to, the parts changed): ``all`` with none and
    each part beyond; ``all_x1.5`` with none, each part and each pair back at the bound."""
    parts = scenarios.PARTS
    return [("all", "x1.5", ()), *(("all", "x1.5", (p,)) for p in parts), ("all_x1.5", "x1", ()),
            *(("all_x1.5", "x1", (p,)) for p in parts),
            *(("all_x1.5", "x1", pair) for pair in itertools.combinations(parts, 2))]


def corner(condition: str, changed: tuple[str, ...]) -> dict[str, Any]:
    """The condition's keyword arguments with the parts ``changed`` at their bound (in ``all_x1.5``) or 1.5 times
    beyond it (in ``all``)."""
    kwargs = scenarios.condition(condition)
    scale = 1.0 if condition == "all_x1.5" else scenarios.BEYOND
    for part in changed:
        kwargs.update(scenarios.part_at(part, scale))
    return kwargs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", type=Path, default=ROOT / SUITE_MODELS["robust"])
    parser.add_argument("--episodes", type=int, default=20, help="episodes per fault pattern (default 20)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")
    observation = controller_kwargs("robust", {"robust": args.model})
    policy = load_policy(args.model, env_kwargs={"preset": "v1", **observation})
    seeds = list(range(FIRST_SEED, FIRST_SEED + args.episodes))
    model = args.model.resolve()
    shown = model.relative_to(ROOT) if model.is_relative_to(ROOT) else args.model
    command = "python train/corner_screen.py" + ("" if args.model == ROOT / SUITE_MODELS["robust"]
                                                 else f" --model {args.model}") + (
        "" if args.episodes == 20 else f" --episodes {args.episodes}")
    lines = [f"Command: `{command}`.", "",
             f"`{shown}` on QuadCone-v1: `all` (every part at its training bound) with the parts named 1.5 times "
             f"beyond it, and `all_x1.5` (every part 1.5 times beyond) with the parts named back at the bound; reset "
             f"seeds {seeds[0]}-{seeds[-1]} per fault pattern ({len(scenarios.PATTERNS)} patterns).", "",
             "| corner | parts changed | success: mean [%] | worst pattern [%] | episode length: mean [steps] |",
             "|---|---|---|---|---|"]
    for condition, scale, changed in screens():
        rates, steps = [], []
        for pattern in scenarios.PATTERNS:
            episodes, _ = evaluate_batched(None, policy, seeds, env_id="QuadCone-v1",
                                           env_kwargs={**scenarios.pattern(pattern), **corner(condition, changed),
                                                       **observation})
            rates.append(100 * float(np.mean([e.success for e in episodes])))
            steps += [e.steps for e in episodes]
        worst = int(np.argmin(rates))
        what = f"{' + '.join(changed)} at {scale}" if changed else "none"
        lines.append(f"| {condition} | {what} | {np.mean(rates):.0f} | "
                     f"{rates[worst]:.0f} ({scenarios.PATTERNS[worst]}) | {np.mean(steps):.0f} |")
        print(lines[-1], flush=True)
    write_quoted(lines, args.out, DEFAULT_OUT, Path("docs/robust_policy.md"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
