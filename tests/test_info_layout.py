"""One info layout for vector envs: the native vector env's infos are those gymnasium's SyncVectorEnv and
AsyncVectorEnv build from single envs, key for key, shape for shape, dtype for dtype and value for value, in
every mode, fault setting and autoreset mode; every entry is a fixed-shape array with its ``_key`` mask."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AsyncVectorEnv, AutoresetMode, SyncVectorEnv

import quadcone_gym  # noqa: F401
from quadcone_gym.envs.vector import QuadConeVectorEnv

from fixtures.infos import assert_same_info, flatten

N, STEPS, EPISODE = 3, 60, 15
MODES = ("healthy", "rotor_loss", "fault_injection")
FAULTS: dict[str, dict[str, Any]] = {
    "all": {},
    "opposite": {"failed_rotors": [1, 3]},
    "random": {"failed_rotors": "random", "fault_at_start_probability": 0.5},
}


@pytest.fixture(autouse=True)
def gymnasium_time_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    """rl_zoo3, once imported anywhere in the process, replaces gymnasium's TimeLimit by one that adds
    ``info["TimeLimit.truncated"]``: the single envs here get gymnasium's own."""
    cls = gym.wrappers.TimeLimit
    while cls.__module__ != "gymnasium.wrappers.common":
        cls = cls.__base__
    monkeypatch.setattr(gym.wrappers, "TimeLimit", cls)


def settings(mode: str, faults: str) -> dict[str, Any]:
    # Short episodes and a distance limit inside the start's spread, so that episodes end by truncation and by
    # termination, some sub-envs while the others fly on; the fault window fits the episode.
    return {"mode": mode, "fault_window": (0.02, 0.1), "terminate_distance": 0.12, **FAULTS[faults]}


def run(venv: gym.vector.VectorEnv, seed: int) -> list[tuple[Any, ...]]:
    rng = np.random.default_rng(seed)
    out: list[tuple[Any, ...]] = [venv.reset(seed=seed)]
    for _ in range(STEPS):
        out.append(venv.step(rng.uniform(-1, 1, (N, 8)).astype(np.float32)))
    venv.close()
    return out


@pytest.mark.parametrize("autoreset", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP], ids=lambda m: m.value)
@pytest.mark.parametrize("faults", list(FAULTS))
@pytest.mark.parametrize("mode", MODES)
def test_native_sync_and_async_vector_infos_are_identical(mode: str, faults: str, autoreset: AutoresetMode) -> None:
    kwargs = settings(mode, faults)
    native = run(QuadConeVectorEnv(N, preset="v1", autoreset_mode=autoreset, max_episode_steps=EPISODE, **kwargs), 7)
    # "module:id" makes gym.make import the package, which a forkserver worker has not imported.
    fns = [lambda: gym.make("quadcone_gym:QuadCone-v1", max_episode_steps=EPISODE, **kwargs)] * N
    staggered = 0
    # forkserver: a forked worker of a process that has started torch's or Ray's threads can deadlock.
    async_env = AsyncVectorEnv(fns, autoreset_mode=autoreset, context="forkserver")
    for other in (SyncVectorEnv(fns, autoreset_mode=autoreset), async_env):
        name = type(other).__name__
        for t, (mine, theirs) in enumerate(zip(native, run(other, 7), strict=True)):
            for a, b in zip(mine[:-1], theirs[:-1], strict=True):  # obs, reward, terminated, truncated
                np.testing.assert_array_equal(a, b, err_msg=f"{name}, step {t}")
            assert_same_info(mine[-1], theirs[-1], f"{name}, step {t}")
            staggered += int(t > 0 and 0 < np.sum(mine[2] | mine[3]) < N)
    assert staggered > 0, "no episode ended while others flew on: the masks were not compared"


def test_every_entry_is_a_fixed_shape_array_with_its_mask() -> None:
    """Variable-length draws are fixed-shape arrays: the fault pattern a mask over the arms, the gusts padded to
    the configured count (an absent gust has duration 0); nothing is an object array but gymnasium's own
    ``final_obs``."""
    for gusts in (0, 1, 3):
        venv = QuadConeVectorEnv(N, preset="v1", autoreset_mode=AutoresetMode.SAME_STEP, max_episode_steps=4,
                                 gusts=gusts, failed_rotors="random", fault_window=(0.01, 0.02))
        infos = [venv.reset(seed=1)[1]] + [venv.step(np.zeros((N, 8), np.float32))[4] for _ in range(4)]
        assert "scenario" in infos[0] and "final_info" in infos[-1] and "reward_terms" in infos[1]
        sc = infos[0]["scenario"]
        assert sc["gust_onset"].shape == sc["gust_duration"].shape == (N, gusts)
        assert sc["gust_force"].shape == sc["gust_moment"].shape == (N, gusts, 3)
        assert sc["fault_mask"].shape == (N, 4) and sc["fault_mask"].dtype == np.bool_
        for info in infos:
            for key, value in flatten(info).items():
                last = key.rsplit("/", 1)[-1]
                assert isinstance(value, np.ndarray) and len(value) == N, key
                assert value.dtype != object or key == "final_obs", key
                if not last.startswith("_"):
                    mask = flatten(info)[key[: len(key) - len(last)] + "_" + last]
                    assert mask.dtype == np.bool_ and mask.shape == (N,), key


@pytest.mark.parametrize("env_id", ["QuadCone-v0", "QuadCone-v1"])
def test_the_single_env_uses_the_same_keys(env_id: str) -> None:
    """Its reset info has the vector env's reset keys (without masks), its step info the step keys."""
    env = gym.make(env_id)
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    _, single = env.reset(seed=0)
    _, vector = venv.reset(seed=0)

    def keys(info: dict[str, Any]) -> set[str]:
        return {k for k in flatten(info) if not k.rsplit("/", 1)[-1].startswith("_")}

    assert keys(single) == keys(vector) and "scenario/mass" in keys(single)
    action = np.zeros(8, np.float32)
    assert keys(env.step(action)[4]) == keys(venv.step(np.stack([action] * 2))[4]) >= {"reward_terms/alive"}
