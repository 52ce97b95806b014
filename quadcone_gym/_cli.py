"""What the command-line tools share (the scripts under ``train/`` and ``bench/``): a parser whose errors are
one line, ``key=value`` arguments read as YAML, an env id's registered keyword arguments, and the checks of the
files a script reads and writes, made before any work starts.

Every bad input (an argument, a file that is missing, unreadable, corrupt or cannot be written, env keywords
the Rust core refuses) ends a script with exit status 2 and one line on stderr, ``<prog>: error: <message>``,
that names the argument or file and what is allowed; never a traceback.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

__all__ = ["ArgumentParser", "env_kwargs_error", "file_error", "input_file", "number", "one_line",
           "output_dir", "output_file", "parse_env_kwargs", "spec_kwargs", "yaml_error"]


def one_line(text: str) -> str:
    """``text`` on one line: its non-empty lines joined by single spaces."""
    return " ".join(line.strip() for line in str(text).splitlines() if line.strip())


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser, whose usage errors are one line ``<prog>: error: <message>`` with exit status 2
    (without the usage text, which ``--help`` shows), also for argparse's own errors (an unknown option, a
    value of the wrong type)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {one_line(message)}\n")


def file_error(parser: argparse.ArgumentParser, message: str) -> NoReturn:
    """A usage error about a file (missing, unreadable, not the policy's own statistics): one line naming
    it, without the usage text, exit status 2 (with any parser)."""
    parser.exit(2, f"{parser.prog}: error: {one_line(message)}\n")


def number(kind: Callable[[str], Any], *, minimum: float | None = None, maximum: float | None = None,
           above: float | None = None) -> Callable[[str], Any]:
    """An argparse type: a finite ``kind`` (int or float) with ``minimum <= value <= maximum`` and
    ``value > above`` where given; otherwise an error naming the value and the allowed range (nan and inf are
    refused: no comparison admits them)."""
    if minimum is not None and maximum is not None:
        allowed = f"in {minimum:g}..{maximum:g}"
    else:
        bounds = [f">= {minimum:g}" if minimum is not None else "", f"> {above:g}" if above is not None else "",
                  f"<= {maximum:g}" if maximum is not None else ""]
        allowed = " and ".join(b for b in bounds if b) or "finite"

    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid {kind.__name__} value: {text!r}") from None
        ok = (math.isfinite(value) and (minimum is None or value >= minimum)
              and (maximum is None or value <= maximum) and (above is None or value > above))
        if not ok:
            raise argparse.ArgumentTypeError(f"must be {allowed}, got {text}")
        return value

    parse.__name__ = kind.__name__  # argparse names the type in its messages
    return parse


def yaml_error(exc: Exception) -> str:
    """A YAML parser error in one line: what is wrong and where (line and column)."""
    problem = getattr(exc, "problem", None)
    mark = getattr(exc, "problem_mark", None)
    if problem is None:
        return one_line(str(exc))
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    return f"{problem}{where}"


def parse_env_kwargs(items: list[str]) -> dict[str, Any]:
    """``--env-kwargs key=value ...`` as a dict, each value read as YAML (numbers, lists, strings);
    ``ValueError`` naming the item that is not ``key=value`` or whose value is not YAML."""
    import yaml

    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"expected key=value, got {item!r}")
        try:
            out[key] = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise ValueError(f"{item!r}: the value is not valid YAML ({yaml_error(exc)})") from None
    return out


def env_kwargs_error(parser: argparse.ArgumentParser, exc: Exception, flag: str = "--env-kwargs") -> NoReturn:
    """The Rust core's refusal of an env keyword (a TypeError or ValueError naming it) as a usage error of
    ``flag``."""
    parser.error(f"{flag}: {exc}")


def spec_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The keyword arguments of the registered ``env_id`` (its preset) with ``env_kwargs`` over them: what
    makes the native envs (`QuadConeSB3VecEnv`, the Rust core) built directly the env of ``gym.make``."""
    import gymnasium as gym

    return {**gym.spec(env_id).kwargs, **env_kwargs}


def input_file(parser: argparse.ArgumentParser, flag: str, path: Path, what: str = "file") -> Path:
    """``path`` when it is a readable file, else a usage error of ``flag`` naming it."""
    if not path.is_file():
        file_error(parser, f"{flag}: {path}: no such {what}" + (" (it is a directory)" if path.is_dir() else ""))
    if not os.access(path, os.R_OK):
        file_error(parser, f"{flag}: {path} is not readable")
    return path


def output_dir(parser: argparse.ArgumentParser, flag: str, path: Path) -> Path:
    """Creates the directory ``path`` (and its parents) to write into; a usage error of ``flag`` naming it
    when it cannot be created (a file is in the way, no such place) or written."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        file_error(parser, f"{flag}: {path} is a file, not a directory")
    except OSError as exc:
        file_error(parser, f"{flag}: cannot create the directory {path} ({exc.strerror or exc})")
    if not os.access(path, os.W_OK | os.X_OK):
        file_error(parser, f"{flag}: the directory {path} is not writable")
    return path


def output_file(parser: argparse.ArgumentParser, flag: str, path: Path, suffixes: tuple[str, ...] = ()) -> Path:
    """``path`` as a file to write: with one of ``suffixes`` (when given), not a directory, in a directory
    that exists or can be created, and is writable; else a usage error of ``flag`` naming it."""
    if suffixes and path.suffix not in suffixes:
        parser.error(f"{flag}: expected a file ending in {' or '.join(suffixes)}, got {str(path)!r}")
    if path.is_dir():
        file_error(parser, f"{flag}: {path} is a directory, not a file")
    output_dir(parser, flag, path.parent)
    if path.exists() and not os.access(path, os.W_OK):
        file_error(parser, f"{flag}: {path} is not writable")
    return path
