"""The data behind Figures 10-15, computed from the simulator and the closed forms of `quadcone_gym._core`.

Every function returns plain data (dicts of floats and numpy arrays) and needs neither matplotlib nor
tqdm (progress bars are drawn only when asked for and tqdm is installed). `run` computes them all with
the defaults, as ``python -m quadcone_gym.paper`` does.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterable, Iterator, Sequence
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from .. import _core
from .._core import (
    centripetal_force,
    cone_range,
    default_params,
    fault_hover_cone_rate,
    fault_hover_oscillation_amplitude,
    hover_rotor_rates,
    is_admissible,
    trade_off_cost,
    trade_off_minimizer,
)
from ..sim import QuadConeSim

FloatArray = NDArray[np.float64]
T = TypeVar("T")

#: φ of the simulator-confirmed hover points of Fig. 10: kπ/32, k = 0..7 (all in [0, π/4)).
DEFAULT_HOVER_PHIS: tuple[float, ...] = tuple(k * math.pi / 32 for k in range(8))
#: φ of the fault-hover sweep of Fig. 11 and 13: kπ/40, k = 0..9 (includes π/10).
DEFAULT_FAULT_PHIS: tuple[float, ...] = tuple(k * math.pi / 40 for k in range(10))
#: μ of the weighted-sum sweep of Fig. 14, as fractions of μ_0 (above μ_0 the minimiser is φ = 0).
DEFAULT_MU_FRACTIONS: tuple[float, ...] = (0.0,) + tuple(0.10 + 0.05 * k for k in range(18))

CONE_HOVER_ANGLES = tuple(_core.HOVER_CONE_ANGLES)  # θ of the symmetric hover (Section IV)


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


def _action_rates(core: Any, a: float, b: float, rotor_failed: bool) -> tuple[float, float]:
    """(θ̇, ϖ) of one arm for cone action ``a`` and rotor action ``b``, by the environment's own action
    mapping (``core`` is the env's `EnvCoreHandle`; all four arms get the same action)."""
    rates = core.map_action(np.array([a] * 4 + [b] * 4, dtype=np.float64), rotor_failed)
    return float(rates[0]), float(rates[4])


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
    ``failed_segment`` are the images of the action box under the env's action mapping (the table in
    ``QuadConeEnv``'s docstring, computed by its core's ``map_action``); the rates the env applies in a
    step for ``env_samples``² healthy actions and ``env_samples`` failed actions are in ``env_healthy`` /
    ``env_failed``, and ``env_mapping_error`` is their largest difference from that mapping.
    """
    from ..envs import QuadConeEnv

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
    core = env_h._core
    boundary = np.array([_action_rates(core, a, b, False) for a, b in _square_boundary(boundary_points)])
    failed = np.array([_action_rates(core, a, 0.0, True) for a in np.linspace(-1.0, 1.0, boundary_points)])

    # The rates the environment applies in a step, for a grid of actions (all four arms get the same action).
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
            ref = core.map_action(action.astype(np.float64), False)
            mapping_error = max(mapping_error, float(np.max(np.abs(applied - ref))))
    env_f = QuadConeEnv(phi=phi, mode="rotor_loss")
    env_failed = []
    for a in samples:
        env_f.reset(seed=0, options={"perturb": False})
        action = np.array([a] * 4 + [0.0] * 4, dtype=np.float32)
        applied = env_f.step(action)[4]["applied_rates"]
        for arm in range(4):
            env_failed.append((applied[arm], applied[4 + arm]))
        ref = env_f._core.map_action(action.astype(np.float64), True)
        mapping_error = max(mapping_error, float(np.max(np.abs(applied - ref))))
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
# all figures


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
