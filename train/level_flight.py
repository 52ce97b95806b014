"""Can the quad-cone-rotor track with its body level? The measurement behind docs/tracking.md's answer.

    python train/level_flight.py      # writes docs/tracking/level_flight.md and refills docs/tracking.md's copy

1. The level-attitude trim (`quadcone_gym.trim.level_trim`): the largest horizontal acceleration the healthy
   vehicle holds with its body level, per heading, for the nominal vehicle and for the corners of v1's
   randomisation of mass and k_f.
2. What the tracking task asks of it without a fault, where its attitude target applies: the reference family's
   acceleration bound (`reference_accel_max`, 0.5 m/s²), and v1's gusts in the no-fault row on the protocol's
   reset seeds (1000-1099). Where a gust's sideways force exceeds what the level vehicle has left (less while a
   gust lifts it: the trim scales with the thrust), a level vehicle must give way: the least drift is that of a
   vehicle that pushes back with all it has from the instant the gust exceeds it until it has stopped
   (`least_drift`: the episode's gusts summed, along one line, with no return in between, an upper bound for a
   controller that sets its thrusts at once). It is set against the task's 0.5 m success radius.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import gymnasium as gym
import numpy as np

import quadcone_gym  # noqa: F401  (registers the envs)
from quadcone_gym import _core, scenarios
from quadcone_gym.evaluation.report import write_quoted
from quadcone_gym.protocol import PROTOCOL_SEEDS
from quadcone_gym.trim import level_trim, rotor_rate_max

DEFAULT_OUT = Path("docs/tracking/level_flight.md")
ENV_ID = "QuadConeTrack-v1"
SUCCESS_RADIUS = 0.5
DT = 1e-3


def gust_acceleration(scenario: dict, t: np.ndarray) -> np.ndarray:
    """The episode's summed gust force over its mass on the times ``t`` (world frame): (len(t), 3)."""
    out = np.zeros((len(t), 3))
    for onset, duration, force in zip(scenario["gust_onset"], scenario["gust_duration"], scenario["gust_force"],
                                      strict=True):
        if duration <= 0:
            continue
        inside = (t >= onset) & (t < onset + duration)
        pulse = np.where(inside, 0.5 * (1.0 - np.cos(2.0 * np.pi * (t - onset) / duration)), 0.0)
        out += pulse[:, None] * np.asarray(force)[None, :] / float(scenario["mass"])
    return out


def available_push(ratio: float, gravity: float, upward: np.ndarray, reference: float) -> np.ndarray:
    """What a level vehicle has left to push back sideways [m/s²] while a gust pushes it up by ``upward``
    (m/s², over time): the level trim's horizontal force is ``ratio`` times its vertical one (the trim scales
    with the thrust), and the vertical force it needs is g less the gust's lift, less the reference's
    acceleration (at most ``reference``, taken against it both ways)."""
    return ratio * (gravity - upward - reference) - reference


def least_drift(disturbance: np.ndarray, available: np.ndarray, dt: float = DT) -> float:
    """How far a level vehicle is carried by a sideways disturbance of magnitudes ``disturbance`` (m/s², on a
    grid of ``dt``) if it holds its place while the disturbance is within ``available`` (m/s², over time) and,
    once carried off, pushes back with ``available`` until it has stopped. Every push is taken along one line
    and the vehicle is not brought back in between: an upper bound of the least drift of a level controller
    that can set its thrusts at once."""
    x = v = 0.0
    for a, left in zip(disturbance, available, strict=True):
        if v > 0.0 or a > left:  # carried off: it pushes back with all it has until it has stopped
            v = max(0.0, v + (a - left) * dt)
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
    capacities, rate_share = [], 0.0
    for name, change in corners.items():
        params = {**p, **change}
        # ϖ_max is the nominal vehicle's (the action mapping does not know the drawn parameters)
        w_max = rotor_rate_max(p)
        for heading in ((0.0, 15.0, 30.0, 45.0) if not change else (0.0, 45.0)):
            t = level_trim(params, math.radians(heading), w_max=w_max)
            capacities.append(t.acceleration)
            rate_share = max(rate_share, max(t.rotor_rates) / w_max)
            lines.append(f"| {name} | {heading:.0f} | {t.acceleration:.3f} | {t.acceleration / g:.3f} | "
                         f"{', '.join(f'{w:.0f}' for w in t.rotor_rates)} ({w_max:.0f}) | "
                         f"{', '.join(f'{x:.2f}' for x in t.cone_angles)} |")
            print(lines[-1], flush=True)
    capacity = min(capacities)
    ratio = capacity / g
    bound = g * math.tan(2 * p["phi"])
    reference = 0.5
    share = 100 * reference / capacity
    lines += ["", f"Every thrust axis is within 2φ = {math.degrees(2 * p['phi']):.0f}° of body Z, so no level trim "
              f"exceeds g·tan 2φ = {bound:.2f} m/s². The rotor rates stay within {100 * rate_share:.0f} % of "
              "ϖ_max: the trim is bounded by the geometry, the same for every drawn mass and k_f, and scales with "
              f"the thrust (horizontal force ≤ {ratio:.3f} × vertical force).", "",
              f"The reference asks at most {reference} m/s² ({reference / g:.3f} g): {share:.0f} % "
              f"of the level capacity ({capacity:.2f} m/s²), leaving {capacity - reference:.2f} m/s² against "
              "disturbances in still air.", ""]
    env = gym.make(ENV_ID, **scenarios.pattern("none"))
    seeds = list(PROTOCOL_SEEDS)[: args.episodes]
    t = np.arange(0.0, 10.0, DT)
    peaks, drifts, over = [], [], []
    for seed in seeds:
        _, info = env.reset(seed=seed)
        a = gust_acceleration(info["scenario"], t)
        sideways = np.linalg.norm(a[:, :2], axis=1)
        left = available_push(ratio, g, a[:, 2], reference)
        peaks.append(float(sideways.max()))
        over.append(bool((sideways > left).any()))
        drifts.append(least_drift(sideways, left))
    env.close()
    peaks_a, drifts_a, over_a = np.array(peaks), np.array(drifts), np.array(over)
    lines += [f"v1's gusts in the no-fault row (`{ENV_ID}`, pattern `none`), reset seeds {seeds[0]}-{seeds[-1]} "
              f"({len(seeds)} episodes; two gusts each, peak force uniform in [0, 0.5]·m·g, directions uniform on "
              "the sphere, 0.2-1 s). What the vehicle has left to push back sideways falls while a gust lifts it "
              "(it then needs less thrust), and the reference's 0.5 m/s² is taken against it:", "",
              "| | episodes | median | 90th percentile | largest |", "|---|---|---|---|---|",
              f"| summed sideways gust acceleration, peak [m/s²] | {len(seeds)} | {np.median(peaks_a):.2f} | "
              f"{np.percentile(peaks_a, 90):.2f} | {peaks_a.max():.2f} |",
              f"| episodes whose gusts exceed what is left | {int(over_a.sum())} | | | |",
              f"| least drift of a level vehicle in them [m] | {int(over_a.sum())} | "
              f"{np.median(drifts_a[over_a]) if over_a.any() else 0:.3f} | "
              f"{np.percentile(drifts_a[over_a], 90) if over_a.any() else 0:.3f} | {drifts_a.max():.3f} |", "",
              f"The least drift stays below the {SUCCESS_RADIUS} m success radius in "
              f"{int((drifts_a < SUCCESS_RADIUS).sum())} of {len(seeds)} episodes: without a fault, level flight "
              "is within the vehicle's reach at the cost of that drift in the gusts it cannot hold level. The bound "
              "is an ideal controller's, which sets its thrusts at once: the cones' slews from trim to trim, the "
              "motor lag and the delays add to it. With failed rotors the capacity is not this one (not computed)."]
    write_quoted(lines, args.out, DEFAULT_OUT, Path("docs/tracking.md"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
