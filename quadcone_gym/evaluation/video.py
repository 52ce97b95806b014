"""Record one episode of a controller as a video (``.mp4``) or an animated image (``.gif``).

``train/record.py``'s command line and what it runs (its docstring is the ``--help`` text): `record` flies one
episode as the protocol flies it and returns the annotated frames, `write` writes them with moviepy.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import quadcone_gym  # noqa: F401  (registers the envs)
from quadcone_gym import artifacts, scenarios
from quadcone_gym._cli import (
    ArgumentParser,
    env_kwargs_error,
    file_error,
    input_file,
    number,
    output_file,
    parse_env_kwargs,
    spec_kwargs,
)
from quadcone_gym.envs import ENV_IDS
from quadcone_gym.render import annotate

from ..protocol import FIRST_SEED, is_success
from .policies import PPOPolicy, open_loop_policy, zero_policy
from .report import CONTROLLERS, MODES

#: The source tree (the default policies are under its models/).
ROOT = Path(__file__).resolve().parents[2]
FORMATS = (".mp4", ".gif")
HEALTHY = (40, 110, 50)
FAILED = (200, 40, 40)
TEXT = (40, 40, 50)


def overlay_lines(info: dict[str, Any], title: str) -> list[tuple[str, tuple[int, int, int]]]:
    failed = [k + 1 for k, f in enumerate(info["failed_mask"]) if f]
    status = ("rotor motors failed: " + " ".join(map(str, failed))) if failed else "rotor motors: all working"
    lines = [(title, TEXT), (f"t = {info['time']:5.2f} s   distance = {info['distance']:.3f} m", TEXT),
             (status, FAILED if failed else HEALTHY)]
    if "touchdown" in info:  # the landing task's touchdown
        td = info["touchdown"]
        lines.append((f"{info['landing']}: {td['vertical_speed']:.2f} m/s down, {td['horizontal_speed']:.2f} m/s "
                      f"across, {td['distance']:.2f} m off", HEALTHY if info["landing"] == "landed" else FAILED))
    return lines


def record(env: gym.Env[Any, Any], policy: Any, seed: int, fps: int, title: str,
           seconds: float | None = None) -> tuple[list[NDArray[np.uint8]], dict[str, Any]]:
    """Flies one episode from ``seed`` and returns its annotated frames (one every ``100 / fps`` steps, the
    first at the reset and the last at the end) and a summary: steps, how the episode ended (``truncated``
    at the time limit, ``terminated``, or ``stopped`` after ``seconds``), success by the protocol's rule,
    and each frame's overlay."""
    control_hz = round(1.0 / env.unwrapped.control_dt)  # type: ignore[attr-defined]
    every = max(1, round(control_hz / fps))
    obs, info = env.reset(seed=seed)
    captions = [overlay_lines({**info, "time": 0.0}, title)]
    frames = [annotate(env.render(), captions[-1])]  # type: ignore[arg-type]
    max_distance, steps, terminated, truncated = float(info["distance"]), 0, False, False
    limit = None if seconds is None else round(seconds * control_hz)
    while not (terminated or truncated) and (limit is None or steps < limit):
        obs, _, terminated, truncated, info = env.step(policy(obs, env))
        steps += 1
        max_distance = max(max_distance, float(info["distance"]))
        if steps % every == 0 or terminated or truncated:
            captions.append(overlay_lines(info, title))
            frames.append(annotate(env.render(), captions[-1]))  # type: ignore[arg-type]
    ended = "terminated" if terminated else "truncated" if truncated else "stopped"
    success = info["landing"] == "landed" if "landing" in info else is_success(ended == "truncated", max_distance)
    return frames, {"steps": steps, "ended": ended, "max_distance": max_distance, "captions": captions,
                    "success": success}


def write(frames: list[NDArray[np.uint8]], out: Path, fps: int) -> None:
    """Writes the frames with moviepy, into a temporary file first, then renamed over ``out``: one frame of the
    file per frame given."""
    from moviepy import ImageSequenceClip  # moviepy >= 2, the video extra's floor
    tmp = out.with_name(f".{out.stem}.{os.getpid()}.tmp{out.suffix}")
    # moviepy sums len(frames) durations of 1/fps and writes int(duration * fps) frames: the rounding of that
    # sum (10 x 0.1 = 0.9999999999999999) drops the last frame. Half a frame more holds the count at len(frames).
    clip = ImageSequenceClip(frames, fps=fps).with_duration((len(frames) + 0.5) / fps)
    try:
        if out.suffix == ".gif":
            clip.write_gif(str(tmp), fps=fps, logger=None)
        else:
            clip.write_videofile(str(tmp), fps=fps, codec="libx264", audio=False, logger=None)
        os.replace(tmp, out)
    finally:
        clip.close()
        tmp.unlink(missing_ok=True)


def build_parser(doc: str | None = None) -> argparse.ArgumentParser:
    """The parser; its description is the first paragraph of ``doc`` (the script's docstring)."""
    parser = ArgumentParser(description=(doc or __doc__ or "").split("\n\n")[0],
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", type=Path, default=None,
                        help="policy file (default: models/<mode>/model.zip on v0, models/robust/model.zip on v1)")
    parser.add_argument("--controller", choices=CONTROLLERS, default="ppo",
                        help="ppo (the policy of --model), open_loop (the paper's inputs) or zero")
    parser.add_argument("--env", dest="env_id", choices=list(ENV_IDS), default=None,
                        help="env (default: the policy's training.json's, else QuadCone-v0)")
    parser.add_argument("--mode", choices=MODES, default=None)
    parser.add_argument("--pattern", choices=scenarios.PATTERNS, default=None, help="v1 fault pattern")
    parser.add_argument("--condition", choices=scenarios.CONDITIONS, default=None, help="v1 condition")
    parser.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                        help="env keyword arguments over the others, values as YAML")
    parser.add_argument("--seed", type=number(int, minimum=0), default=FIRST_SEED,
                        help="reset seed (default 1000)")
    parser.add_argument("--out", type=Path, required=True, help="file to write: .mp4 or .gif")
    parser.add_argument("--fps", type=number(int, minimum=1, maximum=100), default=25,
                        help="frames per second, 1-100 (the env runs at 100 Hz; default 25)")
    parser.add_argument("--size", type=number(int, minimum=64, maximum=2048), default=320,
                        help="frame width and height in px, 64-2048 (default 320)")
    parser.add_argument("--seconds", type=number(float, above=0), default=None,
                        help="stop after this many seconds of flight (> 0)")
    parser.add_argument("--no-normalization", action="store_true", help="the policy on raw observations")
    return parser


def main(argv: list[str] | None = None, doc: str | None = None) -> int:
    """``train/record.py``: ``doc`` is its docstring (the ``--help`` text)."""
    parser = build_parser(doc)
    args = parser.parse_args(argv)
    output_file(parser, "--out", args.out, FORMATS)
    try:
        cli_kwargs = parse_env_kwargs(args.env_kwargs)
    except ValueError as exc:
        parser.error(f"argument --env-kwargs: {exc}")
    model = args.model
    if args.controller == "ppo" and model is None:
        v1 = args.env_id == "QuadCone-v1" or args.pattern is not None or args.condition is not None
        model = ROOT / "models" / ("robust" if v1 else (args.mode or "rotor_loss")) / "model.zip"
    if model is not None and args.controller == "ppo":
        input_file(parser, "--model", model, "policy file")
    try:
        env_id, env_kwargs = artifacts.trained_env(model) if args.controller == "ppo" else ("QuadCone-v0", {})
    except artifacts.ArtifactError as exc:
        file_error(parser, f"--model: {exc}")
    if (args.pattern is not None or args.condition is not None) and env_id == "QuadCone-v0":
        env_id = "QuadCone-v1"  # the fault patterns and conditions are v1's (and the tasks past hover's)
    env_id = args.env_id or env_id
    if args.pattern is not None:
        env_kwargs.update(scenarios.pattern(args.pattern))
    if args.condition is not None:
        env_kwargs.update(scenarios.condition(args.condition))
    if args.mode is not None:
        env_kwargs["mode"] = args.mode
    env_kwargs.update(cli_kwargs)
    try:
        env = gym.make(env_id, render_mode="rgb_array", render_size=(args.size, args.size), **env_kwargs)
    except (TypeError, ValueError) as exc:
        env_kwargs_error(parser, exc)
    try:
        if args.controller == "ppo":
            policy: Any = PPOPolicy(model, normalization=not args.no_normalization,
                                    env_kwargs=spec_kwargs(env_id, env_kwargs))
            title = f"{model.parent.name}/{model.name} on {env_id}"
        else:
            policy = {"open_loop": open_loop_policy, "zero": zero_policy}[args.controller]
            title = f"{args.controller} on {env_id}"
    except artifacts.ArtifactError as exc:
        file_error(parser, str(exc))
    except ImportError as exc:
        file_error(parser, f'{exc.name} is not installed; install the train extra: pip install -e ".[train]"')
    try:
        import moviepy  # noqa: F401
    except ImportError:
        file_error(parser, 'moviepy is not installed; install the video extra: pip install -e ".[video]"')
    frames, summary = record(env, policy, args.seed, args.fps, title, args.seconds)
    env.close()
    write(frames, args.out, args.fps)
    print(f"wrote {args.out}: {len(frames)} frames at {args.fps} fps, {summary['steps']} steps "
          f"({summary['steps'] / 100:.2f} s), {env_id} {env_kwargs}, seed {args.seed}, "
          f"{summary['ended']}{' (success)' if summary['success'] else ''}, "
          f"max distance {summary['max_distance']:.3f} m")
    return 0

