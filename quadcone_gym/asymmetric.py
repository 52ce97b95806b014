"""An asymmetric actor-critic for stable-baselines3 (needs the ``train`` extra): a critic that sees what the
simulation knows and the vehicle does not, an actor that sees only the env's observation.

Under randomised models, sensor noise, faults and delays the observation does not tell the return: the
value of a state depends on the episode's draws (mass, motor lags, which arms fail and when). A critic
given them (and the true state) estimates the return better, so the advantages that train the actor are
less noisy, while the actor stays a policy of what a real vehicle senses (Pinto et al., "Asymmetric Actor
Critic for Image-Based Robot Learning", RSS 2018).

- `PrivilegedObservation` (a ``vec_env_wrapper`` of a hyperparameter file) appends the privileged entries to
  each observation of a `quadcone_gym.sb3.QuadConeSB3VecEnv`.
- `AsymmetricActorCriticPolicy` is SB3's ``MlpPolicy`` whose actor network reads only the first
  ``actor_dim`` entries (the env's own observation) and whose critic reads them all.
- `actor_only` turns a trained model into a plain ``MlpPolicy`` model over the env's own observation (the
  actor's weights and its part of the normalisation statistics), which every tool that loads a policy
  (evaluation, ONNX export, rl-zoo3) takes as it is.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch
from numpy.typing import NDArray
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import MlpExtractor
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn
from torch import nn

from .artifacts import statistics_like

__all__ = ["AsymmetricActorCriticPolicy", "PrivilegedObservation", "actor_only", "privileged_names"]

#: Draws divided by the nominal parameter of the same name (their spread is a few per cent of a small number).
_RELATIVE = ("mass", "body_inertia", "k_f", "k_m", "arm_length")

#: The true-state entries, in order: (name, width).
_STATE_ENTRIES = (("true_position_error", 3), ("true_velocity", 3), ("true_quaternion", 4),
                  ("true_body_rates", 3), ("true_sin_cone_angles", 4), ("true_cos_cone_angles", 4),
                  ("true_cone_rates", 4), ("true_rotor_rates", 4))


def _base(venv: VecEnv) -> Any:
    from quadcone_gym.sb3 import QuadConeSB3VecEnv

    base = venv.unwrapped
    if not isinstance(base, QuadConeSB3VecEnv):
        raise TypeError(f"PrivilegedObservation needs a QuadConeSB3VecEnv underneath, got {type(base).__name__}")
    return base


def privileged_names(venv: VecEnv) -> list[tuple[str, int]]:
    """The privileged entries `PrivilegedObservation` appends over ``venv``, in order: (name, width)."""
    core = _base(venv)._core
    draws = core.scenarios(np.zeros(core.num_envs, dtype=bool))
    return [*_STATE_ENTRIES, *((k, int(np.prod(v.shape[1:], dtype=int))) for k, v in draws.items()),
            ("time", 1)]


class PrivilegedObservation(VecEnvWrapper):
    """Appends to each observation of a `QuadConeSB3VecEnv` (under any other VecEnvWrapper) what the
    simulation knows: the true state (position error, velocity, attitude quaternion with w >= 0, body rates,
    sine and cosine of the cone angles, cone and rotor rates over their maxima), the episode's draws
    (``info["scenario"]``: mass, inertia, k_f, k_m and arm length over their nominal values, the motor time
    constants, the fault pattern and its time, sensor bias, wind, gusts, both delays) and the episode's time
    [s]. The env's own observation stays the first ``actor_dim`` entries. On the step that ends an episode,
    ``infos[i]["terminal_observation"]`` gets the entries of that episode's last state, for the critic's
    bootstrap at a time limit. For the critic of `AsymmetricActorCriticPolicy` only: a policy must not read
    them."""

    def __init__(self, venv: VecEnv) -> None:
        _base(venv)
        space = venv.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise TypeError(f"PrivilegedObservation needs a flat Box observation, got {space}")
        self.actor_dim = int(space.shape[0])
        self.names = privileged_names(venv)
        extra = sum(w for _, w in self.names)
        low = np.concatenate([space.low, np.full(extra, -np.inf, dtype=np.float32)])
        high = np.concatenate([space.high, np.full(extra, np.inf, dtype=np.float32)])
        super().__init__(venv, observation_space=gym.spaces.Box(low, high, dtype=np.float32))
        self._draws = np.zeros((venv.num_envs, extra - sum(w for _, w in _STATE_ENTRIES) - 1), dtype=np.float64)
        self._params: dict[str, Any] = _base(venv)._core.params()

    @property
    def _core(self) -> Any:
        return _base(self.venv)._core  # looked up each time: a curriculum rebuilds the core

    def _draw_entries(self, mask: NDArray[np.bool_]) -> NDArray[np.float64]:
        core = self._core
        params = self._params
        cols = []
        for key, v in core.scenarios(mask).items():
            v = np.asarray(v, dtype=np.float64).reshape(len(mask), -1)
            cols.append(v / np.asarray(params[key], dtype=np.float64).reshape(1, -1) if key in _RELATIVE else v)
        return np.concatenate(cols, axis=1)

    def _state_entries(self, states: NDArray[np.float64]) -> NDArray[np.float64]:
        core = self._core
        params = self._params
        q = states[:, 6:10] * np.where(states[:, 6:7] < 0, -1.0, 1.0)
        cone = states[:, 13:17]
        return np.concatenate([states[:, 0:3] - np.asarray(core.target), states[:, 3:6], q, states[:, 10:13],
                               np.sin(cone), np.cos(cone), states[:, 17:21] / params["cone_rate_max"],
                               states[:, 21:25] / params["rotor_rate_max"]], axis=1)

    def _entries(self, obs: Any, states: NDArray[np.float64], draws: NDArray[np.float64],
                 steps: NDArray[Any]) -> NDArray[np.float32]:
        time = np.asarray(steps, dtype=np.float64).reshape(-1, 1) * self._core.control_dt
        return np.concatenate([obs, self._state_entries(states), draws, time], axis=1).astype(np.float32)

    def reset(self) -> NDArray[np.float32]:
        obs = self.venv.reset()
        core = self._core
        self._params = core.params()  # the nominal values; only a rebuild, which a reset follows, changes them
        draws = self._draw_entries(np.ones(self.num_envs, dtype=bool))
        if draws.shape != self._draws.shape:
            raise ValueError(f"the episode's draws now take {draws.shape[1]} entries, not {self._draws.shape[1]}: "
                             "the env was rebuilt with another number of gusts, which changes the observation")
        self._draws = draws
        return self._entries(obs, core.states(), self._draws, np.zeros(self.num_envs))

    def step_wait(self) -> VecEnvStepReturn:
        obs, reward, done, infos = self.venv.step_wait()
        core = self._core
        d = core.details()
        if done.any():
            ended = np.flatnonzero(done)
            final = self._entries(np.stack([infos[i]["terminal_observation"] for i in ended]),
                                  core.final_states()[ended], self._draws[ended], d["final_elapsed_steps"][ended])
            for row, i in enumerate(ended):
                infos[i]["terminal_observation"] = final[row]
            self._draws[done] = self._draw_entries(done)[done]
        return self._entries(obs, core.states(), self._draws, d["elapsed_steps"]), reward, done, infos


class _SplitMlpExtractor(nn.Module):
    """SB3's MlpExtractor with the policy network on the first ``actor_dim`` features only."""

    def __init__(self, feature_dim: int, actor_dim: int, net_arch: Any, activation_fn: type[nn.Module],
                 device: torch.device | str) -> None:
        super().__init__()
        if not 0 < actor_dim <= feature_dim:
            raise ValueError(f"actor_dim = {actor_dim!r} is invalid: must be in 1..{feature_dim} (the features)")
        arch = net_arch if isinstance(net_arch, dict) else dict(pi=net_arch, vf=net_arch)
        self.actor_dim = actor_dim
        actor = MlpExtractor(actor_dim, dict(pi=arch.get("pi", []), vf=[]), activation_fn, device)
        critic = MlpExtractor(feature_dim, dict(pi=[], vf=arch.get("vf", [])), activation_fn, device)
        self.policy_net, self.value_net = actor.policy_net, critic.value_net
        self.latent_dim_pi, self.latent_dim_vf = actor.latent_dim_pi, critic.latent_dim_vf

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: torch.Tensor) -> torch.Tensor:
        return self.policy_net(features[..., : self.actor_dim])

    def forward_critic(self, features: torch.Tensor) -> torch.Tensor:
        return self.value_net(features)


class AsymmetricActorCriticPolicy(ActorCriticPolicy):
    """SB3's ``MlpPolicy`` (``net_arch``, ``activation_fn``, ``log_std_init``, ... as there) whose actor reads
    only the first ``actor_dim`` entries of the observation, the env's own under `PrivilegedObservation`, and
    whose critic reads all of them. Give it as the class (``PPO(AsymmetricActorCriticPolicy, ...)``, or
    ``policy: quadcone_gym.asymmetric.AsymmetricActorCriticPolicy`` in a file ``train/train.py`` reads, which
    fills ``actor_dim`` from the wrapper)."""

    def __init__(self, *args: Any, actor_dim: int, **kwargs: Any) -> None:
        self.actor_dim = int(actor_dim)
        super().__init__(*args, **kwargs)

    def _build_mlp_extractor(self) -> None:
        # MlpExtractor's interface (forward_actor, forward_critic, latent_dim_pi, latent_dim_vf), not its class.
        self.mlp_extractor = _SplitMlpExtractor(  # type: ignore[assignment]
            self.features_dim, self.actor_dim, self.net_arch, self.activation_fn, self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "actor_dim": self.actor_dim}


def actor_only(model: Any, vecnormalize: VecNormalize | None) -> tuple[Any, VecNormalize | None]:
    """A trained model of `AsymmetricActorCriticPolicy` as a plain ``MlpPolicy`` model of the same algorithm
    over the env's own observation (``model.get_env()``'s `QuadConeSB3VecEnv`), with the actor's weights, the
    action noise's ``log_std``, the step count, and the first ``actor_dim`` entries of the observation
    statistics. Its value network is freshly initialised: the result is for acting (evaluation, export), and
    resuming the training needs the original model."""
    policy = model.policy
    if not isinstance(policy, AsymmetricActorCriticPolicy):
        raise TypeError(f"actor_only needs a model of AsymmetricActorCriticPolicy, got {type(policy).__name__}")
    base = _base(model.get_env())
    kwargs = {k: v for k, v in model.policy_kwargs.items() if k != "actor_dim"}
    plain = type(model)("MlpPolicy", base, policy_kwargs=kwargs, seed=model.seed, device=model.device,
                        n_steps=model.n_steps, batch_size=model.batch_size, gamma=model.gamma)
    plain.policy.mlp_extractor.policy_net.load_state_dict(policy.mlp_extractor.policy_net.state_dict())
    plain.policy.action_net.load_state_dict(policy.action_net.state_dict())
    with torch.no_grad():
        plain.policy.log_std.copy_(policy.log_std)
    plain.num_timesteps = model.num_timesteps
    if vecnormalize is None:
        return plain, None
    k = policy.actor_dim
    trained: Any = vecnormalize.obs_rms  # one RunningMeanStd: the observation is a Box
    return plain, statistics_like(vecnormalize, base, trained.mean[:k], trained.var[:k], training=False)
