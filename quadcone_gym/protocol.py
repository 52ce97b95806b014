"""The evaluation protocol (docs/EVALUATION.md), each fact once: the reset seeds of every reported number,
the development seeds, the success rule, and the rule that keeps training off the reported seeds. Everything
that evaluates, trains or reports imports them from here (`quadcone_gym.evaluation` hands them on).

Training seeds: a training run never resets an env with one of the reported evaluation's seeds, 1000-1099.

- A range a user gives (``train.py --seed S``: sub-env i resets with S + i; the periodic evaluation's
  ``--eval-seed``) is refused when it meets them (`check_seed_range`).
- A range a run derives from it lies past them: the next segment of a resumed run takes the next block of
  seeds, skipping over the protocol's (`segment_seed`); a curriculum phase moves the run's seeds up by whole
  blocks of `CURRICULUM_SEED_BLOCK` (`curriculum_seed`); RLlib's env runners reset from `RLLIB_SEED_BASE` up
  (`runner_seeds`). Both bases lie above the protocol's seeds, so that no nonnegative seed maps onto them.

The values are those the committed models were trained with: a change here changes their runs.
"""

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


# --- training seeds: never the protocol's ------------------------------------------------------------------
#: A curriculum phase k (0, 1, ...) reseeds the training env with ``CURRICULUM_SEED_BLOCK * (k + 1) + seed``.
CURRICULUM_SEED_BLOCK = 1_000_000
#: RLlib's env runner reset with seed s resets its sub-env i with ``RLLIB_SEED_BASE + s * N + i`` (N sub-envs).
RLLIB_SEED_BASE = 2**20
assert min(CURRICULUM_SEED_BLOCK, RLLIB_SEED_BASE) > PROTOCOL_SEEDS[-1], "the bases lie above the protocol seeds"


def check_seed_range(first: int, count: int, what: str) -> None:
    """Refuses (ValueError) the ``what`` seeds ``first .. first + count - 1`` when they meet the protocol's."""
    if overlaps_protocol(first, count):
        raise ValueError(
            f"{what} seeds {first}..{first + count - 1} overlap the reserved evaluation seeds "
            f"{PROTOCOL_SEEDS[0]}..{PROTOCOL_SEEDS[-1]}; choose another seed"
        )


def segment_seed(seed: int, n_envs: int, segment: int) -> int:
    """The first training seed of segment ``segment`` of a resumed run (0: the run's own ``--seed``):
    the next block of ``n_envs`` seeds after the previous segment's, skipping 1000-1099, so that a
    resumed run does not replay the episodes it started with."""
    first = seed
    for _ in range(segment):
        first += n_envs
        if overlaps_protocol(first, n_envs):
            first = PROTOCOL_SEEDS[-1] + 1
    return first


def curriculum_seed(phase: int, seed: int) -> int:
    """The seed with which curriculum phase ``phase`` (0, 1, ...) reseeds a run whose seed is ``seed``: whole
    blocks of `CURRICULUM_SEED_BLOCK` above it, past the protocol's seeds."""
    return CURRICULUM_SEED_BLOCK * (phase + 1) + seed


def runner_seeds(seed: int, num_envs: int) -> list[int]:
    """The reset seeds of the ``num_envs`` sub-envs of an RLlib env runner that RLlib resets with ``seed``
    (``--seed`` + the runner's index): distinct for every runner and sub-env, from `RLLIB_SEED_BASE` up."""
    return [RLLIB_SEED_BASE + seed * num_envs + i for i in range(num_envs)]
