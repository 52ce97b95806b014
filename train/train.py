"""Train a PPO policy (stable-baselines3) to hover ``QuadCone-v0`` in one mode.

Hyperparameters come from ``train/hyperparams/<mode>.yml`` (rl-zoo3 style). By default the run is
short (``--timesteps 20000``) so that the whole loop (training, periodic evaluation, checkpoints,
saving) finishes in a couple of minutes; ``--full-budget`` uses the YAML ``n_timesteps`` instead, the
budget of the committed models under ``models/``.

Written to ``--out``: ``model.zip`` (last policy), ``vecnormalize.pkl`` (observation/reward
normalisation statistics, when ``normalize`` is on), ``best_model.zip`` and ``best_vecnormalize.pkl``
(the policy with the best mean return on the periodic evaluation) and ``training.json`` (command,
hyperparameters, wall time; for a fine-tuned model the whole chain of commands). Checkpoints and
evaluation logs go under ``--run-dir``, TensorBoard logs under ``--tensorboard-log``. Training and
periodic-evaluation seeds must avoid 1000-1099, the reset seeds of the reported evaluation.

Example::

    python train/train.py --mode rotor_loss --out runs/rotor_loss_demo
    tensorboard --logdir runs/tensorboard
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CallbackList,
    CheckpointCallback,
    EvalCallback,
)
from stable_baselines3.common.vec_env import VecEnv, VecMonitor, VecNormalize

import quadcone_gym
from quadcone_gym.sb3 import QuadConeSB3VecEnv

HERE = Path(__file__).resolve().parent
MODES = ("healthy", "rotor_loss", "fault_injection")
ENV_ID = "QuadCone-v0"
MAX_EPISODE_STEPS = 1000
#: Reset seeds reserved for the reported evaluation (docs/EVALUATION protocol); never used here.
RESERVED_SEEDS = range(1000, 1100)
#: Keys of the YAML file that are not PPO constructor arguments.
NON_PPO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "normalize_kwargs")


def load_hyperparams(path: Path) -> dict[str, Any]:
    """The hyperparameters of ``QuadCone-v0`` in an rl-zoo3-style YAML file."""
    with open(path) as f:
        data = yaml.safe_load(f)
    if ENV_ID not in data:
        raise KeyError(f"{path} has no entry {ENV_ID!r}")
    return dict(data[ENV_ID])


def parse_policy_kwargs(value: Any) -> dict[str, Any]:
    """``policy_kwargs`` as a dict; a string is evaluated rl-zoo3-style with ``dict`` and ``nn`` only."""
    if value is None:
        return {}
    if isinstance(value, dict):
        return dict(value)
    if isinstance(value, str):
        result = eval(value, {"__builtins__": {}}, {"dict": dict, "nn": torch.nn})  # noqa: S307
        if not isinstance(result, dict):
            raise TypeError(f"policy_kwargs must evaluate to a dict, got {result!r}")
        return result
    raise TypeError(f"policy_kwargs must be a dict or a string, got {value!r}")


def check_seed_range(first: int, count: int, what: str) -> None:
    """Refuses seed ranges that overlap the reserved evaluation seeds 1000-1099."""
    last = first + count - 1
    if first <= RESERVED_SEEDS[-1] and last >= RESERVED_SEEDS[0]:
        raise ValueError(
            f"{what} seeds {first}..{last} overlap the reserved evaluation seeds "
            f"{RESERVED_SEEDS[0]}..{RESERVED_SEEDS[-1]}; choose another seed"
        )


def make_vec_env(mode: str, n_envs: int, seed: int) -> VecMonitor:
    """The native SB3 VecEnv of ``QuadCone-v0`` (sub-env i seeded ``seed + i``) inside a VecMonitor."""
    venv = QuadConeSB3VecEnv(n_envs, mode=mode, max_episode_steps=MAX_EPISODE_STEPS)
    venv.seed(seed)
    return VecMonitor(venv)


class SaveVecNormalizeCallback(BaseCallback):
    """Saves the training env's VecNormalize statistics beside EvalCallback's new best model."""

    def __init__(self, path: Path) -> None:
        super().__init__()
        self.path = path

    def _on_step(self) -> bool:
        vn = self.model.get_vec_normalize_env()
        if vn is not None:
            vn.save(str(self.path))
        return True


class MoveBestModelCallback(BaseCallback):
    """Renames EvalCallback's ``best_model.zip`` (written in ``eval_dir``) into ``out``."""

    def __init__(self, eval_dir: Path, out: Path) -> None:
        super().__init__()
        self.eval_dir = eval_dir
        self.out = out

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        src = self.eval_dir / "best_model.zip"
        if src.exists():
            os.replace(src, self.out / "best_model.zip")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        description="Train PPO (stable-baselines3) on QuadCone-v0 in one mode.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--mode", choices=MODES, default="rotor_loss", help="environment mode")
    p.add_argument("--hyperparams", type=Path, default=None,
                   help="rl-zoo3-style YAML file (default: train/hyperparams/<mode>.yml)")
    p.add_argument("--timesteps", type=int, default=20_000,
                   help="environment steps to train (a short demo budget; see --full-budget)")
    p.add_argument("--full-budget", action="store_true",
                   help="train for the YAML n_timesteps instead of --timesteps")
    p.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: YAML n_envs)")
    p.add_argument("--seed", type=int, default=0,
                   help="training seed (sub-env i is reset with seed+i; must avoid 1000-1099)")
    p.add_argument("--out", type=Path, default=Path("runs/demo"), help="directory for the trained policy")
    p.add_argument("--run-dir", type=Path, default=None,
                   help="directory for checkpoints and evaluation logs (default: --out when it lies "
                        "under a runs/ directory, else runs/<name of --out>)")
    p.add_argument("--tensorboard-log", type=str, default="runs/tensorboard",
                   help="TensorBoard log directory ('' to disable)")
    p.add_argument("--init-model", type=Path, default=None,
                   help="fine-tune from this model.zip (its vecnormalize.pkl beside it is loaded too)")
    p.add_argument("--eval-freq", type=int, default=None,
                   help="evaluate every this many environment steps (0 to disable; default: a fifth of "
                        "the budget, at most 50000)")
    p.add_argument("--eval-episodes", type=int, default=20, help="episodes per periodic evaluation")
    p.add_argument("--eval-seed", type=int, default=5000,
                   help="first reset seed of the periodic evaluation env (must avoid 1000-1099)")
    p.add_argument("--checkpoint-freq", type=int, default=None,
                   help="save a checkpoint every this many environment steps (0 to disable; default: a "
                        "quarter of the budget, at most 250000)")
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


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    for name in ("timesteps", "n_envs", "torch_threads", "eval_episodes"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    for name in ("eval_freq", "checkpoint_freq"):
        value = getattr(args, name)
        if value is not None and value < 0:
            parser.error(f"--{name.replace('_', '-')} must be >= 0 (0 disables it), got {value}")
    if args.init_model is not None and not args.init_model.is_file():
        parser.error(f"--init-model: no such model file {args.init_model}")
    if args.hyperparams is not None and not args.hyperparams.is_file():
        parser.error(f"--hyperparams: no such file {args.hyperparams}")
    torch.set_num_threads(args.torch_threads)

    hp_path = args.hyperparams or HERE / "hyperparams" / f"{args.mode}.yml"
    hp = load_hyperparams(hp_path)
    n_envs = int(args.n_envs or hp.get("n_envs", 8))
    total = int(hp["n_timesteps"]) if args.full_budget else int(args.timesteps)
    if total < 1:
        raise SystemExit("--timesteps must be >= 1")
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
    normalize = bool(hp.get("normalize", False))
    norm_kwargs = dict(hp.get("normalize_kwargs") or {})
    ppo_kwargs = {k: v for k, v in hp.items() if k not in NON_PPO_KEYS}
    ppo_kwargs["policy_kwargs"] = parse_policy_kwargs(ppo_kwargs.get("policy_kwargs"))
    ppo_kwargs["n_steps"] = int(ppo_kwargs.get("n_steps", 2048))
    # The rollout buffer holds n_steps * n_envs samples; keep batch_size a divisor when --n-envs shrinks it.
    if "batch_size" in ppo_kwargs:
        ppo_kwargs["batch_size"] = min(int(ppo_kwargs["batch_size"]), ppo_kwargs["n_steps"] * n_envs)

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    run_dir = args.run_dir or default_run_dir(out)
    run_dir.mkdir(parents=True, exist_ok=True)

    env: VecEnv = make_vec_env(args.mode, n_envs, args.seed)
    if normalize:
        if args.init_model is not None and (args.init_model.parent / "vecnormalize.pkl").exists():
            env = VecNormalize.load(str(args.init_model.parent / "vecnormalize.pkl"), env)
            env.training = True
        else:
            env = VecNormalize(env, gamma=float(ppo_kwargs.get("gamma", 0.99)), **norm_kwargs)

    tb_log = args.tensorboard_log or None
    if args.init_model is not None:
        # Fine-tuning: keep the loaded networks, take the schedule-free hyperparameters from the YAML.
        custom = {k: ppo_kwargs[k] for k in ("learning_rate", "clip_range", "ent_coef", "gamma",
                                             "gae_lambda", "n_epochs", "batch_size", "n_steps",
                                             "vf_coef", "max_grad_norm") if k in ppo_kwargs}
        model = PPO.load(str(args.init_model), env=env, device=args.device, custom_objects=custom,
                         tensorboard_log=tb_log, verbose=args.verbose)
        model.set_random_seed(args.seed)
    else:
        model = PPO(hp.get("policy", "MlpPolicy"), env, seed=args.seed, device=args.device,
                    tensorboard_log=tb_log, verbose=args.verbose, **ppo_kwargs)

    callbacks: list[BaseCallback] = []
    if args.checkpoint_freq > 0:
        callbacks.append(CheckpointCallback(
            save_freq=max(args.checkpoint_freq // n_envs, 1), save_path=str(run_dir / "checkpoints"),
            name_prefix=f"ppo_{args.mode}", save_vecnormalize=normalize))
    if args.eval_freq > 0:
        eval_env: VecEnv = make_vec_env(args.mode, 1, args.eval_seed)
        if normalize:
            eval_env = VecNormalize(eval_env, training=False, norm_reward=False,
                                    gamma=float(ppo_kwargs.get("gamma", 0.99)))
        eval_dir = run_dir / "eval"
        callbacks.append(EvalCallback(
            eval_env, n_eval_episodes=args.eval_episodes, eval_freq=max(args.eval_freq // n_envs, 1),
            deterministic=True, best_model_save_path=str(eval_dir), log_path=str(eval_dir),
            callback_on_new_best=SaveVecNormalizeCallback(out / "best_vecnormalize.pkl") if normalize
            else None, verbose=args.verbose))
        callbacks.append(MoveBestModelCallback(eval_dir, out))

    command = " ".join(shlex.quote(a) for a in [sys.executable.split("/")[-1], *sys.argv])
    start = time.time()
    model.learn(total_timesteps=total, callback=CallbackList(callbacks),
                progress_bar=not args.no_progress_bar, tb_log_name=f"ppo_{args.mode}",
                reset_num_timesteps=args.init_model is None)
    wall = time.time() - start

    model.save(str(out / "model.zip"))
    if normalize:
        vn = model.get_vec_normalize_env()
        assert vn is not None
        vn.save(str(out / "vecnormalize.pkl"))
    record = {
        "command": command,
        "mode": args.mode,
        "timesteps": total,
        "num_timesteps_model": int(model.num_timesteps),
        "n_envs": n_envs,
        "seed": args.seed,
        "init_model": str(args.init_model) if args.init_model else None,
        "hyperparams_file": str(hp_path.relative_to(HERE.parent) if hp_path.is_relative_to(HERE.parent)
                                else hp_path),
        "hyperparams": {k: (v if isinstance(v, (int, float, str, bool, type(None))) else repr(v))
                        for k, v in hp.items()},
        "wall_time_s": round(wall, 1),
        "steps_per_s": round(model.num_timesteps / wall, 1) if args.init_model is None else None,
        "torch_threads": args.torch_threads,
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
        "versions": {"quadcone_gym": quadcone_gym.__version__, "torch": torch.__version__,
                     "stable_baselines3": __import__("stable_baselines3").__version__,
                     "numpy": np.__version__},
    }
    # A fine-tuned model's record carries the whole chain of commands that produced it.
    prior: dict[str, Any] = {}
    if args.init_model is not None and (args.init_model.parent / "training.json").exists():
        with open(args.init_model.parent / "training.json") as f:
            prior = json.load(f)
    record["commands"] = [*prior.get("commands", [prior["command"]] if "command" in prior else []), command]
    record["total_timesteps"] = int(prior.get("total_timesteps", prior.get("timesteps", 0))) + total
    record["total_wall_time_s"] = round(
        float(prior.get("total_wall_time_s", prior.get("wall_time_s", 0.0))) + wall, 1)
    with open(out / "training.json", "w") as f:
        json.dump(record, f, indent=2)
        f.write("\n")
    print(f"trained {total} steps in {wall:.1f} s ({total / wall:.0f} steps/s); saved to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
