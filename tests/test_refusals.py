"""Every input either does what the docs say or is refused, naming the argument, with nothing changed:
keyword precedence, seeds, stepping before a reset, observations under extreme sensor settings, settings
that cannot do what they say, refused vector resets, invalid randomised vehicles, huge batches and the
error messages of the envs' own arguments."""

from __future__ import annotations

import pickle
import subprocess
import sys
import threading

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

import quadcone_gym  # noqa: F401  (registers the envs)
from quadcone_gym import QuadConeEnv, QuadConeVectorEnv

sb3 = pytest.importorskip("quadcone_gym.sb3")


def v1_scenario(seed: int, **kwargs: object) -> dict:
    env = QuadConeEnv(preset="v1", **kwargs)
    return env.reset(seed=seed)[1]["scenario"]


# --- 2. an explicit keyword is applied, or refused naming both --------------------------------------------

@pytest.mark.parametrize("key", ["motor_tau", "cone_motor_tau", "rotor_motor_tau"])
def test_an_explicit_motor_time_constant_is_the_one_flown(key: str) -> None:
    for seed in range(5):
        s = v1_scenario(seed, **{key: 0.05})
        assert s[key if key != "motor_tau" else "cone_motor_tau"] == 0.05
        if key == "motor_tau":
            assert s["rotor_motor_tau"] == 0.05


def test_motor_tau_range_none_switches_the_lag_draw_off() -> None:
    s = v1_scenario(0, motor_tau_range=None)
    assert s["cone_motor_tau"] == 0.0 and s["rotor_motor_tau"] == 0.0
    assert QuadConeEnv(preset="v1", motor_tau_range=None)._core.config()["motor_tau_range"] is None


def test_a_time_constant_with_a_range_is_refused_naming_both() -> None:
    with pytest.raises(ValueError, match=r"motor_tau_range.*motor_tau = 0\.05"):
        gym.make("QuadCone-v1", motor_tau=0.05, motor_tau_range=[0.01, 0.02])


def test_an_explicit_nominal_value_is_flown_unless_its_width_is_given_too() -> None:
    assert {v1_scenario(seed, mass=0.5)["mass"] for seed in range(5)} == {0.5}
    masses = [v1_scenario(seed, mass=0.5, randomize_mass=0.1)["mass"] for seed in range(20)]
    assert len(set(masses)) == 20 and all(0.45 <= m <= 0.55 for m in masses)
    assert {v1_scenario(seed, k_f=9e-6)["k_f"] for seed in range(5)} == {9e-6}
    assert len({v1_scenario(seed, k_f=9e-6)["k_m"] for seed in range(5)}) == 5, "k_m is still drawn"


def test_fault_pattern_weights_with_a_fixed_fault_set_are_refused_naming_both() -> None:
    with pytest.raises(ValueError, match=r"fault_pattern_weights.*failed_rotors"):
        QuadConeEnv(preset="v1", failed_rotors=[1, 3], fault_pattern_weights=[1, 0, 0, 0, 0, 0])


# --- 3. one seed rule: an int in [0, 2**64 - 1] ------------------------------------------------------------

@pytest.mark.parametrize("seed", [2**64, 2**70, -1, -5])
def test_a_seed_outside_64_bits_is_refused(seed: int) -> None:
    env = QuadConeEnv()
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=seed)
    venv = QuadConeVectorEnv(2)
    with pytest.raises(ValueError, match=r"seed\[1\]"):
        venv.reset(seed=[0, seed])


@pytest.mark.parametrize("seed", [1.5, "x", True])
def test_a_seed_that_is_not_an_int_is_a_type_error(seed: object) -> None:
    with pytest.raises(TypeError, match="seed"):
        QuadConeEnv().reset(seed=seed)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="seed"):
        sb3.QuadConeSB3VecEnv(2).seed(seed)  # type: ignore[arg-type]


def test_distinct_accepted_seeds_give_distinct_episodes() -> None:
    env = QuadConeEnv()
    top = env.reset(seed=2**64 - 1)[0]
    assert not np.array_equal(top, env.reset(seed=0)[0])
    venv = QuadConeVectorEnv(2)
    with pytest.raises(ValueError, match=r"seed = 18446744073709551615.*2 sub-envs"):
        venv.reset(seed=2**64 - 1)
    obs, _ = venv.reset(seed=2**64 - 2)
    assert np.array_equal(obs[1], top)


# --- 4. a step after reconfigure() needs a reset ----------------------------------------------------------

def test_a_step_before_the_first_reset_or_after_reconfigure_is_refused() -> None:
    env = QuadConeEnv(preset="v1")
    with pytest.raises(ResetNeeded):
        env.step(np.zeros(8, dtype=np.float32))
    env.reset(seed=0)
    env.step(np.zeros(8, dtype=np.float32))
    env.reconfigure(motor_tau_range=[0.03, 0.05])
    with pytest.raises(ResetNeeded):
        env.step(np.zeros(8, dtype=np.float32))
    env.reset(seed=1)
    env.step(np.zeros(8, dtype=np.float32))
    made = gym.make("QuadCone-v1")
    made.reset(seed=0)
    made.unwrapped.reconfigure(gust_max=0.1)  # type: ignore[attr-defined]
    with pytest.raises(ResetNeeded):
        made.step(np.zeros(8, dtype=np.float32))
    for venv in (QuadConeVectorEnv(3), sb3.QuadConeSB3VecEnv(3)):
        venv.reset()
        venv.reconfigure(gust_max=0.1)
        with pytest.raises(ResetNeeded):
            venv.step(np.zeros((3, 8), dtype=np.float32))
        venv.reset()
        venv.step(np.zeros((3, 8), dtype=np.float32))


def test_a_vector_step_with_a_sub_env_never_reset_is_refused() -> None:
    venv = QuadConeVectorEnv(3)
    venv.reset(seed=0, options={"reset_mask": np.array([True, False, True])})
    with pytest.raises(ResetNeeded, match=r"sub-envs \[1\]"):
        venv.step(np.zeros((3, 8), dtype=np.float32))


def test_a_pickled_env_keeps_its_reset_state() -> None:
    env = QuadConeEnv()
    with pytest.raises(ResetNeeded):
        pickle.loads(pickle.dumps(env)).step(np.zeros(8, dtype=np.float32))
    env.reset(seed=0)
    pickle.loads(pickle.dumps(env)).step(np.zeros(8, dtype=np.float32))


# --- 6. no NaN in an observation, whatever the sensor settings ---------------------------------------------

@pytest.mark.parametrize("key", ["noise_attitude", "bias_attitude", "noise_cone_angles", "bias_cone_angles",
                                 "noise_position", "noise_motor_rates"])
@pytest.mark.parametrize("value", [1e200, 1.7976931348623157e308])
def test_a_sensor_error_that_no_sensor_can_have_is_refused(key: str, value: float) -> None:
    with pytest.raises(ValueError, match=rf"^{key} = .* is invalid: must be finite, >= 0 and <= 1e6"):
        QuadConeEnv(preset="v1", **{key: value})


@pytest.mark.parametrize("key", ["noise_attitude", "bias_attitude", "noise_cone_angles", "bias_cone_angles"])
def test_the_largest_sensor_error_allowed_gives_finite_observations_in_the_box(key: str) -> None:
    env = QuadConeEnv(preset="v1", **{key: 1e6})
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        for _ in range(20):
            assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
            obs, *_ = env.step(env.action_space.sample())


# --- 7. settings that cannot do what they say -------------------------------------------------------------

def test_a_target_beyond_the_divergence_bound_is_refused() -> None:
    with pytest.raises(ValueError, match=r"^target = \(0, 0, 2000000\) is invalid"):
        QuadConeEnv(target=[0, 0, 2e6])


def test_a_fault_window_after_the_episode_is_refused() -> None:
    with pytest.raises(ValueError, match=r"^fault_window = \(20, 30\) is invalid: must end before the episode"):
        gym.make("QuadCone-v0", mode="fault_injection", fault_window=[20, 30]).reset(seed=0)
    with pytest.raises(ValueError, match="fault_window"):
        QuadConeVectorEnv(2, mode="fault_injection", fault_window=[20, 30])
    with pytest.raises(ValueError, match="fault_window"):
        QuadConeVectorEnv(2, preset="v1", max_episode_steps=200)
    QuadConeVectorEnv(2, preset="v1", max_episode_steps=600)
    QuadConeEnv(mode="fault_injection", fault_window=[20, 30]).reset(seed=0)  # no time limit: it can strike


@pytest.mark.parametrize("value", [{0: 1, 1: 1, 2: 1}, {0.0, 1.0, 2.0}, b"abc", iter([0, 0, 1])])
def test_an_unordered_or_byte_sequence_is_not_a_list_of_numbers(value: object) -> None:
    with pytest.raises(TypeError, match="^target must be"):
        QuadConeEnv(target=value)


def test_numpy_arrays_and_tuples_are_sequences() -> None:
    assert QuadConeEnv(target=np.array([0.0, 0.0, 2.0])).target.tolist() == [0.0, 0.0, 2.0]
    assert QuadConeEnv(target=(0, 1, 2)).target.tolist() == [0.0, 1.0, 2.0]


# --- 9. a refused vector reset changes nothing ------------------------------------------------------------

@pytest.mark.parametrize("bad", [
    {"seed": [11, 12, 13, "x"]},
    {"seed": [11, 12, 13, 2**64]},
    {"seed": 0, "options": {"perturb": "no"}},
    {"seed": 0, "options": {"reset_mask": [True, False]}},
    {"seed": 0, "options": {"colour": 1}},
])
def test_a_refused_vector_reset_leaves_every_sub_env_as_it_was(bad: dict) -> None:
    venv = QuadConeVectorEnv(4)
    venv.reset(seed=5)
    for _ in range(50):
        venv.step(np.zeros((4, 8), dtype=np.float32))
    before = venv._core.snapshot(), venv.np_random.bit_generator.state
    with pytest.raises((TypeError, ValueError)):
        venv.reset(**bad)
    assert venv._core.snapshot() == before[0]
    assert venv.np_random.bit_generator.state == before[1]
    assert venv._core.details()["elapsed_steps"].tolist() == [50, 50, 50, 50]


# --- 11. every randomised vehicle is valid ----------------------------------------------------------------

@pytest.mark.parametrize("kwargs", [
    {"k_m": 1.7976931348623157e308},
    {"body_inertia": [1.7976931348623157e308] * 3},
    {"arm_length": 1.7976931348623157e308, "randomize_arm_length": 0.1},
])
def test_a_vehicle_whose_draws_could_be_invalid_is_refused_when_built(kwargs: dict) -> None:
    if "randomize_arm_length" not in kwargs and "randomize_mass" not in kwargs:
        # The nominal value alone switches v1's draw of it off: valid, and every seed resets.
        env = QuadConeEnv(preset="v1", **kwargs)
        for seed in range(10):
            env.reset(seed=seed)
        width = {"k_m": "randomize_k_m", "body_inertia": "randomize_inertia"}[next(iter(kwargs))]
        kwargs = {**kwargs, width: 0.15}
    with pytest.raises(ValueError, match=r"^randomize_\w+ = .* draws"):
        QuadConeEnv(preset="v1", **kwargs)
    with pytest.raises(ValueError, match="^randomize_"):
        QuadConeVectorEnv(4, preset="v1", **kwargs)


# --- 12. a batch too large for memory ---------------------------------------------------------------------

# QuadConeSB3VecEnv's case imports stable-baselines3 and torch in the subprocess.
@pytest.mark.parametrize("build", ["QuadConeVectorEnv", pytest.param("QuadConeSB3VecEnv", marks=pytest.mark.slow),
                                   "make_vec"])
def test_a_batch_too_large_for_memory_is_a_memory_error_naming_num_envs(build: str) -> None:
    code = f"""
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (6 * 2**30, 6 * 2**30))
import gymnasium as gym, quadcone_gym
from quadcone_gym import QuadConeVectorEnv
try:
    if {build!r} == "QuadConeVectorEnv":
        QuadConeVectorEnv(10**7)
    elif {build!r} == "make_vec":
        gym.make_vec("QuadCone-v1", num_envs=10**7, vectorization_mode="vector_entry_point")
    else:
        from quadcone_gym.sb3 import QuadConeSB3VecEnv
        QuadConeSB3VecEnv(10**7)
except MemoryError as e:
    print("MemoryError:", e)
    sys.exit(0)
sys.exit(3)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "num_envs = 10000000 needs" in out.stdout


def test_a_batch_beyond_the_documented_bound_is_refused() -> None:
    with pytest.raises(ValueError, match=r"num_envs = 16777217 is invalid"):
        QuadConeVectorEnv(2**24 + 1)
    with pytest.raises(ValueError, match=r"max_episode_steps = 4294967296 is invalid"):
        QuadConeVectorEnv(1, max_episode_steps=2**32)


# --- 13. clear messages -----------------------------------------------------------------------------------

@pytest.mark.parametrize("key", ["gusts", "action_delay", "substeps"])
def test_an_int_beyond_64_bits_names_the_argument(key: str) -> None:
    with pytest.raises(ValueError, match=rf"^{key} = {2**63} is invalid: must be an int in"):
        QuadConeEnv(**{key: 2**63})


def test_a_huge_int_for_a_real_keyword_is_a_real() -> None:
    assert QuadConeEnv(wind_max=2**63)._core.config()["wind_max"] == 2.0**63
    with pytest.raises(ValueError, match=r"^phi = 1\.18\d*e21 is invalid"):
        QuadConeEnv(phi=2**70)
    assert QuadConeEnv(gust_max=10**0)._core.config()["gust_max"] == 1.0


def test_a_zero_thrust_coefficient_names_k_f() -> None:
    with pytest.raises(ValueError, match=r"^k_f = 0 is invalid"):
        QuadConeEnv(k_f=0)


def test_a_fault_window_without_a_control_instant_names_the_control_period() -> None:
    with pytest.raises(ValueError, match=r"fault_window .* substeps·dt = 10000 x 0\.001 = 10 s"):
        QuadConeEnv(substeps=10000)


def test_floats_are_shown_short_and_the_gust_duration_rule_is_the_one_applied() -> None:
    with pytest.raises(ValueError, match=r"^phi = 1e300 is invalid"):
        QuadConeEnv(phi=1e300)
    with pytest.raises(ValueError, match=r"0 < low <= high"):
        QuadConeEnv(gust_duration=[0.5, 0.2])


def test_a_huge_finite_action_is_clipped_and_a_non_finite_one_is_refused_plainly() -> None:
    env = QuadConeEnv()
    env.reset(seed=0)
    big = np.full(8, 1e300)
    a = env.step(big)
    env.reset(seed=0)
    b = env.step(np.ones(8, dtype=np.float32))
    assert np.array_equal(a[0], b[0])
    with pytest.raises(ValueError, match="action must be finite") as info:
        env.step(np.full(8, np.inf))
    assert info.value.__context__ is None and info.value.__cause__ is None


@pytest.mark.parametrize("size", [(0, 0), (-5, 10), (3,), "big", (10.5, 10), (10**6, 10)])
def test_render_size_is_checked_when_the_env_is_built(size: object) -> None:
    with pytest.raises(ValueError, match="^render_size"):
        QuadConeEnv(render_mode="rgb_array", render_size=size)  # type: ignore[arg-type]


def test_the_sb3_vec_env_checks_seeds_and_options() -> None:
    venv = sb3.QuadConeSB3VecEnv(2)
    with pytest.raises(ValueError, match="unknown reset option 'colour'"):
        venv.set_options({"colour": 1})
    with pytest.raises(TypeError, match=r"options\['perturb'\] must be a bool"):
        venv.set_options({"perturb": "no"})
    with pytest.raises(ValueError, match="seed"):
        venv.seed(2**64 - 1)
    venv.seed(7)
    venv.set_options({"perturb": False})
    obs = venv.reset()
    single = QuadConeEnv().reset(seed=8, options={"perturb": False})[0]
    assert np.array_equal(obs[1], single)


def test_pickling_while_another_thread_steps_is_a_clear_error_or_a_copy() -> None:
    venv = QuadConeVectorEnv(256, num_threads=2)
    venv.reset(seed=0)
    actions = np.zeros((256, 8), dtype=np.float32)
    errors: list[BaseException] = []
    stop = threading.Event()

    def step() -> None:
        while not stop.is_set():
            try:
                venv.step(actions)
            except RuntimeError:
                pass

    t = threading.Thread(target=step)
    t.start()
    try:
        for _ in range(200):
            try:
                pickle.dumps(venv)
            except RuntimeError as e:
                errors.append(e)
    finally:
        stop.set()
        t.join()
    for e in errors:
        assert "stepped from two threads" in str(e) or "__getstate__" in str(e), e


class _ItemOnly:
    """An object with an ``item`` method but no ``dtype``: not a numpy scalar."""

    def item(self) -> float:
        return 0.5


def test_only_numpy_scalars_and_arrays_are_unwrapped() -> None:
    with pytest.raises(TypeError, match="^gust_max must be"):
        QuadConeEnv(gust_max=_ItemOnly())
    assert QuadConeEnv(gust_max=np.float32(0.25))._core.config()["gust_max"] == 0.25


@pytest.mark.parametrize(("kwargs", "at_start"), [
    ({"mode": "healthy"}, False),
    ({"mode": "rotor_loss"}, True),
    ({"mode": "fault_injection", "fault_at_start_probability": 0.0}, False),
    ({"mode": "fault_injection", "fault_at_start_probability": 1.0}, True),
])
def test_the_scenario_says_whether_the_faults_are_there_from_the_start(kwargs: dict, at_start: bool) -> None:
    for seed in range(3):
        s = QuadConeEnv(**kwargs).reset(seed=seed)[1]["scenario"]
        assert s["fault_at_start"] is at_start
        assert (s["fault_time"] > 0) is (kwargs["mode"] == "fault_injection" and not at_start)
