"""PPO training (stable-baselines3) as ``train/train.py`` runs it: the training env (`make_vec_env`,
`env_settings`), the callbacks that save a run as it goes (`RunSaver`: checkpoints and the state kept on
SIGINT/SIGTERM; `SaveBestCallback`; `RolloutEvalCallback`, the periodic evaluation between rollouts), and the
training loop that ends a run (`train_and_save`). The command line is `quadcone_gym.training.ppo_cli`.

Needs torch and stable-baselines3 (the ``train`` extra); only training code imports this module.
"""

from __future__ import annotations

import argparse
import copy
import io
import os
import shlex
import signal
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback
from stable_baselines3.common.vec_env import VecEnv, VecMonitor

from .. import _core, artifacts
from .._cli import one_line, spec_kwargs
from ..asymmetric import AsymmetricActorCriticPolicy, actor_only
from ..sb3 import QuadConeSB3VecEnv
from .records import RunRecord

__all__ = ["MAX_EPISODE_STEPS", "RolloutEvalCallback", "RunSaver", "SaveBestCallback", "env_settings",
           "make_vec_env", "next_due", "replay_buffer_path", "train_and_save"]

MAX_EPISODE_STEPS = _core.EPISODE_STEPS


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


def replay_buffer_path(model_path: Path) -> Path:
    """Where an off-policy save keeps its replay buffer, which a resumed run continues with: beside the policy,
    ``<name>_replay_buffer.pkl``."""
    return model_path.with_name(f"{model_path.stem}_replay_buffer.pkl")


def next_due(start: int, freq: int, steps: int) -> int:
    """The first multiple of ``freq`` steps from ``start`` after ``steps``: when a periodic save or evaluation
    is next due (it happens at the first update boundary at or after it)."""
    return start + ((steps - start) // freq + 1) * freq


class RunSaver(BaseCallback):
    """Checkpoints, the best model and the state to keep on SIGINT/SIGTERM.

    At the start of every rollout the weights (just updated), the step count and the normalisation
    statistics are one consistent state: a checkpoint is written then when one is due. The statistics and
    step count are also remembered there, so that a stop in the middle of the next rollout saves that
    state: the steps collected since are dropped, since the update they would feed has not happened.
    With ``replay_buffer`` (an off-policy algorithm) each save also writes the replay buffer beside it
    (`replay_buffer_path`), for a resumed run to continue with; only the latest save's buffer is kept.
    """

    def __init__(self, record: RunRecord, out: Path, checkpoint_dir: Path, prefix: str, start: int,
                 freq: int, started: float, replay_buffer: bool = False) -> None:
        super().__init__()
        self.record = record
        self.out = out
        self.checkpoint_dir = checkpoint_dir
        self.prefix = prefix
        self.start = start
        self.freq = freq
        self.started = started
        self.replay_buffer = replay_buffer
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
        """Writes the replay buffer of the save ``path`` (off-policy) and records the latest save (and this
        segment's progress) in training.json."""
        if self.replay_buffer:  # a finished run keeps none: nothing resumes it
            buffer = None if fields.get("status") == "finished" else replay_buffer_path(path)
            if buffer is not None:  # staged and renamed, so that a kill mid-write leaves no cut buffer
                staged = buffer.with_name(f".{buffer.stem}.partial.pkl")
                self.model.save_replay_buffer(staged)  # type: ignore[attr-defined]
                os.replace(staged, buffer)
            for folder in {self.out, self.checkpoint_dir}:  # the earlier saves' (this segment's or before)
                for old in folder.glob("*_replay_buffer.pkl"):
                    if old != buffer:
                        old.unlink(missing_ok=True)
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


def train_and_save(model: Any, callback: CallbackList, saver: RunSaver, record: RunRecord, target: int, *,
                   fresh: bool, args: argparse.Namespace, mode: str,
                   evaluation: RolloutEvalCallback | None = None) -> int:
    """Trains up to ``target`` steps and saves the result; a stop signal saves the state to resume from."""
    out = saver.out
    started = time.time()
    if model.num_timesteps < target:
        try:
            model.learn(total_timesteps=target - model.num_timesteps, callback=callback,
                        progress_bar=not args.no_progress_bar, tb_log_name=saver.prefix,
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
    if isinstance(model.policy, AsymmetricActorCriticPolicy):
        # What flies: the actor alone, over the env's own observation (model.zip keeps the critic, to resume).
        actor, stats = actor_only(model, vn)
        artifacts.save(actor, out / "actor.zip", stats)
    trained = int(model.num_timesteps) - int(record.data["start_timesteps"])
    record.segment.update(status="finished")
    saver.saved(path, int(model.num_timesteps), status="finished",
                steps_per_s=round(trained / record.data["wall_time_s"], 1)
                if args.init_model is None and record.data["wall_time_s"] > 0 else None)
    segment = int(model.num_timesteps) - int(record.segment["start_timesteps"])
    print(f"trained {segment} steps in {wall:.1f} s ({segment / max(wall, 1e-9):.0f} steps/s), "
          f"{model.num_timesteps} in all; saved to {out}")
    return 0
