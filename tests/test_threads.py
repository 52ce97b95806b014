"""One env stepped from two threads at once: the vector envs raise an error that says so; the single env's
steps are serialised whole."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from quadcone_gym import QuadConeEnv, QuadConeVectorEnv
from quadcone_gym.sb3 import QuadConeSB3VecEnv

TWO_THREADS = r"was stepped from two threads at once"


def gym_vector(n: int) -> Any:
    env = QuadConeVectorEnv(n, mode="rotor_loss")
    env.reset(seed=0)
    return env


def sb3_vector(n: int) -> Any:
    env = QuadConeSB3VecEnv(n, mode="rotor_loss")
    env.seed(0)
    env.reset()
    return env


def step(env: Any) -> Any:
    return env.step(np.zeros((env.num_envs, 8), dtype=np.float32))


MAKERS: list[tuple[str, Callable[[int], Any]]] = [("QuadConeVectorEnv", gym_vector),
                                                  ("QuadConeSB3VecEnv", sb3_vector)]


class BlockingCore:
    """Wraps a core so that its first batched step waits until released: a step in progress, on demand."""

    def __init__(self, core: Any) -> None:
        self.core = core
        self.entered = threading.Event()
        self.release = threading.Event()

    def step(self, *args: Any) -> Any:
        if not self.entered.is_set():  # the first call waits; any other goes straight through
            self.entered.set()
            assert self.release.wait(30)
        return self.core.step(*args)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.core, name)


@pytest.mark.parametrize(("name", "make"), MAKERS, ids=[m[0] for m in MAKERS])
def test_a_second_thread_is_told_the_env_is_being_stepped(name: str, make: Callable[[int], Any]) -> None:
    env = make(4)
    blocking = BlockingCore(env._core)
    env._core = blocking
    results: list[Any] = []
    worker = threading.Thread(target=lambda: results.append(step(env)))
    worker.start()
    assert blocking.entered.wait(30)
    # The first thread is inside its step: a step or a reset from here is refused, and says why.
    with pytest.raises(RuntimeError, match=rf"^{name}\.step(_async)?\(\) .*{TWO_THREADS}"):
        step(env)
    with pytest.raises(RuntimeError, match=rf"^{name}\.reset\(\) .*{TWO_THREADS}"):
        env.reset()
    blocking.release.set()
    worker.join(30)
    assert len(results) == 1 and results[0][0].shape == (4, 35)  # the first step completed normally
    env._core = blocking.core
    obs = step(env)[0]  # and the env is usable again
    assert np.isfinite(obs).all()


@pytest.mark.parametrize(("name", "make"), MAKERS, ids=[m[0] for m in MAKERS])
def test_two_threads_stepping_one_vector_env_get_the_error_not_a_borrow_failure(
        name: str, make: Callable[[int], Any]) -> None:
    # The real core: 2048 vehicles take milliseconds per step with the GIL released, so two threads let
    # through a barrier together collide. Each collision must be this error (not 'Already borrowed'),
    # and no step may be lost or half done.
    env = make(2048)
    barrier = threading.Barrier(2)
    errors: list[BaseException] = []
    steps = [0, 0]

    def run(k: int) -> None:
        for _ in range(10):
            barrier.wait(30)
            try:
                step(env)
                steps[k] += 1
            except BaseException as exc:
                errors.append(exc)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert errors, "the threads never collided"
    assert all(isinstance(e, RuntimeError) and TWO_THREADS in str(e) and name in str(e) for e in errors), errors
    assert sum(steps) + len(errors) == 20
    details = env._core.details()
    assert (details["elapsed_steps"] == sum(steps)).all()  # every completed call stepped every sub-env once


def test_step_async_twice_without_step_wait_is_named() -> None:
    env = sb3_vector(2)
    env.step_async(np.zeros((2, 8), dtype=np.float32))
    with pytest.raises(RuntimeError, match=r"step_async\(\) was called twice without step_wait\(\)"):
        env.step_async(np.zeros((2, 8), dtype=np.float32))
    env.step_wait()
    with pytest.raises(ValueError):
        env.step_async(np.full((2, 8), np.nan, dtype=np.float32))  # a refused action leaves no step pending
    step(env)


def test_single_env_steps_from_two_threads_are_serialised_whole() -> None:
    # QuadConeEnv.step is one Rust call that keeps the GIL: two threads' steps run one after the other,
    # each complete. Rarely the GIL changes hands inside a step (when the garbage collector runs Python
    # code); the other thread's step then raises the two-threads error and does not happen. With the
    # same action from both threads, the result is that of the completed steps in a row, bitwise.
    env, ref = QuadConeEnv(mode="healthy"), QuadConeEnv(mode="healthy")
    for e in (env, ref):
        e.reset(seed=3, options={"perturb": False})
    action = env.open_loop_action()  # the nominal hover: the episode runs on
    barrier = threading.Barrier(2)
    errors: list[BaseException] = []

    def run() -> None:
        barrier.wait(30)
        for _ in range(300):
            try:
                env.step(action)
            except BaseException as exc:
                errors.append(exc)

    threads = [threading.Thread(target=run) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert all(isinstance(e, RuntimeError) and str(e).startswith("QuadConeEnv.step()") and TWO_THREADS in str(e)
               for e in errors), errors
    done = 600 - len(errors)
    for _ in range(done):
        ref.step(action)
    assert env._core.details()["elapsed_steps"][0] == done
    assert np.array_equal(env.state(), ref.state())


class BorrowedCore:
    """A core that another thread holds: every call fails as the compiled core's borrow check does."""

    def __init__(self) -> None:
        self.error = RuntimeError("Already borrowed")

    def __getattr__(self, name: str) -> Any:
        raise self.error


def test_single_env_step_or_reset_meeting_another_threads_call_says_so() -> None:
    env = QuadConeEnv(mode="healthy")
    env.reset(seed=0)
    core, env._core = env._core, BorrowedCore()
    with pytest.raises(RuntimeError, match=rf"^QuadConeEnv\.step\(\) .*{TWO_THREADS}") as info:
        env.step(np.zeros(8, dtype=np.float32))
    assert info.value.__cause__ is env._core.error
    with pytest.raises(RuntimeError, match=rf"^QuadConeEnv\.step\(\) .*{TWO_THREADS}"):
        env.step([0.0] * 8)  # the converted-action path too
    with pytest.raises(RuntimeError, match=rf"^QuadConeEnv\.reset\(\) .*{TWO_THREADS}"):
        env.reset(seed=1)
    env._core = core
    assert env.step(np.zeros(8, dtype=np.float32))[0].shape == (35,)


def test_copies_of_a_guarded_env_step_on_their_own() -> None:
    import copy
    import pickle

    env = QuadConeVectorEnv(2, mode="rotor_loss")
    env.reset(seed=1)
    for clone in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        assert clone._busy is not env._busy and not clone._busy.locked()
        assert np.array_equal(step(clone)[0], step(copy.deepcopy(env))[0])
    sb3 = sb3_vector(2)
    sb3.step_async(np.zeros((2, 8), dtype=np.float32))
    pending = pickle.loads(pickle.dumps(sb3))  # taken between step_async and step_wait: its step is pending
    assert pending.step_wait()[0].shape == (2, 35)
    sb3.step_wait()
