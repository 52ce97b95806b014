"""The hover evaluation's reports (EVALUATION.md): the rows' commands, the tables of ``results.md``, the
README and the report template, the trajectory plots, and `refill` (the blocks of a Markdown file that quote
a generated file). matplotlib is imported by the functions that draw.
"""

from __future__ import annotations

import io
import os
import re
import shlex
from pathlib import Path
from typing import Any

import numpy as np

from quadcone_gym import _core, artifacts

from ..protocol import N_EPISODES, SUCCESS_DISTANCE
from .runner import Trace

MODES = tuple(_core.MODES)
#: The hover rows' controllers: the trained policy of the mode, the paper's open-loop inputs, the zero action.
CONTROLLERS = ("ppo", "open_loop", "zero")
#: Project targets on seeds 1000-1099 for the PPO rows: minimum success rate, maximum mean pos_rms [m].
TARGETS: dict[str, tuple[float, float | None]] = {
    "healthy": (0.99, 0.05),
    "rotor_loss": (0.90, None),
    "fault_injection": (0.80, None),
}


def row_command(mode: str, controller: str, model: str | None, episodes: int, normalization: bool = True) -> str:
    """The command that reproduces one row on its own (written to runs/eval, not over docs/results)."""
    cmd = ["python", "train/evaluate.py", "--modes", mode, "--controllers", controller]
    if controller == "ppo" and model is not None and model != f"models/{mode}/model.zip":
        cmd += ["--model", f"{mode}={model}"]
    if controller == "ppo" and not normalization:
        cmd += ["--no-normalization"]
    if episodes != N_EPISODES:
        cmd += ["--episodes", str(episodes)]
    cmd += ["--out", "runs/eval"]
    return " ".join(shlex.quote(c) for c in cmd)


def training_record(model_path: Path) -> dict[str, Any] | None:
    """The ``training.json`` beside a policy file, None without one (`artifacts.read_record`: an error naming
    it when it cannot be read)."""
    for name in ("training.json", "TRAINING.json"):
        p = model_path.parent / name
        if p.exists():
            return artifacts.read_record(p)
    return None


def display_path(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def markdown_table(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| mode | controller | return (mean ± std) | success | survived | pos_rms [m] | max_tilt [deg] "
        "| command |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['mode']} | {r['controller']} | {r['return_mean']:.1f} ± {r['return_std']:.1f} "
            f"| {100 * r['success_rate']:.0f} % | {100 * r['survived_rate']:.0f} % "
            f"| {r['pos_rms_mean']:.3f} | {r['max_tilt_mean']:.1f} | `{r['command']}` |"
        )
    return "\n".join(lines) + "\n"


#: The README's results table: its modes in order, and the equations of each mode's open-loop inputs.
README_MODES = ("rotor_loss", "fault_injection", "healthy")
OPEN_LOOP_EQUATIONS = {"rotor_loss": "eq. 30-33", "fault_injection": "eq. 28-33", "healthy": "eq. 28-29"}


def readme_table(rows: list[dict[str, Any]]) -> str:
    """The README's results table: the PPO and open-loop rows of each mode."""
    lines = ["| mode | controller | return (mean ± std) | success | pos_rms [m] | max_tilt [deg] |",
             "|---|---|---|---|---|---|"]
    for mode in README_MODES:
        for controller in ("ppo", "open_loop"):
            r = next((r for r in rows if r["mode"] == mode and r["controller"] == controller), None)
            if r is None:
                continue
            name = "PPO" if controller == "ppo" else f"open loop ({OPEN_LOOP_EQUATIONS[mode]})"
            lines.append(f"| {mode} | {name} | {r['return_mean']:.1f} ± {r['return_std']:.1f} "
                         f"| {100 * r['success_rate']:.0f} % | {r['pos_rms_mean']:.3f} | {r['max_tilt_mean']:.1f} |")
    return "\n".join(lines) + "\n"


def targets_table(rows: list[dict[str, Any]], episodes: int) -> str:
    """The PPO rows against the project's targets, with the open-loop success beside them."""
    lines = ["| mode | target | PPO measured | open-loop success | met |", "|---|---|---|---|---|"]
    for mode, (min_success, max_rms) in TARGETS.items():
        ppo = next((r for r in rows if r["mode"] == mode and r["controller"] == "ppo"), None)
        if ppo is None:
            continue
        ol = next((r for r in rows if r["mode"] == mode and r["controller"] == "open_loop"), None)
        target = f"success ≥ {100 * min_success:.0f} %"
        measured = f"success {100 * ppo['success_rate']:.0f} %"
        met = ppo["success_rate"] >= min_success
        if max_rms is not None:
            target += f", pos_rms ≤ {max_rms:.2f} m"
            measured += f", pos_rms {ppo['pos_rms_mean']:.3f} m"
            met = met and ppo["pos_rms_mean"] <= max_rms
        if episodes != N_EPISODES:
            met = False  # the targets are defined on the full protocol only
        ol_text = f"{100 * ol['success_rate']:.0f} %" if ol is not None else "-"
        lines.append(f"| {mode} | {target} | {measured} | {ol_text} | {'yes' if met else '**no**'} |")
    return "\n".join(lines) + "\n"


def models_table(rows: list[dict[str, Any]]) -> str:
    """Where each PPO row's model came from (its training.json)."""
    lines = ["| mode | model | trained by | steps | wall time |", "|---|---|---|---|---|"]
    for r in rows:
        if r["controller"] != "ppo":
            continue
        rec = training_record(Path(r["model"])) or {}
        cmds = rec.get("commands") or ([rec["command"]] if "command" in rec else [])
        trained = "<br>".join(f"`{c}`" for c in cmds) or "unknown"
        steps = rec.get("total_timesteps", rec.get("timesteps", "?"))
        wall = rec.get("total_wall_time_s", rec.get("wall_time_s"))
        wall_text = f"{wall / 60:.1f} min" if isinstance(wall, (int, float)) else "?"
        lines.append(f"| {r['mode']} | `{r['model']}` | {trained} | {steps} | {wall_text} |")
    return "\n".join(lines) + "\n"


def write_report(path: Path, template: Path, result: dict[str, Any], out_dir: Path) -> None:
    """Fills the report template's ``{{...}}`` fields from this evaluation."""
    rel = Path(os.path.relpath(out_dir.resolve(), path.resolve().parent))
    plots = "\n".join(f"![trajectories, {mode}]({(rel / name).as_posix()})\n"
                      for mode, name in result["plots"].items())
    fields = {
        "command": result["command"],
        "episodes": str(result["episodes"]),
        "seeds": f"{result['seeds'][0]}-{result['seeds'][1]}",
        "table": markdown_table(result["rows"]),
        "targets": targets_table(result["rows"], result["episodes"]),
        "models": models_table(result["rows"]),
        "plots": plots,
        "json": (rel / "results.json").as_posix(),
    }
    text = template.read_text()
    for key, value in fields.items():
        text = text.replace("{{" + key + "}}", value.rstrip("\n"))
    path.parent.mkdir(parents=True, exist_ok=True)
    artifacts.atomic_write_text(path, text)


def save_png(fig: Any, path: Path) -> None:
    """Writes a matplotlib figure as a PNG atomically and closes it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    artifacts.atomic_write_bytes(path, buf.getvalue())


def plot_traces(mode: str, traces: dict[str, dict[int, Trace]], path: Path) -> None:
    """Distance to target, tilt and applied motor rates against time for a few episodes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    controllers = [c for c in CONTROLLERS if c in traces and traces[c]]
    fig, axes = plt.subplots(3, len(controllers), figsize=(5.0 * len(controllers), 8.5), squeeze=False,
                             sharex=True)
    for j, c in enumerate(controllers):
        ax_d, ax_t, ax_r = axes[:, j]
        for seed, tr in sorted(traces[c].items()):
            ax_d.plot(tr.time, tr.distance, lw=1, label=f"seed {seed}")
            ax_t.plot(tr.time, tr.tilt, lw=1, label=f"seed {seed}")
        first_seed = min(traces[c])
        tr = traces[c][first_seed]
        rates = np.asarray(tr.rates)
        for k in range(4):
            ax_r.plot(tr.time, rates[:, k], lw=0.8, label=f"cone {k + 1}")
        for k in range(4):
            ax_r.plot(tr.time, rates[:, 4 + k], lw=0.8, ls="--", label=f"rotor {k + 1}")
        ax_d.axhline(SUCCESS_DISTANCE, color="k", lw=0.6, ls=":")
        ax_d.set_title(f"{mode}: {c}")
        ax_d.set_ylabel("distance to target [m]")
        ax_t.set_ylabel("tilt [deg]")
        ax_r.set_ylabel(f"applied rates, seed {first_seed} [rad/s]")
        ax_r.set_xlabel("time [s]")
        ax_d.legend(fontsize=7)
        ax_r.legend(fontsize=6, ncol=2)
        for ax in (ax_d, ax_t, ax_r):
            ax.grid(alpha=0.3)
    save_png(fig, path)




def refill(doc: Path, source: str, content: str) -> None:
    """Replace every block of ``doc`` that quotes ``source`` with ``content``.

    A quoted block is written as ``<!-- begin FILE -->``, the quoted text, ``<!-- end FILE -->``, where FILE is
    the generated file's path from the repository root (``bench/results.md``). The scripts that write FILE
    call `refill` so that the README never holds a stale copy; ``tests/test_readme.py`` checks that it does
    not."""
    text = doc.read_text(encoding="utf-8")
    name = re.escape(source)
    pattern = re.compile(rf"(<!-- begin {name} -->\n)(?:.*?\n)?(<!-- end {name} -->)", re.S)
    new, count = pattern.subn(lambda m: m.group(1) + content.strip("\n") + "\n" + m.group(2), text)
    if count == 0:
        raise SystemExit(f"{doc} has no block quoting {source} (<!-- begin {source} --> ... <!-- end {source} -->)")
    doc.write_text(new, encoding="utf-8")


def write_quoted(lines: list[str], out: Path, default: Path, doc: Path) -> None:
    """Writes ``lines`` to ``out`` (a generated table) and, when ``out`` is its ``default`` place, refills the
    copy of it that ``doc`` quotes (`refill`); a table written elsewhere is left unquoted."""
    out.parent.mkdir(parents=True, exist_ok=True)
    text = "\n".join(lines) + "\n"
    out.write_text(text, encoding="utf-8")
    if out == default:
        refill(doc, str(default), text)
    print(f"wrote {out}")
