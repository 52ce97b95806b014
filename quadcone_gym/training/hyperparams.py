"""Hyperparameter files to algorithm arguments: rl-zoo3-style YAML entries for stable-baselines3's PPO
(`load_entry`, `ppo_arguments`, the ``lin_<value>`` schedules, the ``vec_env_wrapper`` and ``callback``
classes), as ``train/train.py``, ``bench/time_to_policy.py`` and the run records read them; and for the other
algorithms of the benchmark (`ALGORITHMS`, `algorithm_arguments`: SAC, TD3, TQC and RecurrentPPO, with
rl-zoo3's ``noise_type``/``noise_std``), as ``train/benchmark.py`` reads them.

Light to import: yaml, torch and stable-baselines3 are imported by the functions that need them.
"""

from __future__ import annotations

import importlib
import inspect
import math
from pathlib import Path
from typing import Any

from .._cli import yaml_error
from ..envs import ENV_IDS

__all__ = ["ALGORITHMS", "ENV_IDS", "INTEGER_HYPERPARAMS", "NOISE_KEYS", "NON_PPO_KEYS", "OFF_POLICY",
           "PPO_OWN_ARGUMENTS", "algorithm_arguments", "algorithm_class", "constructor_arguments",
           "hyperparams_record", "integer_hyperparam", "linear_schedule", "load_entry", "load_hyperparams",
           "normalize_arguments", "parse_policy_kwargs", "parse_schedules", "policy_class", "ppo_arguments",
           "read_yaml", "vec_env_wrappers", "yaml_callbacks", "yaml_classes"]

#: Keys of the YAML file that are not PPO constructor arguments.
NON_PPO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "normalize_kwargs", "env_kwargs",
                "vec_env_wrapper", "callback")
#: PPO constructor arguments that train.py sets from its own options, not from the YAML file.
PPO_OWN_ARGUMENTS = ("self", "policy", "env", "seed", "device", "tensorboard_log", "verbose", "_init_setup_model")
#: rl-zoo3's names of the algorithms the benchmark trains, and the classes they name.
ALGORITHMS = {"ppo": "stable_baselines3.PPO", "sac": "stable_baselines3.SAC", "td3": "stable_baselines3.TD3",
              "tqc": "sb3_contrib.TQC", "ppo_lstm": "sb3_contrib.RecurrentPPO"}
#: The off-policy ones: a replay buffer, and rl-zoo3's action-noise keys.
OFF_POLICY = ("sac", "td3", "tqc")
#: rl-zoo3's keys for an off-policy algorithm's exploration noise (not constructor arguments: rl-zoo3 builds
#: ``action_noise`` from them, and so does `algorithm_arguments`).
NOISE_KEYS = ("noise_type", "noise_std")
#: Integer hyperparameters and their smallest allowed values (stable-baselines3 needs minibatches of 2 or more).
INTEGER_HYPERPARAMS = {"n_envs": 1, "n_timesteps": 1, "n_steps": 1, "batch_size": 2, "n_epochs": 1,
                       "buffer_size": 1, "learning_starts": 0, "gradient_steps": 1, "train_freq": 1}


def read_yaml(path: Path) -> Any:
    """The YAML document in ``path`` (OSError and yaml.YAMLError for the caller to word)."""
    import yaml

    with open(path) as f:
        return yaml.safe_load(f)


def load_entry(path: Path, env_id: str | None = None) -> tuple[str, dict[str, Any]]:
    """The env id and its hyperparameters in an rl-zoo3-style YAML file: the entry ``env_id``, or the
    file's only entry when ``env_id`` is None."""
    import yaml

    try:
        data = read_yaml(path)
    except yaml.YAMLError as exc:
        raise ValueError(f"{path} is not valid YAML ({yaml_error(exc)})") from None
    if not isinstance(data, dict) or not data:
        raise ValueError(f"{path}: expected a mapping from env id to hyperparameters")
    if env_id is None:
        if len(data) != 1:
            raise ValueError(f"{path} has entries {', '.join(map(str, data))}; choose one with --env")
        env_id = str(next(iter(data)))
    if env_id not in data:
        raise ValueError(f"{path} has no entry {env_id!r} (it has {', '.join(map(str, data))})")
    if env_id not in ENV_IDS:
        raise ValueError(f"{path}: env id {env_id!r} is not one of {', '.join(ENV_IDS)}")
    if not isinstance(data[env_id], dict):
        raise ValueError(f"{path}: the entry {env_id} must be a mapping of hyperparameters, got {data[env_id]!r}")
    hp = dict(data[env_id])
    env_kwargs = hp.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"{path}: env_kwargs must be a mapping, got {env_kwargs!r}")
    hp["env_kwargs"] = dict(env_kwargs)
    return env_id, hp


def load_hyperparams(path: Path, env_id: str | None = None) -> dict[str, Any]:
    """The hyperparameters of one entry of an rl-zoo3-style YAML file (`load_entry`)."""
    return load_entry(path, env_id)[1]


def hyperparams_record(hp: dict[str, Any]) -> dict[str, Any]:
    """The hyperparameters as ``training.json`` records them (values other than numbers, strings and None
    as their repr), so that a run can be matched against its file."""
    return {k: (v if isinstance(v, (int, float, str, bool, type(None))) else repr(v)) for k, v in hp.items()}


def parse_policy_kwargs(value: Any) -> dict[str, Any]:
    """``policy_kwargs`` as a dict; a string is evaluated rl-zoo3-style with ``dict`` and ``nn`` only."""
    if value is None:
        return {}
    if isinstance(value, dict):
        return dict(value)
    if isinstance(value, str):
        import torch

        try:
            result = eval(value, {"__builtins__": {}}, {"dict": dict, "nn": torch.nn})  # noqa: S307
        except Exception as exc:  # a syntax error, an unknown name
            raise ValueError(f"policy_kwargs: cannot evaluate {value!r} ({type(exc).__name__}: {exc})") from None
        if not isinstance(result, dict):
            raise ValueError(f"policy_kwargs must evaluate to a dict, got {result!r}")
        return result
    raise ValueError(f"policy_kwargs must be a dict or a string, got {value!r}")


def linear_schedule(start: float) -> Any:
    """SB3 schedule falling linearly from ``start`` at the first update to 0 at the end of the budget."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * start

    return schedule


def parse_schedules(ppo_kwargs: dict[str, Any]) -> None:
    """rl-zoo3's ``lin_<value>`` for ``learning_rate`` and ``clip_range``: a linear schedule from value; the
    value (or the constant) must be a number > 0."""
    for key in ("learning_rate", "clip_range"):
        if key not in ppo_kwargs:
            continue
        value = ppo_kwargs[key]
        text = value[4:] if isinstance(value, str) and value.startswith("lin_") else value
        try:
            start = float(text) if isinstance(text, (int, float, str)) and not isinstance(text, bool) else math.nan
        except ValueError:
            start = math.nan
        if not (math.isfinite(start) and start > 0):
            raise ValueError(f"{key}: expected a number > 0 or lin_<number > 0>, got {value!r}")
        ppo_kwargs[key] = linear_schedule(start) if isinstance(value, str) else value


def integer_hyperparam(hp: dict[str, Any], key: str, default: int) -> int:
    """The integer hyperparameter ``key`` (`INTEGER_HYPERPARAMS` gives its smallest value), ``default`` when
    absent; ValueError naming it otherwise."""
    value = hp.get(key, default)
    minimum = INTEGER_HYPERPARAMS[key]
    if (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
            or value != int(value) or value < minimum):
        raise ValueError(f"{key} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def constructor_arguments(cls: Any, hp: dict[str, Any], extra: tuple[str, ...] = ()) -> dict[str, Any]:
    """The entries of ``hp`` that are ``cls``'s constructor arguments (all but `NON_PPO_KEYS` and ``extra``),
    with policy_kwargs and the schedules parsed; ValueError naming a key that ``cls`` does not take."""
    kwargs = {k: v for k, v in hp.items() if k not in NON_PPO_KEYS + extra}
    allowed = set(inspect.signature(cls.__init__).parameters) - set(PPO_OWN_ARGUMENTS)
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise ValueError(f"unknown hyperparameter {', '.join(map(str, unknown))} (allowed: {cls.__name__}'s "
                         f"{', '.join(sorted(allowed))}; and {', '.join(NON_PPO_KEYS + extra)})")
    kwargs["policy_kwargs"] = parse_policy_kwargs(kwargs.get("policy_kwargs"))
    parse_schedules(kwargs)
    return kwargs


def normalize_arguments(hp: dict[str, Any]) -> tuple[bool, dict[str, Any]]:
    """Whether the entry normalises observations and rewards (VecNormalize), and VecNormalize's arguments:
    ``normalize`` is a bool, or as in rl-zoo3 VecNormalize's arguments, a mapping or a string such as
    ``"dict(norm_obs=True, norm_reward=False)"``; ``normalize_kwargs`` adds arguments to a bool."""
    value = hp.get("normalize", False)
    norm_kwargs = hp.get("normalize_kwargs") or {}
    if not isinstance(norm_kwargs, dict):
        raise ValueError(f"normalize_kwargs must be a mapping, got {norm_kwargs!r}")
    if isinstance(value, str):
        try:
            value = eval(value, {"__builtins__": {}}, {"dict": dict, "True": True, "False": False})  # noqa: S307
        except Exception as exc:  # a syntax error, an unknown name
            raise ValueError(f"normalize: cannot evaluate {hp['normalize']!r} ({type(exc).__name__}: {exc})") from None
    if isinstance(value, dict):
        return True, {**value, **norm_kwargs}
    if not isinstance(value, bool):
        raise ValueError(f"normalize must be true, false, a mapping or a dict(...) string, got {value!r}")
    return value, dict(norm_kwargs)


def algorithm_class(name: str) -> Any:
    """The class of the algorithm named ``name`` (`ALGORITHMS`, rl-zoo3's names); ValueError for another."""
    if name not in ALGORITHMS:
        raise ValueError(f"algorithm must be one of {', '.join(ALGORITHMS)}, got {name!r}")
    module, _, cls = ALGORITHMS[name].rpartition(".")
    return getattr(importlib.import_module(module), cls)


def algorithm_arguments(name: str, hp: dict[str, Any], n_envs: int,
                        n_actions: int) -> tuple[dict[str, Any], bool, dict[str, Any]]:
    """From a YAML entry, as for `ppo_arguments`, for the algorithm ``name`` (`ALGORITHMS`): its keyword
    arguments, whether to normalise, and VecNormalize's arguments. For an off-policy algorithm rl-zoo3's
    ``noise_type`` (``normal`` or ``ornstein-uhlenbeck``) and ``noise_std`` become ``action_noise`` over
    ``n_actions`` actions, as rl-zoo3 builds it."""
    cls = algorithm_class(name)
    if name not in OFF_POLICY:
        return ppo_arguments(hp, n_envs, cls)
    import numpy as np
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    kwargs = constructor_arguments(cls, hp, NOISE_KEYS)
    for key in ("buffer_size", "learning_starts", "batch_size", "gradient_steps", "train_freq"):
        if key in kwargs:
            kwargs[key] = integer_hyperparam(kwargs, key, 0)
    noise_type = hp.get("noise_type")
    if noise_type is not None:
        std = hp.get("noise_std")
        if isinstance(std, bool) or not isinstance(std, (int, float)) or not (math.isfinite(std) and std > 0):
            raise ValueError(f"noise_std must be a number > 0 with noise_type, got {std!r}")
        noises = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}
        if noise_type not in noises:
            raise ValueError(f"noise_type must be one of {', '.join(noises)}, got {noise_type!r}")
        kwargs["action_noise"] = noises[noise_type](mean=np.zeros(n_actions), sigma=float(std) * np.ones(n_actions))
    elif "noise_std" in hp:
        raise ValueError("noise_std needs a noise_type (normal or ornstein-uhlenbeck)")
    return (kwargs, *normalize_arguments(hp))


def ppo_arguments(hp: dict[str, Any], n_envs: int,
                  cls: Any = None) -> tuple[dict[str, Any], bool, dict[str, Any]]:
    """From a YAML entry: PPO's keyword arguments (policy_kwargs and schedules parsed), whether to normalise,
    and VecNormalize's keyword arguments; ``cls`` is another on-policy class of PPO's arguments
    (RecurrentPPO).
    ValueError naming the key for a key that PPO does not take, or a value it cannot use."""
    if cls is None:
        from stable_baselines3 import PPO

        cls = PPO
    ppo_kwargs = constructor_arguments(cls, hp)
    ppo_kwargs["n_steps"] = integer_hyperparam(ppo_kwargs, "n_steps", 2048)
    if ppo_kwargs["n_steps"] * n_envs < 2:
        raise ValueError(f"n_steps x n_envs must be >= 2 (a rollout of 2 steps or more), got "
                         f"{ppo_kwargs['n_steps']} x {n_envs}")
    for key in ("batch_size", "n_epochs"):
        if key in ppo_kwargs:
            ppo_kwargs[key] = integer_hyperparam(ppo_kwargs, key, 0)
    # The rollout buffer holds n_steps * n_envs samples; keep batch_size a divisor when --n-envs shrinks it.
    if "batch_size" in ppo_kwargs:
        ppo_kwargs["batch_size"] = min(ppo_kwargs["batch_size"], ppo_kwargs["n_steps"] * n_envs)
    return (ppo_kwargs, *normalize_arguments(hp))


def yaml_classes(value: Any, key: str, base: type) -> list[tuple[type, dict[str, Any]]]:
    """An rl-zoo3 list of classes (``vec_env_wrapper``, ``callback``): a class name, or a list of class names
    and one-key mappings from a class name to its keyword arguments, e.g.
    ``[{quadcone_gym.sb3.ActionRatePenalty: {weight: 0.5}}]``; each must name a subclass of ``base``."""
    if value is None:
        return []
    out = []
    for item in value if isinstance(value, list) else [value]:
        if isinstance(item, dict):
            if len(item) != 1:
                raise ValueError(f"{key}: expected one class name per entry, got {item!r}")
            name, kwargs = next(iter(item.items()))
        else:
            name, kwargs = item, {}
        module, _, attr = str(name).rpartition(".")
        try:
            cls = getattr(importlib.import_module(module), attr) if module else None
        except ImportError as exc:
            raise ValueError(f"{key}: cannot import {name!r} ({exc})") from exc
        if not (isinstance(cls, type) and issubclass(cls, base)):
            raise ValueError(f"{key}: {name!r} is not a stable-baselines3 {base.__name__} class")
        out.append((cls, dict(kwargs or {})))
    return out


def policy_class(value: Any) -> Any:
    """The ``policy`` of a hyperparameter file: one of stable-baselines3's names (``MlpPolicy``), kept as the
    string PPO takes, or the dotted name of an ActorCriticPolicy class (e.g.
    ``quadcone_gym.asymmetric.AsymmetricActorCriticPolicy``), imported."""
    from stable_baselines3.common.policies import ActorCriticPolicy

    if value is None:
        return "MlpPolicy"
    if isinstance(value, str) and "." not in value:
        return value
    if not isinstance(value, str):
        raise ValueError(f"policy: expected one class name, got {value!r}")
    ((cls, _),) = yaml_classes(value, "policy", ActorCriticPolicy)
    return cls


def vec_env_wrappers(value: Any) -> list[tuple[type, dict[str, Any]]]:
    """rl-zoo3's ``vec_env_wrapper`` (`yaml_classes`): VecEnvWrapper classes and their keyword arguments."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    return yaml_classes(value, "vec_env_wrapper", VecEnvWrapper)


def yaml_callbacks(value: Any) -> list[Any]:
    """rl-zoo3's ``callback`` (`yaml_classes`): the callbacks it names, built with their keyword arguments
    (e.g. `quadcone_gym.sb3.Curriculum`)."""
    from stable_baselines3.common.callbacks import BaseCallback

    return [cls(**kwargs) for cls, kwargs in yaml_classes(value, "callback", BaseCallback)]
