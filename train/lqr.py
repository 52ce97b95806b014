"""Fly the LQR of the hover (`quadcone_gym.lqr.LQRPolicy`) by the protocol (EVALUATION.md: reset seeds 1000-1099,
success = survived 10 s and never more than 0.5 m from the target), on the vehicle it is designed for and under
v1's realism without faults.

    python train/lqr.py                                  # every row; writes docs/benchmark/lqr.json and lqr.md
    python train/lqr.py --rows v1/latency --sweeps none --out runs/lqr   # one row alone
    python train/lqr.py --rows none --sweeps latency --out runs/lqr      # one sweep alone
    python train/lqr.py --design aware        # the design that knows its motors and latency: lqr_aware.json, .md

Designs (``--design``):

- ``plain`` (default): ``LQRPolicy()``, the hover's LQR for ideal motors on the nominal vehicle, which knows
  nothing of the lag, the latency or the model error;
- ``aware``: the same weights, designed for each episode's motor time constants (``motor_tau="known"``),
  predicting across each episode's loop latency (``predict_latency=True``) and with integral action on the
  position error (``integral`` = `AWARE_INTEGRAL`): what a linear controller achieves on a setup whose motors
  and latency were measured, the vehicle's mass, inertia and coefficients still the nominal ones.

Rows:

- ``v0/healthy``: ``QuadCone-v0`` in mode ``healthy``, the paper's ideal vehicle;
- ``v1/<condition>``: ``QuadCone-v1`` with the fault pattern ``none`` (`quadcone_gym.scenarios.pattern`) under
  each condition of `quadcone_gym.scenarios.CONDITIONS` (v1's defaults, the latency drawn per episode, each
  realism part alone at its training bound, all at once, 1.5x beyond, ideal motors), the keyword arguments of the
  pattern and the condition merged as the robustness suite merges them.

Sweeps (where it breaks): the loop latency and the motor lag over v1's defaults without faults
(`quadcone_gym.evaluation.suite.sweep_kwargs`: the latency split 1/3 observation, 2/3 actuation delay; both motor
time constants fixed), at finer values than the suite's, each to the first value with success below 50 %.

Each row's target is the robustness suite's for a row without faults (`quadcone_gym.evaluation.suite.suite_target`:
99 % at v1's defaults, 90 % at the training bounds, 80 % beyond them; 99 % for v0); a row below it is reported as
failed. Beside it, where ``--compare`` (default ``docs/robust_policy/results.json``, the suite's published rows)
holds the same condition without faults, the robust PPO policy's success there.

Writes ``lqr.json`` (per row: the env id, its keyword arguments, success, survival, mean and std of the return,
mean pos_rms and max_tilt, the command that reproduces the row; the sweeps' points) and ``lqr.md`` (the tables,
which rows fail and where each sweep breaks) into ``--out``; with ``--design aware``, ``lqr_aware.json`` and
``lqr_aware.md``.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from quadcone_gym import artifacts, lqr, scenarios
from quadcone_gym.evaluation import evaluate
from quadcone_gym.evaluation.suite import BREAK_SUCCESS, SWEEP_UNITS, suite_target, sweep_kwargs
from quadcone_gym.protocol import N_EPISODES, SUCCESS_DISTANCE, protocol_seeds

DEFAULT_OUT = Path("docs/benchmark")
DEFAULT_COMPARE = Path("docs/robust_policy/results.json")
V0_ROW = "v0/healthy"
#: The swept values of each part (`sweep_kwargs`): the loop latency [s] and the motor time constant [s].
SWEEPS: dict[str, tuple[float, ...]] = {"latency": (0.005, 0.01, 0.015, 0.02, 0.025, 0.03),
                                        "lag": (0.05, 0.075, 0.1, 0.15, 0.2)}
#: The aware design's largest acceptable integral of the position error [m·s], chosen on development reset seeds
#: (20000-20039, the condition all_x1.5: 0.5 -> 72 %, 0.2 -> 80 %, 0.1 -> 88 %, 0.05 -> 95 % success).
AWARE_INTEGRAL = 0.05
#: The designs: their LQRPolicy keyword arguments, the stem of their output files and their sweeps' values (the
#: aware design's reach further: each delay is at most 100 ms, so the latency's 2/3 actuation share ends at 0.15 s).
DESIGNS: dict[str, tuple[dict[str, Any], str, dict[str, tuple[float, ...]]]] = {
    "plain": ({}, "lqr", SWEEPS),
    "aware": ({"motor_tau": "known", "predict_latency": True, "integral": AWARE_INTEGRAL}, "lqr_aware",
              {"latency": (0.03, 0.045, 0.06, 0.09, 0.12, 0.15), "lag": (0.2, 0.3, 0.5, 1.0)}),
}


def rows() -> dict[str, tuple[str, dict[str, Any], str | None]]:
    """Every row: its name -> (env id, keyword arguments, the condition of v1 or None)."""
    out: dict[str, tuple[str, dict[str, Any], str | None]] = {V0_ROW: ("QuadCone-v0", {"mode": "healthy"}, None)}
    for cond in scenarios.CONDITIONS:
        out[f"v1/{cond}"] = ("QuadCone-v1", {**scenarios.pattern("none"), **scenarios.condition(cond)}, cond)
    return out


def row_command(episodes: int, row: str = "none", sweep: str = "none", design: str = "plain") -> str:
    """The command that reproduces one row or one sweep alone."""
    cmd = ["python", "train/lqr.py", *(["--design", design] if design != "plain" else []), "--rows", row,
           "--sweeps", sweep, "--out", "runs/lqr"]
    if episodes != N_EPISODES:
        cmd += ["--episodes", str(episodes)]
    return " ".join(shlex.quote(c) for c in cmd)


def robust_success(path: Path) -> tuple[dict[str, float], str | None]:
    """The robust policy's success per condition without faults in a suite's results.json, and its command."""
    if not path.is_file():
        return {}, None
    data = json.loads(path.read_text())
    if data.get("episodes") != N_EPISODES:
        return {}, None
    found = {r["condition"]: float(r["success_rate"]) for r in data.get("rows", [])
             if r.get("controller") == "robust" and r.get("pattern") == "none"}
    return found, data.get("command")


def markdown(result: dict[str, Any]) -> str:
    rows_ = result["rows"]
    compare = any("robust_success_rate" in r for r in rows_)
    lines = [f"Generated by `{result['command']}`: the LQR of the hover (`{result['controller']}`, "
             f"{result['design']}), reset seeds {result['seeds'][0]}-{result['seeds'][1]} per row, success as in "
             f"EVALUATION.md (survived 10 s, never more than {result['success_distance_m']} m from the target).",
             "",
             "v1 rows: `QuadCone-v1` with the fault pattern `none` under the condition named "
             "(`quadcone_gym.scenarios.condition`); † beyond the training ranges of v1. Target: the robustness "
             "suite's for a row without faults (99 % at v1's defaults and for v0, 90 % at the training bounds, 80 % "
             "beyond them); **bold**: below it."
             + (f" Robust PPO: the robust policy's success on the same row, from `{result['compare']}` "
                f"(`{result['compare_command']}`)." if compare else ""),
             "",
             "| row | success | target | survived | return (mean ± std) | pos_rms [m] | max_tilt [deg] |"
             + (" robust PPO |" if compare else "") + " command |",
             "|---|---|---|---|---|---|---|" + ("---|" if compare else "") + "---|"]
    for r in rows_:
        cell = f"{100 * r['success_rate']:.0f} %"
        if r["fails"]:
            cell = f"**{cell}**"
        mark = " †" if r.get("beyond_training") else ""
        robust = (f" {100 * r['robust_success_rate']:.0f} % |" if "robust_success_rate" in r else " - |") \
            if compare else ""
        lines.append(f"| {r['row']}{mark} | {cell} | {100 * r['target']:.0f} % | {100 * r['survived_rate']:.0f} % "
                     f"| {r['return_mean']:.1f} ± {r['return_std']:.1f} | {r['pos_rms_mean']:.3f} "
                     f"| {r['max_tilt_mean']:.1f} |{robust} `{r['command']}` |")
    failed = [r for r in rows_ if r["fails"]]
    lines += ["", "Rows below their target: " + (", ".join(f"{r['row']} ({100 * r['success_rate']:.0f} %)"
                                                       for r in failed) or "none") + "."]
    if result["sweeps"]:
        lines += ["", f"Where it breaks: each part swept over v1's defaults without faults, to the first value with "
                  f"success below {100 * BREAK_SUCCESS:.0f} %.", "",
                  "| part | values (success %) | breaks at | command |", "|---|---|---|---|"]
        for sw in result["sweeps"]:
            pts = ", ".join(f"{p['value']:g} ({100 * p['success_rate']:.0f})" for p in sw["points"])
            br = f"{sw['breaks_at']:g}" if sw["breaks_at"] is not None else f"> {sw['points'][-1]['value']:g}"
            lines.append(f"| {sw['part']}: {sw['unit']} | {pts} | {br} | `{sw['command']}` |")
    lines += ["", "Keyword arguments of each row (over the env's preset):", "", "| row | keyword arguments |",
              "|---|---|"]
    lines += [f"| {r['row']} | `{scenarios.describe(r['env_kwargs'])}` |" for r in rows_]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    every = rows()
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--design", choices=list(DESIGNS), default="plain",
                        help="plain: LQRPolicy(); aware: for each episode's motors and latency, with integral action "
                             "(see the module's docstring; default plain)")
    parser.add_argument("--rows", nargs="+", default=list(every), metavar="ROW",
                        help=f"rows to fly (default: all; none: no row): {', '.join(every)}")
    parser.add_argument("--sweeps", nargs="+", default=list(SWEEPS), metavar="PART",
                        help=f"parts to sweep (default: all; none: no sweep): {', '.join(SWEEPS)}")
    parser.add_argument("--episodes", type=int, default=N_EPISODES,
                        help=f"episodes per row, reset seeds 1000.. (default {N_EPISODES}, the protocol)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    parser.add_argument("--compare", type=Path, default=DEFAULT_COMPARE,
                        help=f"the robustness suite's results.json to quote the robust policy from (default "
                             f"{DEFAULT_COMPARE}; its rows are quoted only if it has {N_EPISODES} episodes per row)")
    args = parser.parse_args(argv)
    names = [r for r in args.rows if r != "none"]
    parts = [p for p in args.sweeps if p != "none"]
    for flag, given, allowed in (("--rows", names, every), ("--sweeps", parts, SWEEPS)):
        bad = [g for g in given if g not in allowed]
        if bad:
            parser.error(f"{flag}: {', '.join(bad)} not among {', '.join(allowed)}, none")
    if not 1 <= args.episodes <= N_EPISODES:
        parser.error(f"--episodes must be in 1..{N_EPISODES} (the protocol's seeds), got {args.episodes}")
    seeds = protocol_seeds(args.episodes)
    robust, robust_command = robust_success(args.compare) if args.episodes == N_EPISODES else ({}, None)
    design_kwargs, stem, sweep_values = DESIGNS[args.design]
    policy = lqr.LQRPolicy(**design_kwargs)
    controller = "quadcone_gym.lqr.LQRPolicy(" + ", ".join(f"{k}={v!r}" for k, v in design_kwargs.items()) + ")"
    out_rows: list[dict[str, Any]] = []
    for name in names:
        env_id, kwargs, cond = every[name]
        start = time.time()
        result = evaluate(policy, env_id, seeds, **kwargs)
        s = result.summary
        target = suite_target("none", cond) if cond is not None else suite_target("none", "defaults")
        row: dict[str, Any] = {
            "row": name, "env_id": env_id, "env_kwargs": kwargs, "condition": cond,
            "beyond_training": cond is not None and scenarios.beyond_training(cond),
            "success_rate": s["success_rate"], "survived_rate": s["survived_rate"],
            "return_mean": s["return_mean"], "return_std": s["return_std"], "pos_rms_mean": s["pos_rms_mean"],
            "max_tilt_mean": s["max_tilt_mean"], "action_rate_mean": s.get("action_rate_mean"),
            "target": target, "fails": s["success_rate"] < target,
            "command": row_command(args.episodes, row=name, design=args.design),
            "wall_time_s": round(time.time() - start, 1),
        }
        if cond in robust:
            row["robust_success_rate"] = robust[cond]
        out_rows.append(row)
        print(f"{name:18s} success {100 * s['success_rate']:5.1f} %  return {s['return_mean']:7.1f}  "
              f"pos_rms {s['pos_rms_mean']:.3f} m  max_tilt {s['max_tilt_mean']:6.1f} deg", flush=True)
    sweeps: list[dict[str, Any]] = []
    for part in parts:
        points: list[dict[str, Any]] = []
        for value in sweep_values[part]:
            kwargs = {**scenarios.pattern("none"), **sweep_kwargs(part, value)}
            s = evaluate(policy, "QuadCone-v1", seeds, **kwargs).summary
            points.append({"value": value, "env_kwargs": kwargs, "success_rate": s["success_rate"],
                           "survived_rate": s["survived_rate"], "return_mean": s["return_mean"],
                           "pos_rms_mean": s["pos_rms_mean"], "max_tilt_mean": s["max_tilt_mean"]})
            print(f"sweep {part:8s} {value:<6g} success {100 * s['success_rate']:5.1f} %", flush=True)
        breaks = next((p["value"] for p in points if p["success_rate"] < BREAK_SUCCESS), None)
        sweeps.append({"part": part, "unit": SWEEP_UNITS[part], "env_id": "QuadCone-v1", "points": points,
                       "breaks_at": breaks, "command": row_command(args.episodes, sweep=part, design=args.design)})
    weights = ("Bryson's weights, x_max = (" + ", ".join(f"{v:g}" for v in lqr.STATE_SCALES) + ") over "
               + ", ".join(f"{name} ({n})" for name, n in lqr.STATE_BLOCKS) + " and u_max = ("
               + ", ".join(f"{v:g}" for v in lqr.INPUT_SCALES) + ") over the cone rates (4) and the rotor rates (4); "
               "the discrete gain at the env's control step"
               + ("; for each episode's motor time constants, predicting across its loop latency, with integral "
                  f"action (x_max of the position error's integral {AWARE_INTEGRAL:g} m·s)"
                  if args.design == "aware" else ""))
    result_json = {
        "protocol": "EVALUATION.md", "controller": controller, "design": weights,
        "seeds": [seeds[0], seeds[-1]], "episodes": args.episodes, "success_distance_m": SUCCESS_DISTANCE,
        "command": " ".join(shlex.quote(a) for a in ["python", *sys.argv]),
        "compare": str(args.compare) if robust else None, "compare_command": robust_command,
        "rows": out_rows, "sweeps": sweeps,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    artifacts.atomic_write_json(args.out / f"{stem}.json", result_json)
    text = markdown(result_json)
    artifacts.atomic_write_text(args.out / f"{stem}.md", text)
    print()
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
