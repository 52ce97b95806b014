"""Level-attitude trim: how hard the healthy vehicle can push sideways with its body level.

A conventional quadrotor must tilt by atan(a/g) to accelerate horizontally at a. The quad-cone-rotor can tilt
its four thrust axes on their cones instead (each up to 2φ from body Z, outward along its arm at θ_i = π,
eq. 6 and 38) and keep its body level. `level_trim` finds the largest horizontal acceleration it can hold so:
body level and at rest, cones held (θ̇_i = 0, so eq. 37's normal mode holds for any ϖ_i ≥ 0), rotor rates
within the env's range [0, ϖ_max] (ϖ_max = 2·ϖ_2 of eq. 29, the action mapping's), and the vertical and the
angular accelerations zero. The accelerations are the core's (`quadcone_gym.lqr.state_derivative`:
`QuadConeBatchSim` with ideal motors, zero physics steps). The optimisation is scipy's SLSQP from several
starts (scipy is in the ``benchmark`` extra).

This bounds what level flight can hold in trim; `train/level_flight.py` sets it against the tracking task's
reference family and v1's gusts (``docs/tracking.md``, "Can it fly level?").
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core, lqr

__all__ = ["LevelTrim", "level_accelerations", "level_trim", "rotor_rate_max"]


def rotor_rate_max(params: Mapping[str, Any]) -> float:
    """ϖ_max of the env's action mapping: twice ϖ_2 of eq. 29 [rad/s]."""
    return 2.0 * float(_core.hover_rotor_rates(phi=params["phi"], mass=params["mass"], gravity=params["gravity"],
                                               k_f=params["k_f"])[1])


def level_accelerations(params: Mapping[str, Any], cone_angles: ArrayLike,
                        rotor_rates: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The linear (world frame) and angular (body frame) accelerations of level vehicles at rest, for a batch of
    cone angles θ_1..4 [rad] and rotor rates ϖ_1..4 [rad/s] with the cones held: (K, 4) each -> (K, 3) each
    (`quadcone_gym.lqr.state_derivative` at the level, resting state)."""
    theta = np.atleast_2d(np.asarray(cone_angles, dtype=np.float64))
    rates = np.atleast_2d(np.asarray(rotor_rates, dtype=np.float64))
    x = np.zeros((len(theta), lqr.N_STATE))
    x[:, lqr.CONES] = theta - lqr.HOVER_CONE_ANGLES
    f = lqr.state_derivative(params, x, np.concatenate([np.zeros_like(rates), rates], axis=1))
    return f[:, lqr.VEL], f[:, lqr.RATES]


@dataclass(frozen=True)
class LevelTrim:
    """A level trim: the horizontal acceleration [m/s²] it holds along ``heading`` (rad from world X), and
    its inputs. ``residual`` is the largest of its vertical [m/s²], cross-heading [m/s²] and angular [rad/s²]
    accelerations (zero at an exact trim)."""

    heading: float
    acceleration: float
    cone_angles: tuple[float, ...]
    rotor_rates: tuple[float, ...]
    residual: float


def level_trim(params: Mapping[str, Any] | None = None, heading: float = 0.0, *, w_max: float | None = None,
               starts: int = 24, seed: int = 0) -> LevelTrim:
    """The largest horizontal acceleration along ``heading`` that the level vehicle of ``params`` (default
    Fig. 9's) holds in trim (the module's conditions) with rotor rates in [0, ``w_max``] (default
    `rotor_rate_max` of ``params``), the best of ``starts`` SLSQP runs from random inputs drawn with ``seed``."""
    from scipy.optimize import minimize

    p = dict(_core.default_params() if params is None else params)
    w_max = rotor_rate_max(p) if w_max is None else float(w_max)
    e = np.array([np.cos(heading), np.sin(heading), 0.0])
    side = np.array([-np.sin(heading), np.cos(heading), 0.0])

    def accelerations(z: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        a, alpha = level_accelerations(p, z[None, :4], z[None, 4:])
        return a[0], alpha[0]

    def constraints(z: NDArray[np.float64]) -> NDArray[np.float64]:
        a, alpha = accelerations(z)
        return np.concatenate([[a[2], a @ side], alpha])

    rng = np.random.default_rng(seed)
    best = None
    for _ in range(starts):
        z0 = np.concatenate([rng.uniform(0.0, 2 * np.pi, 4), rng.uniform(0.3, 0.8, 4) * w_max])
        r = minimize(lambda z: -(accelerations(z)[0] @ e), z0, method="SLSQP",
                     bounds=[(None, None)] * 4 + [(0.0, w_max)] * 4,
                     constraints=[{"type": "eq", "fun": constraints}], options={"maxiter": 300, "ftol": 1e-12})
        if r.success and np.max(np.abs(constraints(r.x))) < 1e-6 and (best is None or r.fun < best.fun):
            best = r
    if best is None:
        raise RuntimeError(f"no level trim found along heading {heading} rad in {starts} starts")
    return LevelTrim(heading=float(heading), acceleration=float(-best.fun),
                     cone_angles=tuple(float(x) for x in np.mod(best.x[:4], 2 * np.pi)),
                     rotor_rates=tuple(float(x) for x in best.x[4:]),
                     residual=float(np.max(np.abs(constraints(best.x)))))
