"""The evaluation protocol (docs/EVALUATION.md), each fact once: the reset seeds of every reported number,
the development seeds, and the success rule. Everything that evaluates, trains or reports imports them from
here."""

from __future__ import annotations

#: The env of the hover rows (the robustness suite and the tasks name theirs).
ENV_ID = "QuadCone-v0"
#: Reported numbers use the reset seeds FIRST_SEED, FIRST_SEED + 1, ... (N_EPISODES of them): 1000-1099.
FIRST_SEED = 1000
N_EPISODES = 100
PROTOCOL_SEEDS = range(FIRST_SEED, FIRST_SEED + N_EPISODES)
#: Seeds for choosing anything (configurations, checkpoints, learning curves): FIRST_DEVELOPMENT_SEED and up.
FIRST_DEVELOPMENT_SEED = 20_000
#: An episode succeeds when it survives to the time limit and its distance to the target, at the reset and
#: after every step, never exceeds this (m).
SUCCESS_DISTANCE = 0.5


def protocol_seeds(n: int = N_EPISODES) -> list[int]:
    """The first ``n`` protocol seeds (1000, 1001, ...)."""
    return list(range(FIRST_SEED, FIRST_SEED + n))


def development_seeds(n: int, first: int = FIRST_DEVELOPMENT_SEED) -> list[int]:
    """``n`` development seeds from ``first`` (20000 and up by default)."""
    return list(range(first, first + n))


def overlaps_protocol(first: int, count: int = 1) -> bool:
    """Whether the seeds ``first .. first + count - 1`` meet the protocol seeds 1000-1099."""
    return count > 0 and first <= PROTOCOL_SEEDS[-1] and first + count - 1 >= PROTOCOL_SEEDS[0]


def seed_span(first: int = FIRST_SEED, n: int = N_EPISODES) -> str:
    """The seeds ``first .. first + n - 1`` as the docs write them ("1000-1099")."""
    return f"{first}-{first + n - 1}"


def is_success(survived: bool, max_distance: float) -> bool:
    """The success rule: survived to the time limit, and never farther than `SUCCESS_DISTANCE` from the
    target (``max_distance``: the largest distance at the reset and after every step)."""
    return bool(survived) and float(max_distance) <= SUCCESS_DISTANCE
