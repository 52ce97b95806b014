"""Property test over every keyword argument of the envs: values of every kind (NaN, infinities, huge,
negative, zero, wrong types, numpy scalars, ints of 64 bits and more, empty and repeated lists) either
give a TypeError or ValueError that names an argument passed, or an env whose observations stay finite
and inside the observation Box for 200 random steps after reset, on several seeds. Nothing may panic
(pyo3's PanicException is not an Exception and would escape the test's handler) or abort the process.

Hypothesis profiles: ``ci`` (the default; 5000 examples, derandomised so that a CI run is repeatable) and
``explore`` (random examples, 20000; ``HYPOTHESIS_PROFILE=explore pytest -m "" tests/test_keyword_properties.py``).
Marked slow (minutes at 5000 examples): a bare ``pytest`` leaves it out.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from quadcone_gym import QuadConeEnv, QuadConeVectorEnv, _core

settings.register_profile("ci", max_examples=5000, derandomize=True, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", max_examples=20000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

pytestmark = pytest.mark.slow

#: Every keyword of the env core: the scenario and task keywords and the physics fields.
CORE_KEYWORDS = [k["name"] for k in _core.KEYWORDS]
#: Keywords of the Python envs on top of the core's.
VECTOR_KEYWORDS = ["max_episode_steps", "num_threads", "autoreset_mode"]
SINGLE_KEYWORDS = ["render_mode", "render_size"]
WORDS = ["all", "none", "random", "v0", "v1", "healthy", "rotor_loss", "fault_injection", "next_step",
         "same_step", "rgb_array", "human", "", "x"]
SPECIAL = [0, 0.0, -0.0, 1, -1, 2, 3, 4, 5, 10, 1000, 2**31, 2**32, 2**63 - 1, 2**63, 2**64, 2**70, -2**63,
           -2**64, 1e-300, 5e-324, 1e300, -1e300, 1.7976931348623157e308, float("nan"), float("inf"),
           float("-inf"), 0.01, 0.05, 0.1, 0.15, 0.5, 0.9, 0.99, 1.5]

scalars = st.one_of(
    st.sampled_from(SPECIAL),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=0.0, max_value=1.0),
    st.floats(min_value=-10.0, max_value=10.0),
    st.integers(min_value=-2**70, max_value=2**70),
    st.integers(min_value=0, max_value=20),
    st.booleans(),
    st.sampled_from(WORDS),
    st.builds(np.float32, st.floats(width=32, allow_nan=True, allow_infinity=True)),
    st.builds(np.float64, st.sampled_from(SPECIAL[15:])),
    st.builds(np.int64, st.integers(min_value=-2**63, max_value=2**63 - 1)),
    st.builds(np.bool_, st.booleans()),
)
values = st.one_of(
    st.none(),
    scalars,
    st.lists(scalars, max_size=7),
    st.lists(st.sampled_from([1, 2, 3, 4, 1, 4]), max_size=6),  # arm lists, repeated entries too
    st.lists(st.floats(min_value=0.0, max_value=1.0), min_size=2, max_size=6).map(tuple),
    st.builds(np.array, st.lists(st.floats(min_value=-3.0, max_value=3.0), max_size=4)),
    st.dictionaries(st.integers(0, 3), st.integers(0, 3), max_size=3),
    st.sets(st.integers(0, 3), max_size=3),
    st.just(b"\x01\x02"),
    st.just(object()),
)


@st.composite
def cases(draw: st.DrawFn) -> tuple[bool, dict[str, Any]]:
    single = draw(st.booleans())
    names = CORE_KEYWORDS + (SINGLE_KEYWORDS if single else VECTOR_KEYWORDS)
    keys = draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True))
    kwargs = {k: draw(values) for k in keys}
    if "preset" not in kwargs and draw(st.booleans()):
        kwargs["preset"] = "v1"
    return single, kwargs


def build(single: bool, kwargs: dict[str, Any]) -> Any:
    if single:
        return QuadConeEnv(**kwargs)
    return QuadConeVectorEnv(3, **kwargs)


def fly(env: Any, single: bool, seed: int) -> None:
    """200 random steps after a reset on each of three seeds; every observation finite and in the Box."""
    space = env.observation_space if single else env.single_observation_space
    low, high = space.low, space.high
    rng = np.random.default_rng(seed)
    for s in range(3):
        obs, _ = env.reset(seed=seed + 10 * s)
        for _ in range(200):
            rows = np.atleast_2d(obs)
            assert np.all(np.isfinite(rows)), rows
            assert np.all((rows >= low) & (rows <= high)), rows
            shape = (8,) if single else (3, 8)
            obs, _, terminated, truncated, _ = env.step(rng.uniform(-1.5, 1.5, size=shape).astype(np.float32))
            if single and (terminated or truncated):
                break


@given(cases(), st.integers(min_value=0, max_value=2**32))
def test_every_keyword_is_applied_or_refused_by_name(case: tuple[bool, dict[str, Any]], seed: int) -> None:
    single, kwargs = case
    try:
        env = build(single, kwargs)
    except (TypeError, ValueError) as e:
        event(f"refused: {type(e).__name__}")
        message = str(e)
        assert any(name in message for name in kwargs), f"{kwargs!r}: {message}"
        return
    event("built and flown")
    fly(env, single, seed)
