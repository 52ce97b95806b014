"""Where does the tracking policy tilt? The measurement behind docs/tracking.md's account of ``track_tilt``.

    python train/tracking_tilt.py      # writes docs/tracking/tilt.md and refills docs/tracking.md's copy
    python train/tracking_tilt.py --model track=runs/x/model.zip --out runs/x/tilt.md   # another policy

A tracking policy flies the no-fault row of `QuadConeTrack-v1` (v1's defaults, the pattern ``none``, where the
level-attitude target applies) on development reset seeds 20000-20099, with v1's gusts and with the same gusts
scaled to nothing (``gust_max`` = 1e-12: still drawn, so every other draw of the episode is the same). The
tilt is the true attitude's (the simulator's state). Per case: the mean ``track_tilt`` (the largest tilt from
t = 2 s on), the mean tilt over the same span, its 95th percentile, and the share of the episodes whose
largest tilt falls while a gust blows (within a gust's window, or 0.3 s after it ends).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from quadcone_gym import scenarios
from quadcone_gym.evaluation import suite
from quadcone_gym.evaluation.report import write_quoted
from quadcone_gym.evaluation.runner import AFTER_GUST, TRACK_SETTLE, evaluate_batched, gusts_at, reset_draws

ENV_ID = "QuadConeTrack-v1"
DEFAULT_OUT = Path("docs/tracking/tilt.md")
FIRST_SEED = 20000


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", default=None, metavar="track=PATH",
                        help="the tracking policy to measure (default: models/track)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--episodes", type=int, default=100)
    args = parser.parse_args(argv)
    models = suite.parse_models([] if args.model is None else [args.model], parser, names=("track",))
    seeds = list(range(FIRST_SEED, FIRST_SEED + args.episodes))
    policy = suite.suite_policy("track", models, env_id=ENV_ID)
    base = {**scenarios.pattern("none"), **suite.controller_kwargs("track", models)}
    command = "python train/tracking_tilt.py" + ("" if args.model is None else f" --model {args.model}")
    lines = [f"Command: `{command}`.", "",
             f"The track policy (`{models['track']}`), the no-fault row of {ENV_ID} at v1's defaults, development "
             f"reset seeds {seeds[0]}-{seeds[-1]}, with v1's gusts and with the same gusts scaled by 1e-12 (the "
             "same episodes otherwise); the true attitude's tilt from t = 2 s on [deg].", "",
             "| gusts | success [%] | mean track_tilt (largest tilt) | mean tilt | 95th percentile of the tilt "
             f"| largest tilt during a gust (or {AFTER_GUST} s after) [%] |",
             "|---|---|---|---|---|---|"]
    for label, extra in (("v1's (up to 0.5·m·g)", {}), ("off (1e-12·m·g)", {"gust_max": scenarios.GUSTS_OFF})):
        kwargs = {**base, **extra}
        episodes, traces = evaluate_batched(None, policy, seeds, trace_seeds=tuple(seeds), env_id=ENV_ID,
                                            env_kwargs=kwargs)
        tilts, peaks = [], np.full(len(seeds), np.nan)
        for i, seed in enumerate(seeds):
            t, tilt = np.asarray(traces[seed].time), np.asarray(traces[seed].tilt)
            late = t >= TRACK_SETTLE
            if not late.any():  # ended before the tilt is measured
                continue
            tilts.append(tilt[late])
            peaks[i] = t[late][np.argmax(tilt[late])]
        in_gust = gusts_at(reset_draws(seeds, ENV_ID, kwargs), peaks)[0][~np.isnan(peaks)]
        flat = np.concatenate(tilts)
        largest = [e.track_tilt for e in episodes if e.track_tilt is not None]
        lines.append(f"| {label} | {100 * np.mean([e.success for e in episodes]):.0f} | "
                     f"{np.mean(largest):.2f} | {flat.mean():.2f} | "
                     f"{np.percentile(flat, 95):.2f} | {100 * np.mean(in_gust):.0f} |")
    write_quoted(lines, args.out, DEFAULT_OUT, Path("docs/tracking.md"))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
