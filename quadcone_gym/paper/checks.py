"""The pass/fail checks of the paper reproduction, and their limits."""

from __future__ import annotations

from typing import Any

import numpy as np

#: Limits of the checks (see `checks`).
HOVER_AZ_LIMIT = 1e-6  # m/s², Fig. 10
RATE_REL_LIMIT = 5e-3  # Fig. 11, relative
PEAK_HZ_LIMIT = 1.0  # Hz, Fig. 12
POWER_REL_LIMIT = 1e-2  # Fig. 13, relative
MAPPING_ERROR_LIMIT = 1e-3  # rad/s, Fig. 15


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
        add("Fig. 15: max |env applied rate − documented mapping| [rad/s]", d["env_mapping_error"],
            MAPPING_ERROR_LIMIT, d["env_mapping_error"] < MAPPING_ERROR_LIMIT)
    return out
