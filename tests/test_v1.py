"""`QuadCone-v1`, the realistic preset, through the Python API: env checkers in every mode and fault
setting, the vector envs against the single env, keyword errors, the episode's draws in `info`, copies,
and a docstring that documents every option."""

from __future__ import annotations

import copy
import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import quadcone_gym  # noqa: F401
from quadcone_gym import _core
from quadcone_gym.envs.quadcone import QuadConeEnv
from quadcone_gym.envs.vector import QuadConeVectorEnv
from quadcone_gym.sb3 import QuadConeSB3VecEnv

from fixtures.infos import differences

MODES = ("healthy", "rotor_loss", "fault_injection")
FAULTS: list[dict[str, Any]] = [
    {},
    {"failed_rotors": "all"},
    {"failed_rotors": [2]},
    {"failed_rotors": [1, 3]},
    {"failed_rotors": [3, 4]},
    {"failed_rotors": [1, 2, 4]},
    {"failed_rotors": "none", "rotor_effectiveness": (0.5, 1.0, 1.0, 0.8), "stuck_cones": [2]},
    {"action_delay": 7, "fault_at_start_probability": 1.0},
]


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("faults", FAULTS, ids=lambda f: ",".join(f"{k}={v}" for k, v in f.items()) or "default")
def test_gymnasium_and_sb3_env_checkers_pass_for_v1(mode: str, faults: dict[str, Any]) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make("QuadCone-v1", mode=mode, fault_window=(0.0, 0.05), **faults)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(QuadConeEnv(preset="v1", mode=mode, **faults), warn=True)
    obs, info = env.reset(seed=4)
    assert obs.shape == (38,)
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        if terminated or truncated:
            break
    env.close()


def test_v1_is_the_documented_preset_and_differs_from_v0() -> None:
    v0 = gym.make("QuadCone-v0").unwrapped._core.config()
    v1 = gym.make("QuadCone-v1").unwrapped._core.config()
    assert v0["failed_rotors"] == "all" and v1["failed_rotors"] == "random"
    assert v1["motor_tau_range"] == (0.01, 0.05) and v0["motor_tau_range"] is None
    assert v1["gust_max"] == 0.5 and v1["randomize_mass"] == 0.15 and v1["noise_position"] > 0
    assert v1["observation"] == "v1" and v0["observation"] == "v0"
    assert gym.spec("QuadCone-v1").max_episode_steps == gym.spec("QuadCone-v0").max_episode_steps == 1000
    # Every part can be switched off by keyword: v1 with everything off flies exactly like v0.
    off = dict(failed_rotors="all", fault_at_start_probability=0.0, motor_tau_range=None, observation="v0",
               noise_position=0.0, noise_velocity=0.0, noise_attitude=0.0, noise_body_rates=0.0,
               noise_cone_angles=0.0, noise_motor_rates=0.0, bias_body_rates=0.0, randomize_mass=0.0,
               randomize_inertia=0.0, randomize_k_f=0.0, randomize_k_m=0.0, gust_max=0.0)
    a = gym.make("QuadCone-v0", mode="fault_injection")
    b = gym.make("QuadCone-v1", **off)
    assert b.unwrapped._core.config()["motor_tau_range"] is None, "motor_tau_range=None switches the draw off"
    for lag_off in (None, (0.0, 0.0)):
        b = gym.make("QuadCone-v1", **dict(off, motor_tau_range=lag_off))
        oa, _ = a.reset(seed=1)
        ob, _ = b.reset(seed=1)
        assert np.array_equal(oa, ob)
        rng = np.random.default_rng(0)
        for _ in range(300):
            act = rng.uniform(-1, 1, 8).astype(np.float32)
            ra, rb = a.step(act), b.step(act)
            assert np.array_equal(ra[0], rb[0]) and ra[1:4] == rb[1:4]
            if ra[2] or ra[3]:
                break


def single_trajectory(seed: int, actions: np.ndarray) -> list[np.ndarray]:
    env = gym.make("QuadCone-v1")
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, *_ = env.step(a)
        out.append(obs)
    return out


def test_vector_envs_match_the_single_v1_env_bitwise() -> None:
    n, steps = 4, 40
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, (steps, n, 8)).astype(np.float32)
    vec = gym.make_vec("QuadCone-v1", num_envs=n, vectorization_mode="vector_entry_point")
    obs, _ = vec.reset(seed=100)
    trace = [obs]
    for t in range(steps):
        obs, *_ = vec.step(actions[t])
        trace.append(obs)
    sb3 = QuadConeSB3VecEnv(n, preset="v1")
    sb3.seed(100)
    sb3_trace = [sb3.reset()]
    for t in range(steps):
        sb3.step_async(actions[t])
        sb3_trace.append(sb3.step_wait()[0])
    for i in range(n):
        single = single_trajectory(100 + i, actions[:, i])
        # Up to the first episode end the three agree (their autoresets differ in timing).
        for t, o in enumerate(single):
            assert np.array_equal(o, trace[t][i]), f"vector env, sub-env {i}, step {t}"
            assert np.array_equal(o, sb3_trace[t][i]), f"SB3 VecEnv, sub-env {i}, step {t}"


def test_sb3_vec_env_takes_an_env_id_as_make_vec_env_does() -> None:
    by_id = QuadConeSB3VecEnv(2, env_id="QuadCone-v1")
    assert by_id.observation_space == gym.make("QuadCone-v1").observation_space
    assert by_id.kwargs["preset"] == "v1"
    by_id.seed(3)
    by_preset = QuadConeSB3VecEnv(2, preset="v1")
    by_preset.seed(3)
    np.testing.assert_array_equal(by_id.reset(), by_preset.reset())
    assert QuadConeSB3VecEnv(1, env_id="QuadCone-v0").observation_space == QuadConeSB3VecEnv(1).observation_space
    with pytest.raises(ValueError, match=r"env_id = 'CartPole-v1' is invalid: must be one of QuadCone-v0, QuadCone-v1"):
        QuadConeSB3VecEnv(1, env_id="CartPole-v1")
    # the keywords override the id's registered ones, as gym.make's (and so make_vec_env's) do
    for env_id, override in [("QuadCone-v1", {"preset": "v0"}), ("QuadConeTrack-v1", {"preset": "v0"}),
                             ("QuadConeTrack-v1", {"task": "hover"})]:
        venv = QuadConeSB3VecEnv(1, env_id=env_id, **override)
        single = gym.make(env_id, **override)
        assert venv.observation_space == single.observation_space, (env_id, override)
        venv.seed(11)
        np.testing.assert_array_equal(venv.reset()[0], single.reset(seed=11)[0])


def test_sb3_vec_env_infos_carry_the_distance_and_the_episode_draws() -> None:
    """The success rule needs every step's distance, that of the step ending an episode included; the draws of
    each episode come with its reset (reset_infos) and with its last step. Checked against single envs run
    through the same episodes (the SB3 env autoresets on the step that ends one)."""
    n, kwargs = 3, {"terminate_distance": 0.3, "max_episode_steps": 60, "fault_window": (0.1, 0.5)}
    rng = np.random.default_rng(5)
    venv = QuadConeSB3VecEnv(n, env_id="QuadCone-v1", **kwargs)
    venv.seed(40)
    venv.reset()
    singles = [gym.make("QuadCone-v1", **kwargs) for _ in range(n)]
    started = [env.reset(seed=40 + i)[1]["scenario"] for i, env in enumerate(singles)]
    for i in range(n):
        assert not differences(venv.reset_infos[i]["scenario"], started[i])
    ended = 0
    for _ in range(150):
        actions = rng.uniform(-1, 1, (n, 8)).astype(np.float32)
        _, _, dones, infos = venv.step(actions)
        for i, env in enumerate(singles):
            _, _, terminated, truncated, info = env.step(actions[i])
            assert infos[i]["distance"] == info["distance"]
            assert bool(dones[i]) == (terminated or truncated)
            if dones[i]:
                ended += 1
                assert not differences(infos[i]["scenario"], started[i])  # the ended episode's draws
                assert (infos[i]["failed_mask"] == info["failed_mask"]).all()  # and its last step's faults
                started[i] = env.reset()[1]["scenario"]
                assert not differences(venv.reset_infos[i]["scenario"], started[i])
                assert differences(started[i], infos[i]["scenario"])
            else:
                assert "scenario" not in infos[i]
    assert ended >= n


def test_reset_info_has_the_episode_draws() -> None:
    env = gym.make("QuadCone-v1")
    _, info = env.reset(seed=5)
    s = info["scenario"]
    nominal = _core.default_params()
    assert abs(s["mass"] / nominal["mass"] - 1) <= 0.15 and s["mass"] != nominal["mass"]
    assert 0.01 <= s["cone_motor_tau"] <= 0.05 and 0.01 <= s["rotor_motor_tau"] <= 0.05
    assert s["fault_mask"].shape == (4,) and s["fault_mask"].dtype == bool
    assert s["gust_onset"].shape == s["gust_duration"].shape == (2,) and (s["gust_duration"] > 0).all()
    assert s["gust_force"].shape == s["gust_moment"].shape == (2, 3)
    assert (np.linalg.norm(s["gust_force"], axis=1) <= 0.5 * s["mass"] * 9.8).all()
    _, again = env.reset(seed=5)
    assert not differences(again["scenario"], s)
    _, other = env.reset(seed=6)
    assert differences(other["scenario"], s)


def test_keyword_errors_name_the_argument() -> None:
    with pytest.raises(TypeError, match="frobnicate"):
        QuadConeEnv(preset="v1", frobnicate=1)
    with pytest.raises(TypeError, match="noise_position must be a real number"):
        QuadConeEnv(preset="v1", noise_position="loud")
    with pytest.raises(ValueError, match=r"failed_rotors = \(0\)"):
        QuadConeEnv(preset="v1", failed_rotors=[0])
    with pytest.raises(ValueError, match="rotor_effectiveness"):
        QuadConeEnv(preset="v1", rotor_effectiveness=(1.0, 1.0, 2.0, 1.0))
    with pytest.raises(ValueError, match="motor_tau_range"):
        QuadConeEnv(preset="v1", motor_tau_range=(0.05, 0.01))
    with pytest.raises(ValueError, match="preset"):
        QuadConeEnv(preset="v7")
    # numpy scalars and arrays are accepted like Python numbers and sequences.
    env = QuadConeEnv(preset="v1", gust_max=np.float32(0.25), failed_rotors=np.array([1, 2]), action_delay=np.int64(3))
    cfg = env._core.config()
    assert cfg["gust_max"] == pytest.approx(0.25) and cfg["failed_rotors"] == (1, 2) and cfg["action_delay"] == 3


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_v1_copies_continue_exactly(how: str) -> None:
    env = gym.make("QuadCone-v1", action_delay=5, wind_max=0.1).unwrapped
    env.reset(seed=9)
    rng = np.random.default_rng(9)
    for _ in range(30):
        env.step(rng.uniform(-1, 1, 8).astype(np.float32))
    twin = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    for _ in range(50):
        a = rng.uniform(-1, 1, 8).astype(np.float32)
        x, y = env.step(a), twin.step(a)
        assert np.array_equal(x[0], y[0]) and x[1:4] == y[1:4]
        assert x[4]["applied_rates"].tolist() == y[4]["applied_rates"].tolist()
        if x[2] or x[3]:
            break


def test_the_docstring_documents_every_option_with_its_unit_and_defaults() -> None:
    doc = QuadConeEnv.__doc__ or ""
    v0 = QuadConeEnv()._core.config()
    v1 = QuadConeEnv(preset="v1")._core.config()
    rows = {line.split("|")[1].strip(): line for line in doc.splitlines() if line.strip().startswith("| `")}
    for k in _core.KEYWORDS:
        name = k["name"]
        row = rows.get(f"`{name}`")
        assert row is not None, f"{name} is not in the arguments table"
        cells = [c.strip() for c in row.split("|")[1:-1]]
        assert cells[1] == k["unit"] and cells[2] == k["meaning"]
        if name != "preset":
            assert cells[3] != cells[4] or v0.get(name) == v1.get(name), name
    for section in ("## Observation Space", "## Arguments", "## Version History", "- v1:"):
        assert section in doc
    # The observation tables are the core's layout.
    for core in (QuadConeEnv()._core, QuadConeEnv(preset="v1")._core):
        for name, start, length, _, _ in core.observation_layout():
            index = str(start) if length == 1 else f"{start}-{start + length - 1}"
            assert f"| {index} |" in doc and f"(`{name}`)" in doc


def test_vector_env_infos_carry_each_new_episodes_draws() -> None:
    n = 3
    vec = gym.make_vec("QuadCone-v1", num_envs=n, vectorization_mode="vector_entry_point", max_episode_steps=5,
                       fault_window=(0.01, 0.04))
    _, infos = vec.reset(seed=40)
    assert infos["_scenario"].all()
    for i in range(n):
        _, single = gym.make("QuadCone-v1", fault_window=(0.01, 0.04)).reset(seed=40 + i)
        row = {k: np.asarray(v[i]) for k, v in infos["scenario"].items() if not k.startswith("_")}
        assert not differences(row, {k: np.asarray(v) for k, v in single["scenario"].items()})
    seen = 0
    for _ in range(12):
        _, _, _, _, infos = vec.step(np.zeros((n, 8), dtype=np.float32))
        if "scenario" in infos:
            started = infos["_scenario"]
            assert (infos["scenario"]["mass"][started] > 0).all() and (infos["scenario"]["mass"][~started] == 0).all()
            seen += int(started.sum())
    assert seen >= n, "the autoresets' draws were not reported"


def test_the_fault_mask_and_the_failed_arms_keep_one_name_and_one_shape_each() -> None:
    """`failed_rotors` is the keyword; the mask of failed rotor motors is `failed_mask` (4 bools per env)
    in every info and the core, as is the episode's `scenario["fault_mask"]`."""
    mask = [True, False, True, False]
    env = QuadConeEnv(preset="v1", mode="rotor_loss", failed_rotors=[1, 3])
    _, info = env.reset(seed=0)
    assert info["scenario"]["fault_mask"].tolist() == mask and "failed_rotors" not in info["scenario"]
    assert info["failed_mask"].tolist() == mask and "failed_rotors" not in info
    info = env.step(np.zeros(8, np.float32))[4]
    assert info["failed_mask"].tolist() == mask and env._core.failed_mask(0) == mask
    vec = QuadConeVectorEnv(3, preset="v1", mode="rotor_loss", failed_rotors=[2])
    vec.reset(seed=0)
    infos = vec.step(np.zeros((3, 8), np.float32))[4]
    assert infos["failed_mask"].tolist() == [[False, True, False, False]] * 3 and infos["_failed_mask"].all()
    sb3 = QuadConeSB3VecEnv(2, preset="v1", mode="rotor_loss", failed_rotors=[4])
    sb3.reset()
    sb3.step_async(np.zeros((2, 8), np.float32))
    assert [i["failed_mask"].tolist() for i in sb3.step_wait()[3]] == [[False, False, False, True]] * 2
