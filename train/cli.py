"""What the command-line scripts under ``train/`` share: ``key=value`` arguments read as YAML, an env id's
registered keyword arguments, and one-line errors about files.

The scripts run as ``python train/<script>.py``, which puts this folder first on ``sys.path``; a program that
loads a script from its path puts the folder there itself (``tests/scripts.py``, ``bench/time_to_policy.py``).
"""

from __future__ import annotations

import argparse
from typing import Any, NoReturn

__all__ = ["file_error", "parse_env_kwargs", "spec_kwargs"]


def parse_env_kwargs(items: list[str]) -> dict[str, Any]:
    """``--env-kwargs key=value ...`` as a dict, each value read as YAML (numbers, lists, strings);
    ``ValueError`` naming the item that is not ``key=value``."""
    import yaml

    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"expected key=value, got {item!r}")
        out[key] = yaml.safe_load(value)
    return out


def spec_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The keyword arguments of the registered ``env_id`` (its preset) with ``env_kwargs`` over them: what
    makes the native envs (`QuadConeSB3VecEnv`, the Rust core) built directly the env of ``gym.make``."""
    import gymnasium as gym

    return {**gym.spec(env_id).kwargs, **env_kwargs}


def file_error(parser: argparse.ArgumentParser, message: str) -> NoReturn:
    """A usage error about a file (missing, unreadable, not the policy's own statistics): one line naming
    it, without the usage text, exit status 2."""
    parser.exit(2, f"{parser.prog}: error: {message}\n")
