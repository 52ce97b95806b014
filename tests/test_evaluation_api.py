"""The library API: `quadcone_gym.evaluation.evaluate` flies a policy by the protocol and gives the figures of
``train/evaluate.py``; any callable and an ONNX export go through the same call; the package imports without
the training stack."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from quadcone_gym import evaluation, protocol
from quadcone_gym.evaluation import CallablePolicy, Evaluation, Policy, evaluate

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "models" / "rotor_loss" / "model.zip"
EPISODES = 5


def test_the_package_imports_without_the_training_stack() -> None:
    code = ("import sys, quadcone_gym.evaluation, quadcone_gym.evaluation.cli, quadcone_gym.evaluation.video; "
            "print(sorted(m for m in ('torch', 'stable_baselines3', 'matplotlib', 'onnxruntime', 'moviepy') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"


def test_default_seeds_are_the_protocol_seeds() -> None:
    result = evaluate("zero")
    assert isinstance(result, Evaluation) and result.env_id == "QuadCone-v0"
    assert result.seeds == protocol.protocol_seeds() == list(range(1000, 1100))
    assert [e.seed for e in result.episodes] == result.seeds
    assert result.summary == evaluation.summarize(result.episodes)
    assert result.summary["success_rate"] == 0.0  # the zero action falls


@pytest.fixture(scope="module")
def script_row(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """The row of ``train/evaluate.py`` for the committed rotor_loss policy on the first protocol seeds."""
    out = tmp_path_factory.mktemp("eval")
    subprocess.run([sys.executable, "train/evaluate.py", "--modes", "rotor_loss", "--controllers", "ppo",
                    "--model", f"rotor_loss={MODEL}", "--episodes", str(EPISODES), "--plot-episodes", "0",
                    "--out", str(out)], cwd=ROOT, check=True, capture_output=True)
    (row,) = json.loads((out / "results.json").read_text())["rows"]
    return dict(row)


@pytest.fixture(scope="module")
def sb3_result() -> Evaluation:
    pytest.importorskip("stable_baselines3")
    return evaluate(MODEL, mode="rotor_loss", seeds=protocol.protocol_seeds(EPISODES))


@pytest.mark.slow
def test_evaluate_gives_the_figures_of_the_script(script_row: dict, sb3_result: Evaluation) -> None:
    assert sb3_result.records() == script_row["episodes"]  # every field of every episode, exactly
    assert {k: script_row[k] for k in sb3_result.summary} == sb3_result.summary
    assert all(e.success for e in sb3_result.episodes)


@pytest.mark.slow
def test_a_plain_callable_is_a_policy(sb3_result: Evaluation) -> None:
    ppo = evaluation.PPOPolicy(MODEL)
    assert isinstance(ppo, Policy)
    seeds = protocol.protocol_seeds(EPISODES)
    batch = evaluate(ppo.actions, mode="rotor_loss", seeds=seeds)  # obs (K, 35) -> actions (K, 8)
    assert batch.records() == sb3_result.records()
    one = evaluate(CallablePolicy(lambda o: ppo.actions(o[None, :])[0], batched=False), mode="rotor_loss",
                   seeds=seeds)  # obs (35,) -> action (8,)
    assert one.records() == sb3_result.records()


def test_a_callable_of_the_wrong_shape_is_refused() -> None:
    with pytest.raises(ValueError, match=r"shape \(3, 4\).*expected \(3, 8\)"):
        evaluate(lambda obs: np.zeros((len(obs), 4)), seeds=[1000, 1001, 1002])


@pytest.mark.slow
def test_the_onnx_export_flies_like_the_sb3_model(tmp_path: Path, sb3_result: Evaluation) -> None:
    pytest.importorskip("onnx")
    pytest.importorskip("onnxruntime")
    onnx_file = tmp_path / "rotor_loss.onnx"
    subprocess.run([sys.executable, "train/export.py", "--model", str(MODEL), "--out", str(onnx_file)], cwd=ROOT,
                   check=True, capture_output=True)
    policy = evaluation.OnnxPolicy(onnx_file)
    assert policy.env_id == "QuadCone-v0" and policy.env_kwargs == {"mode": "rotor_loss"}
    result = evaluate(policy, policy.env_id, seeds=sb3_result.seeds, **policy.env_kwargs)
    assert evaluate(onnx_file, mode="rotor_loss", seeds=sb3_result.seeds).records() == result.records()
    # The file's actions equal the model's to ~1e-7; over 1000 closed-loop steps the episodes drift apart by
    # a little, never in outcome.
    for mine, ref in zip(result.episodes, sb3_result.episodes, strict=True):
        assert (mine.seed, mine.steps, mine.survived, mine.success) == (ref.seed, ref.steps, ref.survived,
                                                                          ref.success)
        assert mine.ret == pytest.approx(ref.ret, rel=1e-3)
        assert mine.pos_rms == pytest.approx(ref.pos_rms, rel=2e-2)
        assert mine.max_tilt == pytest.approx(ref.max_tilt, abs=0.1)
    assert asdict(result.episodes[0]).keys() == asdict(sb3_result.episodes[0]).keys()


def test_the_tilt_is_the_true_attitude_s_not_the_sensed_one() -> None:
    """``max_tilt`` and ``track_tilt`` measure the vehicle, not its sensors: the open-loop inputs do not read
    the observation, so their episodes are the same with the attitude sensed to 1e-12 rad and with 0.1 rad of
    noise and bias on it (the same returns; a part that is on draws the same numbers whatever its size), and so
    must their tilts be, by the batched runner and the one-env loop alike. The sensed attitude's tilt would be
    degrees off."""
    import gymnasium as gym

    from quadcone_gym.evaluation.runner import run_episode, tilt_deg

    seeds = [1000, 1001, 1002]
    base = {"mode": "healthy", "terminate_distance": 100.0, "gust_max": 0.0}
    exact = evaluate("open_loop", "QuadConeTrack-v1", seeds, noise_attitude=1e-12, bias_attitude=1e-12, **base)
    noisy = evaluate("open_loop", "QuadConeTrack-v1", seeds, noise_attitude=0.1, bias_attitude=0.1, **base)
    assert [e.ret for e in noisy.episodes] == [e.ret for e in exact.episodes]
    assert [e.max_tilt for e in noisy.episodes] == [e.max_tilt for e in exact.episodes]
    assert [e.track_tilt for e in noisy.episodes] == [e.track_tilt for e in exact.episodes]
    env = gym.make("QuadConeTrack-v1", noise_attitude=0.1, bias_attitude=0.1, **base)
    one = run_episode(env, lambda obs, e: e.unwrapped.open_loop_action(), seeds[0])
    assert (one.max_tilt, one.track_tilt) == (noisy.episodes[0].max_tilt, noisy.episodes[0].track_tilt)
    obs, _ = env.reset(seed=seeds[0])
    sensed = [tilt_deg(obs)]
    for _ in range(200):
        obs, *_ = env.step(env.unwrapped.open_loop_action())
        sensed.append(tilt_deg(obs))
    assert max(sensed) > one.max_tilt + 5.0  # what the observation would have reported


def test_reset_draws_are_the_draws_of_each_seed_s_episode() -> None:
    """`reset_draws` gives, row by row, the draws of the episode each seed starts: those a single env reports at
    its reset with the same seed, the delays and gusts drawn per episode included."""
    import gymnasium as gym

    from quadcone_gym.evaluation.runner import reset_draws

    kwargs = {"observation_delay_range": [0.0, 0.01], "action_delay_range": [0.0, 0.02]}
    seeds = [20040, 7, 20041]
    draws = reset_draws(seeds, "QuadConeLand-v1", kwargs)
    env = gym.make("QuadConeLand-v1", **kwargs)
    for i, seed in enumerate(seeds):
        _, info = env.reset(seed=seed)
        for key in ("action_delay", "observation_delay", "gust_onset", "gust_force", "fault_time", "start_height"):
            np.testing.assert_array_equal(draws[key][i], np.asarray(info["scenario"][key]), err_msg=f"{key}, {seed}")
    assert len(set(draws["action_delay"].tolist())) > 1  # the seeds drew different episodes


def test_gusts_at_finds_the_gust_blowing_at_each_instant() -> None:
    """`gusts_at` tells, per episode, whether an instant falls in a gust's window (onset to end plus `after`)
    and the peak horizontal acceleration of the strongest gust blowing then, from the episode's own draws."""
    from quadcone_gym.evaluation.runner import gusts_at

    draws = {"gust_onset": np.array([[1.0, 5.0]] * 4), "gust_duration": np.array([[0.5, 1.0]] * 4),
             # gust 1: 3-4-5 N across and 12 N up; gust 2: 6 N across
             "gust_force": np.array([[[3.0, 4.0, 12.0], [0.0, 6.0, 0.0]]] * 4), "mass": np.array([0.5, 0.5, 2.0, 1.0])}
    times = np.array([1.2, 1.75, 5.95, np.nan])
    blowing, accel = gusts_at(draws, times, after=0.3)
    np.testing.assert_array_equal(blowing, [True, True, True, False])
    np.testing.assert_allclose(accel, [10.0, 10.0, 3.0, 0.0])
    blowing, accel = gusts_at(draws, times, after=0.0)
    np.testing.assert_array_equal(blowing, [True, False, True, False])  # 1.75 s is past the first gust's end
    np.testing.assert_allclose(accel, [10.0, 0.0, 3.0, 0.0])
    both = {**draws, "gust_onset": np.array([[1.0, 1.1]] * 4)}
    np.testing.assert_allclose(gusts_at(both, np.full(4, 1.2), after=0.0)[1], [12.0, 12.0, 3.0, 6.0])  # the strongest
