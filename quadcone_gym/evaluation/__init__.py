"""Evaluation as a library: the protocol (`protocol`), and the tools built on it."""

from __future__ import annotations

from .protocol import (
    FIRST_DEVELOPMENT_SEED,
    FIRST_SEED,
    N_EPISODES,
    PROTOCOL_SEEDS,
    SUCCESS_DISTANCE,
    development_seeds,
    is_success,
    overlaps_protocol,
    protocol_seeds,
)

__all__ = [
    "FIRST_DEVELOPMENT_SEED",
    "FIRST_SEED",
    "N_EPISODES",
    "PROTOCOL_SEEDS",
    "SUCCESS_DISTANCE",
    "development_seeds",
    "is_success",
    "overlaps_protocol",
    "protocol_seeds",
]
