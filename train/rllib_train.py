"""Train PPO with Ray RLlib (new API stack: EnvRunners, RLModule, Learner) on ``QuadCone-v0`` or ``QuadCone-v1``,
on a local Ray or on an existing Ray cluster, and evaluate the result by the project's protocol (EVALUATION.md).

Each EnvRunner steps one native vector env of the package (``gym.make_vec(env_id, num_envs=N,
vectorization_mode="vector_entry_point")``, `quadcone_gym.QuadConeVectorEnv`): the N sub-envs of a runner
advance in one Rust call per batch, not as N Python envs. RLlib builds it itself from
``config.env_runners(gym_env_vectorize_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT, num_envs_per_env_runner=N)``
through the env creator registered here (`make_native_vector_env`), with Gymnasium's ``NEXT_STEP``
autoreset, the mode RLlib's ``SingleAgentEnvRunner`` expects: the step after an episode ends returns the
sub-env's first observation of its next episode, its action ignored, and RLlib starts a new episode there.
The creator also gives every sub-env of every runner its own training reset seed (`TrainingSeeds`), never
one of the evaluation seeds 1000-1099.

The RLModule is RLlib's default PPO module (separate MLPs for the policy and the value function, a diagonal
Gaussian policy). No observation filter or other connector changes the observations, so the module sees the
env's raw observations in training and in evaluation alike; actions are clipped into [-1, 1] (not rescaled).
Hyperparameters come from ``train/rllib.yml`` (``--hyperparams``): its ``training`` section is
passed to ``PPOConfig.training()``, its ``model`` section to ``DefaultModelConfig`` except ``log_std_init``,
the initial value of the free log-std (`set_initial_log_std`); ``--hp KEY=VALUE`` (``--hp model.KEY=VALUE``)
overrides one entry, the value read as YAML.

Written to ``--out`` (default ``runs/rllib``), each directory replaced as a whole once complete:

- ``checkpoint/``: the algorithm after the last iteration (``Algorithm.save_to_path``); its policy is the
  RLModule under ``checkpoint/learner_group/learner/rl_module/default_policy``;
- ``checkpoints/iter_<NNNNNN>/``: every ``--checkpoint-every`` iterations;
- ``training.json``: command, env id and keyword arguments, hyperparameters, the Ray version, what each env
  runner steps (env class, wrappers, sub-envs, autoreset mode), per iteration the env steps, mean episode
  return and losses, the totals (env steps, wall time, env steps per second of training) and ``status``
  (``running``, ``finished``, ``interrupted``: Ctrl-C saves ``checkpoint/`` and exits with 130, or
  ``failed``);
- ``evaluation.json``: after training, the protocol's evaluation of ``checkpoint/`` on ``--eval-episodes``
  episodes (seeds 1000, 1001, ...; ``--eval-episodes 0`` skips it).

Evaluation (`RLlibPolicy`, `evaluate_checkpoint`): the RLModule restored from a checkpoint gives the
deterministic action, the mean of its Gaussian (``to_deterministic()`` of its inference action distribution)
clipped to [-1, 1], as RLlib's own EnvRunner does with ``explore=False``; the episodes are flown by
``train/evaluate.py``'s ``evaluate_batched`` (success: survived to the time limit, distance to the target at
most 0.5 m at reset and after every step). ``--evaluate DIR`` only evaluates the checkpoint in DIR (an
algorithm checkpoint, a run's ``--out``, or an RLModule directory) on the env it was trained on (``--env``,
``--mode``, ``--env-kwargs`` to choose another) and prints a table and the JSON summary.

Examples::

    python train/rllib_train.py --mode rotor_loss --iterations 60 --out runs/rllib_rotor_loss
    python train/rllib_train.py --env QuadCone-v1 --iterations 100 --num-env-runners 4 --envs-per-runner 32
    python train/rllib_train.py --env QuadCone-v1 --env-kwargs 'failed_rotors=[1,3]' gust_max=0.25 --hp lr=1e-4
    python train/rllib_train.py --evaluate runs/rllib_rotor_loss --eval-episodes 100

On a cluster (every node with this package and ``quadcone-gym[rllib]`` installed, the same versions)::

    ray start --head --port=6379                 # on the head node
    ray start --address=HEAD:6379                # on every worker node
    python train/rllib_train.py --address auto --num-env-runners 16 --envs-per-runner 64 --iterations 200

``--address`` is passed to ``ray.init(address=...)``: ``auto`` joins the cluster this node belongs to (run the
script on a node of the cluster), ``ray://HEAD:10001`` connects through Ray Client from a machine outside it
(needs ``pip install 'ray[client]'`` there). Without it a local Ray is started with this machine's CPUs.
Each env runner takes one CPU; the Learner runs in this process (``--num-learners 0``) or in that many
Learner actors. Checkpoints and records are written on the machine running this script.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import shutil
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from gymnasium.vector import AutoresetMode, VectorEnv, VectorWrapper
from numpy.typing import NDArray

import quadcone_gym
from quadcone_gym import _cli as cli
from quadcone_gym import _core, artifacts

import evaluate  # train/evaluate.py: numpy, gymnasium and quadcone_gym only (no stable-baselines3)

HERE = Path(__file__).resolve().parent

ENV_IDS = ("QuadCone-v0", "QuadCone-v1")
MODES = tuple(_core.MODES)
#: --mode when not given: rotor_loss on v0 (whose own default is healthy); v1 keeps its preset's (fault_injection).
DEFAULT_MODES = {"QuadCone-v0": "rotor_loss"}
DEFAULT_HYPERPARAMS = HERE / "rllib.yml"  # not under hyperparams/: those are rl-zoo3 files
#: The name under which `make_native_vector_env` is registered with Ray Tune's env registry.
RLLIB_ENV = "quadcone_gym_native_vector"
#: Training reset seeds: sub-env i of the runner that RLlib resets with seed s gets TRAIN_SEED_BASE + s * N + i
#: (N sub-envs per runner). RLlib's seed of runner w is --seed + w, so runners never share a seed, and every
#: training seed lies above the evaluation seeds 1000-1099.
TRAIN_SEED_BASE = 2**20
#: Keyword arguments that this script sets itself (RLlib needs NEXT_STEP autoreset).
RESERVED_ENV_KWARGS = ("num_envs", "vectorization_mode", "autoreset_mode", "vector_kwargs", "wrappers")
#: The RLModule of a PPO algorithm checkpoint, relative to it.
MODULE_SUBDIR = Path("learner_group") / "learner" / "rl_module" / "default_policy"
HYPERPARAM_SECTIONS = ("env_runners", "training", "model")
#: The ``trainer`` field of the ``training.json`` that this script writes.
RECORD_TRAINER = "train/rllib_train.py"
ENV_RUNNER_KEYS = ("num_env_runners", "envs_per_runner")
#: Gymnasium warns on every make("QuadCone-v0") that a v1 exists; v0 is frozen, not deprecated.
V0_WARNING = ".*QuadCone-v0 is out of date"
warnings.filterwarnings("ignore", message=V0_WARNING, category=DeprecationWarning)


class UsageError(Exception):
    """A user error (bad file, bad setting) reported as one line with exit status 2."""


# --------------------------------------------------------------------------------------------------------------
# Settings


def parse_env_kwargs(items: list[str], option: str = "--env-kwargs") -> dict[str, Any]:
    """``key=value ...`` of ``option`` as a dict, each value read as YAML (`cli.parse_env_kwargs`)."""
    try:
        return cli.parse_env_kwargs(items)
    except ValueError as exc:
        raise UsageError(f"{option}: {exc}") from exc
    except yaml.YAMLError as exc:
        raise UsageError(f"{option}: a value is not valid YAML: {str(exc).splitlines()[0]}") from exc


def load_hyperparams(path: Path) -> dict[str, dict[str, Any]]:
    """The sections ``env_runners``, ``training`` and ``model`` of the hyperparameter file (missing ones
    empty)."""
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except OSError as exc:
        raise UsageError(f"--hyperparams {path}: cannot read it: {exc.strerror}") from exc
    except yaml.YAMLError as exc:
        raise UsageError(f"--hyperparams {path}: not valid YAML: {str(exc).splitlines()[0]}") from exc
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise UsageError(f"--hyperparams {path}: expected a mapping with sections "
                         f"{', '.join(HYPERPARAM_SECTIONS)}")
    unknown = sorted(set(map(str, data)) - set(HYPERPARAM_SECTIONS))
    if unknown:
        raise UsageError(f"--hyperparams {path}: unknown section(s) {', '.join(unknown)} "
                         f"(allowed: {', '.join(HYPERPARAM_SECTIONS)})")
    hp: dict[str, dict[str, Any]] = {}
    for section in HYPERPARAM_SECTIONS:
        value = data.get(section) or {}
        if not isinstance(value, dict):
            raise UsageError(f"--hyperparams {path}: section {section!r} must be a mapping")
        hp[section] = dict(value)
    unknown = sorted(set(hp["env_runners"]) - set(ENV_RUNNER_KEYS))
    if unknown:
        raise UsageError(f"--hyperparams {path}: unknown env_runners key(s) {', '.join(unknown)} "
                         f"(allowed: {', '.join(ENV_RUNNER_KEYS)})")
    return hp


def apply_overrides(hp: dict[str, dict[str, Any]], items: list[str]) -> None:
    """``--hp KEY=VALUE`` (a ``training`` entry) or ``--hp model.KEY=VALUE``, the value read as YAML."""
    for key, value in parse_env_kwargs(items, "--hp").items():
        section, dot, name = key.rpartition(".")
        if not dot:
            section, name = "training", key
        if section not in ("training", "model") or not name:
            raise UsageError(f"--hp {key}: expected KEY (a training setting) or model.KEY")
        hp[section][name] = value


def check_env_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> None:
    """Builds one native vector env with ``env_kwargs``, so that a bad keyword is a usage error before Ray
    starts."""
    reserved = sorted(set(env_kwargs) & set(RESERVED_ENV_KWARGS))
    if reserved:
        raise UsageError(f"--env-kwargs: {', '.join(reserved)} cannot be set (use --envs-per-runner; "
                         f"the env runners need autoreset_mode NextStep)")
    try:
        env = gym.make_vec(env_id, num_envs=1, vectorization_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT, **env_kwargs)
    except (TypeError, ValueError, KeyError) as exc:
        raise UsageError(f"--env-kwargs for {env_id}: {exc}") from exc
    env.close()


# --------------------------------------------------------------------------------------------------------------
# The env runners' env


class TrainingSeeds(VectorWrapper):
    """Maps RLlib's reset seed of an env runner onto distinct training seeds for its sub-envs:
    ``reset(seed=s)`` resets sub-env i with ``TRAIN_SEED_BASE + s * num_envs + i``. RLlib resets every
    runner's vector env with one int (``--seed`` + runner index), which Gymnasium would spread as
    ``s + i``, so that runner w's sub-env i + 1 and runner w + 1's sub-env i would fly the same starts."""

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            n = self.num_envs
            seed = [TRAIN_SEED_BASE + int(seed) * n + i for i in range(n)]
        return self.env.reset(seed=seed, options=options)


def make_native_vector_env(config: dict[str, Any]) -> VectorEnv:
    """The env creator registered as `RLLIB_ENV`. RLlib's ``SingleAgentEnvRunner`` registers it as the
    ``vector_entry_point`` of its env and, in ``VECTOR_ENTRY_POINT`` mode, calls it with the env config plus
    ``num_envs``: the package's native vector env of ``config["env_id"]`` with ``config["env_kwargs"]``,
    NEXT_STEP autoreset, wrapped in `TrainingSeeds`."""
    import warnings

    import quadcone_gym  # noqa: F401  (registers the env ids in this worker process)

    warnings.filterwarnings("ignore", message=V0_WARNING, category=DeprecationWarning)
    if "num_envs" not in config:
        raise ValueError(f"{RLLIB_ENV} is a vector env: use gym_env_vectorize_mode=VECTOR_ENTRY_POINT")
    env = gym.make_vec(str(config["env_id"]), num_envs=int(config["num_envs"]),
                       vectorization_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT,
                       autoreset_mode=AutoresetMode.NEXT_STEP, **dict(config.get("env_kwargs") or {}))
    return TrainingSeeds(env)


def register_env() -> None:
    """Registers `make_native_vector_env` with Ray Tune's registry (stored by Ray, so every node's env runners
    find it). This module is pickled by value, so that the workers need not import it from a path."""
    import ray.cloudpickle
    from ray.tune.registry import register_env as tune_register_env

    if __name__ != "__main__":
        ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    tune_register_env(RLLIB_ENV, make_native_vector_env)


def build_config(env_id: str, env_kwargs: dict[str, Any], hp: dict[str, dict[str, Any]], *,
                 num_env_runners: int, envs_per_runner: int, seed: int, num_learners: int = 0) -> Any:
    """The ``PPOConfig`` of a run (new API stack; PyTorch)."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    model_settings = {k: v for k, v in hp["model"].items() if k != "log_std_init"}
    if "log_std_init" in hp["model"] and not model_settings.get("free_log_std"):
        raise UsageError("--hp/--hyperparams: model.log_std_init needs model.free_log_std: true")
    try:
        model = DefaultModelConfig(**model_settings)
    except TypeError as exc:
        raise UsageError(f"--hp/--hyperparams model settings: {exc}") from exc
    config = (
        PPOConfig()
        .framework("torch")
        # The action space is [-1, 1]: actions are clipped into it, not rescaled ("unsquashed"), so that the env
        # gets bitwise the clipped action that `RLlibPolicy` computes.
        .environment(RLLIB_ENV, env_config={"env_id": env_id, "env_kwargs": dict(env_kwargs)}, is_atari=False,
                     normalize_actions=False, clip_actions=True)
        .env_runners(
            num_env_runners=num_env_runners,
            num_envs_per_env_runner=envs_per_runner,
            gym_env_vectorize_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT,
            rollout_fragment_length="auto",
            batch_mode="truncate_episodes",
        )
        .learners(num_learners=num_learners)
        .rl_module(model_config=model)
        .debugging(seed=seed)
    )
    try:
        config.training(**hp["training"])
    except TypeError as exc:
        raise UsageError(f"--hp/--hyperparams training settings: {exc}") from exc
    return config


# --------------------------------------------------------------------------------------------------------------
# Checkpoints and evaluation


def atomic_save(algo: Any, path: Path) -> Path:
    """``algo.save_to_path`` into a fresh sibling directory, then renamed over ``path``: a kill mid-save leaves
    the previous checkpoint."""
    path = path.resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    old = path.with_name(f".{path.name}.old{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    algo.save_to_path(str(tmp))
    if path.exists():
        path.rename(old)
    tmp.rename(path)
    shutil.rmtree(old, ignore_errors=True)
    return path


def module_path(checkpoint: Path) -> Path:
    """The RLModule directory of ``checkpoint``: a run's ``--out`` (its ``checkpoint/``), an algorithm
    checkpoint, or an RLModule directory itself."""
    checkpoint = Path(checkpoint)
    for candidate in (checkpoint / "checkpoint" / MODULE_SUBDIR, checkpoint / MODULE_SUBDIR,
                      checkpoint / MODULE_SUBDIR.name, checkpoint):
        if (candidate / "module_state.pkl").is_file() and not (candidate / MODULE_SUBDIR.name).is_dir():
            return candidate
    if not checkpoint.exists():
        raise UsageError(f"checkpoint {checkpoint} does not exist")
    raise UsageError(f"{checkpoint} is not an RLlib PPO checkpoint (no {MODULE_SUBDIR} in it, nor in "
                     f"{checkpoint / 'checkpoint'})")


class RLlibPolicy:
    """A PPO RLModule restored from a checkpoint as a deterministic obs -> action function for
    ``train/evaluate.py``: the mean of its Gaussian action distribution, clipped to the action space
    [-1, 1], bitwise what RLlib's EnvRunner sends to the env with ``explore=False`` (its
    ``NormalizeAndClipActions`` clips, as `build_config` sets ``clip_actions`` without ``normalize_actions``).
    The module sees the raw observations, as in training (no observation connector)."""

    def __init__(self, checkpoint: str | Path) -> None:
        import torch
        from ray.rllib.core.rl_module.rl_module import RLModule

        self.path = module_path(Path(checkpoint))
        try:
            self.module = RLModule.from_checkpoint(str(self.path))
        except Exception as exc:  # a corrupt or foreign directory: one line naming it
            raise UsageError(f"cannot restore the RLModule in {self.path}: {type(exc).__name__}: {exc}") from exc
        self.module.eval()
        self.dist_cls = self.module.get_inference_action_dist_cls()
        space = self.module.action_space
        self.low = np.asarray(space.low, dtype=np.float32)
        self.high = np.asarray(space.high, dtype=np.float32)
        self.observation_shape = tuple(self.module.observation_space.shape)
        self._torch = torch

    def actions(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        """Deterministic actions for a batch of observations, shape (K, n_obs) -> (K, 8)."""
        from ray.rllib.core.columns import Columns

        torch = self._torch
        with torch.no_grad():
            out = self.module.forward_inference({Columns.OBS: torch.as_tensor(np.asarray(obs, dtype=np.float32))})
            dist = self.dist_cls.from_logits(out[Columns.ACTION_DIST_INPUTS]).to_deterministic()
            action = dist.sample().cpu().numpy()
        return np.clip(action, self.low, self.high).astype(np.float32)

    def __call__(self, obs: NDArray[np.float32], env: Any) -> NDArray[np.float32]:
        return self.actions(obs[None, :])[0]

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        return self.actions(obs)


def evaluate_checkpoint(checkpoint: str | Path, env_id: str, env_kwargs: dict[str, Any], episodes: int,
                        first_seed: int = evaluate.FIRST_SEED) -> dict[str, Any]:
    """The protocol's evaluation (seeds ``first_seed``, ``first_seed + 1``, ...) of the RLModule in
    ``checkpoint`` on ``env_id`` with ``env_kwargs``: its summary and per-episode records."""
    policy = RLlibPolicy(checkpoint)
    env = gym.make_vec(env_id, num_envs=1, vectorization_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT, **env_kwargs)
    shape = tuple(env.single_observation_space.shape)
    mode = str(env.unwrapped._core.mode)
    env.close()
    if shape != policy.observation_shape:
        raise UsageError(f"the policy in {policy.path} takes observations of shape {policy.observation_shape}, "
                         f"{env_id} with {env_kwargs} gives {shape}")
    seeds = list(range(first_seed, first_seed + episodes))
    kwargs = dict(env_kwargs)
    start = time.perf_counter()
    records, _ = evaluate.evaluate_batched(kwargs.pop("mode", None), policy, seeds, env_id=env_id, env_kwargs=kwargs)
    wall = time.perf_counter() - start
    return {
        "checkpoint": str(policy.path),
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "mode": mode,
        "seeds": [seeds[0], seeds[-1]],
        "episodes": episodes,
        "deterministic": True,
        "wall_time_s": wall,
        "summary": evaluate.summarize(records),
        "records": [vars(r) for r in records],
    }


def summary_table(result: dict[str, Any]) -> str:
    s = result["summary"]
    mode = result["mode"]
    return ("| env | mode | episodes | return (mean ± std) | success | survived | pos_rms [m] | max_tilt [deg] |\n"
            "|---|---|---|---|---|---|---|---|\n"
            f"| {result['env_id']} | {mode} | {result['episodes']} | {s['return_mean']:.1f} ± {s['return_std']:.1f} "
            f"| {100 * s['success_rate']:.0f} % | {100 * s['survived_rate']:.0f} % | {s['pos_rms_mean']:.3f} "
            f"| {s['max_tilt_mean']:.1f} |\n")


def write_json(path: Path, data: Any) -> None:
    """Writes ``data`` as JSON atomically (`quadcone_gym.artifacts.atomic_write_json`), numpy values and paths
    as plain JSON."""
    path.parent.mkdir(parents=True, exist_ok=True)
    artifacts.atomic_write_json(path, data, default=_json_default)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    return repr(value)


# --------------------------------------------------------------------------------------------------------------
# Training


def init_ray(address: str | None) -> bool:
    """Connects to the cluster at ``address`` or starts a local Ray; False when Ray was already initialised in
    this process (then it is used as it is and left running)."""
    import ray

    if ray.is_initialized():
        return False
    if address is None:
        # "local": a new Ray instance even when this machine runs a cluster (ray.init() would join it).
        ray.init(address="local", include_dashboard=False)
    else:
        try:
            ray.init(address=address)
        except (ConnectionError, ValueError, RuntimeError) as exc:
            raise UsageError(f"--address {address}: cannot connect to a Ray cluster: {exc}") from exc
    return True


def set_initial_log_std(algo: Any, value: float) -> None:
    """Sets the free log-std parameter of the policy's Gaussian (``model.free_log_std``; RLlib starts it at 0)
    to ``value`` in every Learner, then sends the weights to the env runners."""
    from ray.rllib.core import COMPONENT_LEARNER, COMPONENT_RL_MODULE, DEFAULT_MODULE_ID

    def apply(learner: Any) -> None:
        import torch

        with torch.no_grad():
            learner.module[DEFAULT_MODULE_ID].pi.log_std.fill_(float(value))

    algo.learner_group.foreach_learner(apply)
    state = algo.learner_group.get_state(components=[f"{COMPONENT_LEARNER}/{COMPONENT_RL_MODULE}"],
                                         inference_only=True)[COMPONENT_LEARNER]
    # Synchronously, before the first sample (EnvRunnerGroup.sync_weights only queues the update).
    algo.env_runner_group.foreach_env_runner(lambda runner: runner.set_state(state), local_env_runner=True)


def env_runner_envs(algo: Any, num_env_runners: int) -> list[dict[str, Any]]:
    """What each EnvRunner steps: the class of its env (unwrapped), the wrapper chain, the number of sub-envs
    and the autoreset mode."""

    def describe(runner: Any) -> dict[str, Any]:
        env = runner.env
        chain = [type(env).__name__]
        while isinstance(getattr(env, "env", None), VectorEnv):
            env = env.env
            chain.append(type(env).__name__)
        core = runner.env.unwrapped
        mode = core.metadata.get("autoreset_mode")
        return {"env": f"{type(core).__module__}.{type(core).__qualname__}", "wrappers": " > ".join(chain),
                "num_envs": int(core.num_envs), "autoreset_mode": getattr(mode, "value", str(mode))}

    runners: list[dict[str, Any]] = algo.env_runner_group.foreach_env_runner(
        describe, local_env_runner=num_env_runners == 0)
    return runners


def iteration_record(result: dict[str, Any], wall: float) -> dict[str, Any]:
    runners = result.get("env_runners", {})
    learner = result.get("learners", {}).get("default_policy", {})

    def num(value: Any) -> float | None:
        try:
            v = float(value)
        except (TypeError, ValueError):
            return None
        return v if math.isfinite(v) else None

    return {
        "iteration": int(result.get("training_iteration", 0)),
        "env_steps": int(result.get("num_env_steps_sampled_lifetime", 0) or 0),
        "episode_return_mean": num(runners.get("episode_return_mean")),
        "episode_len_mean": num(runners.get("episode_len_mean")),
        "policy_loss": num(learner.get("policy_loss")),
        "vf_loss": num(learner.get("vf_loss")),
        "entropy": num(learner.get("entropy")),
        "wall_time_s": wall,
    }


def train(args: argparse.Namespace, env_id: str, env_kwargs: dict[str, Any], hp: dict[str, dict[str, Any]],
          command: str) -> dict[str, Any]:
    """Trains ``args.iterations`` PPO iterations, saving checkpoints into ``args.out``; returns the run's
    record (also written to ``training.json``)."""
    import ray

    out: Path = args.out
    record: dict[str, Any] = {
        "trainer": RECORD_TRAINER,
        "command": command,
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "hyperparams": hp,
        "num_env_runners": args.num_env_runners,
        "envs_per_runner": args.envs_per_runner,
        "num_learners": args.num_learners,
        "seed": args.seed,
        "address": args.address,
        "ray_version": ray.__version__,
        "quadcone_gym_version": quadcone_gym.__version__,
        "cluster_cpus": ray.cluster_resources().get("CPU"),
        "status": "running",
        "iterations": [],
    }
    config = build_config(env_id, env_kwargs, hp, num_env_runners=args.num_env_runners,
                          envs_per_runner=args.envs_per_runner, seed=args.seed, num_learners=args.num_learners)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "training.json", record)
    algo = config.build_algo()
    if "log_std_init" in hp["model"]:
        set_initial_log_std(algo, hp["model"]["log_std_init"])
    record["env_runner_envs"] = env_runner_envs(algo, args.num_env_runners)
    write_json(out / "training.json", record)
    start = time.perf_counter()
    try:
        for i in range(1, args.iterations + 1):
            result = algo.train()
            rec = iteration_record(result, time.perf_counter() - start)
            record["iterations"].append(rec)
            ret = rec["episode_return_mean"]
            print(f"iteration {i}/{args.iterations}: env steps {rec['env_steps']}, "
                  f"episode return mean {'-' if ret is None else f'{ret:.1f}'}, "
                  f"{rec['env_steps'] / max(rec['wall_time_s'], 1e-9):.0f} steps/s", flush=True)
            if args.checkpoint_every and i % args.checkpoint_every == 0 and i < args.iterations:
                atomic_save(algo, out / "checkpoints" / f"iter_{i:06d}")
            write_json(out / "training.json", record)
        record["status"] = "finished"
    except KeyboardInterrupt:
        record["status"] = "interrupted"
        print(f"interrupted after {len(record['iterations'])} completed iterations: saving the algorithm as it is",
              file=sys.stderr, flush=True)
    except BaseException:
        record["status"] = "failed"
        raise
    finally:
        wall = time.perf_counter() - start
        steps = record["iterations"][-1]["env_steps"] if record["iterations"] else 0
        record.update(total_env_steps=steps, total_wall_time_s=wall,
                      env_steps_per_s=steps / wall if wall > 0 else None)
        try:
            if record["iterations"] and record["status"] != "failed":
                record["checkpoint"] = str(atomic_save(algo, out / "checkpoint"))
        except Exception as exc:
            if record["status"] == "finished":
                raise
            # Interrupted: the env runner actors may have received the signal too.
            print(f"could not save the checkpoint: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
        finally:
            write_json(out / "training.json", record)
            algo.stop()
    return record


# --------------------------------------------------------------------------------------------------------------
# Command line


def int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse type: an int >= ``minimum``, else an error that names the value and the bound."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid int value: {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        return value

    return parse


positive_int = int_at_least(1)
nonnegative_int = int_at_least(0)


def episode_count(text: str) -> int:
    value = nonnegative_int(text)
    if value > evaluate.N_EPISODES:
        raise argparse.ArgumentTypeError(f"must be at most {evaluate.N_EPISODES} (the protocol's seeds "
                                         f"{evaluate.FIRST_SEED}-{evaluate.FIRST_SEED + evaluate.N_EPISODES - 1}), "
                                         f"got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="rllib_train.py",
        description="Train PPO with Ray RLlib on QuadCone-v0/v1 (native vector env per env runner), or evaluate "
                    "a checkpoint by the project's protocol.",
    )
    p.add_argument("--env", choices=ENV_IDS, default=None, help="env id (default: QuadCone-v0; with --evaluate: "
                   "the checkpoint's)")
    p.add_argument("--mode", choices=MODES, default=None,
                   help="env mode (default: rotor_loss on QuadCone-v0, the preset's fault_injection on QuadCone-v1; "
                        "with --evaluate: the checkpoint's)")
    p.add_argument("--env-kwargs", nargs="+", default=[], metavar="KEY=VALUE",
                   help="env keyword arguments over --mode (values are YAML)")
    p.add_argument("--hyperparams", type=Path, default=DEFAULT_HYPERPARAMS,
                   help="hyperparameter YAML file (default: train/rllib.yml)")
    p.add_argument("--hp", nargs="+", default=[], metavar="KEY=VALUE",
                   help="override a training setting (KEY) or model setting (model.KEY); values are YAML")
    p.add_argument("--iterations", type=positive_int, default=60,
                   help="training iterations (default: 60, about 250k env steps with the default file)")
    p.add_argument("--num-env-runners", type=nonnegative_int, default=None,
                   help="EnvRunner actors (0: sample in this process; default: the YAML's)")
    p.add_argument("--envs-per-runner", type=positive_int, default=None,
                   help="sub-envs of each runner's native vector env (default: the YAML's)")
    p.add_argument("--num-learners", type=nonnegative_int, default=0,
                   help="Learner actors (default 0: learn in this process)")
    p.add_argument("--seed", type=nonnegative_int, default=0,
                   help=f"training seed (runner w's sub-env i starts from reset seed "
                        f"{TRAIN_SEED_BASE} + (seed + w) * N + i, never 1000-1099; default: 0)")
    p.add_argument("--address", default=None,
                   help="Ray cluster to join: 'auto', 'HOST:PORT' or 'ray://HOST:10001' (default: a local Ray)")
    p.add_argument("--out", type=Path, default=Path("runs/rllib"),
                   help="directory for checkpoints and records (default: runs/rllib)")
    p.add_argument("--checkpoint-every", type=nonnegative_int, default=10,
                   help="also keep a checkpoint every this many iterations under OUT/checkpoints (0: only the "
                        "final OUT/checkpoint; default: 10)")
    p.add_argument("--eval-episodes", type=episode_count, default=evaluate.N_EPISODES,
                   help="protocol episodes (seeds 1000, 1001, ...) to evaluate after training, or with --evaluate "
                        f"(0: none; default: {evaluate.N_EPISODES})")
    p.add_argument("--evaluate", type=Path, default=None, metavar="CHECKPOINT_DIR",
                   help="only evaluate this checkpoint (an algorithm checkpoint, a run's --out or an RLModule "
                        "directory) and print the summary")
    return p


def require_rllib() -> None:
    try:
        import ray.rllib  # noqa: F401
        import torch  # noqa: F401
    except ImportError as exc:
        raise UsageError(f"{exc.name} is not installed: pip install 'quadcone-gym[rllib]'") from exc


def check_cpus(args: argparse.Namespace) -> None:
    """Each env runner needs one CPU of the cluster: too few on a local Ray is an error (the runners would wait
    for ever); on a cluster a warning (an autoscaler may add nodes)."""
    import ray

    cpus = float(ray.cluster_resources().get("CPU", 0))
    if args.num_env_runners <= cpus:
        return
    message = f"--num-env-runners {args.num_env_runners}: the Ray cluster has {cpus:g} CPUs (one per env runner)"
    if args.address is None:
        raise UsageError(message)
    print(f"warning: {message}; the runners start when enough CPUs join", file=sys.stderr, flush=True)


def checkpoint_settings(checkpoint: Path) -> dict[str, Any]:
    """The env id and keyword arguments recorded in the ``training.json`` of the run that wrote the checkpoint
    (in the checkpoint's directory or one of the 6 above it: a run's ``--out``), or {} when there is none."""
    for directory in (checkpoint, *checkpoint.resolve().parents[:6]):
        path = directory / "training.json"
        if path.is_file():
            try:
                rec = json.loads(path.read_text())
            except (OSError, ValueError) as exc:
                raise UsageError(f"--evaluate: cannot read {path}: {exc}") from exc
            if isinstance(rec, dict) and rec.get("trainer") == RECORD_TRAINER:
                return {"env_id": rec.get("env_id"), "env_kwargs": rec.get("env_kwargs") or {}}
    return {}


def run_evaluate(args: argparse.Namespace, cli_kwargs: dict[str, Any]) -> int:
    checkpoint: Path = args.evaluate
    if not checkpoint.exists():
        raise UsageError(f"--evaluate {checkpoint}: no such checkpoint directory")
    if args.eval_episodes == 0:
        raise UsageError("--eval-episodes 0 with --evaluate: nothing to evaluate")
    require_rllib()
    try:
        module_path(checkpoint)
    except UsageError as exc:
        raise UsageError(f"--evaluate: {exc}") from exc
    recorded = checkpoint_settings(checkpoint)
    env_id = args.env or recorded.get("env_id") or ENV_IDS[0]
    env_kwargs = dict(recorded.get("env_kwargs") or {}) if env_id == recorded.get("env_id") else {}
    if args.mode is not None:
        env_kwargs["mode"] = args.mode
    env_kwargs.update(cli_kwargs)
    check_env_kwargs(env_id, env_kwargs)
    result = evaluate_checkpoint(checkpoint, env_id, env_kwargs, args.eval_episodes)
    print(summary_table(result), end="")
    print(json.dumps({k: v for k, v in result.items() if k != "records"}, default=_json_default))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    argv = sys.argv[1:] if argv is None else argv
    try:
        cli_kwargs = parse_env_kwargs(args.env_kwargs)
        if args.evaluate is not None:
            return run_evaluate(args, cli_kwargs)

        env_id = args.env or ENV_IDS[0]
        env_kwargs = dict(cli_kwargs)
        mode = args.mode or DEFAULT_MODES.get(env_id)
        if mode is not None:
            env_kwargs = {"mode": mode, **env_kwargs}
        check_env_kwargs(env_id, env_kwargs)
        hp = load_hyperparams(args.hyperparams)
        apply_overrides(hp, args.hp)
        require_rllib()
        runners = hp["env_runners"]
        if args.num_env_runners is None:
            args.num_env_runners = int(runners.get("num_env_runners", 2))
        if args.envs_per_runner is None:
            args.envs_per_runner = int(runners.get("envs_per_runner", 32))
        hp["env_runners"] = {"num_env_runners": args.num_env_runners, "envs_per_runner": args.envs_per_runner}
        # Validate the settings before Ray starts.
        config = build_config(env_id, env_kwargs, hp, num_env_runners=args.num_env_runners,
                              envs_per_runner=args.envs_per_runner, seed=args.seed, num_learners=args.num_learners)
        try:
            config.validate()
        except ValueError as exc:
            raise UsageError(f"--hp/--hyperparams: {str(exc).strip().splitlines()[0]}") from exc

        command = " ".join(shlex.quote(a) for a in ["python", "train/rllib_train.py", *argv])
        started = init_ray(args.address)
        try:
            check_cpus(args)
            register_env()
            record = train(args, env_id, env_kwargs, hp, command)
        finally:
            if started:
                import ray

                ray.shutdown()
        print(f"checkpoint: {record.get('checkpoint', '-')}; {record['total_env_steps']} env steps in "
              f"{record['total_wall_time_s']:.1f} s ({record['env_steps_per_s'] or 0:.0f} steps/s)", flush=True)
        if args.eval_episodes and "checkpoint" in record and record["status"] == "finished":
            result = evaluate_checkpoint(record["checkpoint"], env_id, env_kwargs, args.eval_episodes)
            write_json(args.out / "evaluation.json", result)
            print(summary_table(result), end="")
        return 130 if record["status"] == "interrupted" else 0
    except UsageError as exc:
        cli.file_error(parser, str(exc))


if __name__ == "__main__":
    sys.exit(main())
