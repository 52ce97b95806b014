"""Reproduce the paper's Figures 10-15 and the numbers behind them from the simulator, in one command.

::

    python -m quadcone_gym.paper --out DIR      # or: quadcone-paper --out DIR

writes into ``DIR`` the six figures (`FIGURE_FILES`), ``results.csv`` (one row per number, long format)
and ``results.md`` (the same numbers as Markdown tables, with the pass/fail checks). The exit code is 0
when every check passes and 1 otherwise.

Every computation is an importable function returning plain data (dicts of floats and numpy arrays),
so it can be used without plotting:

- `fig10_data`: eq. 28-29 hover rotor rates over φ, and the simulator's vertical acceleration at them.
- `fig11_data`: θ̇_c(φ) found by searching the simulator (`search_fault_hover_rate`) beside eq. 32-33.
- `fig12_data`: the fault-hover vertical acceleration at φ = π/10 and its power spectral density.
- `fig13_data`: the power (squared amplitude) of that oscillation against θ̇_c, beside (g·tan²φ)².
- `fig14_data`: the Pareto frontier of (−R, F_C) by the weighted sum of eq. 36 over a sweep of μ.
- `fig15_data`: the admissible region of eq. 37 and the environment's action range drawn into it.

matplotlib (figures) and tqdm (progress bars) are optional and imported only when used; the data
functions need neither. Parameters are those of Fig. 9 (`quadcone_gym.default_params()`).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import re
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from ._core import (
    centripetal_force,
    clip_admissible,
    cone_range,
    default_params,
    fault_hover_cone_rate,
    fault_hover_oscillation_amplitude,
    hover_rotor_rates,
    is_admissible,
    trade_off_cost,
    trade_off_minimizer,
)
from .sim import QuadConeSim

__all__ = [
    "CSV_FILE",
    "DEFAULT_FAULT_PHIS",
    "DEFAULT_HOVER_PHIS",
    "FIGURE_FILES",
    "MARKDOWN_FILE",
    "OUTPUT_FILES",
    "checks",
    "fault_hover_acceleration",
    "fig10_data",
    "fig11_data",
    "fig12_data",
    "fig13_data",
    "fig14_data",
    "fig15_data",
    "main",
    "mean_vertical_acceleration",
    "periodogram",
    "run",
    "search_fault_hover_rate",
]

FloatArray = NDArray[np.float64]
T = TypeVar("T")

#: φ of the simulator-confirmed hover points of Fig. 10: kπ/32, k = 0..7 (all in [0, π/4)).
DEFAULT_HOVER_PHIS: tuple[float, ...] = tuple(k * math.pi / 32 for k in range(8))
#: φ of the fault-hover sweep of Fig. 11 and 13: kπ/40, k = 0..9 (includes π/10).
DEFAULT_FAULT_PHIS: tuple[float, ...] = tuple(k * math.pi / 40 for k in range(10))
#: μ of the weighted-sum sweep of Fig. 14, as fractions of μ_0 (above μ_0 the minimiser is φ = 0).
DEFAULT_MU_FRACTIONS: tuple[float, ...] = (0.0,) + tuple(0.10 + 0.05 * k for k in range(18))

FIGURE_FILES: dict[str, str] = {
    "fig10": "fig10_hover_rotor_rates.png",
    "fig11": "fig11_fault_hover_cone_rate.png",
    "fig12": "fig12_vertical_acceleration_psd.png",
    "fig13": "fig13_oscillation_power.png",
    "fig14": "fig14_pareto_frontier.png",
    "fig15": "fig15_admissible_region.png",
}
CSV_FILE = "results.csv"
MARKDOWN_FILE = "results.md"
#: Every file `main` writes (with figures).
OUTPUT_FILES: tuple[str, ...] = (*FIGURE_FILES.values(), CSV_FILE, MARKDOWN_FILE)

#: Limits of the checks (see `checks`).
HOVER_AZ_LIMIT = 1e-6  # m/s², Fig. 10
RATE_REL_LIMIT = 5e-3  # Fig. 11, relative
PEAK_HZ_LIMIT = 1.0  # Hz, Fig. 12
POWER_REL_LIMIT = 1e-2  # Fig. 13, relative

CONE_HOVER_ANGLES = (0.0, math.pi, 0.0, math.pi)  # θ of the symmetric hover (Section IV)


# --------------------------------------------------------------------------------------------------
# helpers


def _progress(items: Iterable[T], desc: str, enabled: bool, total: int | None = None) -> Iterator[T]:
    """``items`` wrapped in a tqdm bar when ``enabled`` and tqdm is installed."""
    if enabled:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            pass
        else:
            yield from tqdm(items, desc=desc, total=total, leave=False, file=sys.stderr)
            return
    yield from items


def _params() -> dict[str, Any]:
    return dict(default_params())


def _physics(phi: float) -> dict[str, float]:
    """The keyword overrides the closed forms take, for cone angle ``phi``."""
    p = _params()
    return {"phi": float(phi), "mass": p["mass"], "gravity": p["gravity"], "k_f": p["k_f"]}


# --------------------------------------------------------------------------------------------------
# Fig. 10: symmetric open-loop hover (Section IV, eq. 28-29)


def fig10_data(phis: Sequence[float] = DEFAULT_HOVER_PHIS, *, curve_points: int = 300, steps: int = 100,
               progress: bool = False) -> dict[str, Any]:
    """Eq. 28-29 hover rotor rates as curves over φ ∈ [0, π/4), and simulator checks at ``phis``.

    For each φ of ``phis`` the simulator starts level at rest with θ = (0, π, 0, π), is commanded
    θ̇ = 0 and ϖ = (ϖ_13, ϖ_24, ϖ_13, ϖ_24) of eq. 28-29, and is stepped ``steps`` physics steps; the
    result holds the largest |a_z| (world-frame vertical acceleration) and the largest norms of the
    linear and angular accelerations seen after each step.
    """
    phi_curve = np.linspace(0.0, math.pi / 4, curve_points, endpoint=False)
    w_curve = np.array([hover_rotor_rates(phi=float(f)) for f in phi_curve])
    phis_a = np.asarray(phis, dtype=np.float64)
    w13 = np.empty(len(phis_a))
    w24 = np.empty(len(phis_a))
    az = np.empty(len(phis_a))
    acc = np.empty(len(phis_a))
    ang = np.empty(len(phis_a))
    for i, phi in enumerate(_progress(phis_a, "Fig. 10 hover points", progress)):
        w13[i], w24[i] = hover_rotor_rates(phi=float(phi))
        rotor = [w13[i], w24[i], w13[i], w24[i]]
        sim = QuadConeSim(phi=float(phi))
        sim.set_state(cone_angles=CONE_HOVER_ANGLES, rotor_rates=rotor)
        az_max = acc_max = ang_max = 0.0
        for _ in range(steps):
            sim.step([0.0] * 4, rotor)
            s = sim.state()
            az_max = max(az_max, abs(float(s["acceleration"][2])))
            acc_max = max(acc_max, float(np.linalg.norm(s["acceleration"])))
            ang_max = max(ang_max, float(np.linalg.norm(s["angular_acceleration"])))
        az[i], acc[i], ang[i] = az_max, acc_max, ang_max
    return {
        "phi_curve": phi_curve, "w13_curve": w_curve[:, 0], "w24_curve": w_curve[:, 1],
        "phi": phis_a, "w13": w13, "w24": w24, "abs_az": az, "accel_norm": acc, "angular_accel_norm": ang,
        "steps": steps, "dt": float(_params()["dt"]),
    }


# --------------------------------------------------------------------------------------------------
# Fig. 11-13: fault-tolerant open-loop hover (Section V, eq. 30-33)


def fault_hover_acceleration(phi: float, cone_rate: float, *, periods: int = 2, steps_per_period: int = 64,
                             dt: float | None = None, steps: int | None = None) -> dict[str, Any]:
    """The simulator's world-frame acceleration in the fault hover of eq. 30-31.

    The vehicle starts level at rest with all cone angles 0 (cones in phase), all rotor rates 0 and all
    four cone rates ``cone_rate``; the acceleration is read after each physics step. By default the
    step is ``dt = 2π / (cone_rate · steps_per_period)`` and ``periods · steps_per_period`` steps are
    taken, so the samples cover an integer number of cone periods exactly; pass ``dt`` and ``steps``
    for a plain record instead. Returns ``t`` (s, the sample times) and ``a`` ((n, 3), m/s²).
    """
    if cone_rate <= 0.0:
        raise ValueError(f"cone_rate = {cone_rate} is invalid: must be > 0")
    if dt is None:
        dt = 2.0 * math.pi / (cone_rate * steps_per_period)
    if steps is None:
        steps = periods * steps_per_period
    sim = QuadConeSim(phi=float(phi), dt=float(dt))
    rates = [float(cone_rate)] * 4
    sim.set_state(cone_angles=[0.0] * 4, cone_rates=rates, rotor_rates=[0.0] * 4)
    a = np.empty((steps, 3))
    for k in range(steps):
        sim.step(rates, [0.0] * 4)
        a[k] = sim.state()["acceleration"]
    return {"t": dt * np.arange(1, steps + 1), "a": a, "dt": float(dt)}


def mean_vertical_acceleration(phi: float, cone_rate: float, *, periods: int = 2,
                               steps_per_period: int = 64) -> float:
    """Mean world-frame a_z over ``periods`` whole cone periods of the fault hover at ``cone_rate``.

    The samples are equally spaced over whole periods, so their plain mean is the period mean (exact for
    any oscillation with fewer than ``steps_per_period`` harmonics).
    """
    rec = fault_hover_acceleration(phi, cone_rate, periods=periods, steps_per_period=steps_per_period)
    return float(np.mean(rec["a"][:, 2]))


def search_fault_hover_rate(phi: float, *, bracket: tuple[float, float] | None = None, rtol: float = 1e-10,
                            max_iter: int = 200, periods: int = 2,
                            steps_per_period: int = 64) -> dict[str, Any]:
    """The cone rate giving zero mean vertical acceleration in the simulator's fault hover at ``phi``.

    A bracketing search (false position with the Illinois modification) on
    ``f(θ̇) = mean_vertical_acceleration(phi, θ̇)``, which uses nothing but the simulator. The default
    bracket is [10 rad/s, cone_rate_max] (cone_rate_max is the simulator's cone-motor saturation).
    Stops when the bracket is narrower than ``rtol`` times the estimate. Returns ``rate``,
    ``residual`` (f at ``rate``, m/s²), ``iterations`` and ``evaluations``.
    """
    if bracket is None:
        bracket = (10.0, float(_params()["cone_rate_max"]))

    def f(rate: float) -> float:
        return mean_vertical_acceleration(phi, rate, periods=periods, steps_per_period=steps_per_period)

    lo, hi = bracket
    f_lo, f_hi = f(lo), f(hi)
    evaluations = 2
    if not (f_lo < 0.0 < f_hi):
        raise RuntimeError(f"the bracket {bracket} does not straddle zero mean a_z at phi = {phi}: "
                           f"f = ({f_lo}, {f_hi})")
    side = 0
    rate, f_rate = lo, f_lo
    iterations = 0
    for iterations in range(1, max_iter + 1):  # noqa: B007 - the count is reported
        rate = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        f_rate = f(rate)
        evaluations += 1
        if f_rate == 0.0:
            lo = hi = rate
        elif f_rate < 0.0:
            lo, f_lo = rate, f_rate
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = rate, f_rate
            if side == 1:
                f_lo *= 0.5
            side = 1
        if hi - lo <= rtol * abs(rate):
            break
    else:
        raise RuntimeError(f"no convergence after {max_iter} iterations at phi = {phi}")
    return {"rate": float(rate), "residual": float(f_rate), "iterations": iterations,
            "evaluations": evaluations, "bracket": (float(lo), float(hi))}


def fig11_data(phis: Sequence[float] = DEFAULT_FAULT_PHIS, *, curve_points: int = 300, periods: int = 2,
               steps_per_period: int = 64, progress: bool = False) -> dict[str, Any]:
    """θ̇_c(φ) from eq. 32-33 (curve and per-φ values) beside the rate `search_fault_hover_rate` finds."""
    phi_curve = np.linspace(0.0, math.pi / 4, curve_points, endpoint=False)
    rate_curve = np.array([fault_hover_cone_rate(**_physics(float(f))) for f in phi_curve])
    phis_a = np.asarray(phis, dtype=np.float64)
    found = np.empty(len(phis_a))
    residual = np.empty(len(phis_a))
    iterations = np.empty(len(phis_a), dtype=np.int64)
    for i, phi in enumerate(_progress(phis_a, "Fig. 11 cone-rate search", progress)):
        res = search_fault_hover_rate(float(phi), periods=periods, steps_per_period=steps_per_period)
        found[i], residual[i], iterations[i] = res["rate"], res["residual"], res["iterations"]
    closed = np.array([fault_hover_cone_rate(**_physics(float(f))) for f in phis_a])
    return {
        "phi_curve": phi_curve, "rate_curve": rate_curve, "phi": phis_a, "found": found,
        "closed_form": closed, "rel_error": (found - closed) / closed, "residual": residual,
        "iterations": iterations, "periods": periods, "steps_per_period": steps_per_period,
    }


def periodogram(x: FloatArray, dt: float, *, pad_factor: int = 64) -> tuple[FloatArray, FloatArray]:
    """One-sided power spectral density of ``x`` (Hann window, mean removed, zero padding).

    The FFT length is the next power of two ≥ ``pad_factor · len(x)``. Returns (frequencies [Hz],
    PSD [unit²/Hz]), normalised so that the PSD integrates to the windowed signal's mean power.
    """
    x = np.asarray(x, dtype=np.float64)
    n = len(x)
    window = np.hanning(n)
    nfft = 1 << int(math.ceil(math.log2(max(2, pad_factor * n))))
    spectrum = np.fft.rfft((x - x.mean()) * window, nfft)
    psd = np.abs(spectrum) ** 2 * (dt / float(np.sum(window**2)))
    psd[1:-1] *= 2.0  # one-sided
    freqs: FloatArray = np.fft.rfftfreq(nfft, dt).astype(np.float64)
    return freqs, psd


def fig12_data(phi: float = math.pi / 10, *, duration: float = 2.0, dt: float = 1e-3, pad_factor: int = 64,
               cone_rate: float | None = None) -> dict[str, Any]:
    """Fault-hover vertical acceleration at ``phi`` against time (Fig. 12a) and its PSD (Fig. 12b).

    The hover runs at ``cone_rate`` (default: the rate found by `search_fault_hover_rate`) for
    ``duration`` seconds at the physics step ``dt``. ``peak_hz`` is the PSD maximum (DC excluded),
    ``expected_hz`` is θ̇_c/2π with θ̇_c from eq. 32-33.
    """
    if cone_rate is None:
        cone_rate = search_fault_hover_rate(phi)["rate"]
    steps = int(round(duration / dt))
    rec = fault_hover_acceleration(phi, cone_rate, dt=dt, steps=steps)
    az = rec["a"][:, 2]
    freqs, psd = periodogram(az, dt, pad_factor=pad_factor)
    k = 1 + int(np.argmax(psd[1:]))
    closed = fault_hover_cone_rate(**_physics(phi))
    expected = closed / (2.0 * math.pi)
    return {
        "phi": float(phi), "cone_rate": float(cone_rate), "closed_form_rate": float(closed), "t": rec["t"],
        "az": az, "freqs": freqs, "psd": psd, "peak_hz": float(freqs[k]), "peak_psd": float(psd[k]),
        "expected_hz": float(expected), "peak_error_hz": float(freqs[k] - expected),
        "amplitude_closed_form": float(fault_hover_oscillation_amplitude(**_physics(phi))),
        "duration": float(steps * dt), "dt": float(dt), "resolution_hz": float(freqs[1]),
        "mean_az": float(az.mean()), "max_abs_az": float(np.max(np.abs(az))),
    }


def fig13_data(phis: Sequence[float] = DEFAULT_FAULT_PHIS, *, rates: Sequence[float] | None = None,
               periods: int = 2, steps_per_period: int = 64, curve_points: int = 300,
               progress: bool = False) -> dict[str, Any]:
    """Power (squared amplitude) of the fault-hover vertical-acceleration oscillation against θ̇_c.

    For each φ the hover runs at its rate from ``rates`` (default: searched with
    `search_fault_hover_rate`) over whole periods sampled ``steps_per_period`` times; the amplitude is
    that of the fundamental, 2/n·|Σ a_z,k·e^(−i·θ_k)| with θ_k the cone angle at sample k, and also
    half the peak-to-peak range. The closed form is g·tan²φ (`fault_hover_oscillation_amplitude`).
    """
    phis_a = np.asarray(phis, dtype=np.float64)
    if rates is None:
        rates_a = np.array([search_fault_hover_rate(float(f), periods=periods,
                                                    steps_per_period=steps_per_period)["rate"]
                            for f in _progress(phis_a, "Fig. 13 cone-rate search", progress)])
    else:
        rates_a = np.asarray(rates, dtype=np.float64)
        if rates_a.shape != phis_a.shape:
            raise ValueError(f"rates has shape {rates_a.shape}, phis has shape {phis_a.shape}")
    amp = np.empty(len(phis_a))
    half_pp = np.empty(len(phis_a))
    pairs = zip(phis_a, rates_a, strict=True)
    for i, (phi, rate) in enumerate(_progress(pairs, "Fig. 13 oscillation", progress, total=len(phis_a))):
        rec = fault_hover_acceleration(float(phi), float(rate), periods=periods,
                                       steps_per_period=steps_per_period)
        az = rec["a"][:, 2]
        angle = rate * rec["t"]
        amp[i] = 2.0 / len(az) * abs(np.sum(az * np.exp(-1j * angle)))
        half_pp[i] = 0.5 * (az.max() - az.min())
    closed_amp = np.array([fault_hover_oscillation_amplitude(**_physics(float(f))) for f in phis_a])
    phi_curve = np.linspace(0.0, float(phis_a.max()) if len(phis_a) else math.pi / 4, curve_points)
    rel = np.divide(amp**2 - closed_amp**2, closed_amp**2, out=np.zeros(len(phis_a)),
                    where=closed_amp > 0.0)
    return {
        "phi": phis_a, "rate": rates_a, "amplitude": amp, "half_peak_to_peak": half_pp, "power": amp**2,
        "amplitude_closed_form": closed_amp, "power_closed_form": closed_amp**2, "power_rel_error": rel,
        "phi_curve": phi_curve,
        "rate_curve": np.array([fault_hover_cone_rate(**_physics(float(f))) for f in phi_curve]),
        "power_curve": np.array([fault_hover_oscillation_amplitude(**_physics(float(f))) ** 2
                                 for f in phi_curve]),
    }


# --------------------------------------------------------------------------------------------------
# Fig. 14: cone-angle trade-off (Section VI, eq. 34-36)


def mu_zero() -> float:
    """μ_0 = R'(0)/F_C'(0) = 8π·k_f/(m²·g): for μ ≥ μ_0 the minimiser of eq. 36 is φ = 0."""
    p = _params()
    return 8.0 * math.pi * p["k_f"] / (p["mass"] ** 2 * p["gravity"])


def fig14_data(mus: Sequence[float] | None = None, *, curve_points: int = 300) -> dict[str, Any]:
    """Weighted-sum points (−R(φ*), F_C(φ*)) with φ* = argmin C(φ; μ) (eq. 36) for each μ of ``mus``
    (default: `DEFAULT_MU_FRACTIONS` times `mu_zero`), and the curve (−R(φ), F_C(φ)), φ ∈ [0, π/4]."""
    mus_a = (np.asarray(DEFAULT_MU_FRACTIONS) * mu_zero() if mus is None
             else np.asarray(mus, dtype=np.float64))
    phi_star = np.array([trade_off_minimizer(float(m)) for m in mus_a])
    phi_curve = np.linspace(0.0, math.pi / 4, curve_points)
    return {
        "mu": mus_a, "mu_zero": mu_zero(), "phi": phi_star,
        "minus_range": np.array([-cone_range(float(f)) for f in phi_star]),
        "centripetal_force": np.array([centripetal_force(float(f)) for f in phi_star]),
        "cost": np.array([trade_off_cost(float(f), float(m)) for f, m in zip(phi_star, mus_a, strict=True)]),
        "phi_curve": phi_curve,
        "minus_range_curve": np.array([-cone_range(float(f)) for f in phi_curve]),
        "centripetal_force_curve": np.array([centripetal_force(float(f)) for f in phi_curve]),
    }


# --------------------------------------------------------------------------------------------------
# Fig. 15: admissible inputs (eq. 37) and the environment's action range


def _healthy_action_rates(a: float, b: float, rotor_rate_max: float) -> tuple[float, float]:
    """(θ̇, ϖ) of one arm for healthy-mode cone action ``a`` and rotor action ``b`` (QuadCone-v0)."""
    theta, varpi = clip_admissible(a * rotor_rate_max / 10.0, (b + 1.0) / 2.0 * rotor_rate_max)
    return float(theta), float(varpi)


def _failed_action_rates(a: float, cone_rate_max: float) -> tuple[float, float]:
    """(θ̇, ϖ) of one arm for failed-mode cone action ``a`` (QuadCone-v0, default reverse off)."""
    theta, varpi = clip_admissible((a + 1.0) / 2.0 * cone_rate_max, 0.0, rotor_failed=True)
    return float(theta), float(varpi)


def _square_boundary(n: int) -> FloatArray:
    """Points (a, b) around the boundary of [-1, 1]², counter-clockwise, ``n`` per side."""
    s = np.linspace(-1.0, 1.0, n, endpoint=False)
    one = np.ones(n)
    return np.concatenate([np.c_[s, -one], np.c_[one, s], np.c_[-s, one], np.c_[-one, -s]])


def fig15_data(phi: float = math.pi / 10, *, grid: int = 401, boundary_points: int = 40,
               env_samples: int = 9) -> dict[str, Any]:
    """The admissible region of eq. 37 in the (θ̇, ϖ) plane and the action range of ``QuadConeEnv``.

    ``normal_mask`` is `is_admissible` on a ``grid``² grid (normal mode); ``loss_mask`` is
    `is_admissible` with ``rotor_failed=True`` on the θ̇ axis (ϖ = 0). ``healthy_boundary`` and
    ``failed_segment`` are the images of the action box under the documented mappings; the env's own
    applied rates for ``env_samples``² healthy actions and ``env_samples`` failed actions are in
    ``env_healthy`` / ``env_failed``, with the largest difference to the documented mapping.
    """
    from .envs import QuadConeEnv

    env_h = QuadConeEnv(phi=phi)
    params = env_h.params
    w_max = float(params["rotor_rate_max"])
    c_max = float(params["cone_rate_max"])
    theta_span = max(c_max, w_max) * 1.1
    theta_axis = np.linspace(-theta_span * 0.3, theta_span, grid)
    varpi_axis = np.linspace(0.0, w_max * 1.15, grid)
    normal = np.array([[is_admissible(float(t), float(w)) for t in theta_axis] for w in varpi_axis])
    loss = np.array([is_admissible(float(t), 0.0, rotor_failed=True) for t in theta_axis])
    zoom_theta = np.linspace(-w_max / 10.0 * 1.6, w_max / 10.0 * 1.6, grid)
    zoom_normal = np.array([[is_admissible(float(t), float(w)) for t in zoom_theta] for w in varpi_axis])
    boundary = np.array([_healthy_action_rates(a, b, w_max) for a, b in _square_boundary(boundary_points)])
    failed = np.array([_failed_action_rates(a, c_max) for a in np.linspace(-1.0, 1.0, boundary_points)])

    # The environment's own mapping, for a grid of actions (all four arms get the same action).
    samples = np.linspace(-1.0, 1.0, env_samples)
    env_healthy = []
    mapping_error = 0.0
    for a in samples:
        for b in samples:
            env_h.reset(seed=0, options={"perturb": False})
            action = np.array([a] * 4 + [b] * 4, dtype=np.float32)
            applied = env_h.step(action)[4]["applied_rates"]
            for arm in range(4):
                env_healthy.append((applied[arm], applied[4 + arm]))
            ref = _healthy_action_rates(float(np.float32(a)), float(np.float32(b)), w_max)
            mapping_error = max(mapping_error, float(np.max(np.abs(applied[:4] - ref[0]))),
                                float(np.max(np.abs(applied[4:] - ref[1]))))
    env_f = QuadConeEnv(phi=phi, mode="rotor_loss")
    env_failed = []
    for a in samples:
        env_f.reset(seed=0, options={"perturb": False})
        applied = env_f.step(np.array([a] * 4 + [0.0] * 4, dtype=np.float32))[4]["applied_rates"]
        for arm in range(4):
            env_failed.append((applied[arm], applied[4 + arm]))
        ref = _failed_action_rates(float(np.float32(a)), c_max)
        mapping_error = max(mapping_error, float(np.max(np.abs(applied[:4] - ref[0]))),
                            float(np.max(np.abs(applied[4:] - ref[1]))))
    env_healthy_a = np.array(env_healthy)
    env_failed_a = np.array(env_failed)
    env_admissible = bool(all(is_admissible(float(t), float(w)) for t, w in env_healthy_a)
                          and all(is_admissible(float(t), float(w), rotor_failed=True)
                                  for t, w in env_failed_a))
    w13, w24 = hover_rotor_rates(**_physics(phi))
    fault = fault_hover_cone_rate(**_physics(phi))
    return {
        "phi": float(phi), "rotor_rate_max": w_max, "cone_rate_max": c_max,
        "theta_axis": theta_axis, "varpi_axis": varpi_axis, "normal_mask": normal, "loss_mask": loss,
        "zoom_theta_axis": zoom_theta, "zoom_normal_mask": zoom_normal,
        "healthy_boundary": boundary, "failed_segment": failed,
        "env_healthy": env_healthy_a, "env_failed": env_failed_a, "env_mapping_error": mapping_error,
        "env_admissible": env_admissible,
        "hover_points": np.array([[0.0, w13], [0.0, w24]]), "fault_hover_point": np.array([fault, 0.0]),
        "hover_admissible": bool(is_admissible(0.0, w13) and is_admissible(0.0, w24)),
        "fault_hover_admissible": bool(is_admissible(fault, 0.0, rotor_failed=True)),
        "hover_in_action_range": bool(max(w13, w24) <= w_max),
        "fault_hover_in_action_range": bool(fault <= c_max),
    }


# --------------------------------------------------------------------------------------------------
# checks, tables


def checks(data: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """The pass/fail checks of the reproduction: name, measured worst value, limit, passed."""
    out: list[dict[str, Any]] = []

    def add(name: str, value: float, limit: float, passed: bool) -> None:
        out.append({"check": name, "value": float(value), "limit": float(limit), "passed": bool(passed)})

    if "fig10" in data:
        v = float(np.max(data["fig10"]["abs_az"]))
        add("Fig. 10: max |a_z| at the eq. 28-29 hover rates [m/s²]", v, HOVER_AZ_LIMIT, v < HOVER_AZ_LIMIT)
    if "fig11" in data:
        v = float(np.max(np.abs(data["fig11"]["rel_error"])))
        add("Fig. 11: max |searched θ̇_c / eq. 32-33 − 1|", v, RATE_REL_LIMIT, v < RATE_REL_LIMIT)
    if "fig12" in data:
        v = abs(data["fig12"]["peak_error_hz"])
        add("Fig. 12: |PSD peak − θ̇_c/2π| [Hz]", v, PEAK_HZ_LIMIT, v < PEAK_HZ_LIMIT)
    if "fig13" in data:
        v = float(np.max(np.abs(data["fig13"]["power_rel_error"])))
        add("Fig. 13: max |power / (g·tan²φ)² − 1| (φ > 0)", v, POWER_REL_LIMIT, v < POWER_REL_LIMIT)
    if "fig14" in data:
        d = data["fig14"]
        ordered = bool(np.all(np.diff(d["centripetal_force"]) < 0) and np.all(np.diff(d["minus_range"]) > 0))
        add("Fig. 14: points ordered and mutually non-dominated (1 = yes)", float(ordered), 1.0, ordered)
    if "fig15" in data:
        d = data["fig15"]
        ok = d["env_admissible"] and d["hover_admissible"] and d["fault_hover_admissible"]
        add("Fig. 15: env actions, hover and fault hover admissible (1 = yes)", float(ok), 1.0, ok)
        add("Fig. 15: max |env applied rate − documented mapping| [rad/s]", d["env_mapping_error"], 1e-3,
            d["env_mapping_error"] < 1e-3)
    return out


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
# figures


def _pyplot() -> Any:
    try:
        import matplotlib
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("quadcone_gym.paper needs matplotlib to draw the figures: "
                          "pip install matplotlib (or quadcone-gym[train]); --no-figures skips them") from exc
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _plot_fig10(plt: Any, d: dict[str, Any]) -> Any:
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    ax.plot(d["phi_curve"], d["w13_curve"], color="tab:blue", label=r"$\varpi_1 = \varpi_3$, eq. 28")
    ax.plot(d["phi_curve"], d["w24_curve"], color="tab:red", label=r"$\varpi_2 = \varpi_4$, eq. 29")
    ax.plot(d["phi"], d["w13"], "*", color="tab:blue", ms=10,
            label=r"simulator: $a_z = 0$ ($\varpi_1, \varpi_3$)")
    ax.plot(d["phi"], d["w24"], "*", color="tab:red", ms=10,
            label=r"simulator: $a_z = 0$ ($\varpi_2, \varpi_4$)")
    ax.axvline(math.pi / 4, color="gray", ls="--", lw=1, label=r"$\phi = \pi/4$ (asymptote)")
    ax.set_ylim(0.0, 1.3 * float(np.max(d["w24"])))
    ax.set_xlim(0.0, math.pi / 4 * 1.04)
    ax.set_xlabel(r"cone angle $\phi$ [rad]")
    ax.set_ylabel(r"rotor-motor rate $\varpi$ [rad/s]")
    ax.set_title(f"Fig. 10: symmetric hover (max $|a_z|$ = {np.max(d['abs_az']):.1e} m/s²)")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    return fig


def _plot_fig11(plt: Any, d: dict[str, Any]) -> Any:
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(6.0, 5.0), sharex=True, height_ratios=[3, 1])
    ax.plot(d["phi_curve"], d["rate_curve"], color="tab:blue", label=r"$\dot\theta_c$, eq. 32-33")
    ax.plot(d["phi"], d["found"], "o", mfc="none", color="tab:red", label="simulator search")
    ax.set_ylabel(r"cone-motor rate $\dot\theta_c$ [rad/s]")
    ax.set_title(r"Fig. 11: fault-tolerant hover, $\varpi_i = 0$")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax2.plot(d["phi"], d["rel_error"], "o-", color="tab:red", ms=4)
    ax2.axhline(0.0, color="gray", lw=0.8)
    ax2.set_ylabel("relative error")
    ax2.set_xlabel(r"cone angle $\phi$ [rad]")
    ax2.grid(alpha=0.3)
    ax2.ticklabel_format(axis="y", style="sci", scilimits=(0, 0))
    fig.tight_layout()
    return fig


def _plot_fig12(plt: Any, d: dict[str, Any], window: float = 0.1) -> Any:
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(6.0, 6.0))
    n = int(round(window / d["dt"]))
    amp = d["amplitude_closed_form"]
    ax.plot(d["t"][:n], d["az"][:n], color="tab:blue", lw=1.2,
            label=rf"simulator $a_z$, $\dot\theta_c$ = {d['cone_rate']:.2f} rad/s")
    ax.axhline(amp, color="tab:red", ls="--", lw=1, label=r"$\pm g\,\tan^2\phi$")
    ax.axhline(-amp, color="tab:red", ls="--", lw=1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vertical acceleration [m/s²]")
    ax.set_title(rf"Fig. 12a: fault hover, $\phi$ = {d['phi']:.4f} rad (first {window:g} s)")
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)
    sel = d["freqs"] <= 200.0
    ax2.semilogy(d["freqs"][sel], np.maximum(d["psd"][sel], 1e-12), color="tab:blue", lw=1)
    ax2.plot([d["peak_hz"]], [d["peak_psd"]], "v", color="tab:red", ms=8,
             label=f"peak {d['peak_hz']:.3f} Hz")
    ax2.axvline(d["expected_hz"], color="tab:green", ls="--", lw=1,
                label=rf"$\dot\theta_c/2\pi$ = {d['expected_hz']:.3f} Hz")
    ax2.set_ylim(max(1e-12, float(d["peak_psd"]) * 1e-9), float(d["peak_psd"]) * 10)
    ax2.set_xlabel("frequency [Hz]")
    ax2.set_ylabel(r"PSD of $a_z$ [(m/s²)²/Hz]")
    ax2.set_title(f"Fig. 12b: power spectral density ({d['duration']:g} s record, Hann window)")
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def _plot_fig13(plt: Any, d: dict[str, Any]) -> Any:
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    ax.plot(d["rate_curve"], d["power_curve"], color="tab:blue",
            label=r"$(g\,\tan^2\phi)^2$ against $\dot\theta_c(\phi)$")
    ax.plot(d["rate"], d["power"], "o", mfc="none", color="tab:red", label="simulator")
    for phi, x, y in zip(d["phi"], d["rate"], d["power"], strict=True):
        if phi < 0.2:  # the low-φ points crowd together near zero power
            continue
        ax.annotate(f"{phi:.2f}", (x, y), textcoords="offset points", xytext=(-6, 6), fontsize=7)
    ax.set_xlabel(r"cone-motor rate $\dot\theta_c$ [rad/s]")
    ax.set_ylabel("oscillation power [(m/s²)²]")
    ax.set_title(r"Fig. 13: power of the $a_z$ oscillation (labels: $\phi$ [rad])")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    return fig


def _plot_fig14(plt: Any, d: dict[str, Any]) -> Any:
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    ax.plot(d["minus_range_curve"], d["centripetal_force_curve"], color="gray", lw=1,
            label=r"$(-R(\phi), F_C(\phi))$, $\phi \in [0, \pi/4]$")
    sc = ax.scatter(d["minus_range"], d["centripetal_force"], c=d["mu"] / d["mu_zero"], cmap="viridis",
                    zorder=3, label="argmin of eq. 36")
    fig.colorbar(sc, ax=ax, label=r"$\mu / \mu_0$")
    ax.set_xlabel(r"$-R$ (negative range) [m]")
    ax.set_ylabel(r"centripetal force $F_C$ [N]")
    ax.set_title("Fig. 14: Pareto frontier (weighted sum)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def _plot_fig15(plt: Any, d: dict[str, Any]) -> Any:
    from matplotlib.colors import ListedColormap

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10.0, 4.4), width_ratios=[2, 1])
    shade = ListedColormap(["white", "#9ecae1"])
    panels = ((ax, d["theta_axis"], d["normal_mask"]), (ax2, d["zoom_theta_axis"], d["zoom_normal_mask"]))
    for a, th, mask in panels:
        a.pcolormesh(th, d["varpi_axis"], mask.astype(float), cmap=shade, vmin=0, vmax=1, shading="nearest",
                     rasterized=True)
        loss = d["loss_mask"] if a is ax else None
        if loss is not None:
            th_l = d["theta_axis"][loss]
            a.plot([th_l.min(), th_l.max()], [0.0, 0.0], color="#3182bd", lw=5, solid_capstyle="butt",
                   label=r"eq. 37, loss in thrust ($\varpi = 0$, $\dot\theta \geq 0$)")
        b = d["healthy_boundary"]
        a.plot(np.r_[b[:, 0], b[:1, 0]], np.r_[b[:, 1], b[:1, 1]], color="k", lw=1.2,
               label="env action range, healthy")
        a.plot(d["env_healthy"][:, 0], d["env_healthy"][:, 1], ".", color="k", ms=3,
               label="env applied rates (sampled actions)")
        if a is ax:
            f = d["failed_segment"]
            a.plot(f[:, 0], f[:, 1] + 0.012 * d["varpi_axis"][-1], color="tab:orange", lw=2,
                   label=r"env action range, rotors failed (drawn just above $\varpi = 0$)")
            a.plot(d["env_failed"][:, 0], d["env_failed"][:, 1], "|", color="tab:orange", ms=10)
            a.plot(*d["fault_hover_point"], "D", color="tab:red", ms=7,
                   label=rf"fault hover $\dot\theta_c$ = {d['fault_hover_point'][0]:.1f} rad/s")
        hp = d["hover_points"]
        a.plot(hp[:, 0], hp[:, 1], "*", color="tab:red", ms=11, label=r"hover $\varpi$ of eq. 28-29")
        a.set_xlabel(r"cone-motor rate $\dot\theta$ [rad/s]")
        a.grid(alpha=0.3)
    ax.fill_between([], [], color="#9ecae1", label=r"eq. 37, normal mode ($\varpi \geq 10|\dot\theta|$)")
    ax.set_ylabel(r"rotor-motor rate $\varpi$ [rad/s]")
    ax.set_title(rf"Fig. 15: admissible inputs, $\phi$ = {d['phi']:.4f} rad")
    ax.legend(fontsize=7, loc="upper right")
    ax2.set_title("normal mode (zoom)")
    fig.tight_layout()
    return fig


_PLOTTERS: dict[str, Callable[[Any, dict[str, Any]], Any]] = {
    "fig10": _plot_fig10, "fig11": _plot_fig11, "fig12": _plot_fig12,
    "fig13": _plot_fig13, "fig14": _plot_fig14, "fig15": _plot_fig15,
}


# --------------------------------------------------------------------------------------------------
# command


def run(*, progress: bool = False) -> dict[str, dict[str, Any]]:
    """All the data of Figures 10-15 with the defaults (the rates searched for Fig. 11 are reused)."""
    data: dict[str, dict[str, Any]] = {}
    data["fig10"] = fig10_data(progress=progress)
    data["fig11"] = fig11_data(progress=progress)
    fig11 = data["fig11"]
    idx = int(np.argmin(np.abs(fig11["phi"] - math.pi / 10)))
    rate = float(fig11["found"][idx]) if abs(fig11["phi"][idx] - math.pi / 10) < 1e-12 else None
    data["fig12"] = fig12_data(cone_rate=rate)
    data["fig13"] = fig13_data(fig11["phi"], rates=fig11["found"], progress=progress)
    data["fig14"] = fig14_data()
    data["fig15"] = fig15_data()
    return data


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


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m quadcone_gym.paper --out DIR``: figures, CSV and Markdown table into DIR."""
    parser = argparse.ArgumentParser(prog="python -m quadcone_gym.paper",
                                     description="Reproduce the paper's Figures 10-15 from the simulator.")
    parser.add_argument("--out", default="paper-results", help="output folder (created; default %(default)s)")
    parser.add_argument("--dpi", type=int, default=110, help="PNG resolution (default %(default)s)")
    parser.add_argument("--no-figures", action="store_true", help="write only the CSV and Markdown table")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.add_argument("--doc", metavar="PATH",
                        help="also update the blocks of this Markdown file that quote results.md "
                             "(e.g. docs/paper.md)")
    args = parser.parse_args(None if argv is None else list(argv))
    if args.doc is not None and not os.path.isfile(args.doc):
        parser.error(f"--doc {args.doc} is invalid: no such file")
    if args.dpi < 10:
        parser.error(f"--dpi {args.dpi} is invalid: must be >= 10")
    plt = None if args.no_figures else _pyplot()  # fail early, before the sweeps
    start = time.perf_counter()
    data = run(progress=not args.no_progress)
    os.makedirs(args.out, exist_ok=True)
    written = []
    if plt is not None:
        for key, plot in _PLOTTERS.items():
            fig = plot(plt, data[key])
            path = os.path.join(args.out, FIGURE_FILES[key])
            fig.savefig(path, dpi=args.dpi, metadata={"Software": None})
            plt.close(fig)
            written.append(path)
    elapsed = time.perf_counter() - start
    _write_csv(os.path.join(args.out, CSV_FILE), _rows(data))
    flags = (" --no-figures" if args.no_figures else "") + (f" --dpi {args.dpi}" if args.dpi != 110 else "")
    flags += f" --doc {args.doc}" if args.doc is not None else ""
    command = f"python -m quadcone_gym.paper --out {args.out}{flags}"
    markdown = _markdown(data, command, elapsed)
    with open(os.path.join(args.out, MARKDOWN_FILE), "w", encoding="utf-8") as fh:
        fh.write(markdown)
    written += [os.path.join(args.out, CSV_FILE), os.path.join(args.out, MARKDOWN_FILE)]
    if args.doc is not None:
        with open(args.doc, encoding="utf-8") as fh:
            doc = fh.read()
        with open(args.doc, "w", encoding="utf-8") as fh:
            fh.write(sync_doc(doc, markdown))
        written.append(args.doc)
    results = checks(data)
    for c in results:
        print(f"{'pass' if c['passed'] else 'FAIL'}  {c['check']}: {c['value']:.3g} (limit {c['limit']:.3g})")
    print(f"wrote {len(written)} files to {args.out} in {elapsed:.1f} s")
    return 0 if all(c["passed"] for c in results) else 1


if __name__ == "__main__":
    sys.exit(main())
