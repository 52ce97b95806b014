"""Does ground effect matter for the quad-cone-rotor's landing? The measurement behind docs/landing.md's answer.

    python train/ground_effect.py      # writes docs/landing/ground_effect.md and refills docs/landing.md's copy

1. The in-ground-effect thrust ratio of Cheeseman and Bennett, T/T∞ = 1/(1 − (R/4z)²), at the heights a
   landing passes through, for the rotor radius R of the paper's vehicle. Fig. 9 gives no propeller size;
   R is estimated from its thrust coefficient k_f = C_T·ρ·D⁴/(4π²) (T = C_T·ρ·n²·D⁴, n in rev/s) with the
   static C_T ≈ 0.1 of small propellers and ρ = 1.225 kg/m³: D ≈ 0.23 m, R ≈ 0.11 m. The arms bound it too:
   adjacent rotors are L·√2 = 0.25 m apart, so R < 0.126 m.
2. The landing policy and the hover policy flown by the protocol (reset seeds 1000-1099, every fault
   pattern at v1's defaults) with and without the ground effect (``ground_effect_radius`` = R): how many
   land, and how fast they touch down. The policies were trained without it: these rows are beyond training.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from quadcone_gym import _core, scenarios
from quadcone_gym.evaluation import suite
from quadcone_gym.evaluation.report import write_quoted
from quadcone_gym.evaluation.runner import evaluate_batched
from quadcone_gym.protocol import PROTOCOL_SEEDS

ENV_ID = "QuadConeLand-v1"
DEFAULT_OUT = Path("docs/landing/ground_effect.md")
#: Static thrust coefficient of small propellers (T = C_T·ρ·n²·D⁴) and the air's density [kg/m³].
C_T, RHO = 0.1, 1.225


def rotor_radius() -> float:
    """The rotor radius [m] that gives the paper's k_f with `C_T` and `RHO`."""
    k_f = float(_core.default_params()["k_f"])
    return 0.5 * (k_f * 4 * math.pi**2 / (C_T * RHO)) ** 0.25


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--episodes", type=int, default=len(PROTOCOL_SEEDS))
    args = parser.parse_args(argv)
    radius = rotor_radius()
    gear = 0.05
    lines = ["Command: `python train/ground_effect.py`.", "",
             f"Rotor radius R = {radius:.3f} m (from k_f, C_T = {C_T}, ρ = {RHO} kg/m³).", "",
             "| rotor height above ground z [m] | z / R | T / T∞ (Cheeseman-Bennett) | extra acceleration [m/s²] |",
             "|---|---|---|---|"]
    for z in (3.0, 1.5, 1.0, 0.5, 0.3, 2 * radius, radius, gear):
        r = _core.ground_effect_ratio(radius, z)  # the ratio the env applies
        lines.append(f"| {z:.3f} | {z / radius:.2f} | {r:.4f} | {9.8 * (r - 1):.3f} |")
    lines += ["", f"At touchdown the rotors are at the feet's height, landing_gear = {gear} m, above the ground.", ""]
    models = dict(suite.SUITE_MODELS)
    seeds = list(PROTOCOL_SEEDS)[: args.episodes]
    lines += [f"Reset seeds {seeds[0]}-{seeds[-1]} per row, v1's defaults; landed rate / mean touchdown "
              "vertical speed [m/s].", "",
              "| controller | fault pattern | without ground effect | with (R as above, beyond training) |",
              "|---|---|---|---|"]
    for controller in ("land", "robust"):
        policy = suite.suite_policy(controller, models, env_id=ENV_ID)
        extra = suite.controller_kwargs(controller, models)
        for pattern in scenarios.PATTERNS:
            cells = []
            for ge in (0.0, radius):
                kwargs = {**scenarios.pattern(pattern), **extra, "ground_effect_radius": ge}
                episodes, _ = evaluate_batched(None, policy, seeds, env_id=ENV_ID, env_kwargs=kwargs)
                speeds = [e.touchdown["vertical_speed"] for e in episodes if e.touchdown]
                cells.append(f"{100 * np.mean([e.success for e in episodes]):.0f} % / "
                             f"{np.mean(speeds) if speeds else float('nan'):.3f}")
            lines.append(f"| {controller} | {pattern} | {cells[0]} | {cells[1]} |")
            print(lines[-1], flush=True)
    write_quoted(lines, args.out, DEFAULT_OUT, Path("docs/landing.md"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
