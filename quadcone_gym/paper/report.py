"""The tables of the paper reproduction: ``results.csv`` (one row per number), ``results.md`` (the same
numbers as Markdown tables, with the checks), and the blocks of a document that quote ``results.md``
(`sync_doc`)."""

from __future__ import annotations

import csv
import re
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from .checks import checks
from .figures import _params

CSV_FILE = "results.csv"
MARKDOWN_FILE = "results.md"


def _rows(data: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """One CSV row per number (columns: see `_write_csv`)."""
    rows: list[dict[str, Any]] = []

    def row(fig: str, quantity: str, unit: str, simulator: float | None = None,
            closed_form: float | None = None, phi: float | None = None, mu: float | None = None) -> None:
        abs_err = rel_err = None
        if simulator is not None and closed_form is not None:
            abs_err = simulator - closed_form
            rel_err = abs_err / closed_form if closed_form != 0.0 else None
        rows.append({"figure": fig, "quantity": quantity, "phi": phi, "mu": mu, "simulator": simulator,
                     "closed_form": closed_form, "abs_error": abs_err, "rel_error": rel_err, "unit": unit})

    if "fig10" in data:
        d = data["fig10"]
        for i, phi in enumerate(d["phi"]):
            row("fig10", "varpi_1=varpi_3 (eq. 28, commanded)", "rad/s", closed_form=d["w13"][i], phi=phi)
            row("fig10", "varpi_2=varpi_4 (eq. 29, commanded)", "rad/s", closed_form=d["w24"][i], phi=phi)
            row("fig10", "max |a_z|", "m/s^2", d["abs_az"][i], 0.0, phi=phi)
            row("fig10", "max |a|", "m/s^2", d["accel_norm"][i], 0.0, phi=phi)
            row("fig10", "max |angular acceleration|", "rad/s^2", d["angular_accel_norm"][i], 0.0, phi=phi)
    if "fig11" in data:
        d = data["fig11"]
        for i, phi in enumerate(d["phi"]):
            row("fig11", "theta_dot_c", "rad/s", d["found"][i], d["closed_form"][i], phi=phi)
            row("fig11", "mean a_z at searched rate", "m/s^2", d["residual"][i], 0.0, phi=phi)
            row("fig11", "search iterations", "-", float(d["iterations"][i]), phi=phi)
    if "fig12" in data:
        d = data["fig12"]
        row("fig12", "cone rate used (searched)", "rad/s", d["cone_rate"], d["closed_form_rate"],
            phi=d["phi"])
        row("fig12", "PSD peak frequency", "Hz", d["peak_hz"], d["expected_hz"], phi=d["phi"])
        row("fig12", "max |a_z|", "m/s^2", d["max_abs_az"], d["amplitude_closed_form"], phi=d["phi"])
        row("fig12", "mean a_z over the record (not whole periods)", "m/s^2", d["mean_az"], 0.0, phi=d["phi"])
        row("fig12", "record length", "s", d["duration"], phi=d["phi"])
        row("fig12", "physics step", "s", d["dt"], phi=d["phi"])
        row("fig12", "PSD bin spacing (zero padded)", "Hz", d["resolution_hz"], phi=d["phi"])
    if "fig13" in data:
        d = data["fig13"]
        for i, phi in enumerate(d["phi"]):
            row("fig13", "theta_dot_c (searched)", "rad/s", d["rate"][i], phi=phi)
            row("fig13", "oscillation amplitude (fundamental)", "m/s^2", d["amplitude"][i],
                d["amplitude_closed_form"][i], phi=phi)
            row("fig13", "half peak-to-peak of a_z", "m/s^2", d["half_peak_to_peak"][i],
                d["amplitude_closed_form"][i], phi=phi)
            row("fig13", "oscillation power", "(m/s^2)^2", d["power"][i], d["power_closed_form"][i], phi=phi)
    if "fig14" in data:
        d = data["fig14"]
        for i, mu in enumerate(d["mu"]):
            row("fig14", "phi* = argmin C", "rad", d["phi"][i], mu=mu)
            row("fig14", "-R(phi*)", "m", d["minus_range"][i], mu=mu)
            row("fig14", "F_C(phi*)", "N", d["centripetal_force"][i], mu=mu)
    if "fig15" in data:
        d = data["fig15"]
        phi = d["phi"]
        row("fig15", "env rotor_rate_max", "rad/s", d["rotor_rate_max"], phi=phi)
        row("fig15", "env cone_rate_max", "rad/s", d["cone_rate_max"], phi=phi)
        row("fig15", "hover varpi_1=varpi_3", "rad/s", closed_form=d["hover_points"][0, 1], phi=phi)
        row("fig15", "hover varpi_2=varpi_4", "rad/s", closed_form=d["hover_points"][1, 1], phi=phi)
        row("fig15", "fault hover theta_dot_c", "rad/s", closed_form=d["fault_hover_point"][0], phi=phi)
        row("fig15", "max |env applied rate - documented mapping|", "rad/s", d["env_mapping_error"], phi=phi)
    return rows


def _fmt(x: Any, spec: str = ".6g") -> str:
    if x is None:
        return ""
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    return format(float(x), spec)


def _write_csv(path: str, rows: list[dict[str, Any]]) -> None:
    fields = ["figure", "quantity", "phi", "mu", "simulator", "closed_form", "abs_error", "rel_error", "unit"]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: (_fmt(v, ".12g") if k not in ("figure", "quantity", "unit") else v)
                        for k, v in r.items()})


def _table(header: Sequence[str], body: Iterable[Sequence[str]]) -> list[str]:
    """A Markdown table; a ``|`` inside a cell is escaped."""

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    lines = [line(header), "|" + "|".join("---" for _ in header) + "|"]
    lines += [line(r) for r in body]
    return lines + [""]


def _markdown(data: dict[str, dict[str, Any]], command: str, elapsed: float) -> str:
    lines = ["# Paper reproduction: numbers behind Figures 10-15", "",
             f"Generated by `{command}` in {elapsed:.1f} s (parameters of Fig. 9, g = "
             f"{_fmt(_params()['gravity'])} m/s²).", "", "## Checks", ""]
    lines += _table(["check", "measured", "limit", "result"],
                    ([c["check"], _fmt(c["value"], ".3g"), _fmt(c["limit"], ".3g"),
                      "pass" if c["passed"] else "**FAIL**"] for c in checks(data)))
    if "fig10" in data:
        d = data["fig10"]
        lines += ["## Fig. 10: symmetric open-loop hover (eq. 28-29)", "",
                  f"θ = (0, π, 0, π), θ̇ = 0, ϖ of eq. 28-29 commanded; max over {d['steps']} steps of "
                  f"{_fmt(d['dt'])} s after a level start at rest.", ""]
        lines += _table(["φ [rad]", "ϖ₁ = ϖ₃ [rad/s]", "ϖ₂ = ϖ₄ [rad/s]",
                         "max |a_z| [m/s²]",
                         "max |a| [m/s²]", "max |ω̇_B| [rad/s²]"],
                        ([_fmt(d["phi"][i], ".4f"), _fmt(d["w13"][i], ".2f"), _fmt(d["w24"][i], ".2f"),
                          _fmt(d["abs_az"][i], ".2e"), _fmt(d["accel_norm"][i], ".2e"),
                          _fmt(d["angular_accel_norm"][i], ".2e")] for i in range(len(d["phi"]))))
    if "fig11" in data:
        d = data["fig11"]
        lines += ["## Fig. 11: fault-hover cone rate (eq. 30-33)", "",
                  f"Searched: zero mean a_z over {d['periods']} cone periods of {d['steps_per_period']} "
                  "steps each (false position, Illinois), ϖ = 0, cones in phase from θ = 0.", ""]
        lines += _table(["φ [rad]", "θ̇_c searched [rad/s]", "θ̇_c eq. 32-33 [rad/s]", "relative error",
                         "mean a_z at searched rate [m/s²]", "iterations"],
                        ([_fmt(d["phi"][i], ".4f"), _fmt(d["found"][i], ".6f"),
                          _fmt(d["closed_form"][i], ".6f"),
                          _fmt(d["rel_error"][i], ".2e"), _fmt(d["residual"][i], ".2e"),
                          str(int(d["iterations"][i]))] for i in range(len(d["phi"]))))
    if "fig12" in data:
        d = data["fig12"]
        lines += [f"## Fig. 12: vertical-acceleration oscillation at φ = {_fmt(d['phi'], '.4f')} rad", ""]
        lines += _table(["quantity", "value"], [
            ["cone rate (searched) [rad/s]", _fmt(d["cone_rate"], ".6f")],
            ["θ̇_c eq. 32-33 [rad/s]", _fmt(d["closed_form_rate"], ".6f")],
            ["record: length [s] / step [s]", f"{_fmt(d['duration'])} / {_fmt(d['dt'])}"],
            ["PSD peak [Hz]", _fmt(d["peak_hz"], ".4f")],
            ["θ̇_c/2π [Hz]", _fmt(d["expected_hz"], ".4f")],
            ["peak − θ̇_c/2π [Hz]", _fmt(d["peak_error_hz"], ".2e")],
            ["PSD bin spacing (zero padded) [Hz]", _fmt(d["resolution_hz"], ".3g")],
            ["max |a_z| [m/s²]", _fmt(d["max_abs_az"], ".6f")],
            ["g·tan²φ [m/s²]", _fmt(d["amplitude_closed_form"], ".6f")],
            ["mean a_z over the record (not whole periods) [m/s²]", _fmt(d["mean_az"], ".2e")],
        ])
    if "fig13" in data:
        d = data["fig13"]
        lines += ["## Fig. 13: oscillation power against θ̇_c", ""]
        lines += _table(["φ [rad]", "θ̇_c [rad/s]", "amplitude [m/s²]", "g·tan²φ [m/s²]",
                         "power [(m/s²)²]", "(g·tan²φ)² [(m/s²)²]", "power rel. error"],
                        ([_fmt(d["phi"][i], ".4f"), _fmt(d["rate"][i], ".3f"), _fmt(d["amplitude"][i], ".6f"),
                          _fmt(d["amplitude_closed_form"][i], ".6f"), _fmt(d["power"][i], ".6g"),
                          _fmt(d["power_closed_form"][i], ".6g"),
                          _fmt(d["power_rel_error"][i], ".2e") if d["amplitude_closed_form"][i] > 0 else "-"]
                         for i in range(len(d["phi"]))))
    if "fig14" in data:
        d = data["fig14"]
        lines += ["## Fig. 14: Pareto frontier by the weighted sum (eq. 36)", "",
                  f"μ₀ = 8π·k_f/(m²·g) = {_fmt(d['mu_zero'], '.6g')} (φ* = 0 for μ ≥ μ₀).", ""]
        lines += _table(["μ", "μ/μ₀", "φ* [rad]", "−R [m]", "F_C [N]"],
                        ([_fmt(d["mu"][i], ".4e"), _fmt(d["mu"][i] / d["mu_zero"], ".2f"),
                          _fmt(d["phi"][i], ".4f"), _fmt(d["minus_range"][i], ".6f"),
                          _fmt(d["centripetal_force"][i], ".2f")] for i in range(len(d["mu"]))))
    if "fig15" in data:
        d = data["fig15"]
        w_max, c_max = d["rotor_rate_max"], d["cone_rate_max"]
        lines += [f"## Fig. 15: admissible inputs (eq. 37) and the action range of QuadCone-v0 "
                  f"(φ = {_fmt(d['phi'], '.4f')} rad)", ""]
        lines += _table(["quantity", "value"], [
            ["rotor_rate_max ϖ_max [rad/s]", _fmt(w_max, ".4f")],
            ["cone_rate_max θ̇_max [rad/s]", _fmt(c_max, ".4f")],
            ["healthy actions: θ̇ range [rad/s]",
             f"[{_fmt(-w_max / 10, '.4f')}, {_fmt(w_max / 10, '.4f')}]"],
            ["healthy actions: ϖ range [rad/s]", f"[0, {_fmt(w_max, '.4f')}]"],
            ["failed actions: θ̇ range [rad/s] (ϖ = 0)", f"[0, {_fmt(c_max, '.4f')}]"],
            ["hover ϖ₁ = ϖ₃, ϖ₂ = ϖ₄ [rad/s]",
             f"{_fmt(d['hover_points'][0, 1], '.4f')}, {_fmt(d['hover_points'][1, 1], '.4f')}"],
            ["fault hover θ̇_c [rad/s]", _fmt(d["fault_hover_point"][0], ".4f")],
            ["hover / fault hover inside the action range",
             f"{_fmt(d['hover_in_action_range'])} / {_fmt(d['fault_hover_in_action_range'])}"],
            ["max |env applied rate − documented mapping| [rad/s]",
             _fmt(d["env_mapping_error"], ".2e")],
        ])
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------------
# documents quoting results.md


_DOC_BLOCK = re.compile(r"(<!-- begin (?P<name>Checks|Fig\. \d+) from figures/results\.md -->\n)(?P<body>.*?)"
                        r"(?P<end>\n<!-- end (?P=name) -->)", re.S)


def results_sections(markdown: str) -> dict[str, str]:
    """The body of each ``## Checks`` and ``## Fig. NN: ...`` section of a ``results.md``, by name
    (``"Checks"``, ``"Fig. 10"``, ...)."""
    sections = {}
    for part in re.split(r"(?m)^(?=## )", markdown):
        m = re.match(r"## (Checks|Fig\. \d+)[^\n]*\n", part)
        if m:
            sections[m.group(1)] = part[m.end():].strip("\n")
    return sections


def sync_doc(doc: str, markdown: str) -> str:
    """``doc`` with every block between ``<!-- begin NAME from figures/results.md -->`` and
    ``<!-- end NAME -->`` replaced by that section of ``markdown`` (a ``results.md``)."""
    sections = results_sections(markdown)

    def fill(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in sections:
            raise ValueError(f"the document quotes section {name!r}, which results.md does not have")
        return m.group(1) + sections[name] + m.group("end")

    return _DOC_BLOCK.sub(fill, doc)
