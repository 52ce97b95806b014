"""A stable-baselines3 ``VecEnv`` over the Rust core of the registered envs (needs the ``train`` extra)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn, VecEnvWrapper

from . import _core
from ._validate import as_action, check_count, check_seed
from .envs import ENV_IDS, ENV_PRESETS
from .envs.quadcone import (
    CoreOwner,
    action_space,
    check_reset_options,
    concurrent_use,
    observation_space,
    open_loop_actions,
)
from .envs.vector import MAX_ENVS, landing_entries
from .protocol import curriculum_seed

__all__ = ["ActionRatePenalty", "Curriculum", "QuadConeSB3VecEnv"]


class QuadConeSB3VecEnv(CoreOwner, VecEnv):
    """``num_envs`` copies of the env ``env_id`` (``QuadCone-v0``, the default, ``QuadCone-v1``,
    ``QuadConeTrack-v1`` or ``QuadConeLand-v1``: what ``make_vec_env(env_id, num_envs, env_kwargs=kwargs)``
    would build; the keywords override the id's registered ones, ``preset`` and ``task`` too, as in
    ``gym.make``) in one Rust call, with stable-baselines3's conventions:
    same-step autoreset, ``infos[i]["terminal_observation"]`` on the step that ends an episode, and
    ``infos[i]["TimeLimit.truncated"]`` when it ended by the time limit.

    Every step's ``infos[i]`` has ``distance`` (to the target, or to the reference r(t) of the tracking task,
    from the true state: the protocol's success rule reads it), ``rotor_failed`` and ``failed_mask`` (on the
    step that ends an episode, those of its last step, like the terminal observation), and with the tracking
    task ``reference``, r(t). The draws of an episode (the single env's
    ``info["scenario"]``) are in ``reset_infos[i]["scenario"]`` from the reset that starts it, and in
    ``infos[i]["scenario"]`` on the step that ends it.

    ``seed(s)`` seeds sub-env i with ``s + i`` at the next ``reset()``, which then matches a single
    `QuadConeEnv` reset with that seed; a ``reset()`` without a new seed continues each sub-env's random
    stream. Keyword arguments are those of `QuadConeEnv`.

    Not thread-safe: a step is pending from ``step_async`` to the end of ``step_wait``, and a call to
    ``step_async`` or ``reset`` while a step is pending or a reset runs (from another thread, or a second
    ``step_async`` without ``step_wait``) raises RuntimeError saying so.
    """

    def __init__(self, num_envs: int = 1, *, env_id: str | None = None, num_threads: int = 1,
                 max_episode_steps: int = _core.EPISODE_STEPS, **kwargs: Any) -> None:
        num_envs = check_count("num_envs", num_envs, high=MAX_ENVS)
        num_threads = check_count("num_threads", num_threads)
        max_episode_steps = check_count("max_episode_steps", max_episode_steps)
        if env_id is not None:
            if env_id not in ENV_PRESETS:
                raise ValueError(f"env_id = {env_id!r} is invalid: must be one of {', '.join(ENV_IDS)}")
            kwargs = {**ENV_PRESETS[env_id], **kwargs}  # as gym.make: the keywords override the registered ones
        self._build_core(num_envs, num_threads, max_episode_steps, kwargs)
        self.kwargs = dict(kwargs, max_episode_steps=max_episode_steps)
        self.render_mode = None
        super().__init__(num_envs, observation_space(self._core), action_space())
        self._actions: np.ndarray | None = None
        self._rng = np.random.default_rng()
        self._seeded = False
        self._control_dt = float(self._core.control_dt)

    def _rebuilt(self, kwargs: dict[str, Any]) -> None:
        self.kwargs.update(kwargs)
        self._control_dt = float(self._core.control_dt)

    def seed(self, seed: int | None = None) -> Sequence[None | int]:
        """Seeds sub-env i with ``seed + i`` at the next ``reset()`` (``None``: a random seed, as SB3 does);
        the seed is checked as in `QuadConeEnv.reset` (an int in [0, 2**64 - num_envs])."""
        if seed is None:
            seed = int(self._rng.integers(0, 2**32 - 1))
        first = check_seed("seed", seed, span=self.num_envs)
        self._seeds = [first + i for i in range(self.num_envs)]
        return self._seeds

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        """Reset options for the next ``reset()``: one dict for every sub-env or one per sub-env, with the
        keys of `QuadConeEnv.reset` (``perturb``); checked here, so that a bad option is refused at once."""
        if options is None:
            options = {}
        per_env = [options] * self.num_envs if isinstance(options, dict) else options
        if not isinstance(per_env, (list, tuple)) or len(per_env) != self.num_envs:
            raise ValueError(f"options must be a dict or a list of {self.num_envs} dicts, got {options!r}")
        for o in per_env:
            check_reset_options(o)
        super().set_options(options)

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
                self._core.seed(i, int(seed))
            self._core.reset(i, check_reset_options(self._options[i] or None))
        self._seeded = True
        self._mark_reset()
        self._reset_seeds()
        self._reset_options()
        self._scenarios = [self._core.scenario(i) for i in range(self.num_envs)]
        self.reset_infos = [{"scenario": s} for s in self._scenarios]
        obs, _, _, _ = self._core.outputs()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        # The step stays pending, holding the env, until step_wait has stepped the core.
        if not self._busy.acquire(False):
            raise concurrent_use(self, "step_async", " (or step_async() was called twice without step_wait())")
        try:
            self._check_reset("step_async")
            self._actions = as_action("actions", actions, (self.num_envs, 8))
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
        distance = np.where(done, d["final_distance"], d["distance"])  # an ended episode's own last distance
        for i in map(int, np.flatnonzero(done)):
            infos[i]["terminal_observation"] = d["final_observation"][i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos[i]["diverged"] = bool(d["final_diverged"][i])
            # The ended episode's draws; the next one's, drawn by the autoreset, as SB3's own VecEnvs do.
            infos[i]["scenario"] = self._scenarios[i]
            self._scenarios[i] = self._core.scenario(i)
            self.reset_infos[i] = {"scenario": self._scenarios[i]}
        failed = np.where(done[:, None], d["final_failed_mask"], d["failed_mask"])  # likewise the ended one's
        # Converted for the whole batch at once: a reduction and a float() per sub-env cost several µs each.
        for info, dist, any_failed, mask in zip(infos, distance.tolist(), failed.any(axis=1).tolist(), failed,
                                                strict=True):
            info["distance"] = dist
            info["rotor_failed"] = any_failed
            info["failed_mask"] = mask
        if "reference" in d:  # the tracking task's r(t), an ended episode's own last one
            for info, r in zip(infos, np.where(done[:, None], d["final_reference"], d["reference"]), strict=True):
                info["reference"] = r
        if "final_outcome" in d:  # the landing task: an ended episode's touchdown and outcome
            touchdown, touched, landing, _ = landing_entries(d, "final_")
            for i in map(int, np.flatnonzero(done)):
                if touched[i]:
                    infos[i]["touchdown"] = {k: v[i].item() for k, v in touchdown.items()}
                infos[i]["landing"] = landing[i]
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


def _constant_schedule(value: float) -> Any:
    """A constant learning-rate schedule: stable-baselines3's ``ConstantSchedule`` where it has one, else (the
    older releases pyproject.toml admits) its ``get_schedule_fn``, which the newer ones deprecate."""
    try:
        from stable_baselines3.common.utils import ConstantSchedule
    except ImportError:  # an older stable-baselines3
        from stable_baselines3.common.utils import get_schedule_fn

        return get_schedule_fn(value)
    return ConstantSchedule(value)


class Curriculum(BaseCallback):
    """A training curriculum over the env's keyword arguments, as a stable-baselines3 callback (the
    ``callback`` key of an rl-zoo3 / ``train/train.py`` hyperparameter file).

    ``phases`` is a list of ``{"from_step": N, "env_kwargs": {...}}`` with increasing ``from_step``, each
    optionally with ``"learning_rate": lr`` too. At the first update boundary at or after env step N, the
    training env is rebuilt with the phase's ``env_kwargs`` over those in use (``reconfigure``: over the YAML's,
    then over the earlier phases'), and every sub-env is reset; a phase's ``learning_rate`` (a number > 0) is
    the constant learning rate from then on (the optimizer's state carries on). The episodes in flight are cut
    there; the rollout that ended before has already bootstrapped them from their value estimates. The sub-envs
    are then reseeded with ``1_000_000 * (phase + 1) + seed`` (the model's seed, or 0;
    `quadcone_gym.protocol.curriculum_seed`),
    i.e. away from the evaluation seeds, so that a run stays reproducible. A resumed run past N applies the
    phases it has passed at its first rollout.

    Works on `QuadConeSB3VecEnv` and on SB3's own vector envs of `QuadConeEnv` (as rl-zoo3 builds them),
    under any VecEnvWrapper (VecNormalize, VecMonitor, `ActionRatePenalty`)."""

    def __init__(self, phases: Sequence[dict[str, Any]], verbose: int = 0) -> None:
        super().__init__(verbose)
        if not isinstance(phases, (list, tuple)) or not phases:
            raise ValueError(f"phases must be a non-empty list of {{from_step, env_kwargs}} mappings, got {phases!r}")
        self.phases: list[dict[str, Any]] = []
        last = -1
        for k, p in enumerate(phases):
            if not isinstance(p, dict) or not {"from_step", "env_kwargs"} <= set(p) <= {"from_step", "env_kwargs",
                                                                                         "learning_rate"}:
                raise ValueError(f"phases[{k}] must be a mapping with the keys from_step and env_kwargs (and "
                                 f"optionally learning_rate), got {p!r}")
            lr = p.get("learning_rate")
            if lr is not None and (isinstance(lr, bool) or not isinstance(lr, (int, float)) or not 0 < lr < math.inf):
                raise ValueError(f"phases[{k}].learning_rate must be a number > 0, got {lr!r}")
            step, kwargs = p["from_step"], p["env_kwargs"]
            if isinstance(step, bool) or not isinstance(step, int) or step <= last:
                raise ValueError(f"phases[{k}].from_step must be an integer above {last} (increasing), got {step!r}")
            if not isinstance(kwargs, dict):
                raise ValueError(f"phases[{k}].env_kwargs must be a mapping, got {kwargs!r}")
            self.phases.append({"from_step": step, "env_kwargs": dict(kwargs),
                                **({"learning_rate": float(lr)} if lr is not None else {})})
            last = step
        self.phase = -1

    def _on_rollout_start(self) -> None:
        due = [k for k, p in enumerate(self.phases) if p["from_step"] <= self.model.num_timesteps]
        if due and due[-1] > self.phase:
            self._enter(due[-1])

    def _enter(self, phase: int) -> None:
        env = self.training_env
        base = env.unwrapped
        for k in range(self.phase + 1, phase + 1):
            kwargs = self.phases[k]["env_kwargs"]
            if isinstance(base, CoreOwner):
                base.reconfigure(**kwargs)
            else:
                base.env_method("reconfigure", **kwargs)
        rates = [self.phases[k]["learning_rate"] for k in range(phase + 1) if "learning_rate" in self.phases[k]]
        if rates:
            self.model.learning_rate = rates[-1]
            self.model.lr_schedule = _constant_schedule(rates[-1])
        seed = curriculum_seed(phase, int(self.model.seed or 0))
        env.seed(seed)
        self.model._last_obs = env.reset()  # type: ignore[assignment]
        self.model._last_episode_starts = np.ones(env.num_envs, dtype=bool)
        self.phase = phase
        self.logger.record("curriculum/phase", phase)
        if self.verbose:
            print(f"curriculum: phase {phase} from step {self.model.num_timesteps}: {self.phases[phase]['env_kwargs']}")

    def _on_step(self) -> bool:
        return True
