"""The landing report's plots (docs/landing.md), from the protocol's episodes.

    python train/landing_plots.py --results docs/landing/results.json --out docs/landing

- ``touchdowns.png``: every touchdown of the landing policy's rows at v1's defaults (from the suite's
  ``results.json``, which keeps their records), vertical speed against horizontal distance to the pad's centre,
  beside the landed rule's limits;
- ``descent.png``: descent profiles, the height of the vehicle's centre over time for the first protocol
  seeds of one fault pattern at the start and one mid-flight, with the descent reference.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import quadcone_gym  # noqa: F401  (registers the envs)
from quadcone_gym import scenarios
from quadcone_gym.evaluation import suite

ENV_ID = "QuadConeLand-v1"
#: The landed rule's limits (EVALUATION.md).
VERTICAL, DISTANCE = 0.5, 0.3


def touchdown_scatter(results: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for row in results["rows"]:
        if row["controller"] != "land" or row["condition"] != "defaults" or "episodes" not in row:
            continue
        touchdowns = [t for t in row["episodes"]["touchdown"] if t is not None]
        landed = [o == "landed" for o, t in zip(row["episodes"]["landing"], row["episodes"]["touchdown"],
                                               strict=True) if t is not None]
        v = np.array([t["vertical_speed"] for t in touchdowns])
        d = np.array([t["distance"] for t in touchdowns])
        ok = np.array(landed, dtype=bool)
        ax.scatter(d[ok], v[ok], s=8, alpha=0.5, color="tab:blue")
        ax.scatter(d[~ok], v[~ok], s=14, marker="x", color="tab:red")
    ax.axhline(VERTICAL, color="k", lw=0.8, ls="--")
    ax.axvline(DISTANCE, color="k", lw=0.8, ls="--")
    ax.set_xlabel("horizontal distance to the pad's centre at contact [m]")
    ax.set_ylabel("vertical speed at contact [m/s]")
    ax.set_title("models/land, every fault pattern at v1's defaults, seeds 1000-1099\n"
                 "dots: landed; crosses: not landed; dashed: the landed limits", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def descent_profiles(path: Path, seeds: list[int]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    policy = suite.suite_policy("land", suite.SUITE_MODELS, env_id=ENV_ID)
    extra = suite.controller_kwargs("land", suite.SUITE_MODELS)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, pattern in zip(axes, ("all/start", "adjacent/mid"), strict=True):
        env = gym.make(ENV_ID, **scenarios.pattern(pattern), **extra)
        for seed in seeds:
            obs, info = env.reset(seed=seed)
            t, z, ref = [0.0], [float(env.unwrapped.state()[2])], [float(info["reference"][2])]  # type: ignore[attr-defined]
            done = False
            while not done:
                obs, _, terminated, truncated, info = env.step(policy(obs, env))  # type: ignore[operator]
                done = terminated or truncated
                t.append(float(info["time"]))
                z.append(float(env.unwrapped.state()[2]))  # type: ignore[attr-defined]
                ref.append(float(info["reference"][2]))
            line, = ax.plot(t, z, lw=1)
            ax.plot(t, ref, lw=0.8, ls=":", color=line.get_color())
            if info.get("fault_time", -1) is not None and info["fault_time"] >= 0:
                ax.axvline(info["fault_time"], color=line.get_color(), lw=0.5, alpha=0.5)
        ax.set_title(pattern)
        ax.set_xlabel("time [s]")
    axes[0].set_ylabel("height [m]")
    fig.suptitle("models/land, seeds 1000-1004: height of the centre (solid), descent reference (dotted), "
                 "fault instant (vertical line)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--results", type=Path, default=Path("docs/landing/results.json"))
    parser.add_argument("--out", type=Path, default=Path("docs/landing"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    touchdown_scatter(json.loads(args.results.read_text()), args.out / "touchdowns.png")
    descent_profiles(args.out / "descent.png", [1000, 1001, 1002, 1003, 1004])
    print(f"wrote {args.out / 'touchdowns.png'} and {args.out / 'descent.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
