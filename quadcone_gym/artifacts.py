"""A trained policy and its observation normalisation, saved and loaded as one artifact.

A PPO policy ``<name>.zip`` is trained on observations normalised by VecNormalize statistics; without
them it sees other numbers and flies another controller. The two files therefore travel together,
under one naming rule, `stats_path`, which every reader and writer in the project uses (train.py's
final model, best model, checkpoints and interrupted saves; fine-tuning and resuming; evaluate.py):

===================================================  ===================================================
policy                                               statistics
===================================================  ===================================================
``model.zip``                                        ``vecnormalize.pkl``
``best_model.zip``                                   ``best_vecnormalize.pkl``
``ppo_rotor_loss_81920_steps.zip`` (a checkpoint)    ``ppo_rotor_loss_vecnormalize_81920_steps.pkl``
any other ``<name>.zip``                             ``<name>_vecnormalize.pkl``
===================================================  ===================================================

(The checkpoint row is stable-baselines3's ``CheckpointCallback`` naming, so checkpoints written by
earlier versions of train.py load too.)

`load` refuses a policy file that is missing (`MissingPolicyError`), a policy whose statistics are missing
(`MissingStatisticsError`, naming the expected file) unless ``normalization=False`` asks for raw observations
on purpose, a policy whose observation or action space differs from the env's (`SpaceMismatchError`, naming
both shapes), and statistics that are not the ones the policy was saved with (`StatisticsMismatchError`:
`save` records their SHA-256 inside the policy file; files saved without it, such as stable-baselines3's
own, are taken as they are). `record_statistics` adds that record to a policy file saved without it, its
other entries unchanged (``python -m quadcone_gym.artifacts record-statistics models/*/model.zip`` gave the
committed models theirs).

Every file is written atomically (`atomic_write_bytes`): into a temporary file in the same folder,
flushed to disk, then renamed over the old one. A failed or killed write leaves the previous file as
it was. `save` stages both files, then renames the statistics and the policy one after the other; if the
second rename fails the first is undone. (A kill between the two renames can leave new statistics
beside the old policy; its fingerprint then refuses them.)

Loading needs stable-baselines3 (the ``train`` extra); the naming rule and the atomic writes do not.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import pickle
import re
import secrets
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "POLICY_ALGORITHMS",
    "Artifact",
    "ArtifactError",
    "MissingPolicyError",
    "MissingStatisticsError",
    "SpaceMismatchError",
    "StatisticsMismatchError",
    "algorithm_of",
    "UnreadableArtifactError",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "check_spaces",
    "checkpoint_path",
    "checkpoint_steps",
    "checkpoints",
    "load",
    "read_record",
    "record_statistics",
    "save",
    "statistics_like",
    "stats_path",
    "trained_env",
]

#: Stable-baselines3's checkpoint names: ``<prefix>_<steps>_steps.zip``.
_CHECKPOINT = re.compile(r"^(?P<prefix>.+)_(?P<steps>\d+)_steps$")

#: The entry of a policy file (a zip archive) holding the SHA-256 of the statistics saved with it.
FINGERPRINT = "quadcone_gym/vecnormalize.sha256"

#: The naming rule in words, for error messages.
RULE = ("model.zip -> vecnormalize.pkl, best_model.zip -> best_vecnormalize.pkl, "
        "<prefix>_<steps>_steps.zip -> <prefix>_vecnormalize_<steps>_steps.pkl, <name>.zip -> "
        "<name>_vecnormalize.pkl")


def stats_path(model_path: str | os.PathLike[str]) -> Path:
    """The observation-normalisation statistics of the policy file ``model_path`` (the one naming rule,
    see the module docstring): in the same folder, named from the policy's name."""
    path = Path(model_path)
    stem = path.stem if path.suffix == ".zip" else path.name
    m = _CHECKPOINT.match(stem)
    if m:
        name = f"{m['prefix']}_vecnormalize_{m['steps']}_steps"
    elif "model" in stem:
        head, _, tail = stem.rpartition("model")
        name = f"{head}vecnormalize{tail}"
    else:
        name = f"{stem}_vecnormalize"
    return path.with_name(name + ".pkl")


def trained_env(model_path: str | os.PathLike[str]) -> tuple[str, dict[str, Any]]:
    """The env id and keyword arguments a policy was trained with, from the ``training.json`` that train.py
    writes beside it (for a checkpoint, in the folder above ``checkpoints/``); QuadCone-v0 with its
    defaults (or the recorded ``mode``) when there is no record. A record that cannot be read raises
    `UnreadableArtifactError` naming it (guessing the env would fly the policy on another one)."""
    path = Path(model_path)
    for folder in (path.parent, path.parent.parent):
        record_path = folder / "training.json"
        if record_path.is_file():
            record = read_record(record_path)
            kwargs = record.get("env_kwargs")
            if kwargs is None:
                kwargs = {"mode": record["mode"]} if "mode" in record else {}
            return str(record.get("env_id", "QuadCone-v0")), dict(kwargs)
    return "QuadCone-v0", {}


def read_record(path: str | os.PathLike[str]) -> dict[str, Any]:
    """A run's record (the ``training.json`` that train.py writes) as a dict; `UnreadableArtifactError`
    naming the file when it cannot be read or is not a JSON object."""
    path = Path(path)
    try:
        record = json.loads(path.read_text())
        if not isinstance(record, dict):
            raise TypeError(f"it holds a JSON {type(record).__name__}, not an object")
    except (OSError, TypeError, ValueError) as exc:
        raise UnreadableArtifactError(path, "run record (training.json)", exc) from exc
    return record


def checkpoint_path(directory: str | os.PathLike[str], prefix: str, steps: int) -> Path:
    """The checkpoint of ``steps`` environment steps: ``<directory>/<prefix>_<steps>_steps.zip``."""
    return Path(directory) / f"{prefix}_{int(steps)}_steps.zip"


def checkpoint_steps(path: str | os.PathLike[str]) -> int | None:
    """The step count in a checkpoint's name, or None for a file not named as a checkpoint."""
    p = Path(path)
    m = _CHECKPOINT.match(p.stem) if p.suffix == ".zip" else None
    return int(m["steps"]) if m else None


def checkpoints(directory: str | os.PathLike[str], prefix: str) -> list[tuple[int, Path]]:
    """The checkpoints ``<prefix>_<steps>_steps.zip`` in ``directory``, by step count (oldest first)."""
    d = Path(directory)
    if not d.is_dir():
        return []
    found = []
    for p in d.glob(f"{_glob_escape(prefix)}_*_steps.zip"):
        m = _CHECKPOINT.match(p.stem)
        if m and m["prefix"] == prefix:
            found.append((int(m["steps"]), p))
    return sorted(found)


def _glob_escape(text: str) -> str:
    return re.sub(r"([*?\[])", r"[\1]", text)


# --- atomic writes -------------------------------------------------------------------------------------


def _stage(path: Path, data: bytes) -> Path:
    """Writes ``data`` to a new temporary file beside ``path`` and flushes it to disk; returns its path."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return tmp


def _sync_dir(directory: Path) -> None:
    """Flushes a folder's entries (the renames) to disk where the platform allows it."""
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def _staged(items: list[tuple[Path, bytes]]) -> Iterator[list[Path]]:
    """Stages every file, yields the temporary paths, and removes those not renamed on any failure."""
    tmps: list[Path] = []
    try:
        for path, data in items:
            tmps.append(_stage(path, data))
        yield tmps
    finally:
        for tmp in tmps:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Writes ``path`` atomically: a temporary file in the same folder, flushed, renamed over ``path``.
    On any failure ``path`` keeps its previous content and the temporary file is removed."""
    _write_all([(Path(path), data)])


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """`atomic_write_bytes` of UTF-8 text."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike[str], obj: Any, indent: int | None = 2,
                      default: Callable[[Any], Any] | None = None) -> None:
    """`atomic_write_bytes` of ``obj`` as JSON, with a final newline; ``default`` as in `json.dumps`."""
    atomic_write_text(path, json.dumps(obj, indent=indent, default=default) + "\n")


def _write_all(items: list[tuple[Path, bytes]]) -> None:
    """Writes several files atomically each: all are staged first, then renamed in order. When a rename
    fails, the files already renamed get their previous content back, so none of them changes."""
    previous = {path: path.read_bytes() if path.is_file() else None for path, _ in items[:-1]}
    done: list[Path] = []
    with _staged(items) as tmps:
        try:
            for (path, _), tmp in zip(items, tmps, strict=True):
                os.replace(tmp, path)
                done.append(path)
        except BaseException:
            for path in done:
                old = previous[path]
                with contextlib.suppress(OSError):
                    if old is None:
                        os.unlink(path)
                    else:
                        os.replace(_stage(path, old), path)
            raise
    for directory in {path.parent for path, _ in items}:
        _sync_dir(directory)


# --- saving and loading --------------------------------------------------------------------------------


class ArtifactError(Exception):
    """Base of the errors below: a policy artifact that cannot be used as it is. A command-line tool reports
    one as a single line naming the file."""


class MissingPolicyError(ArtifactError, FileNotFoundError):
    """A policy file that does not exist."""

    def __init__(self, model_path: Path) -> None:
        self.model_path = model_path
        super().__init__(f"{model_path}: no such policy file")


class MissingStatisticsError(ArtifactError, FileNotFoundError):
    """A policy's observation-normalisation statistics are not where the naming rule puts them."""

    def __init__(self, model_path: Path, expected: Path) -> None:
        self.model_path = model_path
        self.expected = expected
        super().__init__(
            f"{model_path}: its observation-normalisation statistics {expected} are missing (the policy "
            f"only sees what it was trained on with them; naming rule: {RULE})"
        )


class SpaceMismatchError(ArtifactError, ValueError):
    """A policy's observation or action space differs from the env's."""


class StatisticsMismatchError(ArtifactError, ValueError):
    """The statistics beside a policy are not the ones it was saved with."""


class UnreadableArtifactError(ArtifactError, ValueError):
    """A policy or statistics file exists but cannot be read (truncated, corrupt, or not such a file)."""

    def __init__(self, path: Path, what: str, cause: BaseException) -> None:
        super().__init__(f"{path} is not a readable {what} ({type(cause).__name__}: {cause})")
        self.path = path


@dataclass
class Artifact:
    """A loaded policy and the statistics that normalise its observations (None: raw observations)."""

    model: Any
    vecnormalize: Any
    model_path: Path
    stats_path: Path | None


def _describe(space: Any) -> str:
    return f"shape {tuple(space.shape)} ({space})" if hasattr(space, "shape") else str(space)


def check_spaces(model_path: str | os.PathLike[str], observation_space: Any, action_space: Any,
                 env_observation_space: Any, env_action_space: Any) -> None:
    """Raises `SpaceMismatchError` naming both spaces when the policy's spaces differ from the env's."""
    for what, mine, env in (("observation", observation_space, env_observation_space),
                            ("action", action_space, env_action_space)):
        if mine != env:
            raise SpaceMismatchError(
                f"{model_path}: the policy's {what} space has {_describe(mine)}, the env's has "
                f"{_describe(env)}; it was trained on another environment (version) and cannot be used here"
            )


def save(model: Any, path: str | os.PathLike[str], vecnormalize: Any = None) -> tuple[Path, Path | None]:
    """Saves ``model`` (a stable-baselines3 algorithm) to ``path`` and, when given, the VecNormalize
    statistics to ``stats_path(path)``, both atomically, the statistics renamed into place first.
    Returns the two paths."""
    path = Path(path)
    buf = io.BytesIO()
    model.save(buf)
    items: list[tuple[Path, bytes]] = []
    stats: Path | None = None
    if vecnormalize is not None:
        stats = stats_path(path)
        data = pickle.dumps(vecnormalize)
        items.append((stats, data))
        # The policy names its statistics by content too: a stale or foreign file beside it is refused.
        with zipfile.ZipFile(buf, "a") as archive:
            archive.writestr(FINGERPRINT, hashlib.sha256(data).hexdigest())
    items.append((path, buf.getvalue()))
    _write_all(items)
    return path, stats


def _fingerprint(model_path: Path) -> str | None:
    """The SHA-256 of the statistics a policy file was saved with (None: saved without one, as
    stable-baselines3's own files are)."""
    with zipfile.ZipFile(model_path) as archive:
        if FINGERPRINT not in archive.namelist():
            return None
        return archive.read(FINGERPRINT).decode().strip()


def record_statistics(model_path: str | os.PathLike[str]) -> str:
    """Records in the policy file ``model_path`` the SHA-256 of its statistics (``stats_path``), as `save`
    does, for a file saved without it; every other entry of the archive keeps its bytes (the policy's
    weights and data are not touched). The file is rewritten atomically. Returns the digest. A file that
    already records the same digest is left as it is; one that records another raises
    `StatisticsMismatchError`, and missing statistics `MissingStatisticsError`."""
    path = Path(model_path)
    if not path.is_file():
        raise MissingPolicyError(path)
    stats = stats_path(path)
    if not stats.is_file():
        raise MissingStatisticsError(path, stats)
    digest = hashlib.sha256(stats.read_bytes()).hexdigest()
    try:
        recorded = _fingerprint(path)
    except zipfile.BadZipFile as exc:
        raise UnreadableArtifactError(path, "stable-baselines3 policy file", exc) from exc
    if recorded == digest:
        return digest
    if recorded is not None:
        raise StatisticsMismatchError(
            f"{path} already records statistics with another SHA-256 ({recorded}) than {stats} ({digest})")
    buf = io.BytesIO(path.read_bytes())
    with zipfile.ZipFile(buf, "a") as archive:
        archive.writestr(FINGERPRINT, digest)
    atomic_write_bytes(path, buf.getvalue())
    return digest


#: The algorithm that saves a policy of each stable-baselines3 policy class (by the class's module and name);
#: any other class (PPO's ActorCriticPolicy, `quadcone_gym.asymmetric`'s) is PPO's.
POLICY_ALGORITHMS = {
    ("stable_baselines3.sac.policies", "SACPolicy"): ("stable_baselines3", "SAC"),
    ("stable_baselines3.td3.policies", "TD3Policy"): ("stable_baselines3", "TD3"),
    ("sb3_contrib.tqc.policies", "TQCPolicy"): ("sb3_contrib", "TQC"),
    ("sb3_contrib.common.recurrent.policies", "RecurrentActorCriticPolicy"): ("sb3_contrib", "RecurrentPPO"),
}


def algorithm_of(data: dict[str, Any]) -> Any:
    """The stable-baselines3 (or sb3-contrib) algorithm class that saved a policy file, from the policy class
    its ``data`` records (`POLICY_ALGORITHMS`; PPO for any other)."""
    import importlib

    cls = data.get("policy_class")
    for klass in getattr(cls, "__mro__", ()):
        found = POLICY_ALGORITHMS.get((klass.__module__, klass.__name__))
        if found is not None:
            return getattr(importlib.import_module(found[0]), found[1])
    from stable_baselines3 import PPO

    return PPO


def statistics_like(vecnormalize: Any, venv: Any, mean: Any, var: Any, *, training: bool = True) -> Any:
    """A VecNormalize over ``venv`` with ``vecnormalize``'s settings (clipping, gamma, epsilon, what it
    normalises), its return statistics and its observation count, and the observation statistics ``mean`` and
    ``var`` (float64 copies): a policy's statistics carried over to another observation of the same env."""
    import numpy as np
    from stable_baselines3.common.running_mean_std import RunningMeanStd
    from stable_baselines3.common.vec_env import VecNormalize

    vn = VecNormalize(venv, training=training, norm_obs=vecnormalize.norm_obs, norm_reward=vecnormalize.norm_reward,
                      clip_obs=vecnormalize.clip_obs, clip_reward=vecnormalize.clip_reward, gamma=vecnormalize.gamma,
                      epsilon=vecnormalize.epsilon)
    rms = RunningMeanStd(shape=np.shape(mean))
    rms.mean, rms.var = np.array(mean, dtype=np.float64), np.array(var, dtype=np.float64)
    rms.count = vecnormalize.obs_rms.count
    vn.obs_rms = rms  # type: ignore[assignment]  # typed for Dict observations too; a Box has one
    vn.ret_rms = vecnormalize.ret_rms
    return vn


def load(model_path: str | os.PathLike[str], venv: Any, *, normalization: bool = True, training: bool = False,
         algorithm: Any = None, device: str = "cpu", custom_objects: dict[str, Any] | None = None,
         **kwargs: Any) -> Artifact:
    """Loads the policy ``model_path`` on the VecEnv ``venv`` with its statistics.

    The policy's observation and action spaces must equal ``venv``'s (`SpaceMismatchError`
    otherwise). With ``normalization`` (the default) the statistics ``stats_path(model_path)`` must
    exist (`MissingStatisticsError` otherwise); they wrap ``venv`` in a VecNormalize whose ``training``
    flag is set as given, and the model runs on it. ``normalization=False`` runs the policy on raw
    observations, on purpose. ``algorithm`` defaults to the one that saved the file (`algorithm_of`); the other
    keywords go to its ``load``.
    """
    from stable_baselines3.common.save_util import load_from_zip_file
    from stable_baselines3.common.vec_env import VecNormalize

    path = Path(model_path)
    if not path.is_file():  # stable-baselines3 would try <path>.zip and name that
        raise MissingPolicyError(path)
    try:
        data, _, _ = load_from_zip_file(path, device=device, custom_objects=custom_objects)
    except Exception as exc:  # zipfile, pickle and torch errors of a truncated or foreign file
        raise UnreadableArtifactError(path, "stable-baselines3 policy file", exc) from exc
    if data is None or "observation_space" not in data or "action_space" not in data:
        raise UnreadableArtifactError(path, "stable-baselines3 policy file", KeyError("data"))
    check_spaces(path, data["observation_space"], data["action_space"], venv.observation_space,
                 venv.action_space)
    algo = algorithm_of(data) if algorithm is None else algorithm
    env = venv
    vn: Any = None
    stats: Path | None = None
    if normalization:
        stats = stats_path(path)
        if not stats.is_file():
            raise MissingStatisticsError(path, stats)
        raw = stats.read_bytes()
        expected = _fingerprint(path)
        if expected is not None and hashlib.sha256(raw).hexdigest() != expected:
            raise StatisticsMismatchError(
                f"{stats} is not the statistics file {path} was saved with (its SHA-256 differs from the one "
                f"recorded in the policy file); a policy must be used with its own statistics")
        try:
            vn = pickle.loads(raw)  # as VecNormalize.load reads it
        except Exception as exc:
            raise UnreadableArtifactError(stats, "VecNormalize statistics file", exc) from exc
        if not isinstance(vn, VecNormalize):
            raise UnreadableArtifactError(stats, "VecNormalize statistics file",
                                          TypeError(f"it holds a {type(vn).__name__}"))
        if vn.observation_space != venv.observation_space:
            raise SpaceMismatchError(
                f"{stats}: the statistics are of observations with {_describe(vn.observation_space)}, the "
                f"env's have {_describe(venv.observation_space)}")
        vn.set_venv(venv)
        vn.training = training
        env = vn
    model = algo.load(str(path), env=env, device=device, custom_objects=custom_objects, **kwargs)
    return Artifact(model=model, vecnormalize=vn, model_path=path, stats_path=stats)


def main(argv: list[str] | None = None) -> int:
    """``python -m quadcone_gym.artifacts record-statistics MODEL.zip ...``: `record_statistics` for each."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m quadcone_gym.artifacts", description=main.__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    rec = commands.add_parser("record-statistics", help="record in each policy file the SHA-256 of its statistics")
    rec.add_argument("models", nargs="+", type=Path, metavar="MODEL.zip")
    args = parser.parse_args(argv)
    for model in args.models:
        try:
            digest = record_statistics(model)
        except ArtifactError as exc:
            parser.exit(2, f"{parser.prog}: error: {exc}\n")
        print(f"{model}: statistics {stats_path(model).name} sha256:{digest}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
