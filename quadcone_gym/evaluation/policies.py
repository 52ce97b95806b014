"""What the runner flies: the `Policy` protocol and its adapters.

A policy maps a batch of observations, shape ``(K, n)`` (one row per episode), to a batch of actions, shape
``(K, 8)`` in [-1, 1]; the runner calls ``policy.batch(obs, envs)`` once per step with the vector env whose
sub-envs fly the episodes (most policies ignore it; the open-loop inputs read the rotor state from it). The
one-env loop (`quadcone_gym.evaluation.runner.run_episode`) calls ``policy(obs, env)`` on one observation.

Adapters: `PPOPolicy` (a saved stable-baselines3 PPO model with its observation statistics), `SB3Policy` (any
stable-baselines3 or sb3-contrib model in memory, recurrent ones too), `OnnxPolicy` (a file
written by ``train/export.py``), `OpenLoopPolicy` (the paper's inputs), `ZeroPolicy`, and `CallablePolicy` (any
function obs -> action, on a batch or on one observation); `as_policy` picks one for a value. torch,
stable-baselines3 and onnxruntime are imported by the adapter that needs them, when it is made.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from quadcone_gym import artifacts
from quadcone_gym.lqr import LQRPolicy

__all__ = ["NAMED_POLICIES", "CallablePolicy", "ColumnsPolicy", "OnnxPolicy", "OpenLoopPolicy", "PPOPolicy", "Policy",
           "SB3Policy", "ScriptedDescentPolicy", "ZeroPolicy", "as_policy", "load_policy", "open_loop_policy",
           "rowwise_linear", "scripted_descent_policy", "vecnormalize_path", "zero_policy"]


@runtime_checkable
class Policy(Protocol):
    """A controller as the runner flies it: ``batch(obs, envs)`` maps observations ``(K, n)`` (float32, one row
    per episode) to actions ``(K, 8)`` (float32, in [-1, 1]: cone motors of arms 1-4, then rotor motors).
    ``envs`` is the vector env flying the episodes, for policies that read the env itself (the open-loop
    inputs); a policy of the observations alone ignores it. A plain function of the observations is one
    through `CallablePolicy`."""

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]: ...


def vecnormalize_path(model_path: Path) -> Path:
    """The normalisation statistics saved with a policy file (`quadcone_gym.artifacts.stats_path`):
    ``model.zip`` -> ``vecnormalize.pkl``, ``best_model.zip`` -> ``best_vecnormalize.pkl``,
    ``<prefix>_<steps>_steps.zip`` -> ``<prefix>_vecnormalize_<steps>_steps.pkl``."""
    return artifacts.stats_path(model_path)


def rowwise_linear(x: Any, layer: Any) -> Any:
    """``layer(x)`` for a ``torch.nn.Linear``, each row's dot products summed in an order that does not
    depend on the other rows: BLAS picks its kernel (and with it the rounding) by batch size, so
    ``x @ W.T`` on 100 rows differs in the last bits from the same rows one at a time."""
    return (x[:, None, :] * layer.weight[None, :, :]).sum(-1) + layer.bias


class PPOPolicy:
    """A saved SB3 PPO model as a deterministic obs -> action function; also the MLP actor of a saved SAC, TD3
    or TQC model (`artifacts.algorithm_of` tells which saved the file).

    Its statistics must be where `vecnormalize_path` puts them (`artifacts.MissingStatisticsError`
    otherwise) unless ``normalization=False``; its spaces must be those of the env made with
    ``env_kwargs`` (default: QuadCone-v0's; `artifacts.SpaceMismatchError`).

    The action is SB3's deterministic action (PPO: the Gaussian mean of the actor network, clipped into the
    action space; SAC and TQC: the tanh of the actor's mean; TD3: its actor's output; the last three rescaled
    from [-1, 1] to the action space, as SB3 does), computed with `rowwise_linear` so that a batch of
    observations gives bitwise the actions of its rows one at a time. It equals
    ``model.predict(x, deterministic=True)`` up to float32 rounding (a few 1e-7). ``rowwise=False`` uses the
    layers' own matrix products (25x faster on 100 rows; the same batch gives the same actions, but its rows
    differ from one-at-a-time in the last bits)."""

    def __init__(self, model_path: Path, normalization: bool = True, env_kwargs: dict[str, Any] | None = None,
                 rowwise: bool = True) -> None:
        import torch

        from quadcone_gym.sb3 import QuadConeSB3VecEnv

        torch.set_num_threads(1)
        env = QuadConeSB3VecEnv(1, **(env_kwargs or {}))
        loaded = artifacts.load(Path(model_path), env, normalization=normalization, training=False)
        self.vecnormalize_file: Path | None = loaded.stats_path
        self.use(loaded.model, loaded.vecnormalize)
        self.rowwise = rowwise

    @classmethod
    def from_model(cls, model: Any, vecnormalize: Any) -> PPOPolicy:
        """The policy of a model in memory (e.g. during training), with its statistics or None."""
        self = cls.__new__(cls)
        self.vecnormalize_file = None
        self.use(model, vecnormalize)
        self.rowwise = True
        return self

    def use(self, model: Any, vecnormalize: Any) -> None:
        import torch

        self.model = model
        self.vecnormalize: Any = vecnormalize
        policy = self.model.policy
        actor = getattr(policy, "actor", None)
        space = self.model.action_space
        self.low = np.asarray(space.low, dtype=np.float32)
        self.high = np.asarray(space.high, dtype=np.float32)
        self.squashed = actor is not None
        if actor is None:
            if not hasattr(policy, "mlp_extractor") or getattr(policy, "lstm_actor", None) is not None:
                raise TypeError(f"PPOPolicy flies an MLP policy (PPO, SAC, TD3, TQC), not a "
                                f"{type(policy).__name__}; use SB3Policy for it")
            self.layers = [*policy.mlp_extractor.policy_net, policy.action_net]
        elif hasattr(actor, "latent_pi"):  # SAC, TQC: a squashed Gaussian, whose mean is tanh(mu(latent))
            self.layers = [*actor.latent_pi, actor.mu, torch.nn.Tanh()]
        else:  # TD3: mu ends in its own tanh
            self.layers = [*actor.mu]

    def actions(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        """Deterministic actions for a batch of raw observations, shape (K, 35) -> (K, 8)."""
        import torch

        x = self.vecnormalize.normalize_obs(obs) if self.vecnormalize is not None else obs
        with torch.no_grad():
            h = torch.as_tensor(np.asarray(x)).float()
            for layer in self.layers:
                h = rowwise_linear(h, layer) if self.rowwise and isinstance(layer, torch.nn.Linear) else layer(h)
        a = h.numpy()
        if self.squashed:  # SB3's unscale_action from [-1, 1]
            a = self.low + 0.5 * (a + 1.0) * (self.high - self.low)
        return np.clip(a, self.low, self.high).astype(np.float32)

    def __call__(self, obs: NDArray[np.float32], env: gym.Env[Any, Any]) -> NDArray[np.float32]:
        return self.actions(obs[None, :])[0]

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        return self.actions(obs)


class SB3Policy:
    """Any stable-baselines3 model (PPO, SAC, TD3, TQC, RecurrentPPO) with its statistics as an evaluation
    `Policy`: the deterministic ``predict`` on normalised observations. A recurrent
    policy's state is kept per sub-env from the first call on, so one instance flies one batch of episodes
    (the runner steps every sub-env until the last episode ends)."""

    def __init__(self, model: Any, vecnormalize: Any) -> None:
        self.model = model
        self.vecnormalize = vecnormalize
        self.state: Any = None
        self.first = True

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        x = self.vecnormalize.normalize_obs(obs) if self.vecnormalize is not None else obs
        action, self.state = self.model.predict(x, state=self.state, episode_start=np.full(len(obs), self.first),
                                                deterministic=True)
        self.first = False
        return action


class OnnxPolicy:
    """A policy file exported by ``train/export.py``: input ``obs`` (float32, ``(batch, n_obs)``, raw
    observations), output ``action`` (float32, ``(batch, 8)``; the statistics and the clipping are inside the
    file), run by onnxruntime on the CPU. ``env_id`` and ``env_kwargs`` are those its metadata records (the env
    of the exported policy), None/{} for a file without them."""

    def __init__(self, path: Path | str) -> None:
        import json

        import onnxruntime as ort

        self.path = Path(path)
        self.session = ort.InferenceSession(str(self.path), providers=["CPUExecutionProvider"])
        self.input_name = self.session.get_inputs()[0].name
        self.output_name = self.session.get_outputs()[0].name
        meta = dict(self.session.get_modelmeta().custom_metadata_map)
        self.env_id: str | None = meta.get("env_id")
        self.env_kwargs: dict[str, Any] = json.loads(meta["env_kwargs"]) if "env_kwargs" in meta else {}

    def actions(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        (action,) = self.session.run([self.output_name], {self.input_name: np.asarray(obs, dtype=np.float32)})
        return np.asarray(action, dtype=np.float32)

    def __call__(self, obs: NDArray[np.float32], env: gym.Env[Any, Any]) -> NDArray[np.float32]:
        return self.actions(obs[None, :])[0]

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        return self.actions(obs)


class CallablePolicy:
    """Any function of the observations as a `Policy`: ``fn(obs (K, n)) -> actions (K, 8)`` with
    ``batched=True`` (the default), or ``fn(obs (n,)) -> action (8,)`` called row by row with ``batched=False``.
    The actions are taken as float32 and must have 8 entries per row."""

    def __init__(self, fn: Callable[[NDArray[np.float32]], Any], batched: bool = True) -> None:
        self.fn = fn
        self.batched = batched

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        if self.batched:
            out = np.asarray(self.fn(obs), dtype=np.float32)
        else:
            out = np.stack([np.asarray(self.fn(row), dtype=np.float32) for row in obs]) if len(obs) else \
                np.zeros((0, 8), dtype=np.float32)
        if out.shape != (len(obs), 8):
            raise ValueError(f"the policy returned actions of shape {out.shape} for {len(obs)} observations; "
                             f"expected ({len(obs)}, 8)" + ("" if self.batched else " (8 per observation)"))
        return out

    def __call__(self, obs: NDArray[np.float32], env: gym.Env[Any, Any]) -> NDArray[np.float32]:
        return self.batch(obs[None, :], env)[0]


class ColumnsPolicy:
    """A policy flown on some columns of a wider observation: ``inner`` sees ``obs[:, columns]`` (e.g. the hover
    policy on the tracking task, without the reference's entries)."""

    def __init__(self, inner: Policy, columns: list[int]) -> None:
        self.inner = inner
        self.columns = np.asarray(columns, dtype=np.intp)

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        return self.inner.batch(np.ascontiguousarray(obs[:, self.columns]), envs)

    def __call__(self, obs: NDArray[np.float32], env: gym.Env[Any, Any]) -> NDArray[np.float32]:
        return self.batch(obs[None, :], env)[0]


class OpenLoopPolicy:
    """The paper's open-loop inputs for each env's current rotor state (eq. 28-29, then eq. 30-33)."""

    def __call__(self, obs: NDArray[np.float32], env: gym.Env[Any, Any]) -> NDArray[np.float32]:
        return np.asarray(env.unwrapped.open_loop_action(), dtype=np.float32)  # type: ignore[attr-defined]

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        return np.asarray(envs.unwrapped.open_loop_actions(), dtype=np.float32)


class ZeroPolicy:
    """The zero action."""

    def __call__(self, obs: NDArray[np.float32], env: gym.Env[Any, Any]) -> NDArray[np.float32]:
        return np.zeros(8, dtype=np.float32)

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        return np.zeros((len(obs), 8), dtype=np.float32)


class ScriptedDescentPolicy:
    """The landing task's reference row: the paper's open-loop inputs (`OpenLoopPolicy`) with every commanded
    rate lowered by √(1 − a/g), so that the ideal vehicle's thrust falls short of its weight by m·a and it sinks
    at the constant acceleration ``sink`` = a (m/s²). The default, 0.06 m/s², is the least that brings it down
    from the highest start (3 m) within the 10 s episode; it touches down at √(2·a·h), 0.42-0.60 m/s from
    1.5-3 m. No feedback: it shows what the landing task asks beyond the paper's inputs."""

    def __init__(self, sink: float = 0.06) -> None:
        self.sink = sink

    def _lowered(self, action: NDArray[np.float32], rotor_failed: bool, gravity: float) -> NDArray[np.float32]:
        scale = math.sqrt(1.0 - self.sink / gravity)
        out = action.copy()
        # The rates the open-loop action commands: the cone motors' after a rotor loss, else the rotors';
        # each action is (a + 1)/2 of its limit.
        rates = slice(0, 4) if rotor_failed else slice(4, 8)
        out[rates] = scale * (action[rates] + 1.0) - 1.0
        return out

    def __call__(self, obs: NDArray[np.float32], env: gym.Env[Any, Any]) -> NDArray[np.float32]:
        u = env.unwrapped
        return self._lowered(np.asarray(u.open_loop_action(), dtype=np.float32),  # type: ignore[attr-defined]
                             bool(u._core.rotor_failed(0)), float(u.params["gravity"]))  # type: ignore[attr-defined]

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        core = envs.unwrapped._core
        g = float(core.params()["gravity"])
        actions = np.asarray(envs.unwrapped.open_loop_actions(), dtype=np.float32)
        return np.stack([self._lowered(a, bool(core.rotor_failed(i)), g) for i, a in enumerate(actions)])


open_loop_policy = OpenLoopPolicy()
zero_policy = ZeroPolicy()
scripted_descent_policy = ScriptedDescentPolicy()


#: The controllers `as_policy` and `evaluate` take by name.
NAMED_POLICIES: dict[str, Policy] = {"open_loop": open_loop_policy, "zero": zero_policy,
                                     "scripted_descent": scripted_descent_policy, "lqr": LQRPolicy()}


def load_policy(path: Path | str, normalization: bool = True, env_kwargs: dict[str, Any] | None = None,
                rowwise: bool = True) -> PPOPolicy | OnnxPolicy:
    """The policy in a file: an ONNX export (``.onnx``, `OnnxPolicy`) or a stable-baselines3 model with its
    statistics (any other file, `PPOPolicy` with these arguments)."""
    path = Path(path)
    if path.suffix == ".onnx":
        return OnnxPolicy(path)
    return PPOPolicy(path, normalization=normalization, env_kwargs=env_kwargs, rowwise=rowwise)


def as_policy(policy: Any) -> Policy:
    """``policy`` as a `Policy`: itself when it has ``batch``, the named controller for ``"open_loop"``,
    ``"zero"``, ``"scripted_descent"`` and ``"lqr"`` (`quadcone_gym.lqr.LQRPolicy`), `CallablePolicy` (batched) for
    any other callable."""
    if isinstance(policy, Policy):
        return policy
    if isinstance(policy, str) and policy in NAMED_POLICIES:
        return NAMED_POLICIES[policy]
    if callable(policy):
        return CallablePolicy(policy)
    raise TypeError(f"a policy has batch(obs, envs) or is a callable obs -> action, got {type(policy).__name__}")
