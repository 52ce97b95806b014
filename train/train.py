"""Train a PPO policy (stable-baselines3) to hover ``QuadCone-v0`` or ``QuadCone-v1``.

Hyperparameters come from an rl-zoo3-style YAML file (default ``train/hyperparams/<mode>.yml``): its
top-level key is the env id (``--env`` picks one when the file has several), and its ``env_kwargs`` are
the env's keyword arguments, as rl-zoo3 reads them. ``--mode M`` sets ``mode=M`` over the YAML's, and
``--env-kwargs key=value ...`` sets any keyword over both (values are YAML: ``--env-kwargs
failed_rotors=[1,3] gust_max=0.25``). The run's env id and keyword arguments are recorded in
``training.json``. As in rl-zoo3, ``vec_env_wrapper`` names VecEnvWrapper classes for the training env (e.g.
`quadcone_gym.sb3.ActionRatePenalty`) and ``callback`` callbacks for the training (e.g. the curriculum
`quadcone_gym.sb3.Curriculum`), each a class name or ``{name: {keyword: value}}``. By default the run is
short (``--timesteps 20000``) so that the whole loop (training, periodic evaluation, checkpoints,
saving) finishes in a couple of minutes; ``--full-budget`` uses the YAML ``n_timesteps`` instead, the
budget of the committed models under ``models/``.

A policy and its observation/reward normalisation statistics (when ``normalize`` is on) are one
artifact: the statistics are named from the policy file by one rule (``quadcone_gym.artifacts``),
and every file is written atomically (a temporary file renamed into place: a kill mid-write leaves the
previous file). Written to ``--out``:

- ``model.zip`` and ``vecnormalize.pkl``: the last policy and its statistics;
- ``best_model.zip`` and ``best_vecnormalize.pkl``: the policy with the best mean return on the periodic
  evaluation, saved as soon as it is found;
- ``training.json``: the run's record, kept up to date from the start: command and arguments,
  hyperparameters, step counts, wall time, ``status`` (``running``, ``interrupted`` or ``finished``),
  the latest save; for a fine-tuned model the whole chain of commands, for a resumed run each segment.

Under ``--run-dir``: ``checkpoints/ppo_<mode>_<steps>_steps.zip`` with
``checkpoints/ppo_<mode>_vecnormalize_<steps>_steps.pkl``, taken between rollouts (after an update) once
every ``--checkpoint-freq`` steps and at the end, and the periodic evaluation's ``eval/evaluations.npz``,
also between rollouts, once every ``--eval-freq`` steps and at the end (`RolloutEvalCallback`).

PPO collects whole rollouts of ``n_steps x n_envs`` steps: the budget (``--timesteps`` or ``n_timesteps``) is
rounded up to them and trained exactly, so that the learning-rate and clip-range schedules end at the last
update; ``training.json`` records ``timesteps`` as given, ``rollout_timesteps`` and ``target_timesteps``.

A folder that holds a run is never written over: ``--out`` with a ``training.json``, a model or statistics (or
a ``--run-dir`` with checkpoints or an evaluation log) is refused with one line naming the run and its status;
``--resume`` continues it, ``--overwrite`` deletes its files and starts anew. Every bad argument or file is one
line with exit status 2 (``quadcone_gym._cli``).
TensorBoard logs go under ``--tensorboard-log``. Training and periodic-evaluation seeds must avoid
1000-1099, the reset seeds of the reported evaluation.

Interruption: SIGINT (Ctrl-C) or SIGTERM stops training at the next environment step, saves the state
after the last completed update (weights, statistics and step count; the steps collected since are
dropped) as ``model.zip`` and ``vecnormalize.pkl``, marks ``training.json`` interrupted, and exits with
128 + the signal number. A second signal stops at once, without saving. ``--resume OUT`` continues the
run whose ``--out`` is OUT from its latest save (the interrupted save, or the latest checkpoint after a
kill): weights, statistics, step counter and schedules, with the run's own settings, up to its original
budget; ``training.json`` records each segment of the chain, and the evaluation log those of the steps the
resumed run keeps.

Example::

    python train/train.py --mode rotor_loss --out runs/rotor_loss_demo
    python train/train.py --resume runs/rotor_loss_demo      # after Ctrl-C
    tensorboard --logdir runs/tensorboard
"""

from __future__ import annotations

import argparse
import copy
import importlib
import inspect
import io
import math
import os
import platform
import shlex
import signal
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecMonitor, VecNormalize

import quadcone_gym
from quadcone_gym import _core, artifacts
from quadcone_gym._cli import (
    ArgumentParser,
    env_kwargs_error,
    file_error,
    one_line,
    output_dir,
    parse_env_kwargs,
    spec_kwargs,
    yaml_error,
)
from quadcone_gym.sb3 import QuadConeSB3VecEnv

HERE = Path(__file__).resolve().parent
MODES = tuple(_core.MODES)
ENV_IDS = ("QuadCone-v0", "QuadCone-v1")
MAX_EPISODE_STEPS = _core.EPISODE_STEPS
#: Reset seeds reserved for the reported evaluation (docs/EVALUATION protocol); never used here.
RESERVED_SEEDS = range(1000, 1100)
#: Keys of the YAML file that are not PPO constructor arguments.
NON_PPO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "normalize_kwargs", "env_kwargs",
                "vec_env_wrapper", "callback")
#: PPO constructor arguments that train.py sets from its own options, not from the YAML file.
PPO_OWN_ARGUMENTS = ("self", "policy", "env", "seed", "device", "tensorboard_log", "verbose", "_init_setup_model")
#: Integer hyperparameters and their smallest allowed values (stable-baselines3 needs minibatches of 2 or more).
INTEGER_HYPERPARAMS = {"n_envs": 1, "n_timesteps": 1, "n_steps": 1, "batch_size": 2, "n_epochs": 1}
#: Options that may accompany --resume: they concern this process, not the run.
RESUME_OPTIONS = ("--resume", "--no-progress-bar", "--verbose", "--torch-threads", "--device")
#: The files of a run in its --out directory (checkpoints and the evaluation log are under --run-dir).
RUN_FILES = ("training.json", "model.zip", "vecnormalize.pkl", "best_model.zip", "best_vecnormalize.pkl")


def load_entry(path: Path, env_id: str | None = None) -> tuple[str, dict[str, Any]]:
    """The env id and its hyperparameters in an rl-zoo3-style YAML file: the entry ``env_id``, or the
    file's only entry when ``env_id`` is None."""
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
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


def env_settings(env_id: str, yaml_kwargs: dict[str, Any], mode: str | None,
                 cli_kwargs: dict[str, Any]) -> tuple[dict[str, Any], str]:
    """The env's keyword arguments (the YAML's, then ``--mode``, then ``--env-kwargs``) and the mode they
    give; checked by building one env, so that a bad keyword is reported before training starts."""
    kwargs = dict(yaml_kwargs)
    if mode is not None:
        kwargs["mode"] = mode
    kwargs.update(cli_kwargs)
    env = QuadConeSB3VecEnv(1, max_episode_steps=MAX_EPISODE_STEPS, **spec_kwargs(env_id, kwargs))
    return kwargs, str(env._core.mode)


def parse_policy_kwargs(value: Any) -> dict[str, Any]:
    """``policy_kwargs`` as a dict; a string is evaluated rl-zoo3-style with ``dict`` and ``nn`` only."""
    if value is None:
        return {}
    if isinstance(value, dict):
        return dict(value)
    if isinstance(value, str):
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


def check_seed_range(first: int, count: int, what: str) -> None:
    """Refuses seed ranges that overlap the reserved evaluation seeds 1000-1099."""
    last = first + count - 1
    if first <= RESERVED_SEEDS[-1] and last >= RESERVED_SEEDS[0]:
        raise ValueError(
            f"{what} seeds {first}..{last} overlap the reserved evaluation seeds "
            f"{RESERVED_SEEDS[0]}..{RESERVED_SEEDS[-1]}; choose another seed"
        )


def segment_seed(seed: int, n_envs: int, segment: int) -> int:
    """The first training seed of segment ``segment`` of a resumed run (0: the run's own ``--seed``):
    the next block of ``n_envs`` seeds after the previous segment's, skipping 1000-1099, so that a
    resumed run does not replay the episodes it started with."""
    first = seed
    for _ in range(segment):
        first += n_envs
        if first <= RESERVED_SEEDS[-1] and first + n_envs - 1 >= RESERVED_SEEDS[0]:
            first = RESERVED_SEEDS[-1] + 1
    return first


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


def vec_env_wrappers(value: Any) -> list[tuple[type, dict[str, Any]]]:
    """rl-zoo3's ``vec_env_wrapper`` (`yaml_classes`): VecEnvWrapper classes and their keyword arguments."""
    return yaml_classes(value, "vec_env_wrapper", VecEnvWrapper)


def yaml_callbacks(value: Any) -> list[BaseCallback]:
    """rl-zoo3's ``callback`` (`yaml_classes`): the callbacks it names, built with their keyword arguments
    (e.g. `quadcone_gym.sb3.Curriculum`)."""
    return [cls(**kwargs) for cls, kwargs in yaml_classes(value, "callback", BaseCallback)]


def make_vec_env(env_id: str, env_kwargs: dict[str, Any], n_envs: int, seed: int,
                 wrappers: list[tuple[type, dict[str, Any]]] | None = None) -> VecMonitor:
    """The native SB3 VecEnv of ``env_id`` with ``env_kwargs`` (sub-env i seeded ``seed + i``), wrapped in
    the YAML's ``vec_env_wrapper`` classes in order (e.g. `quadcone_gym.sb3.ActionRatePenalty`), inside a
    VecMonitor (whose returns then include what the wrappers add)."""
    venv: VecEnv = QuadConeSB3VecEnv(n_envs, max_episode_steps=MAX_EPISODE_STEPS, **spec_kwargs(env_id, env_kwargs))
    venv.seed(seed)
    for cls, kwargs in wrappers or []:
        venv = cls(venv, **kwargs)
    return VecMonitor(venv)


def next_due(start: int, freq: int, steps: int) -> int:
    """The first multiple of ``freq`` steps from ``start`` after ``steps``: when a periodic save or evaluation
    is next due (it happens at the first update boundary at or after it)."""
    return start + ((steps - start) // freq + 1) * freq


class RunRecord:
    """``training.json`` of a run: kept in memory and rewritten atomically whenever it changes."""

    def __init__(self, path: Path, data: dict[str, Any]) -> None:
        self.path = path
        self.data = data

    @property
    def segment(self) -> dict[str, Any]:
        segment: dict[str, Any] = self.data["segments"][-1]
        return segment

    def update(self, **fields: Any) -> None:
        self.data.update(fields)
        wall = sum(float(s.get("wall_time_s") or 0.0) for s in self.data["segments"])
        self.data["wall_time_s"] = round(wall, 1)
        self.data["total_wall_time_s"] = round(float(self.data.get("prior_wall_time_s", 0.0)) + wall, 1)
        artifacts.atomic_write_json(self.path, self.data)


class RunSaver(BaseCallback):
    """Checkpoints, the best model and the state to keep on SIGINT/SIGTERM.

    At the start of every rollout the weights (just updated), the step count and the normalisation
    statistics are one consistent state: a checkpoint is written then when one is due. The statistics and
    step count are also remembered there, so that a stop in the middle of the next rollout saves that
    state: the steps collected since are dropped, since the update they would feed has not happened.
    """

    def __init__(self, record: RunRecord, out: Path, checkpoint_dir: Path, prefix: str, start: int,
                 freq: int, started: float) -> None:
        super().__init__()
        self.record = record
        self.out = out
        self.checkpoint_dir = checkpoint_dir
        self.prefix = prefix
        self.start = start
        self.freq = freq
        self.started = started
        self.signal: int | None = None
        self.stopped = False
        self.boundary_steps: int | None = None
        self.boundary_stats: tuple[Any, Any] | None = None

    def request_stop(self, signum: int) -> None:
        self.signal = signum

    def _on_training_start(self) -> None:
        self.next_checkpoint = next_due(self.start, self.freq, self.model.num_timesteps) if self.freq else None

    def _on_rollout_start(self) -> None:
        vn = self.model.get_vec_normalize_env()
        self.boundary_steps = int(self.model.num_timesteps)
        self.boundary_stats = (copy.deepcopy(vn.obs_rms), copy.deepcopy(vn.ret_rms)) if vn is not None else None
        self.checkpoint_if_due()

    def _on_step(self) -> bool:
        if self.signal is not None:
            self.stopped = True
            return False
        return True

    def checkpoint_if_due(self) -> None:
        steps = int(self.model.num_timesteps)
        if self.next_checkpoint is None or steps < self.next_checkpoint:
            return
        self.checkpoint_dir.mkdir(parents=True, exist_ok=True)
        path, _ = artifacts.save(self.model, artifacts.checkpoint_path(self.checkpoint_dir, self.prefix, steps),
                                 self.model.get_vec_normalize_env())
        self.next_checkpoint = next_due(self.start, self.freq, steps)
        self.saved(path, steps)

    def saved(self, path: Path, steps: int, **fields: Any) -> None:
        """Records the latest save (and this segment's progress) in training.json."""
        self.record.segment.update(end_timesteps=steps, wall_time_s=round(time.time() - self.started, 1))
        self.record.update(latest_save={"model": os.path.relpath(path, self.out), "num_timesteps": steps},
                           num_timesteps_model=steps, **fields)

    def restore_boundary(self) -> None:
        """Puts the model's step count and the statistics back to the start of the interrupted rollout."""
        assert self.boundary_steps is not None
        self.model.num_timesteps = self.boundary_steps
        vn = self.model.get_vec_normalize_env()
        if vn is not None and self.boundary_stats is not None:
            vn.obs_rms, vn.ret_rms = self.boundary_stats


class SaveBestCallback(BaseCallback):
    """Called by EvalCallback on a new best mean return: saves the policy with its statistics as
    ``best_model.zip`` and ``best_vecnormalize.pkl`` and records it in training.json."""

    def __init__(self, out: Path, record: RunRecord) -> None:
        super().__init__()
        self.out = out
        self.record = record

    def _on_step(self) -> bool:
        artifacts.save(self.model, self.out / "best_model.zip", self.model.get_vec_normalize_env())
        parent = self.parent
        assert isinstance(parent, EvalCallback)
        self.record.update(best_model={"model": "best_model.zip",
                                       "mean_reward": float(parent.best_mean_reward),
                                       "num_timesteps": int(self.model.num_timesteps)})
        return True


class RolloutEvalCallback(EvalCallback):
    """stable-baselines3's periodic evaluation, run between rollouts instead of every ``eval_freq`` calls of
    ``env.step``.

    The policy changes only at an update: evaluations within a rollout would evaluate the same policy again
    (a short budget of one long rollout made dozens of them) and land off the update boundaries. Here an
    evaluation runs at the first update boundary at or after each multiple of ``freq`` steps from the run's
    ``start``, like the checkpoints, and at the end of training when one is due (`evaluate_if_due`), so the
    schedule depends only on the run's start, ``freq`` and the rollout size, and a resumed run keeps it."""

    def __init__(self, eval_env: VecEnv, *, start: int, freq: int, **kwargs: Any) -> None:
        super().__init__(eval_env, eval_freq=1, **kwargs)
        self.start = start
        self.freq = freq
        self.next_evaluation = start + freq

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        self.evaluate_if_due()

    def evaluate_if_due(self) -> None:
        """Evaluates the current policy (EvalCallback's evaluation, log and best model) if one is due."""
        steps = int(self.model.num_timesteps)
        if steps < self.next_evaluation:
            return
        self.next_evaluation = next_due(self.start, self.freq, steps)
        self.num_timesteps = steps
        if self.log_path is None:
            super()._on_step()
            return
        # EvalCallback writes its log in place (np.savez): a kill or a reader mid-write would meet a cut zip.
        # It writes a staged file here, renamed over the log in one step.
        log = Path(self.log_path + ".npz")
        self.log_path = str(log.with_name(".evaluations.partial"))
        try:
            super()._on_step()
            os.replace(self.log_path + ".npz", log)
        finally:
            self.log_path = str(log.with_suffix(""))

    def restore(self, log: Path, best: dict[str, Any] | None, steps: int) -> None:
        """A resumed run continues the evaluation log of the steps it keeps (those up to its save at ``steps``;
        the evaluations after it are of dropped steps), rewritten as such, its schedule, and the best return."""
        if best is not None:
            self.best_mean_reward = float(best["mean_reward"])
        if not log.is_file():
            return
        try:
            with np.load(log) as d:
                timesteps, results, lengths = d["timesteps"], d["results"], d["ep_lengths"]
        except Exception as exc:  # a log cut by a kill: keep going without it
            print(f"warning: could not read {log} ({one_line(str(exc))}); the evaluation log restarts",
                  file=sys.stderr)
            return
        keep = [i for i, t in enumerate(timesteps) if int(t) <= steps]
        self.evaluations_timesteps = [int(timesteps[i]) for i in keep]
        self.evaluations_results = [[float(r) for r in results[i]] for i in keep]
        self.evaluations_length = [[int(n) for n in lengths[i]] for i in keep]
        if self.evaluations_timesteps:
            self.next_evaluation = next_due(self.start, self.freq, self.evaluations_timesteps[-1])
        buf = io.BytesIO()
        np.savez(buf, timesteps=np.array(self.evaluations_timesteps, dtype=np.int64),
                 results=np.array(self.evaluations_results, dtype=np.float64).reshape(len(keep), -1),
                 ep_lengths=np.array(self.evaluations_length, dtype=np.int64).reshape(len(keep), -1))
        artifacts.atomic_write_bytes(log, buf.getvalue())


def ppo_arguments(hp: dict[str, Any], n_envs: int) -> tuple[dict[str, Any], bool, dict[str, Any]]:
    """From a YAML entry: PPO's keyword arguments (policy_kwargs and schedules parsed), whether to normalise,
    and VecNormalize's keyword arguments.
    ValueError naming the key for a key that PPO does not take, or a value it cannot use."""
    ppo_kwargs = {k: v for k, v in hp.items() if k not in NON_PPO_KEYS}
    allowed = set(inspect.signature(PPO.__init__).parameters) - set(PPO_OWN_ARGUMENTS)
    unknown = sorted(set(ppo_kwargs) - allowed)
    if unknown:
        raise ValueError(f"unknown hyperparameter {', '.join(map(str, unknown))} (allowed: PPO's "
                         f"{', '.join(sorted(allowed))}; and {', '.join(NON_PPO_KEYS)})")
    ppo_kwargs["policy_kwargs"] = parse_policy_kwargs(ppo_kwargs.get("policy_kwargs"))
    parse_schedules(ppo_kwargs)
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
    norm_kwargs = hp.get("normalize_kwargs") or {}
    if not isinstance(norm_kwargs, dict):
        raise ValueError(f"normalize_kwargs must be a mapping, got {norm_kwargs!r}")
    return ppo_kwargs, bool(hp.get("normalize", False)), dict(norm_kwargs)


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        description="Train PPO (stable-baselines3) on QuadCone-v0 or QuadCone-v1.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--mode", choices=MODES, default=None,
                   help="environment mode, over the YAML's env_kwargs (default: the YAML's)")
    p.add_argument("--hyperparams", type=Path, default=None,
                   help="rl-zoo3-style YAML file (default: train/hyperparams/<mode>.yml, with --mode, else "
                        "train/hyperparams/rotor_loss.yml)")
    p.add_argument("--env", default=None, choices=ENV_IDS,
                   help="env id: the YAML entry to use (default: the file's only entry)")
    p.add_argument("--env-kwargs", nargs="+", default=[], metavar="KEY=VALUE",
                   help="env keyword arguments over the YAML's env_kwargs and --mode (values are YAML)")
    p.add_argument("--timesteps", type=int, default=20_000,
                   help="environment steps to train (a short demo budget; see --full-budget), rounded up to "
                        "whole rollouts of n_steps x n_envs steps, as PPO collects them (training.json: "
                        "timesteps as given, rollout_timesteps, and target_timesteps, the step count trained to)")
    p.add_argument("--full-budget", action="store_true",
                   help="train for the YAML n_timesteps instead of --timesteps (rounded up the same way)")
    p.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: YAML n_envs)")
    p.add_argument("--seed", type=int, default=0,
                   help="training seed (sub-env i is reset with seed+i; must avoid 1000-1099)")
    p.add_argument("--out", type=Path, default=Path("runs/demo"),
                   help="directory for the trained policy; one that holds a run (or a --run-dir that holds its "
                        "checkpoints or evaluations) is refused, see --resume and --overwrite")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the run in --out: its files (training.json, the models and statistics, the "
                        "checkpoints and evaluation log under --run-dir) are deleted before training starts")
    p.add_argument("--run-dir", type=Path, default=None,
                   help="directory for checkpoints and evaluation logs (default: --out when it lies "
                        "under a runs/ directory, else runs/<name of --out>)")
    p.add_argument("--tensorboard-log", type=str, default="runs/tensorboard",
                   help="TensorBoard log directory ('' to disable)")
    p.add_argument("--init-model", type=Path, default=None,
                   help="fine-tune from this policy; its statistics are loaded too (vecnormalize.pkl beside "
                        "model.zip, <prefix>_vecnormalize_<steps>_steps.pkl beside a checkpoint), and their "
                        "absence is an error")
    p.add_argument("--fresh-statistics", action="store_true",
                   help="with --init-model: start new normalisation statistics instead of the model's")
    p.add_argument("--resume", type=Path, default=None, metavar="OUT",
                   help="continue the interrupted or killed run whose --out is OUT from its latest save, with "
                        "its own settings, up to its original budget (only --no-progress-bar, --verbose, "
                        "--torch-threads and --device may be given beside it)")
    p.add_argument("--eval-freq", type=int, default=None,
                   help="evaluate every this many environment steps, at the next update (0 to disable; "
                        "default: a fifth of the budget, at most 50000), and at the end when one is due")
    p.add_argument("--eval-episodes", type=int, default=20, help="episodes per periodic evaluation")
    p.add_argument("--eval-seed", type=int, default=5000,
                   help="first reset seed of the periodic evaluation env (must avoid 1000-1099)")
    p.add_argument("--checkpoint-freq", type=int, default=None,
                   help="save a checkpoint every this many environment steps, at the next update (0 to "
                        "disable; default: a quarter of the budget, at most 250000)")
    p.add_argument("--torch-threads", type=int, default=1, help="torch.set_num_threads")
    p.add_argument("--device", default="cpu", help="torch device")
    p.add_argument("--no-progress-bar", action="store_true", help="disable the tqdm/rich progress bar")
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity (0, 1 or 2)")
    return p


def default_run_dir(out: Path) -> Path:
    """Checkpoints and logs of a run: inside ``out`` when it is under ``runs/``, else ``runs/<name>``."""
    if "runs" in out.resolve().parts:
        return out
    return Path("runs") / out.name


def resume_arguments(parser: argparse.ArgumentParser, argv: list[str],
                     args: argparse.Namespace) -> tuple[argparse.Namespace, dict[str, Any]]:
    """The arguments of the run to resume (its recorded ones, with this command's process options) and
    its training.json."""
    for token in argv:
        name = token.split("=", 1)[0]
        if name.startswith("-") and name not in RESUME_OPTIONS:
            parser.error(f"--resume continues a run with its own settings (from its training.json); {name} "
                         f"cannot be given beside it (allowed: {', '.join(RESUME_OPTIONS[1:])})")
    out: Path = args.resume
    path = out / "training.json"
    if not path.is_file():
        parser.error(f"--resume: no {path}; give the --out directory of the run to resume")
    try:
        record = artifacts.read_record(path)
    except artifacts.ArtifactError as exc:
        file_error(parser, f"--resume: {exc}")
    if "argv" not in record or "status" not in record:
        file_error(parser, f"--resume: {path} was written by a train.py that could not resume runs")
    if record["status"] == "finished":
        parser.error(f"--resume: the run in {out} has finished ({record.get('num_timesteps_model')} steps); "
                     "nothing to resume")
    original = parser.parse_args(record["argv"])
    cwd = Path(record["cwd"])

    def rebase(p: Path | None) -> Path | None:
        return p if p is None or p.is_absolute() else cwd / p

    original.out = out
    original.run_dir = out / record["run_dir"]
    original.hyperparams = rebase(original.hyperparams)
    original.init_model = rebase(original.init_model)
    if original.tensorboard_log:
        original.tensorboard_log = str(rebase(Path(original.tensorboard_log)))
    for name in ("no_progress_bar", "verbose", "torch_threads", "device"):
        setattr(original, name, getattr(args, name))
    original.resume = out
    original.overwrite = False  # the run's own --overwrite replaced what was there before it, not itself
    return original, record


def run_files(out: Path, run_dir: Path) -> list[Path]:
    """The files of a run in ``out`` (`RUN_FILES`) and under ``run_dir`` (checkpoints, the evaluation log):
    what a new run there would replace."""
    found = [out / name for name in RUN_FILES if (out / name).is_file()]
    checkpoints = run_dir / "checkpoints"
    if checkpoints.is_dir():
        found += sorted(p for p in checkpoints.iterdir()
                        if p.is_file() and p.suffix in (".zip", ".pkl") and p.stem.endswith("_steps"))
    log = run_dir / "eval" / "evaluations.npz"
    if log.is_file():
        found.append(log)
    return found


def existing_run(out: Path, run_dir: Path) -> str | None:
    """Why a new run may not write into ``out`` and ``run_dir`` (the run there, its status, and what to do
    instead), or None when they hold no run."""
    files = run_files(out, run_dir)
    if not files:
        return None
    replace = "pass --overwrite to replace it"
    record_path = out / "training.json"
    if record_path in files:
        try:
            record = artifacts.read_record(record_path)
        except artifacts.ArtifactError:
            return f"--out {out} holds a run whose {record_path} is unreadable; choose another --out, or {replace}"
        status = str(record.get("status", "of unknown status"))
        steps = f"{record.get('num_timesteps_model')} of {record.get('target_timesteps', record.get('timesteps'))}"
        if status != "finished" and "argv" in record:
            return (f"--out {out} holds a run, {status} at {steps} steps (resumable): continue it with "
                    f"--resume {out}, or {replace}")
        return (f"--out {out} holds a run, {status} at {steps} steps; choose another --out (--init-model "
                f"{out / 'model.zip'} fine-tunes it), or {replace}")
    where = "--out" if files[0].parent == out else "--run-dir"
    names = ", ".join(str(f) for f in files[:3]) + (f" and {len(files) - 3} more" if len(files) > 3 else "")
    return f"{where} holds files of another run ({names}); choose another --out or --run-dir, or {replace}"


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    prior_record: dict[str, Any] | None = None
    if args.resume is not None:
        args, prior_record = resume_arguments(parser, argv, args)
    for name in ("timesteps", "n_envs", "torch_threads", "eval_episodes"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    for name in ("eval_freq", "checkpoint_freq"):
        value = getattr(args, name)
        if value is not None and value < 0:
            parser.error(f"--{name.replace('_', '-')} must be >= 0 (0 disables it), got {value}")
    resuming_a_save = prior_record is not None and prior_record.get("latest_save") is not None
    if args.init_model is not None and not args.init_model.is_file() and not resuming_a_save:
        file_error(parser, f"--init-model: no such model file {args.init_model}")
    if args.fresh_statistics and args.init_model is None:
        parser.error("--fresh-statistics only applies to --init-model")
    if args.hyperparams is not None and not args.hyperparams.is_file():
        parser.error(f"--hyperparams: no such file {args.hyperparams}")
    out: Path = args.out
    run_dir: Path = args.run_dir or default_run_dir(out)
    if prior_record is None:
        refusal = existing_run(out, run_dir)
        if refusal is not None and not args.overwrite:
            file_error(parser, refusal)
    torch.set_num_threads(args.torch_threads)

    hp_path = args.hyperparams or HERE / "hyperparams" / f"{args.mode or 'rotor_loss'}.yml"
    try:
        env_id, hp = load_entry(hp_path, args.env)
    except (OSError, ValueError) as exc:
        parser.error(f"--hyperparams: {exc}")
    try:
        env_kwargs, mode = env_settings(env_id, hp["env_kwargs"], args.mode, parse_env_kwargs(args.env_kwargs))
    except (TypeError, ValueError) as exc:
        env_kwargs_error(parser, exc)
    try:
        n_envs = int(args.n_envs or integer_hyperparam(hp, "n_envs", 8))
        total = integer_hyperparam(hp, "n_timesteps", 0) if args.full_budget else int(args.timesteps)
        ppo_kwargs, normalize, norm_kwargs = ppo_arguments(hp, n_envs)
    except ValueError as exc:
        parser.error(f"--hyperparams {hp_path}: {exc}")
    # PPO collects whole rollouts: the budget is rounded up to them, and the run trains exactly that.
    rollout = int(ppo_kwargs["n_steps"]) * n_envs
    budget = -(-total // rollout) * rollout
    if args.eval_freq is None:
        args.eval_freq = min(50_000, max(total // 5, n_envs))
    if args.checkpoint_freq is None:
        args.checkpoint_freq = min(250_000, max(total // 4, n_envs))
    for flag, first, count, what in (("--seed", args.seed, n_envs, "training"),
                                     ("--eval-seed", args.eval_seed, 1, "evaluation")):
        if first < 0:
            parser.error(f"{flag} must be >= 0, got {first}")
        if what == "training" or args.eval_freq > 0:
            try:
                check_seed_range(first, count, what)
            except ValueError as exc:
                parser.error(f"{flag}: {exc}")
    hp_record = hyperparams_record(hp)
    if prior_record is not None and prior_record["hyperparams"] != hp_record:
        parser.error(f"--resume: {hp_path} has changed since the run started; restore it to resume")

    if prior_record is None and args.overwrite:
        for path in run_files(out, run_dir):
            path.unlink()
    output_dir(parser, "--out", out)
    output_dir(parser, "--run-dir", run_dir)

    # What to start from: the resumed run's latest save, the model to fine-tune, or nothing.
    latest = prior_record.get("latest_save") if prior_record is not None else None
    segment = len(prior_record["segments"]) if prior_record is not None else 0
    seed = segment_seed(args.seed, n_envs, segment)
    try:
        wrappers = vec_env_wrappers(hp.get("vec_env_wrapper"))
        yaml_cbs = yaml_callbacks(hp.get("callback"))
        env: VecEnv = make_vec_env(env_id, env_kwargs, n_envs, seed, wrappers)
    except (TypeError, ValueError) as exc:
        parser.error(f"--hyperparams: {exc}")
    tb_log = args.tensorboard_log or None
    load_kw: dict[str, Any] = {"device": args.device, "tensorboard_log": tb_log, "verbose": args.verbose}
    try:
        if latest is not None:
            # Resuming: the save carries the run's own hyperparameters and schedules.
            loaded = artifacts.load(out / latest["model"], env, normalization=normalize, training=True, **load_kw)
        elif args.init_model is not None:
            # Fine-tuning: keep the loaded networks, take the schedule-free hyperparameters from the YAML.
            custom = {k: ppo_kwargs[k] for k in ("learning_rate", "clip_range", "ent_coef", "gamma",
                                                 "gae_lambda", "n_epochs", "batch_size", "n_steps",
                                                 "vf_coef", "max_grad_norm") if k in ppo_kwargs}
            if normalize and args.fresh_statistics:
                env = VecNormalize(env, gamma=float(ppo_kwargs.get("gamma", 0.99)), **norm_kwargs)
            loaded = artifacts.load(args.init_model, env, normalization=normalize and not args.fresh_statistics,
                                    training=True, custom_objects=custom, **load_kw)
        else:
            loaded = None
    except artifacts.MissingPolicyError as exc:
        where = (f"--resume: the latest save recorded in {out / 'training.json'}" if latest is not None
                 else "--init-model")
        file_error(parser, f"{where}: {exc}")
    except artifacts.MissingStatisticsError as exc:
        hint = ("pass --fresh-statistics to fine-tune it with new statistics" if latest is None
                else "the save is incomplete")
        file_error(parser, f"{exc}; {hint}")
    except artifacts.ArtifactError as exc:
        file_error(parser, str(exc))
    if loaded is not None:
        model = loaded.model
        model.set_random_seed(seed)
    else:
        if normalize:
            env = VecNormalize(env, gamma=float(ppo_kwargs.get("gamma", 0.99)), **norm_kwargs)
        try:
            model = PPO(hp.get("policy", "MlpPolicy"), env, seed=seed, device=args.device,
                        tensorboard_log=tb_log, verbose=args.verbose, **ppo_kwargs)
        except (AssertionError, TypeError, ValueError) as exc:  # stable-baselines3 checks them by assertions
            parser.error(f"--hyperparams {hp_path}: stable-baselines3's PPO refuses them ({exc})")

    command = " ".join(shlex.quote(a) for a in [sys.executable.split("/")[-1], sys.argv[0], *argv])
    start_steps = int(model.num_timesteps)
    started = time.time()
    if prior_record is None:
        # A fine-tuned model's record carries the whole chain of commands that produced it.
        prior: dict[str, Any] = {}
        prior_path = args.init_model.parent / "training.json" if args.init_model is not None else None
        if prior_path is not None and prior_path.exists():
            try:
                prior = artifacts.read_record(prior_path)
            except artifacts.ArtifactError as exc:
                file_error(parser, f"--init-model: {exc}")
        data: dict[str, Any] = {
            "status": "running",
            "command": command,
            "argv": argv,
            "cwd": os.getcwd(),
            "env_id": env_id,
            "env_kwargs": env_kwargs,
            "mode": mode,
            "timesteps": total,
            "rollout_timesteps": rollout,
            "start_timesteps": start_steps,
            "target_timesteps": start_steps + budget,
            "num_timesteps_model": start_steps,
            "n_envs": n_envs,
            "seed": args.seed,
            "init_model": str(args.init_model) if args.init_model else None,
            "fresh_statistics": bool(args.fresh_statistics),
            "run_dir": os.path.relpath(run_dir, out),
            "hyperparams_file": str(hp_path.relative_to(HERE.parent) if hp_path.is_relative_to(HERE.parent)
                                    else hp_path),
            "hyperparams": hp_record,
            "latest_save": None,
            "segments": [],
            "commands": [*prior.get("commands", [prior["command"]] if "command" in prior else []), command],
            "total_timesteps": int(prior.get("total_timesteps", prior.get("timesteps", 0))) + budget,
            "prior_wall_time_s": float(prior.get("total_wall_time_s", prior.get("wall_time_s", 0.0))),
        }
    else:
        data = prior_record
        previous = data["segments"][-1]
        if previous["status"] == "running":  # killed outright: it ended at its latest save
            previous["status"] = "killed"
        data["commands"].append(command)
        data["status"] = "running"
    data["segments"].append({"command": command, "status": "running", "seed": seed,
                             "resumed_from": latest, "start_timesteps": start_steps,
                             "end_timesteps": start_steps, "wall_time_s": 0.0})
    record = RunRecord(out / "training.json", data)
    record.update(torch_threads=args.torch_threads, cpu_count=os.cpu_count(), platform=platform.platform(),
                  versions={"quadcone_gym": quadcone_gym.__version__, "torch": torch.__version__,
                            "stable_baselines3": __import__("stable_baselines3").__version__,
                            "numpy": np.__version__})
    target = int(data["target_timesteps"])

    saver = RunSaver(record, out, run_dir / "checkpoints", f"ppo_{mode}", int(data["start_timesteps"]),
                     args.checkpoint_freq, started)
    callbacks: list[BaseCallback] = [*yaml_cbs, saver]
    evaluation: RolloutEvalCallback | None = None
    if args.eval_freq > 0:
        eval_env: VecEnv = make_vec_env(env_id, env_kwargs, 1, args.eval_seed)
        if normalize:
            eval_env = VecNormalize(eval_env, training=False, norm_reward=False,
                                    gamma=float(ppo_kwargs.get("gamma", 0.99)))
        eval_dir = run_dir / "eval"
        evaluation = RolloutEvalCallback(
            eval_env, start=int(data["start_timesteps"]), freq=args.eval_freq, n_eval_episodes=args.eval_episodes,
            deterministic=True, best_model_save_path=None, log_path=str(eval_dir),
            callback_on_new_best=SaveBestCallback(out, record), verbose=args.verbose)
        if prior_record is not None:
            evaluation.restore(eval_dir / "evaluations.npz", data.get("best_model"), start_steps)
        callbacks.append(evaluation)

    def on_signal(signum: int, frame: Any) -> None:
        saver.request_stop(signum)
        for s, h in previous_handlers.items():  # a second signal acts at once
            signal.signal(s, h)
        print(f"\n{signal.Signals(signum).name}: stopping at the next step and saving (again to stop at once)",
              file=sys.stderr, flush=True)

    previous_handlers = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return train_and_save(model, CallbackList(callbacks), saver, record, target, fresh=loaded is None,
                              args=args, mode=mode, evaluation=evaluation)
    finally:
        for s, h in previous_handlers.items():
            signal.signal(s, h)


def train_and_save(model: Any, callback: CallbackList, saver: RunSaver, record: RunRecord, target: int, *,
                   fresh: bool, args: argparse.Namespace, mode: str,
                   evaluation: RolloutEvalCallback | None = None) -> int:
    """Trains up to ``target`` steps and saves the result; a stop signal saves the state to resume from."""
    out = saver.out
    started = time.time()
    if model.num_timesteps < target:
        try:
            model.learn(total_timesteps=target - model.num_timesteps, callback=callback,
                        progress_bar=not args.no_progress_bar, tb_log_name=f"ppo_{mode}",
                        reset_num_timesteps=fresh)
        except KeyboardInterrupt:  # a second Ctrl-C: stop now, keep the latest save
            record.segment.update(status="stopped", wall_time_s=round(time.time() - saver.started, 1))
            record.update(status="interrupted")
            print(f"stopped without saving; python train/train.py --resume {shlex.quote(str(out))} continues "
                  f"from the latest save ({record.data['latest_save']})", file=sys.stderr)
            return 130
        if not saver.stopped:
            saver.checkpoint_if_due()
            if evaluation is not None:
                evaluation.evaluate_if_due()
    wall = time.time() - started
    vn = model.get_vec_normalize_env()
    if saver.stopped:
        saver.restore_boundary()
        path, _ = artifacts.save(model, out / "model.zip", vn)
        name = signal.Signals(saver.signal or signal.SIGINT).name
        record.segment.update(status="interrupted", signal=name)
        saver.saved(path, int(model.num_timesteps), status="interrupted")
        print(f"{name}: saved the state at {model.num_timesteps} of {target} steps to {out}; continue with "
              f"python train/train.py --resume {shlex.quote(str(out))}", file=sys.stderr)
        return 128 + int(saver.signal or signal.SIGINT)

    path, _ = artifacts.save(model, out / "model.zip", vn)
    trained = int(model.num_timesteps) - int(record.data["start_timesteps"])
    record.segment.update(status="finished")
    saver.saved(path, int(model.num_timesteps), status="finished",
                steps_per_s=round(trained / record.data["wall_time_s"], 1)
                if args.init_model is None and record.data["wall_time_s"] > 0 else None)
    segment = int(model.num_timesteps) - int(record.segment["start_timesteps"])
    print(f"trained {segment} steps in {wall:.1f} s ({segment / max(wall, 1e-9):.0f} steps/s), "
          f"{model.num_timesteps} in all; saved to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
