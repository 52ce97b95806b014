"""Named fault patterns and conditions of ``QuadCone-v1``: the rows of the robustness suite.

Each is a dict of env keyword arguments over the ``v1`` preset, so a row is reproduced by
``gym.make("QuadCone-v1", **fault_pattern(...), **condition(...))``. The figures of the conditions are
read from the preset itself (its lag range, sensor figures, randomisation half-widths and gust peak), so
that they follow the preset if it changes:

- ``defaults``: v1 as it is;
- ``latency_drawn``: v1 with the loop latency of `LATENCY` drawn per episode (v1's own delays are 0; the
  robust policy, ``train/hyperparams/robust.yml``, is trained with these ranges);
- ``<part>`` (``lag``, ``noise``, ``model``, ``gusts``, ``latency``): that realism part alone at the upper
  bound of its training range, every other part at the mild end of its range: no sensor noise, the nominal
  model, still air, no delay, and the motor time constants at the bottom of ``motor_tau_range`` (v1: 10 ms;
  a motor without lag lies outside the training range);
- ``all``: every part at once at its upper bound;
- ``<part>_x1.5`` and ``all_x1.5``: the same 1.5 times beyond (beyond the training ranges);
- ``ideal``: every part off, motors without lag: v0's vehicle with v1's faults and observation (beyond the
  training range of the lag).

What "at the upper bound" means per part:

- ``lag``: both motor time constants fixed at the top of ``motor_tau_range`` (v1: 50 ms);
- ``noise``: every sensor noise and bias figure of v1 (they are not drawn, so the range is the figure);
- ``model``: the corner of the randomisation box that asks most of the motors: mass and body inertia at
  nominal·(1 + r), k_f at nominal·(1 − r) and k_m at nominal·(1 + r), fixed, with the action scaling and
  the start's rates left those of the nominal vehicle (as under randomisation: the controller does not
  know the true parameters);
- ``gusts``: v1's gusts with their peak bound ``gust_max`` (v1: 0.5 m·g; each gust's peak is drawn
  below it);
- ``latency``: both delays fixed at the top of their `LATENCY` ranges (10 ms observation, 20 ms actuation:
  30 ms around the loop).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from . import _core

#: Fault-pattern families, in the order of ``fault_pattern_weights``.
FAMILIES: tuple[str, ...] = tuple(_core.FAULT_PATTERNS)
#: Realism parts of the conditions.
PARTS = ("lag", "noise", "model", "gusts", "latency")
#: The loop latency of the training ranges (v1's preset has none): the observation and the actuation delay,
#: each drawn per episode in its range [s], up to 30 ms around the loop (docs/SCENARIO.md, "Loop latency").
LATENCY: dict[str, tuple[float, float]] = {"observation_delay_range": (0.0, 0.01), "action_delay_range": (0.0, 0.02)}
SENSOR_KEYS = tuple(f"{kind}_{group}" for kind in ("noise", "bias") for group in _core.SENSOR_GROUPS)
MODEL_KEYS = ("randomize_mass", "randomize_inertia", "randomize_k_f", "randomize_k_m", "randomize_arm_length")
#: How far beyond the training ranges the ``_x1.5`` conditions go.
BEYOND = 1.5
#: ``gust_max`` that scales the gusts to nothing while they are still drawn, so that every other draw of an
#: episode stays the same (the measurements of the gusts' share in train/).
GUSTS_OFF = 1e-12


@lru_cache(maxsize=1)
def preset_v1() -> dict[str, Any]:
    """The v1 preset's full configuration (keyword -> value)."""
    return dict(_core.EnvCoreHandle(1, 1, 0, preset="v1").config())


def fault_pattern(family: str, at_start: bool) -> dict[str, Any]:
    """Keyword arguments for one fault-pattern family of v1, drawn uniformly among its members (e.g. any
    one of the four arms for ``single``), striking at the first step or mid-flight (inside
    ``fault_window``)."""
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {', '.join(FAMILIES)}, got {family!r}")
    weights = [1.0 if f == family else 0.0 for f in FAMILIES]
    return {"mode": "fault_injection", "failed_rotors": "random", "fault_pattern_weights": weights,
            "fault_at_start_probability": 1.0 if at_start else 0.0}


#: Row names of the fault patterns: ``none`` and ``<family>/start``, ``<family>/mid`` for the others.
PATTERNS: tuple[str, ...] = ("none", *(f"{f}/{t}" for f in FAMILIES if f != "none" for t in ("start", "mid")))


def pattern(name: str) -> dict[str, Any]:
    """The keyword arguments of a row of `PATTERNS`."""
    if name == "none":
        return fault_pattern("none", True)
    family, _, timing = name.partition("/")
    if name not in PATTERNS:
        raise ValueError(f"pattern must be one of {', '.join(PATTERNS)}, got {name!r}")
    return fault_pattern(family, timing == "start")


def part_off(part: str, ideal: bool = False) -> dict[str, Any]:
    """Keyword arguments putting one realism part at the mild end of its v1 range (``ideal``: off, i.e.
    motors without lag)."""
    if part == "lag":
        tau = 0.0 if ideal else float(preset_v1()["motor_tau_range"][0])
        return {"motor_tau_range": [tau, tau]}
    if part == "noise":
        return {k: 0.0 for k in SENSOR_KEYS}
    if part == "model":
        return {k: 0.0 for k in MODEL_KEYS}
    if part == "gusts":
        return {"gust_max": 0.0, "gust_moment_max": 0.0, "wind_max": 0.0}
    if part == "latency":
        return {}
    raise ValueError(f"part must be one of {', '.join(PARTS)}, got {part!r}")


def part_at(part: str, scale: float) -> dict[str, Any]:
    """Keyword arguments putting one realism part at ``scale`` times the upper bound of its v1 range
    (see the module's docstring)."""
    v1 = preset_v1()
    if part == "lag":
        tau = float(v1["motor_tau_range"][1]) * scale
        return {"motor_tau_range": [tau, tau]}
    if part == "noise":
        return {k: float(v1[k]) * scale for k in SENSOR_KEYS}
    if part == "model":
        out: dict[str, Any] = {k: 0.0 for k in MODEL_KEYS}
        rm, ri, rf, rk = (float(v1[f"randomize_{n}"]) * scale for n in ("mass", "inertia", "k_f", "k_m"))
        out.update(mass=v1["mass"] * (1 + rm), body_inertia=[i * (1 + ri) for i in v1["body_inertia"]],
                   k_f=v1["k_f"] * (1 - rf), k_m=v1["k_m"] * (1 + rk),
                   cone_rate_max=v1["cone_rate_max"], rotor_rate_max=v1["rotor_rate_max"])
        return out
    if part == "gusts":
        return {"gust_max": float(v1["gust_max"]) * scale,
                "gust_moment_max": float(v1["gust_moment_max"]) * scale, "wind_max": float(v1["wind_max"]) * scale}
    if part == "latency":
        return latency(scale * LATENCY["observation_delay_range"][1], scale * LATENCY["action_delay_range"][1])
    raise ValueError(f"part must be one of {', '.join(PARTS)}, got {part!r}")


def latency(observation: float, action: float) -> dict[str, Any]:
    """Keyword arguments fixing the observation and the actuation delay [s] (to the nearest physics step of
    v1's ``dt``)."""
    dt = float(preset_v1()["dt"])
    return {"observation_delay": round(observation / dt), "action_delay": round(action / dt)}


def condition(name: str) -> dict[str, Any]:
    """The keyword arguments of a row of `CONDITIONS`."""
    if name not in CONDITIONS:
        raise ValueError(f"condition must be one of {', '.join(CONDITIONS)}, got {name!r}")
    base, _, beyond = name.partition("_x")
    scale = BEYOND if beyond else 1.0
    if base == "defaults":
        return {}
    if base == "latency_drawn":
        return {k: list(v) for k, v in LATENCY.items()}
    out: dict[str, Any] = {}
    for part in PARTS:
        out.update(part_at(part, scale) if base in (part, "all") else part_off(part, ideal=base == "ideal"))
    return out


#: Row names of the conditions.
CONDITIONS: tuple[str, ...] = ("defaults", "latency_drawn", *PARTS, "all",
                               *(f"{p}_x{BEYOND:g}" for p in (*PARTS, "all")), "ideal")


def beyond_training(name: str) -> bool:
    """Whether a condition lies beyond the training ranges of v1."""
    return "_x" in name or name == "ideal"


def describe(kwargs: dict[str, Any]) -> str:
    """Keyword arguments as ``key=value`` text, floats to 4 significant digits."""

    def fmt(v: Any) -> str:
        if isinstance(v, float):
            return f"{v:.4g}"
        if isinstance(v, (list, tuple)):
            return "[" + ",".join(fmt(x) for x in v) + "]"
        return str(v)

    return " ".join(f"{k}={fmt(v)}" for k, v in kwargs.items())
