"""``train/evaluate.py``'s command line: the hover rows of ``QuadCone-v0`` (every mode x every controller) and,
with ``--suite``, the robustness suite (`quadcone_gym.evaluation.suite`). The script's docstring is its
``--help`` text.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from quadcone_gym import artifacts, scenarios
from quadcone_gym._cli import ArgumentParser, file_error, input_file, output_dir, output_file

from ..protocol import ENV_ID, FIRST_SEED, N_EPISODES, SUCCESS_DISTANCE, protocol_seeds, seed_span
from .policies import Policy, PPOPolicy, open_loop_policy, zero_policy
from .report import (
    CONTROLLERS,
    MODES,
    display_path,
    markdown_table,
    plot_traces,
    readme_table,
    row_command,
    targets_table,
    training_record,
    write_report,
)
from .runner import Trace, episode_dict, evaluate_mode, summarize
from .suite import SUITE_CONTROLLERS, SUITE_ENV_ID, SUITE_TASKS, SWEEP_VALUES, run_suite

#: The template of ``--report`` (``train/results_template.md`` of the source tree).
DEFAULT_TEMPLATE = Path(__file__).resolve().parents[2] / "train" / "results_template.md"


def parse_model_overrides(items: list[str]) -> dict[str, Path]:
    out: dict[str, Path] = {}
    for item in items:
        mode, sep, path = item.partition("=")
        if not sep or mode not in MODES:
            raise SystemExit(f"--model expects MODE=PATH with MODE in {', '.join(MODES)}, got {item!r}")
        out[mode] = Path(path)
    return out


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        description="Evaluate hover controllers on QuadCone-v0 by EVALUATION.md (seeds 1000, 1001, ...).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--modes", nargs="+", choices=MODES, default=list(MODES))
    p.add_argument("--controllers", nargs="+", choices=tuple(dict.fromkeys(CONTROLLERS + SUITE_CONTROLLERS)),
                   default=None,
                   help=f"controllers (default: {' '.join(CONTROLLERS)}; with --suite: "
                        f"{' '.join(SUITE_CONTROLLERS)})")
    p.add_argument("--suite", action="store_true",
                   help="the robustness suite on QuadCone-v1: --patterns x --conditions, and --sweeps; "
                        "--model takes NAME=PATH with NAME robust or v0_rotor_loss")
    p.add_argument("--env-id", choices=tuple(SUITE_TASKS), default=SUITE_ENV_ID,
                   help=f"--suite: the env of the rows (default {SUITE_ENV_ID}; QuadConeTrack-v1: the tracking task)")
    p.add_argument("--patterns", nargs="+", default=list(scenarios.PATTERNS),
                   help="--suite: fault patterns (quadcone_gym.scenarios.PATTERNS)")
    p.add_argument("--conditions", nargs="+", default=list(scenarios.CONDITIONS),
                   help="--suite: conditions (quadcone_gym.scenarios.CONDITIONS; 'none': no rows, sweeps only)")
    p.add_argument("--sweeps", nargs="+", default=list(SWEEP_VALUES),
                   help="--suite: parts swept to find where each controller breaks ('none': no sweeps)")
    p.add_argument("--readme", action="store_true",
                   help="--suite: refill the blocks of README.md and the env's report (docs/robust_policy.md, "
                        "docs/tracking.md) quoting <out>/summary.md (and, for hover, <out>/targets.md)")
    p.add_argument("--first-seed", type=int, default=FIRST_SEED,
                   help=f"--suite: first reset seed; the protocol's is {FIRST_SEED}, any other is for "
                        "development (choosing a training configuration), never reported")
    p.add_argument("--models-dir", type=Path, default=Path("models"),
                   help="trained policies as <models-dir>/<mode>/model.zip")
    p.add_argument("--model", action="append", default=[], metavar="MODE=PATH",
                   help="use this policy for MODE instead of <models-dir>/<mode>/model.zip (a model, best model "
                        "or checkpoint; its statistics are found by the naming rule)")
    p.add_argument("--no-normalization", action="store_true",
                   help="evaluate the PPO policies on raw observations, without their statistics (only for "
                        "policies trained without normalisation; by default missing statistics are an error)")
    p.add_argument("--episodes", type=int, default=N_EPISODES,
                   help=f"episodes per row, reset seeds {FIRST_SEED}, {FIRST_SEED + 1}, ... (the protocol "
                        f"reports {N_EPISODES}; fewer only for quick checks)")
    p.add_argument("--out", type=Path, default=Path("docs/results"), help="output directory")
    p.add_argument("--report", type=Path, default=None,
                   help="also write this Markdown report (e.g. docs/results.md) from --template")
    p.add_argument("--template", type=Path, default=DEFAULT_TEMPLATE, help="template of --report")
    p.add_argument("--plot-episodes", type=int, default=3,
                   help="episodes per controller drawn in the trajectory plots (0: no plots)")
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.suite and args.out == parser.get_default("out"):
        args.out = Path("docs/robust_policy")
    if args.controllers is None:
        args.controllers = list(SUITE_TASKS[args.env_id] if args.suite else CONTROLLERS)
    if not 1 <= args.episodes <= N_EPISODES:
        parser.error(f"--episodes must be in 1..{N_EPISODES} (reset seeds {seed_span()}), got {args.episodes}")
    if args.plot_episodes < 0:
        parser.error(f"--plot-episodes must be >= 0, got {args.plot_episodes}")
    if args.first_seed < 0:
        parser.error(f"--first-seed must be >= 0, got {args.first_seed}")
    output_dir(parser, "--out", args.out)
    if args.report is not None:
        output_file(parser, "--report", args.report)
        input_file(parser, "--template", args.template, "report template")
    if args.suite:
        return run_suite(args, parser)
    bad = [c for c in args.controllers if c not in CONTROLLERS]
    if bad:
        parser.error(f"--controllers: {', '.join(bad)} only with --suite (without it: {', '.join(CONTROLLERS)})")
    try:
        overrides = parse_model_overrides(args.model)
    except SystemExit as exc:
        parser.error(str(exc))
    policies: dict[str, PPOPolicy] = {}
    if "ppo" in args.controllers:
        for mode in args.modes:
            path = overrides.get(mode, args.models_dir / mode / "model.zip")
            which = "--model" if mode in overrides else "--models-dir"
            if not path.is_file():
                file_error(parser, f"{which}: no trained policy for {mode} at {path}")
            try:
                policies[mode] = PPOPolicy(path, normalization=not args.no_normalization)
                training_record(path)
            except artifacts.MissingStatisticsError as exc:
                file_error(parser, f"{which}: {exc}; pass --no-normalization to evaluate it on raw observations")
            except artifacts.ArtifactError as exc:
                file_error(parser, f"{which}: {exc}")
    seeds = protocol_seeds(args.episodes)
    trace_seeds = tuple(seeds[: args.plot_episodes])
    command = " ".join(shlex.quote(a) for a in ["python", *sys.argv])

    rows: list[dict[str, Any]] = []
    plots: dict[str, str] = {}
    for mode in args.modes:
        traces: dict[str, dict[int, Trace]] = {}
        for controller in args.controllers:
            start = time.time()
            extra: dict[str, Any] = {}
            model_str: str | None = None
            if controller == "ppo":
                model_path = overrides.get(mode, args.models_dir / mode / "model.zip")
                ppo = policies[mode]
                policy: Policy = ppo
                model_str = display_path(model_path)
                rec = training_record(model_path)
                extra = {
                    "model": model_str,
                    "vecnormalize": display_path(ppo.vecnormalize_file) if ppo.vecnormalize_file else None,
                    "training_command": rec.get("commands", rec.get("command")) if rec else None,
                }
            elif controller == "open_loop":
                policy = open_loop_policy
            else:
                policy = zero_policy
            episodes, traces[controller] = evaluate_mode(mode, policy, seeds, trace_seeds)
            row = {"mode": mode, "controller": controller, **summarize(episodes),
                   "command": row_command(mode, controller, model_str, args.episodes, not args.no_normalization),
                   **extra,
                   "wall_time_s": round(time.time() - start, 1),
                   "episodes": [episode_dict(e) for e in episodes]}
            rows.append(row)
            print(f"{mode:16s} {controller:10s} success {100 * row['success_rate']:5.1f} %  "
                  f"return {row['return_mean']:7.1f} ± {row['return_std']:6.1f}  "
                  f"pos_rms {row['pos_rms_mean']:.3f} m  max_tilt {row['max_tilt_mean']:5.1f} deg  "
                  f"({row['wall_time_s']:.0f} s)", flush=True)
        if trace_seeds:
            png = args.out / f"trajectories_{mode}.png"
            plot_traces(mode, traces, png)
            plots[mode] = png.name

    result = {
        "protocol": "EVALUATION.md",
        "env_id": ENV_ID,
        "env_kwargs": "defaults except mode",
        "seeds": [seeds[0], seeds[-1]],
        "episodes": args.episodes,
        "success_distance_m": SUCCESS_DISTANCE,
        "command": command,
        "plots": plots,
        "rows": rows,
    }
    artifacts.atomic_write_json(args.out / "results.json", result, indent=1)
    table = markdown_table(rows)
    artifacts.atomic_write_text(args.out / "results.md", f"Generated by `{command}`: {args.episodes} episodes per "
                                f"row, reset seeds {seeds[0]}-{seeds[-1]}.\n\n" + table)
    if args.report is not None:
        write_report(args.report, args.template, result, args.out)
    print()
    print(table)
    print(targets_table(rows, args.episodes))
    print("README table:\n")
    print(readme_table(rows))
    return 0

