"""The command line of ``train/train.py`` (its help and the behaviour it describes are in that script's docstring):
the options (`build_parser`), ``--resume`` (`resume_arguments`), and `main`, which checks every argument and
file before training starts, then builds the run (PPO, its env, the callbacks of `quadcone_gym.training.ppo`)
and trains it.

Needs torch and stable-baselines3 (the ``train`` extra); only training code imports this module.
"""

from __future__ import annotations

import argparse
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
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

import quadcone_gym

from .. import _core, artifacts
from .._cli import ArgumentParser, env_kwargs_error, file_error, one_line, output_dir, parse_env_kwargs
from ..asymmetric import AsymmetricActorCriticPolicy
from ..protocol import check_seed_range, segment_seed
from .hyperparams import (
    ALGORITHMS,
    ENV_IDS,
    OFF_POLICY,
    algorithm_arguments,
    algorithm_class,
    hyperparams_record,
    integer_hyperparam,
    load_entry,
    policy_class,
    vec_env_wrappers,
    yaml_callbacks,
)
from .ppo import (
    RolloutEvalCallback,
    RunSaver,
    SaveBestCallback,
    env_settings,
    make_vec_env,
    replay_buffer_path,
    train_and_save,
)
from .records import RunRecord, default_run_dir, existing_run, run_files

__all__ = ["RESUME_OPTIONS", "TRAIN_DIR", "build_parser", "main", "resume_arguments"]

#: The repository's ``train/`` folder: the default hyperparameter files (``train/hyperparams/<mode>.yml``).
ROOT = Path(__file__).resolve().parents[2]
TRAIN_DIR = ROOT / "train"
MODES = tuple(_core.MODES)
#: Hyperparameters a fine-tuned model takes from the YAML (those without a schedule in the saved model).
FINE_TUNED = ("learning_rate", "clip_range", "ent_coef", "gamma", "gae_lambda", "n_epochs", "batch_size", "n_steps",
              "vf_coef", "max_grad_norm", "tau", "gradient_steps", "train_freq", "learning_starts",
              "target_policy_noise", "target_noise_clip", "policy_delay", "top_quantiles_to_drop_per_net")
#: Options that may accompany --resume: they concern this process, not the run.
RESUME_OPTIONS = ("--resume", "--no-progress-bar", "--verbose", "--torch-threads", "--device")


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        description="Train a stable-baselines3 policy (PPO by default) on one of quadcone-gym's envs.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--algo", choices=tuple(ALGORITHMS), default="ppo",
                   help="algorithm, by rl-zoo3's name (ppo_lstm: sb3-contrib's RecurrentPPO); the YAML's keys "
                        "are its arguments")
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
                        "whole rollouts of n_steps x n_envs steps, as PPO collects them (an off-policy "
                        "algorithm's: train_freq x n_envs) (training.json: "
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

    hp_path = args.hyperparams or TRAIN_DIR / "hyperparams" / f"{args.mode or 'rotor_loss'}.yml"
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
        algo_kwargs, normalize, norm_kwargs = algorithm_arguments(args.algo, hp, n_envs, _core.ACT_LEN)
    except ValueError as exc:
        parser.error(f"--hyperparams {hp_path}: {exc}")
    off_policy = args.algo in OFF_POLICY
    cls = algorithm_class(args.algo)
    gamma = float(algo_kwargs.get("gamma", 0.99))
    # Training collects whole rollouts (PPO: n_steps of every env; an off-policy algorithm: train_freq steps of
    # every env): the budget is rounded up to them, and the run trains exactly that.
    rollout = int(algo_kwargs.get("train_freq", 1) if off_policy else algo_kwargs["n_steps"]) * n_envs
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
        policy = policy_class(hp.get("policy"))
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
            loaded = artifacts.load(out / latest["model"], env, normalization=normalize, training=True,
                                    algorithm=cls, **load_kw)
        elif args.init_model is not None:
            # Fine-tuning: keep the loaded networks, take the schedule-free hyperparameters from the YAML.
            custom: dict[str, Any] = {k: algo_kwargs[k] for k in FINE_TUNED if k in algo_kwargs}
            if normalize and args.fresh_statistics:
                env = VecNormalize(env, gamma=gamma, **norm_kwargs)
            loaded = artifacts.load(args.init_model, env, normalization=normalize and not args.fresh_statistics,
                                    training=True, algorithm=cls, custom_objects=custom, **load_kw)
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
    resumed_transitions: int | None = None
    if loaded is not None:
        model = loaded.model
        model.set_random_seed(seed)
        if latest is not None and off_policy:
            buffer = replay_buffer_path(out / latest["model"])
            try:
                model.load_replay_buffer(buffer)
                resumed_transitions = int(model.replay_buffer.size()) * n_envs
            except Exception as exc:  # missing, or cut by a kill of an older version: resume without it
                print(f"warning: could not read the replay buffer {buffer} of the latest save "
                      f"({one_line(str(exc))}); the resumed run starts with an empty one", file=sys.stderr)
                resumed_transitions = 0
    else:
        if normalize:
            env = VecNormalize(env, gamma=gamma, **norm_kwargs)
        asymmetric = isinstance(policy, type) and issubclass(policy, AsymmetricActorCriticPolicy)
        if asymmetric and getattr(env, "actor_dim", None) is None:
            parser.error(f"--hyperparams {hp_path}: policy {policy.__name__} needs "
                         "quadcone_gym.asymmetric.PrivilegedObservation among the vec_env_wrapper entries")
        if asymmetric and args.algo != "ppo":
            parser.error(f"--hyperparams {hp_path}: policy {policy.__name__} is PPO's (--algo ppo), not "
                         f"{args.algo}'s")
        try:
            if asymmetric:
                # The actor reads the env's own observation, ahead of what PrivilegedObservation appends.
                algo_kwargs["policy_kwargs"] = {"actor_dim": getattr(env, "actor_dim", None),
                                                **algo_kwargs["policy_kwargs"]}
            model = cls(policy, env, seed=seed, device=args.device,
                        tensorboard_log=tb_log, verbose=args.verbose, **algo_kwargs)
        except (AssertionError, TypeError, ValueError) as exc:  # stable-baselines3 checks them by assertions
            parser.error(f"--hyperparams {hp_path}: {cls.__name__} refuses them ({exc})")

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
            "algorithm": args.algo,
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
            "hyperparams_file": str(hp_path.relative_to(ROOT) if hp_path.is_relative_to(ROOT) else hp_path),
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
                             "end_timesteps": start_steps, "wall_time_s": 0.0,
                             **({} if resumed_transitions is None else {"replay_buffer": resumed_transitions})})
    record = RunRecord(out / "training.json", data)
    record.update(torch_threads=args.torch_threads, cpu_count=os.cpu_count(), platform=platform.platform(),
                  versions={"quadcone_gym": quadcone_gym.__version__, "torch": torch.__version__,
                            "stable_baselines3": __import__("stable_baselines3").__version__,
                            "numpy": np.__version__})
    target = int(data["target_timesteps"])

    saver = RunSaver(record, out, run_dir / "checkpoints", f"{args.algo}_{mode}", int(data["start_timesteps"]),
                     args.checkpoint_freq, started, replay_buffer=off_policy)
    callbacks: list[BaseCallback] = [*yaml_cbs, saver]
    evaluation: RolloutEvalCallback | None = None
    if args.eval_freq > 0:
        # Wrapped like the training env, as rl-zoo3 does: SB3 syncs the normalisation statistics wrapper by
        # wrapper, and the evaluation's returns are then those of the training objective.
        eval_env: VecEnv = make_vec_env(env_id, env_kwargs, 1, args.eval_seed, wrappers)
        if normalize:
            eval_env = VecNormalize(eval_env, training=False, norm_reward=False,
                                    gamma=gamma)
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
