"""``QuadConeTrack-v1``, the tracking task (EVALUATION.md, "Tracking a moving reference"), checked from
outside the core: hover is its special case r(t) = const (the same distances, rewards and observations as
``QuadCone-v1`` on the same seeds and actions); the reference is seeded; the observation's reference entries
are the reference's own velocity and its future positions, as the infos report them; every client of the
hover env steps it."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import quadcone_gym  # noqa: F401  (registers the envs)
from quadcone_gym import QuadConeVectorEnv
from quadcone_gym.sb3 import QuadConeSB3VecEnv

V1_LEN = 38  # QuadCone-v1's observation (the tracking task appends its reference entries)


def rollout(env_id: str, seed: int, steps: int, **kwargs: Any) -> list[tuple[Any, ...]]:
    env = gym.make(env_id, **kwargs)
    obs, info = env.reset(seed=seed)
    actions = np.random.default_rng(seed).uniform(-0.3, 0.3, size=(steps, 8)).astype(np.float32)
    out = [(obs, 0.0, False, info["distance"], info.get("reference"))]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((obs, reward, terminated, info["distance"], info.get("reference")))
        if terminated or truncated:
            break
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_with_a_constant_reference_the_task_is_v1s_hover(seed: int) -> None:
    hover = rollout("QuadCone-v1", seed, 300)
    track = rollout("QuadConeTrack-v1", seed, 300, reference="constant")
    assert len(track) == len(hover)
    for (o_h, r_h, t_h, d_h, _), (o_t, r_t, t_t, d_t, ref) in zip(hover, track, strict=True):
        assert d_t == d_h and r_t == r_h and t_t == t_h
        np.testing.assert_array_equal(o_t[:V1_LEN], o_h)
        np.testing.assert_array_equal(ref, [0.0, 0.0, 1.0])
        # The reference is still: no velocity, no preview.
        assert not o_t[V1_LEN:].any()


def test_the_same_seed_draws_the_same_reference() -> None:
    refs = {s: np.array([r[4] for r in rollout("QuadConeTrack-v1", s, 200)]) for s in (5, 6)}
    again = np.array([r[4] for r in rollout("QuadConeTrack-v1", 5, 200)])
    np.testing.assert_array_equal(refs[5], again)
    n = min(len(refs[5]), len(refs[6]))
    assert not np.allclose(refs[5][:n], refs[6][:n])
    # The reference moves, from the target.
    np.testing.assert_allclose(refs[5][0], [0.0, 0.0, 1.0], atol=1e-12)
    assert np.linalg.norm(refs[5][-1] - refs[5][0]) > 0.01


def reference_from_scenario(scenario: dict[str, Any], t: float) -> np.ndarray:
    """r(t) from the episode's draws, by the formulas the docs give (docs/tracking.md, "The reference family")."""
    c = np.asarray(scenario["reference_centre"])
    if scenario["reference_family"] == 1:
        a, w = scenario["reference_half_width"], scenario["reference_rate"]
        e1, e2 = np.asarray(scenario["reference_axes"])
        return c + a * np.sin(w * t) * e1 + 0.5 * a * np.sin(2 * w * t) * e2
    if scenario["reference_family"] == 2:
        a, w, phi = (np.asarray(scenario[k]) for k in ("reference_amplitude", "reference_omega", "reference_phase"))
        return c + (a * (np.sin(w * t + phi) - np.sin(phi))).sum(axis=0)
    return c


@pytest.mark.parametrize("reference", ["mixed", "constant"])
def test_the_scenario_holds_the_reference_s_parameters(reference: str) -> None:
    env = gym.make("QuadConeTrack-v1", reference=reference, terminate_distance=100.0)  # long episodes
    families, checked = set(), 0
    for seed in range(12):
        _, info = env.reset(seed=seed)
        scenario = info["scenario"]
        families.add(int(scenario["reference_family"]))
        for step in range(1, 1001):
            _, _, terminated, truncated, info = env.step(np.zeros(8, np.float32))
            if step % 50 == 0:
                checked += 1
                np.testing.assert_allclose(reference_from_scenario(scenario, step * 0.01), info["reference"],
                                           atol=1e-12, err_msg=f"seed {seed}, step {step}")
            if terminated or truncated:
                break
    assert families == ({1, 2} if reference == "mixed" else {0})
    assert checked >= 12 * 8  # r(t) checked over several seconds of every episode
    # The native vector env stacks the same entries for every episode, whatever its family.
    vec = gym.make_vec("QuadConeTrack-v1", num_envs=4, vectorization_mode="vector_entry_point", reference=reference)
    _, infos = vec.reset(seed=0)
    for i in range(4):
        _, info = env.reset(seed=i)
        for key, value in info["scenario"].items():
            np.testing.assert_array_equal(infos["scenario"][key][i], value, err_msg=key)


def test_the_observation_previews_the_reference_the_infos_report() -> None:
    """The entries after v1's: ṙ(t), then r(t + τ) − r(t) for τ = 0.5 s and 1 s, against the references the
    infos report 50 and 100 steps later (followed with the zero action held by a nominal vehicle)."""
    env = gym.make("QuadConeTrack-v1", preset="v0", mode="healthy", reference="figure_eight",
                   terminate_distance=100.0)
    obs, info = env.reset(seed=3)
    observations, refs = [obs], [info["reference"]]
    for _ in range(400):
        obs, _, terminated, truncated, info = env.step(np.zeros(8, np.float32))
        assert not (terminated or truncated)
        observations.append(obs)
        refs.append(info["reference"])
    o, r = np.array(observations), np.array(refs)
    layout = {name: start for name, start, *_ in env.unwrapped._core.observation_layout()}
    start = layout["reference_velocity"]
    assert start == 35 and layout["reference_preview"] == 38  # after v0's 35 entries
    for k in range(1, 300, 37):
        np.testing.assert_allclose(o[k, start + 3:start + 6], r[k + 50] - r[k], atol=1e-6)
        np.testing.assert_allclose(o[k, start + 6:start + 9], r[k + 100] - r[k], atol=1e-6)
        # ṙ(t) against a central difference of the reported references (error O(dt²)).
        np.testing.assert_allclose(o[k, start:start + 3], (r[k + 1] - r[k - 1]) / 0.02, atol=1e-4)
    assert np.abs(o[:, start:start + 3]).max() > 0.1


def test_the_position_error_is_measured_to_the_reference() -> None:
    env = gym.make("QuadConeTrack-v1", preset="v0", mode="healthy", terminate_distance=100.0)
    env.reset(seed=4)
    for _ in range(150):
        obs, _, _, _, info = env.step(np.zeros(8, np.float32))
    p = env.unwrapped.state()[:3]
    np.testing.assert_allclose(obs[:3], p - info["reference"], atol=1e-6)
    assert info["distance"] == pytest.approx(np.linalg.norm(p - info["reference"]), abs=1e-12)


@pytest.mark.parametrize("keyword,value", [("reference", "smooth"), ("reference_speed_max", 0.3),
                                           ("reference_preview", [0.2])])
def test_the_reference_keywords_are_refused_with_the_hover_task(keyword: str, value: Any) -> None:
    with pytest.raises(ValueError, match=f"{keyword} = .* applies only with task='track', and task is \"hover\""):
        gym.make("QuadCone-v1", **{keyword: value})


@pytest.mark.parametrize("kwargs,match", [
    ({"reference": "circle"}, "reference = \"circle\" is invalid: must be 'mixed', 'figure_eight', 'smooth'"),
    ({"reference_speed_max": 0.0}, "reference_speed_max = 0 is invalid: must be finite and > 0"),
    ({"reference_preview": [0.5, -1.0]}, r"reference_preview = \(0.5, -1\) is invalid: each instant must be in"),
    ({"reference_preview": [0.1] * 5}, "reference_preview = .* must have at most 4 entries, got 5"),
    ({"reference_period": [12.0, 8.0]}, r"reference_period = \(12, 8\) is invalid"),
])
def test_bad_reference_settings_are_refused_by_name(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        gym.make("QuadConeTrack-v1", **kwargs)


def test_the_preview_keyword_sets_the_observation() -> None:
    env = gym.make("QuadConeTrack-v1", reference_preview=[0.25, 0.5, 1.0, 2.0])
    assert env.observation_space.shape == (V1_LEN + 3 + 12,)
    env = gym.make("QuadConeTrack-v1", reference_preview=[], action_history=2)
    assert env.observation_space.shape == (V1_LEN + 3 + 16,)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)


def test_hover_infos_have_no_reference() -> None:
    env = gym.make("QuadCone-v1")
    _, info = env.reset(seed=0)
    assert "reference" not in info
    assert "reference" not in env.step(np.zeros(8, np.float32))[4]


def test_every_client_steps_the_tracking_task() -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    check_env(gym.make("QuadConeTrack-v1").unwrapped)
    sb3_check_env(gym.make("QuadConeTrack-v1"))
    # The native vector env, made as gymnasium makes it, matches the single env sub-env by sub-env.
    vec = gym.make_vec("QuadConeTrack-v1", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(vec.unwrapped, QuadConeVectorEnv)
    obs, infos = vec.reset(seed=10)
    single = gym.make("QuadConeTrack-v1")
    for i in range(3):
        o, info = single.reset(seed=10 + i)
        np.testing.assert_array_equal(obs[i], o)
    actions = np.zeros((3, 8), np.float32)
    for _ in range(20):
        obs, _, _, _, infos = vec.step(actions)
    o = single.reset(seed=12)[0]
    for _ in range(20):
        o, _, _, _, info = single.step(actions[2])
    np.testing.assert_array_equal(obs[2], o)
    np.testing.assert_array_equal(infos["reference"][2], info["reference"])
    assert infos["_reference"].all()
    # The SB3 VecEnv by env id, as make_vec_env would build it.
    sb3 = QuadConeSB3VecEnv(2, env_id="QuadConeTrack-v1")
    sb3.seed(12)
    first = sb3.reset()
    np.testing.assert_array_equal(first[0], single.reset(seed=12)[0])
    sb3.step_async(np.zeros((2, 8), np.float32))
    _, _, _, sb3_infos = sb3.step_wait()
    assert sb3_infos[0]["reference"].shape == (3,)


def test_a_copy_mid_episode_continues_the_same_reference() -> None:
    import copy
    import pickle

    env = gym.make("QuadConeTrack-v1", reference="smooth")
    env.reset(seed=21)
    actions = np.random.default_rng(0).uniform(-0.2, 0.2, (60, 8)).astype(np.float32)
    for a in actions[:30]:
        env.step(a)
    copies = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    for a in actions[30:]:
        want = env.step(a)
        for c in copies:
            got = c.step(a)
            np.testing.assert_array_equal(got[0], want[0])
            np.testing.assert_array_equal(got[4]["reference"], want[4]["reference"])
            assert got[1] == want[1]


def test_the_evaluation_reports_the_tilt_after_the_start_has_settled() -> None:
    """``track_tilt``: the largest tilt from t = 2 s on, here against the true attitude of a rollout (v0's
    vehicle, no sensor noise), by the one-env loop and the batched runner alike; hover episodes have none."""
    from quadcone_gym.evaluation import evaluate
    from quadcone_gym.evaluation.runner import run_episode

    kwargs: dict[str, Any] = {"preset": "v0", "mode": "healthy", "terminate_distance": 100.0}
    env = gym.make("QuadConeTrack-v1", **kwargs)
    tilts = []
    env.reset(seed=1000)
    for _ in range(1000):
        env.step(env.unwrapped.open_loop_action())
        w, x, y, z = env.unwrapped.state()[6:10] / np.linalg.norm(env.unwrapped.state()[6:10])
        tilts.append(np.degrees(np.arccos(1 - 2 * (x * x + y * y))))
    one = run_episode(env, lambda obs, e: e.unwrapped.open_loop_action(), 1000)
    batched = evaluate("open_loop", "QuadConeTrack-v1", [1000, 1001], **kwargs)
    assert one.track_tilt == batched.episodes[0].track_tilt
    assert one.track_tilt == pytest.approx(max(tilts[199:]), abs=0.02)
    assert one.track_tilt < one.max_tilt  # the start's tilt (up to 5 deg) is left out
    assert batched.summary["track_tilt_mean"] > 0
    hover = evaluate("open_loop", "QuadCone-v0", [1000], mode="healthy")
    assert hover.episodes[0].track_tilt is None and "track_tilt" not in hover.records()[0]


def test_the_hover_policy_flies_a_constant_reference_as_it_hovers() -> None:
    """The suite's reference row: the robust hover policy on the tracking task sees the hover observation's
    columns; with a constant reference its episodes are bitwise those it flies on QuadCone-v1."""
    from quadcone_gym.evaluation.runner import evaluate_batched
    from quadcone_gym.evaluation.suite import SUITE_MODELS, suite_policy

    kwargs = {"action_history": 4, "failed_rotors": [2]}
    hover, _ = evaluate_batched(None, suite_policy("robust", SUITE_MODELS), [20000, 20001], env_kwargs=kwargs,
                                env_id="QuadCone-v1")
    on_track, _ = evaluate_batched(None, suite_policy("robust", SUITE_MODELS, env_id="QuadConeTrack-v1"),
                                   [20000, 20001], env_id="QuadConeTrack-v1",
                                   env_kwargs={**kwargs, "reference": "constant"})
    for h, t in zip(hover, on_track, strict=True):
        assert (h.ret, h.pos_rms, h.steps, h.max_tilt) == (t.ret, t.pos_rms, t.steps, t.max_tilt)
    assert hover[0].steps > 100


def test_the_suite_runs_the_tracking_task_with_its_own_controllers(tmp_path: Any, capsys: Any) -> None:
    import json

    from quadcone_gym.evaluation.cli import main

    with pytest.raises(SystemExit):
        main(["--suite", "--env-id", "QuadConeTrack-v1", "--controllers", "v0_rotor_loss", "--out", str(tmp_path)])
    assert "--controllers on QuadConeTrack-v1 must be among track, robust, open_loop" in capsys.readouterr().err
    assert main(["--suite", "--env-id", "QuadConeTrack-v1", "--controllers", "open_loop", "--patterns", "none",
                 "--conditions", "defaults", "--sweeps", "none", "--episodes", "2", "--first-seed", "20000",
                 "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "results.json").read_text())
    assert result["env_id"] == "QuadConeTrack-v1"
    (row,) = result["rows"]
    assert "--env-id QuadConeTrack-v1" in row["command"] and "track_tilt_mean" in row
    assert "track_tilt [deg]" in (tmp_path / "results.md").read_text()


@pytest.mark.parametrize("condition", ["defaults", "latency_drawn"])
@pytest.mark.slow
def test_the_tracking_policy_flies_its_reported_success(condition: str) -> None:
    """models/track against its report (docs/tracking/results.json): 8 protocol seeds per fault pattern, at
    v1's defaults and with the loop latency drawn in its training ranges; the success is at least 80 % of the
    row's reported figure, and the tracking error is below the hover policy's reported one on the same row."""
    import json
    from pathlib import Path

    from quadcone_gym import scenarios
    from quadcone_gym.evaluation import suite
    from quadcone_gym.evaluation.runner import evaluate_batched

    root = Path(__file__).resolve().parents[1]
    models = {"track": root / "models" / "track" / "model.zip", "robust": root / "models" / "robust" / "model.zip"}
    report = json.loads((root / "docs" / "tracking" / "results.json").read_text())
    assert report["env_id"] == "QuadConeTrack-v1"
    policy = suite.suite_policy("track", models, env_id="QuadConeTrack-v1")
    rows = {(r["controller"], r["pattern"], r["condition"]): r for r in report["rows"]}
    for pattern in scenarios.PATTERNS:
        row = rows["track", pattern, condition]
        assert row["env_kwargs"] == {**scenarios.pattern(pattern), **scenarios.condition(condition),
                                     **suite.controller_kwargs("track", models)}
        episodes, _ = evaluate_batched(None, policy, list(range(1000, 1008)), env_id="QuadConeTrack-v1",
                                       env_kwargs=row["env_kwargs"])
        success = np.mean([e.success for e in episodes])
        assert success >= 0.8 * row["success_rate"], (pattern, success, row["success_rate"])
        assert np.mean([e.pos_rms for e in episodes]) < rows["robust", pattern, condition]["pos_rms_mean"]
