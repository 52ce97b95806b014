"""The robustness suite (EVALUATION.md, "Robustness rows"): ``QuadCone-v1`` (or a task past hover,
``QuadConeTrack-v1``: ``--env-id``), every fault pattern of `quadcone_gym.scenarios.PATTERNS` under every
condition of `scenarios.CONDITIONS`, and sweeps of one realism part each to the first value where success falls
below 50 %; its rows, reports and plot (``train/evaluate.py --suite``).

On the tracking task the hover policy ``robust`` is a reference row: it flies on the entries of the
observation it was trained on (v1's, with the position error to r(t), and its action history), without the
reference's velocity and preview (`ColumnsPolicy`).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from quadcone_gym import _core, artifacts, scenarios
from quadcone_gym._cli import file_error
from quadcone_gym.envs import ENV_PRESETS, OBSERVATION_KEYWORDS, shared_columns

from ..protocol import FIRST_SEED, N_EPISODES, SUCCESS_DISTANCE, overlaps_protocol, seed_span
from .policies import NAMED_POLICIES, ColumnsPolicy, Policy, PPOPolicy
from .report import display_path, refill, save_png, training_record
from .runner import Episode, episode_dict, evaluate_batched, summarize

SUITE_ENV_ID = "QuadCone-v1"
#: The envs the suite runs, each with its controllers (the first is the task's own policy).
SUITE_TASKS: dict[str, tuple[str, ...]] = {
    SUITE_ENV_ID: ("robust", "v0_rotor_loss", "open_loop"),
    "QuadConeTrack-v1": ("track", "robust", "open_loop"),
    "QuadConeLand-v1": ("land", "robust", "scripted_descent"),
}
SUITE_CONTROLLERS = tuple(dict.fromkeys(c for cs in SUITE_TASKS.values() for c in cs))
SUITE_MODELS = {"robust": Path("models/robust/model.zip"), "v0_rotor_loss": Path("models/rotor_loss/model.zip"),
                "track": Path("models/track/model.zip"), "land": Path("models/land/model.zip")}
#: The report of each env's own policy, whose block (and the README's) ``--readme`` refills.
SUITE_REPORTS = {SUITE_ENV_ID: Path("docs/robust_policy.md"), "QuadConeTrack-v1": Path("docs/tracking.md"),
                 "QuadConeLand-v1": Path("docs/landing.md")}
#: The env each trained controller flies as trained: its policy reads that env's observation.
CONTROLLER_ENV = {"robust": SUITE_ENV_ID, "v0_rotor_loss": SUITE_ENV_ID, "track": "QuadConeTrack-v1",
                  "land": "QuadConeLand-v1"}
#: Keyword arguments a controller needs beside the row's: the v0 policy reads v0's observation layout.
CONTROLLER_KWARGS: dict[str, dict[str, Any]] = {"v0_rotor_loss": {"observation": "v0"}}


def controller_kwargs(controller: str, models: dict[str, Path]) -> dict[str, Any]:
    """The keyword arguments a controller's rows add to the row's: `CONTROLLER_KWARGS`, over the observation
    keywords its training record gives (`OBSERVATION_KEYWORDS`)."""
    trained: dict[str, Any] = {}
    if controller in models and models[controller].is_file():
        _, recorded = artifacts.trained_env(models[controller])
        trained = {k: recorded[k] for k in OBSERVATION_KEYWORDS if k in recorded}
    return {**trained, **CONTROLLER_KWARGS.get(controller, {})}
#: Sweeps of one realism part over v1's defaults (every other part as in v1), to find where a policy
#: breaks: the values of each part (`sweep_kwargs` turns one into keyword arguments, `SWEEP_UNITS` names
#: their unit).
SWEEP_VALUES: dict[str, tuple[float, ...]] = {
    "lag": (0.05, 0.075, 0.1, 0.15, 0.2, 0.3),
    "noise": (1.0, 1.5, 2.0, 3.0, 5.0, 8.0),
    "model": (0.15, 0.225, 0.3, 0.4, 0.5),
    "latency": (0.03, 0.045, 0.06, 0.075, 0.09, 0.12),
}
SWEEP_UNITS = {"lag": "motor time constant [s]", "noise": "sensor noise and bias [x v1]",
               "model": "randomisation half-width r of mass, inertia, k_f, k_m",
               "latency": "loop latency [s], 1/3 observation and 2/3 actuation delay"}
BREAK_SUCCESS = 0.5


def suite_target(pattern: str, condition: str) -> float:
    """The success target of one row: 99 % without faults and 95 % with at v1's defaults, 90 % at the
    training bounds, 80 % beyond them."""
    if condition in ("defaults", "latency_drawn"):
        return 0.99 if pattern == "none" else 0.95
    return 0.80 if scenarios.beyond_training(condition) else 0.90


def sweep_kwargs(part: str, value: float) -> dict[str, Any]:
    """v1's defaults with one part set to a sweep value (see `SWEEP_VALUES`)."""
    if part == "lag":
        return {"motor_tau_range": [value, value]}
    if part == "noise":
        return scenarios.part_at("noise", value)
    if part == "model":
        return {f"randomize_{name}": value for name in ("mass", "inertia", "k_f", "k_m")}
    if part == "latency":
        return scenarios.latency(value / 3, 2 * value / 3)
    raise ValueError(f"part must be one of {', '.join(SWEEP_VALUES)}, got {part!r}")


def suite_policy(controller: str, models: dict[str, Path], normalization: bool = True,
                 env_id: str = SUITE_ENV_ID) -> Policy:
    """The controller as the suite flies it on ``env_id``: a trained one on the observation it was trained on."""
    if controller in NAMED_POLICIES:
        return NAMED_POLICIES[controller]
    own = CONTROLLER_ENV[controller]
    kwargs = {**ENV_PRESETS[own], **controller_kwargs(controller, models)}
    policy = PPOPolicy(models[controller], normalization=normalization, env_kwargs=kwargs, rowwise=False)
    if own == env_id:
        return policy
    # A hover policy on a task past hover: the entries of the task's observation that the hover observation has.
    task_kwargs = {**ENV_PRESETS[env_id], **controller_kwargs(controller, models)}
    return ColumnsPolicy(policy, shared_columns(task_kwargs, kwargs))


def suite_command(controller: str, models: dict[str, Path], episodes: int, *, pattern: str | None = None,
                  condition: str | None = None, sweep: str | None = None, env_id: str = SUITE_ENV_ID) -> str:
    """The command that reproduces one row (or one sweep) of the suite alone."""
    cmd = ["python", "train/evaluate.py", "--suite", *(["--env-id", env_id] if env_id != SUITE_ENV_ID else []),
           "--controllers", controller]
    if pattern is not None:
        cmd += ["--patterns", pattern, "--conditions", str(condition), "--sweeps", "none"]
    else:
        cmd += ["--conditions", "none", "--sweeps", str(sweep)]
    if controller in models and models[controller] != SUITE_MODELS.get(controller):
        cmd += ["--model", f"{controller}={models[controller]}"]
    if episodes != N_EPISODES:
        cmd += ["--episodes", str(episodes)]
    cmd += ["--out", "runs/eval"]
    return " ".join(shlex.quote(c) for c in cmd)


def episode_columns(episodes: list[Episode]) -> dict[str, list[Any]]:
    """A row's episode records as one list per field, floats to 6 significant digits (the suite's
    results.json keeps them for the robust policy's rows only, to stay small); a field some episodes lack
    (the landing task's ``touchdown``) is None in theirs."""
    def short(v: Any) -> Any:
        if isinstance(v, dict):
            return {k: short(x) for k, x in v.items()}
        return float(f"{v:.6g}") if isinstance(v, float) else v

    records = [episode_dict(e) for e in episodes]
    keys = dict.fromkeys(k for r in records for k in r)
    return {k: [short(r.get(k)) for r in records] for k in keys}


def parse_models(items: Iterable[str], parser: argparse.ArgumentParser,
                 names: Iterable[str] = SUITE_MODELS) -> dict[str, Path]:
    """`SUITE_MODELS` with the ``--model NAME=PATH`` items over it; an item whose NAME is not among ``names`` (or
    without ``=``) is a usage error naming it."""
    allowed = tuple(names)
    models = dict(SUITE_MODELS)
    for item in items:
        name, sep, path = item.partition("=")
        if not sep or not path or name not in allowed:
            parser.error(f"--model expects NAME=PATH with NAME in {', '.join(allowed)}, got {item!r}")
        models[name] = Path(path)
    return models


def run_suite(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    models = parse_models(args.model, parser)
    env_id = args.env_id
    allowed_controllers = SUITE_TASKS[env_id]
    controllers = [c for c in args.controllers if c in allowed_controllers]
    if controllers != list(args.controllers):
        parser.error(f"--suite: --controllers on {env_id} must be among {', '.join(allowed_controllers)}, got "
                     f"{' '.join(args.controllers)}")
    conditions = [] if args.conditions == ["none"] else list(args.conditions)
    patterns = list(args.patterns) if conditions else []
    for what, given, allowed in (("--patterns", patterns, scenarios.PATTERNS),
                                 ("--conditions", conditions, scenarios.CONDITIONS),
                                 ("--sweeps", [s for s in args.sweeps if s != "none"], tuple(SWEEP_VALUES))):
        bad = [g for g in given if g not in allowed]
        if bad:
            parser.error(f"{what}: {', '.join(bad)} not among {', '.join(allowed)}")
    sweeps = [s for s in args.sweeps if s != "none"]
    policies: dict[str, Policy] = {}
    extra: dict[str, dict[str, Any]] = {}
    for c in controllers:
        if c in models and not models[c].is_file():
            file_error(parser, f"--model: no trained policy for {c} at {models[c]}")
        try:
            policies[c] = suite_policy(c, models, not args.no_normalization, env_id)
            extra[c] = controller_kwargs(c, models)
            if c in models:
                training_record(models[c])
        except artifacts.MissingStatisticsError as exc:
            file_error(parser, f"--model: {exc}; pass --no-normalization to evaluate it on raw observations")
        except artifacts.ArtifactError as exc:
            file_error(parser, f"--model: {exc}")
    if args.first_seed != FIRST_SEED and overlaps_protocol(args.first_seed, args.episodes):
        parser.error(f"--first-seed: development seeds {args.first_seed}.. must not overlap the protocol's "
                     f"{seed_span()}")
    seeds = list(range(args.first_seed, args.first_seed + args.episodes))
    command = " ".join(shlex.quote(a) for a in ["python", *sys.argv])
    rows: list[dict[str, Any]] = []
    # The episodes' records are kept for the robust policy's rows and those of the landing policy (its
    # touchdowns make the report's scatter plot).
    keep_episodes = {"robust", "land"}
    for c in controllers:
        for pattern in patterns:
            for cond in conditions:
                start = time.time()
                kwargs = {**scenarios.pattern(pattern), **scenarios.condition(cond), **extra[c]}
                episodes, _ = evaluate_batched(None, policies[c], seeds, env_id=env_id, env_kwargs=kwargs)
                row = {"controller": c, "pattern": pattern, "condition": cond,
                       "beyond_training": scenarios.beyond_training(cond), "target": suite_target(pattern, cond),
                       **summarize(episodes), "env_kwargs": kwargs,
                       "command": suite_command(c, models, args.episodes, pattern=pattern, condition=cond,
                                                env_id=env_id),
                       "wall_time_s": round(time.time() - start, 1),
                       **({"episodes": episode_columns(episodes)} if c in keep_episodes else {})}
                rows.append(row)
                landing = (f"  touchdown {row['touchdown_vertical_speed_mean']:.2f} m/s"
                           if "touchdown_vertical_speed_mean" in row else "")
                print(f"{c:14s} {pattern:15s} {cond:11s} success {100 * row['success_rate']:5.1f} %  "
                      f"return {row['return_mean']:7.1f}  pos_rms {row['pos_rms_mean']:.3f} m{landing} "
                      f"({row['wall_time_s']:.0f} s)", flush=True)
    sweep_rows: list[dict[str, Any]] = []
    for c in controllers:
        for part in sweeps:
            points: list[dict[str, Any]] = []
            for value in SWEEP_VALUES[part]:
                kwargs = {**sweep_kwargs(part, value), **extra[c]}
                episodes, _ = evaluate_batched(None, policies[c], seeds, env_id=env_id, env_kwargs=kwargs)
                points.append({"value": value, **summarize(episodes), "env_kwargs": kwargs})
                print(f"{c:14s} sweep {part:6s} {value:<6g} success {100 * points[-1]['success_rate']:5.1f} %",
                      flush=True)
            breaks = next((p["value"] for p in points if p["success_rate"] < BREAK_SUCCESS), None)
            sweep_rows.append({"controller": c, "part": part, "unit": SWEEP_UNITS[part], "points": points,
                               "breaks_at": breaks,
                               "command": suite_command(c, models, args.episodes, sweep=part, env_id=env_id)})
    result = {
        "protocol": "EVALUATION.md (robustness rows)", "env_id": env_id, "seeds": [seeds[0], seeds[-1]],
        "episodes": args.episodes, "success_distance_m": SUCCESS_DISTANCE, "command": command,
        "models": {c: display_path(models[c]) for c in controllers if c in models},
        "training": {c: training_record(models[c]) for c in controllers if c in models},
        "conditions": {c: scenarios.condition(c) for c in conditions},
        "patterns": {p: scenarios.pattern(p) for p in patterns},
        "rows": rows, "sweeps": sweep_rows,
    }
    artifacts.atomic_write_json(args.out / "results.json", result, indent=None)
    text = suite_markdown(result)
    artifacts.atomic_write_text(args.out / "results.md", text)
    summary = suite_summary(result, args.out)
    artifacts.atomic_write_text(args.out / "summary.md", summary)
    targets = suite_targets(result)
    artifacts.atomic_write_text(args.out / "targets.md", targets)
    if sweep_rows:
        plot_sweeps(sweep_rows, args.out / "sweeps.png")
    if args.readme:
        report = SUITE_REPORTS[env_id]
        for doc in (Path("README.md"), report):
            refill(doc, display_path(args.out / "summary.md"), summary)
        refill(report, display_path(args.out / "targets.md"), targets)
    print()
    print(text)
    return 0


def own_controller(result: dict[str, Any]) -> str:
    """The policy of the suite's env (the first of its controllers): ``robust`` on hover, ``track`` on tracking."""
    return SUITE_TASKS.get(result["env_id"], ("robust",))[0]


def suite_summary(result: dict[str, Any], out_dir: Path) -> str:
    """The README's block: the env's own policy's success matrix, every controller's success over all
    patterns per condition, and where each breaks."""
    rows, sweeps = result["rows"], result["sweeps"]
    own = own_controller(result)
    lines = [f"`{result['command']}`: {result['env_id']}, reset seeds {result['seeds'][0]}-{result['seeds'][1]} per "
             f"row; full report with every row's command: `{display_path(out_dir / 'results.md')}`.\n"]
    if any(r["controller"] == own for r in rows):
        lines.append(f"\nSuccess [%] of the {own} policy (`" + result["models"].get(own, "?") + "`); bold: below "
                     "target; †: beyond the training ranges.\n\n" + suite_matrix(rows, own))
    if any(r["controller"] == own and "touchdown_vertical_speed_mean" in r for r in rows):
        lines.append(f"\nMean touchdown vertical speed [m/s] of the {own} policy (target ≤ 0.3; the landed rule's "
                     "limit is 0.5):\n\n" + suite_matrix(rows, own, "touchdown_vertical_speed_mean"))
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    conditions = list(dict.fromkeys(r["condition"] for r in rows))
    if len(controllers) > 1:
        head = " | ".join(c + (" †" if scenarios.beyond_training(c) else "") for c in conditions)
        lines.append("\nMean success [%] over the fault patterns, per controller, and the mean |Δa| per step at "
                     "v1's defaults:\n\n"
                     f"| controller | {head} | mean abs(Δa) |\n|---|" + "---|" * (len(conditions) + 1) + "\n")
        for c in controllers:
            mine = [r for r in rows if r["controller"] == c]
            cells = [pct(float(np.mean([r["success_rate"] for r in mine if r["condition"] == k]))) for k in conditions]
            rate = [r["action_rate_mean"] for r in mine if r["condition"] == "defaults" and "action_rate_mean" in r]
            rate_text = f"{np.mean(rate):.3f}" if rate else "-"
            lines.append(f"| {c} | " + " | ".join(cells) + f" | {rate_text} |\n")
    if sweeps:
        parts = list(dict.fromkeys(s["part"] for s in sweeps))
        lines.append("\nWhere each breaks (first swept value with success below 50 %; v1's fault patterns, every other "
                     "part as in v1):\n\n| controller | " + " | ".join(f"{p} ({SWEEP_UNITS[p]})" for p in parts)
                     + " |\n|---|" + "---|" * len(parts) + "\n")
        for c in dict.fromkeys(s["controller"] for s in sweeps):
            cells = []
            for part in parts:
                sw = next((s for s in sweeps if s["controller"] == c and s["part"] == part), None)
                if sw is None:
                    cells.append("")
                elif sw["breaks_at"] is None:
                    cells.append(f"> {sw['points'][-1]['value']:g}")
                else:
                    cells.append(f"{sw['breaks_at']:g}")
            lines.append(f"| {c} | " + " | ".join(cells) + " |\n")
    return "".join(lines)


def suite_targets(result: dict[str, Any]) -> str:
    """The env's own policy's rows (the robust policy's, on hover) against the targets: per group of rows its
    worst row and whether every row of the group meets its target (targets hold on the full protocol only)."""
    own = own_controller(result)
    rows = [r for r in result["rows"] if r["controller"] == own]
    # (group, target, condition, whether the no-fault row belongs to it)
    groups: list[tuple[str, str, str, bool | None]] = [
        ("v1 defaults, no fault", "≥ 99 %", "defaults", True),
        ("v1 defaults, every fault pattern", "≥ 95 % each", "defaults", False),
        ("v1 defaults with latency drawn in 0-30 ms, no fault", "≥ 99 %", "latency_drawn", True),
        ("v1 defaults with latency drawn in 0-30 ms, every fault pattern", "≥ 95 % each", "latency_drawn", False),
        *((f"{part} alone at its training bound", "≥ 90 % each", part, None) for part in scenarios.PARTS),
        ("everything together at the bounds", "≥ 90 % each", "all", None),
        *((f"{c} †", "≥ 80 % each", c, None) for c in scenarios.CONDITIONS if scenarios.beyond_training(c)),
    ]
    lines = [f"| rows ({own} policy) | target | worst row | rows below target | met |", "|---|---|---|---|---|"]
    for name, target, cond, no_fault in groups:
        mine = [r for r in rows
                if r["condition"] == cond and (no_fault is None or (r["pattern"] == "none") == no_fault)]
        if not mine:
            continue
        worst = min(mine, key=lambda r: r["success_rate"])
        below = [r for r in mine if r["success_rate"] < r["target"]]
        met = not below and result["episodes"] == N_EPISODES
        below_text = ", ".join(f"{r['pattern']} ({pct(r['success_rate'])} %)" for r in below) or "none"
        lines.append(f"| {name} | {target} | {worst['pattern']}: {pct(worst['success_rate'])} % | {below_text} "
                     f"| {'yes' if met else '**no**'} |")
    return "\n".join(lines) + "\n"


def pct(x: float) -> str:
    return f"{100 * x:.0f}"


def suite_matrix(rows: list[dict[str, Any]], controller: str, key: str = "success_rate") -> str:
    """Success [%] of one controller, fault patterns down, conditions across; a row below its target in
    bold, conditions beyond the training ranges marked †. With another ``key``: that figure of each row (two
    decimals), unmarked."""
    mine = [r for r in rows if r["controller"] == controller]
    patterns = list(dict.fromkeys(r["pattern"] for r in mine))
    conditions = list(dict.fromkeys(r["condition"] for r in mine))
    head = [c + (" †" if scenarios.beyond_training(c) else "") for c in conditions]
    lines = ["| pattern | " + " | ".join(head) + " |", "|---|" + "---|" * len(conditions)]
    for p in patterns:
        cells = []
        for c in conditions:
            r = next((r for r in mine if r["pattern"] == p and r["condition"] == c), None)
            if r is None:
                cells.append("")
                continue
            if key != "success_rate":
                cells.append(f"{r[key]:.2f}" if key in r else "-")
                continue
            cell = pct(r["success_rate"])
            cells.append(f"**{cell}**" if r["success_rate"] < r["target"] else cell)
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def suite_markdown(result: dict[str, Any]) -> str:
    rows, sweeps = result["rows"], result["sweeps"]
    out = [f"Generated by `{result['command']}`: {result['env_id']}, {result['episodes']} episodes per row, reset "
           f"seeds {result['seeds'][0]}-{result['seeds'][1]}, success as in EVALUATION.md.\n"]
    for c in dict.fromkeys(r["controller"] for r in rows):
        model = result["models"].get(c)
        out.append(f"\n### Success [%]: {c}" + (f" (`{model}`)" if model else "") + "\n\n"
                   "Bold: below the row's target (99 % without faults and 95 % with at v1's defaults, 90 % at "
                   "the training bounds, 80 % beyond them, marked †).\n\n" + suite_matrix(rows, c))
    if sweeps:
        out.append(f"\n### Where it breaks (first swept value with success below {pct(BREAK_SUCCESS)} %; "
                   "v1's fault patterns and every other part as in v1)\n\n"
                   "| controller | part | values (success %) | breaks at | command |\n|---|---|---|---|---|\n")
        for s in sweeps:
            pts = ", ".join(f"{p['value']:g} ({pct(p['success_rate'])})" for p in s["points"])
            br = f"{s['breaks_at']:g}" if s["breaks_at"] is not None else f"> {s['points'][-1]['value']:g}"
            out.append(f"| {s['controller']} | {s['part']}: {s['unit']} | {pts} | {br} | `{s['command']}` |\n")
    if result["conditions"]:
        out.append("\n### Conditions (keyword arguments over the v1 preset)\n\n| condition | keyword arguments |\n"
                   "|---|---|\n")
        for name, kw in result["conditions"].items():
            out.append(f"| {name}{' †' if scenarios.beyond_training(name) else ''} | "
                       f"`{scenarios.describe(kw) or '(v1 as it is)'}` |\n")
    if rows:
        # The tracking task's rows: pos_rms is EVALUATION.md's track_rms, and track_tilt follows max_tilt.
        tracks = any("track_tilt_mean" in r for r in rows)
        tilt_head, tilt_rule = (" track_tilt [deg] |", "---|") if tracks else ("", "")
        # The landing task's rows: the touchdown's mean vertical speed, and how the others ended.
        lands = any("touchdown_rate" in r for r in rows)
        if lands:
            tilt_head, tilt_rule = " touchdown v_z [m/s] | not landed |", "---|---|"
        out.append("\n### Rows\n\n| controller | pattern | condition | success | target | return (mean ± std) "
                   f"| pos_rms [m] | max_tilt [deg] |{tilt_head} command |\n|---|---|---|---|---|---|---|---|"
                   f"{tilt_rule}---|\n")
        for r in rows:
            tilt = f" {r.get('track_tilt_mean', float('nan')):.2f} |" if tracks else ""
            if lands:
                causes = ", ".join(f"{o} {pct(r[o + '_rate'])} %" for o in _core.OUTCOMES[2:] if r.get(o + "_rate"))
                tilt = f" {r.get('touchdown_vertical_speed_mean', float('nan')):.2f} | {causes or '-'} |"
            out.append(f"| {r['controller']} | {r['pattern']} | {r['condition']} | {pct(r['success_rate'])} % "
                       f"| {pct(r['target'])} % | {r['return_mean']:.1f} ± {r['return_std']:.1f} "
                       f"| {r['pos_rms_mean']:.3f} | {r['max_tilt_mean']:.1f} |{tilt} `{r['command']}` |\n")
    return "".join(out)


def plot_sweeps(sweeps: list[dict[str, Any]], path: Path) -> None:
    """Success against each swept part, one panel per part, one line per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    parts = list(dict.fromkeys(s["part"] for s in sweeps))
    fig, axes = plt.subplots(1, len(parts), figsize=(4.5 * len(parts), 3.6), squeeze=False)
    for ax, part in zip(axes[0], parts, strict=True):
        for s in (s for s in sweeps if s["part"] == part):
            ax.plot([p["value"] for p in s["points"]], [100 * p["success_rate"] for p in s["points"]], "o-",
                    label=s["controller"])
        ax.axhline(100 * BREAK_SUCCESS, color="k", lw=0.6, ls=":")
        ax.set_xlabel(next(s["unit"] for s in sweeps if s["part"] == part))
        ax.set_ylabel("success [%]")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    save_png(fig, path)


