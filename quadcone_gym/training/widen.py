"""A trained hover policy as the start of a task past hover (``python -m quadcone_gym.training.widen``).

The policy's networks and normalisation statistics are carried over to the task's wider observation (e.g.
``QuadConeTrack-v1``'s reference velocity and preview): every weight that reads an entry the hover observation
has keeps its value, every weight that reads a new entry is zero. The widened policy therefore flies the task
as the hover policy flies it on the task's shared columns (`quadcone_gym.evaluation.ColumnsPolicy`), and
``train.py --init-model <out>/model.zip`` trains on from there. The statistics of the new entries are measured
on the task's own episodes (they do not depend on the vehicle's motion: the reference is the controller's
own), those of the shared ones are the hover policy's.

    python -m quadcone_gym.training.widen models/robust/model.zip runs/track_init --env-id QuadConeTrack-v1

The hover env itself can be the target, with more observation keywords (``--env-kwargs observe_loop=true``:
the episode's delays and motor time constants). Those entries are the episode's draws, so
``--sample-env-kwargs`` gives the episodes their statistics are measured on the training's ranges (without
them, v1's episodes have no delay and the entries no spread).

With ``--critic-for HYPERPARAMS`` the policy keeps its observation and gains a privileged critic instead
(`widen_critic`): the model becomes one of `quadcone_gym.asymmetric.AsymmetricActorCriticPolicy` for the training
that file describes, its actor the policy's, its critic the policy's value network with zero weights on the
entries `quadcone_gym.asymmetric.PrivilegedObservation` appends (the true state, the episode's draws, the time),
so that fine-tuning starts from the policy's own value estimate (``land_privileged.yml``: ``land.yml`` with
``quadcone_gym.asymmetric.PrivilegedObservation`` among its wrappers and ``policy:
quadcone_gym.asymmetric.AsymmetricActorCriticPolicy``):

    python -m quadcone_gym.training.widen runs/land_init/model.zip runs/land_pinit --critic-for land_privileged.yml
    python train/train.py --hyperparams land_privileged.yml --init-model runs/land_pinit/model.zip --out runs/land_p
"""

from __future__ import annotations

import argparse
import json
import shlex
from pathlib import Path
from typing import Any

import numpy as np

from quadcone_gym import artifacts
from quadcone_gym._cli import env_kwargs_error, file_error, parse_env_kwargs
from quadcone_gym.envs import ENV_PRESETS, OBSERVATION_KEYWORDS, shared_columns

__all__ = ["carry_weights", "widen", "widen_critic"]

#: Episodes and steps sampled for the statistics of the new entries.
SAMPLE_ENVS, SAMPLE_STEPS = 16, 1000


def new_entry_statistics(env_id: str, kwargs: dict[str, Any], columns: list[int], seed: int = 0,
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Mean and variance of the observation entries outside ``columns``, over `SAMPLE_ENVS` whole episodes
    of ``env_id`` (the zero action; no termination, so that every instant of the episode counts)."""
    from quadcone_gym.sb3 import QuadConeSB3VecEnv

    env = QuadConeSB3VecEnv(SAMPLE_ENVS, env_id=env_id, **{**kwargs, "terminate_distance": 100.0})
    env.seed(seed)
    rows = [np.asarray(env.reset())]
    for _ in range(SAMPLE_STEPS - 1):
        obs, *_ = env.step(np.zeros((SAMPLE_ENVS, 8), dtype=np.float32))
        rows.append(np.asarray(obs))
    data = np.concatenate(rows)
    new = np.setdiff1d(np.arange(data.shape[1]), columns)
    return data[:, new].mean(axis=0), data[:, new].var(axis=0)


def widen(model_path: Path, out_dir: Path, env_id: str, observation: dict[str, Any] | None = None,
          sample: dict[str, Any] | None = None) -> Path:
    """Writes ``out_dir/model.zip`` and its statistics: the policy ``model_path`` (trained on a hover env) for
    ``env_id``, whose observation is shaped by the hover policy's observation keywords with ``observation`` (e.g.
    ``{"reference_preview": [0.5]}``; `OBSERVATION_KEYWORDS` only) over them. The new entries' statistics are
    measured on episodes of that env with the keywords ``sample`` too (e.g. the training's delay ranges, for
    ``observe_loop``'s entries, which are the episode's draws). Returns the model's path."""
    from stable_baselines3 import PPO

    from quadcone_gym.sb3 import QuadConeSB3VecEnv

    for key in observation or {}:
        if key not in OBSERVATION_KEYWORDS:
            raise ValueError(f"observation: {key!r} is not an observation keyword (allowed: "
                             f"{', '.join(OBSERVATION_KEYWORDS)})")
    own_id, recorded = artifacts.trained_env(model_path)
    own_observation = {k: recorded[k] for k in OBSERVATION_KEYWORDS if k in recorded}
    own_kwargs = {**ENV_PRESETS[own_id], **own_observation}
    task_observation = {**own_observation, **(observation or {})}
    task_kwargs = {**ENV_PRESETS[env_id], **task_observation}
    loaded = artifacts.load(model_path, QuadConeSB3VecEnv(1, env_id=own_id, **own_observation), normalization=True)
    columns = shared_columns(task_kwargs, own_kwargs)
    task_env = QuadConeSB3VecEnv(1, env_id=env_id, **task_observation)
    n = int(np.prod(task_env.observation_space.shape or (0,)))
    new = np.setdiff1d(np.arange(n), columns)

    old_vn = loaded.vecnormalize
    mean, var = np.zeros(n), np.ones(n)
    mean[columns], var[columns] = old_vn.obs_rms.mean, old_vn.obs_rms.var
    mean[new], var[new] = new_entry_statistics(env_id, {**(sample or {}), **task_observation}, columns)
    vn = artifacts.statistics_like(old_vn, task_env, mean, var)

    old = loaded.model
    model = PPO(type(old.policy), vn, policy_kwargs=old.policy_kwargs, gamma=old.gamma, seed=0, device="cpu")
    carry_weights(old, model, columns, f"{model_path} in the policy for {env_id}")
    command = f"python -m quadcone_gym.training.widen {model_path} {out_dir} --env-id {env_id}" + "".join(
        f" --env-kwargs {shlex.quote(f'{k}={json.dumps(v)}')}" for k, v in (observation or {}).items()) + "".join(
        f" --sample-env-kwargs {shlex.quote(f'{k}={json.dumps(v)}')}" for k, v in (sample or {}).items())
    return _save(model, vn, out_dir, model_path, command, {"env_id": env_id, "env_kwargs": task_observation,
                                                           "shared_columns": columns})


def carry_weights(old: Any, model: Any, columns: list[int], what: str) -> None:
    """Loads ``old``'s policy weights into ``model``'s: a parameter of the same shape as it is; a first layer
    that reads more entries with ``old``'s columns at ``columns`` and zeros elsewhere."""
    import torch

    state = old.policy.state_dict()
    widened = {}
    for key, value in model.policy.state_dict().items():
        source = state[key]
        if source.shape == value.shape:
            widened[key] = source.clone()
        elif source.ndim == 2 and source.shape[0] == value.shape[0] and source.shape[1] == len(columns):
            # A first layer: the old observation's columns at their places in the new one, zeros elsewhere.
            w = torch.zeros_like(value)
            w[:, torch.as_tensor(columns)] = source
            widened[key] = w
        else:
            raise ValueError(f"parameter {key} of shape {tuple(source.shape)} does not fit {tuple(value.shape)} "
                             f"({what})")
    model.policy.load_state_dict(widened)


def _save(model: Any, vn: Any, out_dir: Path, model_path: Path, command: str, entries: dict[str, Any]) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    path, _ = artifacts.save(model, out_dir / "model.zip", vn)
    # The source policy's training is part of the widened one's: its commands, steps and time carry over.
    source = artifacts.read_record(model_path.parent / "training.json") \
        if (model_path.parent / "training.json").is_file() else {}
    artifacts.atomic_write_json(out_dir / "training.json", {
        "status": "widened", **entries, "widened_from": str(model_path), "segments": [], "command": command,
        "commands": [*source.get("commands", [source["command"]] if "command" in source else []), command],
        "total_timesteps": int(source.get("total_timesteps", source.get("timesteps", 0))),
        "total_wall_time_s": float(source.get("total_wall_time_s", source.get("wall_time_s", 0.0)))})
    return path


def widen_critic(model_path: Path, out_dir: Path, hyperparams: Path) -> Path:
    """Writes ``out_dir/model.zip`` and its statistics: the policy ``model_path`` (an ``MlpPolicy`` PPO model)
    as a model of ``quadcone_gym.asymmetric.AsymmetricActorCriticPolicy`` for the training that ``hyperparams``
    (an rl-zoo3-style file whose ``policy`` is that class and whose ``vec_env_wrapper`` has
    ``PrivilegedObservation``) describes. The actor is the policy's own; the critic is its value network with its
    first layer widened by zeros for the privileged entries, so it starts as the policy's critic and learns to
    read them. The statistics of the privileged entries are measured on `SAMPLE_ENVS` envs of that training
    flown by the policy for `SAMPLE_STEPS` steps (the entries are the true state and the episode's draws, which
    depend on how the vehicle flies); those of the actor's entries are the policy's."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.policies import ActorCriticPolicy

    from quadcone_gym.asymmetric import AsymmetricActorCriticPolicy
    from quadcone_gym.training.hyperparams import load_entry, policy_class, vec_env_wrappers
    from quadcone_gym.training.ppo import make_vec_env

    env_id, hp = load_entry(hyperparams)
    policy = policy_class(hp.get("policy"))
    if not (isinstance(policy, type) and issubclass(policy, AsymmetricActorCriticPolicy)):
        raise ValueError(f"{hyperparams}: policy is {hp.get('policy')!r}; a widened critic is for "
                         "policy: quadcone_gym.asymmetric.AsymmetricActorCriticPolicy")
    venv: Any = make_vec_env(env_id, hp["env_kwargs"], SAMPLE_ENVS, 0, vec_env_wrappers(hp.get("vec_env_wrapper")))
    actor_dim = getattr(venv, "actor_dim", None)
    if actor_dim is None:
        raise ValueError(f"{hyperparams}: vec_env_wrapper has no quadcone_gym.asymmetric.PrivilegedObservation, "
                         "which gives the critic its entries")
    loaded = artifacts.load(model_path, venv.unwrapped, normalization=True)
    old, old_vn = loaded.model, loaded.vecnormalize
    if type(old.policy) is not ActorCriticPolicy:
        raise ValueError(f"{model_path}: its policy is {type(old.policy).__name__}; a widened critic starts from "
                         "an MlpPolicy (ActorCriticPolicy) model")

    # The privileged entries' statistics, over the episodes the policy flies.
    rows = [np.asarray(venv.reset())]
    for _ in range(SAMPLE_STEPS - 1):
        action, _ = old.predict(old_vn.normalize_obs(rows[-1][:, :actor_dim]), deterministic=True)
        obs, *_ = venv.step(action)
        rows.append(np.asarray(obs))
    data = np.concatenate(rows).astype(np.float64)
    mean, var = data.mean(axis=0), data.var(axis=0)
    mean[:actor_dim], var[:actor_dim] = old_vn.obs_rms.mean, old_vn.obs_rms.var
    vn = artifacts.statistics_like(old_vn, venv, mean, var)

    model = PPO(policy, vn, policy_kwargs={**old.policy_kwargs, "actor_dim": actor_dim}, gamma=old.gamma, seed=0,
                device="cpu")
    carry_weights(old, model, list(range(actor_dim)), f"{model_path} in the asymmetric policy of {hyperparams}")
    command = f"python -m quadcone_gym.training.widen {model_path} {out_dir} --critic-for {hyperparams}"
    return _save(model, vn, out_dir, model_path, command, {"env_id": env_id, "env_kwargs": hp["env_kwargs"],
                                                           "actor_dim": actor_dim})


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("model", type=Path, help="a policy trained on a hover env (its training.json beside it)")
    p.add_argument("out", type=Path, help="folder for model.zip, vecnormalize.pkl and training.json")
    p.add_argument("--env-id", choices=list(ENV_PRESETS),
                   help="the task past hover, or the hover env itself with more observation keywords "
                        "(--env-kwargs, e.g. observe_loop=true)")
    p.add_argument("--critic-for", type=Path, default=None, metavar="HYPERPARAMS",
                   help="instead: widen the policy's critic to the privileged entries of the training this "
                        "hyperparameter file describes (its policy quadcone_gym.asymmetric.AsymmetricActorCritic"
                        "Policy, its vec_env_wrapper with PrivilegedObservation)")
    p.add_argument("--env-kwargs", nargs="+", default=[], metavar="KEY=VALUE",
                   help=f"observation keywords of the task over the hover policy's ({', '.join(OBSERVATION_KEYWORDS)}; "
                        "values are YAML), e.g. 'reference_preview=[0.5]'")
    p.add_argument("--sample-env-kwargs", nargs="+", default=[], metavar="KEY=VALUE",
                   help="more env keywords of the episodes the new entries' statistics are measured on (values are "
                        "YAML), e.g. the training's 'action_delay_range=[0, 0.02]' for observe_loop's entries")
    args = p.parse_args(argv)
    if not args.model.is_file():
        file_error(p, f"model: no such policy file {args.model}")
    if args.critic_for is not None:
        if args.env_id is not None or args.env_kwargs or args.sample_env_kwargs:
            p.error("--critic-for takes the env from its hyperparameter file: give neither --env-id nor --env-kwargs "
                    "nor --sample-env-kwargs")
        if not args.critic_for.is_file():
            file_error(p, f"--critic-for: no such hyperparameter file {args.critic_for}")
        try:
            path = widen_critic(args.model, args.out, args.critic_for)
        except (TypeError, ValueError) as exc:
            p.error(f"--critic-for {args.critic_for}: {exc}")
        print(f"wrote {path} with a critic for {args.critic_for}")
        return 0
    if args.env_id is None:
        p.error("--env-id is required (or --critic-for)")
    try:
        observation = parse_env_kwargs(args.env_kwargs)
        path = widen(args.model, args.out, args.env_id, observation, parse_env_kwargs(args.sample_env_kwargs))
    except (TypeError, ValueError) as exc:
        env_kwargs_error(p, exc)
    print(f"wrote {path} for {args.env_id}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
