"""What makes the landing policy miss its touchdowns? The measurement behind docs/landing.md's answer.

    python train/landing_gusts.py     # writes docs/landing/gusts.md and refills docs/landing.md's copy

The committed landing policy flies every fault pattern of `QuadConeLand-v1` at v1's defaults on development reset
seeds (20040-20139, those of docs/landing.md's "What was tried"), as it is and with the gusts scaled to nothing
(`gust_max` = 1e-12: the gusts are still drawn, so every later draw of the episode, its start height and
sensor noise among them, is the same as with v1's gusts; `gust_max` = 0 would skip their draws and shift the
rest). Each failed episode is counted by its cause, and by whether a mid-flight fault struck in the last
second before it ended.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np

from quadcone_gym import scenarios
from quadcone_gym.evaluation import suite
from quadcone_gym.evaluation.report import write_quoted
from quadcone_gym.evaluation.runner import evaluate_batched

ENV_ID = "QuadConeLand-v1"
DEFAULT_OUT = Path("docs/landing/gusts.md")
FIRST_SEED = 20040
CONTROL_DT = 0.01
CAUSES = ("sliding", "hard", "tilted", "off_pad")
#: gust_max of the episodes "without" gusts: their draws made, their force nil.
GUSTS_OFF = 1e-12


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--episodes", type=int, default=100)
    args = parser.parse_args(argv)
    seeds = list(range(FIRST_SEED, FIRST_SEED + args.episodes))
    models = dict(suite.SUITE_MODELS)
    policy = suite.suite_policy("land", models, env_id=ENV_ID)
    extra = suite.controller_kwargs("land", models)
    lines = ["Command: `python train/landing_gusts.py`.", "",
             f"The land policy (`models/land`), development reset seeds {seeds[0]}-{seeds[-1]} per fault pattern, "
             "v1's defaults with its gusts and with the same gusts scaled by 1e-12 (the same episodes otherwise). "
             "Landed [%] per pattern; the failures by cause, and how many "
             "of them had a mid-flight fault strike in their last second.", "",
             "| gusts | mean | " + " | ".join(scenarios.PATTERNS) + " | failed | " + " | ".join(CAUSES)
             + " | other | fault in the last second |",
             "|---" * (len(scenarios.PATTERNS) + len(CAUSES) + 5) + "|"]
    for label, kwargs in (("v1's (up to 0.5·m·g)", {}), ("off (1e-12·m·g)", {"gust_max": GUSTS_OFF})):
        rates, causes, late, failed = [], Counter(), 0, 0
        for pattern in scenarios.PATTERNS:
            episodes, _ = evaluate_batched(None, policy, seeds, env_id=ENV_ID,
                                           env_kwargs={**scenarios.pattern(pattern), **extra, **kwargs})
            rates.append(100 * np.mean([e.success for e in episodes]))
            for e in episodes:
                if e.success:
                    continue
                failed += 1
                causes[e.landing if e.landing in CAUSES else "other"] += 1
                end = e.steps * CONTROL_DT
                late += int(e.fault_time is not None and 0 <= end - e.fault_time <= 1.0)
        lines.append(f"| {label} | {np.mean(rates):.1f} | " + " | ".join(f"{r:.0f}" for r in rates)
                     + f" | {failed} | " + " | ".join(str(causes[c]) for c in CAUSES)
                     + f" | {causes['other']} | {late} |")
        print(lines[-1], flush=True)
    write_quoted(lines, args.out, DEFAULT_OUT, Path("docs/landing.md"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
