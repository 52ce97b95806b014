"""A stable-baselines3 ``VecEnv`` over the Rust core of ``QuadCone-v0`` (needs the ``train`` extra)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn, VecEnvWrapper

from . import _core
from ._validate import as_real_array, check_count
from .envs.quadcone import CoreOwner, action_space, concurrent_use, observation_space, open_loop_actions

__all__ = ["QuadConeSB3VecEnv"]


class QuadConeSB3VecEnv(CoreOwner, VecEnv):
    """``num_envs`` `QuadConeEnv` copies in one Rust call, with stable-baselines3's conventions:
    same-step autoreset, ``infos[i]["terminal_observation"]`` on the step that ends an episode, and
    ``infos[i]["TimeLimit.truncated"]`` when it ended by the time limit.

    ``seed(s)`` seeds sub-env i with ``s + i`` at the next ``reset()``, which then matches a single
    `QuadConeEnv` reset with that seed; a ``reset()`` without a new seed continues each sub-env's random
    stream. Keyword arguments are those of `QuadConeEnv`.

    Not thread-safe: a step is pending from ``step_async`` to the end of ``step_wait``, and a call to
    ``step_async`` or ``reset`` while a step is pending or a reset runs (from another thread, or a second
    ``step_async`` without ``step_wait``) raises RuntimeError saying so.
    """

    def __init__(self, num_envs: int = 1, *, num_threads: int = 1, max_episode_steps: int = _core.EPISODE_STEPS,
                 **kwargs: Any) -> None:
        num_envs = check_count("num_envs", num_envs)
        num_threads = check_count("num_threads", num_threads)
        max_episode_steps = check_count("max_episode_steps", max_episode_steps)
        self._build_core(num_envs, num_threads, max_episode_steps, kwargs)
        self.kwargs = dict(kwargs, max_episode_steps=max_episode_steps)
        self.render_mode = None
        super().__init__(num_envs, observation_space(self._core), action_space())
        self._actions: np.ndarray | None = None
        self._rng = np.random.default_rng()
        self._seeded = False
        self._control_dt = float(self._core.control_dt)

    def reset(self) -> np.ndarray:
        if not self._busy.acquire(False):
            raise concurrent_use(self, "reset")
        try:
            return self._reset()
        finally:
            self._busy.release()

    def _reset(self) -> np.ndarray:
        for i in range(self.num_envs):
            # Like gymnasium's reset(seed=None): without a seed each sub-env continues its own stream
            # (seeded from entropy on the very first reset).
            seed = self._seeds[i]
            if seed is None and not self._seeded:
                seed = int(self._rng.integers(0, 2**63))
            if seed is not None:
                self._core.seed(i, int(seed) % 2**64)
            perturb = bool(self._options[i].get("perturb", True)) if self._options[i] else True
            self._core.reset(i, perturb)
        self._seeded = True
        self._reset_seeds()
        self._reset_options()
        obs, _, _, _ = self._core.outputs()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        # The step stays pending, holding the env, until step_wait has stepped the core.
        if not self._busy.acquire(False):
            raise concurrent_use(self, "step_async", " (or step_async() was called twice without step_wait())")
        try:
            self._actions = as_real_array("actions", actions, (self.num_envs, 8), dtype=np.float32)
        except BaseException:
            self._busy.release()
            raise

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        try:
            return self._step_wait(self._actions)
        finally:
            self._actions = None
            self._busy.release()

    def _step_wait(self, actions: np.ndarray) -> VecEnvStepReturn:
        obs, reward, terminated, truncated = self._core.step(actions, "same_step")
        done = terminated | truncated
        d = self._core.details()
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in map(int, np.flatnonzero(done)):
            infos[i]["terminal_observation"] = d["final_observation"][i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos[i]["diverged"] = bool(d["final_diverged"][i])
        for i, info in enumerate(infos):
            info["rotor_failed"] = bool(d["rotor_failed"][i])
        return obs, reward.astype(np.float32), done, infos

    def open_loop_actions(self) -> np.ndarray:
        """Per sub-env, the action commanding the paper's open-loop inputs for its rotor state."""
        return open_loop_actions(self._core)

    def close(self) -> None:
        pass

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        method = getattr(self, method_name)
        return [method(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    @property
    def reward_terms(self) -> tuple[str, ...]:
        return tuple(_core.REWARD_TERMS)


class ActionRatePenalty(VecEnvWrapper):
    """Adds an action-rate penalty to the reward: ``-weight * mean_k |a_k(t) - a_k(t-1)|`` on the actions
    clipped to [-1, 1], so that a trained policy's motor commands do not switch from step to step (the
    first step of an episode has no previous action and no penalty). ``info["action_rate"]`` carries the
    unweighted mean |Δa| of the step. A training-side reward term: the env's own reward is unchanged."""

    def __init__(self, venv: VecEnv, weight: float) -> None:
        if not (isinstance(weight, (int, float)) and math.isfinite(weight) and weight >= 0):
            raise ValueError(f"weight must be a finite number >= 0, got {weight!r}")
        super().__init__(venv)
        self.weight = float(weight)
        self._prev = np.zeros((venv.num_envs, 8), dtype=np.float32)
        self._has_prev = np.zeros(venv.num_envs, dtype=bool)
        self._actions: np.ndarray | None = None

    def reset(self) -> Any:
        self._has_prev[:] = False
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.clip(np.asarray(actions, dtype=np.float32), -1.0, 1.0)
        self.venv.step_async(actions)

    def step_wait(self) -> VecEnvStepReturn:
        obs, reward, done, infos = self.venv.step_wait()
        assert self._actions is not None
        change = np.where(self._has_prev, np.abs(self._actions - self._prev).mean(axis=1), 0.0)
        self._prev[:] = self._actions
        self._has_prev[:] = ~done
        for i, info in enumerate(infos):
            info["action_rate"] = float(change[i])
        return obs, (reward - self.weight * change).astype(np.float32), done, infos
