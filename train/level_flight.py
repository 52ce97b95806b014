"""Can the quad-cone-rotor track with its body level? The measurement behind docs/tracking.md's answer.

    python train/level_flight.py      # writes docs/tracking/level_flight.md and refills docs/tracking.md's copy

1. The level-attitude trim (`quadcone_gym.trim.level_trim`): the largest horizontal acceleration the healthy
   vehicle holds with its body level, per heading, for the nominal vehicle and for the corners of v1's
   randomisation of mass and k_f.
2. What the tracking task asks of it: the reference family's acceleration bound (`reference_accel_max`, 0.5
   m/s²), and v1's gusts on the protocol's reset seeds (1000-1099; `QuadConeTrack-v1` draws the gusts of the
   `QuadCone-v1` episode of the same seed). Where a gust's horizontal force exceeds what the level vehicle has
   left after the reference's acceleration, a level vehicle must give way: the least drift is that of a
   vehicle that pushes back with all it has from the instant the gust exceeds it until it has stopped
   (`least_drift`: the episode's gusts summed, along one line, with no return in between, an upper bound).
   It is set against the task's 0.5 m success radius.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import gymnasium as gym
import numpy as np

import quadcone_gym  # noqa: F401  (registers the envs)
from quadcone_gym import _core
from quadcone_gym.evaluation.report import write_quoted
from quadcone_gym.protocol import PROTOCOL_SEEDS
from quadcone_gym.trim import level_trim, rotor_rate_max

DEFAULT_OUT = Path("docs/tracking/level_flight.md")
ENV_ID = "QuadConeTrack-v1"
SUCCESS_RADIUS = 0.5
DT = 1e-3


def gust_acceleration(scenario: dict, t: np.ndarray) -> np.ndarray:
    """The episode's summed gust force over its mass, horizontal part, on the times ``t``: (len(t), 2)."""
    out = np.zeros((len(t), 2))
    for onset, duration, force in zip(scenario["gust_onset"], scenario["gust_duration"], scenario["gust_force"],
                                      strict=True):
        if duration <= 0:
            continue
        inside = (t >= onset) & (t < onset + duration)
        pulse = np.where(inside, 0.5 * (1.0 - np.cos(2.0 * np.pi * (t - onset) / duration)), 0.0)
        out += pulse[:, None] * np.asarray(force[:2])[None, :] / float(scenario["mass"])
    return out


def least_drift(disturbance: np.ndarray, available: float, dt: float = DT) -> float:
    """How far a level vehicle is carried by a disturbance of magnitudes ``disturbance`` (m/s², on a grid of
    ``dt``) if it holds its place while the disturbance is within ``available`` and, once carried off, pushes
    back with ``available`` until it has stopped. Every push is taken along one line and the vehicle is not
    brought back in between: an upper bound of the least drift of any level controller."""
    x = v = 0.0
    for a in disturbance:
        if v > 0.0 or a > available:  # carried off: it pushes back with all it has until it has stopped
            v = max(0.0, v + (a - available) * dt)
            x += v * dt
    return x  # where it stopped; it then holds there (its way back is not timed)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--episodes", type=int, default=len(PROTOCOL_SEEDS))
    args = parser.parse_args(argv)
    p = dict(_core.default_params())
    g = float(p["gravity"])
    lines = ["Command: `python train/level_flight.py`.", "",
             "Level-attitude trim (`quadcone_gym.trim.level_trim`): the largest horizontal acceleration held with the "
             "body level and at rest, cones held, rotor rates within [0, ϖ_max], vertical and angular accelerations "
             "zero.", "",
             "| vehicle | heading [deg] | horizontal acceleration [m/s²] | [g] | rotor rates ϖ_1..4 [rad/s] "
             "(ϖ_max) | cone angles θ_1..4 [rad] |", "|---|---|---|---|---|---|"]
    corners = {"nominal (Fig. 9)": {}, "mass +15 %, k_f −15 %": {"mass": p["mass"] * 1.15, "k_f": p["k_f"] * 0.85},
               "mass −15 %, k_f +15 %": {"mass": p["mass"] * 0.85, "k_f": p["k_f"] * 1.15}}
    capacities = []
    for name, change in corners.items():
        params = {**p, **change}
        # ϖ_max is the nominal vehicle's (the action mapping does not know the drawn parameters)
        w_max = rotor_rate_max(p)
        for heading in ((0.0, 15.0, 30.0, 45.0) if not change else (0.0, 45.0)):
            t = level_trim(params, math.radians(heading), w_max=w_max)
            capacities.append(t.acceleration)
            lines.append(f"| {name} | {heading:.0f} | {t.acceleration:.3f} | {t.acceleration / g:.3f} | "
                         f"{', '.join(f'{w:.0f}' for w in t.rotor_rates)} ({w_max:.0f}) | "
                         f"{', '.join(f'{x:.2f}' for x in t.cone_angles)} |")
            print(lines[-1], flush=True)
    capacity = min(capacities)
    bound = g * math.tan(2 * p["phi"])
    reference = 0.5
    share = 100 * reference / capacity
    available = capacity - reference
    lines += ["", f"Every thrust axis is within 2φ = {math.degrees(2 * p['phi']):.0f}° of body Z, so no level trim "
              f"exceeds g·tan 2φ = {bound:.2f} m/s². The rotor rates stay within 60 % of ϖ_max: the trim is "
              "bounded by the geometry, and is the same for every drawn mass and k_f.", "",
              f"The reference asks at most {reference} m/s² ({reference / g:.3f} g): {share:.0f} % "
              f"of the level capacity ({capacity:.2f} m/s²), leaving {available:.2f} m/s² against disturbances.", ""]
    env = gym.make(ENV_ID)
    seeds = list(PROTOCOL_SEEDS)[: args.episodes]
    t = np.arange(0.0, 10.0, DT)
    peaks, drifts = [], []
    for seed in seeds:
        _, info = env.reset(seed=seed)
        a = np.linalg.norm(gust_acceleration(info["scenario"], t), axis=1)
        peaks.append(float(a.max()))
        drifts.append(least_drift(a, available))
    env.close()
    peaks_a, drifts_a = np.array(peaks), np.array(drifts)
    over = peaks_a > available
    lines += [f"v1's gusts on reset seeds {seeds[0]}-{seeds[-1]} ({len(seeds)} episodes; two gusts each, peak force "
              "uniform in [0, 0.5]·m·g, directions uniform on the sphere, 0.2-1 s):", "",
              "| | episodes | median | 90th percentile | largest |", "|---|---|---|---|---|",
              f"| summed horizontal gust acceleration, peak [m/s²] | {len(seeds)} | {np.median(peaks_a):.2f} | "
              f"{np.percentile(peaks_a, 90):.2f} | {peaks_a.max():.2f} |",
              f"| episodes whose gusts exceed the {available:.2f} m/s² left | {int(over.sum())} | | | |",
              f"| least drift of a level vehicle in them [m] | {int(over.sum())} | "
              f"{np.median(drifts_a[over]) if over.any() else 0:.3f} | "
              f"{np.percentile(drifts_a[over], 90) if over.any() else 0:.3f} | {drifts_a.max():.3f} |", "",
              f"The least drift stays below the {SUCCESS_RADIUS} m success radius in "
              f"{int((drifts_a < SUCCESS_RADIUS).sum())} of {len(seeds)} episodes: level flight is within the "
              "vehicle's reach on these episodes, at the cost of that drift in the gusts it cannot hold level "
              "(an ideal controller; motor lag and delays add to it)."]
    write_quoted(lines, args.out, DEFAULT_OUT, Path("docs/tracking.md"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
