"""``QuadConeLand-v1``, the landing task (EVALUATION.md, "Emergency landing"), checked from outside the core:
the start hovers 1.5-3 m over the pad; an unpowered drop reports its touchdown in ``info`` at the free fall's
instant and speed; the episode ends on the touchdown with the landed rule's outcome; the infos of the single
env, the native vector env (both autoreset modes, as SyncVectorEnv builds them) and the SB3 VecEnv agree; every
client steps it; the evaluation records landings and the scripted descent is a reference row."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import quadcone_gym  # noqa: F401  (registers the envs)
from quadcone_gym import QuadConeVectorEnv, _core
from quadcone_gym.sb3 import QuadConeSB3VecEnv

V1_LEN = 38
UNPOWERED = np.full(8, -1.0, np.float32)  # after a total rotor loss: every cone motor at rest


def test_the_start_hovers_over_the_pad_at_a_height_in_its_range() -> None:
    env = gym.make("QuadConeLand-v1")
    heights = []
    for seed in range(40):
        obs, info = env.reset(seed=seed)
        state = env.unwrapped.state()  # type: ignore[attr-defined]
        heights.append(state[2])
        assert abs(state[0]) <= 0.1 and abs(state[1]) <= 0.1
        # The observation's pad offset: x, y from the pad and the height of the lowest point (the feet).
        assert obs.shape == (V1_LEN + 6,)
        assert abs(obs[V1_LEN + 5] - (state[2] - 0.05)) < 0.2
        assert "touchdown" not in info and "landing" not in info
        np.testing.assert_allclose(info["reference"][:2], [0.0, 0.0])
        # The drawn height is the descent reference's start, and the start's centre within 0.1 m of it.
        assert info["scenario"]["start_height"] == info["reference"][2]
        assert abs(state[2] - info["scenario"]["start_height"]) <= 0.1
    assert 1.4 <= min(heights) < 1.8 and 2.7 < max(heights) <= 3.1


def drop(env: Any, height: float) -> tuple[int, dict[str, Any], bool]:
    """Resets ``env`` (total rotor loss from the start, ideal motors), puts it level at rest with its feet
    ``height`` above the ground and lets it fall until the episode ends."""
    env.reset(seed=0)
    state = env.unwrapped.state()
    state[:3] = [0.0, 0.0, height + 0.05]
    state[3:6] = 0.0
    state[6:10] = [1.0, 0.0, 0.0, 0.0]
    state[10:13] = 0.0
    state[17:] = 0.0
    env.unwrapped.set_state(state)
    steps = 0
    while True:
        _, _, terminated, truncated, info = env.step(UNPOWERED)
        steps += 1
        if terminated or truncated:
            return steps, info, terminated


@pytest.mark.parametrize("height", [0.5, 2.0])
def test_an_unpowered_drop_reports_the_free_fall_touchdown(height: float) -> None:
    env = gym.make("QuadConeLand-v1", preset="v0", mode="rotor_loss", landing_gear=0.05)
    steps, info, terminated = drop(env, height)
    t = math.sqrt(2 * height / 9.8)
    td = info["touchdown"]
    assert terminated and set(td) == set(_core.TOUCHDOWN_FIGURES)
    assert td["physics_step"] == math.ceil(t / 1e-3) and steps == math.ceil(td["physics_step"] / 10)
    assert td["time"] == pytest.approx(t, abs=1e-9)
    assert td["vertical_speed"] == pytest.approx(math.sqrt(2 * 9.8 * height), abs=1e-6)
    assert info["landing"] == "hard"  # 3.1 and 6.3 m/s against the rule's 0.5


def test_the_landing_keywords_are_the_tasks_own() -> None:
    with pytest.raises(ValueError, match="start_height .* applies only with task='land'"):
        gym.make("QuadCone-v1", start_height=[1.0, 2.0])
    with pytest.raises(ValueError, match="reference .* applies only with task='track'"):
        gym.make("QuadConeLand-v1", reference="smooth")
    with pytest.raises(ValueError, match="start_height"):
        gym.make("QuadConeLand-v1", start_height=[0.1, 2.0])
    with pytest.raises(ValueError, match="descent_speed"):
        gym.make("QuadConeLand-v1", descent_speed=[0.5, 0.0])
    with pytest.raises(ValueError, match="landing_gear"):
        gym.make("QuadConeLand-v1", landing_gear=-0.1)
    with pytest.raises(ValueError, match=r"touchdown_miss_bonus = 1.5 is invalid: must be in \[0, 1\]"):
        gym.make("QuadConeLand-v1", touchdown_miss_bonus=1.5)
    with pytest.raises(ValueError, match="touchdown_miss_bonus .* applies only with task='land'"):
        gym.make("QuadConeTrack-v1", touchdown_miss_bonus=0.0)


def ended_infos(autoreset_mode: str) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Three sub-envs of the native vector env and of SyncVectorEnv (single envs), unpowered after a total
    rotor loss, stepped until every one has ended: the infos of the steps that ended them."""
    kwargs = {"preset": "v0", "mode": "rotor_loss", "start_height": [0.3, 0.6]}
    native = gym.make_vec("QuadConeLand-v1", num_envs=3, vectorization_mode="vector_entry_point",
                          autoreset_mode=autoreset_mode, **kwargs)
    sync = gym.make_vec("QuadConeLand-v1", num_envs=3, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": autoreset_mode}, **kwargs)
    native.reset(seed=5)
    sync.reset(seed=5)
    actions = np.tile(UNPOWERED, (3, 1))
    got, want = [], []
    for _ in range(60):
        _, _, term, trunc, info = native.step(actions)
        _, _, term_s, trunc_s, info_s = sync.step(actions)
        np.testing.assert_array_equal(term, term_s)
        if (term | trunc).any():
            got.append(info)
            want.append(info_s)
    return got, want  # type: ignore[return-value]


def assert_same_infos(a: Any, b: Any, where: str = "") -> None:
    if isinstance(a, dict):
        assert set(a) == set(b), (where, sorted(set(a) ^ set(b)))
        for k in a:
            assert_same_infos(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert len(a) == len(b), where
        for x, y in zip(a, b, strict=True):
            if isinstance(x, np.ndarray):
                np.testing.assert_array_equal(x, y, err_msg=where)
            else:
                assert x == y, where
    else:
        np.testing.assert_array_equal(a, b, err_msg=where)


@pytest.mark.parametrize("autoreset_mode", ["NextStep", "SameStep"])
def test_the_vector_env_reports_touchdowns_as_sync_vector_env_does(autoreset_mode: str) -> None:
    got, want = ended_infos(autoreset_mode)
    assert got
    for a, b in zip(got, want, strict=True):
        assert_same_infos(a, b)
    final = got[0] if autoreset_mode == "NextStep" else got[0]["final_info"]
    assert final["_landing"].any() and set(final["landing"][final["_landing"]]) <= {"landed", "hard"}


def test_every_client_steps_the_landing_task() -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    check_env(gym.make("QuadConeLand-v1").unwrapped)
    sb3_check_env(gym.make("QuadConeLand-v1"))
    vec = gym.make_vec("QuadConeLand-v1", num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(vec.unwrapped, QuadConeVectorEnv)
    # The SB3 VecEnv: an ended episode's touchdown and outcome, as the single env reports them.
    sb3 = QuadConeSB3VecEnv(2, task="land", mode="rotor_loss", start_height=[0.3, 0.6])
    sb3.seed(3)
    sb3.reset()
    single = gym.make("QuadConeLand-v1", preset="v0", mode="rotor_loss", start_height=[0.3, 0.6])
    single.reset(seed=3)
    for _ in range(60):
        sb3.step_async(np.tile(UNPOWERED, (2, 1)))
        _, _, done, infos = sb3.step_wait()
        _, _, term, trunc, info = single.step(UNPOWERED)
        assert bool(done[0]) == (term or trunc)
        if done[0]:
            assert infos[0]["landing"] == info["landing"]
            assert infos[0]["touchdown"] == pytest.approx(info["touchdown"])
            break
    else:
        pytest.fail("no touchdown")


def test_a_copy_keeps_the_descent_reference_and_the_touchdown() -> None:
    import copy

    env = gym.make("QuadConeLand-v1", preset="v0", mode="rotor_loss", start_height=[0.3, 0.6])
    env.reset(seed=2)
    env.step(UNPOWERED)
    twin = copy.deepcopy(env)
    while True:
        want = env.step(UNPOWERED)
        got = twin.step(UNPOWERED)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[4]["reference"], want[4]["reference"])
        if want[2]:
            assert got[4]["touchdown"] == want[4]["touchdown"] and got[4]["landing"] == want[4]["landing"]
            break


def test_the_evaluation_records_landings_and_the_scripted_descent_is_a_reference_row() -> None:
    from quadcone_gym.evaluation import evaluate

    result = evaluate("scripted_descent", "QuadConeLand-v1", seeds=range(20000, 20006), mode="rotor_loss")
    for e in result.episodes:
        assert e.landing in _core.OUTCOMES and e.success == (e.landing == "landed")
        if e.touchdown is not None:
            assert e.landing in ("landed", "hard", "sliding", "tilted", "off_pad")
    assert "touchdown_rate" in result.summary and "landed_rate" in result.summary
    assert result.summary["success_rate"] == result.summary["landed_rate"]
    # Its rates are the open-loop ones lowered by sqrt(1 - a/g): thrust short of the weight by m·a.
    from quadcone_gym.evaluation.policies import open_loop_policy, scripted_descent_policy

    for mode in ("healthy", "rotor_loss"):
        env = gym.make("QuadConeLand-v1", preset="v0", mode=mode)
        obs, _ = env.reset(seed=0)
        rates = []
        for policy in (open_loop_policy, scripted_descent_policy):
            env.reset(seed=0)
            rates.append(env.step(policy(obs, env))[4]["applied_rates"])
        nonzero = rates[0] != 0
        np.testing.assert_allclose(rates[1][nonzero] / rates[0][nonzero], math.sqrt(1 - 0.06 / 9.8), rtol=1e-6)


@pytest.mark.slow
def test_the_landing_policy_flies_its_reported_success() -> None:
    """models/land against its report (docs/landing/results.json): 8 protocol seeds per fault pattern at v1's
    defaults; the landed rate is at least 80 % of the row's reported figure, and the touchdowns are as soft as
    reported (mean vertical speed within 0.1 m/s of the row's)."""
    import json
    from pathlib import Path

    from quadcone_gym import scenarios
    from quadcone_gym.evaluation import suite
    from quadcone_gym.evaluation.runner import evaluate_batched

    root = Path(__file__).resolve().parents[1]
    models = {"land": root / "models" / "land" / "model.zip"}
    report = json.loads((root / "docs" / "landing" / "results.json").read_text())
    assert report["env_id"] == "QuadConeLand-v1"
    policy = suite.suite_policy("land", models, env_id="QuadConeLand-v1")
    rows = {(r["controller"], r["pattern"], r["condition"]): r for r in report["rows"]}
    for pattern in scenarios.PATTERNS:
        row = rows["land", pattern, "defaults"]
        assert row["env_kwargs"] == {**scenarios.pattern(pattern), **suite.controller_kwargs("land", models)}
        episodes, _ = evaluate_batched(None, policy, list(range(1000, 1008)), env_id="QuadConeLand-v1",
                                       env_kwargs=row["env_kwargs"])
        landed = np.mean([e.success for e in episodes])
        assert landed >= 0.8 * row["success_rate"], (pattern, landed, row["success_rate"])
        speeds = [e.touchdown["vertical_speed"] for e in episodes if e.touchdown is not None]
        assert abs(np.mean(speeds) - row["touchdown_vertical_speed_mean"]) < 0.1, (pattern, np.mean(speeds))
