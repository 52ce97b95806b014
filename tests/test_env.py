"""QuadCone-v0: Gymnasium semantics, eq. 37 on every applied input, seeding, modes, vector envs."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from gymnasium.vector import AutoresetMode

import quadcone_gym as qg
from quadcone_gym import MODES, QuadConeEnv, QuadConeVectorEnv


def applied_rates_admissible(rates: np.ndarray, failed: bool) -> bool:
    return all(qg.is_admissible(float(rates[k]), float(rates[4 + k]), failed) for k in range(4))


@pytest.mark.parametrize("mode", MODES)
def test_gymnasium_env_checker(mode: str) -> None:
    env = QuadConeEnv(mode=mode)
    gym_check_env(env, skip_render_check=True)
    env = gym.make("QuadCone-v0", mode=mode)
    gym_check_env(env.unwrapped)


@pytest.mark.parametrize("mode", MODES)
def test_sb3_env_checker(mode: str) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3_checker.check_env(QuadConeEnv(mode=mode), warn=True)


def test_registration_and_time_limit() -> None:
    env = gym.make("QuadCone-v0")
    assert env.spec is not None and env.spec.max_episode_steps == 1000
    env.reset(seed=1, options={"perturb": False})
    action = env.unwrapped.open_loop_action()  # type: ignore[attr-defined]
    for k in range(1000):
        _, _, terminated, truncated, _ = env.step(action)
        assert not terminated
        assert truncated == (k == 999)


def test_v0_is_made_without_a_deprecation_notice_while_other_envs_keep_theirs() -> None:
    """v0 is frozen, not deprecated: gymnasium's "out of date" notice (a v1 exists) is silenced for it alone."""
    import subprocess
    import sys

    code = ("import gymnasium as gym, quadcone_gym\n"
            "gym.make('QuadCone-v0')\n"
            "gym.register('QuadConeOld-v0', entry_point='quadcone_gym.envs.quadcone:QuadConeEnv')\n"
            "gym.register('QuadConeOld-v1', entry_point='quadcone_gym.envs.quadcone:QuadConeEnv')\n"
            "gym.make('QuadConeOld-v0')\n")
    r = subprocess.run([sys.executable, "-W", "always::DeprecationWarning", "-c", code], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "QuadCone-v0 is out of date" not in r.stderr
    assert "QuadConeOld-v0 is out of date" in r.stderr, r.stderr


@pytest.mark.parametrize("mode", MODES)
def test_random_actions_stay_admissible_and_in_space(mode: str) -> None:
    env = gym.make("QuadCone-v0", mode=mode, fault_window=(0.5, 2.0))
    env.action_space.seed(0)
    obs, info = env.reset(seed=0)
    space = env.observation_space
    episodes = 0
    for _ in range(10_000):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert space.contains(obs)
        assert np.all(np.isfinite(obs)) and math.isfinite(reward)
        assert applied_rates_admissible(info["applied_rates"], info["rotor_failed"])
        if mode == "rotor_loss":
            assert info["rotor_failed"]
        if mode == "healthy":
            assert not info["rotor_failed"]
        if terminated or truncated:
            episodes += 1
            obs, info = env.reset()
    assert episodes > 0


def test_out_of_range_actions_are_clipped_and_nan_is_rejected() -> None:
    env = QuadConeEnv()
    env.reset(seed=0)
    _, _, _, _, a = env.step(np.full(8, 5.0, dtype=np.float32))
    env.reset(seed=0)
    _, _, _, _, b = env.step(np.ones(8, dtype=np.float32))
    np.testing.assert_array_equal(a["applied_rates"], b["applied_rates"])
    before = env.state().copy()
    for bad in (np.nan, np.inf, -np.inf):
        action = np.zeros(8, dtype=np.float32)
        action[3] = bad
        with pytest.raises(ValueError, match="action"):
            env.step(action)
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(7))
    with pytest.raises(TypeError, match="action"):
        env.step(["a"] * 8)
    np.testing.assert_array_equal(env.state(), before)


def rollout(env: gym.Env, seed: int, steps: int = 200) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(123)
    out = [obs]
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(rng.uniform(-0.2, 0.2, 8).astype(np.float32))
        out.append(obs)
        if terminated or truncated:
            break
    return np.array(out)


@pytest.mark.parametrize("mode", MODES)
def test_same_seed_same_trajectory_other_seed_other(mode: str) -> None:
    a = rollout(QuadConeEnv(mode=mode), 5)
    b = rollout(QuadConeEnv(mode=mode), 5)
    c = rollout(QuadConeEnv(mode=mode), 6)
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_rotor_loss_open_loop_stays_up_from_the_nominal_start() -> None:
    env = gym.make("QuadCone-v0", mode="rotor_loss")
    obs, info = env.reset(seed=0, options={"perturb": False})
    assert info["rotor_failed"]
    start = env.unwrapped.state()[:3].copy()  # type: ignore[attr-defined]
    action = env.unwrapped.open_loop_action()  # type: ignore[attr-defined]
    worst = 0.0
    for _ in range(100):  # 1 s at 100 Hz
        obs, _, terminated, _, info = env.step(action)
        assert not terminated
        np.testing.assert_allclose(info["applied_rates"][:4], qg.fault_hover_cone_rate())
        assert np.all(info["applied_rates"][4:] == 0.0)
        worst = max(worst, float(np.linalg.norm(env.unwrapped.state()[:3] - start)))  # type: ignore[attr-defined]
    assert worst < 0.2


def test_fault_injection_kills_the_rotors_at_the_drawn_instant() -> None:
    window = (1.0, 3.0)
    instants = set()
    for seed in range(8):
        env = gym.make("QuadCone-v0", mode="fault_injection", fault_window=window)
        _, info = env.reset(seed=seed)
        t_fault = info["fault_time"]
        assert window[0] <= t_fault <= window[1]
        instants.add(t_fault)
        action = np.zeros(8, dtype=np.float32)
        for k in range(400):
            t_start = k * 0.01  # the step's start time
            _, _, terminated, _, info = env.step(action)
            if t_start >= t_fault - 1e-9:
                assert info["rotor_failed"]
                assert np.all(info["applied_rates"][4:] == 0.0)
                assert np.all(env.unwrapped.state()[21:25] == 0.0)  # type: ignore[attr-defined]
            else:
                assert not info["rotor_failed"]
                assert np.all(info["applied_rates"][4:] > 0.0)
            if terminated:
                break
    assert len(instants) > 1


def test_divergence_terminates_with_finite_observations() -> None:
    env = QuadConeEnv()
    env.reset(seed=0)
    state = env.state()
    state[10:13] = [1e200, -1e200, 1e200]  # enormous body rates
    env.set_state(state)
    obs, reward, terminated, truncated, info = env.step(np.zeros(8, dtype=np.float32))
    assert terminated and not truncated and info["diverged"]
    assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs) and reward == 0.0


def test_render_rgb_array_changes_when_the_vehicle_moves() -> None:
    pytest.importorskip("pygame")
    env = gym.make("QuadCone-v0", mode="rotor_loss", render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert isinstance(first, np.ndarray) and first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    for _ in range(60):
        env.step(np.full(8, -1.0, dtype=np.float32))  # cone motors stopped: it falls
    second = env.render()
    assert second.shape == first.shape and not np.array_equal(first, second)


def test_record_video(tmp_path) -> None:  # type: ignore[no-untyped-def]
    pytest.importorskip("pygame")
    pytest.importorskip("moviepy")
    import imageio_ffmpeg
    from gymnasium.wrappers import RecordVideo

    folder = tmp_path / "videos"
    env = RecordVideo(gym.make("QuadCone-v0", mode="rotor_loss", render_mode="rgb_array"), str(folder),
                      disable_logger=True)
    env.reset(seed=0)
    for _ in range(20):
        _, _, terminated, truncated, _ = env.step(np.full(8, -1.0, dtype=np.float32))  # cones stopped: it falls
        assert not (terminated or truncated)
    env.close()
    videos = list(folder.glob("*.mp4"))
    assert len(videos) == 1
    # the reset frame and one per step, at the env's 100 frames per second
    assert imageio_ffmpeg.count_frames_and_secs(str(videos[0])) == (21, 0.21)
    reader = imageio_ffmpeg.read_frames(str(videos[0]))
    meta = next(reader)
    assert meta["size"] == (480, 480) and meta["fps"] == 100.0
    frames = [np.frombuffer(f, dtype=np.uint8) for f in reader]
    assert len(frames) == 21 and frames[0].std() > 5.0
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 0.5  # it moved (measured: 2.7)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"mode": "broken"}, ValueError, "mode"),
        ({"phi": 1.0}, ValueError, "phi"),
        ({"fault_window": (3.0, 1.0)}, ValueError, "fault_window"),
        ({"target": (0.0, 0.0)}, ValueError, "target"),
        ({"render_mode": "ascii"}, ValueError, "render_mode"),
        ({"colour": "red"}, TypeError, "colour"),
        ({"mass": -1.0}, ValueError, "mass"),
        ({"motor_tau": -0.1}, ValueError, "motor_tau"),
        ({"rotor_rate_max": 100.0}, ValueError, "rotor_rate_max"),
    ],
)
def test_bad_constructor_arguments(kwargs: dict, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        gym.make("QuadCone-v0", **kwargs)


def test_bad_reset_options() -> None:
    env = QuadConeEnv()
    with pytest.raises(ValueError, match="shake"):
        env.reset(options={"shake": True})
    with pytest.raises(TypeError, match="perturb"):
        env.reset(options={"perturb": "no"})


# ---------------------------------------------------------------------------------------------- vector


def fault_window_of(mode: str) -> dict[str, tuple[float, float]]:
    """A fault window inside the 30-step (0.3 s) episodes of these tests, for the mode that uses one."""
    return {"fault_window": (0.05, 0.25)} if mode == "fault_injection" else {}


def single_trajectories(mode: str, seeds: list[int], actions: np.ndarray) -> list[list[tuple]]:
    """Per seed, the (obs, reward, terminated, truncated) of a single env under the action rows."""
    out = []
    for i, seed in enumerate(seeds):
        env = gym.make("QuadCone-v0", mode=mode, max_episode_steps=30, **fault_window_of(mode))
        obs, _ = env.reset(seed=seed)
        traj = [(obs, 0.0, False, False)]
        for a in actions[:, i]:
            obs, r, te, tr, _ = env.step(a)
            traj.append((obs, r, te, tr))
            if te or tr:
                break
        out.append(traj)
    return out


@pytest.mark.parametrize("mode", MODES)
def test_vector_env_matches_single_envs_bitwise(mode: str) -> None:
    n, steps = 4, 30
    rng = np.random.default_rng(9)
    actions = rng.uniform(-0.3, 0.3, (steps, n, 8)).astype(np.float32)
    singles = single_trajectories(mode, [100 + i for i in range(n)], actions)
    for threads in (1, 2):
        venv = gym.make_vec("QuadCone-v0", num_envs=n, vectorization_mode="vector_entry_point",
                            mode=mode, max_episode_steps=30, num_threads=threads, **fault_window_of(mode))
        assert isinstance(venv.unwrapped, QuadConeVectorEnv)
        obs, _ = venv.reset(seed=100)
        for i in range(n):
            np.testing.assert_array_equal(obs[i], singles[i][0][0])
        for k in range(steps):
            obs, rew, te, tr, _ = venv.step(actions[k])
            for i in range(n):
                if k + 1 < len(singles[i]):
                    s_obs, s_r, s_te, s_tr = singles[i][k + 1]
                    np.testing.assert_array_equal(obs[i], s_obs)
                    assert rew[i] == s_r and te[i] == s_te and tr[i] == s_tr
        venv.close()


THREAD_ENVS = 192  # above the Rust core's parallel threshold (64 envs per call), uneven chunks on 3 threads
THREAD_STEPS = 60
# short episodes, faults at 0.05-0.15 s, a termination distance that random actions reach in some episodes
THREAD_KWARGS = {"mode": "fault_injection", "fault_window": (0.05, 0.15), "max_episode_steps": 20,
                 "terminate_distance": 0.15}


def flat_arrays(tree: object, prefix: str = "") -> dict[str, np.ndarray]:
    """The arrays of a (nested) info dict or list of dicts by path, for bitwise comparison."""
    out: dict[str, np.ndarray] = {}
    if isinstance(tree, dict):
        for k in sorted(tree):
            out.update(flat_arrays(tree[k], f"{prefix}/{k}"))
    elif isinstance(tree, (list, tuple)) or (isinstance(tree, np.ndarray) and tree.dtype == object):
        for i, v in enumerate(tree):
            out.update(flat_arrays(v, f"{prefix}[{i}]"))
    else:
        out[prefix] = np.asarray(tree)
    return out


def assert_bitwise_equal(a: dict[str, np.ndarray], b: dict[str, np.ndarray], what: str) -> None:
    assert a.keys() == b.keys(), what
    for k in a:
        assert a[k].dtype == b[k].dtype and a[k].shape == b[k].shape, f"{what}: {k}"
        if a[k].tobytes() != b[k].tobytes():
            x, y = a[k].reshape(-1), b[k].reshape(-1)
            bad = [i for i in range(x.size) if x[i:i + 1].tobytes() != y[i:i + 1].tobytes()][:5]
            pytest.fail(f"{what}: {k} differs at flat index {bad}: {x[bad].tolist()} != {y[bad].tolist()}")


def threaded_vector_run(threads: int) -> tuple[list[dict[str, np.ndarray]], tuple[int, int, int]]:
    """Every output of a native vector env run with random actions; the numbers of terminated and of
    truncated episodes and of rotor failures seen."""
    venv = gym.make_vec("QuadCone-v0", num_envs=THREAD_ENVS, vectorization_mode="vector_entry_point",
                        num_threads=threads, **THREAD_KWARGS)
    rng = np.random.default_rng(21)
    obs, info = venv.reset(seed=300)
    records = [flat_arrays({"obs": obs, "info": info})]
    failed = np.zeros(THREAD_ENVS, dtype=bool)
    terminated = truncated = faults = 0
    for _ in range(THREAD_STEPS):
        obs, rew, te, tr, info = venv.step(rng.uniform(-1, 1, (THREAD_ENVS, 8)).astype(np.float32))
        records.append(flat_arrays({"obs": obs, "reward": rew, "terminated": te, "truncated": tr, "info": info}))
        faults += int(np.sum(info["rotor_failed"] & ~failed))
        failed = info["rotor_failed"]
        terminated += int(np.sum(te))
        truncated += int(np.sum(tr))
    venv.close()
    return records, (terminated, truncated, faults)


def test_vector_env_is_bitwise_independent_of_the_thread_count() -> None:
    reference, counts = threaded_vector_run(1)
    terminated, truncated, faults = counts
    # 60 steps of episodes of at most 20: every sub-env finished and was autoreset at least twice, some
    # by termination, some by the time limit, and its rotors failed (at 0.05-0.15 s) in most episodes
    assert terminated > THREAD_ENVS // 2 and truncated > THREAD_ENVS, counts
    assert terminated + truncated >= 2 * THREAD_ENVS and faults >= 2 * THREAD_ENVS, counts
    for threads in (2, 3):
        records, other = threaded_vector_run(threads)
        assert other == counts
        assert len(records) == len(reference)
        for k, (a, b) in enumerate(zip(reference, records, strict=True)):
            assert_bitwise_equal(a, b, f"{threads} threads, step {k}")


def test_sb3_vec_env_is_bitwise_independent_of_the_thread_count() -> None:
    from quadcone_gym.sb3 import QuadConeSB3VecEnv

    def run(threads: int) -> tuple[list[dict[str, np.ndarray]], int]:
        venv = QuadConeSB3VecEnv(THREAD_ENVS, num_threads=threads, **THREAD_KWARGS)
        venv.seed(300)
        rng = np.random.default_rng(22)
        records = [flat_arrays({"obs": venv.reset()})]
        episodes = 0
        for _ in range(THREAD_STEPS):
            obs, rew, done, infos = venv.step(rng.uniform(-1, 1, (THREAD_ENVS, 8)).astype(np.float32))
            records.append(flat_arrays({"obs": obs, "reward": rew, "done": done, "infos": infos}))
            episodes += int(np.sum(done))
        return records, episodes

    reference, episodes = run(1)
    assert episodes >= 2 * THREAD_ENVS, episodes
    assert sum(k.endswith("terminal_observation") for r in reference for k in r) == episodes
    for threads in (2, 3):
        records, ep = run(threads)
        assert ep == episodes
        for k, (a, b) in enumerate(zip(reference, records, strict=True)):
            assert_bitwise_equal(a, b, f"SB3 VecEnv, {threads} threads, step {k}")


def test_vector_env_has_the_attributes_of_gymnasiums_vector_envs() -> None:
    native = gym.make_vec("QuadCone-v1", num_envs=2, vectorization_mode="vector_entry_point")
    sync = gym.make_vec("QuadCone-v1", num_envs=2, vectorization_mode="sync")
    for name in ("autoreset_mode", "observation_mode", "render_mode", "num_envs", "closed",
                 "single_observation_space", "single_action_space", "observation_space", "action_space"):
        assert getattr(native, name) == getattr(sync, name), name
    # The native env renders sub-env 0 as an image only; the rest of the metadata is the same.
    assert native.metadata["autoreset_mode"] == sync.metadata["autoreset_mode"]
    assert native.metadata["render_fps"] == sync.metadata["render_fps"]
    assert native.spec is not None and native.spec.id == "QuadCone-v1"


def test_vector_env_next_step_autoreset() -> None:
    venv = QuadConeVectorEnv(3, max_episode_steps=5)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert venv.autoreset_mode == AutoresetMode.NEXT_STEP
    venv.reset(seed=0)
    a = np.zeros((3, 8), dtype=np.float32)
    for _ in range(4):
        _, _, te, tr, _ = venv.step(a)
        assert not (te | tr).any()
    _, _, te, tr, _ = venv.step(a)
    assert tr.all() and not te.any()
    obs, rew, te, tr, info = venv.step(a)  # the autoreset step: first observations, reward 0
    assert not (te | tr).any() and np.all(rew == 0.0)
    assert np.all(info["time"] == 0.0)
    ref = QuadConeEnv()
    ref.reset(seed=0)
    for _ in range(5):
        ref.step(a[0])
    ref_obs, _ = ref.reset()  # the same generator draws the next start
    np.testing.assert_array_equal(obs[0], ref_obs)


def test_vector_env_same_step_autoreset_and_lone_reset_of_a_diverged_sub_env() -> None:
    venv = QuadConeVectorEnv(3, autoreset_mode="SameStep")
    assert venv.autoreset_mode == venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    venv.reset(seed=0)
    state = venv._core.state(1)
    state[10:13] = 1e200
    venv._core.set_state(1, state)
    before = [venv._core.state(i) for i in (0, 2)]
    obs, rew, te, tr, info = venv.step(np.zeros((3, 8), dtype=np.float32))
    assert te.tolist() == [False, True, False] and info["final_info"]["diverged"].tolist() == [False, True, False]
    assert info["_final_obs"].tolist() == info["_final_info"].tolist() == [False, True, False]
    assert not info["diverged"].any()  # sub-env 1 reports its new episode's start, as under SyncVectorEnv
    assert np.all(np.isfinite(obs)) and np.isfinite(info["final_obs"][1]).all()
    assert info["time"][1] == 0.0 and info["time"][0] == pytest.approx(0.01)  # only sub-env 1 was reset
    for i, b in zip((0, 2), before, strict=True):
        assert not np.array_equal(venv._core.state(i), b)  # the others simply stepped on


def test_sb3_vec_env_conventions() -> None:
    pytest.importorskip("stable_baselines3")
    from quadcone_gym.sb3 import QuadConeSB3VecEnv

    venv = QuadConeSB3VecEnv(2, max_episode_steps=4, mode="rotor_loss")
    venv.seed(7)
    obs = venv.reset()
    single = QuadConeEnv(mode="rotor_loss")
    s_obs, _ = single.reset(seed=8)
    np.testing.assert_array_equal(obs[1], s_obs)
    actions = np.zeros((2, 8), dtype=np.float32)
    for k in range(4):
        obs, rew, dones, infos = venv.step(actions)
        s_obs, s_rew, _, _, _ = single.step(actions[1])
        if k < 3:
            np.testing.assert_array_equal(obs[1], s_obs)
            assert not dones.any()
    assert dones.all()
    assert all(info["TimeLimit.truncated"] for info in infos)
    np.testing.assert_array_equal(infos[1]["terminal_observation"], s_obs)
    assert not np.array_equal(obs[1], s_obs)  # already the next episode's start


def test_sb3_vec_env_reset_without_seed_continues_the_streams() -> None:
    pytest.importorskip("stable_baselines3")
    from quadcone_gym.sb3 import QuadConeSB3VecEnv

    venv = QuadConeSB3VecEnv(2)
    venv.seed(5)
    first = venv.reset()
    second = venv.reset()
    single = QuadConeEnv()
    s_first, _ = single.reset(seed=5)
    s_second, _ = single.reset()
    np.testing.assert_array_equal(first[0], s_first)
    np.testing.assert_array_equal(second[0], s_second)


@pytest.mark.slow
def test_human_rendering_without_a_screen_leaves_the_process_usable(tmp_path) -> None:  # type: ignore[no-untyped-def]
    pytest.importorskip("pygame")
    pytest.importorskip("torch")
    import os
    import subprocess
    import sys

    code = ("import gymnasium as gym, quadcone_gym\n"
            "env = gym.make('QuadCone-v0', render_mode='human'); env.reset(seed=0)\n"
            "env.step(env.action_space.sample()); env.close()\n"
            "import torch, torch._dynamo\nprint('ok')\n")
    environ = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")}
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=environ, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0 and out.stdout.strip().endswith("ok"), out.stderr[-2000:]
