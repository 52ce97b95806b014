"""What makes the landing policy miss its touchdowns? The measurement behind docs/landing.md's answer.

    python train/landing_misses.py     # writes docs/landing/misses.md and refills docs/landing.md's copy
    python train/landing_misses.py --model land=runs/x/model.zip --out runs/x/misses.md   # another policy

A landing policy flies every fault pattern of `QuadConeLand-v1` on development reset seeds (20040-20139, those
of docs/landing.md's "What was tried"), in two measurements:

- **Gusts.** At v1's defaults, as they are and with the gusts scaled to nothing (`gust_max` = 1e-12: the gusts
  are still drawn, so every later draw of the episode, its start height and sensor noise among them, is the
  same as with v1's gusts; `gust_max` = 0 would skip their draws and shift the rest). Each failed episode is
  counted by its cause, and by whether a mid-flight fault struck in the last second before it ended.
- **Loop latency.** With the loop latency drawn per episode as in training (the suite's ``latency_drawn``:
  observation delay 0-10 ms, actuation delay 0-20 ms), the landed rate per band of the episode's drawn total
  latency (observation plus actuation delay, read from the episode's own draws at reset), with the failures by
  cause.

The episodes flown with v1's gusts are also counted by the gust blowing when they end (read from their draws):
none, or the band of its peak horizontal acceleration.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np

from quadcone_gym import scenarios
from quadcone_gym.evaluation import suite
from quadcone_gym.evaluation.report import write_quoted
from quadcone_gym.evaluation.runner import AFTER_GUST, Episode, evaluate_batched, gusts_at, reset_draws

ENV_ID = "QuadConeLand-v1"
DEFAULT_OUT = Path("docs/landing/misses.md")
FIRST_SEED = 20040
CONTROL_DT = 0.01
#: v1's physics step [s]: the delays are drawn in whole physics steps.
PHYSICS_DT = float(scenarios.preset_v1()["dt"])
CAUSES = ("sliding", "hard", "tilted", "off_pad")
#: gust_max of the episodes "without" gusts: their draws made, their force nil.
#: Bands of the drawn total loop latency [ms]: [low, high).
LATENCY_BANDS = ((0, 10), (10, 20), (20, 31))
#: Bands of the peak horizontal acceleration of the gust blowing at an episode's end [m/s²]: [low, high); the
#: first is "no gust blowing".
GUST_BANDS = ((-1.0, 0.0), (0.0, 1.0), (1.0, 2.0), (2.0, 3.0), (3.0, float("inf")))


def _rate(episodes: list[Episode]) -> str:
    return f"{100 * np.mean([e.success for e in episodes]):.1f}" if episodes else "-"


def _end_time(e: Episode) -> float:
    """The instant the episode ended [s]: its touchdown's, or its last control step's end."""
    return e.touchdown["time"] if e.touchdown is not None else e.steps * CONTROL_DT


def _band(bands: tuple[tuple[float, float], ...], x: float) -> int:
    """The index of the band [low, high) of ``bands`` that holds ``x``."""
    return next(i for i, (lo, hi) in enumerate(bands) if lo <= x < hi)


def _gust_band(blowing: bool, accel: float) -> int:
    return _band(GUST_BANDS, accel) if blowing else 0


def _causes(episodes: list[Episode]) -> Counter[str]:
    return Counter(e.landing if e.landing in CAUSES else "other" for e in episodes if not e.success)


def _cause_cells(causes: Counter[str]) -> str:
    return f"{sum(causes.values())} | " + " | ".join(str(causes[c]) for c in CAUSES) + f" | {causes['other']}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", default=None, metavar="land=PATH",
                        help="the landing policy to measure (default: models/land)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--episodes", type=int, default=100)
    args = parser.parse_args(argv)
    seeds = list(range(FIRST_SEED, FIRST_SEED + args.episodes))
    models = suite.parse_models([] if args.model is None else [args.model], parser, names=("land",))
    policy = suite.suite_policy("land", models, env_id=ENV_ID)
    extra = suite.controller_kwargs("land", models)
    command = "python train/landing_misses.py" + ("" if args.model is None else f" --model {args.model}")
    cause_head = " | failed | " + " | ".join(CAUSES) + " | other"
    lines = [f"Command: `{command}`.", "",
             f"The land policy (`{models['land']}`), development reset seeds {seeds[0]}-{seeds[-1]} per fault "
             "pattern, v1's defaults with its gusts and with the same gusts scaled by 1e-12 (the same episodes "
             "otherwise). Landed [%] per pattern; the failures by cause, and how many "
             "of them had a mid-flight fault strike in their last second.", "",
             "| gusts | mean | " + " | ".join(scenarios.PATTERNS) + cause_head + " | fault in the last second |",
             "|---" * (len(scenarios.PATTERNS) + len(CAUSES) + 5) + "|"]
    # Every episode flown with v1's gusts, by the peak horizontal acceleration of the gust blowing at its end.
    by_gust: list[list[Episode]] = [[] for _ in GUST_BANDS]
    for label, kwargs in (("v1's (up to 0.5·m·g)", {}), ("off (1e-12·m·g)", {"gust_max": scenarios.GUSTS_OFF})):
        rates, causes, late = [], Counter[str](), 0
        for pattern in scenarios.PATTERNS:
            row_kwargs = {**scenarios.pattern(pattern), **extra, **kwargs}
            episodes, _ = evaluate_batched(None, policy, seeds, env_id=ENV_ID, env_kwargs=row_kwargs)
            if not kwargs:
                ends = np.array([_end_time(e) for e in episodes])
                blowing, accel = gusts_at(reset_draws(seeds, ENV_ID, row_kwargs), ends)
                for e, b, a in zip(episodes, blowing, accel, strict=True):
                    by_gust[_gust_band(bool(b), float(a))].append(e)
            rates.append(100 * np.mean([e.success for e in episodes]))
            causes += _causes(episodes)
            late += sum(int(not e.success and e.fault_time is not None
                            and 0 <= e.steps * CONTROL_DT - e.fault_time <= 1.0) for e in episodes)
        lines.append(f"| {label} | {np.mean(rates):.1f} | " + " | ".join(f"{r:.0f}" for r in rates)
                     + f" | {_cause_cells(causes)} | {late} |")
        print(lines[-1], flush=True)

    lines += ["", "The episodes of the first row (v1's gusts, every fault pattern) by the gust blowing at the "
              f"episode's end (the touchdown, or the step that ends it without one): within a gust's window or "
              f"{AFTER_GUST} s after it, by that gust's peak horizontal acceleration (the strongest if two blow); "
              "landed [%] and the failures by cause.", "",
              "| gust at the end | episodes | landed [%]" + cause_head + " |", "|---" * (len(CAUSES) + 5) + "|"]
    for (lo, hi), episodes in zip(GUST_BANDS, by_gust, strict=True):
        band = "none" if lo < 0 else f"{lo:g}-{hi:g} m/s²" if np.isfinite(hi) else f"{lo:g} m/s² or more"
        lines.append(f"| {band} | {len(episodes)} | {_rate(episodes)} | {_cause_cells(_causes(episodes))} |")
        print(lines[-1], flush=True)

    latency = scenarios.condition("latency_drawn")
    banded: list[list[Episode]] = [[] for _ in LATENCY_BANDS]
    for pattern in scenarios.PATTERNS:
        kwargs = {**scenarios.pattern(pattern), **extra, **latency}
        episodes, _ = evaluate_batched(None, policy, seeds, env_id=ENV_ID, env_kwargs=kwargs)
        draws = reset_draws(seeds, ENV_ID, kwargs)
        total_ms = (draws["observation_delay"] + draws["action_delay"]) * PHYSICS_DT * 1e3
        for e, ms in zip(episodes, total_ms, strict=True):
            banded[_band(LATENCY_BANDS, ms)].append(e)
    lines += ["", f"The same policy and seeds, every fault pattern, with the loop latency drawn as in training "
              f"(observation delay {latency['observation_delay_range'][0] * 1e3:g}-"
              f"{latency['observation_delay_range'][1] * 1e3:g} ms, actuation delay "
              f"{latency['action_delay_range'][0] * 1e3:g}-{latency['action_delay_range'][1] * 1e3:g} ms, per "
              "episode): landed [%] by the episode's drawn total latency, and the failures by cause.", "",
              "| total latency [ms] | episodes | landed [%]" + cause_head + " |",
              "|---" * (len(CAUSES) + 5) + "|"]
    for (lo, hi), episodes in zip(LATENCY_BANDS, banded, strict=True):
        lines.append(f"| {lo}-{hi - 1} | {len(episodes)} | {_rate(episodes)} | {_cause_cells(_causes(episodes))} |")
        print(lines[-1], flush=True)
    write_quoted(lines, args.out, DEFAULT_OUT, Path("docs/landing.md"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
