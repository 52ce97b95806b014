"""The paper reproduction (`quadcone_gym.paper`) against the paper's closed forms.

The references here are written out from the paper (eq. 28-29, 32-33, 34-37) with the parameters of
Fig. 9, not taken from the code under test.
"""

from __future__ import annotations

import csv
import math
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import quadcone_gym
from quadcone_gym import paper

P = quadcone_gym.default_params()
M, G, KF, D = P["mass"], P["gravity"], P["k_f"], P["link_length"]


def eq28_29(phi: float) -> tuple[float, float]:
    """ϖ_1 = ϖ_3 and ϖ_2 = ϖ_4 of the symmetric hover, eq. 28-29."""
    return math.sqrt(M * G / (4 * KF)), math.sqrt(M * G / (4 * KF * math.cos(2 * phi)))


def eq32_33(phi: float, samples: int = 4096) -> float:
    """θ̇_c solving eq. 32-33: the bracket of eq. 32 has zero mean over a period, i.e.
    k_f (θ̇_c cos φ)² · mean_t(1 − 2 sin²φ sin²(θ̇_c t / 2)) = m g / 4, the mean taken
    numerically."""
    theta = np.linspace(0.0, 2 * math.pi, samples, endpoint=False)
    mean_cos_kappa = float(np.mean(1.0 - 2.0 * math.sin(phi) ** 2 * np.sin(theta / 2) ** 2))
    return math.sqrt(M * G / (4 * KF * math.cos(phi) ** 2 * mean_cos_kappa))


def eq36_cost(phi: np.ndarray, mu: float) -> np.ndarray:
    r = 2 * math.pi * D * np.sin(phi)
    f_c = M**2 * G * D / (4 * KF) * np.sin(phi) / np.cos(phi) ** 3
    return -r + mu * f_c


@pytest.fixture(scope="module")
def fig11() -> dict[str, Any]:
    return paper.fig11_data()


def test_fig10_hover_points_have_zero_vertical_acceleration() -> None:
    d = paper.fig10_data()
    assert len(d["phi"]) >= 8
    assert np.all((d["phi"] >= 0) & (d["phi"] < math.pi / 4))
    for phi, w13, w24, az in zip(d["phi"], d["w13"], d["w24"], d["abs_az"], strict=True):
        ref13, ref24 = eq28_29(float(phi))
        assert w13 == pytest.approx(ref13, rel=1e-14)
        assert w24 == pytest.approx(ref24, rel=1e-14)
        assert az < 1e-12, f"|a_z| = {az} at phi = {phi}"  # measured: 0 (|a| ~1e-15)
    # the curves are eq. 28-29 too
    for phi, w24 in zip(d["phi_curve"][::37], d["w24_curve"][::37], strict=True):
        assert w24 == pytest.approx(eq28_29(float(phi))[1], rel=1e-14)
    print("max |a_z| at the hover points:", float(np.max(d["abs_az"])))


def test_fig11_searched_cone_rate_matches_eq_32_33(fig11: dict[str, Any]) -> None:
    assert len(fig11["phi"]) >= 8
    for phi, found in zip(fig11["phi"], fig11["found"], strict=True):
        ref = eq32_33(float(phi))
        err = found / ref - 1.0
        print(f"phi = {phi:.4f}: searched {found:.6f} rad/s, eq. 32-33 {ref:.6f} rad/s, error {err:.2e}")
        assert abs(err) < 1e-10  # the search's own tolerance; measured: 5e-12 at most
    # the search really drove the simulator's mean vertical acceleration to zero (measured: 1e-10)
    assert np.all(np.abs(fig11["residual"]) < 1e-8)
    # MODEL_NOTES: about 399.5 rad/s at phi = pi/10
    rate = paper.search_fault_hover_rate(math.pi / 10)["rate"]
    assert rate == pytest.approx(399.5, abs=0.1) and rate == pytest.approx(eq32_33(math.pi / 10), rel=1e-10)


def test_fig11_search_is_independent_of_the_sampling() -> None:
    for phi in (0.05, 0.6):
        res = paper.search_fault_hover_rate(phi, periods=3, steps_per_period=32)
        assert res["rate"] == pytest.approx(eq32_33(phi), rel=1e-10)  # measured: 4e-12


def test_search_rejects_a_bracket_without_a_root() -> None:
    with pytest.raises(RuntimeError, match="straddle"):
        paper.search_fault_hover_rate(0.3, bracket=(1.0, 100.0))


def test_fig12_psd_peak_is_at_the_cone_frequency(fig11: dict[str, Any]) -> None:
    d = paper.fig12_data()
    expected = eq32_33(math.pi / 10) / (2 * math.pi)
    print(f"PSD peak {d['peak_hz']:.4f} Hz, theta_dot_c/2pi = {expected:.4f} Hz")
    assert expected == pytest.approx(63.6, abs=0.05)
    # measured: 0.003 Hz, with PSD bins of 0.0076 Hz
    assert abs(d["peak_hz"] - expected) < 0.03
    # the oscillation's amplitude is g tan^2(phi) (MODEL_NOTES, Fig. 12-13); measured: 1.1e-6 relative
    assert d["max_abs_az"] == pytest.approx(G * math.tan(math.pi / 10) ** 2, rel=1e-5)


def test_periodogram_finds_a_known_tone() -> None:
    dt = 1e-3
    t = dt * np.arange(1500)
    freqs, psd = paper.periodogram(0.3 + 2.0 * np.sin(2 * math.pi * 41.7 * t), dt)
    assert freqs[1 + np.argmax(psd[1:])] == pytest.approx(41.7, abs=0.02)  # measured: 0.0023 Hz
    # the PSD integrates to the mean power of the windowed tone: A²/2 times the window's power gain
    assert np.sum(psd) * freqs[1] == pytest.approx(2.0**2 / 2, rel=1e-3)  # measured: 5e-5


def test_fig13_power_is_g_tan2_phi_squared(fig11: dict[str, Any]) -> None:
    d = paper.fig13_data(fig11["phi"], rates=fig11["found"])
    for phi, rate, power in zip(d["phi"], d["rate"], d["power"], strict=True):
        assert rate == pytest.approx(eq32_33(float(phi)), rel=1e-10)  # measured: 5e-12
        assert power == pytest.approx((G * math.tan(phi) ** 2) ** 2, rel=1e-9, abs=1e-15)  # measured: 2e-11
    assert np.all(np.diff(d["power"]) > 0) and np.all(np.diff(d["rate"]) > 0)


def test_fig14_pareto_points_are_ordered_and_non_dominated() -> None:
    d = paper.fig14_data()
    x, y, mu = d["minus_range"], d["centripetal_force"], d["mu"]
    assert len(mu) >= 10 and np.all(np.diff(mu) > 0)
    # as mu increases, F_C decreases and -R increases
    assert np.all(np.diff(y) < 0)
    assert np.all(np.diff(x) > 0)
    for i in range(len(x)):
        for j in range(len(x)):
            if i != j:
                dominates = x[j] <= x[i] and y[j] <= y[i] and (x[j] < x[i] or y[j] < y[i])
                assert not dominates, f"point {j} dominates point {i}"
    # each point minimises eq. 36 over phi in [0, pi/4], and sits on (-2 pi d sin phi, F_C(phi))
    grid = np.linspace(0.0, math.pi / 4, 20001)
    for phi, m, xi, yi in zip(d["phi"], mu, x, y, strict=True):
        assert eq36_cost(np.array([phi]), m)[0] <= eq36_cost(grid, m).min() + 1e-12
        assert xi == pytest.approx(-2 * math.pi * D * math.sin(phi), rel=1e-14)
        assert yi == pytest.approx(M**2 * G * D / (4 * KF) * math.sin(phi) / math.cos(phi) ** 3, rel=1e-14)


def test_fig15_region_and_action_range() -> None:
    d = paper.fig15_data(grid=101, env_samples=5)
    th, w = np.meshgrid(d["theta_axis"], d["varpi_axis"])
    margin = 1e-9 * (1.0 + w)
    inside, outside = w >= 10 * np.abs(th) + margin, w <= 10 * np.abs(th) - margin
    assert np.all(d["normal_mask"][inside]) and not np.any(d["normal_mask"][outside])
    assert np.array_equal(d["loss_mask"], d["theta_axis"] >= 0)  # Fig. 15: the positive theta_dot axis
    env = quadcone_gym.QuadConeEnv().params
    assert d["rotor_rate_max"] == env["rotor_rate_max"] and d["cone_rate_max"] == env["cone_rate_max"]
    # healthy action range: the triangle |theta_dot| <= varpi / 10, 0 <= varpi <= rotor_rate_max
    b = d["healthy_boundary"]
    assert np.all(b[:, 1] >= 10 * np.abs(b[:, 0]))  # eq. 37 exactly
    assert b[:, 1].max() == pytest.approx(env["rotor_rate_max"], rel=1e-14)
    assert np.abs(b[:, 0]).max() == pytest.approx(env["rotor_rate_max"] / 10, rel=1e-14)
    f = d["failed_segment"]
    assert np.all(f[:, 1] == 0) and f[:, 0].min() == 0
    assert f[:, 0].max() == pytest.approx(env["cone_rate_max"], rel=1e-14)
    assert d["env_mapping_error"] < 1e-12 and d["env_admissible"]  # measured: 0
    assert d["fault_hover_point"][0] == pytest.approx(eq32_33(d["phi"]), rel=1e-14)
    assert d["hover_points"][:, 1] == pytest.approx(eq28_29(d["phi"]), rel=1e-14)


@pytest.mark.slow
def test_main_without_figures_writes_the_tables(tmp_path: Path) -> None:
    assert paper.main(["--out", str(tmp_path), "--no-figures", "--no-progress"]) == 0
    assert sorted(os.listdir(tmp_path)) == sorted([paper.CSV_FILE, paper.MARKDOWN_FILE])
    rows = read_csv(tmp_path / paper.CSV_FILE)
    assert {r["figure"] for r in rows} == set(paper.FIGURE_FILES) and len(rows) > 100
    assert all(r["simulator"] or r["closed_form"] for r in rows)
    sections = paper.results_sections((tmp_path / paper.MARKDOWN_FILE).read_text(encoding="utf-8"))
    assert sorted(sections) == ["Checks", *(f"Fig. {n}" for n in range(10, 16))]


ROOT = Path(__file__).resolve().parent.parent
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_size(data: bytes) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk."""
    assert data[:8] == PNG_SIGNATURE and data[12:16] == b"IHDR"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``python -m quadcone_gym.paper --out DIR`` run once, outside the source tree (so the installed
    package with its compiled core is the one found); returns DIR."""
    import matplotlib  # noqa: F401  (the figures need it; a missing install fails here)

    cwd = tmp_path_factory.mktemp("paper")
    out = cwd / "figures"
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "quadcone_gym.paper", "--out", str(out), "--no-progress"],
                          capture_output=True, text=True, timeout=600, check=False, cwd=cwd)
    print(f"python -m quadcone_gym.paper --out DIR took {time.perf_counter() - start:.1f} s")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return out


@pytest.mark.slow
def test_command_writes_every_promised_file(paper_run: Path) -> None:
    from PIL import Image

    expected = {*paper.FIGURE_FILES.values(), "results.csv", "results.md"}
    assert set(paper.OUTPUT_FILES) == expected
    assert sorted(os.listdir(paper_run)) == sorted(expected)
    for name in paper.FIGURE_FILES.values():
        data = (paper_run / name).read_bytes()
        width, height = png_size(data)
        assert width >= 400 and height >= 300 and len(data) > 10_000, (name, width, height, len(data))
        with Image.open(paper_run / name) as im:
            pixels = np.asarray(im.convert("L"), dtype=float)
        assert pixels.std() > 5.0, f"{name} is blank"  # axes, curves and text, not one colour
    rows = read_csv(paper_run / "results.csv")
    assert {r["figure"] for r in rows} == set(paper.FIGURE_FILES)
    md = (paper_run / "results.md").read_text(encoding="utf-8")
    assert "**FAIL**" not in md
    sections = paper.results_sections(md)
    assert sorted(sections) == ["Checks", *(f"Fig. {n}" for n in range(10, 16))]
    for name, body in sections.items():
        table = [line for line in body.splitlines() if line.startswith("| ")]
        assert len(table) >= 3, f"{name}: no table rows"  # header and at least two rows
    checks = [line for line in sections["Checks"].splitlines() if line.startswith("| ")][1:]  # below the header
    assert len(checks) == 7 and all(line.endswith("| pass |") for line in checks), checks


@pytest.mark.slow
def test_fresh_run_matches_the_committed_tables(paper_run: Path) -> None:
    # docs/figures/results.csv and results.md are the output of this command: a model change that moves a
    # number, or a stale commit of the tables, fails here.
    fix = "python -m quadcone_gym.paper --out docs/figures --doc docs/paper.md"
    fresh, committed = read_csv(paper_run / "results.csv"), read_csv(ROOT / "docs" / "figures" / "results.csv")
    assert len(fresh) == len(committed), f"docs/figures/results.csv is stale: run {fix}"
    worst = 0.0
    for k, (a, b) in enumerate(zip(fresh, committed, strict=True)):
        assert a.keys() == b.keys()
        for col in a:
            where = f"results.csv row {k + 2}, {col} ({b['figure']}, {b['quantity']}): stale, run {fix}"
            if col in ("figure", "quantity", "unit") or not (a[col] and b[col]):
                assert a[col] == b[col], where
            else:
                x, y = float(a[col]), float(b[col])
                assert math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-9), f"{where}: {x!r} != {y!r}"
                worst = max(worst, abs(x - y))
    print(f"largest difference from the committed CSV: {worst:.3g}")
    # the Markdown tables too, all but the line with the run's command and time
    lines = [(paper_run / "results.md").read_text(encoding="utf-8").splitlines(),
             (ROOT / "docs" / "figures" / "results.md").read_text(encoding="utf-8").splitlines()]
    lines = [[line for line in text if not line.startswith("Generated by `")] for text in lines]
    assert lines[0] == lines[1], f"docs/figures/results.md is stale: run {fix}"


def test_the_readme_vehicle_picture_is_drawn(tmp_path: Path) -> None:
    # docs/render_vehicle.py writes vehicle.png beside itself: run a copy in a temporary folder.
    import shutil

    pytest.importorskip("pygame")
    script = shutil.copy(ROOT / "docs" / "render_vehicle.py", tmp_path / "render_vehicle.py")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300, check=False,
                          cwd=tmp_path, env={**os.environ, "SDL_VIDEODRIVER": "dummy"})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    data = (tmp_path / "vehicle.png").read_bytes()
    assert png_size(data) == (720, 360) and len(data) > 5_000  # two 360 x 360 frames side by side
    from PIL import Image

    with Image.open(tmp_path / "vehicle.png") as im:
        image = np.asarray(im.convert("RGB"), dtype=float)
    left, right = np.split(image, 2, axis=1)
    assert left.std() > 5.0 and right.std() > 5.0 and not np.array_equal(left, right)
    # the README shows this picture: it must still be what the script draws (allowing for a different
    # pygame's anti-aliasing)
    with Image.open(ROOT / "docs" / "vehicle.png") as im:
        committed = np.asarray(im.convert("RGB"), dtype=float)
    changed = np.mean(np.any(image != committed, axis=2))
    assert changed < 0.01, f"docs/vehicle.png is stale ({100 * changed:.1f} % of pixels differ): run python " \
        "docs/render_vehicle.py"


@pytest.mark.slow
def test_doc_blocks_are_rewritten_from_the_fresh_tables(tmp_path: Path) -> None:
    doc = tmp_path / "page.md"
    doc.write_text("intro\n<!-- begin Fig. 10 from figures/results.md -->\nstale\n<!-- end Fig. 10 -->\n"
                   "between\n<!-- begin Checks from figures/results.md -->\nold\n<!-- end Checks -->\nend\n",
                   encoding="utf-8")
    assert paper.main(["--out", str(tmp_path / "out"), "--no-figures", "--no-progress", "--doc", str(doc)]) == 0
    sections = paper.results_sections((tmp_path / "out" / paper.MARKDOWN_FILE).read_text(encoding="utf-8"))
    text = doc.read_text(encoding="utf-8")
    assert "stale" not in text and "old" not in text
    assert text.startswith("intro\n") and "\nbetween\n" in text and text.endswith("end\n")
    assert sections["Fig. 10"] in text and sections["Checks"] in text
    assert "| φ [rad] | ϖ₁ = ϖ₃ [rad/s]" in sections["Fig. 10"]


def test_a_doc_block_naming_a_missing_section_is_an_error() -> None:
    with pytest.raises(ValueError, match="Fig. 99"):
        paper.sync_doc("<!-- begin Fig. 99 from figures/results.md -->\nx\n<!-- end Fig. 99 -->", "## Checks\n")


def test_the_paper_page_quotes_the_committed_tables() -> None:
    page = (ROOT / "docs" / "paper.md").read_text(encoding="utf-8")
    results = (ROOT / "docs" / "figures" / "results.md").read_text(encoding="utf-8")
    assert page.count("from figures/results.md -->") == len(paper.results_sections(results)) == 7
    fix = "python -m quadcone_gym.paper --out docs/figures --doc docs/paper.md"
    assert paper.sync_doc(page, results) == page, f"docs/paper.md is out of date: run {fix}"
