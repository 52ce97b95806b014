"""Argument checks shared by the public entry points: every error names the argument."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["as_real_array", "check_choice", "check_count", "check_real"]


def as_real_array(
    name: str, value: Any, shape: tuple[int, ...], dtype: type = np.float64, finite: bool = True
) -> NDArray[Any]:
    """``value`` as a C-contiguous array of ``dtype`` with exactly ``shape``.

    Raises TypeError for values that are not real numbers (bool, complex, strings, objects) and
    ValueError for a wrong shape or, with ``finite``, NaN or infinity.
    """
    try:
        arr = np.asarray(value)
    except Exception as exc:  # ragged sequences and the like
        raise TypeError(f"{name} must be an array of real numbers, got {value!r}") from exc
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"{name} must contain real numbers, got dtype {arr.dtype} ({value!r})")
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    out: NDArray[Any] = np.ascontiguousarray(arr, dtype=dtype)
    if finite and not np.all(np.isfinite(out)):
        bad = np.flatnonzero(~np.isfinite(out))[0]
        raise ValueError(f"{name} must be finite, got {out.flat[bad]} at flat index {bad}")
    return out


def check_real(name: str, value: Any, low: float | None = None, high: float | None = None) -> float:
    """``value`` as a finite float inside [low, high] where given."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    if (low is not None and v < low) or (high is not None and v > high):
        raise ValueError(f"{name} = {v} is out of range [{low}, {high}]")
    return v


def check_choice(name: str, value: Any, allowed: tuple[str, ...]) -> str:
    """``value`` if it is one of ``allowed``."""
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} = {value!r} is invalid: must be one of {', '.join(map(repr, allowed))}")
    return value


def check_count(name: str, value: Any) -> int:
    """``value`` as an int >= 1 (a count of envs, threads or steps); anything else is a ValueError."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} = {value!r} is invalid: must be an int >= 1")
    return int(value)
