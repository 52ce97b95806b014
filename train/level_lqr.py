"""How level can a model-based controller track? The LQR (`quadcone_gym.lqr.LQRPolicy`) on the tracking task's
no-fault row, the measurement behind docs/tracking.md's "How level a model-based controller flies".

    python train/level_lqr.py          # writes docs/tracking/lqr_level.md and refills docs/tracking.md's copy
    python train/level_lqr.py --episodes 20 --out runs/lqr_level.md

`QuadConeTrack-v1` with the fault pattern ``none`` at v1's defaults (the reference family's default, motor lag
10-50 ms drawn per episode, sensor noise and bias, model randomisation, gusts), reset seeds 1000-1099. The LQR
reads the observation, as a policy does, with the position and velocity errors to the reference. Rows: the design
for ideal motors (the benchmark's, `docs/benchmark/lqr.md`) and the design for a motor lag of `MOTOR_TAU` (the
middle of v1's range; `quadcone_gym.lqr.with_motor_lag`) and for each episode's own motor time constants
(``motor_tau="known"``, with ``predict_latency``, which has no latency to predict here), each with Bryson's
largest acceptable roll and pitch
from the benchmark's 0.1 rad down to 0.01 rad (the heavier the attitude's weight, the more the controller
tilts its thrust axes on their cones instead of the body); the lag design also with v1's gusts scaled to
nothing (``gust_max`` = 1e-12: still drawn, so every other draw of the episode is the same), and so is the
design for the known motors. Per row: success,
the mean ``track_rms``, and ``track_tilt`` (the largest tilt of the true attitude from t = 2 s on) as mean,
median and 90th percentile over the episodes that reach t = 2 s, and the share of episodes at 1° or less (the
healthy rows' target).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from quadcone_gym import lqr, scenarios
from quadcone_gym.evaluation.report import write_quoted
from quadcone_gym.evaluation.runner import evaluate_batched
from quadcone_gym.protocol import N_EPISODES, protocol_seeds

ENV_ID = "QuadConeTrack-v1"
DEFAULT_OUT = Path("docs/tracking/lqr_level.md")
SUITE_RESULTS = Path("docs/tracking/results.json")
#: The lag the second design assumes [s]: the middle of v1's ``motor_tau_range`` (10-50 ms).
MOTOR_TAU = 0.03
#: Bryson's largest acceptable roll and pitch [rad]: the benchmark's, then heavier attitude weights.
ATTITUDE_SCALES = (0.1, 0.03, 0.02, 0.01)
TILT_TARGET = 1.0


def scales(attitude: float) -> np.ndarray:
    s = lqr.STATE_SCALES.copy()
    s[lqr.ATT][:2] = attitude
    return s


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--episodes", type=int, default=100)
    args = parser.parse_args(argv)
    if not 1 <= args.episodes <= N_EPISODES:
        parser.error(f"--episodes must be in 1..{N_EPISODES} (the protocol's reset seeds), got {args.episodes}")
    seeds = protocol_seeds(args.episodes)
    base = {**scenarios.pattern("none")}
    command = "python train/level_lqr.py" + ("" if args.episodes == N_EPISODES else f" --episodes {args.episodes}")
    lines = [f"Command: `{command}`.", "",
             f"The LQR (`quadcone_gym.lqr.LQRPolicy`, Bryson's weights with the largest acceptable roll and pitch "
             f"given) on the no-fault row of {ENV_ID} at v1's defaults, reset seeds {seeds[0]}-{seeds[-1]}; "
             "`track_tilt` is the largest tilt of the true attitude from t = 2 s on [deg], over the episodes that "
             "reach t = 2 s.", "",
             "| design | roll and pitch scale [rad] | gusts | success [%] | track_rms [m] | track_tilt: mean "
             f"| median | 90th percentile | episodes at ≤ {TILT_TARGET:g}° [%] |",
             "|---|---|---|---|---|---|---|---|---|"]
    cases: list[tuple[float | str | None, float, bool]] = [
        (tau, a, True) for tau in (None, MOTOR_TAU, "known") for a in ATTITUDE_SCALES]
    cases += [(tau, a, False) for tau in (MOTOR_TAU, "known") for a in ATTITUDE_SCALES]
    for tau, attitude, gusts in cases:
        policy = lqr.LQRPolicy(state_scales=scales(attitude), motor_tau=tau, predict_latency=tau == "known")
        kwargs = {**base, **({} if gusts else {"gust_max": scenarios.GUSTS_OFF})}
        episodes, _ = evaluate_batched(None, policy, seeds, env_id=ENV_ID, env_kwargs=kwargs)
        tilts = np.array([e.track_tilt for e in episodes if e.track_tilt is not None])
        design = ("ideal motors" if tau is None else "each episode's motors, known" if isinstance(tau, str)
                  else f"motor lag {1000 * tau:g} ms")
        lines.append(f"| {design} | {attitude:g} | {'v1' if gusts else 'off'} | "
                     f"{100 * np.mean([e.success for e in episodes]):.0f} | "
                     f"{np.mean([e.pos_rms for e in episodes]):.3f} | {tilts.mean():.2f} | {np.median(tilts):.2f} | "
                     f"{np.percentile(tilts, 90):.2f} | {100 * np.mean(tilts <= TILT_TARGET):.0f} |")
    if SUITE_RESULTS.is_file():
        rows = json.loads(SUITE_RESULTS.read_text())["rows"]
        track = [r for r in rows if (r["controller"], r["pattern"], r["condition"]) == ("track", "none", "defaults")]
        if track:
            lines += ["", f"The tracking policy on the same row (`{SUITE_RESULTS}`): success "
                          f"{100 * track[0]['success_rate']:.0f} %, track_rms {track[0]['pos_rms_mean']:.3f} m, "
                          f"mean track_tilt {track[0]['track_tilt_mean']:.2f}°."]
    write_quoted(lines, args.out, DEFAULT_OUT, Path("docs/tracking.md"))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
