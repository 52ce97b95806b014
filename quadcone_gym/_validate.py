"""Argument checks shared by the public entry points: every error names the argument."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["SEED_MAX", "as_action", "as_real_array", "check_choice", "check_count", "check_real", "check_seed",
           "check_size"]

#: The largest seed: each environment's generator is seeded with a 64-bit integer, so that two different
#: seeds always give different random streams.
SEED_MAX = 2**64 - 1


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


def as_action(name: str, value: Any, shape: tuple[int, ...]) -> NDArray[np.float32]:
    """An action array (any real dtype) as float32 of exactly ``shape``, finite in its own precision and
    clipped to [-1, 1] before the cast (so that a finite float64 beyond float32's range is clipped, not
    turned into infinity)."""
    if isinstance(value, np.ndarray) and value.dtype == np.float32 and value.shape == shape \
            and value.flags.c_contiguous and np.isfinite(value).all():
        return value  # the core clips
    return np.clip(as_real_array(name, value, shape), -1.0, 1.0).astype(np.float32)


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


def check_count(name: str, value: Any, high: int = 2**32 - 1) -> int:
    """``value`` as an int in [1, high] (a count of envs, threads or steps); anything else is a ValueError."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= high:
        raise ValueError(f"{name} = {value!r} is invalid: must be an int in [1, {high}]")
    return int(value)


def check_seed(name: str, value: Any, span: int = 1) -> int:
    """``value`` as a seed: an int in [0, 2**64 - span] (``span`` consecutive seeds ``value + i`` are used,
    one per sub-env, each within 64 bits). Bools, floats and strings are a TypeError, other ints a
    ValueError; both name the argument."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an int in [0, 2**64 - 1] or None, got {value!r}")
    high = SEED_MAX - (span - 1)
    if not 0 <= int(value) <= high:
        extra = f" ({span} sub-envs get seed + 0 .. seed + {span - 1})" if span > 1 else ""
        raise ValueError(f"{name} = {value!r} is invalid: must be an int in [0, {high}]{extra}")
    return int(value)


def check_size(name: str, value: Any) -> tuple[int, int]:
    """``value`` as an image size (width, height): two ints in [1, 8192]."""
    try:
        w, h = value
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is invalid: must be (width, height), two ints in [1, 8192]") from None
    for v in (w, h):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) or not 1 <= v <= 8192:
            raise ValueError(f"{name} = {value!r} is invalid: must be (width, height), two ints in [1, 8192]")
    return int(w), int(h)
